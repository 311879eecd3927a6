// The candidates of the attribute pass near one tile: which neighbouring tiles' bins can matter,
// and the pass's primitives gathered from them.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "attributes/tile_attributes.h"

namespace topovox::detail {

// Which primitives a gather has met: primitive p was met in this gather if seen[p] == stamp (a
// new stamp per gather, so nothing is cleared between tiles).
struct SeenPrimitives {
  std::vector<uint32_t> seen;
  uint32_t stamp = 0;
  void next(size_t primitives) {
    if (seen.size() < primitives) seen.resize(primitives, 0);
    if (++stamp == 0) std::fill(seen.begin(), seen.end(), 0), stamp = 1;
  }
  bool first_time(uint32_t p) {
    if (seen[p] == stamp) return false;
    seen[p] = stamp;
    return true;
  }
};

// Every primitive's lattice bounds in float, rounded outward (lo x, y, z, hi x, y, z): what the
// gather tests, one read per primitive instead of its vertices'. With surface bins, also each
// binned entry's box in the bins' order: a tile reads its neighbours' bins through, and most of
// those primitives are far from it, so the boxes are read in sequence, not from all over the mesh.
struct PrimitiveBoxes {
  std::vector<std::array<float, 6>> boxes;
  std::vector<std::array<float, 6>> binned;  // per entry of bins->prims
  PrimitiveBoxes(const LatticeGeometry& g, const TileBins* bins);
  uint64_t bytes() const { return (boxes.size() + binned.size()) * sizeof(boxes[0]); }
};

// Which of the 26 neighbouring tiles (index (dz + 1) * 9 + (dy + 1) * 3 + dx + 1; 13 is the tile)
// can hold a primitive within one voxel of a set voxel's centre that is not in the tile's own bin.
std::array<bool, 27> neighbours_in_reach(const TileJob& tile, const TileBricks& bricks);

// The pass's primitives whose bounds come within `radius` (at most 1) of a voxel centre of the
// tile, each once, from the bins `needed` marks (or the neighbouring solid columns).
void gather(const AttributePassInput& in, const PrimitiveBoxes& boxes, const TileJob& tile,
            const std::array<bool, 27>& needed, double radius, SeenPrimitives& seen,
            std::vector<uint32_t>& ids);

}  // namespace topovox::detail
