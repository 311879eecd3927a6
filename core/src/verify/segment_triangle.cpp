// Exact closed segment/triangle intersection: orientation signs only, no tolerances.
#include "verify/segment_triangle.h"

#include <algorithm>

#include "verify/predicates.h"

namespace topovox::verify_detail {
namespace {

// Closed segment [p, q] against closed segment [u, v] in the coordinate plane (a0, a1), either
// possibly a single point; the four points are known to be collinear when all four signs are 0.
bool segments_meet_2d(const Vec3d& p, const Vec3d& q, const Vec3d& u, const Vec3d& v, int a0,
                      int a1) {
  auto orient = [&](const Vec3d& a, const Vec3d& b, const Vec3d& c) {
    return orient2d(a[a0], a[a1], b[a0], b[a1], c[a0], c[a1]);
  };
  // x lies in the bounding box of [a, b] (exact; with x collinear, that is x on the segment).
  auto within = [&](const Vec3d& a, const Vec3d& b, const Vec3d& x) {
    return std::min(a[a0], b[a0]) <= x[a0] && x[a0] <= std::max(a[a0], b[a0]) &&
           std::min(a[a1], b[a1]) <= x[a1] && x[a1] <= std::max(a[a1], b[a1]);
  };
  const int d1 = orient(u, v, p), d2 = orient(u, v, q), d3 = orient(p, q, u), d4 = orient(p, q, v);
  if (d1 * d2 < 0 && d3 * d4 < 0) return true;
  return (d1 == 0 && within(u, v, p)) || (d2 == 0 && within(u, v, q)) ||
         (d3 == 0 && within(p, q, u)) || (d4 == 0 && within(p, q, v));
}

}  // namespace

// Closed segment against closed triangle in the coordinate plane (a0, a1). A zero-area projected
// triangle is the union of its edges, so only a positive-area one gets the point-inside test.
bool segment_meets_triangle_2d(const Vec3d& p, const Vec3d& q, const Vec3d& a, const Vec3d& b,
                               const Vec3d& c, int a0, int a1) {
  const int area = orient2d(a[a0], a[a1], b[a0], b[a1], c[a0], c[a1]);
  if (area != 0) {
    auto inside = [&](const Vec3d& x) {
      return area * orient2d(a[a0], a[a1], b[a0], b[a1], x[a0], x[a1]) >= 0 &&
             area * orient2d(b[a0], b[a1], c[a0], c[a1], x[a0], x[a1]) >= 0 &&
             area * orient2d(c[a0], c[a1], a[a0], a[a1], x[a0], x[a1]) >= 0;
    };
    if (inside(p) || inside(q)) return true;
  }
  return segments_meet_2d(p, q, a, b, a0, a1) || segments_meet_2d(p, q, b, c, a0, a1) ||
         segments_meet_2d(p, q, c, a, a0, a1);
}

// Whether the closed segment [p, q] (p != q) meets the closed triangle (a, b, c). `side_p` and
// `side_q` are orient3d(a, b, c, p) and orient3d(a, b, c, q), which the caller has at hand.
bool segment_meets_triangle(const Vec3d& p, const Vec3d& q, int side_p, int side_q, const Vec3d& a,
                            const Vec3d& b, const Vec3d& c) {
  if (side_p * side_q > 0) return false;  // both strictly on one side of the plane
  const int e0 = orient3d(p, q, a, b), e1 = orient3d(p, q, b, c), e2 = orient3d(p, q, c, a);
  if (side_p != 0 || side_q != 0) {
    // The triangle has positive area (a zero-area one gives side 0 everywhere) and the line pq
    // meets its plane in a single point, which lies on the segment. That point is in the closed
    // triangle iff the line passes no edge on the wrong side: the three signs do not disagree.
    return (e0 >= 0 && e1 >= 0 && e2 >= 0) || (e0 <= 0 && e1 <= 0 && e2 <= 0);
  }
  // Both ends on the plane, or a zero-area triangle. The edge signs all vanish iff the five points
  // are coplanar (with a zero-area triangle, one of the three pairs spans its line unless it is a
  // point, and a point is coplanar with any line). Coplanar sets meet iff their projections meet
  // in every coordinate plane: each projection preserves a meeting, and at least one of them is
  // injective on the common plane.
  if (e0 != 0 || e1 != 0 || e2 != 0) return false;
  return segment_meets_triangle_2d(p, q, a, b, c, 1, 2) &&
         segment_meets_triangle_2d(p, q, a, b, c, 2, 0) &&
         segment_meets_triangle_2d(p, q, a, b, c, 0, 1);
}

}  // namespace topovox::verify_detail
