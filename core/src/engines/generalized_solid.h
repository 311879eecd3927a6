// The generalized solid (--inside generalized): voxel centres where the generalized winding number
// of the pass's meshes (plus the windings of its closed analytic shapes) is at least 1/2 in
// magnitude, decided along the z lines of a tile from the exact crossings the center engine finds.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "engines/engine.h"
#include "geometry/boundary.h"
#include "topovox/winding.h"

namespace topovox::detail {

// One crossing of a line with the geometry: from voxel k (local) on, the winding changes by s.
// `shape`: the crossing is of an analytic or user primitive (closed: its winding is exact).
struct Crossing {
  uint32_t line;
  int32_t k;
  int16_t s;          // +1 or -1
  int16_t shape = 0;  // 12 bytes with it, as the winding rule's crossings were before it
};

class GeneralizedSolid {
 public:
  // Above this many boundary edges w is taken from the tree, below from the boundary (see fill).
  static constexpr size_t kBoundaryEvaluationLimit = 256;

  // The pass's boundary and, when it has more than kBoundaryEvaluationLimit edges, the winding
  // number tree over its triangles and quads (as Embree splits them), in lattice space; refuses
  // over `budget` (Error kResourceExhausted) before allocating.
  GeneralizedSolid(const LatticeGeometry& g, uint64_t budget, const CancelToken* cancel);
  // Whether the meshes form a closed 2-cycle (no boundary edge): then w equals the z winding
  // everywhere off the surface and the tile is filled from the crossings alone, exactly as the
  // winding rule does.
  bool closed() const { return boundary_.empty(); }
  size_t boundary_edges() const { return boundary_.size(); }  // what --inside auto reports
  uint64_t bytes() const;
  // Worst-case bytes for a pass of `triangles` triangles (quads counted twice).
  static uint64_t bytes_for(uint64_t triangles);

  // Marks the voxels of the tile whose centres are inside, given every crossing of the tile's z
  // lines (k = 0 for those below the tile). Along a line the crossings split the tile into runs
  // of voxels between surface crossings; off the surface w is harmonic, so within a run it
  // varies smoothly (on a closed mesh it is constant). Each run is decided at its two end voxels
  // and bisected only where their decisions disagree: a run whose value rises above 1/2 and
  // falls back inside it (possible only near the boundary of an open mesh) is missed.
  //
  // w at a centre q: with few boundary edges, exactly, as k(q) - sum over boundary edges a -> b
  // of the winding of the triangle (b, a, q + z) seen from q. (The vertical strips above the
  // boundary edges close the mesh, with a cap at infinity that subtends nothing; the closed
  // surface's winding at q is the z winding k(q), counted from below, which no strip meets.)
  // That is continuous across the faces, so the perturbation's side decides centres on them.
  // Otherwise from the tree (topovox/winding.h, beta 2, order 2), plus the shapes' windings, a
  // centre on a face taking the exact winding's decision.
  // Lines whose crossings all lie below the tile are taken in blocks (a box of voxels no surface
  // crosses): decided at the box's 8 corners, split in four where those disagree.
  void fill(const TileJob& job, std::vector<Crossing>& crossings, TileGrid& out,
            TileCounters& counters, const CancelToken* cancel) const;

  // Whether centre q (lattice space) is inside, in a run of z winding `winding` of which
  // `shape_winding` comes from analytic and user primitives.
  struct Evaluator {
    const std::vector<BoundaryEdge>* boundary;
    const WindingNumber* field;
    bool inside(const double q[3], int64_t winding, int64_t shape_winding) const;
    // w at q; false (w unset) on a face, where the tree's value is not defined.
    bool value(const double q[3], int64_t winding, int64_t shape_winding, double& w) const;
  };

 private:
  std::vector<BoundaryEdge> boundary_;
  std::optional<WindingNumber> field_;  // only above kBoundaryEvaluationLimit boundary edges
};

}  // namespace topovox::detail
