// The tiles of a voxelize job in z-y-x order: each pass's tiles (the tiles its primitives are
// binned into and, for a solid pass, the tiles between geometry along the centre lines) merged
// into one stream, so each tile is computed once with every pass that has it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "pipeline/solid_columns.h"
#include "pipeline/tiling.h"
#include "topovox/voxelize.h"

namespace topovox::detail {

// A job has at most two passes: a scene's surface part and its 1D part.
inline constexpr size_t kMaxPasses = 2;

// One pass's share of a tile of the stream.
struct PassTile {
  bool present = false;  // the tile is one of the pass's tiles
  int64_t bin = -1;      // its index in the pass's bins, or -1: no primitive of the pass meets it
};

struct TileRef {
  std::array<int32_t, 3> coord{};
  std::array<PassTile, kMaxPasses> passes{};
};

// One pass's tiles in z-y-x order: its bins, merged with its solid tiles when it has a solid
// pass, those one layer (tile z) at a time (never a dense list of the grid's tiles). `bins` and
// `solid` must outlive the cursor.
class PassTileCursor {
 public:
  PassTileCursor(const TileBins& bins, const SolidTiles* solid) : bins_(&bins), solid_(solid) {}
  // The pass's next tile (its coordinate and bin index, -1 for none); false at the end.
  bool peek(std::array<int32_t, 3>& coord, int64_t& bin);
  // Moves past the tile peek() returned.
  void advance();

 private:
  struct LayerTile {
    std::array<int32_t, 3> coord;
    int64_t bin;
  };
  // The solid tiles of layer z merged with the bins of that layer, sorted by y, then x.
  void fill_layer(int32_t z);

  const TileBins* bins_;
  const SolidTiles* solid_;
  size_t bin_next_ = 0;
  std::vector<LayerTile> layer_;
  size_t layer_next_ = 0;
  int32_t next_layer_ = 0;
};

// The union of the passes' tiles in z-y-x order.
class TileStream {
 public:
  explicit TileStream(std::vector<PassTileCursor> passes) : passes_(std::move(passes)) {}
  // The next tile and every pass's share of it; false at the end.
  bool next(TileRef& ref);
  // How many tiles the stream holds (it walks a copy of the stream, checking `cancel`, which may
  // be null).
  size_t count(const CancelToken* cancel) const;

 private:
  std::vector<PassTileCursor> passes_;
};

}  // namespace topovox::detail
