// The image's marks while a raster is computed: a bitmap of 8x8-pixel tiles, shared (atomic ORs)
// or private to a worker thread, and optionally the last path index per pixel.
#pragma once

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace topovox::raster2d::detail {

// floor() of a coordinate as a pixel (or line) index.
inline int64_t floor_i(double v) {
  return int64_t(std::floor(v));
}

// The image's marks: a bitmap of 8x8-pixel tiles, one 64-bit word each (bit 8 * (y % 8) + x % 8),
// so that steps along a curve in x or in y mostly stay in one word; and optionally the last path
// index + 1 per pixel (atomic max). A Marks is a view: either of one shared bitmap set with atomic
// ORs, or of a bitmap private to a worker thread (plain ORs; the bitmaps are ORed together at the
// end), so the result never depends on the order work runs in.
class Marks {
 public:
  Marks(int w, int h, uint64_t* bits, bool atomic, uint32_t* index)
      : w_(w), h_(h), tiles_x_((size_t(w) + 7) / 8), bits_(bits), atomic_(atomic), index_(index) {}
  static size_t words(int w, int h) { return ((size_t(w) + 7) / 8) * ((size_t(h) + 7) / 8); }
  __attribute__((always_inline)) void mark(int64_t x, int64_t y, uint32_t path) {
    if (x < 0 || y < 0 || x >= w_ || y >= h_) return;
    uint64_t& word = bits_[size_t(y >> 3) * tiles_x_ + size_t(x >> 3)];
    const uint64_t bit = uint64_t{1} << ((y & 7) * 8 + (x & 7));
    if (!atomic_) {
      word |= bit;
    } else {
      std::atomic_ref<uint64_t> a(word);
      if (!(a.load(std::memory_order_relaxed) & bit)) a.fetch_or(bit, std::memory_order_relaxed);
    }
    if (index_) set_index(size_t(y) * size_t(w_) + size_t(x), path);
  }
  // Pixels [x0, x1] of row y.
  void mark_span(int64_t y, int64_t x0, int64_t x1, uint32_t path) {
    if (y < 0 || y >= h_) return;
    x0 = std::max<int64_t>(x0, 0);
    x1 = std::min<int64_t>(x1, w_ - 1);
    if (x0 > x1) return;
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
    if (index_)
      for (int64_t x = x0; x <= x1; ++x) set_index(size_t(y) * size_t(w_) + size_t(x), path);
  }
  // The 8 bits of row y in tile column tx (bit i: pixel 8 tx + i).
  unsigned row_bits(int y, size_t tx) const {
    return unsigned(bits_[size_t(y >> 3) * tiles_x_ + tx] >> ((y & 7) * 8)) & 0xFFu;
  }
  uint64_t tile(int y, size_t tx) const { return bits_[size_t(y >> 3) * tiles_x_ + tx]; }
  int width() const { return w_; }
  int height() const { return h_; }
  size_t tiles_x() const { return tiles_x_; }
  uint32_t index_at(int x, int y) const { return index_[size_t(y) * size_t(w_) + size_t(x)]; }

 private:
  void set_index(size_t p, uint32_t path) {
    std::atomic_ref<uint32_t> a(index_[p]);
    uint32_t cur = a.load(std::memory_order_relaxed);
    while (cur < path + 1 && !a.compare_exchange_weak(cur, path + 1, std::memory_order_relaxed)) {
    }
  }
  int w_, h_;
  size_t tiles_x_;
  uint64_t* bits_;
  bool atomic_;
  uint32_t* index_;
};

}  // namespace topovox::raster2d::detail
