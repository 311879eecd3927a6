// Wide strokes: the union of the quads between offset samples of each segment (filled run by run
// as one chain of weighted edges, the rungs consecutive quads share cancelling), round joins and
// caps. The cost follows the part of the outline that meets the image, not the stroke's width.
#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <numbers>
#include <span>
#include <vector>

#include "raster2d/fills.h"
#include "raster2d/segment_crossings.h"

namespace topovox::raster2d::detail {

namespace {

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

// The turn a -> b -> c: > 0 counter-clockwise (in x right, y up), < 0 clockwise.
double turn(Point a, Point b, Point c) {
  return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

// The quad of chord k, A_{k-1} A_k C_k C_{k-1} (A on the left normal, C on the right), turns
// clockwise when the stroke sweeps forward over it. Where the curve bends tighter than the half
// width on one side, the rungs A_k C_k and A_{k-1} C_{k-1} cross at X: the quad is a bow-tie, a
// clockwise main lobe on the outer side and a counter-clockwise one (beyond the centre of
// curvature) on the inner side.
enum class QuadShape : uint8_t {
  kForward,      // convex, clockwise
  kBowTieLeft,   // rungs cross; the counter-clockwise lobe is A_{k-1} A_k X
  kBowTieRight,  // rungs cross; the counter-clockwise lobe is X C_k C_{k-1}
  kOther,        // anything else (degenerate, concave, reversed): filled on its own
};

struct QuadInfo {
  QuadShape shape = QuadShape::kOther;
  Point x;  // where the rungs cross (bow-ties)
};

QuadInfo classify_quad(Point a0, Point a1, Point c1, Point c0) {
  QuadInfo q;
  const Point p[4] = {a0, a1, c1, c0};
  bool clockwise = true;
  for (int i = 0; i < 4; ++i) clockwise &= turn(p[i], p[(i + 1) % 4], p[(i + 2) % 4]) < 0;
  if (clockwise) {
    q.shape = QuadShape::kForward;
    return q;
  }
  // Rungs a1 -> c1 and c0 -> a0 crossing properly.
  const double s0 = turn(a1, c1, c0), s1 = turn(a1, c1, a0);
  const double s2 = turn(c0, a0, a1), s3 = turn(c0, a0, c1);
  if (!(((s0 < 0 && s1 > 0) || (s0 > 0 && s1 < 0)) && ((s2 < 0 && s3 > 0) || (s2 > 0 && s3 < 0))))
    return q;
  const double u = s2 / (s2 - s3);  // where a1 -> c1 meets the line c0 -> a0
  q.x = {a1.x + u * (c1.x - a1.x), a1.y + u * (c1.y - a1.y)};
  const double left = turn(a0, a1, q.x), right = turn(q.x, c1, c0);
  if (left > 0 && right < 0) q.shape = QuadShape::kBowTieLeft;
  if (left < 0 && right > 0) q.shape = QuadShape::kBowTieRight;
  return q;
}

// One path's wide stroke, piece by piece into the marks.
class StrokeOutline {
 public:
  StrokeOutline(const Path& path, Marks& marks, uint32_t index, WorkPoll& poll)
      : path_(path), marks_(marks), index_(index), poll_(poll), h_(0.5 * path.stroke_width) {}

  uint64_t run() {
    for (const Contour& c : path_.contours) contour(c);
    return crossings_;
  }

 private:
  void contour(const Contour& contour) {
    std::vector<const Segment*> segs;
    for (const Segment& s : contour.segments)
      if (!is_point(s)) segs.push_back(&s);
    if (segs.empty()) {
      if (path_.cap == LineCap::kRound && !contour.segments.empty())
        fill_disc(contour.segments[0].p[0]);
      return;
    }
    for (const Segment* s : segs) segment_body(*s);
    // Round joins between segments (and at the start of a closed contour).
    for (size_t k = 1; k < segs.size(); ++k) fill_disc(segs[k]->p[0]);
    if (contour.closed) {
      fill_disc(segs[0]->p[0]);
      return;
    }
    caps(make_curve(*segs.front()), make_curve(*segs.back()));
  }

  void caps(const Curve& first, const Curve& last) {
    if (path_.cap == LineCap::kRound) {
      fill_disc(first.p0);
      fill_disc(last.p1);
    } else if (path_.cap == LineCap::kSquare) {
      for (int end = 0; end < 2; ++end) {
        const Curve& c = end == 0 ? first : last;
        const Point p = end == 0 ? c.p0 : c.p1;
        Point t = tangent_at(c, end == 0 ? 0 : 1);
        const double len = std::hypot(t.x, t.y);
        if (len == 0) continue;
        const double h = h_;
        t = {t.x / len * h * (end == 0 ? -1 : 1), t.y / len * h * (end == 0 ? -1 : 1)};
        const Point nrm{-t.y, t.x};
        fill_polygon({{p.x + nrm.x, p.y + nrm.y},
                      {p.x + nrm.x + t.x, p.y + nrm.y + t.y},
                      {p.x - nrm.x + t.x, p.y - nrm.y + t.y},
                      {p.x - nrm.x, p.y - nrm.y}});
      }
    }
  }

  // The quads between offset samples about every pixel of the control polygon (the offset curve
  // approximated by chords; consecutive quads share their rung, same normal): consecutive quads
  // that sweep forward and meet the image are one run, filled as one chain; the others alone.
  void segment_body(const Segment& s) {
    if (!segment_may_meet_image(s)) return;
    offset_samples(s);
    const int n = int(left_.size()) - 1;
    quads_.resize(size_t(n) + 1);
    for (int k = 1; k <= n; ++k)
      quads_[size_t(k)] = classify_quad(left_[k - 1], left_[k], right_[k], right_[k - 1]);
    int k = 1;
    while (k <= n) {
      if (!quad_meets_image(k)) {
        ++k;
        continue;
      }
      if (quads_[size_t(k)].shape == QuadShape::kOther) {
        fill_polygon({left_[k - 1], left_[k], right_[k], right_[k - 1]});
        ++k;
        continue;
      }
      int end = k;
      while (end < n && quad_meets_image(end + 1) &&
             quads_[size_t(end + 1)].shape != QuadShape::kOther)
        ++end;
      fill_run(k, end);
      k = end + 1;
    }
  }

  // left_[k], right_[k]: the samples k / n of the curve moved by the half width along the left
  // and right normal (n = 1 for a line, else about one per pixel of the control polygon).
  void offset_samples(const Segment& s) {
    const Curve c = make_curve(s);
    double poly = 0;
    const int np = control_point_count(s);
    for (int k = 1; k < np; ++k)
      poly += std::hypot(s.p[size_t(k)].x - s.p[size_t(k - 1)].x,
                         s.p[size_t(k)].y - s.p[size_t(k - 1)].y);
    const int n = s.kind == SegmentKind::kLine
                      ? 1
                      : int(std::clamp(std::ceil(poly), 4.0, double(kMaxStrokeChords)));
    left_.resize(size_t(n) + 1);
    right_.resize(size_t(n) + 1);
    const double h = h_;
    for (int k = 0; k <= n; ++k) {
      const double t = double(k) / n;
      const Point q = k == 0 ? c.p0 : k == n ? c.p1 : point_at(c, t);
      const Point qn = unit_normal(tangent_at(c, t));
      left_[size_t(k)] = {q.x + h * qn.x, q.y + h * qn.y};
      right_[size_t(k)] = {q.x - h * qn.x, q.y - h * qn.y};
    }
    poll_.add(uint64_t(n));
  }

  // The curve lies in its control points' hull, its stroke within h_ of it: a segment whose
  // grown control box misses the image costs no samples.
  bool segment_may_meet_image(const Segment& s) const {
    return points_meet_image({s.p.data(), size_t(control_point_count(s))}, h_);
  }

  bool quad_meets_image(int k) const {
    const Point p[4] = {left_[size_t(k) - 1], left_[size_t(k)], right_[size_t(k)],
                        right_[size_t(k) - 1]};
    return points_meet_image(p, 0);
  }

  // Whether the points' bounding box, grown by `grow`, meets the image.
  bool points_meet_image(std::span<const Point> pts, double grow) const {
    double x0 = pts[0].x, x1 = x0, y0 = pts[0].y, y1 = y0;
    for (const Point& q : pts) {
      x0 = std::min(x0, q.x);
      x1 = std::max(x1, q.x);
      y0 = std::min(y0, q.y);
      y1 = std::max(y1, q.y);
    }
    return x1 + grow >= 0 && y1 + grow >= 0 && x0 - grow <= marks_.width() &&
           y0 - grow <= marks_.height();
  }

  // Quads a..b as one chain of weighted edges whose winding number is minus the count of quads
  // (or bow-tie lobes) around each point: the union under the non-zero rule, with the edges only
  // along the outline. The run's boundary (left side forward, rung b, right side back, rung a-1)
  // is the sum of the quads' boundaries, their shared rungs cancelling. A bow-tie's inner lobe
  // counts +1 in it; adding that lobe reversed twice makes it -1: on its side the edge turns
  // round, and the rung parts from X weigh 2, the parts two bow-ties in a row share cancelling to
  // the short piece between their X.
  void fill_run(int a, int b) {
    edges_.clear();
    auto edge = [&](Point p, Point q, int weight) { edges_.push_back({p, q, weight}); };
    auto same_bow_tie = [&](int k, QuadShape shape) {
      return k >= a && k <= b && quads_[size_t(k)].shape == shape;
    };
    for (int k = a; k <= b; ++k) {
      const QuadShape shape = quads_[size_t(k)].shape;
      const Point a0 = left_[size_t(k) - 1], a1 = left_[size_t(k)];
      const Point c0 = right_[size_t(k) - 1], c1 = right_[size_t(k)];
      const Point x = quads_[size_t(k)].x;
      if (shape == QuadShape::kBowTieLeft) {
        edge(a1, a0, 1);
        if (!same_bow_tie(k - 1, shape)) edge(a0, x, 2);
        if (same_bow_tie(k + 1, shape))
          edge(x, quads_[size_t(k) + 1].x, 2);
        else
          edge(x, a1, 2);
      } else {
        edge(a0, a1, 1);
      }
      if (shape == QuadShape::kBowTieRight) {
        edge(c0, c1, 1);
        if (!same_bow_tie(k - 1, shape)) edge(x, c0, 2);
        if (same_bow_tie(k + 1, shape))
          edge(quads_[size_t(k) + 1].x, x, 2);
        else
          edge(c1, x, 2);
      } else {
        edge(c1, c0, 1);
      }
    }
    edge(left_[size_t(b)], right_[size_t(b)], 1);
    edge(right_[size_t(a) - 1], left_[size_t(a) - 1], 1);
    crossings_ += fill_edges(
        [&](const EdgeSink& sink) {
          for (const Edge& e : edges_) {
            Segment s;
            s.p[0] = e.from;
            s.p[1] = e.to;
            sink(s, e.weight);
          }
        },
        FillRule::kNonZero, marks_, index_, poll_);
  }

  void fill_polygon(std::initializer_list<Point> pts) {
    if (!points_meet_image({pts.begin(), pts.size()}, 0)) return;
    const Contour c = polygon(pts);
    crossings_ += fill_contours({&c, 1}, FillRule::kNonZero, marks_, index_, poll_);
  }

  void fill_disc(Point c) {
    if (!points_meet_image({&c, 1}, h_)) return;
    const Contour d = disc(c, h_);
    crossings_ += fill_contours({&d, 1}, FillRule::kNonZero, marks_, index_, poll_);
  }

  struct Edge {
    Point from, to;
    int weight;
  };
  const Path& path_;
  Marks& marks_;
  uint32_t index_;
  WorkPoll& poll_;
  double h_;
  uint64_t crossings_ = 0;
  std::vector<Point> left_, right_;
  std::vector<QuadInfo> quads_;
  std::vector<Edge> edges_;
};

}  // namespace

uint64_t stroke_outline(const Path& path, Marks& marks, uint32_t index, WorkPoll& poll) {
  return StrokeOutline(path, marks, index, poll).run();
}

}  // namespace topovox::raster2d::detail
