// The 2D rasterizer: the paths split into work items (a segment's centre line for the 1D
// targets, a whole path's fill or wide stroke), marked in parallel into one bitmap (atomic ORs,
// or private bitmaps ORed together at the end), so the result does not depend on the order work
// runs in; then the marked pixels listed row by row; with path_index, the same items marked again
// into the listed pixels' slots (a last-path index with atomic max).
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
#include "raster2d/work_items.h"
#include "raster2d/work_poll.h"

namespace topovox::raster2d {

namespace detail {

int worker_threads(const RasterOptions& options) {
  return options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency();
}

}  // namespace detail

namespace {

using detail::Marks;
using detail::PixelRanks;
using detail::WorkItem;
using detail::WorkPoll;

std::vector<WorkItem> work_items(const RasterInput& input, Target2D target) {
  std::vector<WorkItem> items;
  detail::for_each_work_item(input, target, [&](const WorkItem& item) { items.push_back(item); });
  return items;
}

// Marks one item; returns the crossings found.
uint64_t mark_item(const RasterInput& input, const RasterOptions& options, const WorkItem& item,
                   Marks& marks, WorkPoll& poll) {
  const Path& path = input.paths[item.path];
  const bool fill_all = options.target == Target2D::kCenter;
  if (item.contour < 0) {
    uint64_t n = 0;
    if (fill_all || path.fill)
      n += detail::fill_contours(path.contours, path.fill_rule, marks, item.path, poll);
    if (!fill_all && detail::wide_stroke(path))
      n += detail::stroke_outline(path, marks, item.path, poll);
    return n;
  }
  const Segment& s = path.contours[size_t(item.contour)].segments[item.segment];
  return detail::rasterize_centre_line(detail::make_curve(s), options.target, options.foam_seed,
                                       marks, item.path, poll);
}

// The image's bitmap: private bitmaps per worker when they fit (detail::private_bitmaps), a
// shared atomic one otherwise.
class Bitmap {
 public:
  Bitmap(const RasterInput& input, int threads)
      : width_(input.width),
        height_(input.height),
        words_(Marks::words(input.width, input.height)),
        bits_(words_, 0),
        private_bits_(detail::private_bitmaps(words_, threads)),
        shared_(input.width, input.height, bits_.data(), true) {}

  // The marks a worker thread writes to.
  Marks for_this_thread() {
    if (!private_bits_) return shared_;
    std::vector<uint64_t>& mine = private_words_.local();
    if (mine.empty()) mine.assign(words_, 0);
    return Marks(width_, height_, mine.data(), false);
  }
  // ORs the private bitmaps into the shared one, and frees them.
  void merge(tbb::task_arena& arena) {
    if (!private_bits_) return;
    arena.execute([&] {
      tbb::parallel_for(tbb::blocked_range<size_t>(0, words_, 4096),
                        [&](const tbb::blocked_range<size_t>& r) {
                          for (const std::vector<uint64_t>& mine : private_words_)
                            for (size_t i = r.begin(); i != r.end(); ++i) bits_[i] |= mine[i];
                        });
    });
    private_words_.clear();
  }
  const Marks& marks() const { return shared_; }
  const uint64_t* words() const { return bits_.data(); }

 private:
  int width_, height_;
  size_t words_;
  std::vector<uint64_t> bits_;
  bool private_bits_;
  Marks shared_;
  tbb::enumerable_thread_specific<std::vector<uint64_t>> private_words_;
};

// Marks every item in parallel (blocks of items; the cancel token checked per block and, through
// WorkPoll, inside long items). Returns the crossings found.
template <class MarksFor>
uint64_t mark_items(const RasterInput& input, const RasterOptions& options,
                    const std::vector<WorkItem>& items, MarksFor&& marks_for,
                    tbb::task_arena& arena) {
  std::atomic<uint64_t> crossings{0};
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, items.size(), 16),
                      [&](const tbb::blocked_range<size_t>& r) {
                        if (options.cancel) options.cancel->check();
                        WorkPoll poll(options.cancel);
                        Marks marks = marks_for();
                        uint64_t n = 0;
                        for (size_t i = r.begin(); i != r.end(); ++i)
                          n += mark_item(input, options, items[i], marks, poll);
                        crossings.fetch_add(n, std::memory_order_relaxed);
                      });
  });
  if (options.cancel) options.cancel->check();
  return crossings.load();
}

// The marked pixels row by row into result.pixels, allocated once: blocks of rows counted, then
// listed in parallel into their places. With `ranks`, also the rank of every 64-pixel block.
void list_pixels(const Marks& marks, PixelRanks* ranks, const CancelToken* cancel,
                 tbb::task_arena& arena, RasterResult& result) {
  const int h = marks.height();
  const int block = 64;
  const int blocks = (h + block - 1) / block;
  std::vector<size_t> start(size_t(blocks) + 1, 0);
  auto rows_of = [&](int b) { return std::pair{b * block, std::min(h, (b + 1) * block)}; };
  arena.execute([&] {
    tbb::parallel_for(0, blocks, [&](int b) {
      if (cancel) cancel->check();
      const auto [y0, y1] = rows_of(b);
      size_t n = 0;
      for (int y = y0; y < y1; y += 8)
        for (size_t tx = 0; tx < marks.tiles_x(); ++tx)
          n += size_t(std::popcount(marks.tile(y, tx)));
      start[size_t(b) + 1] = n;
    });
  });
  for (int b = 0; b < blocks; ++b) start[size_t(b) + 1] += start[size_t(b)];
  result.pixels.resize(start.back());
  arena.execute([&] {
    tbb::parallel_for(0, blocks, [&](int b) {
      if (cancel) cancel->check();
      const auto [y0, y1] = rows_of(b);
      Pixel* const first = result.pixels.data();
      Pixel* o = first + start[size_t(b)];
      for (int y = y0; y < y1; ++y)
        for (size_t tx = 0; tx < marks.tiles_x(); ++tx) {
          if (ranks && tx % 8 == 0) ranks->block(y, int64_t(tx / 8)) = uint64_t(o - first);
          unsigned row = marks.row_bits(y, tx);
          while (row) {
            *o++ = {int(tx * 8) + std::countr_zero(row), y};
            row &= row - 1;
          }
        }
    });
  });
}

// The last path (in input order) that marks each listed pixel: the items marked again, into the
// pixels' slots of result.path_of_pixel found by `ranks` (none: a single path, all 0).
void index_paths(const RasterInput& input, const RasterOptions& options,
                 const std::vector<WorkItem>& items, const Bitmap& bitmap, const PixelRanks* ranks,
                 tbb::task_arena& arena, RasterResult& result) {
  result.path_of_pixel.assign(result.pixels.size(), 0);
  if (!ranks) return;
  const Marks view = Marks::index_view(input.width, input.height, bitmap.words(), ranks,
                                       result.path_of_pixel.data());
  mark_items(
      input, options, items, [&] { return view; }, arena);
}

double seconds_between(std::chrono::steady_clock::time_point a,
                       std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

void check_memory_budget(const RasterInput& input, const RasterOptions& options) {
  const RasterMemoryEstimate need = estimate_memory(input, options);
  if (need.total() <= options.memory_budget) return;
  throw Error(StatusCode::kResourceExhausted,
              "memory_budget: rasterizing " + std::to_string(input.width) + "x" +
                  std::to_string(input.height) + " may need " + mib_text(need.total()) +
                  " (image " + mib_text(need.image) + ", pixel list " + mib_text(need.pixels) +
                  ", working " + mib_text(need.working) + "), over the budget of " +
                  mib_text(options.memory_budget));
}

}  // namespace

RasterResult rasterize(const RasterInput& input, const RasterOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  throw_if_error(validate(input, options));
  check_memory_budget(input, options);
  if (options.cancel) options.cancel->check();
  RasterResult result;
  result.width = input.width;
  result.height = input.height;
  const int threads = detail::worker_threads(options);
  Bitmap bitmap(input, threads);
  const std::vector<WorkItem> items = work_items(input, options.target);
  result.stats.segments = 0;
  for (const Path& p : input.paths)
    for (const Contour& c : p.contours) result.stats.segments += c.segments.size();

  tbb::task_arena arena(threads);
  result.stats.crossings = mark_items(
      input, options, items, [&] { return bitmap.for_this_thread(); }, arena);
  bitmap.merge(arena);
  const auto t_list = std::chrono::steady_clock::now();
  result.stats.mark_seconds = seconds_between(t0, t_list);
  // With more than one path, listing also ranks the pixels for the path-index pass.
  PixelRanks ranks;
  const bool rank = options.path_index && input.paths.size() > 1;
  if (rank) ranks = PixelRanks(input.width, input.height);
  list_pixels(bitmap.marks(), rank ? &ranks : nullptr, options.cancel, arena, result);
  const auto t_index = std::chrono::steady_clock::now();
  result.stats.list_seconds = seconds_between(t_list, t_index);
  if (options.path_index)
    index_paths(input, options, items, bitmap, rank ? &ranks : nullptr, arena, result);
  const auto t_end = std::chrono::steady_clock::now();
  result.stats.mark_seconds += seconds_between(t_index, t_end);
  result.stats.seconds = seconds_between(t0, t_end);
  return result;
}

}  // namespace topovox::raster2d
