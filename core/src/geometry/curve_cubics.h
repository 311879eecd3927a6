// Curve segments as cubics in their parameter: shared by the bounds, the lattice transform and
// the sheet engine.
#pragma once

#include <algorithm>
#include <cstddef>

#include "topovox/scene.h"

namespace topovox {

// Bounds of every segment's centre line (the cubics' extrema), world units.
Box3d curve_bounds(const Curves& curves);

// The largest radius of the curves' control points (0 for none), world units.
inline double max_radius(const Curves& curves) {
  double r = 0;
  for (size_t i = 3; i < curves.points.size(); i += 4) r = std::max(r, double(curves.points[i]));
  return r;
}

namespace detail {

// Segment `segment` of `curves` as out[axis][k] * t^k, k = 0..3, t in [0, 1], world units.
void segment_cubic(const Curves& curves, size_t segment, double out[3][4]);

inline double cubic_at(const double q[4], double t) {
  return ((q[3] * t + q[2]) * t + q[1]) * t + q[0];
}

// Splits [0, 1] at the derivative's roots: ends[0] = 0 < ... < ends[n-1] = 1, the cubic monotone
// on each piece. Returns n (2 to 4).
int monotone_pieces(const double q[4], double ends[4]);

// The cubic's range over [0, 1].
void cubic_bounds(const double q[4], double& lo, double& hi);

}  // namespace detail
}  // namespace topovox
