// The .png preview's pictures (export_png_render.h): the three-quarter view cast pixel by pixel
// from the bricks in parallel bands of rows, flat-shaded, and the slice picture.
//
// Screen coordinates in lattice units: a = y - x across and b = 2z - x - y up are constant along a
// line of sight, t = x + y + z grows towards the camera. Voxel (i,j,k) covers the hexagon
// |a - (j - i)| <= 1, |a - (j - i)| + |b - (2k - i - j)| <= 2, and so do all voxels (i,j,k) +
// n (1,1,1): a voxel column. A line of sight meets the three columns whose hexagons contain its
// point, and sees the occupied voxel of those with the largest i + j + k (no two voxels it meets
// share that sum): the face of it whose third of the hexagon holds the point, an exposed face,
// since the next voxel on the line is nearer and empty. A face point at (u, v) in the unit square
// of voxel (i,j,k)'s face has depth i + j + k + 1 + u + v. Bricks differing by n (1,1,1) likewise
// cover one hexagon 8 times larger: a brick column.
#include "export_png_render.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <optional>

#include "export_formats.h"

namespace topovox::io::detail {

namespace {

constexpr double kMarginFraction = 0.04;  // of the image size, on every side
constexpr double kJitterBelow = 2.0;      // pixels per voxel edge below which samples jitter
constexpr double kJitter = 0.5;           // by up to this many pixels: anywhere in the pixel
constexpr uint8_t kBackground[3] = {238, 240, 243};
constexpr double kBase[3] = {0.93, 0.62, 0.33};  // the view's colour without voxel colours
constexpr uint32_t kBaseRgba8 = 0xFF549EEDu;     // kBase as RGBA8, for the slice picture
// A band's table of column tops stays about this small (in cache), else the view walks bricks.
constexpr size_t kBandTableBytes = 512 << 10;

// A face kind as a parallelogram in pixel space: corner offset from the projection of the voxel's
// min corner and the inverse of its edge vectors a and b (u along a, v along b).
struct FaceShape {
  double corner_x, corner_y;
  double inv00, inv01, inv10, inv11;
};

FaceShape make_face(double cx, double cy, double ax, double ay, double bx, double by) {
  const double det = ax * by - ay * bx;
  return {cx, cy, by / det, -bx / det, -ay / det, ax / det};
}

// Extents of the voxels in the screen plane, in lattice units along the screen axes: voxel (i,j,k)
// covers a = j - i in [a - 1, a + 1] (times 1/sqrt(2)) across and b = 2k - i - j in [b - 2, b + 2]
// (times 1/sqrt(6)) up. Fitting these, not the occupied box's corners, fills the image.
struct ScreenBounds {
  int64_t min_a = INT64_MAX, max_a = INT64_MIN, min_b = INT64_MAX, max_b = INT64_MIN;
};

int64_t brick_depth(const Brick& b) {  // towards the camera: bx + by + bz
  return int64_t{b.coord.x} + b.coord.y + b.coord.z;
}

// Brick-level bounds of a and b: a brick's voxels have a in [a0 - 7, a0 + 7] and b in
// [b0 - 14, b0 + 14] around these (8 times the brick's column).
int64_t brick_a(const Brick& b) {
  return 8 * (int64_t{b.coord.y} - b.coord.x);
}
int64_t brick_b(const Brick& b) {
  return 8 * (2 * int64_t{b.coord.z} - b.coord.x - b.coord.y);
}

// The three voxel columns (ca, cb) = (j - i, 2k - i - j) a line of sight through (a, b) meets.
// Column centres form a triangular lattice, (ca, cb) = (m + n, m - n) for integers m and n, and a
// point lies in the hexagons of the corners of the lattice triangle around it. A point exactly on
// a triangle's edge (a projected voxel edge) also touches a fourth hexagon, left out here: such a
// sample shows one of the two faces meeting there, which one the rounding decides.
struct LineColumns {
  int64_t ca[3], cb[3];
};

LineColumns line_columns(double a, double b) {
  const double m = 0.5 * (a + b), n = 0.5 * (a - b);
  const double m0 = std::floor(m), n0 = std::floor(n);
  const int64_t im = int64_t(m0), in = int64_t(n0);
  // Corners (m0 + 1, n0) and (m0, n0 + 1), and (m0, n0) below the diagonal, else (m0+1, n0+1).
  const int64_t far = (m - m0) + (n - n0) >= 1 ? 2 : 0;
  return {{im + in + 1, im + in + 1, im + in + far}, {im - in + 1, im - in - 1, im - in}};
}

// Voxel (i,j,k) of column (ca, cb) with i + j + k = t.
std::array<int64_t, 3> column_voxel(int64_t ca, int64_t cb, int64_t t) {
  const int64_t half = (ca + cb) / 2;  // k - i
  const int64_t i = (t - ca - half) / 3;
  return {i, i + ca, i + half};
}

// The voxels of a brick that have an occupied voxel n (1,1,1) (n >= 1) nearer in the same brick:
// all but the nearest of each voxel column's voxels in the brick. From the top plane down, a voxel
// is shadowed when its (+1,+1,+1) neighbour is occupied or shadowed.
std::array<uint64_t, 8> shadowed_in_brick(const Brick& b) {
  static constexpr uint64_t kBelowSeven = 0x007F7F7F7F7F7F7Full;  // local x and y below 7
  std::array<uint64_t, 8> s{};
  for (size_t lz = 7; lz-- > 0;) s[lz] = ((b.mask[lz + 1] | s[lz + 1]) >> 9) & kBelowSeven;
  return s;
}

// The set's non-empty bricks by brick column, each column's front to back, and a table from
// column to its first brick. Brick coordinates must lie within +-2^30 (the key holds y - x and
// z - y in 32 bits each). Memory: 16 bytes per brick and at most 16 per column.
class BrickColumns {
 public:
  struct Entry {
    uint64_t column;
    const Brick* brick;
  };

  explicit BrickColumns(const std::vector<const Brick*>& bricks) {
    entries_.reserve(bricks.size());
    for (const Brick* b : bricks) entries_.push_back({key(b->coord), b});
    // Within a column a larger x is a nearer brick.
    tbb::parallel_sort(entries_.begin(), entries_.end(), [](const Entry& p, const Entry& q) {
      return p.column != q.column ? p.column < q.column : p.brick->coord.x > q.brick->coord.x;
    });
    size_t columns = 0;
    for (size_t n = 0; n < entries_.size(); ++n)
      columns += n == 0 || entries_[n].column != entries_[n - 1].column;
    size_t capacity = 16;
    while (capacity < 2 * columns) capacity *= 2;
    mask_ = capacity - 1;
    shift_ = 64 - std::countr_zero(capacity);
    first_.assign(capacity, kNone);
    for (size_t n = 0; n < entries_.size(); ++n) {
      if (n > 0 && entries_[n].column == entries_[n - 1].column) continue;
      size_t slot = home(entries_[n].column);
      while (first_[slot] != kNone) slot = (slot + 1) & mask_;
      first_[slot] = uint32_t(n);
    }
  }

  // The first (nearest) brick of brick column (ca, cb) (of equal parity), the column's others
  // after it with the same `column`; null when the set has none there.
  const Entry* find(int64_t ca, int64_t cb) const {
    const uint64_t k = key(ca, (cb - ca) / 2);
    for (size_t slot = home(k);; slot = (slot + 1) & mask_) {
      if (first_[slot] == kNone) return nullptr;
      if (entries_[first_[slot]].column == k) return &entries_[first_[slot]];
    }
  }
  const Entry* end() const { return entries_.data() + entries_.size(); }

 private:
  static constexpr uint32_t kNone = ~uint32_t{0};
  // Brick column (y - x, 2z - x - y) as y - x and z - y.
  static uint64_t key(int64_t y_minus_x, int64_t z_minus_y) {
    return uint64_t(uint32_t(y_minus_x)) << 32 | uint32_t(z_minus_y);
  }
  static uint64_t key(const BrickCoord& c) { return key(int64_t{c.y} - c.x, int64_t{c.z} - c.y); }
  size_t home(uint64_t k) const { return size_t((k * 0x9E3779B97F4A7C15ull) >> shift_); }

  std::vector<Entry> entries_;
  std::vector<uint32_t> first_;  // open addressing: index of a column's first entry, or kNone
  size_t mask_ = 0;
  int shift_ = 60;
};

// Exact bounds, visiting voxel by voxel only the bricks that can hold an extreme.
ScreenBounds screen_bounds(const std::vector<const Brick*>& bricks) {
  int64_t lowest_a_hi = INT64_MAX, highest_a_lo = INT64_MIN;
  int64_t lowest_b_hi = INT64_MAX, highest_b_lo = INT64_MIN;
  for (const Brick* b : bricks) {
    lowest_a_hi = std::min(lowest_a_hi, brick_a(*b) + 7);
    highest_a_lo = std::max(highest_a_lo, brick_a(*b) - 7);
    lowest_b_hi = std::min(lowest_b_hi, brick_b(*b) + 14);
    highest_b_lo = std::max(highest_b_lo, brick_b(*b) - 14);
  }
  ScreenBounds s;
  for (const Brick* b : bricks) {
    const int64_t a0 = brick_a(*b), b0 = brick_b(*b);
    if (a0 - 7 > lowest_a_hi && a0 + 7 < highest_a_lo && b0 - 14 > lowest_b_hi &&
        b0 + 14 < highest_b_lo)
      continue;  // strictly inside: cannot hold an extreme
    for_each_voxel_of(*b, [&](int64_t i, int64_t j, int64_t k) {
      s.min_a = std::min(s.min_a, j - i);
      s.max_a = std::max(s.max_a, j - i);
      s.min_b = std::min(s.min_b, 2 * k - i - j);
      s.max_b = std::max(s.max_b, 2 * k - i - j);
    });
  }
  return s;
}

// Fits the voxels' projection into the image, with a margin.
PreviewCamera fit_camera(const ScreenBounds& bounds, int width, int height) {
  constexpr double kInvSqrt2 = PreviewCamera::kInvSqrt2, kInvSqrt6 = PreviewCamera::kInvSqrt6;
  const double sx_min = double(bounds.min_a - 1) * kInvSqrt2;
  const double sx_max = double(bounds.max_a + 1) * kInvSqrt2;
  const double sy_min = double(bounds.min_b - 2) * kInvSqrt6;
  const double sy_max = double(bounds.max_b + 2) * kInvSqrt6;
  const double margin = kMarginFraction * std::min(width, height);
  const double avail_x = std::max(1.0, width - 2 * margin);
  const double avail_y = std::max(1.0, height - 2 * margin);
  const double s = std::min(avail_x / (sx_max - sx_min), avail_y / (sy_max - sy_min));
  const double mid_sx = 0.5 * (sx_min + sx_max), mid_sy = 0.5 * (sy_min + sy_max);
  PreviewCamera c;
  c.scale = s;
  c.jitter = s < kJitterBelow ? kJitter : 0.0;
  c.origin_x = 0.5 * width - s * mid_sx;
  c.origin_y = 0.5 * height + s * mid_sy;  // image rows grow downwards
  const double step_x[3] = {-s * kInvSqrt2, s * kInvSqrt2, 0};
  const double step_y[3] = {s * kInvSqrt6, s * kInvSqrt6, -2 * s * kInvSqrt6};
  std::copy(step_x, step_x + 3, c.step_x);
  std::copy(step_y, step_y + 3, c.step_y);
  return c;
}

// Writes what a pixel shows: the background, or the face of voxel (i,j,k) whose third of the
// voxel's hexagon holds the pixel's point (a, b), with that face point's depth and the voxel's
// colour.
class PixelWriter {
 public:
  PixelWriter(PreviewPixels& out, const AttributeLocator* colors) : out_(out), colors_(colors) {
    const PreviewCamera& c = out.camera;
    faces_[kFacePlusX] = make_face(c.step_x[0], c.step_y[0], c.step_x[1], c.step_y[1], c.step_x[2],
                                   c.step_y[2]);  // (i+1, j+u, k+v)
    faces_[kFacePlusY] = make_face(c.step_x[1], c.step_y[1], c.step_x[0], c.step_y[0], c.step_x[2],
                                   c.step_y[2]);  // (i+u, j+1, k+v)
    faces_[kFacePlusZ] = make_face(c.step_x[2], c.step_y[2], c.step_x[0], c.step_y[0], c.step_x[1],
                                   c.step_y[1]);  // (i+u, j+v, k+1)
  }

  void background(size_t p) const {
    out_.face[p] = kNoFace;
    out_.depth[p] = -std::numeric_limits<double>::infinity();
    if (colors_) out_.color[p] = 0;
  }

  void voxel(size_t p, double sx, double sy, double a, double b, const Brick& brick,
             const std::array<int64_t, 3>& v) const {
    const int64_t i = v[0], j = v[1], k = v[2];
    const double da = a - double(j - i), db = b - double(2 * k - i - j);
    const uint8_t kind = db > std::abs(da) ? kFacePlusZ : da < 0 ? kFacePlusX : kFacePlusY;
    const PreviewCamera& c = out_.camera;
    const FaceShape& f = faces_[kind];
    const double fi = double(i), fj = double(j), fk = double(k);
    const double dx = sx - (c.pixel_x(fi, fj, fk) + f.corner_x);
    const double dy = sy - (c.pixel_y(fi, fj, fk) + f.corner_y);
    const double u = f.inv00 * dx + f.inv01 * dy, w = f.inv10 * dx + f.inv11 * dy;
    out_.face[p] = kind;
    out_.depth[p] = fi + fj + fk + 1 + u + w;
    if (colors_) {
      const AttributeLocator::Where where = colors_->find(brick);
      out_.color[p] = where.attributes->color[colors_->index(
          where, brick, int(i - int64_t{brick.coord.x} * 8), int(j - int64_t{brick.coord.y} * 8),
          int(k - int64_t{brick.coord.z} * 8))];
    }
  }

 private:
  PreviewPixels& out_;
  const AttributeLocator* colors_;
  FaceShape faces_[4]{};
};

// Calls f(p, sx, sy, a, b) for each pixel p of rows [y_begin, y_end) with its sample point in
// pixels and in screen lattice units.
template <class F>
void for_each_sample(const PreviewPixels& out, int y_begin, int y_end, F&& f) {
  const PreviewCamera& c = out.camera;
  const double per_a = 1 / (c.scale * PreviewCamera::kInvSqrt2);
  const double per_b = 1 / (c.scale * PreviewCamera::kInvSqrt6);
  for (int y = y_begin; y < y_end; ++y)
    for (int x = 0; x < out.width; ++x) {
      double sx, sy;
      c.sample(x, y, sx, sy);
      f(size_t(y) * size_t(out.width) + size_t(x), sx, sy, (sx - c.origin_x) * per_a,
        (c.origin_y - sy) * per_b);
    }
}

// The view by column tops, unless voxels are much smaller than pixels: per band of image rows, a
// table of the nearest voxel of every voxel column the band's lines of sight can meet, scattered
// from each brick's nearest voxel per column (shadowed_in_brick); then three table reads per pixel.
class ColumnTopView {
 public:
  // Rows per band for tables of at most kBandTableBytes, 0 when even one row's is larger or the
  // set spans too far for 32-bit relative depths: then the view walks bricks instead.
  static int rows_per_band(const PreviewPixels& out, const ScreenBounds& bounds,
                           const std::vector<const Brick*>& bricks) {
    int64_t min_depth = INT64_MAX, max_depth = INT64_MIN, min_b = INT64_MAX, max_b = INT64_MIN;
    for (const Brick* b : bricks) {
      min_depth = std::min(min_depth, brick_depth(*b));
      max_depth = std::max(max_depth, brick_depth(*b));
      min_b = std::min(min_b, brick_b(*b));
      max_b = std::max(max_b, brick_b(*b));
    }
    // The counting sort's and the depths' ranges, far beyond any grid's (2^17 bricks a side).
    if (max_depth - min_depth > (int64_t{1} << 26) || max_b - min_b > (int64_t{1} << 29)) return 0;
    const double per_b = 1 / (out.camera.scale * PreviewCamera::kInvSqrt6);
    const double max_rows = double(kBandTableBytes) / double(sizeof(Top) * row_length(bounds));
    const double rows = (max_rows - kPadRows) / per_b + 1 - 2 * out.camera.jitter;
    if (rows < 1) return 0;
    const int bands_wanted = 4 * tbb::this_task_arena::max_concurrency();
    return int(std::min(rows, std::max(1.0, std::ceil(double(out.height) / bands_wanted))));
  }

  ColumnTopView(const PixelWriter& writer, const PreviewPixels& out, const ScreenBounds& bounds,
                const std::vector<const Brick*>& bricks)
      : writer_(writer), out_(out), bounds_(bounds) {
    // By b0 / 8 = 2z - x - y, a counting sort: the order within one b0 does not matter.
    int64_t min_b8 = INT64_MAX, max_b8 = INT64_MIN;
    min_depth8_ = INT64_MAX;
    for (const Brick* b : bricks) {
      min_b8 = std::min(min_b8, brick_b(*b) / 8);
      max_b8 = std::max(max_b8, brick_b(*b) / 8);
      min_depth8_ = std::min(min_depth8_, 8 * brick_depth(*b));
    }
    std::vector<uint32_t> start(size_t(max_b8 - min_b8) + 2, 0);
    for (const Brick* b : bricks) ++start[size_t(brick_b(*b) / 8 - min_b8) + 1];
    for (size_t n = 1; n < start.size(); ++n) start[n] += start[n - 1];
    by_b_.resize(bricks.size());
    for (const Brick* b : bricks)
      by_b_[start[size_t(brick_b(*b) / 8 - min_b8)]++] = {brick_b(*b), b};
  }

  // Writes every pixel of rows [y_begin, y_end). Bands may run concurrently.
  void band(int y_begin, int y_end) const {
    const PreviewCamera& c = out_.camera;
    const double per_b = 1 / (c.scale * PreviewCamera::kInvSqrt6);
    // The band's lines of sight have b within these, their columns cb within 2 more.
    const double b_top = (c.origin_y - (y_begin + 0.5 - c.jitter)) * per_b;
    const double b_bottom = (c.origin_y - (y_end - 0.5 + c.jitter)) * per_b;
    const int64_t cb_first = std::max(bounds_.min_b, int64_t(std::floor(b_bottom)) - kPadColumns);
    const int64_t cb_last = std::min(bounds_.max_b, int64_t(std::ceil(b_top)) + kPadColumns);
    if (cb_first > cb_last) {
      for_each_sample(out_, y_begin, y_end,
                      [&](size_t p, double, double, double, double) { writer_.background(p); });
      return;
    }
    const size_t row_len = row_length(bounds_);
    BufferOf<Top>& table = tables_.local();
    table.resize(std::max(table.size(), size_t(cb_last - cb_first + 1) * row_len));
    std::fill(table.begin(), table.begin() + ptrdiff_t(size_t(cb_last - cb_first + 1) * row_len),
              Top{kNoTop, 0});
    const auto first = std::lower_bound(by_b_.begin(), by_b_.end(), cb_first - 14,
                                        [](const ByB& e, int64_t v) { return e.b0 < v; });
    for (auto it = first; it != by_b_.end() && it->b0 - 14 <= cb_last; ++it) {
      // The bricks lie in tile order, not in this one: fetch ahead of the cache misses.
      if (by_b_.end() - it > kPrefetchAhead) {
        __builtin_prefetch(it[kPrefetchAhead].brick);
        __builtin_prefetch(&it[kPrefetchAhead].brick->mask[4]);
      }
      scatter(*it->brick, uint32_t(it - by_b_.begin()), cb_first, cb_last, table.data());
    }

    const int64_t ca_first = bounds_.min_a - 1, ca_last = bounds_.max_a + 1;
    for_each_sample(out_, y_begin, y_end, [&](size_t p, double sx, double sy, double a, double b) {
      const LineColumns line = line_columns(a, b);
      Top best{kNoTop, 0};
      int best_column = 0;
      for (int n = 0; n < 3; ++n) {
        if (line.cb[n] < cb_first || line.cb[n] > cb_last || line.ca[n] < ca_first ||
            line.ca[n] > ca_last)
          continue;
        const Top top =
            table[size_t(line.cb[n] - cb_first) * row_len + size_t((line.ca[n] - ca_first) >> 1)];
        if (top.t > best.t) {
          best = top;
          best_column = n;
        }
      }
      if (best.t == kNoTop) return writer_.background(p);
      writer_.voxel(p, sx, sy, a, b, *by_b_[best.brick].brick,
                    column_voxel(line.ca[best_column], line.cb[best_column], min_depth8_ + best.t));
    });
  }

 private:
  struct Top {
    int32_t t;       // i + j + k - min_depth8_, kNoTop for no voxel
    uint32_t brick;  // index into by_b_
  };
  struct ByB {
    int64_t b0;
    const Brick* brick;
  };
  static constexpr int32_t kNoTop = INT32_MIN;
  static constexpr ptrdiff_t kPrefetchAhead = 8;
  static constexpr int64_t kPadColumns = 3;  // hexagons reach 2 beyond b, and 1 for rounding
  static constexpr double kPadRows = 2 * kPadColumns + 3;

  // A table row holds the columns of one cb, which share ca's parity: two ca per slot.
  static size_t row_length(const ScreenBounds& bounds) {
    return size_t((bounds.max_a - bounds.min_a + 2) >> 1) + 1;
  }

  // Each voxel column's nearest voxel of `brick` into the table rows cb_first..cb_last.
  void scatter(const Brick& brick, uint32_t index, int64_t cb_first, int64_t cb_last,
               Top* table) const {
    const std::array<uint64_t, 8> shadowed = shadowed_in_brick(brick);
    const int64_t a0 = brick_a(brick), b0 = brick_b(brick), ca_first = bounds_.min_a - 1;
    const int32_t t0 = int32_t(8 * brick_depth(brick) - min_depth8_);
    const size_t row_len = row_length(bounds_);
    for (int lz = 0; lz < 8; ++lz) {
      // Plane lz's voxels have cb = b0 + 2 lz - lx - ly in [b0 + 2 lz - 14, b0 + 2 lz].
      if (b0 + 2 * lz < cb_first || b0 + 2 * lz - 14 > cb_last) continue;
      uint64_t w = brick.mask[size_t(lz)] & ~shadowed[size_t(lz)];
      while (w) {
        const int bit = std::countr_zero(w);
        w &= w - 1;
        const int lx = bit & 7, ly = bit >> 3;
        const int64_t cb = b0 + 2 * lz - lx - ly;
        if (cb < cb_first || cb > cb_last) continue;
        Top& top = table[size_t(cb - cb_first) * row_len + size_t((a0 + ly - lx - ca_first) >> 1)];
        const int32_t t = t0 + lx + ly + lz;
        if (t > top.t) top = {t, index};
      }
    }
  }

  const PixelWriter& writer_;
  const PreviewPixels& out_;
  const ScreenBounds& bounds_;
  std::vector<ByB> by_b_;  // by b0 (a counting sort: ties in tile order)
  int64_t min_depth8_ = 0;
  mutable tbb::enumerable_thread_specific<BufferOf<Top>> tables_;
};

// The cells of a line of sight in the bricks of one brick column: per local z-plane, the bits of
// the line's voxel columns' voxels there.
struct LineCells {
  uint64_t plane[8] = {};
  int64_t min_column_b = INT64_MAX;  // the nearest cell in plane lz has local sum <= 3 lz - this
  bool empty() const { return min_column_b == INT64_MAX; }
};

// Voxel column (ca, cb) relative to brick column (ba, bb)'s centre, (ca - 8 ba, cb - 8 bb), holds
// the local voxels (lz - p, lz - q, lz), p = (ca + cb) / 2 and q = (cb - ca) / 2, of local sum
// 3 lz - cb.
LineCells line_cells(const LineColumns& line, int64_t ba, int64_t bb) {
  LineCells cells;
  for (int n = 0; n < 3; ++n) {
    const int64_t ca = line.ca[n] - 8 * ba, cb = line.cb[n] - 8 * bb;
    const int64_t p = (ca + cb) / 2, q = (cb - ca) / 2;
    const int64_t lz_first = std::max({int64_t{0}, p, q});
    const int64_t lz_last = std::min({int64_t{7}, 7 + p, 7 + q});
    for (int64_t lz = lz_first; lz <= lz_last; ++lz)
      cells.plane[lz] |= uint64_t{1} << (9 * lz - p - 8 * q);
    if (lz_first <= lz_last) cells.min_column_b = std::min(cells.min_column_b, cb);
  }
  return cells;
}

// The nearest occupied voxel found so far on a line of sight: t = i + j + k.
struct Hit {
  int64_t t = INT64_MIN;
  const Brick* brick = nullptr;
  int bit = 0, lz = 0;  // local voxel (bit & 7, bit >> 3, lz)
};

// Updates `hit` with the nearest voxel of `brick` among `cells`; true when it has any (every brick
// farther in its column is then farther than that voxel).
bool nearest_in_brick(const Brick& brick, const LineCells& cells, Hit& hit) {
  const int64_t t0 = 8 * brick_depth(brick);
  bool any = false;
  for (int lz = 7; lz >= 0; --lz) {
    if (t0 + 3 * lz - cells.min_column_b <= hit.t) break;  // this plane and those below lose
    uint64_t w = brick.mask[size_t(lz)] & cells.plane[lz];
    any |= w != 0;
    while (w) {
      const int bit = std::countr_zero(w);
      w &= w - 1;
      const int64_t t = t0 + (bit & 7) + (bit >> 3) + lz;
      if (t > hit.t) hit = {t, &brick, bit, lz};
    }
  }
  return any;
}

// The view by walking bricks, for voxels much smaller than pixels (where column-top tables would
// outgrow the pixels): each line of sight looks up its three brick columns and tests its voxels
// in their bricks front to back, up to the first occupied one.
class BrickWalkView {
 public:
  BrickWalkView(const PixelWriter& writer, const PreviewPixels& out,
                const std::vector<const Brick*>& bricks)
      : writer_(writer), out_(out), columns_(bricks) {}

  // Writes every pixel of rows [y_begin, y_end). Bands may run concurrently.
  void band(int y_begin, int y_end) const {
    for_each_sample(out_, y_begin, y_end, [&](size_t p, double sx, double sy, double a, double b) {
      const LineColumns line = line_columns(a, b);
      const LineColumns brick_columns = line_columns(a / 8, b / 8);
      Hit hit;
      for (int n = 0; n < 3; ++n) {
        const BrickColumns::Entry* e = columns_.find(brick_columns.ca[n], brick_columns.cb[n]);
        if (!e) continue;
        const LineCells cells = line_cells(line, brick_columns.ca[n], brick_columns.cb[n]);
        if (cells.empty()) continue;
        for (const uint64_t column = e->column; e != columns_.end() && e->column == column; ++e) {
          if (8 * brick_depth(*e->brick) + 21 <= hit.t) break;  // its nearest voxel loses
          if (nearest_in_brick(*e->brick, cells, hit)) break;
        }
      }
      if (!hit.brick) return writer_.background(p);
      const BrickCoord& c = hit.brick->coord;
      writer_.voxel(p, sx, sy, a, b, *hit.brick,
                    {int64_t{c.x} * 8 + (hit.bit & 7), int64_t{c.y} * 8 + (hit.bit >> 3),
                     int64_t{c.z} * 8 + hit.lz});
    });
  }

 private:
  const PixelWriter& writer_;
  const PreviewPixels& out_;
  BrickColumns columns_;
};

// The in-plane axes of a slice across `axis`: right and up in the picture, so that the picture is
// seen from the axis' + side (a right-handed view).
std::array<int, 2> slice_plane_axes(int axis) {
  return axis == 0   ? std::array<int, 2>{1, 2}
         : axis == 1 ? std::array<int, 2>{2, 0}
                     : std::array<int, 2>{0, 1};
}

}  // namespace

PreviewPixels render_preview(const VoxelSet& voxels, int width, int height,
                             PreviewCasting casting) {
  PreviewPixels out;
  out.width = width;
  out.height = height;
  std::optional<AttributeLocator> colors;
  if (carried_attributes(voxels).color) colors.emplace(voxels);
  // Every pixel is written once, by the band that casts it: the buffers need no clearing.
  const size_t n = size_t(width) * size_t(height);
  out.depth.resize(n);
  out.face.resize(n);
  if (colors) out.color.resize(n);
  std::vector<const Brick*> bricks;
  for_each_brick(voxels, [&](const Brick& b) {
    if (!b.empty()) bricks.push_back(&b);
  });
  ScreenBounds bounds;
  if (!bricks.empty()) {
    bounds = screen_bounds(bricks);
    out.camera = fit_camera(bounds, width, height);
  }
  const PixelWriter writer(out, colors ? &*colors : nullptr);
  const int rows = bricks.empty() ? 0 : ColumnTopView::rows_per_band(out, bounds, bricks);
  const auto in_bands = [&](int rows_per_band, const auto& view) {
    tbb::parallel_for(
        tbb::blocked_range<int>(0, height, size_t(rows_per_band)),
        [&](const tbb::blocked_range<int>& r) { view.band(r.begin(), r.end()); },
        tbb::simple_partitioner());
  };
  if (!bricks.empty() &&
      (casting == PreviewCasting::kColumnTops || (casting == PreviewCasting::kAuto && rows > 0)))
    in_bands(std::max(rows, 1), ColumnTopView(writer, out, bounds, bricks));
  else
    in_bands(4, BrickWalkView(writer, out, bricks));
  return out;
}

PreviewShading::PreviewShading(const PreviewPixels& pixels) : pixels_(pixels) {
  using Range = std::pair<double, double>;  // nearest and farthest depth drawn
  const Range range = tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, pixels.face.size()),
      Range{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()},
      [&](const tbb::blocked_range<size_t>& r, Range acc) {
        for (size_t p = r.begin(); p < r.end(); ++p) {
          if (pixels.face[p] == kNoFace) continue;
          acc.first = std::min(acc.first, pixels.depth[p]);
          acc.second = std::max(acc.second, pixels.depth[p]);
        }
        return acc;
      },
      [](Range a, Range b) {
        return Range{std::min(a.first, b.first), std::max(a.second, b.second)};
      });
  d_min_ = range.first;
  d_range_ = range.second > range.first ? range.second - range.first : 1.0;
}

void PreviewShading::rows(int y_begin, int y_end, uint8_t* rgb) const {
  static constexpr double kFaceLight[4] = {0, 0.72, 0.52, 1.0};  // +x, +y, +z (top)
  const bool with_color = !pixels_.color.empty();
  const size_t first = size_t(y_begin) * size_t(pixels_.width);
  const size_t last = size_t(y_end) * size_t(pixels_.width);
  for (size_t p = first; p < last; ++p) {
    uint8_t* px = rgb + 3 * (p - first);
    if (pixels_.face[p] == kNoFace) {
      std::copy(kBackground, kBackground + 3, px);
      continue;
    }
    const double light =
        kFaceLight[pixels_.face[p]] * (0.7 + 0.3 * (pixels_.depth[p] - d_min_) / d_range_);
    if (with_color) {
      // The voxel's colour lit in linear light, encoded back to sRGB.
      const std::array<float, 4> linear = unpack_rgba8(pixels_.color[p]);
      for (int c = 0; c < 3; ++c)
        px[c] = uint8_t(std::lround(255.0 * linear_to_srgb(float(linear[size_t(c)] * light))));
      continue;
    }
    for (int c = 0; c < 3; ++c) px[c] = uint8_t(std::lround(255.0 * kBase[c] * light));
  }
}

BufferOf<uint8_t> shade_preview(const PreviewPixels& pixels) {
  const PreviewShading shading(pixels);
  BufferOf<uint8_t> rgb(pixels.face.size() * 3);
  tbb::parallel_for(
      tbb::blocked_range<int>(0, pixels.height, 16), [&](const tbb::blocked_range<int>& r) {
        shading.rows(r.begin(), r.end(), rgb.data() + size_t(r.begin()) * size_t(pixels.width) * 3);
      });
  return rgb;
}

// Each pixel centre looks up the voxel under it, so the cost is one hash lookup per pixel,
// whatever the grid size.
BufferOf<uint8_t> render_slice(const VoxelSet& voxels, const PngOptions& options,
                               const std::string& path) {
  const Grid& g = voxels.grid();
  if (options.slice_axis < 0 || options.slice_axis > 2)
    throw Error(StatusCode::kInvalidArgument, path + ": png slice axis " +
                                                  std::to_string(options.slice_axis) +
                                                  " is not 0, 1 or 2 (x, y or z)");
  const size_t axis = size_t(options.slice_axis);
  const int64_t layer = options.slice < 0 ? g.dims[axis] / 2 : options.slice;
  if (layer >= g.dims[axis])
    throw Error(StatusCode::kInvalidArgument,
                path + ": png slice " + std::to_string(layer) + " is outside the grid (0.." +
                    std::to_string(g.dims[axis] - 1) + " across " + "xyz"[axis] + ")");
  const std::array<int, 2> plane = slice_plane_axes(options.slice_axis);
  const int64_t du = g.dims[size_t(plane[0])], dv = g.dims[size_t(plane[1])];

  std::vector<const Brick*> in_layer;
  for_each_brick(voxels, [&](const Brick& b) {
    const int64_t c[3] = {b.coord.x, b.coord.y, b.coord.z};
    if (c[axis] == layer >> 3 && !b.empty()) in_layer.push_back(&b);
  });
  // A brick column crosses a layer of bricks once: its first brick there is the only one.
  const BrickColumns layer_bricks(in_layer);
  const AttributeSet carried = carried_attributes(voxels);
  std::optional<AttributeLocator> locator;
  if (carried.color || carried.material) locator.emplace(voxels);
  const auto colour_of = [&](const Brick& b, int lx, int ly, int lz) -> uint32_t {
    if (!locator) return kBaseRgba8;
    const AttributeLocator::Where where = locator->find(b);
    const uint64_t n = locator->index(where, b, lx, ly, lz);
    return carried.color ? where.attributes->color[n] : label_color(where.attributes->material[n]);
  };

  // Fit the grid's du x dv cells into the image, centred, square cells.
  const double scale =
      std::min(double(options.width) / double(du), double(options.height) / double(dv));
  const double left = 0.5 * (double(options.width) - scale * double(du));
  const double top = 0.5 * (double(options.height) - scale * double(dv));
  BufferOf<uint8_t> rgb(size_t(options.width) * size_t(options.height) * 3);
  tbb::parallel_for(0, options.height, [&](int y) {
    for (int x = 0; x < options.width; ++x) {
      uint8_t* px = &rgb[(size_t(y) * size_t(options.width) + size_t(x)) * 3];
      const int64_t u = int64_t(std::floor((x + 0.5 - left) / scale));
      const int64_t v = dv - 1 - int64_t(std::floor((y + 0.5 - top) / scale));
      if (u < 0 || u >= du || v < 0 || v >= dv) {
        std::copy(kBackground, kBackground + 3, px);
        continue;
      }
      int64_t voxel[3];
      voxel[axis] = layer;
      voxel[plane[0]] = u;
      voxel[plane[1]] = v;
      const int64_t bx = voxel[0] >> 3, by = voxel[1] >> 3, bz = voxel[2] >> 3;
      const BrickColumns::Entry* column = layer_bricks.find(by - bx, 2 * bz - bx - by);
      const Brick* b = column ? column->brick : nullptr;
      const int lx = int(voxel[0] & 7), ly = int(voxel[1] & 7), lz = int(voxel[2] & 7);
      if (!b || !b->test(lx, ly, lz)) {
        std::fill(px, px + 3, uint8_t{255});
        continue;
      }
      const uint32_t c = colour_of(*b, lx, ly, lz);
      for (int ch = 0; ch < 3; ++ch) px[ch] = uint8_t(c >> (8 * ch));
    }
  });
  return rgb;
}

}  // namespace topovox::io::detail
