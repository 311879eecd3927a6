// The attributes floor: bunny00 at 1024 across on 2 threads, crosshair, engine time with
// --attributes material,normal against the one-bit run in the same process (runs interleaved,
// best of N each), reported as a ratio with the attribute bytes per set voxel and a digest of the
// attributes (independent of tile order), so that a faster pass can be checked to give the same.
// Usage: topovox_attributes_bench [MESH] [RESOLUTION] [RUNS] [ATTRIBUTES]
//   defaults: build/testdata/bunny00.off 1024 3 material,normal
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <utility>

#include "topovox/io/mesh_io.h"
#include "topovox/voxelize.h"

using namespace topovox;

namespace {

// Counts what it is given and keeps nothing (a streaming sink, as the CLI's writers are).
class CountingSink final : public VoxelSink {
 public:
  explicit CountingSink(bool with_digest = false) : with_digest_(with_digest) {}
  void consume(TileBricks&& tile) override {
    for (const Brick& b : tile.bricks) voxels += uint64_t(b.count());
    attribute_bytes += tile.attributes.bytes();
    if (with_digest_ && !tile.bricks.empty()) digest += tile_digest(tile);
  }
  bool keeps_bricks() const override { return false; }
  uint64_t voxels = 0, attribute_bytes = 0;
  uint64_t digest = 0;  // a sum over tiles: the same whatever order they arrive in

 private:
  bool with_digest_;
  // FNV-1a over the tile's first brick and every attribute array.
  static uint64_t tile_digest(const TileBricks& tile) {
    uint64_t h = 1469598103934665603ull;
    auto mix = [&h](const void* data, size_t bytes) {
      const auto* p = static_cast<const unsigned char*>(data);
      for (size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * 1099511628211ull;
    };
    const Brick& b = tile.bricks.front();
    const int32_t coord[3] = {b.coord.x, b.coord.y, b.coord.z};
    mix(coord, sizeof coord);
    const TileAttributes& a = tile.attributes;
    mix(a.color.data(), a.color.size() * sizeof(a.color[0]));
    mix(a.material.data(), a.material.size() * sizeof(a.material[0]));
    mix(a.normal.data(), a.normal.size() * sizeof(a.normal[0]));
    mix(a.geometry.data(), a.geometry.size() * sizeof(a.geometry[0]));
    mix(a.primitive.data(), a.primitive.size() * sizeof(a.primitive[0]));
    return h;
  }
};

double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

struct Run {
  double seconds = 1e30;  // best engine (whole call) time
  double setup = 1e30;    // best set-up part of it (binning, and the attribute pass's own)
  double cpu = 1e30;      // best CPU time of the call (on a shared machine: less waiting in it)
  uint64_t voxels = 0, attribute_bytes = 0;
};

void run_once(const Scene& scene, const Grid& grid, const VoxelizeOptions& o, Run& best) {
  CountingSink sink;
  const double c0 = cpu_seconds();
  const VoxelizeStats stats = voxelize(scene, grid, o, sink);
  best.cpu = std::min(best.cpu, cpu_seconds() - c0);
  best.seconds = std::min(best.seconds, stats.seconds);
  best.setup = std::min(best.setup, stats.setup_seconds);
  best.voxels = sink.voxels;
  best.attribute_bytes = sink.attribute_bytes;
}

// The attributes' digest, from a run of its own (hashing would cost time in the timed runs).
uint64_t digest_of(const Scene& scene, const Grid& grid, const VoxelizeOptions& o) {
  CountingSink sink(true);
  voxelize(scene, grid, o, sink);
  return sink.digest;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string path = argc > 1 ? argv[1] : "build/testdata/bunny00.off";
  const int64_t resolution = argc > 2 ? std::atoll(argv[2]) : 1024;
  const int runs = argc > 3 ? std::atoi(argv[3]) : 3;
  const std::string names = argc > 4 ? argv[4] : "material,normal";
  std::string error;
  const auto set = parse_attributes(names, &error);
  if (!set || resolution <= 0 || runs <= 0) {
    std::fprintf(stderr, "usage: %s [MESH] [RESOLUTION] [RUNS] [ATTRIBUTES] %s\n", argv[0],
                 error.c_str());
    return 2;
  }
  // With its materials, UVs and textures (decoded once, before the timed runs), as the CLI reads
  // it with --attributes: a textured model measures the colour path.
  io::MeshImport imported = io::import_mesh(path);
  Scene scene;
  scene.meshes.push_back(std::move(imported.mesh));
  scene.materials = std::move(imported.materials);
  const Mesh& mesh = scene.meshes[0];
  GridSpec spec;
  spec.resolution = resolution;
  const Grid grid = make_grid(spec, referenced_bounds(mesh));
  VoxelizeOptions plain;
  plain.threads = 2;
  VoxelizeOptions attributed = plain;
  attributed.attributes = *set;
  Run one_bit, with;
  for (int r = 0; r < runs; ++r) {  // interleaved: both see the same machine load
    run_once(scene, grid, plain, one_bit);
    run_once(scene, grid, attributed, with);
  }
  std::printf("%s at %lld, 2 threads, crosshair, best of %d\n", path.c_str(),
              static_cast<long long>(resolution), runs);
  std::printf("  one-bit: %.3f s engine (%.3f s cpu, %.4f s set-up), %llu voxels\n",
              one_bit.seconds, one_bit.cpu, one_bit.setup,
              static_cast<unsigned long long>(one_bit.voxels));
  std::printf(
      "  --attributes %s: %.3f s engine (%.3f s cpu, %.4f s set-up), %.1f attribute bytes per set "
      "voxel\n",
      attributes_name(*set).c_str(), with.seconds, with.cpu, with.setup,
      double(with.attribute_bytes) / double(std::max<uint64_t>(1, with.voxels)));
  std::printf("  attribute digest: %016llx\n",
              static_cast<unsigned long long>(digest_of(scene, grid, attributed)));
  // The floors: 1.5x for material,normal; 2.5x for colour on a textured model.
  std::printf("  ratio: %.2fx engine time, %.2fx cpu time (floor %s)\n",
              with.seconds / one_bit.seconds, with.cpu / one_bit.cpu,
              set->color ? "2.5x for color on a textured model" : "1.5x for material,normal");
  return with.voxels == one_bit.voxels ? 0 : 1;
}
