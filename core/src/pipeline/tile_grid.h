// The dense occupancy of one tile that the engines mark, extracted into sparse bricks.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "pipeline/tiling.h"
#include "topovox/voxel_set.h"

namespace topovox::detail {

// Dense occupancy of one tile in brick-major layout (brick masks exactly as in Brick).
class TileGrid {
 public:
  void reset(const TileJob& job);
  // Marks voxel (x,y,z) (global indices); ignored outside the tile.
  void mark(int64_t x, int64_t y, int64_t z) {
    size_t word;
    int bit;
    if (locate(x, y, z, word, bit)) masks_[word] |= uint64_t{1} << bit;
  }
  // ORs `bits` (bit x + 8y, as in Brick) into the layer z of the brick whose first voxel is
  // (x, y) (x and y multiples of 8, inside the tile, as z). Bits of voxels outside the tile must
  // be clear.
  void or_word(int64_t x, int64_t y, int64_t z, uint64_t bits) {
    size_t word;
    int bit;
    if (locate(x, y, z, word, bit)) masks_[word] |= bits;
  }
  // Whether voxel (x,y,z) is marked (false outside the tile).
  bool test(int64_t x, int64_t y, int64_t z) const {
    size_t word;
    int bit;
    return locate(x, y, z, word, bit) && ((masks_[word] >> bit) & 1);
  }
  // Moves the non-empty bricks out (sorted z-y-x) and leaves the grid empty.
  TileBricks extract();
  const std::array<int64_t, 3>& origin() const { return origin_; }
  const std::array<int32_t, 3>& size() const { return size_; }
  // ORs the voxelwise majority of a, b and c (reset with the same job as this grid) into this
  // grid and leaves a, b and c empty, as extract() would.
  void or_majority(TileGrid& a, TileGrid& b, TileGrid& c) {
    const size_t words = nb_[0] * nb_[1] * nb_[2] * 8;
    for (size_t i = 0; i < words; ++i) {
      const uint64_t x = a.masks_[i], y = b.masks_[i], z = c.masks_[i];
      masks_[i] |= (x & y) | (x & z) | (y & z);
      a.masks_[i] = b.masks_[i] = c.masks_[i] = 0;
    }
  }

 private:
  bool locate(int64_t x, int64_t y, int64_t z, size_t& word, int& bit) const {
    const int64_t lx = x - origin_[0], ly = y - origin_[1], lz = z - origin_[2];
    if (uint64_t(lx) >= uint64_t(size_[0]) || uint64_t(ly) >= uint64_t(size_[1]) ||
        uint64_t(lz) >= uint64_t(size_[2]))
      return false;
    const size_t brick = (size_t(lz >> 3) * nb_[1] + size_t(ly >> 3)) * nb_[0] + size_t(lx >> 3);
    word = brick * 8 + size_t(lz & 7);
    bit = int((lx & 7) + 8 * (ly & 7));
    return true;
  }

  std::array<int32_t, 3> coord_{};
  std::array<int64_t, 3> origin_{};
  std::array<int32_t, 3> size_{};
  std::array<size_t, 3> nb_{};
  std::vector<uint64_t> masks_;
};

}  // namespace topovox::detail
