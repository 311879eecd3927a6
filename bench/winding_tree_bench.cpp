// topovox_winding_tree_bench: the winding number tree alone (CPU seconds): its build (on oneTBB)
// over a mesh in the lattice of a grid, and evaluations at voxel centres near and away from the
// surface on one thread, with a digest of the values (two builds that must agree print the same
// digest).
#include <time.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <random>
#include <string>
#include <vector>

#include "topovox/winding.h"
#include "winding_lattice.h"

namespace {

using namespace topovox;

// CPU seconds of the calling thread, or of the whole process (the build runs on oneTBB).
double cpu_seconds(clockid_t clock = CLOCK_THREAD_CPUTIME_ID) {
  timespec t{};
  clock_gettime(clock, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: topovox_winding_tree_bench MESH RESOLUTION QUERIES\n");
    return 2;
  }
  try {
    const bench::LatticeMesh lattice = bench::load_lattice_mesh(argv[1], argv[2]);
    const Grid& grid = lattice.grid;
    const std::vector<double>& xyz = lattice.xyz;
    double t0 = cpu_seconds(CLOCK_PROCESS_CPUTIME_ID);
    const WindingNumber field(xyz, lattice.triangles);
    const double build = cpu_seconds(CLOCK_PROCESS_CPUTIME_ID) - t0;
    // Half the queries at the voxel centres next to random vertices (the near field), half
    // anywhere in the grid.
    std::mt19937_64 rng(16);
    const long queries = std::stol(argv[3]);
    std::vector<std::array<double, 3>> points;
    for (long i = 0; i < queries; ++i) {
      std::array<double, 3> q{};
      if (i % 2 == 0) {
        const size_t v = rng() % (xyz.size() / 3);
        for (int a = 0; a < 3; ++a)
          q[a] = std::floor(xyz[3 * v + size_t(a)]) + 0.5 + double(int(rng() % 5) - 2);
      } else {
        for (int a = 0; a < 3; ++a) q[a] = double(rng() % uint64_t(grid.dims[a])) + 0.5;
      }
      points.push_back(q);
    }
    t0 = cpu_seconds();
    uint64_t digest = 0, inside = 0;
    for (const auto& q : points) {
      const WindingValue w = field(q.data());
      uint64_t bits = 0;
      std::memcpy(&bits, &w.value, sizeof bits);
      digest = digest * 1099511628211u ^ bits;
      inside += std::fabs(w.value) >= 0.5;
    }
    const double evaluate = cpu_seconds() - t0;
    std::printf(
        "triangles %zu build_cpu_s %.3f queries %ld eval_cpu_s %.3f us_per_query %.2f inside %llu "
        "digest %016llx\n",
        field.triangle_count(), build, queries, evaluate, 1e6 * evaluate / double(queries),
        static_cast<unsigned long long>(inside), static_cast<unsigned long long>(digest));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "topovox_winding_tree_bench: %s\n", e.what());
    return 2;
  }
}
