// Tests of the 2D rasterizer (core/src/raster2d): each target's promised connectivity,
// separation, thinness and tunnel-freeness on random polylines, Bezier splines, circles and
// glyph-like outlines, checked by an independent checker written here (its own curve
// evaluation by de Casteljau, dense sampling, flood fills and integer arithmetic), never the
// library's code; crosshair-2d against a Bresenham line rasterizer; fills against pixel-centre
// sampling; determinism, cancellation and the validation gate.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <numbers>
#include <random>
#include <set>

#include "support/segment_points.h"
#include "topovox/raster2d.h"

namespace topovox::raster2d {
namespace {

constexpr int kSize = 64;

// ---------- the independent checker ----------

using test::lerp;
// A point of a segment by de Casteljau (and the rational form for conics).
Point eval_segment(const Segment& s, double t) {
  return test::segment_point(s, t);
}

// Dense samples of every contour of `path` (consecutive samples at most `step` apart), one
// polyline per contour.
std::vector<std::vector<Point>> sample(const Path& path, double step = 0.01) {
  std::vector<std::vector<Point>> out;
  for (const Contour& c : path.contours) {
    std::vector<Point> pts;
    for (const Segment& s : c.segments) {
      double len = 0;
      Point prev = eval_segment(s, 0);
      for (int k = 1; k <= 64; ++k) {
        const Point q = eval_segment(s, k / 64.0);
        len += std::hypot(q.x - prev.x, q.y - prev.y);
        prev = q;
      }
      const int n = std::max(1, int(std::ceil(len / step * 1.5)));
      for (int k = pts.empty() ? 0 : 1; k <= n; ++k) pts.push_back(eval_segment(s, double(k) / n));
    }
    if (!pts.empty()) out.push_back(std::move(pts));
  }
  return out;
}

struct Image {
  int w = kSize, h = kSize;
  std::vector<uint8_t> v = std::vector<uint8_t>(size_t(kSize) * kSize, 0);
  uint8_t& at(int x, int y) { return v[size_t(y) * size_t(w) + size_t(x)]; }
  uint8_t get(int x, int y) const {
    if (x < 0 || y < 0 || x >= w || y >= h) return 0;
    return v[size_t(y) * size_t(w) + size_t(x)];
  }
};

Image to_image(const RasterResult& r) {
  Image im;
  for (const Pixel& p : r.pixels) im.at(p.x, p.y) = 1;
  return im;
}

// Pixels whose closed box, grown by `slack`, holds a sample: those the curve touches.
Image touched(const std::vector<std::vector<Point>>& polys, double slack = 0.02) {
  Image im;
  for (const auto& poly : polys)
    for (const Point& q : poly)
      for (int y = int(std::floor(q.y - slack)); y <= int(std::floor(q.y + slack)); ++y)
        for (int x = int(std::floor(q.x - slack)); x <= int(std::floor(q.x + slack)); ++x)
          if (x >= 0 && y >= 0 && x < kSize && y < kSize) im.at(x, y) = 1;
  return im;
}

const int kN4[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
const int kN8[8][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}, {1, 1}, {1, -1}, {-1, 1}, {-1, -1}};

int components(const Image& set, int k) {
  Image seen;
  int n = 0;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      if (!set.get(x, y) || seen.get(x, y)) continue;
      ++n;
      std::deque<std::pair<int, int>> q{{x, y}};
      seen.at(x, y) = 1;
      while (!q.empty()) {
        const auto [cx, cy] = q.front();
        q.pop_front();
        for (int d = 0; d < k; ++d) {
          const int nx = cx + (k == 4 ? kN4[d][0] : kN8[d][0]);
          const int ny = cy + (k == 4 ? kN4[d][1] : kN8[d][1]);
          if (set.get(nx, ny) && !seen.get(nx, ny)) {
            seen.at(nx, ny) = 1;
            q.push_back({nx, ny});
          }
        }
      }
    }
  return n;
}

// Winding numbers of the closed polylines at every pixel centre, by a scan of each row centre
// line (crossings counted left of the centre; the half-open rule at sample points).
std::vector<int> windings(const std::vector<std::vector<Point>>& polys) {
  std::vector<std::vector<std::pair<double, int>>> rows(kSize);
  for (const auto& poly : polys)
    for (size_t i = 0; i < poly.size(); ++i) {
      const Point a = poly[i], b = poly[(i + 1) % poly.size()];
      const int y0 = std::max(0, int(std::ceil(std::min(a.y, b.y) - 0.5)));
      const int y1 = std::min(kSize - 1, int(std::floor(std::max(a.y, b.y) - 0.5)));
      for (int y = y0; y <= y1; ++y) {
        const double c = y + 0.5;
        if ((a.y <= c) == (b.y <= c)) continue;
        rows[size_t(y)].push_back(
            {a.x + (c - a.y) * (b.x - a.x) / (b.y - a.y), b.y > a.y ? 1 : -1});
      }
    }
  std::vector<int> w(size_t(kSize) * kSize, 0);
  for (int y = 0; y < kSize; ++y) {
    auto& r = rows[size_t(y)];
    std::sort(r.begin(), r.end());
    size_t k = 0;
    int acc = 0;
    for (int x = 0; x < kSize; ++x) {
      while (k < r.size() && r[k].first < x + 0.5) acc += r[k++].second;
      w[size_t(y) * kSize + size_t(x)] = acc;
    }
  }
  return w;
}

// Whether a k-path of free pixels joins a free pixel wholly outside the closed curve to one
// wholly inside (pixels the curve touches may be on the path, but not its ends).
bool leaks(const Image& result, const std::vector<std::vector<Point>>& polys, int k) {
  const Image touch = touched(polys);
  Image seen;
  std::deque<std::pair<int, int>> q;
  std::vector<std::pair<int, int>> inside;
  const std::vector<int> w = windings(polys);
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      if (result.get(x, y) || touch.get(x, y)) continue;
      if (w[size_t(y) * kSize + size_t(x)] & 1) {
        inside.push_back({x, y});
      } else {
        seen.at(x, y) = 1;
        q.push_back({x, y});
      }
    }
  while (!q.empty()) {
    const auto [cx, cy] = q.front();
    q.pop_front();
    for (int d = 0; d < k; ++d) {
      const int nx = cx + (k == 4 ? kN4[d][0] : kN8[d][0]);
      const int ny = cy + (k == 4 ? kN4[d][1] : kN8[d][1]);
      if (nx < 0 || ny < 0 || nx >= kSize || ny >= kSize) continue;
      if (result.get(nx, ny) || seen.get(nx, ny)) continue;
      seen.at(nx, ny) = 1;
      q.push_back({nx, ny});
    }
  }
  for (const auto& [x, y] : inside)
    if (seen.get(x, y)) return true;
  return false;
}

bool segments_cross(Point a, Point b, Point c, Point d) {
  auto orient = [](Point p, Point q, Point r) {
    return (q.x - p.x) * (r.y - p.y) - (q.y - p.y) * (r.x - p.x);
  };
  const double d1 = orient(a, b, c), d2 = orient(a, b, d), d3 = orient(c, d, a),
               d4 = orient(c, d, b);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0));
}

// k-tunnel-freeness: no segment between the centres of two k-neighbouring free pixels meets the
// curve. Returns the number of tunnels.
int tunnels(const Image& result, const std::vector<std::vector<Point>>& polys, int k) {
  const Image touch = touched(polys, 1.0);
  // The sample chords (each at most ~0.01 long) bucketed by the pixels of their end points.
  std::vector<std::vector<std::pair<Point, Point>>> bucket(size_t(kSize) * kSize);
  for (const auto& poly : polys)
    for (size_t i = 0; i + 1 < poly.size(); ++i)
      for (const Point& e : {poly[i], poly[i + 1]}) {
        const int x = int(std::floor(e.x)), y = int(std::floor(e.y));
        if (x >= 0 && y >= 0 && x < kSize && y < kSize)
          bucket[size_t(y) * kSize + size_t(x)].push_back({poly[i], poly[i + 1]});
      }
  int n = 0;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      if (result.get(x, y) || !touch.get(x, y)) continue;
      for (int d = 0; d < k; d += 1) {
        const int nx = x + kN8[d][0], ny = y + kN8[d][1];
        if (k == 4 && d >= 4) break;
        if (nx < 0 || ny < 0 || nx >= kSize || ny >= kSize || result.get(nx, ny)) continue;
        const Point a{x + 0.5, y + 0.5}, b{nx + 0.5, ny + 0.5};
        bool hit = false;
        // The centre-to-centre segment lies in the pixels between x..nx and y..ny.
        for (int by = std::min(y, ny); by <= std::max(y, ny) && !hit; ++by)
          for (int bx = std::min(x, nx); bx <= std::max(x, nx) && !hit; ++bx)
            for (const auto& [p, q] : bucket[size_t(by) * kSize + size_t(bx)])
              if (segments_cross(a, b, p, q)) {
                hit = true;
                break;
              }
        if (hit) ++n;
      }
    }
  return n;
}

// ---------- random inputs ----------

struct Shape {
  std::string kind;
  Path path;
  bool closed;
};

Point rotate_about(Point p, Point c, double a) {
  const double co = std::cos(a), si = std::sin(a);
  return {c.x + co * (p.x - c.x) - si * (p.y - c.y), c.y + si * (p.x - c.x) + co * (p.y - c.y)};
}

Shape random_shape(int kind, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  auto in = [&](double lo, double hi) { return lo + (hi - lo) * u(rng); };
  Shape s;
  Path& p = s.path;
  const Point centre{32 + u(rng), 32 + u(rng)};
  const double angle = in(0, 2 * std::numbers::pi);
  auto place = [&](Point q) { return rotate_about(q, centre, angle); };
  switch (kind) {
    case 0: {  // polyline
      s.kind = "polyline";
      move_to(p, place({in(8, 56), in(8, 56)}));
      for (int i = 0; i < 8; ++i) line_to(p, place({in(8, 56), in(8, 56)}));
      s.closed = false;
      break;
    }
    case 1: {  // C0 cubic Bezier spline
      s.kind = "bezier spline";
      move_to(p, place({in(8, 56), in(8, 56)}));
      for (int i = 0; i < 4; ++i)
        cubic_to(p, place({in(8, 56), in(8, 56)}), place({in(8, 56), in(8, 56)}),
                 place({in(8, 56), in(8, 56)}));
      s.closed = false;
      break;
    }
    case 2: {  // circle (exact conics)
      s.kind = "circle";
      const double r = in(2, 22);
      arc_to(p, centre, r, r * in(0.4, 1), angle, in(0, 6), 2 * std::numbers::pi);
      close_contour(p);
      s.closed = true;
      break;
    }
    case 4: {  // polyline on the half-pixel lattice: exact contacts with every target's lines
      s.kind = "lattice polyline";
      std::uniform_int_distribution<int> h(16, 112);
      move_to(p, {h(rng) * 0.5, h(rng) * 0.5});
      for (int i = 0; i < 8; ++i) line_to(p, {h(rng) * 0.5, h(rng) * 0.5});
      if (u(rng) < 0.5) close_contour(p);
      s.closed = p.contours.back().closed;
      break;
    }
    default: {  // glyph-like: a star-shaped closed outline of quadratics and cubics
      s.kind = "glyph outline";
      const int n = 5 + int(u(rng) * 6);
      std::vector<double> r(size_t(2 * n));
      for (double& x : r) x = in(6, 24);
      auto at = [&](int i) {
        const double a = angle + std::numbers::pi * i / n;
        return Point{centre.x + r[size_t(i % (2 * n))] * std::cos(a),
                     centre.y + r[size_t(i % (2 * n))] * std::sin(a)};
      };
      move_to(p, at(0));
      for (int i = 0; i < n; ++i) {
        if (i % 2)
          quad_to(p, at(2 * i + 1), at(2 * i + 2));
        else
          cubic_to(p, lerp(at(2 * i), at(2 * i + 1), 0.7), lerp(at(2 * i + 1), at(2 * i + 2), 0.3),
                   at(2 * i + 2));
      }
      close_contour(p);
      s.closed = true;
      break;
    }
  }
  p.stroke = true;
  p.stroke_width = 0;
  return s;
}

RasterResult run(const Path& path, Target2D target, int threads = 1, uint64_t seed = 7) {
  RasterInput in;
  in.width = in.height = kSize;
  in.paths = {path};
  RasterOptions o;
  o.target = target;
  o.threads = threads;
  o.foam_seed = seed;
  return rasterize(in, o);
}

// ---------- the targets' promises ----------

class TargetPromise : public ::testing::TestWithParam<Target2D> {};

TEST_P(TargetPromise, ConnectedSeparatingAndWithinTheCoverOnRandomCurves) {
  const Target2DInfo& info = target2d_info(GetParam());
  std::mt19937_64 rng(1000 + uint64_t(GetParam()));
  int checked = 0;
  for (int kind = 0; kind < 5; ++kind)
    for (int iter = 0; iter < 40; ++iter) {
      const Shape s = random_shape(kind, rng);
      const RasterResult r = run(s.path, GetParam(), 1, uint64_t(iter));
      const Image im = to_image(r);
      const auto polys = sample(s.path);
      ASSERT_FALSE(r.pixels.empty()) << s.kind;
      EXPECT_EQ(components(im, info.connectivity), 1)
          << info.name << " on a " << s.kind << " (case " << iter << ") is not "
          << info.connectivity << "-connected";
      // Every pixel kept is one the curve touches (a subset of the cover).
      const Image touch = touched(polys);
      for (const Pixel& px : r.pixels)
        ASSERT_TRUE(touch.get(px.x, px.y))
            << info.name << " on a " << s.kind << " (case " << iter << "): pixel " << px.x << " "
            << px.y << " is not touched by the curve";
      if (s.closed) {
        EXPECT_FALSE(leaks(im, polys, info.separation))
            << info.name << " on a " << s.kind << " (case " << iter << ") is not "
            << info.separation << "-separating";
      }
      ++checked;
    }
  EXPECT_EQ(checked, 200);
}

INSTANTIATE_TEST_SUITE_P(Raster2D, TargetPromise,
                         ::testing::Values(Target2D::kCrossDiagonal, Target2D::kCrosshair,
                                           Target2D::kDiamond, Target2D::kSquare,
                                           Target2D::kSingleDiagonal, Target2D::kFoam,
                                           Target2D::kTunnelFree8),
                         [](const auto& param_info) {
                           std::string n(target2d_info(param_info.param).name);
                           std::replace(n.begin(), n.end(), '-', '_');
                           return n;
                         });

// The crosshair target by definition, from the dense samples: a pixel is in `definite` where the
// sampled curve crosses one of its arms away from the arm's ends and is not nearly tangent to
// the arm's line; pixels near such degenerate contacts go to `ambiguous`.
void crosshair_reference(const std::vector<std::vector<Point>>& polys,
                         std::set<std::pair<int, int>>& definite,
                         std::set<std::pair<int, int>>& ambiguous) {
  const double eps = 1e-3;
  for (const auto& poly : polys)
    for (size_t i = 0; i + 1 < poly.size(); ++i) {
      const Point a = poly[i], b = poly[i + 1];
      for (int axis = 0; axis < 2; ++axis) {
        // Lines u = k + 1/2 of coordinate u (y for row arms, x for column arms).
        const double ua = axis == 0 ? a.y : a.x, ub = axis == 0 ? b.y : b.x;
        const double va = axis == 0 ? a.x : a.y, vb = axis == 0 ? b.x : b.y;
        const int k0 = int(std::floor(std::min(ua, ub) - 0.5 - eps)),
                  k1 = int(std::ceil(std::max(ua, ub) - 0.5 + eps));
        for (int k = k0; k <= k1; ++k) {
          const double level = k + 0.5;
          auto pix = [&](int m) {
            return axis == 0 ? std::pair<int, int>{m, k} : std::pair<int, int>{k, m};
          };
          const bool near_a = std::abs(ua - level) < eps, near_b = std::abs(ub - level) < eps;
          if (near_a || near_b) {  // close to the line: a tangency or a crossing at a sample
            const double v = near_a ? va : vb;
            ambiguous.insert(pix(int(std::floor(v))));
            ambiguous.insert(pix(int(std::floor(v - 2 * eps))));
            ambiguous.insert(pix(int(std::floor(v + 2 * eps))));
            continue;
          }
          if ((ua < level) == (ub < level)) continue;
          const double v = va + (level - ua) * (vb - va) / (ub - ua);
          if (std::abs(v - std::round(v)) < eps) {
            ambiguous.insert(pix(int(std::round(v)) - 1));
            ambiguous.insert(pix(int(std::round(v))));
          } else {
            definite.insert(pix(int(std::floor(v))));
          }
        }
      }
    }
}

TEST(Raster2D, CrosshairOnCurvesEqualsTheTargetsDefinition) {
  // Cubic and quadratic splines (the engine skips the arm crossings the other arm family is sure
  // to find; this checks that no pixel changes), and conics.
  std::mt19937_64 rng(31);
  for (int iter = 0; iter < 120; ++iter) {
    const Shape s = random_shape(iter % 3 == 2 ? 2 : iter % 3 == 1 ? 3 : 1, rng);
    const RasterResult r = run(s.path, Target2D::kCrosshair);
    std::set<std::pair<int, int>> got, definite, ambiguous;
    for (const Pixel& p : r.pixels) got.insert({p.x, p.y});
    crosshair_reference(sample(s.path, 0.002), definite, ambiguous);
    for (const auto& p : definite)
      if (p.first >= 0 && p.second >= 0 && p.first < kSize && p.second < kSize) {
        EXPECT_TRUE(got.count(p)) << s.kind << " case " << iter << ": missing " << p.first << " "
                                  << p.second;
      }
    for (const auto& p : got)
      EXPECT_TRUE(definite.count(p) || ambiguous.count(p))
          << s.kind << " case " << iter << ": extra " << p.first << " " << p.second;
  }
}

TEST(Raster2D, CrosshairIsFourTunnelFreeAndTunnelFree8IsEightTunnelFree) {
  std::mt19937_64 rng(77);
  for (int kind = 0; kind < 4; ++kind)
    for (int iter = 0; iter < 10; ++iter) {
      const Shape s = random_shape(kind, rng);
      const auto polys = sample(s.path);
      EXPECT_EQ(tunnels(to_image(run(s.path, Target2D::kCrosshair)), polys, 4), 0) << s.kind;
      EXPECT_EQ(tunnels(to_image(run(s.path, Target2D::kTunnelFree8)), polys, 8), 0) << s.kind;
    }
}

TEST(Raster2D, TheCheckerCatchesAHoleAndAnEightPathLeak) {
  // The checker must be able to fail: crosshair (8-connected) is not 4-connected on a diagonal,
  // and one pixel removed from a circle's cross-diagonal result lets an 8-path through.
  Path diag;
  move_to(diag, {5.3, 5.1});
  line_to(diag, {50.2, 49.7});
  EXPECT_GT(components(to_image(run(diag, Target2D::kCrosshair)), 4), 1);
  Path circle;
  arc_to(circle, {32.2, 31.7}, 12, 12, 0, 0, 2 * std::numbers::pi);
  close_contour(circle);
  RasterResult r = run(circle, Target2D::kCrossDiagonal);
  Image im = to_image(r);
  EXPECT_FALSE(leaks(im, sample(circle), 8));
  im.at(r.pixels[r.pixels.size() / 2].x, r.pixels[r.pixels.size() / 2].y) = 0;
  EXPECT_TRUE(leaks(im, sample(circle), 8));
  // And a tunnel: tunnel-free-8 without one of its pixels.
  const RasterResult t = run(circle, Target2D::kTunnelFree8);
  Image holed = to_image(t);
  EXPECT_EQ(tunnels(holed, sample(circle), 8), 0);
  holed.at(t.pixels[t.pixels.size() / 3].x, t.pixels[t.pixels.size() / 3].y) = 0;
  EXPECT_GT(tunnels(holed, sample(circle), 8), 0);
}

TEST(Raster2D, CrosshairAndDiamondAreThinOnSteepCurves) {
  // Curves whose direction stays within 45 degrees of the y axis: at most one pixel per row.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  for (Target2D t : {Target2D::kCrosshair, Target2D::kDiamond}) {
    for (int iter = 0; iter < 60; ++iter) {
      Path p;
      Point q{10 + 40 * u(rng), 2 + 3 * u(rng)};
      move_to(p, q);
      for (int k = 0; k < 3; ++k) {
        // Control polygon legs inside the cone |dx| <= 0.95 dy: so is the derivative.
        Point c[3];
        Point prev = q;
        for (Point& cc : c) {
          const double dy = 1 + 5 * u(rng), dx = (2 * u(rng) - 1) * 0.95 * dy;
          cc = {std::clamp(prev.x + dx, 1.0, 63.0), prev.y + dy};
          if (std::abs(cc.x - prev.x) > 0.95 * dy) cc.x = prev.x;
          prev = cc;
        }
        cubic_to(p, c[0], c[1], c[2]);
        q = c[2];
      }
      const RasterResult r = run(p, t);
      std::map<int, int> per_row;
      for (const Pixel& px : r.pixels) ++per_row[px.y];
      for (const auto& [row, n] : per_row)
        ASSERT_LE(n, 1) << target2d_info(t).name << " case " << iter << " row " << row;
    }
  }
}

// ---------- crosshair-2d against a Bresenham line rasterizer ----------

// A midpoint (Bresenham) rasterizer for an x-major segment with end points on a 1/128 lattice
// (coordinates given in 1/128 units): for every column whose centre line the segment reaches,
// the pixel holding the segment there (incremental integer error term); at the ends, the pixels
// where the segment crosses a row's centre line inside a column whose centre it does not reach.
// `ties` receives the pairs of pixels between which the reference cannot choose (the segment
// exactly through the end of a target arm).
std::set<std::pair<int, int>> bresenham(int64_t X0, int64_t Y0, int64_t X1, int64_t Y1,
                                        std::vector<std::array<int, 4>>& ties,
                                        std::vector<std::pair<int, int>>& optional) {
  if (X1 < X0) {
    std::swap(X0, X1);
    std::swap(Y0, Y1);
  }
  std::set<std::pair<int, int>> out;
  const int64_t dX = X1 - X0, dY = Y1 - Y0;
  // Columns i with centre xc = 128 i + 64 in [X0, X1].
  int64_t i = (X0 - 64) >= 0 ? (X0 - 64) / 128 : -((64 - X0 + 127) / 128);
  while (128 * i + 64 < X0) ++i;
  // y(xc) * 128 = Y0 + (xc - X0) * dY / dX: row = floor(num / (128 dX)), num = Y0 dX + (xc-X0) dY.
  const int64_t D = 128 * dX;
  int64_t num = Y0 * dX + (128 * i + 64 - X0) * dY;
  int64_t row = num >= 0 ? num / D : -((-num + D - 1) / D);
  int64_t err = num - row * D;  // in [0, D)
  for (; 128 * i + 64 <= X1; ++i) {
    if (128 * i + 64 == X0 || 128 * i + 64 == X1) {
      // The segment ends exactly on this column's centre line: under the perturbation it reaches
      // the line only if it lies on the -x side of that end; the reference leaves it open.
      optional.push_back({int(i), int(row - 1)});
      optional.push_back({int(i), int(row)});
    } else if (err == 0) {
      ties.push_back({int(i), int(row - 1), int(i), int(row)});
    } else {
      out.insert({int(i), int(row)});
    }
    err += 128 * dY;  // the next column
    while (err >= D) err -= D, ++row;
    while (err < 0) err += D, --row;
  }
  // Ends: crossings of row centre lines yc = 128 j + 64 inside the partial end columns.
  const int64_t ylo = std::min(Y0, Y1), yhi = std::max(Y0, Y1);
  for (int64_t j = -2; j < kSize + 2; ++j) {
    const int64_t yc = 128 * j + 64;
    if (yc < ylo || yc > yhi || dY == 0) continue;
    // x * 128 = X0 + (yc - Y0) dX / dY, as a fraction num / den with den > 0.
    int64_t xn = X0 * dY + (yc - Y0) * dX, xd = dY;
    if (xd < 0) xn = -xn, xd = -xd;
    const int64_t col = xn >= 0 ? xn / (128 * xd) : -((-xn + 128 * xd - 1) / (128 * xd));
    const bool on_edge = xn == col * 128 * xd;
    const int64_t centre = 128 * col + 64;
    const bool centre_reached = centre >= X0 && centre <= X1;
    if (centre_reached) continue;  // that column is decided by its centre line
    if (yc == Y0 || yc == Y1) {    // an end exactly on the row centre line: open, as above
      optional.push_back({int(col), int(j)});
      if (on_edge) optional.push_back({int(col - 1), int(j)});
    } else if (on_edge)
      ties.push_back({int(col - 1), int(j), int(col), int(j)});
    else
      out.insert({int(col), int(j)});
  }
  return out;
}

TEST(Raster2D, CrosshairEqualsABresenhamRasterizerOnStraightLines) {
  std::mt19937_64 rng(11);
  int tie_cases = 0, lines = 0;
  for (int iter = 0; iter < 600; ++iter) {
    // Half the lines on a coarse 1/2 lattice (many exact ties), half on 1/128; lines crossing
    // the whole image and lines ending inside it.
    const int64_t q = iter % 2 ? 64 : 1;
    std::uniform_int_distribution<int64_t> coord(0, kSize * 128 / q);
    int64_t X0 = coord(rng) * q, Y0 = coord(rng) * q, X1 = coord(rng) * q, Y1 = coord(rng) * q;
    if (iter % 3 == 0) {
      X0 = -256;
      X1 = (kSize + 2) * 128;
    }
    const bool transpose = std::abs(Y1 - Y0) > std::abs(X1 - X0);
    if (transpose) {
      std::swap(X0, Y0);
      std::swap(X1, Y1);
    }
    if (X0 == X1) continue;
    std::vector<std::array<int, 4>> ties;
    std::vector<std::pair<int, int>> optional;
    std::set<std::pair<int, int>> ref = bresenham(X0, Y0, X1, Y1, ties, optional);
    Path p;
    const Point a{double(X0) / 128, double(Y0) / 128}, b{double(X1) / 128, double(Y1) / 128};
    move_to(p, transpose ? Point{a.y, a.x} : a);
    line_to(p, transpose ? Point{b.y, b.x} : b);
    std::set<std::pair<int, int>> got;
    for (const Pixel& px : run(p, Target2D::kCrosshair).pixels)
      got.insert(transpose ? std::pair{px.y, px.x} : std::pair{px.x, px.y});
    auto inside = [](std::pair<int, int> v) {
      return v.first >= 0 && v.second >= 0 && v.first < kSize && v.second < kSize;
    };
    std::set<std::pair<int, int>> allowed;
    for (const auto& v : ref)
      if (inside(v)) {
        EXPECT_TRUE(got.count(v)) << "line " << iter << ": missing pixel " << v.first << " "
                                  << v.second;
        allowed.insert(v);
      }
    for (const auto& t : ties) {
      const std::pair<int, int> u{t[0], t[1]}, w{t[2], t[3]};
      if (inside(u) && inside(w)) {
        EXPECT_TRUE(got.count(u) || got.count(w))
            << "line " << iter << ": neither pixel of the tie " << t[0] << " " << t[1] << " / "
            << t[2] << " " << t[3];
      }
      allowed.insert(u);
      allowed.insert(w);
    }
    allowed.insert(optional.begin(), optional.end());
    for (const auto& v : got)
      EXPECT_TRUE(allowed.count(v))
          << "line " << iter << ": extra pixel " << v.first << " " << v.second;
    tie_cases += !ties.empty();
    ++lines;
  }
  EXPECT_GT(lines, 500);
  EXPECT_GT(tie_cases, 30);  // the coarse lattice exercises the tie rule
}

TEST(Raster2D, ExactTiesOnStraightLinesFollowThePerturbation) {
  // The line y = x / 2 + 1 crosses column centre x = 1/2 ... through arm ends at x = 2m + 1/2?
  // Simplest exact cases: a horizontal line along a row centre line y = 3.5 marks nothing on
  // horizontal arms (it lies on them: the shifted line is above) but crosses every column's
  // vertical arm at y = 3.5 inside the pixel row 3.
  Path h;
  move_to(h, {0.25, 3.5});
  line_to(h, {10.75, 3.5});
  std::vector<Pixel> expect;
  for (int x = 0; x <= 10; ++x) expect.push_back({x, 3});
  EXPECT_EQ(run(h, Target2D::kCrosshair).pixels, expect);
  // A diagonal y = x through pixel corners (ends of vertical arms at x = m + 1/2? no: it meets
  // x = m + 1/2 at y = m + 1/2, the centre): one pixel per column, the diagonal's own.
  Path d;
  move_to(d, {0, 0});
  line_to(d, {8, 8});
  expect.clear();
  for (int x = 0; x < 8; ++x) expect.push_back({x, x});
  EXPECT_EQ(run(d, Target2D::kCrosshair).pixels, expect);
  // A line through an arm end: y = 2 crossed by x = 1/2 ... the vertical line x = 2.5 from
  // y = 0.2 to 5.8 crosses row centre lines at x = 2.5 (pixel centres) and runs along the
  // vertical arms: pixels (2, 0..5).
  Path v;
  move_to(v, {2.5, 0.2});
  line_to(v, {2.5, 5.8});
  expect.clear();
  for (int y = 0; y <= 5; ++y) expect.push_back({2, y});
  EXPECT_EQ(run(v, Target2D::kCrosshair).pixels, expect);
  // The line from (0, 1) to (4, 3) has slope 1/2: it meets x = 1/2 at y = 1.25, x = 1.5 at
  // 1.75, x = 2.5 at 2.25, x = 3.5 at 2.75; and the row line y = 1.5 at x = 1 (a pixel edge,
  // the shared end of the horizontal arms of pixels 0 and 1 in row 1): the perturbation moves
  // the crossing to +x, pixel (1, 1), which the vertical arm at 1.75 marks anyway.
  Path s;
  move_to(s, {0, 1});
  line_to(s, {4, 3});
  expect = {{0, 1}, {1, 1}, {2, 2}, {3, 2}};
  EXPECT_EQ(run(s, Target2D::kCrosshair).pixels, expect);
}

// ---------- fills ----------

// Winding number of polygon `v` (1/128 units) around point c, exactly, or nullopt when c lies on
// the boundary.
std::optional<int> winding(const std::vector<std::pair<int64_t, int64_t>>& v, int64_t cx,
                           int64_t cy) {
  int w = 0;
  for (size_t i = 0; i < v.size(); ++i) {
    const auto [ax, ay] = v[i];
    const auto [bx, by] = v[(i + 1) % v.size()];
    const int64_t o = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
    if (o == 0 && std::min(ax, bx) <= cx && cx <= std::max(ax, bx) && std::min(ay, by) <= cy &&
        cy <= std::max(ay, by))
      return std::nullopt;
    if (ay <= cy && by > cy && o > 0) ++w;
    if (by <= cy && ay > cy && o < 0) --w;
  }
  return w;
}

TEST(Raster2D, CenterFillEqualsPixelCentreSamplingOfPolygons) {
  std::mt19937_64 rng(3);
  int boundary_centres = 0;
  for (int iter = 0; iter < 80; ++iter) {
    const int64_t q = iter % 4 == 0 ? 64 : 1;  // some polygons with vertices on pixel centres
    std::uniform_int_distribution<int64_t> coord(-100 / q, (kSize * 128 + 100) / q);
    std::vector<std::pair<int64_t, int64_t>> v(size_t(3 + iter % 9));
    for (auto& p : v) p = {coord(rng) * q, coord(rng) * q};
    for (FillRule rule : {FillRule::kNonZero, FillRule::kEvenOdd}) {
      Path p;
      move_to(p, {double(v[0].first) / 128, double(v[0].second) / 128});
      for (size_t k = 1; k < v.size(); ++k)
        line_to(p, {double(v[k].first) / 128, double(v[k].second) / 128});
      close_contour(p);
      p.fill = true;
      p.fill_rule = rule;
      p.stroke = false;
      Image got = to_image(run(p, Target2D::kCenter));
      for (int y = 0; y < kSize; ++y)
        for (int x = 0; x < kSize; ++x) {
          const auto w = winding(v, 128 * x + 64, 128 * y + 64);
          if (!w) {
            ++boundary_centres;
            continue;
          }
          const bool in = rule == FillRule::kNonZero ? *w != 0 : (*w & 1) != 0;
          ASSERT_EQ(bool(got.get(x, y)), in)
              << "polygon " << iter << " rule " << int(rule) << " pixel " << x << " " << y;
        }
    }
  }
  EXPECT_GT(boundary_centres, 0);
}

TEST(Raster2D, CenterFillOfAPolygonSharingAnEdgeCoversEachCentreOnce) {
  // Two squares sharing the edge x = 10.5 (through pixel centres): the perturbation gives the
  // centres on it to exactly one of them, so each path's pixels are disjoint and the union is
  // the whole 10.5..20.5 band.
  auto square = [](double x0, double x1) {
    Path p;
    move_to(p, {x0, 2.5});
    line_to(p, {x1, 2.5});
    line_to(p, {x1, 8.5});
    line_to(p, {x0, 8.5});
    close_contour(p);
    p.fill = true;
    p.stroke = false;
    return p;
  };
  const RasterResult a = run(square(2.5, 10.5), Target2D::kCenter);
  const RasterResult b = run(square(10.5, 20.5), Target2D::kCenter);
  std::set<std::pair<int, int>> sa, sb;
  for (const Pixel& p : a.pixels) sa.insert({p.x, p.y});
  for (const Pixel& p : b.pixels) sb.insert({p.x, p.y});
  for (const auto& p : sa) EXPECT_FALSE(sb.count(p)) << p.first << " " << p.second;
  EXPECT_EQ(sa.size() + sb.size(), size_t(18 * 6));
}

TEST(Raster2D, CenterFillOfCurvedOutlinesMatchesSampling) {
  std::mt19937_64 rng(9);
  for (int iter = 0; iter < 30; ++iter) {
    Shape outer = random_shape(iter % 2 ? 3 : 2, rng);
    // A hole: a smaller circle inside, the other way round.
    Path& p = outer.path;
    const double r = 3;
    arc_to(p, {32.3, 31.9}, r, r, 0, 0, iter % 3 ? -2 * std::numbers::pi : 2 * std::numbers::pi);
    close_contour(p);
    for (FillRule rule : {FillRule::kNonZero, FillRule::kEvenOdd}) {
      p.fill = true;
      p.fill_rule = rule;
      const Image got = to_image(run(p, Target2D::kCenter));
      const auto polys = sample(p, 0.005);
      const std::vector<int> wind = windings(polys);
      Image near_centre;  // pixels whose centre is within 0.02 of the outline
      for (const auto& poly : polys)
        for (const Point& q : poly) {
          const int x = int(std::lround(q.x - 0.5)), y = int(std::lround(q.y - 0.5));
          if (x >= 0 && y >= 0 && x < kSize && y < kSize &&
              std::hypot(q.x - x - 0.5, q.y - y - 0.5) < 0.02)
            near_centre.at(x, y) = 1;
        }
      for (int y = 0; y < kSize; ++y)
        for (int x = 0; x < kSize; ++x) {
          const bool near = near_centre.get(x, y);
          const int w = wind[size_t(y) * kSize + size_t(x)];
          if (near) continue;
          const bool in = rule == FillRule::kNonZero ? w != 0 : (w & 1) != 0;
          ASSERT_EQ(bool(got.get(x, y)), in) << "outline " << iter << " pixel " << x << " " << y;
        }
    }
  }
}

TEST(Raster2D, WideStrokesFillTheirOutline) {
  // A horizontal stroke 3 pixels wide along y = 10.5 from x = 5 to 20, butt caps: the centres
  // with 9 < y < 12 and 5 < x < 20.
  Path p;
  move_to(p, {5, 10.5});
  line_to(p, {20, 10.5});
  p.stroke_width = 3;
  const RasterResult r = run(p, Target2D::kCrosshair);
  std::vector<Pixel> expect;
  for (int y = 9; y <= 11; ++y)
    for (int x = 5; x <= 19; ++x) expect.push_back({x, y});
  EXPECT_EQ(r.pixels, expect);
  // A round-capped circle stroke covers every pixel centre within the ring, none far from it.
  Path c;
  arc_to(c, {32, 32}, 15, 15, 0, 0, 2 * std::numbers::pi);
  close_contour(c);
  c.stroke_width = 4;
  const Image im = to_image(run(c, Target2D::kCrosshair));
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      const double d = std::hypot(x + 0.5 - 32, y + 0.5 - 32);
      if (std::abs(d - 15) < 1.95) {
        EXPECT_TRUE(im.get(x, y)) << x << " " << y;
      } else if (std::abs(d - 15) > 2.05) {
        EXPECT_FALSE(im.get(x, y)) << x << " " << y;
      }
    }
}

// ---------- engine properties ----------

TEST(Raster2D, ResultIsTheSameForAnyThreadCountAndSeedChangesFoam) {
  std::mt19937_64 rng(21);
  RasterInput in;
  in.width = in.height = kSize;
  for (int k = 0; k < 40; ++k) in.paths.push_back(random_shape(k % 4, rng).path);
  for (Target2D t : {Target2D::kCrosshair, Target2D::kFoam, Target2D::kCenter}) {
    RasterOptions o;
    o.target = t;
    o.path_index = true;
    o.threads = 1;
    const RasterResult a = rasterize(in, o);
    o.threads = 2;
    const RasterResult b = rasterize(in, o);
    EXPECT_EQ(a.pixels, b.pixels);
    EXPECT_EQ(a.path_of_pixel, b.path_of_pixel);
    EXPECT_TRUE(std::is_sorted(a.pixels.begin(), a.pixels.end(), [](Pixel p, Pixel q) {
      return p.y != q.y ? p.y < q.y : p.x < q.x;
    }));
  }
  RasterOptions o;
  o.target = Target2D::kFoam;
  o.foam_seed = 1;
  const RasterResult a = rasterize(in, o);
  o.foam_seed = 2;
  EXPECT_NE(a.pixels, rasterize(in, o).pixels);
}

TEST(Raster2D, PathIndexIsTheLastPathThatSetThePixel) {
  Path a, b;
  move_to(a, {0.2, 5.5});
  line_to(a, {20.3, 5.5});
  move_to(b, {10.5, 0.3});
  line_to(b, {10.5, 20.2});
  RasterInput in;
  in.width = in.height = 32;
  in.paths = {a, b};
  RasterOptions o;
  o.path_index = true;
  const RasterResult r = rasterize(in, o);
  ASSERT_EQ(r.pixels.size(), r.path_of_pixel.size());
  for (size_t i = 0; i < r.pixels.size(); ++i)
    EXPECT_EQ(r.path_of_pixel[i], r.pixels[i].x == 10 ? 1u : 0u);
}

TEST(Raster2D, SquareIgnoresInputInsideOnePixel) {
  Path p;
  move_to(p, {3.1, 3.2});
  cubic_to(p, {3.9, 3.1}, {3.2, 3.9}, {3.8, 3.7});
  EXPECT_TRUE(run(p, Target2D::kSquare).pixels.empty());
  EXPECT_EQ(run(p, Target2D::kSquare).pixels.size(), 0u);
  // A crossing of a pixel edge marks both pixels.
  Path q;
  move_to(q, {3.5, 3.5});
  line_to(q, {4.5, 3.5});
  const std::vector<Pixel> both = {{3, 3}, {4, 3}};
  EXPECT_EQ(run(q, Target2D::kSquare).pixels, both);
}

TEST(Raster2D, CancelledTokenStopsTheCall) {
  CancelToken token;
  token.cancel();
  RasterInput in;
  in.width = in.height = 256;
  Path p;
  move_to(p, {1, 1});
  line_to(p, {200, 100});
  in.paths = {p};
  RasterOptions o;
  o.cancel = &token;
  try {
    rasterize(in, o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kCancelled);
  }
}

TEST(Raster2D, ValidationNamesTheField) {
  RasterInput in;
  in.width = 0;
  in.height = 10;
  EXPECT_NE(validate(in, {}).message().find("width"), std::string::npos);
  in.width = 10;
  in.height = kMaxRasterSide + 1;
  EXPECT_NE(validate(in, {}).message().find("height"), std::string::npos);
  in.width = in.height = 60000;  // 3.6e9 pixels: over the default limit, before any allocation
  EXPECT_EQ(validate(in, {}).code(), StatusCode::kResourceExhausted);
  in.width = in.height = 16;
  Path p;
  move_to(p, {1, 1});
  line_to(p, {std::nan(""), 2});
  in.paths = {p};
  const Status s = validate(in, {});
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("paths[0].contours[0].segments[0].p[1].x"), std::string::npos)
      << s.message();
  in.paths[0].contours[0].segments[0].p[1] = {2, 2};
  in.paths[0].stroke_width = -1;
  EXPECT_NE(validate(in, {}).message().find("paths[0].stroke_width"), std::string::npos);
  try {
    rasterize(in, {});
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kInvalidArgument);
  }
}

TEST(Raster2D, CataloguesEveryTargetByName) {
  for (const char* n : {"cross-diagonal", "crosshair-2d", "diamond", "square", "single-diagonal-2d",
                        "foam-2d", "tunnel-free-8", "center"})
    EXPECT_TRUE(parse_target2d(n).has_value()) << n;
  EXPECT_FALSE(parse_target2d("nope").has_value());
}

}  // namespace
}  // namespace topovox::raster2d
