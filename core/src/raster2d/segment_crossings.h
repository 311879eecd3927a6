// Exact crossings of one path segment with a family of parallel lattice lines n.p = c: the
// segment as homogeneous power-basis polynomials, split into pieces monotone in n.p at the roots
// of the derivative, each level crossed found by a bracketed Newton iteration on the polynomial.
#pragma once

#include <cmath>
#include <cstdint>

#include "topovox/raster2d.h"

namespace topovox::raster2d::detail {

// x(t) = X(t) / W(t), y(t) = Y(t) / W(t), t in [0, 1]; coefficients of t^0..t^3.
struct Curve {
  int degree = 1;
  double X[4]{}, Y[4]{}, W[4]{1, 0, 0, 0};
  bool rational = false;
  Point p0, p1;  // the exact end points (the segment's own)
  bool straight = false;
  double speed = 1;  // a bound on |dp/dt| over [0, 1] (degree times the longest control leg)
};

Curve make_curve(const Segment& s);

// Control points of a segment: 2 (line), 3 (quadratic, conic) or 4 (cubic).
inline int control_point_count(const Segment& s) {
  return s.kind == SegmentKind::kLine ? 2 : s.kind == SegmentKind::kCubic ? 4 : 3;
}

// Whether every control point of the segment is the same point (no centre line to follow).
inline bool is_point(const Segment& s) {
  for (int k = 1; k < control_point_count(s); ++k)
    if (s.p[size_t(k)].x != s.p[0].x || s.p[size_t(k)].y != s.p[0].y) return false;
  return true;
}

inline double eval(const double (&c)[4], int degree, double t) {
  double v = c[degree];
  for (int i = degree - 1; i >= 0; --i) v = v * t + c[i];
  return v;
}
inline double eval_derivative(const double (&c)[4], int degree, double t) {
  double v = 0;
  for (int i = degree; i >= 1; --i) v = v * t + i * c[i];
  return v;
}

inline Point point_at(const Curve& c, double t) {
  double x = eval(c.X, c.degree, t), y = eval(c.Y, c.degree, t);
  if (c.rational) {
    const double w = eval(c.W, c.degree, t);
    x /= w;
    y /= w;
  }
  return {x, y};
}
// A direction of the curve at t (not normalized; the second derivative where the first vanishes,
// the chord where both do).
Point tangent_at(const Curve& c, double t);

// Exact sign of nx * x + ny * y - level (expansion arithmetic when it is close to zero).
int side(double nx, double ny, Point p, double level);

// One crossing of the curve with the line n.p = level_offset + k.
struct Crossing {
  int64_t k;      // the level index
  double t;       // curve parameter
  Point p;        // the crossing point
  int direction;  // +1 when n.p increases through the crossing, -1 when it decreases
  bool at_end;    // t is exactly 0 or 1 and p is the segment's exact end point
};

// Calls f(const Crossing&) for every level c = level_offset + k (k a multiple of k_step, within
// [k_min, k_max]) that the curve crosses under the perturbation rule: a point with n.p == c is
// on the side n.p > c (n's first nonzero component must be positive). A level touched by an
// extremum from the far side is crossed twice (or not at all), never once. Returns the count.
// [t_lo, t_hi] restricts the parameter range: an end strictly inside (0, 1) is classified by its
// computed point, the same way for both ranges that share it.
template <class F>
uint64_t for_each_crossing(const Curve& c, double nx, double ny, double level_offset,
                           int64_t k_step, int64_t k_min, int64_t k_max, F&& f, double t_lo = 0,
                           double t_hi = 1);

}  // namespace topovox::raster2d::detail

#include "raster2d/segment_crossings_inl.h"
