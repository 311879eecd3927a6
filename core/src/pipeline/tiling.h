// Tiles: the job of one tile (its voxels and the primitives that meet it) and the binning of
// primitives into the tiles their bounds meet.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "pipeline/lattice.h"
#include "topovox/grid.h"

namespace topovox::detail {

struct TileJob {
  std::array<int32_t, 3> coord{};        // tile index
  std::array<int64_t, 3> origin{};       // first voxel of the tile
  std::array<int32_t, 3> size{};         // voxels of the tile inside the grid (<= tile_size)
  std::span<const uint32_t> primitives;  // primitives whose bounds meet the tile (+ epsilon)
};

// The job of tile `coord` with no primitives (the solid pass's tiles that no primitive meets).
TileJob tile_job(const std::array<int32_t, 3>& coord, const Grid& grid, int tile_size);

// Primitives binned into the tiles their bounds meet, tiles in deterministic z-y-x order.
struct TileBins {
  std::vector<std::array<int32_t, 3>> tiles;
  std::vector<uint64_t> offsets;  // tiles.size() + 1 entries into prims
  std::vector<uint32_t> prims;
  size_t size() const { return tiles.size(); }
  // The job of tile t of the bins, with its primitives.
  TileJob job(size_t t, const Grid& grid, int tile_size) const;
};

// Margin by which primitive bounds are grown for binning and culling: a primitive that merely
// touches a tile boundary can still own a voxel inside it through the tie rule.
inline constexpr double kBinMargin = 1.0 / 64;

// Bins all primitives into tiles. Checks the binning's memory against `budget` before
// allocating it (Error kResourceExhausted).
TileBins bin_primitives(const LatticeGeometry& g, const Grid& grid, int tile_size, uint64_t budget);

}  // namespace topovox::detail
