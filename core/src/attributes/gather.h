// The candidates of the attribute pass near one tile: which neighbouring tiles' bins can matter,
// and the pass's primitives gathered from them.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "attributes/tile_attributes.h"

namespace topovox::detail {

// Which primitives a gather has met: one bit per primitive (a mesh of a million primitives in
// 125 KB, so the test stays in cache), cleared after each gather by the ids it collected.
struct SeenPrimitives {
  std::vector<uint64_t> bits;
  void next(size_t primitives) {
    if (bits.size() < (primitives + 63) / 64) bits.resize((primitives + 63) / 64, 0);
  }
  bool first_time(uint32_t p) {
    uint64_t& word = bits[p >> 6];
    const uint64_t bit = uint64_t{1} << (p & 63);
    if (word & bit) return false;
    word |= bit;
    return true;
  }
  // Every bit set since the last clear is one of `met` (what first_time returned true for).
  void clear(const std::vector<uint32_t>& met) {
    for (uint32_t p : met) bits[p >> 6] = 0;
  }
};

// The primitives' lattice bounds in float, rounded outward (lo x, y, z, hi x, y, z): what the
// gather tests, one read per primitive instead of its vertices'. With surface bins, each binned
// entry's box in the bins' order (a tile reads its neighbours' bins through, and most of those
// primitives are far from it, so the boxes are read in sequence, not from all over the mesh);
// without, each primitive's (the solid columns' entries name them).
struct PrimitiveBoxes {
  std::vector<std::array<float, 6>> boxes;   // per primitive, without surface bins
  std::vector<std::array<float, 6>> binned;  // per entry of bins->prims, with surface bins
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
