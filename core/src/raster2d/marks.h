// The image's marks while a raster is computed: a bitmap of 8x8-pixel tiles, shared (atomic ORs)
// or private to a worker thread; or, in the path-index pass, the last path per listed pixel.
#pragma once

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace topovox::raster2d::detail {

// floor() of a coordinate as a pixel (or line) index, saturated to +-2^62 (NaN to -2^62): past
// validation coordinates are within 2^26 of the image, but no conversion may overflow, and the
// saturated value is outside every image and level range.
inline int64_t floor_i(double v) {
  constexpr double kLimit = 4611686018427387904.0;  // 2^62
  if (!(v > -kLimit)) return -(int64_t{1} << 62);
  if (v >= kLimit) return int64_t{1} << 62;
  return int64_t(std::floor(v));
}

// Where each marked pixel sits in the sorted pixel list (rows top down, x ascending): the rank of
// the first pixel of every 64-pixel block of every row, so that a pixel's rank is its block's plus
// the marked pixels left of it in the block (at most 8 popcounts). width * height / 8 bytes.
class PixelRanks {
 public:
  PixelRanks() = default;
  PixelRanks(int w, int h) : blocks_x_((size_t(w) + 63) / 64), block_rank_(blocks_x_ * size_t(h)) {}
  static size_t bytes(int w, int h) { return (size_t(w) + 63) / 64 * size_t(h) * sizeof(uint64_t); }
  uint64_t& block(int64_t y, int64_t bx) { return block_rank_[size_t(y) * blocks_x_ + size_t(bx)]; }
  uint64_t block(int64_t y, int64_t bx) const {
    return block_rank_[size_t(y) * blocks_x_ + size_t(bx)];
  }
  size_t blocks_x() const { return blocks_x_; }

 private:
  size_t blocks_x_ = 0;
  std::vector<uint64_t> block_rank_;
};

// The image's marks: a bitmap of 8x8-pixel tiles, one 64-bit word each (bit 8 * (y % 8) + x % 8),
// so that steps along a curve in x or in y mostly stay in one word. A Marks is a view: of one
// shared bitmap set with atomic ORs, or of a bitmap private to a worker thread (plain ORs; the
// bitmaps are ORed together at the end), so the result never depends on the order work runs in.
// In the path-index pass (index_view) it reads the finished bitmap and records instead, for
// every pixel it is asked to mark, the largest path index + 1 into that pixel's slot of the
// sorted pixel list (atomic max): the same marking code run twice, with no per-pixel image.
class Marks {
 public:
  Marks(int w, int h, uint64_t* bits, bool atomic)
      : w_(w), h_(h), tiles_x_((size_t(w) + 7) / 8), bits_(bits), atomic_(atomic) {}
  static Marks index_view(int w, int h, const uint64_t* bits, const PixelRanks* ranks,
                          uint32_t* path_of_pixel) {
    Marks m(w, h, const_cast<uint64_t*>(bits), false);
    m.ranks_ = ranks;
    m.path_of_pixel_ = path_of_pixel;
    return m;
  }
  static size_t words(int w, int h) { return ((size_t(w) + 7) / 8) * ((size_t(h) + 7) / 8); }
  __attribute__((always_inline)) void mark(int64_t x, int64_t y, uint32_t path) {
    if (x < 0 || y < 0 || x >= w_ || y >= h_) return;
    if (ranks_) [[unlikely]] {
      set_path(rank(x, y), path);
      return;
    }
    uint64_t& word = bits_[size_t(y >> 3) * tiles_x_ + size_t(x >> 3)];
    const uint64_t bit = uint64_t{1} << ((y & 7) * 8 + (x & 7));
    if (!atomic_) {
      word |= bit;
    } else {
      std::atomic_ref<uint64_t> a(word);
      if (!(a.load(std::memory_order_relaxed) & bit)) a.fetch_or(bit, std::memory_order_relaxed);
    }
  }
  // Pixels [x0, x1] of row y.
  void mark_span(int64_t y, int64_t x0, int64_t x1, uint32_t path) {
    if (y < 0 || y >= h_) return;
    x0 = std::max<int64_t>(x0, 0);
    x1 = std::min<int64_t>(x1, w_ - 1);
    if (x0 > x1) return;
    if (ranks_) {
      // Every pixel of the span is marked in the finished bitmap: their ranks are consecutive.
      const uint64_t r0 = rank(x0, y);
      for (int64_t x = x0; x <= x1; ++x) set_path(r0 + uint64_t(x - x0), path);
      return;
    }
    uint64_t* row = &bits_[size_t(y >> 3) * tiles_x_];
    const int shift = int(y & 7) * 8;
    for (int64_t tx = x0 >> 3; tx <= x1 >> 3; ++tx) {
      const int64_t lo = std::max(x0, tx * 8) - tx * 8, hi = std::min(x1, tx * 8 + 7) - tx * 8;
      const uint64_t m = (((uint64_t{1} << (hi + 1)) - 1) & ~((uint64_t{1} << lo) - 1)) << shift;
      if (atomic_)
        std::atomic_ref<uint64_t>(row[tx]).fetch_or(m, std::memory_order_relaxed);
      else
        row[tx] |= m;
    }
  }
  // The 8 bits of row y in tile column tx (bit i: pixel 8 tx + i).
  unsigned row_bits(int64_t y, size_t tx) const {
    return unsigned(bits_[size_t(y >> 3) * tiles_x_ + tx] >> ((y & 7) * 8)) & 0xFFu;
  }
  uint64_t tile(int64_t y, size_t tx) const { return bits_[size_t(y >> 3) * tiles_x_ + tx]; }
  int width() const { return w_; }
  int height() const { return h_; }
  size_t tiles_x() const { return tiles_x_; }

 private:
  // The rank of marked pixel (x, y) in the sorted list: its 64-pixel block's rank plus the
  // marked pixels before it in the block.
  uint64_t rank(int64_t x, int64_t y) const {
    uint64_t r = ranks_->block(y, x >> 6);
    for (int64_t tx = (x >> 6) * 8; tx < x >> 3; ++tx)
      r += unsigned(std::popcount(row_bits(y, size_t(tx))));
    return r + unsigned(std::popcount(row_bits(y, size_t(x >> 3)) & ((1u << (x & 7)) - 1)));
  }
  // The slot keeps the largest path that marks its pixel (slots start at 0, the first path: every
  // listed pixel is marked by some path, so each slot ends as its last path).
  void set_path(uint64_t rank, uint32_t path) {
    std::atomic_ref<uint32_t> a(path_of_pixel_[rank]);
    uint32_t cur = a.load(std::memory_order_relaxed);
    while (cur < path && !a.compare_exchange_weak(cur, path, std::memory_order_relaxed)) {
    }
  }
  int w_, h_;
  size_t tiles_x_;
  uint64_t* bits_;
  bool atomic_;
  const PixelRanks* ranks_ = nullptr;
  uint32_t* path_of_pixel_ = nullptr;
};

}  // namespace topovox::raster2d::detail
