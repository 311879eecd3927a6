// Fills by pixel-centre scanlines (the crossings of the contours with the rows' centre lines,
// then the winding or even-odd rule), and wide strokes as outline pieces, each filled on its own
// and united.
#include "raster2d/fills.h"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <numbers>
#include <vector>

#include "raster2d/segment_crossings.h"

namespace topovox::raster2d::detail {

namespace {

struct RowCrossing {
  int64_t row;
  double x;
  int direction;
  bool operator<(const RowCrossing& o) const { return row != o.row ? row < o.row : x < o.x; }
};

// Collects the crossings of closed contours (open ones closed by a line) with the row centre
// lines y = j + 1/2.
void collect_rows(const std::vector<Contour>& contours, int height, std::vector<RowCrossing>& out) {
  auto add_curve = [&](const Curve& c) {
    for_each_crossing(c, 0, 1, 0.5, 1, 0, height - 1, [&](const Crossing& x) {
      out.push_back({x.k, x.p.x, x.direction});
    });
  };
  for (const Contour& contour : contours) {
    if (contour.segments.empty()) continue;
    for (const Segment& s : contour.segments)
      if (!is_point(s)) add_curve(make_curve(s));
    const Point a = contour.segments.back().end(), b = contour.segments.front().p[0];
    if (a.x != b.x || a.y != b.y) {
      Segment closing;
      closing.p[0] = a;
      closing.p[1] = b;
      add_curve(make_curve(closing));
    }
  }
}

}  // namespace

uint64_t fill_contours(const std::vector<Contour>& contours, FillRule rule, Marks& marks,
                       uint32_t path) {
  std::vector<RowCrossing> xs;
  collect_rows(contours, marks.height(), xs);
  std::sort(xs.begin(), xs.end());
  // Crossings at x count as left of a centre c iff x < c (the shape shifted by +e in x), so the
  // centres inside after crossing a and before crossing b are those in (x_a, x_b].
  size_t i = 0;
  while (i < xs.size()) {
    size_t j = i;
    int winding = 0;
    const int64_t row = xs[i].row;
    while (j < xs.size() && xs[j].row == row) {
      winding += xs[j].direction;
      const bool inside = rule == FillRule::kNonZero ? winding != 0 : (winding & 1) != 0;
      if (inside && j + 1 < xs.size() && xs[j + 1].row == row) {
        const double xa = xs[j].x, xb = xs[j + 1].x;
        const int64_t first = floor_i(xa - 0.5) + 1, last = floor_i(xb - 0.5);
        marks.mark_span(row, first, last, path);
      }
      ++j;
    }
    i = j;
  }
  return xs.size();
}

namespace {

// ---- wide strokes: outline pieces, each filled on its own and united ----

Contour polygon(std::initializer_list<Point> pts) {
  Path p;
  bool first = true;
  for (const Point& q : pts) {
    if (first)
      move_to(p, q);
    else
      line_to(p, q);
    first = false;
  }
  close_contour(p);
  return p.contours.back();
}

Contour disc(Point c, double r) {
  Path p;
  arc_to(p, c, r, r, 0, 0, 2 * std::numbers::pi);
  close_contour(p);
  return p.contours.back();
}

Point unit_normal(Point t) {
  const double len = std::hypot(t.x, t.y);
  if (len == 0) return {0, 0};
  return {-t.y / len, t.x / len};
}

}  // namespace

uint64_t stroke_outline(const Path& path, Marks& marks, uint32_t index) {
  const double h = 0.5 * path.stroke_width;
  uint64_t crossings = 0;
  auto fill_one = [&](const Contour& c) {
    crossings += fill_contours({c}, FillRule::kNonZero, marks, index);
  };
  for (const Contour& contour : path.contours) {
    std::vector<const Segment*> segs;
    for (const Segment& s : contour.segments)
      if (!is_point(s)) segs.push_back(&s);
    if (segs.empty()) {
      if (path.cap == LineCap::kRound && !contour.segments.empty())
        fill_one(disc(contour.segments[0].p[0], h));
      continue;
    }
    for (const Segment* s : segs) {
      const Curve c = make_curve(*s);
      // Samples about every pixel of the control polygon: the offset curve is approximated by
      // the chords between offset samples; consecutive quads share their edge (same normal).
      double poly = 0;
      const int np = control_point_count(*s);
      for (int k = 1; k < np; ++k)
        poly += std::hypot(s->p[size_t(k)].x - s->p[size_t(k - 1)].x,
                           s->p[size_t(k)].y - s->p[size_t(k - 1)].y);
      const int n = s->kind == SegmentKind::kLine ? 1 : std::clamp(int(std::ceil(poly)), 4, 4096);
      Point prev = c.p0, prev_n = unit_normal(tangent_at(c, 0));
      for (int k = 1; k <= n; ++k) {
        const double t = double(k) / n;
        const Point q = k == n ? c.p1 : point_at(c, t);
        const Point qn = unit_normal(tangent_at(c, t));
        fill_one(polygon({{prev.x + h * prev_n.x, prev.y + h * prev_n.y},
                          {q.x + h * qn.x, q.y + h * qn.y},
                          {q.x - h * qn.x, q.y - h * qn.y},
                          {prev.x - h * prev_n.x, prev.y - h * prev_n.y}}));
        prev = q;
        prev_n = qn;
      }
    }
    // Round joins between segments (and at the start of a closed contour).
    for (size_t k = 1; k < segs.size(); ++k) fill_one(disc(segs[k]->p[0], h));
    if (contour.closed) {
      fill_one(disc(segs[0]->p[0], h));
      continue;
    }
    // Caps.
    const Curve first = make_curve(*segs.front()), last = make_curve(*segs.back());
    if (path.cap == LineCap::kRound) {
      fill_one(disc(first.p0, h));
      fill_one(disc(last.p1, h));
    } else if (path.cap == LineCap::kSquare) {
      for (int end = 0; end < 2; ++end) {
        const Curve& c = end == 0 ? first : last;
        const Point p = end == 0 ? c.p0 : c.p1;
        Point t = tangent_at(c, end == 0 ? 0 : 1);
        const double len = std::hypot(t.x, t.y);
        if (len == 0) continue;
        t = {t.x / len * h * (end == 0 ? -1 : 1), t.y / len * h * (end == 0 ? -1 : 1)};
        const Point nrm{-t.y, t.x};
        fill_one(polygon({{p.x + nrm.x, p.y + nrm.y},
                          {p.x + nrm.x + t.x, p.y + nrm.y + t.y},
                          {p.x - nrm.x + t.x, p.y - nrm.y + t.y},
                          {p.x - nrm.x, p.y - nrm.y}}));
      }
    }
  }
  return crossings;
}

}  // namespace topovox::raster2d::detail
