// The dense per-tile bitmask: reset for a tile, and its non-empty bricks extracted.
#include "pipeline/tile_grid.h"

#include <cstring>

namespace topovox::detail {

void TileGrid::reset(const TileJob& job) {
  coord_ = job.coord;
  origin_ = job.origin;
  size_ = job.size;
  for (int a = 0; a < 3; ++a) nb_[a] = size_t((size_[a] + 7) / 8);
  const size_t words = nb_[0] * nb_[1] * nb_[2] * 8;
  if (masks_.size() < words) masks_.resize(words, 0);  // extract() leaves it zeroed
}

TileBricks TileGrid::extract() {
  TileBricks out;
  out.tile = coord_;
  const int32_t bx0 = int32_t(origin_[0] / 8), by0 = int32_t(origin_[1] / 8),
                bz0 = int32_t(origin_[2] / 8);
  size_t brick = 0;
  for (size_t z = 0; z < nb_[2]; ++z)
    for (size_t y = 0; y < nb_[1]; ++y)
      for (size_t x = 0; x < nb_[0]; ++x, ++brick) {
        uint64_t* m = &masks_[brick * 8];
        if ((m[0] | m[1] | m[2] | m[3] | m[4] | m[5] | m[6] | m[7]) == 0) continue;
        Brick b;
        b.coord = {bx0 + int32_t(x), by0 + int32_t(y), bz0 + int32_t(z)};
        std::memcpy(b.mask.data(), m, 64);
        std::memset(m, 0, 64);
        out.bricks.push_back(b);
      }
  return out;
}

}  // namespace topovox::detail
