// The rasterize floor: a 4096 x 4096 image of 10,000 random cubic Beziers (control points
// uniform over the image, seeded) with crosshair-2d, on 1 and 2 threads; best of N runs.
// For context, the same curves flattened into 64 chords each and rasterized with crosshair-2d
// (the same engine on line segments: the cost of exact curve roots against straight pieces).
// Usage: topovox_raster2d_bench [CURVES] [SIZE] [RUNS]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <random>

#include "topovox/raster2d.h"

using namespace topovox::raster2d;

namespace {

double best_seconds(const RasterInput& in, const RasterOptions& o, int runs, RasterResult* out) {
  double best = 1e30;
  for (int r = 0; r < runs; ++r) {
    timespec c0{}, c1{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c0);
    const auto t0 = std::chrono::steady_clock::now();
    RasterResult res = rasterize(in, o);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c1);
    const double cpu = double(c1.tv_sec - c0.tv_sec) + 1e-9 * double(c1.tv_nsec - c0.tv_nsec);
    // CPU time shows how much of the wall time was spent waiting for a core on a shared machine.
    std::printf("  run %d (%d threads): %.3f s wall, %.3f s cpu (mark %.3f s, list %.3f s)\n", r,
                o.threads, s, cpu, res.stats.mark_seconds, res.stats.list_seconds);
    best = std::min(best, s);
    if (out && r == 0) *out = std::move(res);
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  const int curves = argc > 1 ? std::atoi(argv[1]) : 10000;
  const int size = argc > 2 ? std::atoi(argv[2]) : 4096;
  const int runs = argc > 3 ? std::atoi(argv[3]) : 5;
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> u(0, size);
  RasterInput cubic, chords;
  cubic.width = cubic.height = chords.width = chords.height = size;
  for (int i = 0; i < curves; ++i) {
    Path p;
    const Point a{u(rng), u(rng)}, b{u(rng), u(rng)}, c{u(rng), u(rng)}, d{u(rng), u(rng)};
    move_to(p, a);
    cubic_to(p, b, c, d);
    Path q;
    move_to(q, a);
    for (int k = 1; k <= 64; ++k) {
      const double t = k / 64.0, s = 1 - t;
      line_to(q, {s * s * s * a.x + 3 * s * s * t * b.x + 3 * s * t * t * c.x + t * t * t * d.x,
                  s * s * s * a.y + 3 * s * s * t * b.y + 3 * s * t * t * c.y + t * t * t * d.y});
    }
    cubic.paths.push_back(std::move(p));
    chords.paths.push_back(std::move(q));
  }
  RasterOptions o;
  o.target = Target2D::kCrosshair;
  RasterResult r;
  o.threads = 1;
  const double t1 = best_seconds(cubic, o, runs, &r);
  o.threads = 2;
  const double t2 = best_seconds(cubic, o, runs, nullptr);
  RasterResult rc;
  const double tc = best_seconds(chords, o, runs, &rc);
  std::printf(
      "rasterize %d random cubic Beziers, %dx%d, crosshair-2d: %.3f s on 1 thread, %.3f s on 2 "
      "threads (best of %d); %llu crossings (%.1f M/s on 2 threads), %zu pixels set\n",
      curves, size, size, t1, t2, runs, static_cast<unsigned long long>(r.stats.crossings),
      double(r.stats.crossings) / t2 / 1e6, r.pixels.size());
  std::printf(
      "context: the same curves as 64 chords each (%d line segments), 2 threads: %.3f s, "
      "%zu pixels set\n",
      curves * 64, tc, rc.pixels.size());
  return 0;
}
