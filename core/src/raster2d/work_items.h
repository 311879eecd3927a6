// The rasterizer's units of parallel work, its worker count and its bitmaps' layout: shared by
// rasterize() and estimate_memory(), so the estimate counts what the call allocates.
#pragma once

#include <cstddef>
#include <cstdint>

#include "raster2d/segment_crossings.h"
#include "topovox/raster2d.h"

namespace topovox::raster2d::detail {

// One unit of parallel work: a segment's centre line, or a whole path's fill or wide stroke.
struct WorkItem {
  uint32_t path;
  int32_t contour;  // -1: the whole path (fill and/or wide stroke)
  uint32_t segment;
};

inline bool wide_stroke(const Path& path) {
  return path.stroke && path.stroke_width >= 1;
}

// Calls f(WorkItem) for every path's fill or wide stroke (one item each) and every segment of a
// thin stroke (the center target fills every path and strokes none), in input order.
template <class F>
void for_each_work_item(const RasterInput& input, Target2D target, F&& f) {
  const bool fill_all = target == Target2D::kCenter;
  for (uint32_t p = 0; p < input.paths.size(); ++p) {
    const Path& path = input.paths[p];
    const bool thin_stroke = !fill_all && path.stroke && path.stroke_width < 1;
    if (fill_all || path.fill || wide_stroke(path)) f(WorkItem{p, -1, 0});
    if (!thin_stroke) continue;
    for (int32_t c = 0; c < int32_t(path.contours.size()); ++c)
      for (uint32_t s = 0; s < path.contours[size_t(c)].segments.size(); ++s)
        if (!is_point(path.contours[size_t(c)].segments[s])) f(WorkItem{p, c, s});
  }
}

// The worker threads of a call: options.threads, or all of the caller's arena.
int worker_threads(const RasterOptions& options);

// Workers mark bitmaps of their own (no atomic read-modify-writes in the hot loop) while these
// cost at most 64 MiB together; one shared atomic bitmap otherwise.
inline bool private_bitmaps(size_t words, int threads) {
  return words * sizeof(uint64_t) * size_t(threads) <= (size_t{64} << 20);
}

}  // namespace topovox::raster2d::detail
