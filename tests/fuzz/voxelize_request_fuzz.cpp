// Fuzz target of the Voxelize call's path in the server: VoxelizeRequest bytes through the
// bounded parse and the wire gates (scene_from_proto, job_from_proto) with small limits, then
// voxelize() into a sink that checks the stream's contract (tiles in order, bricks sorted,
// non-empty, inside the grid and the region, totals as the stats say).
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include <google/protobuf/io/zero_copy_stream_impl_lite.h>

#include "fuzz_support.h"
#include "topovox/wire/job.h"
#include "topovox/wire/parse.h"
#include "topovox/wire/scene.h"

namespace {

using topovox::fuzz::finding;

// Small enough that a run on a valid input takes milliseconds, big enough for several tiles
// (tile sizes down to 8) and every kind of geometry.
constexpr uint64_t kMaxPrimitives = 4096;
topovox::wire::RequestLimits small_limits() {
  topovox::wire::RequestLimits limits;
  limits.max_grid_dim = 64;
  limits.max_bricks = 4096;
  limits.memory_budget = uint64_t{64} << 20;
  limits.engine_threads = 1;
  return limits;
}

std::string brick_name(const topovox::BrickCoord& c) {
  return "brick (" + std::to_string(c.x) + ", " + std::to_string(c.y) + ", " + std::to_string(c.z) +
         ")";
}

class CheckingSink final : public topovox::VoxelSink {
 public:
  explicit CheckingSink(const topovox::VoxelRegion& region) : region_(region) {}

  void consume(topovox::TileBricks&& tile) override {
    if (last_tile_ && !tile_follows(*last_tile_, tile.tile)) finding("tiles out of order");
    last_tile_ = tile.tile;
    for (size_t b = 0; b < tile.bricks.size(); ++b) {
      const topovox::Brick& brick = tile.bricks[b];
      if (b > 0 && !(tile.bricks[b - 1].coord < brick.coord))
        finding(brick_name(brick.coord) + " out of order in its tile");
      if (brick.empty()) finding(brick_name(brick.coord) + " is empty");
      check_inside_region(brick);
      voxels_ += uint64_t(brick.count());
      ++bricks_;
    }
  }
  bool keeps_bricks() const override { return false; }

  void check_totals(const topovox::VoxelizeStats& stats) const {
    if (stats.voxels != voxels_ || stats.bricks != bricks_)
      finding("stats say " + std::to_string(stats.voxels) + " voxels in " +
              std::to_string(stats.bricks) + " bricks, the sink got " + std::to_string(voxels_) +
              " in " + std::to_string(bricks_));
  }

 private:
  // Tiles by z, then y, then x, each once.
  static bool tile_follows(const std::array<int32_t, 3>& a, const std::array<int32_t, 3>& b) {
    if (a[2] != b[2]) return a[2] < b[2];
    if (a[1] != b[1]) return a[1] < b[1];
    return a[0] < b[0];
  }

  void check_inside_region(const topovox::Brick& brick) const {
    const int64_t base[3] = {int64_t{brick.coord.x} * 8, int64_t{brick.coord.y} * 8,
                             int64_t{brick.coord.z} * 8};
    for (int lz = 0; lz < 8; ++lz)
      for (int ly = 0; ly < 8; ++ly)
        for (int lx = 0; lx < 8; ++lx) {
          if (!brick.test(lx, ly, lz)) continue;
          const int64_t v[3] = {base[0] + lx, base[1] + ly, base[2] + lz};
          for (int a = 0; a < 3; ++a)
            if (v[a] < region_.lo[size_t(a)] || v[a] >= region_.hi[size_t(a)])
              finding(brick_name(brick.coord) + " holds voxel (" + std::to_string(v[0]) + ", " +
                      std::to_string(v[1]) + ", " + std::to_string(v[2]) +
                      ") outside the grid or region");
        }
  }

  topovox::VoxelRegion region_;
  std::optional<std::array<int32_t, 3>> last_tile_;
  uint64_t voxels_ = 0, bricks_ = 0;
};

// As the server's Voxelize job: the bytes parsed within the budget (their bound first), the
// request id peeked as for a refused call's log line, the scene through the gate with its
// memory limits and the token, the job through its gate, then the engine.
void voxelize_request(std::string_view bytes) {
  google::protobuf::io::ArrayInputStream peek(bytes.data(), int(bytes.size()));
  (void)topovox::wire::peek_string_field(peek, bytes.size(),
                                         topovox::v1::VoxelizeRequest::kRequestIdFieldNumber);
  const topovox::wire::RequestLimits limits = small_limits();
  topovox::v1::VoxelizeRequest request;
  uint64_t request_bytes = 0;
  topovox::throw_if_error(topovox::wire::parse_within_budget(
      bytes, limits.memory_budget, "--memory-budget-mib", &request, &request_bytes));
  if (!request.has_scene()) return;  // by id: the scene cache's business, not the gates'
  topovox::CancelToken token;
  topovox::fuzz::set_deadline_in(token, topovox::fuzz::kDeadlineSeconds);
  topovox::wire::SceneLimits scene_limits;
  scene_limits.max_primitives = kMaxPrimitives;
  scene_limits.memory_budget = limits.memory_budget;
  scene_limits.held_bytes = request_bytes;
  scene_limits.cancel = &token;
  topovox::wire::SceneData scene;
  topovox::throw_if_error(topovox::wire::scene_from_proto(request.scene(), scene_limits, &scene));
  topovox::wire::JobSpec job;
  topovox::throw_if_error(
      topovox::wire::job_from_proto(request, topovox::scene_bounds(scene.scene), limits, &job));
  job.options.cancel = &token;
  CheckingSink sink(job.region);
  sink.check_totals(topovox::voxelize(scene.scene, job.grid, job.options, sink));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  topovox::fuzz::run_expecting_errors_only([&] {
    voxelize_request({reinterpret_cast<const char*>(data), size});
  });
  return 0;
}
