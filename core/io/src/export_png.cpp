// The .png writer: an orthographic three-quarter view of the voxels, z-buffered and flat-shaded
// (in the voxels' own colours when the set carries them), encoded with zlib (export_png_encode.h).
//
// Camera: looks along (-1,-1,-1) from the +x+y+z side with z up, so only the +x, +y and +z faces
// of a voxel can face it. A face is drawn only where the neighbouring voxel in its direction is
// empty; the picture fits the projected voxels with a small margin. Screen axes, in lattice units:
//   right = (-1, 1, 0) / sqrt(2),  up = (-1, -1, 2) / sqrt(6),  towards the camera = (1, 1, 1).
// The depth towards the camera of a lattice point is x + y + z, so a face point at (u, v) in the
// unit square of voxel (i,j,k)'s face has depth i + j + k + 1 + u + v for all three face kinds.
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <unordered_map>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "export_formats.h"
#include "export_png_encode.h"

namespace topovox::io::detail {

namespace {

constexpr int kMaxImageSide = 16384;
constexpr double kMarginFraction = 0.04;  // of the image size, on every side
// zlib level 0..9. Flat-shaded pictures compress well at a low level: at 800^2 (bunny00 at 1024)
// level 2 takes 12 ms for 200 KB, level 6 45 ms for 147 KB; the Sub and Up filters compress these
// pictures worse than none at every level (bench/results/issue14-preview.md).
constexpr int kPngCompressionLevel = 2;
constexpr double kJitterBelow = 2.0;  // pixels per voxel edge below which samples jitter
constexpr double kJitter = 0.5;       // by up to this many pixels: anywhere in the pixel

enum FaceKind : uint8_t { kNoFace = 0, kFacePlusX = 1, kFacePlusY = 2, kFacePlusZ = 3 };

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

uint64_t brick_key(int64_t bx, int64_t by, int64_t bz) {
  return (uint64_t(bz) & 0x1FFFFF) << 42 | (uint64_t(by) & 0x1FFFFF) << 21 |
         (uint64_t(bx) & 0x1FFFFF);
}

// Extents of the voxels in the screen plane, in lattice units along the screen axes: voxel (i,j,k)
// covers a = j - i in [a - 1, a + 1] (times 1/sqrt(2)) across and b = 2k - i - j in [b - 2, b + 2]
// (times 1/sqrt(6)) up. Fitting these, not the occupied box's corners, fills the image.
struct ScreenBounds {
  int64_t min_a = INT64_MAX, max_a = INT64_MIN, min_b = INT64_MAX, max_b = INT64_MIN;
};

// A brick, its +x, +y and +z neighbours (null when absent), its depth towards the camera, and
// (once the view is fitted) the pixel centres its cube can cover, so that drawing never has to
// touch bricks that are out of view.
struct BrickRef {
  const Brick* brick;
  const Brick* next[3];
  int64_t depth;  // bx + by + bz
  int x0 = 0, x1 = -1, y0 = 0, y1 = -1;
};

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

// The faces of a brick that the camera can see: bit set where the voxel is occupied and its
// neighbour in +x (index 1), +y (2) or +z (3) is empty. Index 0 is unused.
void exposed_faces(const BrickRef& r, std::array<uint64_t, 8> (&exposed)[4]) {
  constexpr uint64_t kColumn0 = 0x0101010101010101ull;  // local x == 0
  constexpr uint64_t kColumn7 = kColumn0 << 7;          // local x == 7
  constexpr uint64_t kRow0 = 0xFFull;                   // local y == 0
  const Brick& b = *r.brick;
  for (size_t lz = 0; lz < 8; ++lz) {
    const uint64_t m = b.mask[lz];
    const uint64_t next_x =
        ((m >> 1) & ~kColumn7) | (r.next[0] ? (r.next[0]->mask[lz] & kColumn0) << 7 : 0);
    const uint64_t next_y = (m >> 8) | (r.next[1] ? (r.next[1]->mask[lz] & kRow0) << 56 : 0);
    const uint64_t next_z = lz < 7 ? b.mask[lz + 1] : (r.next[2] ? r.next[2]->mask[0] : 0);
    exposed[kFacePlusX][lz] = m & ~next_x;
    exposed[kFacePlusY][lz] = m & ~next_y;
    exposed[kFacePlusZ][lz] = m & ~next_z;
  }
}

class Renderer {
 public:
  // With `colors` (a set that carries colour), each pixel keeps the colour of the voxel whose
  // face it shows and is shaded in it; otherwise in the one base colour.
  Renderer(int width, int height, const AttributeLocator* colors)
      : width_(width), height_(height), colors_(colors) {
    depth_.assign(size_t(width) * size_t(height), -std::numeric_limits<double>::infinity());
    face_.assign(size_t(width) * size_t(height), kNoFace);
    if (colors_) color_.assign(face_.size(), 0);
  }

  // Fits the voxels' projection into the image, with a margin.
  void fit(const ScreenBounds& bounds) {
    const double sx_min = double(bounds.min_a - 1) * kInvSqrt2;
    const double sx_max = double(bounds.max_a + 1) * kInvSqrt2;
    const double sy_min = double(bounds.min_b - 2) * kInvSqrt6;
    const double sy_max = double(bounds.max_b + 2) * kInvSqrt6;
    const double margin = kMarginFraction * std::min(width_, height_);
    const double avail_x = std::max(1.0, width_ - 2 * margin);
    const double avail_y = std::max(1.0, height_ - 2 * margin);
    const double s = std::min(avail_x / (sx_max - sx_min), avail_y / (sy_max - sy_min));
    // Pixel position of lattice point p: (origin_x + p . step_x, origin_y + p . step_y).
    const double mid_sx = 0.5 * (sx_min + sx_max), mid_sy = 0.5 * (sy_min + sy_max);
    scale_ = s;
    jitter_ = s < kJitterBelow ? kJitter : 0.0;
    origin_x_ = 0.5 * width_ - s * mid_sx;
    origin_y_ = 0.5 * height_ + s * mid_sy;  // image rows grow downwards
    step_x_ = {-s * kInvSqrt2, s * kInvSqrt2, 0};
    step_y_ = {s * kInvSqrt6, s * kInvSqrt6, -2 * s * kInvSqrt6};
    const double ex_x = step_x_[0], ex_y = step_y_[0];
    const double ey_x = step_x_[1], ey_y = step_y_[1];
    const double ez_x = step_x_[2], ez_y = step_y_[2];
    faces_[kFacePlusX] = make_face(ex_x, ex_y, ey_x, ey_y, ez_x, ez_y);  // (i+1, j+u, k+v)
    faces_[kFacePlusY] = make_face(ey_x, ey_y, ex_x, ex_y, ez_x, ez_y);  // (i+u, j+1, k+v)
    faces_[kFacePlusZ] = make_face(ez_x, ez_y, ex_x, ex_y, ey_x, ey_y);  // (i+u, j+v, k+1)
  }

  // Sets the pixel box of every brick: the pixel centres its cube can cover.
  void place(std::vector<BrickRef>& bricks) const {
    for (BrickRef& r : bricks) {
      const double a0 = double(brick_a(*r.brick)), b0 = double(brick_b(*r.brick));
      const double left = origin_x_ + scale_ * kInvSqrt2 * (a0 - 8);
      const double right = origin_x_ + scale_ * kInvSqrt2 * (a0 + 8);
      const double top = origin_y_ - scale_ * kInvSqrt6 * (b0 + 16);
      const double bottom = origin_y_ - scale_ * kInvSqrt6 * (b0 - 16);
      // The fit keeps every voxel inside the image; the clamps only guard the conversions.
      r.x0 = std::max(0, int(std::max(std::ceil(left - 0.5 - jitter_), -1.0)));
      r.x1 = std::min(width_ - 1, int(std::min(std::floor(right - 0.5 + jitter_), double(width_))));
      r.y0 = std::max(0, int(std::max(std::ceil(top - 0.5 - jitter_), -1.0)));
      r.y1 =
          std::min(height_ - 1, int(std::min(std::floor(bottom - 0.5 + jitter_), double(height_))));
    }
  }

  // Draws `order` (indices into the placed `bricks`, front to back) into image columns
  // [x_begin, x_end). Different column ranges touch disjoint pixels, so they may be drawn
  // concurrently.
  void draw(const std::vector<BrickRef>& bricks, const std::vector<uint32_t>& order, int x_begin,
            int x_end) {
    for (uint32_t index : order) {
      const BrickRef& r = bricks[index];
      const int x0 = std::max(x_begin, r.x0), x1 = std::min(x_end - 1, r.x1);
      if (x0 > x1 || r.y0 > r.y1) continue;
      if (hidden(x0, x1, r.y0, r.y1, double(8 * r.depth + 24))) continue;
      std::array<uint64_t, 8> exposed[4];
      exposed_faces(r, exposed);
      draw_faces(*r.brick, exposed, x0, x1);
    }
  }

  // RGB, rows top to bottom: shade per face kind, darker with distance from the camera.
  std::vector<uint8_t> shade() const {
    double d_min = std::numeric_limits<double>::infinity(), d_max = -d_min;
    for (size_t p = 0; p < face_.size(); ++p) {
      if (face_[p] == kNoFace) continue;
      d_min = std::min(d_min, depth_[p]);
      d_max = std::max(d_max, depth_[p]);
    }
    const double d_range = d_max > d_min ? d_max - d_min : 1.0;
    static constexpr double kBase[3] = {0.93, 0.62, 0.33};
    static constexpr double kFaceLight[4] = {0, 0.72, 0.52, 1.0};  // +x, +y, +z (top)
    static constexpr uint8_t kBackground[3] = {238, 240, 243};
    std::vector<uint8_t> rgb(face_.size() * 3);
    for (size_t p = 0; p < face_.size(); ++p) {
      uint8_t* px = &rgb[3 * p];
      if (face_[p] == kNoFace) {
        std::copy(kBackground, kBackground + 3, px);
        continue;
      }
      const double light = kFaceLight[face_[p]] * (0.7 + 0.3 * (depth_[p] - d_min) / d_range);
      if (colors_) {
        // The voxel's colour lit in linear light, encoded back to sRGB.
        const std::array<float, 4> linear = unpack_rgba8(color_[p]);
        for (int c = 0; c < 3; ++c)
          px[c] = uint8_t(std::lround(255.0 * linear_to_srgb(float(linear[size_t(c)] * light))));
        continue;
      }
      for (int c = 0; c < 3; ++c) px[c] = uint8_t(std::lround(255.0 * kBase[c] * light));
    }
    return rgb;
  }

 private:
  static constexpr double kInvSqrt2 = 0.70710678118654752440;
  static constexpr double kInvSqrt6 = 0.40824829046386301637;
  // Slack in face coordinates so that pixel centres on a shared edge are not lost to rounding.
  static constexpr double kEdgeSlack = 1e-9;

  // True when every pixel of the box is already nearer than `nearest`, the brick's nearest depth.
  bool hidden(int x0, int x1, int y0, int y1, double nearest) const {
    for (int y = y0; y <= y1; ++y) {
      const double* row = &depth_[size_t(y) * size_t(width_)];
      for (int x = x0; x <= x1; ++x)
        if (row[x] < nearest) return false;
    }
    return true;
  }

  void draw_faces(const Brick& brick, const std::array<uint64_t, 8> (&exposed)[4], int x_min,
                  int x_max) {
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
          const double px = origin_x_ + i * step_x_[0] + j * step_x_[1] + k * step_x_[2];
          const double py = origin_y_ + i * step_y_[0] + j * step_y_[1] + k * step_y_[2];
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
    const int x0 = std::max(x_min, int(std::ceil(ox + f.min_x - 0.5 - jitter_)));
    const int x1 = std::min(x_max, int(std::floor(ox + f.max_x - 0.5 + jitter_)));
    const int y0 = std::max(0, int(std::ceil(oy + f.min_y - 0.5 - jitter_)));
    const int y1 = std::min(height_ - 1, int(std::floor(oy + f.max_y - 0.5 + jitter_)));
    for (int y = y0; y <= y1; ++y) {
      double* depth_row = &depth_[size_t(y) * size_t(width_)];
      uint8_t* face_row = &face_[size_t(y) * size_t(width_)];
      uint32_t* color_row = colors_ ? &color_[size_t(y) * size_t(width_)] : nullptr;
      for (int x = x0; x <= x1; ++x) {
        double sx = x + 0.5, sy = y + 0.5;
        if (jitter_ > 0) sample_offset(x, y, sx, sy);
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

  // Moves pixel (x,y)'s sample point by a fixed pseudo-random offset within +-jitter_: when voxels
  // are smaller than pixels, regular sampling beats with the voxel lattice into moire rings;
  // jittered sampling turns that into fine noise.
  void sample_offset(int x, int y, double& sx, double& sy) const {
    uint32_t h = uint32_t(x) * 0x9E3779B1u ^ uint32_t(y) * 0x85EBCA77u;
    h ^= h >> 15;
    h *= 0x2C1B3C6Du;
    h ^= h >> 12;
    sx += jitter_ * (double(h & 0xFFFF) * (2.0 / 65536) - 1);
    sy += jitter_ * (double(h >> 16) * (2.0 / 65536) - 1);
  }

  int width_, height_;
  std::vector<double> depth_;
  std::vector<uint8_t> face_;
  const AttributeLocator* colors_;
  std::vector<uint32_t> color_;  // RGBA8 of the voxel shown, with colors_
  double scale_ = 1, origin_x_ = 0, origin_y_ = 0;
  double jitter_ = 0;  // sample offset range in pixels, 0 for pixel centres
  std::array<double, 3> step_x_{}, step_y_{};
  FaceShape faces_[4]{};
};

// The in-plane axes of a slice across `axis`: right and up in the picture, so that the picture is
// seen from the axis' + side (a right-handed view).
std::array<int, 2> slice_plane_axes(int axis) {
  return axis == 0   ? std::array<int, 2>{1, 2}
         : axis == 1 ? std::array<int, 2>{2, 0}
                     : std::array<int, 2>{0, 1};
}

// The slice picture of PngOptions: each pixel centre looks up the voxel under it, so the cost is
// one hash lookup per pixel, whatever the grid size.
void write_slice_png(FileSink& out, const VoxelSet& voxels, const PngOptions& options) {
  const Grid& g = voxels.grid();
  if (options.slice_axis < 0 || options.slice_axis > 2)
    throw Error(StatusCode::kInvalidArgument, out.path() + ": png slice axis " +
                                                  std::to_string(options.slice_axis) +
                                                  " is not 0, 1 or 2 (x, y or z)");
  const size_t axis = size_t(options.slice_axis);
  const int64_t layer = options.slice < 0 ? g.dims[axis] / 2 : options.slice;
  if (layer >= g.dims[axis])
    throw Error(StatusCode::kInvalidArgument,
                out.path() + ": png slice " + std::to_string(layer) + " is outside the grid (0.." +
                    std::to_string(g.dims[axis] - 1) + " across " + "xyz"[axis] + ")");
  const std::array<int, 2> plane = slice_plane_axes(options.slice_axis);
  const int64_t du = g.dims[size_t(plane[0])], dv = g.dims[size_t(plane[1])];

  std::unordered_map<uint64_t, const Brick*> in_layer;  // bricks of the layer by coordinate
  for_each_brick(voxels, [&](const Brick& b) {
    const int64_t c[3] = {b.coord.x, b.coord.y, b.coord.z};
    if (c[axis] == layer >> 3 && !b.empty()) in_layer.emplace(brick_key(c[0], c[1], c[2]), &b);
  });
  const AttributeSet carried = carried_attributes(voxels);
  std::optional<AttributeLocator> locator;
  if (carried.color || carried.material) locator.emplace(voxels);
  const auto colour_of = [&](const Brick& b, int lx, int ly, int lz) -> uint32_t {
    if (!locator) return 0xFF549EEDu;  // the view's base colour (kBase)
    const AttributeLocator::Where where = locator->find(b);
    const uint64_t n = locator->index(where, b, lx, ly, lz);
    return carried.color ? where.attributes->color[n] : label_color(where.attributes->material[n]);
  };

  // Fit the grid's du x dv cells into the image, centred, square cells.
  const double scale =
      std::min(double(options.width) / double(du), double(options.height) / double(dv));
  const double left = 0.5 * (double(options.width) - scale * double(du));
  const double top = 0.5 * (double(options.height) - scale * double(dv));
  static constexpr uint8_t kBackground[3] = {238, 240, 243};
  std::vector<uint8_t> rgb(size_t(options.width) * size_t(options.height) * 3);
  for (int y = 0; y < options.height; ++y)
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
      const auto it = in_layer.find(brick_key(voxel[0] >> 3, voxel[1] >> 3, voxel[2] >> 3));
      const int lx = int(voxel[0] & 7), ly = int(voxel[1] & 7), lz = int(voxel[2] & 7);
      if (it == in_layer.end() || !it->second->test(lx, ly, lz)) {
        std::fill(px, px + 3, uint8_t{255});
        continue;
      }
      const uint32_t c = colour_of(*it->second, lx, ly, lz);
      for (int ch = 0; ch < 3; ++ch) px[ch] = uint8_t(c >> (8 * ch));
    }
  write_rgb_png(out, options.width, options.height, rgb.data(), kPngCompressionLevel);
}

}  // namespace

void write_png(FileSink& out, const VoxelSet& voxels, const PngOptions& options) {  // in the module
  if (options.width < 1 || options.width > kMaxImageSide || options.height < 1 ||
      options.height > kMaxImageSide)
    throw Error(StatusCode::kInvalidArgument,
                out.path() + ": png size " + std::to_string(options.width) + "x" +
                    std::to_string(options.height) + " is outside [1, " +
                    std::to_string(kMaxImageSide) + "] per side");
  if (options.slice_axis != -1) {
    write_slice_png(out, voxels, options);
    return;
  }

  // The set's bricks in place (a coordinate occurs once), with their neighbours found by hash once
  // per brick: exposure is then a few word operations per brick instead of three
  // VoxelLookup::contains calls per voxel.
  std::unordered_map<uint64_t, const Brick*> by_coord;
  by_coord.reserve(voxels.brick_count());
  std::vector<BrickRef> bricks;
  bricks.reserve(voxels.brick_count());
  for_each_brick(voxels, [&](const Brick& b) {
    if (b.empty()) return;
    by_coord.emplace(brick_key(b.coord.x, b.coord.y, b.coord.z), &b);
    bricks.push_back({&b, {nullptr, nullptr, nullptr}, int64_t{b.coord.x} + b.coord.y + b.coord.z});
  });
  for (BrickRef& r : bricks) {
    const BrickCoord c = r.brick->coord;
    const uint64_t keys[3] = {brick_key(int64_t{c.x} + 1, c.y, c.z),
                              brick_key(c.x, int64_t{c.y} + 1, c.z),
                              brick_key(c.x, c.y, int64_t{c.z} + 1)};
    for (int a = 0; a < 3; ++a) {
      const auto it = by_coord.find(keys[a]);
      r.next[a] = it == by_coord.end() ? nullptr : it->second;
    }
  }
  // Front to back, so that bricks behind finished surfaces are skipped whole; ties by coordinate,
  // so that the picture does not depend on how the set is split into tiles.
  std::sort(bricks.begin(), bricks.end(), [](const BrickRef& a, const BrickRef& b) {
    if (a.depth != b.depth) return a.depth > b.depth;
    return a.brick->coord < b.brick->coord;
  });

  std::optional<AttributeLocator> colors;
  if (carried_attributes(voxels).color) colors.emplace(voxels);
  Renderer renderer(options.width, options.height, colors ? &*colors : nullptr);
  if (!bricks.empty()) {
    renderer.fit(screen_bounds(bricks));
    renderer.place(bricks);
    // Column strips, drawn in parallel; each owns its pixels and lists its bricks in order.
    const int strips =
        std::clamp(4 * tbb::this_task_arena::max_concurrency(), 1, std::max(1, options.width / 32));
    const auto strip_begin = [&](int s) { return int(int64_t{options.width} * s / strips); };
    std::vector<std::vector<uint32_t>> order(static_cast<size_t>(strips));
    for (uint32_t i = 0; i < bricks.size(); ++i) {
      if (bricks[i].x0 > bricks[i].x1 || bricks[i].y0 > bricks[i].y1) continue;
      for (int s = 0; s < strips; ++s)
        if (bricks[i].x0 < strip_begin(s + 1) && bricks[i].x1 >= strip_begin(s))
          order[size_t(s)].push_back(i);
    }
    tbb::parallel_for(0, strips, [&](int s) {
      renderer.draw(bricks, order[size_t(s)], strip_begin(s), strip_begin(s + 1));
    });
  }
  const std::vector<uint8_t> rgb = renderer.shade();

  write_rgb_png(out, options.width, options.height, rgb.data(), kPngCompressionLevel);
}

}  // namespace topovox::io::detail

// Entry point of the libtopovox_png module (see modules.cpp for why it is one).
extern "C" __attribute__((visibility("default"))) void topovox_png_write(
    topovox::io::detail::FileSink& out, const topovox::VoxelSet& voxels,
    const topovox::io::PngOptions& options) {
  topovox::io::detail::write_png(out, voxels, options);
}
