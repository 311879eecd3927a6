// Exact closed segment/triangle intersection (the tunnel check and the self-intersection search of
// mesh_report): every decision is the sign of an exact predicate, the truth for the closed sets.
#pragma once

#include "topovox/geometry.h"

namespace topovox::verify_detail {

// The triangles are given by their corners (a, b, c): the tests need nothing else of them.

// Closed segment against the closed triangle (a, b, c) in the coordinate plane (a0, a1).
bool segment_meets_triangle_2d(const Vec3d& p, const Vec3d& q, const Vec3d& a, const Vec3d& b,
                               const Vec3d& c, int a0, int a1);

// Whether the closed segment [p, q] (p != q) meets the closed (possibly zero-area) triangle
// (a, b, c). `side_p` and `side_q` are orient3d(a, b, c, p) and the same for q.
bool segment_meets_triangle(const Vec3d& p, const Vec3d& q, int side_p, int side_q, const Vec3d& a,
                            const Vec3d& b, const Vec3d& c);

}  // namespace topovox::verify_detail
