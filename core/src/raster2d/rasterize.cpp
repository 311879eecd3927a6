// The 2D rasterizer: the paths split into work items (a segment's centre line for the 1D
// targets, a whole path's fill or wide stroke), marked in parallel into one bitmap (atomic ORs,
// or private bitmaps ORed together at the end; a last-path index with atomic max), so the result
// does not depend on the order work runs in; then the marked pixels listed row by row.
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <vector>

#include "raster2d/fills.h"
#include "raster2d/line_targets.h"
#include "raster2d/marks.h"
#include "raster2d/segment_crossings.h"

namespace topovox::raster2d {

namespace {

using detail::Marks;

// One unit of parallel work: a segment's centre line, or a whole path's fill or wide stroke.
struct WorkItem {
  uint32_t path;
  int32_t contour;  // -1: the whole path (fill and/or wide stroke)
  uint32_t segment;
};

bool wide_stroke(const Path& path) {
  return path.stroke && path.stroke_width >= 1;
}

// Every path's fill or wide stroke as one item; a thin stroke's segments one item each (the
// center target fills every path and strokes none).
std::vector<WorkItem> work_items(const RasterInput& input, Target2D target) {
  const bool fill_all = target == Target2D::kCenter;
  std::vector<WorkItem> items;
  for (uint32_t p = 0; p < input.paths.size(); ++p) {
    const Path& path = input.paths[p];
    const bool thin_stroke = !fill_all && path.stroke && path.stroke_width < 1;
    if (fill_all || path.fill || wide_stroke(path)) items.push_back({p, -1, 0});
    if (!thin_stroke) continue;
    for (int32_t c = 0; c < int32_t(path.contours.size()); ++c)
      for (uint32_t s = 0; s < path.contours[size_t(c)].segments.size(); ++s) {
        if (detail::is_point(path.contours[size_t(c)].segments[s])) continue;
        items.push_back({p, c, s});
      }
  }
  return items;
}

// Marks one item; returns the crossings found.
uint64_t mark_item(const RasterInput& input, const RasterOptions& options, const WorkItem& item,
                   Marks& marks) {
  const Path& path = input.paths[item.path];
  const bool fill_all = options.target == Target2D::kCenter;
  if (item.contour < 0) {
    uint64_t n = 0;
    if (fill_all || path.fill)
      n += detail::fill_contours(path.contours, path.fill_rule, marks, item.path);
    if (!fill_all && wide_stroke(path)) n += detail::stroke_outline(path, marks, item.path);
    return n;
  }
  const Segment& s = path.contours[size_t(item.contour)].segments[item.segment];
  return detail::rasterize_centre_line(detail::make_curve(s), options.target, options.foam_seed,
                                       marks, item.path);
}

// The image's bitmap and, when asked for, its path index. Workers mark private bitmaps (no
// atomic read-modify-writes in the hot loop) while they cost at most 64 MiB together; a shared
// atomic one otherwise, and always with the path index.
class Bitmap {
 public:
  Bitmap(const RasterInput& input, const RasterOptions& options, int threads)
      : width_(input.width),
        height_(input.height),
        words_(Marks::words(input.width, input.height)),
        bits_(words_, 0),
        index_(options.path_index ? size_t(input.width) * size_t(input.height) : 0),
        private_bits_(!options.path_index && words_ * 8 * size_t(threads) <= (size_t{64} << 20)),
        shared_(input.width, input.height, bits_.data(), true,
                options.path_index ? index_.data() : nullptr) {}

  // The marks a worker thread writes to.
  Marks for_this_thread() {
    if (!private_bits_) return shared_;
    std::vector<uint64_t>& mine = private_words_.local();
    if (mine.empty()) mine.assign(words_, 0);
    return Marks(width_, height_, mine.data(), false, nullptr);
  }
  // ORs the private bitmaps into the shared one.
  void merge(tbb::task_arena& arena) {
    if (!private_bits_) return;
    arena.execute([&] {
      tbb::parallel_for(tbb::blocked_range<size_t>(0, words_, 4096),
                        [&](const tbb::blocked_range<size_t>& r) {
                          for (const std::vector<uint64_t>& mine : private_words_)
                            for (size_t i = r.begin(); i != r.end(); ++i) bits_[i] |= mine[i];
                        });
    });
  }
  const Marks& marks() const { return shared_; }

 private:
  int width_, height_;
  size_t words_;
  std::vector<uint64_t> bits_;
  std::vector<uint32_t> index_;
  bool private_bits_;
  Marks shared_;
  tbb::enumerable_thread_specific<std::vector<uint64_t>> private_words_;
};

// Marks every item in parallel, checking the cancel token per block of items. Returns the
// crossings found.
uint64_t mark_items(const RasterInput& input, const RasterOptions& options,
                    const std::vector<WorkItem>& items, Bitmap& bitmap, tbb::task_arena& arena) {
  std::atomic<uint64_t> crossings{0};
  std::atomic<bool> stop{false};
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, items.size(), 16),
                      [&](const tbb::blocked_range<size_t>& r) {
                        if (stop.load(std::memory_order_relaxed)) return;
                        if (options.cancel && options.cancel->stop_requested()) {
                          stop = true;
                          return;
                        }
                        Marks marks = bitmap.for_this_thread();
                        uint64_t n = 0;
                        for (size_t i = r.begin(); i != r.end(); ++i)
                          n += mark_item(input, options, items[i], marks);
                        crossings.fetch_add(n, std::memory_order_relaxed);
                      });
  });
  if (options.cancel) options.cancel->check();
  if (stop) throw Error(StatusCode::kCancelled, "rasterize: cancelled");
  return crossings.load();
}

// The marked pixels row by row (blocks of rows in parallel, then concatenated in order), and
// their path indices when asked for.
void list_pixels(const Marks& marks, bool path_index, tbb::task_arena& arena,
                 RasterResult& result) {
  const int h = marks.height();
  const int block = 64;
  const int blocks = (h + block - 1) / block;
  std::vector<std::vector<Pixel>> parts(static_cast<size_t>(blocks));
  std::vector<std::vector<uint32_t>> part_index(static_cast<size_t>(blocks));
  arena.execute([&] {
    tbb::parallel_for(0, blocks, [&](int b) {
      const int y0 = b * block, y1 = std::min(h, (b + 1) * block);
      size_t n = 0;
      for (int y = y0; y < y1; y += 8)
        for (size_t tx = 0; tx < marks.tiles_x(); ++tx)
          n += size_t(std::popcount(marks.tile(y, tx)));
      std::vector<Pixel>& out = parts[size_t(b)];
      out.resize(n);
      Pixel* o = out.data();
      for (int y = y0; y < y1; ++y)
        for (size_t tx = 0; tx < marks.tiles_x(); ++tx) {
          unsigned row = marks.row_bits(y, tx);
          while (row) {
            *o++ = {int(tx * 8) + std::countr_zero(row), y};
            row &= row - 1;
          }
        }
      if (path_index) {
        part_index[size_t(b)].reserve(n);
        for (const Pixel& p : out) part_index[size_t(b)].push_back(marks.index_at(p.x, p.y) - 1);
      }
    });
  });
  size_t total = 0;
  for (const auto& p : parts) total += p.size();
  result.pixels.reserve(total);
  for (const auto& p : parts) result.pixels.insert(result.pixels.end(), p.begin(), p.end());
  if (path_index) {
    result.path_of_pixel.reserve(total);
    for (const auto& p : part_index)
      result.path_of_pixel.insert(result.path_of_pixel.end(), p.begin(), p.end());
  }
}

double seconds_between(std::chrono::steady_clock::time_point a,
                       std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

}  // namespace

RasterResult rasterize(const RasterInput& input, const RasterOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  throw_if_error(validate(input, options));
  if (options.cancel) options.cancel->check();
  RasterResult result;
  result.width = input.width;
  result.height = input.height;
  const int threads =
      options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency();
  Bitmap bitmap(input, options, threads);
  const std::vector<WorkItem> items = work_items(input, options.target);
  result.stats.segments = 0;
  for (const Path& p : input.paths)
    for (const Contour& c : p.contours) result.stats.segments += c.segments.size();

  tbb::task_arena arena(threads);
  result.stats.crossings = mark_items(input, options, items, bitmap, arena);
  bitmap.merge(arena);
  const auto t_list = std::chrono::steady_clock::now();
  result.stats.mark_seconds = seconds_between(t0, t_list);
  list_pixels(bitmap.marks(), options.path_index, arena, result);
  const auto t_end = std::chrono::steady_clock::now();
  result.stats.list_seconds = seconds_between(t_list, t_end);
  result.stats.seconds = seconds_between(t0, t_end);
  return result;
}

}  // namespace topovox::raster2d
