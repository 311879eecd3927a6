// The triangulation of an OBJ face of more than 4 corners that is not convex: ear clipping in the
// plane of its Newell normal, so that no triangle lies outside the polygon (a fan would).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace topovox::io::detail {

// Polygons of more corners keep the fan: clipping costs O(n^2) to O(n^3) and a file is untrusted.
constexpr size_t kMaxClippedCorners = 256;

namespace polygon {

using Point = std::array<double, 2>;

inline double orient(const Point& a, const Point& b, const Point& c) {
  return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

// The corners projected onto the two axes the Newell normal is least along, in the order that
// makes the polygon counter-clockwise; empty if the normal is zero (no area).
inline std::vector<Point> projected(const float* positions, const uint32_t* corners, size_t n) {
  const auto at = [&](size_t i) { return positions + 3 * size_t(corners[i % n]); };
  std::array<double, 3> normal{0, 0, 0};
  for (size_t i = 0; i < n; ++i) {
    const float *p = at(i), *q = at(i + 1);
    for (int a = 0; a < 3; ++a) {
      const int b = (a + 1) % 3, c = (a + 2) % 3;
      normal[size_t(a)] += (double(p[b]) - q[b]) * (double(p[c]) + q[c]);
    }
  }
  int dominant = 0;
  for (int a = 1; a < 3; ++a)
    if (std::fabs(normal[size_t(a)]) > std::fabs(normal[size_t(dominant)])) dominant = a;
  if (!(std::fabs(normal[size_t(dominant)]) > 0)) return {};
  int u = (dominant + 1) % 3, v = (dominant + 2) % 3;
  if (normal[size_t(dominant)] < 0) std::swap(u, v);
  std::vector<Point> points(n);
  for (size_t i = 0; i < n; ++i) points[i] = {at(i)[u], at(i)[v]};
  return points;
}

// True if no corner turns right by more than the files' float rounding can bend a straight one
// (a relative 1e-6 of its edges, and a few float steps of the coordinates' magnitude along them):
// such polygons keep the fan they always had.
inline bool convex(const std::vector<Point>& p) {
  const size_t n = p.size();
  double magnitude = 0;
  for (const Point& x : p) magnitude = std::max({magnitude, std::fabs(x[0]), std::fabs(x[1])});
  const double rounding = 4 * std::ldexp(magnitude, -24);
  for (size_t i = 0; i < n; ++i) {
    const Point &a = p[(i + n - 1) % n], &b = p[i], &c = p[(i + 1) % n];
    const double in = std::hypot(b[0] - a[0], b[1] - a[1]),
                 out = std::hypot(c[0] - b[0], c[1] - b[1]);
    if (orient(a, b, c) < -(1e-6 * in * out + rounding * (in + out))) return false;
  }
  return true;
}

// True if segments ab and cd share a point.
inline bool touch(const Point& a, const Point& b, const Point& c, const Point& d) {
  const auto within = [](const Point& s, const Point& t, const Point& x) {
    return std::min(s[0], t[0]) <= x[0] && x[0] <= std::max(s[0], t[0]) &&
           std::min(s[1], t[1]) <= x[1] && x[1] <= std::max(s[1], t[1]);
  };
  const double o1 = orient(a, b, c), o2 = orient(a, b, d), o3 = orient(c, d, a),
               o4 = orient(c, d, b);
  if (((o1 > 0 && o2 < 0) || (o1 < 0 && o2 > 0)) && ((o3 > 0 && o4 < 0) || (o3 < 0 && o4 > 0)))
    return true;
  return (o1 == 0 && within(a, b, c)) || (o2 == 0 && within(a, b, d)) ||
         (o3 == 0 && within(c, d, a)) || (o4 == 0 && within(c, d, b));
}

// True if the boundary does not meet itself: no repeated corner, no edges crossing or touching
// but neighbours at their shared corner, no edge doubling back over the one before.
inline bool simple(const std::vector<Point>& p) {
  const size_t n = p.size();
  for (size_t i = 0; i < n; ++i) {
    const Point &a = p[i], &b = p[(i + 1) % n], &c = p[(i + 2) % n];
    if (a == b) return false;
    const bool back =
        orient(a, b, c) == 0 && (b[0] - a[0]) * (c[0] - b[0]) + (b[1] - a[1]) * (c[1] - b[1]) < 0;
    if (back) return false;
    for (size_t j = i + 2; j < n; ++j) {
      if (i == 0 && j == n - 1) continue;  // neighbours across the first corner
      if (touch(a, b, p[j], p[(j + 1) % n])) return false;
    }
  }
  return true;
}

// True if x lies in the closed counter-clockwise triangle abc.
inline bool inside(const Point& a, const Point& b, const Point& c, const Point& x) {
  return orient(a, b, x) >= 0 && orient(b, c, x) >= 0 && orient(c, a, x) >= 0;
}

// Ear clipping of the simple counter-clockwise polygon `p`: the corners (0..n-1) of n-2
// triangles in the polygon's orientation into `triangles`; false if no ear is left to clip.
inline bool clip(const std::vector<Point>& p, std::vector<uint32_t>& triangles) {
  const size_t n = p.size();
  std::vector<uint32_t> prev(n), next(n);
  for (size_t i = 0; i < n; ++i)
    prev[i] = uint32_t((i + n - 1) % n), next[i] = uint32_t((i + 1) % n);
  const auto ear = [&](uint32_t i) {
    const uint32_t a = prev[i], c = next[i];
    if (orient(p[a], p[i], p[c]) <= 0) return false;
    for (uint32_t j = next[c]; j != a; j = next[j])
      if (inside(p[a], p[i], p[c], p[j])) return false;
    return true;
  };
  triangles.clear();
  uint32_t cursor = 0;
  for (size_t left = n; left > 3; --left) {
    size_t tried = 0;
    while (tried < left && !ear(cursor)) cursor = next[cursor], ++tried;
    if (tried == left) return false;
    const uint32_t a = prev[cursor], c = next[cursor];
    triangles.insert(triangles.end(), {a, cursor, c});
    next[a] = c, prev[c] = a;
    cursor = a;
  }
  triangles.insert(triangles.end(), {prev[cursor], cursor, next[cursor]});
  return true;
}

}  // namespace polygon

// The triangles of the polygon whose n corners are the position indices `corners`, as corners
// 0..n-1 into `triangles` (3 (n - 2) of them, in the polygon's orientation), if it needs ear
// clipping; false to keep the fan from its first corner: a convex polygon, one of more than
// kMaxClippedCorners corners, and one without area or whose boundary meets itself.
inline bool clip_ears(const float* positions, const uint32_t* corners, size_t n,
                      std::vector<uint32_t>& triangles) {
  if (n < 4 || n > kMaxClippedCorners) return false;
  const std::vector<polygon::Point> p = polygon::projected(positions, corners, n);
  if (p.empty() || polygon::convex(p) || !polygon::simple(p)) return false;
  return polygon::clip(p, triangles);
}

}  // namespace topovox::io::detail
