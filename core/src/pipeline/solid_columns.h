// Solid columns: primitives binned into columns of tiles along an axis, and the tiles of a solid
// pass (the center target, fill) that they give, one layer at a time.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "pipeline/lattice.h"
#include "topovox/grid.h"
#include "topovox/voxelize.h"

namespace topovox::detail {

// The center target needs tiles that no primitive touches (the inside of a big solid) and, for
// every tile, the crossings below it on its lines. Both come from primitives binned into columns
// of tiles along an axis w: a column is a pair of tile coordinates (a, b) on the other two axes
// (a < b), and holds every primitive whose bounds (+ kBinMargin) meet it, at any w, even outside
// the grid along w.
struct ColumnBins {
  int w = 2, a = 0, b = 1;
  std::vector<std::array<int32_t, 2>> columns;  // (tile a, tile b), sorted by b, then a
  std::vector<int32_t> first, last;  // tile range along w spanned by the column's primitives
  std::vector<uint64_t> offsets;     // columns.size() + 1 entries into prims
  std::vector<uint32_t> prims;       // ascending within a column
  // Index of column (ta, tb), or -1 when no primitive meets it.
  int64_t find(int32_t ta, int32_t tb) const;
  uint64_t bytes() const;
};

// What a column holds beside its primitives: its coordinates, tile range and offset.
inline constexpr uint64_t kColumnBytes =
    2 * sizeof(int32_t) + 2 * sizeof(int32_t) + sizeof(uint64_t);

// The tiles of a solid pass: along z only, or (vote) along all three axes. A tile belongs to the
// pass iff it lies between the first and last tile of some column that contains it. Tiles are
// produced one layer (tile z) at a time, never as a dense list of the grid's tiles.
class SolidTiles {
 public:
  // Checks the binning's memory against `budget` before allocating it (Error
  // kResourceExhausted), and `cancel` (may be null) as it goes.
  SolidTiles(const LatticeGeometry& g, const Grid& grid, int tile_size, bool vote, uint64_t budget,
             const CancelToken* cancel);
  int32_t layers() const { return layers_; }
  // Appends the pass's tiles of layer z, sorted by y, then x, without duplicates.
  void layer(int32_t z, std::vector<std::array<int32_t, 3>>& out) const;
  const ColumnBins& axis(int w) const { return axes_[size_t(w)]; }
  bool vote() const { return vote_; }
  uint64_t bytes() const;

 private:
  std::array<ColumnBins, 3> axes_;
  bool vote_;
  int32_t layers_;
};

}  // namespace topovox::detail
