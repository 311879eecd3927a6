// Tests of the 2D rasterizer's limits (core/src/raster2d): absurd sizes refused by validate naming
// the field (stroke widths, conic weights, arc sweeps); the widest strokes rasterized without
// overflow, right (against the distance to the curve) and at a cost that follows their outline;
// deadlines that stop the work inside one path; fills of many long edges and the path index
// without memory per crossing or per pixel; and the memory budget, whose estimate bounds what the
// call allocates and refuses a job before it allocates.
#include <gtest/gtest.h>

#include <time.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "support/segment_points.h"
#include "support/voxelize_helpers.h"
#include "topovox/raster2d.h"

namespace topovox::raster2d {
namespace {

using Clock = std::chrono::steady_clock;

// ---------- helpers ----------

RasterInput one_path(int w, int h, Path p) {
  RasterInput in;
  in.width = w;
  in.height = h;
  in.paths.push_back(std::move(p));
  return in;
}

Path stroke_of(std::initializer_list<Point> cubic, double width, LineCap cap = LineCap::kButt) {
  Path p;
  const Point* q = cubic.begin();
  move_to(p, q[0]);
  cubic_to(p, q[1], q[2], q[3]);
  p.stroke_width = width;
  p.cap = cap;
  return p;
}

// One open conic segment a -> b -> c of weight w (no validation: the weight may be absurd).
Path conic_path(Point a, Point b, Point c, double w) {
  Segment s;
  s.kind = SegmentKind::kConic;
  s.p = {a, b, c, Point{}};
  s.weight = w;
  Path p;
  p.contours.push_back({{s}, false});
  return p;
}

std::vector<uint8_t> mask_of(const RasterResult& r) {
  std::vector<uint8_t> m(size_t(r.width) * size_t(r.height), 0);
  for (const Pixel& p : r.pixels) m[size_t(p.y) * size_t(r.width) + size_t(p.x)] = 1;
  return m;
}

uint64_t vm_kib(const char* key) {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind(key, 0) == 0) return std::stoull(line.substr(line.find(':') + 1));
  return 0;
}

// The growth of the process's peak resident memory while f runs, in MiB: the kernel's high-water
// mark reset first (/proc/self/clear_refs "5"); 0 (nothing to check) when it cannot be reset.
int64_t peak_growth_mib(const std::function<void()>& f) {
  {
    std::ofstream reset("/proc/self/clear_refs");
    reset << "5";
    if (!reset.flush()) {
      f();
      return 0;
    }
  }
  const uint64_t before = vm_kib("VmRSS:");
  const bool reset = vm_kib("VmHWM:") <= before + 1024;
  f();
  if (!reset) return 0;
  return int64_t(vm_kib("VmHWM:") - before) / 1024;
}

// The CPU seconds this process has used (every thread).
double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

// Expects rasterize to throw kDeadlineExceeded with a deadline `after_s` seconds away, and
// returns the CPU seconds the call used. Before its deadline the call can use at most after_s
// per worker thread, however loaded the machine is; whatever it uses beyond is work done after
// the deadline (a loaded machine only gives it less CPU, never more).
double cpu_seconds_until_deadline_error(const RasterInput& in, RasterOptions o, double after_s) {
  CancelToken token;
  const double cpu0 = process_cpu_seconds();
  token.set_deadline(Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>(after_s)));
  o.cancel = &token;
  try {
    rasterize(in, o);
    ADD_FAILURE() << "the job finished before its deadline: make it longer";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kDeadlineExceeded) << e.what();
  }
  return process_cpu_seconds() - cpu0;
}

// A deadline of 0.5 s on two worker threads: at most 1 CPU second before it, and the rule allows
// one more after it (here 2: generous, and still far from the minutes the jobs below need).
constexpr double kDeadlineSeconds = 0.5;
constexpr int kDeadlineThreads = 2;
constexpr double kMaxCpuSeconds = kDeadlineSeconds * kDeadlineThreads + 2;

// ---------- the gate ----------

TEST(Raster2DLimits, StrokeWidthsOverTheLimitAreRefusedNamingTheField) {
  for (double width : {1e300, 1e20, 2 * kMaxStrokeWidth}) {
    RasterInput in = one_path(64, 64, stroke_of({{1, 1}, {20, 60}, {40, 1}, {60, 60}}, 1));
    Path wide = in.paths[0];
    wide.stroke_width = width;
    in.paths.push_back(wide);
    const Status s = validate(in, {});
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << width;
    EXPECT_NE(s.message().find("paths[1].stroke_width"), std::string::npos) << s.message();
    try {
      rasterize(in, {});
      ADD_FAILURE() << "rasterized a stroke of width " << width;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), StatusCode::kInvalidArgument);
    }
  }
  RasterInput widest = one_path(8, 8, stroke_of({{1, 1}, {2, 6}, {4, 1}, {6, 6}}, kMaxStrokeWidth));
  EXPECT_TRUE(validate(widest, {}).ok());
}

TEST(Raster2DLimits, ConicWeightsOutsideTheRangeAreRefusedNamingTheField) {
  for (double w : {1e300, 1e-300, 2 * kMaxConicWeight, 0.5 / kMaxConicWeight, 0.0, -1.0}) {
    const Status st = validate(one_path(64, 64, conic_path({1, 1}, {30, 60}, {60, 1}, w)), {});
    EXPECT_EQ(st.code(), StatusCode::kInvalidArgument) << w;
    EXPECT_NE(st.message().find("paths[0].contours[0].segments[0].weight"), std::string::npos)
        << st.message();
  }
}

TEST(Raster2DLimits, ExtremeConicWeightsWithinTheRangeRasterizeInsideTheirHull) {
  for (double w : {kMaxConicWeight, 1 / kMaxConicWeight}) {
    for (int mode = 0; mode < 3; ++mode) {
      Path p = conic_path({3.3, 5.1}, {30.2, 60.7}, {60.4, 2.9}, w);
      p.fill = mode == 1;
      p.stroke = mode != 1;
      p.stroke_width = mode == 2 ? 3 : 0;
      for (Target2D t : {Target2D::kCrosshair, Target2D::kFoam, Target2D::kSquare}) {
        RasterOptions o;
        o.target = t;
        const RasterResult r = rasterize(one_path(64, 64, p), o);
        // (The fill of a conic of weight ~0 is the sliver along its chord: no centre inside.)
        if (mode != 1 || w > 1) {
          EXPECT_FALSE(r.pixels.empty()) << w << " mode " << mode;
        }
        // Within the control triangle's box (grown by the stroke and the conservative ties).
        for (const Pixel& q : r.pixels) {
          EXPECT_GE(q.x, 1);
          EXPECT_LE(q.x, 62);
          EXPECT_GE(q.y, 0);
          EXPECT_LE(q.y, 62);
        }
      }
    }
  }
}

TEST(Raster2DLimits, ArcSweepsMustBeFiniteAndBounded) {
  for (double sweep :
       {1e300, -1e300, double(NAN), double(INFINITY), 2 * std::numbers::pi * (kMaxArcTurns + 1)}) {
    Path p;
    try {
      arc_to(p, {10, 10}, 5, 5, 0, 0, sweep);
      ADD_FAILURE() << "accepted a sweep of " << sweep;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), StatusCode::kInvalidArgument);
      EXPECT_NE(std::string(e.what()).find("dtheta"), std::string::npos) << e.what();
    }
    EXPECT_TRUE(p.contours.empty() || p.contours.back().segments.size() <= 1);
  }
  Path three_turns;
  arc_to(three_turns, {10, 10}, 5, 5, 0, 0, 6 * std::numbers::pi);
  EXPECT_EQ(three_turns.contours.back().segments.size(), 12u);
}

// ---------- wide strokes ----------

// The documented wide stroke of one segment, written out here: the quads between the offset
// samples at t = k / n (n = 1 for a line, else the control polygon's length rounded up, in
// [4, 4096]), each filled by the non-zero rule, and a disc at each end (round caps). The
// samples' directions are the Bezier's (or the conic's rational) derivative. Returns whether the
// centre c is inside; `near` is set when c is within 1e-6 of a piece's boundary (the test skips
// it: there the library's own curve evaluation decides).
class QuadUnion {
 public:
  QuadUnion(const Segment& s, double h) : h_(h), a_(s.p[0]), b_(s.end()) {
    const int np = s.kind == SegmentKind::kLine ? 2 : s.kind == SegmentKind::kCubic ? 4 : 3;
    double poly = 0;
    for (int k = 1; k < np; ++k)
      poly += std::hypot(s.p[size_t(k)].x - s.p[size_t(k - 1)].x,
                         s.p[size_t(k)].y - s.p[size_t(k - 1)].y);
    const int n = s.kind == SegmentKind::kLine ? 1 : int(std::clamp(std::ceil(poly), 4.0, 4096.0));
    for (int k = 0; k <= n; ++k) {
      const double t = double(k) / n;
      const Point q = k == 0 ? s.p[0] : k == n ? s.end() : test::segment_point(s, t);
      const Point d = direction(s, t);
      const double len = std::hypot(d.x, d.y);
      const Point nrm = len == 0 ? Point{0, 0} : Point{-d.y / len, d.x / len};
      left_.push_back({q.x + h * nrm.x, q.y + h * nrm.y});
      right_.push_back({q.x - h * nrm.x, q.y - h * nrm.y});
    }
  }
  bool inside(Point c, bool round_caps, bool& near) const {
    near = false;
    bool in = false;
    for (size_t k = 1; k < left_.size(); ++k) {
      const Point quad[4] = {left_[k - 1], left_[k], right_[k], right_[k - 1]};
      int winding = 0;
      for (int e = 0; e < 4; ++e) {
        const Point p = quad[e], q = quad[(e + 1) % 4];
        const double dx = q.x - p.x, dy = q.y - p.y, l2 = dx * dx + dy * dy;
        const double f =
            l2 > 0 ? std::clamp(((c.x - p.x) * dx + (c.y - p.y) * dy) / l2, 0.0, 1.0) : 0;
        if (std::hypot(p.x + f * dx - c.x, p.y + f * dy - c.y) < 1e-6 * std::max(1.0, h_))
          near = true;
        if ((p.y <= c.y) != (q.y <= c.y) && p.x + (c.y - p.y) * dx / dy < c.x)
          winding += q.y > p.y ? 1 : -1;
      }
      in |= winding != 0;
    }
    if (round_caps)
      for (const Point e : {a_, b_}) {
        const double d = std::hypot(e.x - c.x, e.y - c.y);
        if (std::abs(d - h_) < 1e-6 * std::max(1.0, h_)) near = true;
        in |= d < h_;
      }
    return in;
  }

 private:
  static Point direction(const Segment& s, double t) {
    const Point* p = s.p.data();
    switch (s.kind) {
      case SegmentKind::kLine:
        return {p[1].x - p[0].x, p[1].y - p[0].y};
      case SegmentKind::kQuadratic: {
        const Point a = test::lerp(p[0], p[1], t), b = test::lerp(p[1], p[2], t);
        return {b.x - a.x, b.y - a.y};
      }
      case SegmentKind::kCubic: {
        const Point a = test::lerp(p[0], p[1], t), b = test::lerp(p[1], p[2], t),
                    c = test::lerp(p[2], p[3], t);
        const Point ab = test::lerp(a, b, t), bc = test::lerp(b, c, t);
        return {bc.x - ab.x, bc.y - ab.y};
      }
      case SegmentKind::kConic: {
        // (N'W - NW') of N = sum w_i B_i P_i, W = sum w_i B_i.
        const double w = s.weight, b[3] = {(1 - t) * (1 - t), 2 * t * (1 - t), t * t};
        const double db[3] = {-2 * (1 - t), 2 - 4 * t, 2 * t}, wi[3] = {1, w, 1};
        double W = 0, dW = 0, Nx = 0, Ny = 0, dNx = 0, dNy = 0;
        for (int i = 0; i < 3; ++i) {
          W += wi[i] * b[i];
          dW += wi[i] * db[i];
          Nx += wi[i] * b[i] * p[i].x;
          Ny += wi[i] * b[i] * p[i].y;
          dNx += wi[i] * db[i] * p[i].x;
          dNy += wi[i] * db[i] * p[i].y;
        }
        return {dNx * W - Nx * dW, dNy * W - Ny * dW};
      }
    }
    return {0, 0};
  }
  double h_;
  Point a_, b_;
  std::vector<Point> left_, right_;
};

TEST(Raster2DLimits, WideStrokesAreTheUnionOfTheirQuadsAndCaps) {
  // Widths from a few pixels to many times the curves' radius of curvature (the quads are then
  // bow-ties) and past the image, on cubics (some with loops and tight turns) and conic arcs:
  // the stroke's pieces, united, against the same pieces tested one by one here.
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> u(-8, 40);
  const int size = 32;
  uint64_t checked = 0;
  for (int iter = 0; iter < 30; ++iter) {
    const double width = std::vector<double>{3, 9, 30, 90, 400, 5000}[size_t(iter % 6)];
    const bool round = iter % 2 == 0;
    Path p = stroke_of({{u(rng), u(rng)}, {u(rng), u(rng)}, {u(rng), u(rng)}, {u(rng), u(rng)}},
                       width, round ? LineCap::kRound : LineCap::kButt);
    if (iter % 5 == 3) {  // a conic arc instead
      Path arc;
      arc_to(arc, {u(rng), u(rng)}, 6, 11, 0.3, 0.2, 1.4);
      p.contours = arc.contours;
    }
    const Segment& s = p.contours[0].segments.back();
    const std::vector<uint8_t> got = mask_of(rasterize(one_path(size, size, p), {}));
    const QuadUnion expect(s, 0.5 * width);
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        bool near = false;
        const bool in = expect.inside({x + 0.5, y + 0.5}, round, near);
        if (near) continue;
        ++checked;
        ASSERT_EQ(bool(got[size_t(y) * size + size_t(x)]), in)
            << "iteration " << iter << " width " << width << " pixel " << x << " " << y;
      }
  }
  EXPECT_GT(checked, uint64_t(29) * size * size);
}

TEST(Raster2DLimits, TheWidestStrokeCoversEveryPixelItReachesWithoutOverflow) {
  // Under UBSan this is the stroke of width 1e300 from the issue, at the largest width allowed:
  // an outline 2^23 pixels out, every centre of the image inside it.
  const int size = 128;
  for (LineCap cap : {LineCap::kButt, LineCap::kRound, LineCap::kSquare}) {
    const Path p = stroke_of({{-5, 7}, {200, 90}, {-60, 40}, {130, 120}}, kMaxStrokeWidth, cap);
    const RasterResult r = rasterize(one_path(size, size, p), {});
    EXPECT_EQ(r.pixels.size(), size_t(size) * size) << int(cap);
  }
  // The same far from the image (2^24 pixels out, the farthest coordinates allowed): the stroke
  // reaches the image only with its outer half.
  const double far = kMaxCoordinateOffset;
  const Path off = stroke_of({{-far, -far}, {-far, far}, {far, far}, {far, -far}}, kMaxStrokeWidth);
  ASSERT_TRUE(validate(one_path(size, size, off), {}).ok());
  const RasterResult r = rasterize(one_path(size, size, off), {});
  EXPECT_LE(r.pixels.size(), size_t(size) * size);
}

TEST(Raster2DLimits, AWideStrokesCostFollowsItsOutlineNotItsWidth) {
  // Every quad between offset samples spans the image's rows here: filled one by one they cost
  // (chords x rows) crossings, about 10^6; as runs, the outline's rows only.
  const int size = 512;
  const Path p = stroke_of({{10, 500}, {100, -300}, {400, 900}, {500, 20}}, 1000, LineCap::kRound);
  const RasterResult r = rasterize(one_path(size, size, p), {});
  EXPECT_EQ(r.pixels.size(), size_t(size) * size);
  EXPECT_LT(r.stats.crossings, uint64_t(40) * (size + size)) << r.stats.crossings;
}

TEST(Raster2DLimits, AWideStrokesSegmentsOffTheImageCostNoOutline) {
  // 200,000 long cubics (control polygons of thousands of pixels: 4096 chords each if sampled)
  // passing beside a 64 x 64 image: 8 * 10^8 offset samples, many CPU seconds, if the outline
  // were built before it is clipped to the image. None reaches it.
  Path p;
  move_to(p, {-100, -5000});
  for (int i = 0; i < 200000; ++i) {
    const double y = (i % 2) ? -5000 : 5000;
    cubic_to(p, {-3000, -y}, {-3000, y}, {-100, y});
  }
  p.stroke_width = 20;
  const double cpu0 = process_cpu_seconds();
  const RasterResult r = rasterize(one_path(64, 64, p), {});
  EXPECT_LT(process_cpu_seconds() - cpu0, 2.0);
  EXPECT_TRUE(r.pixels.empty());
  EXPECT_EQ(r.stats.crossings, 0u);
}

// ---------- deadlines inside one path ----------

TEST(Raster2DLimits, DeadlineStopsAWideStrokeInsideOnePath) {
  // One path (one work item) of 20,000 wide cubic zigzags over a 2048 x 2048 image: a minute or
  // more of work; the deadline must stop it within seconds, not at the end of the path.
  Path p;
  move_to(p, {0, 0});
  for (int i = 0; i < 20000; ++i) {
    const double y0 = (i % 2) ? 2048 : 0, y1 = (i % 2) ? 0 : 2048;
    cubic_to(p, {300, y0 + (y1 - y0) * 0.3}, {1700, y0 + (y1 - y0) * 0.7},
             {double(i % 7) * 300, y1});
  }
  p.stroke_width = 3000;
  RasterOptions o;
  o.threads = kDeadlineThreads;
  EXPECT_LT(cpu_seconds_until_deadline_error(one_path(2048, 2048, p), o, kDeadlineSeconds),
            kMaxCpuSeconds);
}

TEST(Raster2DLimits, DeadlineStopsAFillInsideOnePath) {
  // One filled zigzag of 250,000 edges, each crossing all 4096 rows: 10^9 crossings, band by
  // band; the deadline must stop it within seconds.
  Path p;
  move_to(p, {0, 0});
  for (int i = 1; i <= 250000; ++i) line_to(p, {double(i % 4000), (i % 2) ? 4096.0 : 0.0});
  close_contour(p);
  p.fill = true;
  p.stroke = false;
  RasterOptions o;
  o.threads = kDeadlineThreads;
  EXPECT_LT(cpu_seconds_until_deadline_error(one_path(4000, 4096, p), o, kDeadlineSeconds),
            kMaxCpuSeconds);
}

// ---------- memory ----------

// A polygon whose `edges` edges all cross rows 0..h-1: even-odd, its inside is known per row by
// counting the edges left of each centre.
Path zigzag(int edges, int w, int h) {
  Path p;
  move_to(p, {0.25, 0.25});
  for (int i = 1; i <= edges; ++i)
    line_to(p, {0.25 + double(i) * (w - 0.5) / edges, (i % 2) ? h - 0.25 : 0.25});
  line_to(p, {w - 0.25, -1});
  line_to(p, {0.25, -1});
  close_contour(p);
  p.fill = true;
  p.stroke = false;
  p.fill_rule = FillRule::kEvenOdd;
  return p;
}

TEST(Raster2DLimits, AFillOfManyLongEdgesIsDoneBandByBandNotHeldWhole) {
  // 3,000 edges x 2048 rows = 6e6 crossings: 150 MB held at once if a path's crossings were
  // collected whole; band by band, about 24 MB per worker.
  const int w = 1024, h = 2048, edges = 3000;
  const Path p = zigzag(edges, w, h);
  RasterResult r;
  const int64_t growth = peak_growth_mib([&] { r = rasterize(one_path(w, h, p), {}); });
  EXPECT_LT(growth, 100) << "MiB";
  EXPECT_GE(r.stats.crossings, uint64_t(edges) * h);
  // Rows checked against their own crossings: the centre (x + 1/2, y + 1/2) is inside iff an odd
  // number of the polygon's edges cross its row left of it.
  const std::vector<uint8_t> got = mask_of(r);
  for (int y : {0, 1, 7, 1000, 1500, 2046, h - 1}) {
    const double cy = y + 0.5;
    std::vector<double> xs;
    const Contour& c = p.contours[0];
    for (const Segment& s : c.segments) {
      const Point a = s.p[0], b = s.p[1];
      if ((a.y <= cy) != (b.y <= cy)) xs.push_back(a.x + (cy - a.y) * (b.x - a.x) / (b.y - a.y));
    }
    std::sort(xs.begin(), xs.end());
    size_t left = 0;
    for (int x = 0; x < w; ++x) {
      while (left < xs.size() && xs[left] < x + 0.5) ++left;
      ASSERT_EQ(bool(got[size_t(y) * w + size_t(x)]), (left & 1) == 1) << x << " " << y;
    }
  }
}

TEST(Raster2DLimits, ThePathIndexKeepsNoImageOfFourBytesPerPixel) {
  // 16384^2 pixels: a dense index would be 1 GiB; two short lines need the bitmap and the ranks.
  Path a, b;
  move_to(a, {10.2, 10.5});
  line_to(a, {300.7, 200.1});
  move_to(b, {10.5, 200.3});
  line_to(b, {300.1, 10.2});
  RasterInput in = one_path(16384, 16384, a);
  in.paths.push_back(b);
  RasterOptions o;
  o.path_index = true;
  RasterResult r;
  const int64_t growth = peak_growth_mib([&] { r = rasterize(in, o); });
  EXPECT_LT(growth, 512) << "MiB";
  ASSERT_EQ(r.pixels.size(), r.path_of_pixel.size());
  EXPECT_GT(r.pixels.size(), 500u);
}

TEST(Raster2DLimits, ThePathIndexIsTheLastPathThatMarksEachPixel) {
  // Overlapping fills, wide strokes and centre lines: each pixel's index against the paths
  // rasterized one at a time, the largest that marks it.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-10, 74);
  RasterInput in;
  in.width = in.height = 64;
  for (int i = 0; i < 12; ++i) {
    Path p = stroke_of({{u(rng), u(rng)}, {u(rng), u(rng)}, {u(rng), u(rng)}, {u(rng), u(rng)}},
                       i % 3 == 0   ? 0.0
                       : i % 3 == 1 ? 6.0
                                    : 1.0);
    p.fill = i % 4 == 2;
    in.paths.push_back(p);
  }
  for (Target2D t : {Target2D::kCrosshair, Target2D::kCenter, Target2D::kFoam}) {
    RasterOptions o;
    o.target = t;
    o.path_index = true;
    const RasterResult all = rasterize(in, o);
    std::vector<int> last(64 * 64, -1);
    for (size_t i = 0; i < in.paths.size(); ++i) {
      RasterOptions alone = o;
      alone.path_index = false;
      for (const Pixel& q : rasterize(one_path(64, 64, in.paths[i]), alone).pixels)
        last[size_t(q.y) * 64 + size_t(q.x)] = int(i);
    }
    size_t marked = 0;
    for (int v : last) marked += v >= 0;
    ASSERT_EQ(all.pixels.size(), marked);
    for (size_t i = 0; i < all.pixels.size(); ++i)
      ASSERT_EQ(int(all.path_of_pixel[i]),
                last[size_t(all.pixels[i].y) * 64 + size_t(all.pixels[i].x)])
          << int(t) << " pixel " << all.pixels[i].x << " " << all.pixels[i].y;
  }
}

Path full_fill(int w, int h) {
  Path p;
  move_to(p, {0, 0});
  line_to(p, {double(w), 0});
  line_to(p, {double(w), double(h)});
  line_to(p, {0, double(h)});
  close_contour(p);
  p.fill = true;
  p.stroke = false;
  return p;
}

TEST(Raster2DLimits, TheMemoryBudgetRefusesAJobBeforeAllocating) {
  // The 70-byte request: a 16384^2 fill with path_index. Its pixel list alone is 3 GiB
  // (12 bytes per pixel): estimated as such, and refused under a 1 GiB budget with nothing
  // image-sized allocated.
  RasterInput in = one_path(16384, 16384, full_fill(16384, 16384));
  RasterOptions o;
  o.path_index = true;
  const RasterMemoryEstimate e = estimate_memory(in, o);
  EXPECT_EQ(e.pixels, uint64_t(16384) * 16384 * 12);
  EXPECT_LT(e.total(), e.pixels + (uint64_t{256} << 20));
  o.memory_budget = uint64_t{1} << 30;
  const int64_t growth = peak_growth_mib([&] {
    try {
      rasterize(in, o);
      ADD_FAILURE() << "ran over its budget";
    } catch (const Error& err) {
      EXPECT_EQ(err.code(), StatusCode::kResourceExhausted);
      EXPECT_NE(std::string(err.what()).find("memory_budget"), std::string::npos) << err.what();
    }
  });
  EXPECT_LT(growth, 16) << "MiB";
  // A thin line on the same image is estimated small: its pixels, not the image's.
  Path line;
  move_to(line, {1, 1});
  line_to(line, {16000, 9000});
  EXPECT_LT(estimate_memory(one_path(16384, 16384, line), o).total(), uint64_t{256} << 20);
}

TEST(Raster2DLimits, TheEstimateBoundsWhatTheCallAllocates) {
  // The result's bytes within the estimate's pixel part for every target and kind of path, and
  // the peak memory of a big fill within the whole estimate.
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> u(-20, 84);
  for (int iter = 0; iter < 40; ++iter) {
    RasterInput in;
    in.width = 48 + iter % 17;
    in.height = 64;
    for (int i = 0; i < 1 + iter % 4; ++i) {
      Path p = stroke_of({{u(rng), u(rng)}, {u(rng), u(rng)}, {u(rng), u(rng)}, {u(rng), u(rng)}},
                         std::vector<double>{0, 0.5, 1, 4, 25}[size_t(iter + i) % 5],
                         LineCap(int(iter % 3)));
      p.fill = (iter + i) % 3 == 0;
      in.paths.push_back(p);
    }
    for (const Target2DInfo& t : target2d_catalogue()) {
      RasterOptions o;
      o.target = t.target;
      o.path_index = iter % 2 == 1;
      const RasterResult r = rasterize(in, o);
      const uint64_t bytes = r.pixels.size() * sizeof(Pixel) + r.path_of_pixel.size() * 4;
      ASSERT_LE(bytes, estimate_memory(in, o).pixels) << t.name << " iteration " << iter;
    }
  }
  const RasterInput big = one_path(4096, 4096, full_fill(4096, 4096));
  RasterOptions o;
  o.path_index = true;
  const int64_t growth = peak_growth_mib([&] { rasterize(big, o); });
  // Under AddressSanitizer the resident size also holds its shadow memory and freed-memory
  // quarantine (about 7% more here), which the estimate rightly does not count.
  const uint64_t slack = test::kSanitizedBuild ? (estimate_memory(big, o).total() >> 22) : 0;
  EXPECT_LE(uint64_t(growth), (estimate_memory(big, o).total() >> 20) + 8 + slack);
}

}  // namespace
}  // namespace topovox::raster2d
