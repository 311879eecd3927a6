// estimate_memory: a bound on what rasterize() allocates, from the image size, the options and
// each path's bounding box, computed before anything image-sized exists.
#include <algorithm>
#include <bit>
#include <cmath>

#include "raster2d/fills.h"
#include "raster2d/marks.h"
#include "raster2d/work_items.h"

namespace topovox::raster2d {

namespace {

using detail::floor_i;

// A box of the plane, empty until a point is added.
struct Box {
  double x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
  void add(Point p) {
    x0 = std::min(x0, p.x);
    y0 = std::min(y0, p.y);
    x1 = std::max(x1, p.x);
    y1 = std::max(y1, p.y);
  }
  void add(const Segment& s) {
    for (int k = 0; k < detail::control_point_count(s); ++k) add(s.p[size_t(k)]);
  }
  bool empty() const { return !(x0 <= x1); }
};

// The pixels [x_lo, x_hi] x [y_lo, y_hi] of the image within `reach` of the box.
struct PixelSpan {
  int64_t x_lo, x_hi, y_lo, y_hi;
  uint64_t width() const { return x_lo > x_hi ? 0 : uint64_t(x_hi - x_lo + 1); }
  uint64_t height() const { return y_lo > y_hi ? 0 : uint64_t(y_hi - y_lo + 1); }
  uint64_t area() const { return width() * height(); }
};

PixelSpan pixels_near(const Box& b, double reach, int w, int h) {
  if (b.empty()) return {0, -1, 0, -1};
  return {
      std::max<int64_t>(floor_i(b.x0 - reach), 0), std::min<int64_t>(floor_i(b.x1 + reach), w - 1),
      std::max<int64_t>(floor_i(b.y0 - reach), 0), std::min<int64_t>(floor_i(b.y1 + reach), h - 1)};
}

// The pixels a path can mark: a fill or wide stroke within its box (grown by the stroke's reach,
// h sqrt(2) at a square cap's corners); a centre line, per segment, at most 3 new pixels per
// lattice line crossed by each of its at most 5 pieces monotone in x and y (within the image),
// and never more than its box grown by the conservative ties' pixel.
uint64_t pixel_reach(const Path& path, Target2D target, int w, int h) {
  const bool fill_all = target == Target2D::kCenter;
  uint64_t n = 0;
  if (fill_all || path.fill || detail::wide_stroke(path)) {
    Box box;
    for (const Contour& c : path.contours)
      for (const Segment& s : c.segments) box.add(s);
    const double reach =
        !fill_all && detail::wide_stroke(path) ? 0.5 * path.stroke_width * std::sqrt(2.0) : 0;
    n += pixels_near(box, reach + 1, w, h).area();
  }
  if (!fill_all && path.stroke && !detail::wide_stroke(path))
    for (const Contour& c : path.contours)
      for (const Segment& s : c.segments) {
        Box box;
        box.add(s);
        const PixelSpan near = pixels_near(box, 2, w, h);
        n += std::min(near.area(), 24 * (near.width() + near.height() + 8));
      }
  return n;
}

// The crossings a fill of the path holds at once (fill_edges): one band (at most
// kFillBandCrossings, or one row's, 3 per edge), and never more than the path's edges can have.
uint64_t fill_crossings_held(const Path& path, int h) {
  uint64_t edges = 0, total = 0;
  for (const Contour& c : path.contours) {
    edges += c.segments.size() + 1;
    for (const Segment& s : c.segments) total += detail::row_crossing_bound(s, h);
    total += uint64_t(h);  // the closing line
  }
  return std::min(total, std::max(detail::kFillBandCrossings, 3 * edges));
}

// What one work item of the path holds while it runs: a fill's crossings (a vector grown by
// doubling: up to the next power of two) and its band plan; a wide stroke's offset samples, quads
// and run edges (at most 4 per quad and the two end rungs, doubled) and a run's crossings (its
// edges are lines, one crossing per row each, fewer than a band in any one row).
uint64_t item_working(const Path& path, Target2D target, int h) {
  const bool fill_all = target == Target2D::kCenter;
  uint64_t bytes = 0;
  const uint64_t band_plan = 24 * (uint64_t(h) + 1);
  if (fill_all || path.fill)
    bytes = std::bit_ceil(fill_crossings_held(path, h)) * detail::kFillCrossingBytes + band_plan;
  if (!fill_all && detail::wide_stroke(path)) {
    const uint64_t chords = detail::kMaxStrokeChords + 1;
    const uint64_t run_crossings =
        std::min(detail::kFillBandCrossings, (4 * chords + 2) * uint64_t(h));
    const uint64_t stroke = chords * (16 + 16 + 24) + 2 * (4 * chords + 2) * 40 +
                            std::bit_ceil(run_crossings) * detail::kFillCrossingBytes + band_plan;
    bytes = std::max(bytes, stroke);
  }
  return bytes;
}

}  // namespace

RasterMemoryEstimate estimate_memory(const RasterInput& input, const RasterOptions& options) {
  RasterMemoryEstimate e;
  const int w = input.width, h = input.height;
  const int threads = detail::worker_threads(options);
  const uint64_t words = detail::Marks::words(w, h);
  const bool rank = options.path_index && input.paths.size() > 1;
  e.image = words * 8 +
            (detail::private_bitmaps(words, threads) ? words * 8 * uint64_t(threads) : 0) +
            (rank ? detail::PixelRanks::bytes(w, h) : 0);

  uint64_t pixels = 0, items = 0, per_item = 0;
  detail::for_each_work_item(input, options.target, [&](const detail::WorkItem&) { ++items; });
  for (const Path& p : input.paths) {
    pixels += pixel_reach(p, options.target, w, h);
    per_item = std::max(per_item, item_working(p, options.target, h));
  }
  if (options.target == Target2D::kFoam)  // 4 candidates per crossing of 3 lines per pixel edge
    per_item = std::max(per_item, 16 * 4 * 3 * (uint64_t(w) + uint64_t(h) + 6));
  pixels = std::min(pixels, uint64_t(w) * uint64_t(h));
  e.pixels = pixels * (options.path_index ? 12 : 8);
  // At most one item per worker at a time; the item list (grown by doubling) and the listing's
  // row-block offsets.
  e.working = per_item * std::min(uint64_t(threads), items) + 2 * items * sizeof(detail::WorkItem) +
              (uint64_t(h) / 64 + 2) * sizeof(size_t) + (uint64_t{1} << 20);
  return e;
}

}  // namespace topovox::raster2d
