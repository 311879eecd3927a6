// topovox_winding_reference: --inside generalized against the brute-force generalized winding
// number (every triangle's exact solid angle at every voxel centre) on a small grid: the voxels
// that differ, and the two times.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>
#include <thread>
#include <vector>

#include "topovox/winding.h"
#include "winding_lattice.h"

namespace {

using namespace topovox;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: topovox_winding_reference MESH RESOLUTION\n");
    return 2;
  }
  try {
    const bench::LatticeMesh lattice = bench::load_lattice_mesh(argv[1], argv[2]);
    const Mesh& mesh = lattice.mesh;
    const Grid& grid = lattice.grid;
    VoxelizeOptions o;
    o.target = Target::kCenter;
    o.inside = InsideRule::kGeneralized;
    o.threads = 2;
    auto t0 = std::chrono::steady_clock::now();
    const VoxelSet fast = voxelize({mesh}, grid, o);
    const double fast_seconds = seconds_since(t0);
    t0 = std::chrono::steady_clock::now();
    const WindingNumber field(lattice.xyz, lattice.triangles);
    const VoxelLookup fast_voxels(fast);
    std::atomic<int64_t> next_z{0};
    std::atomic<uint64_t> inside{0}, differ{0};
    auto slices = [&] {
      for (int64_t k; (k = next_z++) < grid.dims[2];)
        for (int64_t j = 0; j < grid.dims[1]; ++j)
          for (int64_t i = 0; i < grid.dims[0]; ++i) {
            const double q[3] = {double(i) + 0.5, double(j) + 0.5, double(k) + 0.5};
            const bool in = std::fabs(field.brute_force(q)) >= 0.5;
            inside += in;
            differ += in != fast_voxels.contains(i, j, k);
          }
    };
    std::thread a(slices), b(slices);
    a.join(), b.join();
    std::printf("%llu %llu %llu %.3f %.3f\n", static_cast<unsigned long long>(fast.voxel_count()),
                static_cast<unsigned long long>(inside.load()),
                static_cast<unsigned long long>(differ.load()), fast_seconds, seconds_since(t0));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "topovox_winding_reference: %s\n", e.what());
    return 2;
  }
}
