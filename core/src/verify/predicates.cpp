// Exact signs of small polynomials in doubles: a floating-point filter with a proven error bound,
// then exact evaluation. Underflow is not considered (lattice coordinates are float-derived and
// bounded by kMaxLatticeCoordinate in triangles.cpp, so products stay far from the subnormal
// range).
#include "verify/predicates.h"

#include <array>
#include <cmath>

namespace topovox::verify_detail {

namespace {

__extension__ typedef __float128 Binary128;

constexpr double kEpsilon = 0x1p-53;  // half an ulp of 1.0
// Shewchuk's bounds for these exact expression shapes (differences rounded, then products) are
// (3 + 16e)e and (7 + 56e)e; we use a bit more, which only sends more cases to the exact stage.
constexpr double kOrient2dErrorBound = 4 * kEpsilon;
constexpr double kOrient3dErrorBound = 8 * kEpsilon;

struct TwoTerm {
  double hi, lo;  // the exact value is hi + lo
};

inline TwoTerm two_sum(double a, double b) {
  const double s = a + b;
  const double bv = s - a;
  const double av = s - bv;
  return {s, (a - av) + (b - bv)};
}
inline TwoTerm two_diff(double a, double b) {
  return two_sum(a, -b);
}
inline TwoTerm two_product(double a, double b) {
  const double p = a * b;
  return {p, std::fma(a, b, -p)};
}

// A sum of doubles held exactly as a nonoverlapping expansion (components by increasing magnitude,
// zeros dropped), so its sign is the sign of its last component. Capacity covers orient3d.
class ExactSum {
 public:
  void add(double b) {
    double q = b;
    int n = 0;
    for (int i = 0; i < size_; ++i) {
      const TwoTerm s = two_sum(q, terms_[size_t(i)]);
      q = s.hi;
      if (s.lo != 0) terms_[size_t(n++)] = s.lo;
    }
    if (q != 0) terms_[size_t(n++)] = q;
    size_ = n;
  }
  void add_product(double a, double b) {
    const TwoTerm p = two_product(a, b);
    add(p.lo);
    add(p.hi);
  }
  void add_product(double a, double b, double c) {
    const TwoTerm ab = two_product(a, b);
    const TwoTerm hi = two_product(ab.hi, c), lo = two_product(ab.lo, c);
    add(lo.lo);
    add(lo.hi);
    add(hi.lo);
    add(hi.hi);
  }
  int sign() const { return size_ == 0 ? 0 : (terms_[size_t(size_ - 1)] > 0 ? 1 : -1); }

 private:
  // Each add grows the expansion by at most one component; orient3d adds 6 * 8 * 4 = 192 times.
  std::array<double, 200> terms_{};
  int size_ = 0;
};

// Sign of (b - a) x (c - a) in the plane: +1 when a, b, c turn counterclockwise.
}  // namespace

int orient2d(double ax, double ay, double bx, double by, double cx, double cy) {
  const double d1 = bx - ax, d2 = cy - ay, d3 = by - ay, d4 = cx - ax;
  const double left = d1 * d2, right = d3 * d4, det = left - right;
  const double bound = kOrient2dErrorBound * (std::fabs(left) + std::fabs(right));
  if (det > bound) return 1;
  if (det < -bound) return -1;
  const TwoTerm e1 = two_diff(bx, ax), e2 = two_diff(cy, ay), e3 = two_diff(by, ay),
                e4 = two_diff(cx, ax);
  if (e1.lo == 0 && e2.lo == 0 && e3.lo == 0 && e4.lo == 0) {
    // The differences are exact doubles (53 bits), so each product is exact in binary128 (113
    // bits), and comparing two floating-point numbers is exact.
    const Binary128 l = Binary128(d1) * Binary128(d2), r = Binary128(d3) * Binary128(d4);
    return l > r ? 1 : (l < r ? -1 : 0);
  }
  ExactSum sum;
  for (const double x : {e1.hi, e1.lo})
    for (const double y : {e2.hi, e2.lo}) sum.add_product(x, y);
  for (const double x : {e3.hi, e3.lo})
    for (const double y : {e4.hi, e4.lo}) sum.add_product(-x, y);
  return sum.sign();
}

// Sign of (p - a) . ((b - a) x (c - a)): which side of the plane through a, b, c the point p is.
int orient3d(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& p) {
  const double adx = p.x - a.x, ady = p.y - a.y, adz = p.z - a.z;
  const double bdx = b.x - a.x, bdy = b.y - a.y, bdz = b.z - a.z;
  const double cdx = c.x - a.x, cdy = c.y - a.y, cdz = c.z - a.z;
  const double bdxcdy = bdx * cdy, cdxbdy = cdx * bdy;
  const double cdxady = cdx * ady, adxcdy = adx * cdy;
  const double adxbdy = adx * bdy, bdxady = bdx * ady;
  const double det = adz * (bdxcdy - cdxbdy) + bdz * (cdxady - adxcdy) + cdz * (adxbdy - bdxady);
  const double permanent = (std::fabs(bdxcdy) + std::fabs(cdxbdy)) * std::fabs(adz) +
                           (std::fabs(cdxady) + std::fabs(adxcdy)) * std::fabs(bdz) +
                           (std::fabs(adxbdy) + std::fabs(bdxady)) * std::fabs(cdz);
  const double bound = kOrient3dErrorBound * permanent;
  if (det > bound) return 1;
  if (det < -bound) return -1;
  const TwoTerm ax = two_diff(p.x, a.x), ay = two_diff(p.y, a.y), az = two_diff(p.z, a.z);
  const TwoTerm bx = two_diff(b.x, a.x), by = two_diff(b.y, a.y), bz = two_diff(b.z, a.z);
  const TwoTerm cx = two_diff(c.x, a.x), cy = two_diff(c.y, a.y), cz = two_diff(c.z, a.z);
  ExactSum sum;
  auto triple = [&sum](double sign, const TwoTerm& x, const TwoTerm& y, const TwoTerm& z) {
    for (const double xi : {x.hi, x.lo})
      for (const double yi : {y.hi, y.lo})
        for (const double zi : {z.hi, z.lo}) sum.add_product(sign * xi, yi, zi);
  };
  triple(1, az, bx, cy);
  triple(-1, az, cx, by);
  triple(1, bz, cx, ay);
  triple(-1, bz, ax, cy);
  triple(1, cz, ax, by);
  triple(-1, cz, bx, ay);
  return sum.sign();
}

// Side of the point q + (e, e^2) (e infinitesimal) of the directed edge a -> b, in the xy plane.
// The perturbed point lies on no line through two distinct points, so it is inside exactly one
// of two triangles sharing an edge, and inside no zero-area triangle. E(q') = E(q) - e (by - ay) +
// e^2 (bx - ax): when E(q) is exactly zero the first nonzero coefficient decides.
int perturbed_side(const Vec3d& a, const Vec3d& b, double qx, double qy) {
  const int s = orient2d(a.x, a.y, b.x, b.y, qx, qy);
  if (s != 0) return s;
  if (a.y != b.y) return a.y > b.y ? 1 : -1;
  if (a.x != b.x) return b.x > a.x ? 1 : -1;
  return 0;
}

}  // namespace topovox::verify_detail
