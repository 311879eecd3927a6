// The .png preview's pictures (export_png_render.h): the three-quarter view z-buffered and
// flat-shaded from the bricks, front to back in parallel image strips, and the slice picture.
//
// A face point at (u, v) in the unit square of voxel (i,j,k)'s face has depth i + j + k + 1 + u + v
// for all three face kinds, so a brick's nearest point has depth 8 (bx + by + bz) + 24.
#include "export_png_render.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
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
// Slack in face coordinates so that pixel centres on a shared edge are not lost to rounding.
constexpr double kEdgeSlack = 1e-9;
constexpr uint8_t kBackground[3] = {238, 240, 243};
constexpr double kBase[3] = {0.93, 0.62, 0.33};  // the view's colour without voxel colours
constexpr uint32_t kBaseRgba8 = 0xFF549EEDu;     // kBase as RGBA8, for the slice picture

// A face kind as a parallelogram in pixel space: corner offset from the projection of the voxel's
// min corner, edge vectors a and b (u along a, v along b), their inverse, and the bounding box of
// the parallelogram relative to its corner.
struct FaceShape {
  double corner_x, corner_y;
  double ax, ay, bx, by;
  double inv00, inv01, inv10, inv11;
  double min_x, max_x, min_y, max_y;
};

FaceShape make_face(double cx, double cy, double ax, double ay, double bx, double by) {
  FaceShape f{cx, cy, ax, ay, bx, by, 0, 0, 0, 0, 0, 0, 0, 0};
  const double det = ax * by - ay * bx;
  f.inv00 = by / det;
  f.inv01 = -bx / det;
  f.inv10 = -ay / det;
  f.inv11 = ax / det;
  f.min_x = std::min({0.0, ax, bx, ax + bx});
  f.max_x = std::max({0.0, ax, bx, ax + bx});
  f.min_y = std::min({0.0, ay, by, ay + by});
  f.max_y = std::max({0.0, ay, by, ay + by});
  return f;
}

// 21 bits per coordinate (two's complement, so negative bricks have keys too); never ~0.
uint64_t brick_key(int64_t bx, int64_t by, int64_t bz) {
  return (uint64_t(bz) & 0x1FFFFF) << 42 | (uint64_t(by) & 0x1FFFFF) << 21 |
         (uint64_t(bx) & 0x1FFFFF);
}

// The set's bricks by coordinate: open addressing in two flat arrays, one allocation each instead
// of a node per brick.
class BrickTable {
 public:
  explicit BrickTable(size_t bricks) {
    size_t capacity = 16;
    while (capacity < 2 * bricks) capacity *= 2;
    mask_ = capacity - 1;
    keys_.assign(capacity, kEmpty);
    bricks_.assign(capacity, nullptr);
  }
  void insert(const Brick& b) {
    const uint64_t key = brick_key(b.coord.x, b.coord.y, b.coord.z);
    size_t slot = home(key);
    while (keys_[slot] != kEmpty && keys_[slot] != key) slot = (slot + 1) & mask_;
    keys_[slot] = key;
    bricks_[slot] = &b;
  }
  const Brick* find(int64_t bx, int64_t by, int64_t bz) const {
    const uint64_t key = brick_key(bx, by, bz);
    for (size_t slot = home(key);; slot = (slot + 1) & mask_) {
      if (keys_[slot] == key) return bricks_[slot];
      if (keys_[slot] == kEmpty) return nullptr;
    }
  }

 private:
  static constexpr uint64_t kEmpty = ~uint64_t{0};
  size_t home(uint64_t key) const { return size_t(key * 0x9E3779B97F4A7C15ull >> 20) & mask_; }
  size_t mask_ = 0;
  std::vector<uint64_t> keys_;
  std::vector<const Brick*> bricks_;
};

// Extents of the voxels in the screen plane, in lattice units along the screen axes: voxel (i,j,k)
// covers a = j - i in [a - 1, a + 1] (times 1/sqrt(2)) across and b = 2k - i - j in [b - 2, b + 2]
// (times 1/sqrt(6)) up. Fitting these, not the occupied box's corners, fills the image.
struct ScreenBounds {
  int64_t min_a = INT64_MAX, max_a = INT64_MIN, min_b = INT64_MAX, max_b = INT64_MIN;
};

// A brick and (once the view is fitted) the pixel centres its cube can cover, so that drawing never
// has to touch bricks that are out of view. 16 bytes: the list is as long as the set.
struct BrickRef {
  const Brick* brick;
  int16_t x0 = 0, x1 = -1, y0 = 0, y1 = -1;  // image sides are at most 16384
};

int64_t brick_depth(const Brick& b) {  // towards the camera: bx + by + bz
  return int64_t{b.coord.x} + b.coord.y + b.coord.z;
}

// Brick-level bounds of a and b: a brick's voxels have a in [a0 - 7, a0 + 7] and b in
// [b0 - 14, b0 + 14] around these.
int64_t brick_a(const Brick& b) {
  return 8 * (int64_t{b.coord.y} - b.coord.x);
}
int64_t brick_b(const Brick& b) {
  return 8 * (2 * int64_t{b.coord.z} - b.coord.x - b.coord.y);
}

// Exact bounds, visiting voxel by voxel only the bricks that can hold an extreme.
ScreenBounds screen_bounds(const std::vector<BrickRef>& bricks) {
  int64_t lowest_a_hi = INT64_MAX, highest_a_lo = INT64_MIN;
  int64_t lowest_b_hi = INT64_MAX, highest_b_lo = INT64_MIN;
  for (const BrickRef& r : bricks) {
    lowest_a_hi = std::min(lowest_a_hi, brick_a(*r.brick) + 7);
    highest_a_lo = std::max(highest_a_lo, brick_a(*r.brick) - 7);
    lowest_b_hi = std::min(lowest_b_hi, brick_b(*r.brick) + 14);
    highest_b_lo = std::max(highest_b_lo, brick_b(*r.brick) - 14);
  }
  ScreenBounds s;
  for (const BrickRef& r : bricks) {
    const int64_t a0 = brick_a(*r.brick), b0 = brick_b(*r.brick);
    if (a0 - 7 > lowest_a_hi && a0 + 7 < highest_a_lo && b0 - 14 > lowest_b_hi &&
        b0 + 14 < highest_b_lo)
      continue;  // strictly inside: cannot hold an extreme
    for_each_voxel_of(*r.brick, [&](int64_t i, int64_t j, int64_t k) {
      s.min_a = std::min(s.min_a, j - i);
      s.max_a = std::max(s.max_a, j - i);
      s.min_b = std::min(s.min_b, 2 * k - i - j);
      s.max_b = std::max(s.max_b, 2 * k - i - j);
    });
  }
  return s;
}

// The set's non-empty bricks front to back (depth descending), ties by coordinate so that the
// picture does not depend on how the set is split into tiles: a counting sort by depth, then a
// sort of each depth's few bricks. A brick's +x, +y and +z neighbours are one depth nearer, found
// by binary search among those: no table beside the list.
class FrontToBack {
 public:
  explicit FrontToBack(const VoxelSet& voxels) {
    size_t count = 0;
    for_each_brick(voxels, [&](const Brick& b) {
      if (b.empty()) return;
      min_depth_ = std::min(min_depth_, brick_depth(b));
      max_depth_ = std::max(max_depth_, brick_depth(b));
      ++count;
    });
    if (count == 0) return;
    // start_[n]: the first brick of depth max_depth_ - n.
    start_.assign(size_t(max_depth_ - min_depth_) + 2, 0);
    for_each_brick(voxels, [&](const Brick& b) {
      if (!b.empty()) ++start_[size_t(max_depth_ - brick_depth(b)) + 1];
    });
    for (size_t n = 1; n < start_.size(); ++n) start_[n] += start_[n - 1];
    std::vector<uint32_t> fill(start_.begin(), start_.end() - 1);
    bricks_.resize(count);
    for_each_brick(voxels, [&](const Brick& b) {
      if (!b.empty()) bricks_[fill[size_t(max_depth_ - brick_depth(b))]++].brick = &b;
    });
    tbb::parallel_for(size_t(0), start_.size() - 1, [&](size_t n) {
      std::sort(
          bricks_.begin() + start_[n], bricks_.begin() + start_[n + 1],
          [](const BrickRef& a, const BrickRef& b) { return a.brick->coord < b.brick->coord; });
    });
  }

  std::vector<BrickRef>& bricks() { return bricks_; }
  const std::vector<BrickRef>& bricks() const { return bricks_; }

  // The brick at brick coordinate c, null when the set has none there.
  const Brick* find(const BrickCoord& c) const {
    const int64_t n = max_depth_ - (int64_t{c.x} + c.y + c.z);
    if (n < 0 || n >= int64_t(start_.size()) - 1) return nullptr;
    const auto first = bricks_.begin() + start_[size_t(n)],
               last = bricks_.begin() + start_[size_t(n) + 1];
    const auto it = std::lower_bound(first, last, c, [](const BrickRef& r, const BrickCoord& key) {
      return r.brick->coord < key;
    });
    return it != last && it->brick->coord == c ? it->brick : nullptr;
  }

  // The +x, +y and +z neighbours of `b` (null where absent).
  std::array<const Brick*, 3> neighbours(const Brick& b) const {
    const BrickCoord c = b.coord;
    return {find({c.x + 1, c.y, c.z}), find({c.x, c.y + 1, c.z}), find({c.x, c.y, c.z + 1})};
  }

 private:
  std::vector<BrickRef> bricks_;
  std::vector<uint32_t> start_;
  int64_t min_depth_ = INT64_MAX, max_depth_ = INT64_MIN;
};

// The faces of a brick that the camera can see: bit set where the voxel is occupied and its
// neighbour in +x (index 1), +y (2) or +z (3) is empty. Index 0 is unused.
void exposed_faces(const Brick& b, const std::array<const Brick*, 3>& next,
                   std::array<uint64_t, 8> (&exposed)[4]) {
  constexpr uint64_t kColumn0 = 0x0101010101010101ull;  // local x == 0
  constexpr uint64_t kColumn7 = kColumn0 << 7;          // local x == 7
  constexpr uint64_t kRow0 = 0xFFull;                   // local y == 0
  constexpr uint64_t kRow7 = kRow0 << 56;               // local y == 7
  for (size_t lz = 0; lz < 8; ++lz) {
    const uint64_t m = b.mask[lz];
    const uint64_t next_x =
        ((m >> 1) & ~kColumn7) | (next[0] ? (next[0]->mask[lz] & kColumn0) << 7 : 0);
    const uint64_t next_y = (m >> 8) | (next[1] ? (next[1]->mask[lz] & kRow0) << 56 : 0);
    const uint64_t next_z = lz < 7 ? b.mask[lz + 1] : (next[2] ? next[2]->mask[0] : 0);
    // A voxel whose diagonal neighbour (+1,+1,+1) is set shows nothing: that neighbour's cube
    // projects onto the same hexagon, 3 nearer everywhere, and its surface or a nearer one is
    // drawn all over it. Checked within the brick only (and the brick above for lz == 7).
    const uint64_t diagonal = ((next_z >> 9) & ~kColumn7) & ~kRow7;
    exposed[kFacePlusX][lz] = m & ~next_x & ~diagonal;
    exposed[kFacePlusY][lz] = m & ~next_y & ~diagonal;
    exposed[kFacePlusZ][lz] = m & ~next_z & ~diagonal;
  }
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

class Renderer {
 public:
  // With `colors` (a set that carries colour), each pixel keeps the colour of the voxel whose
  // face it shows; `out` is fitted and sized.
  Renderer(PreviewPixels& out, const AttributeLocator* colors) : out_(out), colors_(colors) {
    const PreviewCamera& c = out.camera;
    faces_[kFacePlusX] = make_face(c.step_x[0], c.step_y[0], c.step_x[1], c.step_y[1], c.step_x[2],
                                   c.step_y[2]);  // (i+1, j+u, k+v)
    faces_[kFacePlusY] = make_face(c.step_x[1], c.step_y[1], c.step_x[0], c.step_y[0], c.step_x[2],
                                   c.step_y[2]);  // (i+u, j+1, k+v)
    faces_[kFacePlusZ] = make_face(c.step_x[2], c.step_y[2], c.step_x[0], c.step_y[0], c.step_x[1],
                                   c.step_y[1]);  // (i+u, j+v, k+1)
  }

  // Sets the pixel box of every brick: the pixel centres its cube can cover.
  void place(std::vector<BrickRef>& bricks) const {
    const PreviewCamera& c = out_.camera;
    const double s2 = c.scale * PreviewCamera::kInvSqrt2, s6 = c.scale * PreviewCamera::kInvSqrt6;
    const double jitter = c.jitter;
    const int width = out_.width, height = out_.height;
    tbb::parallel_for(size_t(0), bricks.size(), [&](size_t n) {
      BrickRef& r = bricks[n];
      const double a0 = double(brick_a(*r.brick)), b0 = double(brick_b(*r.brick));
      const double left = c.origin_x + s2 * (a0 - 8);
      const double right = c.origin_x + s2 * (a0 + 8);
      const double top = c.origin_y - s6 * (b0 + 16);
      const double bottom = c.origin_y - s6 * (b0 - 16);
      // The fit keeps every voxel inside the image; the clamps only guard the conversions.
      r.x0 = int16_t(std::max(0, int(std::max(std::ceil(left - 0.5 - jitter), -1.0))));
      r.x1 = int16_t(
          std::min(width - 1, int(std::min(std::floor(right - 0.5 + jitter), double(width)))));
      r.y0 = int16_t(std::max(0, int(std::max(std::ceil(top - 0.5 - jitter), -1.0))));
      r.y1 = int16_t(
          std::min(height - 1, int(std::min(std::floor(bottom - 0.5 + jitter), double(height)))));
    });
  }

  // Draws `strip` (indices into the placed bricks of `order`, front to back) into image columns
  // [x_begin, x_end). Different column ranges touch disjoint pixels, so they may be drawn
  // concurrently.
  void draw(const FrontToBack& order, const std::vector<uint32_t>& strip, int x_begin, int x_end) {
    for (uint32_t index : strip) {
      const BrickRef& r = order.bricks()[index];
      const int x0 = std::max(x_begin, int{r.x0}), x1 = std::min(x_end - 1, int{r.x1});
      if (x0 > x1 || r.y0 > r.y1) continue;
      if (hidden(x0, x1, r.y0, r.y1, double(8 * brick_depth(*r.brick) + 24))) continue;
      std::array<uint64_t, 8> exposed[4];
      exposed_faces(*r.brick, order.neighbours(*r.brick), exposed);
      draw_faces(*r.brick, exposed, x0, x1);
    }
  }

 private:
  // True when every pixel of the box is already nearer than `nearest`, the brick's nearest depth.
  bool hidden(int x0, int x1, int y0, int y1, double nearest) const {
    for (int y = y0; y <= y1; ++y) {
      const double* row = &out_.depth[size_t(y) * size_t(out_.width)];
      for (int x = x0; x <= x1; ++x)
        if (row[x] < nearest) return false;
    }
    return true;
  }

  void draw_faces(const Brick& brick, const std::array<uint64_t, 8> (&exposed)[4], int x_min,
                  int x_max) {
    const PreviewCamera& c = out_.camera;
    const int64_t bx = int64_t{brick.coord.x} * 8, by = int64_t{brick.coord.y} * 8,
                  bz = int64_t{brick.coord.z} * 8;
    const AttributeLocator::Where where =
        colors_ ? colors_->find(brick) : AttributeLocator::Where{};
    for (uint8_t kind = kFacePlusX; kind <= kFacePlusZ; ++kind) {
      const FaceShape& f = faces_[kind];
      for (int lz = 0; lz < kBrickSize; ++lz) {
        uint64_t w = exposed[kind][size_t(lz)];
        while (w) {
          const int bit = std::countr_zero(w);
          w &= w - 1;
          const double i = double(bx + (bit & 7)), j = double(by + (bit >> 3)), k = double(bz + lz);
          const double px = c.pixel_x(i, j, k), py = c.pixel_y(i, j, k);
          const uint32_t color =
              colors_ ? where.attributes->color[colors_->index(where, brick, bit & 7, bit >> 3, lz)]
                      : 0;
          draw_face(f, kind, color, px + f.corner_x, py + f.corner_y, i + j + k + 1, x_min, x_max);
        }
      }
    }
  }

  void draw_face(const FaceShape& f, uint8_t kind, uint32_t color, double ox, double oy,
                 double base_depth, int x_min, int x_max) {
    const PreviewCamera& c = out_.camera;
    const double jitter = c.jitter;
    const size_t width = size_t(out_.width);
    const int x0 = std::max(x_min, int(std::ceil(ox + f.min_x - 0.5 - jitter)));
    const int x1 = std::min(x_max, int(std::floor(ox + f.max_x - 0.5 + jitter)));
    const int y0 = std::max(0, int(std::ceil(oy + f.min_y - 0.5 - jitter)));
    const int y1 = std::min(out_.height - 1, int(std::floor(oy + f.max_y - 0.5 + jitter)));
    for (int y = y0; y <= y1; ++y) {
      double* depth_row = &out_.depth[size_t(y) * width];
      uint8_t* face_row = &out_.face[size_t(y) * width];
      uint32_t* color_row = colors_ ? &out_.color[size_t(y) * width] : nullptr;
      for (int x = x0; x <= x1; ++x) {
        double sx, sy;
        c.sample(x, y, sx, sy);
        const double dx = sx - ox, dy = sy - oy;
        const double u = f.inv00 * dx + f.inv01 * dy, v = f.inv10 * dx + f.inv11 * dy;
        const double d = base_depth + u + v;
        // Branch-free: with jittered samples the inside test is a coin toss for the predictor.
        const bool wins = (u >= -kEdgeSlack) & (u <= 1 + kEdgeSlack) & (v >= -kEdgeSlack) &
                          (v <= 1 + kEdgeSlack) & (d > depth_row[x]);
        depth_row[x] = wins ? d : depth_row[x];
        face_row[x] = wins ? kind : face_row[x];
        if (color_row) color_row[x] = wins ? color : color_row[x];
      }
    }
  }

  PreviewPixels& out_;
  const AttributeLocator* colors_;
  FaceShape faces_[4]{};
};

// The image, cleared, its rows first touched in parallel.
void clear_pixels(PreviewPixels& out, bool with_color) {
  const size_t n = size_t(out.width) * size_t(out.height);
  out.depth.resize(n);
  out.face.resize(n);
  if (with_color) out.color.resize(n);
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, size_t(out.height)),
      [&](const tbb::blocked_range<size_t>& rows) {
        const size_t begin = rows.begin() * size_t(out.width);
        const size_t end = rows.end() * size_t(out.width);
        std::fill(out.depth.begin() + ptrdiff_t(begin), out.depth.begin() + ptrdiff_t(end),
                  -std::numeric_limits<double>::infinity());
        std::fill(out.face.begin() + ptrdiff_t(begin), out.face.begin() + ptrdiff_t(end),
                  uint8_t{kNoFace});
        if (with_color)
          std::fill(out.color.begin() + ptrdiff_t(begin), out.color.begin() + ptrdiff_t(end), 0u);
      });
}

// The in-plane axes of a slice across `axis`: right and up in the picture, so that the picture is
// seen from the axis' + side (a right-handed view).
std::array<int, 2> slice_plane_axes(int axis) {
  return axis == 0   ? std::array<int, 2>{1, 2}
         : axis == 1 ? std::array<int, 2>{2, 0}
                     : std::array<int, 2>{0, 1};
}

}  // namespace

PreviewPixels render_preview(const VoxelSet& voxels, int width, int height) {
  PreviewPixels out;
  out.width = width;
  out.height = height;
  std::optional<AttributeLocator> colors;
  if (carried_attributes(voxels).color) colors.emplace(voxels);
  clear_pixels(out, colors.has_value());
  FrontToBack order(voxels);
  std::vector<BrickRef>& bricks = order.bricks();
  if (bricks.empty()) return out;
  out.camera = fit_camera(screen_bounds(bricks), width, height);
  Renderer renderer(out, colors ? &*colors : nullptr);
  renderer.place(bricks);
  // Column strips, drawn in parallel; each owns its pixels and lists its bricks in order.
  const int strips =
      std::clamp(4 * tbb::this_task_arena::max_concurrency(), 1, std::max(1, width / 32));
  const auto strip_begin = [&](int s) { return int(int64_t{width} * s / strips); };
  std::vector<std::vector<uint32_t>> in_strip(static_cast<size_t>(strips));
  for (uint32_t i = 0; i < bricks.size(); ++i) {
    const int x0 = bricks[i].x0, x1 = bricks[i].x1;
    if (x0 > x1 || bricks[i].y0 > bricks[i].y1) continue;
    int s = int(int64_t{x0} * strips / width);  // the strip of x0, up to rounding
    while (s > 0 && strip_begin(s) > x0) --s;
    while (strip_begin(s + 1) <= x0) ++s;
    for (; s < strips && strip_begin(s) <= x1; ++s) in_strip[size_t(s)].push_back(i);
  }
  tbb::parallel_for(0, strips, [&](int s) {
    renderer.draw(order, in_strip[size_t(s)], strip_begin(s), strip_begin(s + 1));
  });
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

  size_t in_layer_count = 0;
  const auto in_layer = [&](const Brick& b) {
    const int64_t c[3] = {b.coord.x, b.coord.y, b.coord.z};
    return c[axis] == layer >> 3 && !b.empty();
  };
  for_each_brick(voxels, [&](const Brick& b) { in_layer_count += in_layer(b); });
  BrickTable layer_bricks(in_layer_count);
  for_each_brick(voxels, [&](const Brick& b) {
    if (in_layer(b)) layer_bricks.insert(b);
  });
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
      const Brick* b = layer_bricks.find(voxel[0] >> 3, voxel[1] >> 3, voxel[2] >> 3);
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
