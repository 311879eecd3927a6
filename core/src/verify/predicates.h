// Exact orientation predicates of the judge (verify): orient2d and orient3d (declared in
// topovox/verify.h for tests), and the side of a perturbed point of an edge.
#pragma once

#include "topovox/geometry.h"
#include "topovox/verify.h"

namespace topovox::verify_detail {

// Side of the point q + (e, e^2) (e infinitesimal) of the directed edge a -> b, in the xy plane.
// The perturbed point lies on no line through two distinct points, so it is inside exactly one
// of two triangles sharing an edge, and inside no zero-area triangle. E(q') = E(q) - e (by - ay) +
// e^2 (bx - ax): when E(q) is exactly zero the first nonzero coefficient decides.
int perturbed_side(const Vec3d& a, const Vec3d& b, double qx, double qy);

}  // namespace topovox::verify_detail
