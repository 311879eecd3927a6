// Exact closed segment/triangle intersection (the tunnel check and the self-intersection search of
// mesh_report): every decision is the sign of an exact predicate, the truth for the closed sets.
#pragma once

#include "topovox/geometry.h"
#include "verify/triangles.h"

namespace topovox::verify_detail {

// Closed segment [p, q] against closed segment [u, v] in the coordinate plane (a0, a1), either
// possibly a single point; the four points are known to be collinear when all four signs are 0.
bool segments_meet_2d(const Vec3d& p, const Vec3d& q, const Vec3d& u, const Vec3d& v, int a0,
                      int a1);

// Closed segment against closed triangle in the coordinate plane (a0, a1).
bool segment_meets_triangle_2d(const Vec3d& p, const Vec3d& q, const Triangle& t, int a0, int a1);

// Whether the closed segment [p, q] (p != q) meets the closed (possibly zero-area) triangle t.
// `side_p` and `side_q` are orient3d(t.v[0], t.v[1], t.v[2], p) and the same for q.
bool segment_meets_triangle(const Vec3d& p, const Vec3d& q, int side_p, int side_q,
                            const Triangle& t);

}  // namespace topovox::verify_detail
