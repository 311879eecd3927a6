// Tiles: the job of one tile (its voxels and the primitives that meet it) and the binning of
// primitives into the tiles they meet.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "pipeline/lattice.h"
#include "pipeline/primitive_tiles.h"
#include "topovox/grid.h"
#include "topovox/voxelize.h"

namespace topovox::detail {

struct TileJob {
  std::array<int32_t, 3> coord{};        // tile index
  std::array<int64_t, 3> origin{};       // first voxel of the tile
  std::array<int32_t, 3> size{};         // voxels of the tile inside the grid (<= tile_size)
  std::span<const uint32_t> primitives;  // primitives that may meet the tile (+ kBinMargin)
};

// The job of tile `coord` with no primitives (the solid pass's tiles that no primitive meets).
TileJob tile_job(const std::array<int32_t, 3>& coord, const Grid& grid, int tile_size);

// Primitives binned into the tiles they meet (for_each_primitive_tile), tiles in deterministic
// z-y-x order, primitives ascending within a tile.
struct TileBins {
  std::vector<std::array<int32_t, 3>> tiles;
  std::vector<uint64_t> offsets;  // tiles.size() + 1 entries into prims
  std::vector<uint32_t> prims;
  size_t size() const { return tiles.size(); }
  // The job of tile t of the bins, with its primitives.
  TileJob job(size_t t, const Grid& grid, int tile_size) const;
  // What the bins hold.
  uint64_t bytes() const;
};

// Bins all primitives into tiles. Counts the (tile, primitive) pairs first and checks the
// binning's peak memory against `budget` before allocating anything that grows with them
// (Error kResourceExhausted naming memory_budget). Checks `cancel` (may be null) as it goes.
TileBins bin_primitives(const LatticeGeometry& g, const Grid& grid, int tile_size, uint64_t budget,
                        const CancelToken* cancel);

}  // namespace topovox::detail
