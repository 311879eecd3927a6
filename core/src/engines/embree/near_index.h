// The mesh primitives of one tile bucketed by their bounds, for the tie settlement's point
// queries ("which primitives are around this crossing?"): without it each query scans the whole
// tile, and lattice-aligned input (every vertex on a lattice line) makes that quadratic.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "pipeline/lattice.h"
#include "pipeline/tiling.h"

namespace topovox::detail::embree {

class NearIndex {
 public:
  // The index's arrays: a thread reuses one set from tile to tile (a tile's are ~100 KiB, fresh
  // pages every time otherwise).
  struct Storage {
    // n_[0] * n_[1] * n_[2] + 2 entries into items (find reads [c] and [c + 1]; the last unused)
    std::vector<uint32_t> offsets;
    std::vector<uint32_t> items;
    std::vector<uint32_t> big;
    std::vector<uint32_t> bucketed;  // build's scratch: the primitives under cells, their cells
    std::vector<std::array<int, 6>> cells;
  };
  // The index of the mesh primitives of `job` (meshes first, as in every tile; the job and
  // `storage` must outlive the index) over the job's box, built on the first query: each
  // primitive under every 4^3-voxel cell its bounds grown by `slack` meet; one that meets over 64
  // cells is a candidate of every query instead.
  NearIndex(const LatticeGeometry& g, const TileJob& job, double slack, Storage& storage)
      : g_(g), job_(job), slack_(slack), s_(storage) {}
  // The bounds of the job's primitives, in the job's order (lo xyz, hi xyz; they must outlive the
  // index), when the caller has them already: the build reads them instead of computing them.
  void use_bounds(const std::array<double, 6>* bounds) { bounds_ = bounds; }
  // Calls f(q) once for every mesh primitive q whose grown bounds may contain H (a superset of
  // those that do), in no particular order.
  template <class F>
  void for_each_candidate(const double H[3], F&& f) {
    if (!built_) build();
    size_t c = 0;
    for (int a = 2; a >= 0; --a) c = c * size_t(n_[a]) + size_t(cell(H[a], a));
    for (uint32_t i = s_.offsets[c]; i < s_.offsets[c + 1]; ++i) f(s_.items[i]);
    for (uint32_t q : s_.big) f(q);
  }

 private:
  static constexpr int kCell = 4;       // voxels per cell edge
  static constexpr uint64_t kBig = 64;  // cells beyond which a primitive is always a candidate
  int cell(double x, int a) const;
  void build();

  const LatticeGeometry& g_;
  const TileJob& job_;
  double slack_;
  Storage& s_;
  const std::array<double, 6>* bounds_ = nullptr;
  bool built_ = false;
  double origin_[3] = {0, 0, 0};
  int n_[3] = {1, 1, 1};
};

}  // namespace topovox::detail::embree
