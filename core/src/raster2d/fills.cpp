// Fills by pixel-centre scanlines (the crossings of weighted edges with the rows' centre lines,
// then the winding or even-odd rule), band by band when a path has many crossings.
#include "raster2d/fills.h"

#include <algorithm>
#include <utility>
#include <vector>

#include "raster2d/segment_crossings.h"

namespace topovox::raster2d::detail {

namespace {

struct RowCrossing {
  int64_t row;
  double x;
  int winding;  // the edge's weight, signed by its direction through the row
  bool operator<(const RowCrossing& o) const { return row != o.row ? row < o.row : x < o.x; }
};
static_assert(sizeof(RowCrossing) == kFillCrossingBytes);

// The rows [first, last] whose centre lines y = j + 1/2 the segment's control box reaches (the
// curve lies in it), clipped to the image; first > last when none.
std::pair<int64_t, int64_t> rows_reached(const Segment& s, int height) {
  double lo = s.p[0].y, hi = s.p[0].y;
  for (int k = 1; k < control_point_count(s); ++k) {
    lo = std::min(lo, s.p[size_t(k)].y);
    hi = std::max(hi, s.p[size_t(k)].y);
  }
  return {std::max<int64_t>(floor_i(lo - 0.5), 0),
          std::min<int64_t>(floor_i(hi - 0.5) + 1, height - 1)};
}

// Bands of rows [first, last] holding at most kFillBandCrossings crossings each by
// row_crossing_bound (or one row that alone holds more): the whole image in one band unless the
// edges have that many.
std::vector<std::pair<int64_t, int64_t>> row_bands(const EdgeVisitor& edges, int height) {
  uint64_t total = 0;
  edges([&](const Segment& s, int) { total += row_crossing_bound(s, height); });
  if (total <= kFillBandCrossings) return {{0, height - 1}};
  // Crossings per row, as differences (a segment adds its pieces to each row it reaches).
  std::vector<int64_t> per_row(size_t(height) + 1, 0);
  edges([&](const Segment& s, int) {
    const auto [first, last] = rows_reached(s, height);
    if (first > last) return;
    const int64_t pieces = int64_t(row_crossing_bound(s, height) / uint64_t(last - first + 1));
    per_row[size_t(first)] += pieces;
    per_row[size_t(last) + 1] -= pieces;
  });
  std::vector<std::pair<int64_t, int64_t>> bands;
  int64_t start = 0, in_row = 0;
  uint64_t in_band = 0;
  for (int64_t y = 0; y < height; ++y) {
    in_row += per_row[size_t(y)];
    if (y > start && in_band + uint64_t(in_row) > kFillBandCrossings) {
      bands.push_back({start, y - 1});
      start = y;
      in_band = 0;
    }
    in_band += uint64_t(in_row);
  }
  bands.push_back({start, height - 1});
  return bands;
}

// Collects the crossings of the edges with the centre lines of rows [first, last].
void collect_rows(const EdgeVisitor& edges, int height, int64_t first, int64_t last,
                  std::vector<RowCrossing>& out, WorkPoll& poll) {
  edges([&](const Segment& s, int weight) {
    const auto [reach_first, reach_last] = rows_reached(s, height);
    if (reach_last < first || reach_first > last) return;
    const uint64_t n =
        for_each_crossing(make_curve(s), 0, 1, 0.5, 1, first, last, [&](const Crossing& x) {
          out.push_back({x.k, x.p.x, x.direction * weight});
        });
    poll.add(n + 1);
  });
}

// Marks the centres inside by `rule` from a band's sorted crossings. Crossings at x count as left
// of a centre c iff x < c (the shape shifted by +e in x), so the centres inside after crossing a
// and before crossing b are those in (x_a, x_b].
void mark_inside(const std::vector<RowCrossing>& xs, FillRule rule, Marks& marks, uint32_t path,
                 WorkPoll& poll) {
  size_t i = 0;
  while (i < xs.size()) {
    size_t j = i;
    int winding = 0;
    const int64_t row = xs[i].row;
    while (j < xs.size() && xs[j].row == row) {
      winding += xs[j].winding;
      const bool inside = rule == FillRule::kNonZero ? winding != 0 : (winding & 1) != 0;
      if (inside && j + 1 < xs.size() && xs[j + 1].row == row) {
        const double xa = xs[j].x, xb = xs[j + 1].x;
        const int64_t first = floor_i(xa - 0.5) + 1, last = floor_i(xb - 0.5);
        marks.mark_span(row, first, last, path);
      }
      ++j;
    }
    poll.add(1 + uint64_t(marks.width()) / 512);  // a row: at most its words
    i = j;
  }
}

}  // namespace

uint64_t row_crossing_bound(const Segment& s, int height) {
  const auto [first, last] = rows_reached(s, height);
  if (first > last) return 0;
  // Pieces monotone in y: a quadratic Bezier's y' has one root, a cubic's and a conic's two.
  const uint64_t pieces = s.kind == SegmentKind::kLine        ? 1
                          : s.kind == SegmentKind::kQuadratic ? 2
                                                              : 3;
  return pieces * uint64_t(last - first + 1);
}

uint64_t fill_edges(const EdgeVisitor& edges, FillRule rule, Marks& marks, uint32_t path,
                    WorkPoll& poll) {
  std::vector<RowCrossing> xs;
  uint64_t crossings = 0;
  for (const auto& [first, last] : row_bands(edges, marks.height())) {
    xs.clear();
    collect_rows(edges, marks.height(), first, last, xs, poll);
    std::sort(xs.begin(), xs.end());
    mark_inside(xs, rule, marks, path, poll);
    crossings += xs.size();
  }
  return crossings;
}

uint64_t fill_contours(std::span<const Contour> contours, FillRule rule, Marks& marks,
                       uint32_t path, WorkPoll& poll) {
  return fill_edges(
      [&](const EdgeSink& f) {
        for (const Contour& contour : contours) {
          if (contour.segments.empty()) continue;
          for (const Segment& s : contour.segments)
            if (!is_point(s)) f(s, 1);
          const Point a = contour.segments.back().end(), b = contour.segments.front().p[0];
          if (a.x != b.x || a.y != b.y) {
            Segment closing;
            closing.p[0] = a;
            closing.p[1] = b;
            f(closing, 1);
          }
        }
      },
      rule, marks, path, poll);
}

}  // namespace topovox::raster2d::detail
