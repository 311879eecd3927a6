// Families of lattice lines along which target segments line up, and exact line/triangle hits
// in double precision (used to settle ties that the float ray tracer can only approximate).
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "exact/ties.h"
#include "topovox/geometry.h"
#include "topovox/targets.h"

namespace topovox::detail {

// A family of parallel lines. Coordinates are named (a, b, w): w is the axis the lines advance
// along by one per unit of ray parameter (direction component 1), a and b the other two.
// A line is named by its integer coordinates (ia, ib) at the tile's first w-plane W0; along an
// axis marked centred it sits half a voxel further: crosshair lines pass through voxel centres
// (ia + 0.5, ib + 0.5), edge and diagonal lines through lattice points (ia, ib), face-diagonal
// lines of the tunnel-free targets through edge midpoints (ia, ib + 0.5) at integer w.
// Every unit piece [k, k+1] in w of a line is one target segment of one voxel (or, for `four`,
// the edge shared by four voxels).
struct LineFamily {
  int w, a, b;                // axes
  int da, db;                 // direction components along a and b (-1, 0, 1)
  bool centred_a, centred_b;  // half a voxel off the lattice along a (b)
  int stride;                 // 2: only lines through all-even lattice points (single-diagonal)
  bool four;                  // a hit marks the four voxels around the line (edges target)

  double offset(int axis) const { return (axis == a ? centred_a : centred_b) ? 0.5 : 0.0; }
  bool through_centres() const { return da == 0 && db == 0 && centred_a && centred_b; }

  void direction(double d[3]) const {
    d[w] = 1;
    d[a] = da;
    d[b] = db;
  }
  // Voxel index along a (and b) of the piece k of line ia (ia at plane W0).
  int64_t voxel_a(int64_t ia, int64_t k, int64_t W0) const {
    return ia + da * (k - W0) + (da < 0 ? -1 : 0);
  }
  int64_t voxel_b(int64_t ib, int64_t k, int64_t W0) const {
    return ib + db * (k - W0) + (db < 0 ? -1 : 0);
  }
  // The point of line (ia, ib) on the plane w = W0, in xyz.
  void point(int64_t ia, int64_t ib, int64_t W0, double p[3]) const {
    p[a] = double(ia) + offset(a);
    p[b] = double(ib) + offset(b);
    p[w] = double(W0);
  }
};

std::vector<LineFamily> line_families(Target target);

// The piece of a crossing at lattice coordinate w (along a line of direction D) of a surface with
// normal n, for primitives decided in floating point (analytic and user primitives): floor(w),
// and within rounding of a piece end k the perturbation's tie rule: the later piece iff
// s(n) * (n.D) > 0, s(n) the sign of n's first component that is not negligible.
inline PieceRange shape_piece(double w, const Vec3d& n, const double D[3]) {
  const double r = std::nearbyint(w);
  if (std::fabs(w - r) > 1e-9 * (1 + std::fabs(w))) {
    const int64_t k = int64_t(std::floor(w));
    return {k, k};
  }
  const double scale = std::fabs(n.x) + std::fabs(n.y) + std::fabs(n.z);
  double first = 0;
  for (int i = 0; i < 3 && first == 0; ++i)
    if (std::fabs(n[i]) > 1e-9 * scale) first = n[i];
  const double nd = n.x * D[0] + n.y * D[1] + n.z * D[2];
  const int64_t k = int64_t(r);
  return first * nd > 0 ? PieceRange{k, k} : PieceRange{k - 1, k - 1};
}

enum class Hit { kParallel, kOutside, kBoundary, kInside };

// Intersection of the line P + s*D with the plane of triangle (p0, p1, p2), all in lattice
// coordinates (double): sets s and the unnormalized normal n, and says where the point lies
// relative to the triangle (boundary within a relative tolerance). kParallel: no plane hit.
Hit line_triangle(const double P[3], const double D[3], const double p0[3], const double p1[3],
                  const double p2[3], double& s, double n[3]);

// Exact predicates on the double lattice geometry (expansion arithmetic, see exact/expansion.h). X
// and D must be exact (lattice points and directions with components in {-1, 0, 1}).

// Where the line X + t*D crosses the plane of triangle (p0, p1, p2): sign of t (-1, 0, +1), or 2
// when the line is parallel to the plane.
int crossing_side(const double p0[3], const double p1[3], const double p2[3], const double X[3],
                  const double D[3]);

// Whether the line X + t*D meets triangle (p0, p1, p2) after the input is shifted by the
// infinitesimal d = (e, e^2, e^3) of the paper's perturbation: the line's projection along D is
// tested against the triangle's edges, and an edge through the point exactly is decided by the
// first nonzero power of e. A line parallel to the plane never meets the shifted triangle.
bool perturbed_line_meets_triangle(const double X[3], const double D[3], const double p0[3],
                                   const double p1[3], const double p2[3]);

// The pieces an exact tie at piece end k on direction D gives when the triangle owns it: the
// later piece iff s(n) * (n.D) > 0, s(n) the sign of n's first nonzero component (exact signs).
PieceRange exact_tie_pieces(int64_t k, const double p0[3], const double p1[3], const double p2[3],
                            const double D[3]);

}  // namespace topovox::detail
