// Region sharding over several topovox-servers (see shard.h).
#include "shard.h"

#include "channel.h"

#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <optional>
#include <thread>

#include "topovox/io/voxel_io.h"
#include "topovox/service/wire.h"
#include "topovox/v1/voxelizer.grpc.pb.h"

namespace topovox::shard {

using cli::open_channel;
using cli::set_deadline;

namespace {

using Clock = std::chrono::steady_clock;
constexpr size_t kInlineLimit = size_t{1} << 20;  // bigger scenes go by id, as remote.cpp does

StatusCode to_code(grpc::StatusCode c) {
  switch (c) {
    case grpc::StatusCode::INVALID_ARGUMENT:
      return StatusCode::kInvalidArgument;
    case grpc::StatusCode::NOT_FOUND:
      return StatusCode::kNotFound;
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return StatusCode::kResourceExhausted;
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return StatusCode::kDeadlineExceeded;
    case grpc::StatusCode::CANCELLED:
      return StatusCode::kCancelled;
    default:
      return StatusCode::kInternal;
  }
}

// Errors that the same request would get from every server: no point retrying elsewhere.
bool is_final(grpc::StatusCode c) {
  return c == grpc::StatusCode::INVALID_ARGUMENT || c == grpc::StatusCode::UNIMPLEMENTED ||
         c == grpc::StatusCode::DEADLINE_EXCEEDED;
}

std::string region_name(const Region& r) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "[%lld,%lld)x[%lld,%lld)x[%lld,%lld)",
                static_cast<long long>(r.lo[0]), static_cast<long long>(r.hi[0]),
                static_cast<long long>(r.lo[1]), static_cast<long long>(r.hi[1]),
                static_cast<long long>(r.lo[2]), static_cast<long long>(r.hi[2]));
  return buf;
}

struct Attempt {
  grpc::Status status;
  bool got_header = false;
  std::string malformed;  // non-empty: the stream broke the protocol
  Grid grid;
  VoxelSet voxels;
  v1::Summary summary;
};

Attempt stream_region(v1::Voxelizer::Stub& stub, const v1::VoxelizeRequest& request,
                      double deadline) {
  Attempt a;
  grpc::ClientContext ctx;
  set_deadline(ctx, deadline);
  auto reader = stub.Voxelize(&ctx, request);
  v1::VoxelizeResponse msg;
  std::optional<service::ChunkDecoder> decoder;
  bool summary = false;
  while (a.malformed.empty() && reader->Read(&msg)) {
    if (msg.has_header()) {
      if (Status s = service::grid_from_proto(msg.header().grid(), &a.grid); !s.ok()) {
        a.malformed = s.message();
        break;
      }
      a.voxels = VoxelSet(a.grid);
      decoder.emplace(a.voxels);
      a.got_header = true;
    } else if (msg.has_chunk()) {
      if (!decoder) {
        a.malformed = "a chunk before the header";
        break;
      }
      if (Status s = decoder->add(msg.chunk()); !s.ok()) a.malformed = s.message();
    } else if (msg.has_summary()) {
      a.summary = msg.summary();
      summary = true;
    }
  }
  if (!a.malformed.empty()) ctx.TryCancel();
  a.status = reader->Finish();
  if (a.malformed.empty() && a.status.ok()) {
    if (!summary || !decoder)
      a.malformed = "the stream ended without a summary";
    else if (Status s = decoder->finish(); !s.ok())
      a.malformed = s.message();
    else if (a.summary.bricks() != decoder->bricks())
      a.malformed = "the summary's brick count differs from the bricks sent";
  }
  return a;
}

bool same_grid(const Grid& a, const Grid& b) {
  return a.dims == b.dims && a.voxel_size == b.voxel_size && a.origin[0] == b.origin[0] &&
         a.origin[1] == b.origin[1] && a.origin[2] == b.origin[2];
}

}  // namespace

std::vector<Region> split_grid(const std::array<int64_t, 3>& dims, int tile, int k) {
  std::array<int64_t, 3> tiles{};
  for (int a = 0; a < 3; ++a) tiles[size_t(a)] = (dims[size_t(a)] + tile - 1) / tile;
  size_t axis = 2;
  for (size_t a : {size_t{1}, size_t{0}})
    if (tiles[a] > tiles[axis]) axis = a;
  const int64_t n = std::max<int64_t>(1, std::min<int64_t>(k, tiles[axis]));
  std::vector<Region> out;
  for (int64_t i = 0; i < n; ++i) {
    Region r;
    r.hi = dims;
    const int64_t t0 = i * tiles[axis] / n, t1 = (i + 1) * tiles[axis] / n;
    r.lo[axis] = t0 * tile;
    r.hi[axis] = std::min(dims[axis], t1 * tile);
    out.push_back(r);
  }
  return out;
}

int run_sharded(const cli::VoxelizeArgs& args, const Scene& scene_in,
                const v1::VoxelizeRequest& base) {
  const auto t0 = Clock::now();
  const std::vector<std::string>& servers = args.servers;
  // The grid exactly as the servers decide it: the same gate on the same bounds.
  service::JobSpec spec;
  if (Status s = service::job_from_proto(base, topovox::scene_bounds(scene_in), {}, &spec); !s.ok())
    throw Error(s.code(), "--server: " + s.message());
  const int tile = spec.options.tile_size > 0 ? spec.options.tile_size : 128;
  const std::vector<Region> regions = split_grid(spec.grid.dims, tile, args.shards);

  const v1::Scene scene = service::to_proto(scene_in);
  const std::string bytes = scene.SerializeAsString();
  const bool by_id = args.upload || bytes.size() > kInlineLimit;
  v1::VoxelizeRequest templ = base;
  if (by_id)
    templ.set_scene_id(service::content_hash(bytes));
  else
    *templ.mutable_scene() = scene;

  std::vector<std::unique_ptr<v1::Voxelizer::Stub>> stubs;
  for (const std::string& s : servers) stubs.push_back(v1::Voxelizer::NewStub(open_channel(s)));
  std::mutex mutex;
  std::vector<bool> down(servers.size(), false);
  std::vector<Attempt> results(regions.size());
  std::vector<std::string> failures(regions.size());
  std::atomic<int> retries{0};

  auto work = [&](size_t i) {
    v1::VoxelizeRequest request = templ;
    const Region& r = regions[i];
    v1::VoxelBox* box = request.mutable_grid()->mutable_region();
    box->set_lo_x(r.lo[0]);
    box->set_lo_y(r.lo[1]);
    box->set_lo_z(r.lo[2]);
    box->set_hi_x(r.hi[0]);
    box->set_hi_y(r.hi[1]);
    box->set_hi_z(r.hi[2]);
    request.set_request_id("shard-" + std::to_string(i) + "/" + std::to_string(regions.size()));
    std::string last;
    const size_t max_attempts = 2 * servers.size();
    for (size_t attempt = 0; attempt < max_attempts; ++attempt) {
      // The replica: round-robin from the region's own, skipping those seen down (unless all are).
      size_t pick = (i + attempt) % servers.size();
      {
        std::lock_guard lock(mutex);
        for (size_t step = 0; step < servers.size() && down[pick]; ++step)
          pick = (pick + 1) % servers.size();
      }
      if (attempt > 0) {
        ++retries;
        // All replicas busy (RESOURCE_EXHAUSTED) or restarting: back off a little per round.
        if (attempt >= servers.size())
          std::this_thread::sleep_for(std::chrono::milliseconds(100 * (attempt / servers.size())));
      }
      Attempt a = stream_region(*stubs[pick], request, args.deadline_seconds);
      if (by_id && a.status.error_code() == grpc::StatusCode::NOT_FOUND && !a.got_header) {
        grpc::Status up;
        cli::upload_scene(*stubs[pick], bytes, args.deadline_seconds, &up);
        if (up.ok())
          a = stream_region(*stubs[pick], request, args.deadline_seconds);
        else
          a.status = up;
      }
      if (a.malformed.empty() && a.status.ok()) {
        results[i] = std::move(a);
        return;
      }
      last = "--server " + servers[pick] + ": " +
             (a.malformed.empty() ? a.status.error_message()
                                  : "the server's stream is malformed: " + a.malformed);
      if (a.malformed.empty() && is_final(a.status.error_code())) {
        std::lock_guard lock(mutex);
        failures[i] = last;
        results[i].status = a.status;
        return;
      }
      if (a.status.error_code() == grpc::StatusCode::UNAVAILABLE) {
        std::lock_guard lock(mutex);
        down[pick] = true;
      }
      if (!args.quiet)
        std::fprintf(stderr,
                     "topovox: region %zu %s failed on %s after %llu bricks received (%s); "
                     "retrying elsewhere\n",
                     i, region_name(r).c_str(), servers[pick].c_str(),
                     static_cast<unsigned long long>(a.voxels.brick_count()), last.c_str());
    }
    std::lock_guard lock(mutex);
    failures[i] = last.empty() ? "no attempt" : last;
    results[i].status = grpc::Status(grpc::StatusCode::UNAVAILABLE, last);
  };
  std::vector<std::thread> threads;
  for (size_t i = 0; i < regions.size(); ++i) threads.emplace_back(work, i);
  for (std::thread& t : threads) t.join();
  for (size_t i = 0; i < regions.size(); ++i)
    if (!failures[i].empty())
      throw Error(to_code(results[i].status.error_code()),
                  "region " + std::to_string(i) + " " + region_name(regions[i]) +
                      " failed on every server: " + failures[i]);

  // Merge: the regions hold whole, disjoint tiles; the engine's order is tiles by z, y, x.
  VoxelSet merged(results[0].grid);
  std::vector<TileBricks> tiles;
  v1::Summary total;
  for (Attempt& a : results) {
    if (!same_grid(a.grid, results[0].grid))
      throw Error(StatusCode::kInternal, "--server: the servers decided different grids");
    for (const TileBricks& t : a.voxels.tiles()) tiles.push_back(t);
    total.set_voxels(total.voxels() + a.summary.voxels());
    total.set_bricks(total.bricks() + a.summary.bricks());
    total.set_chunks(total.chunks() + a.summary.chunks());
    total.set_total_seconds(std::max(total.total_seconds(), a.summary.total_seconds()));
    a.voxels = VoxelSet();
  }
  std::sort(tiles.begin(), tiles.end(), [](const TileBricks& x, const TileBricks& y) {
    return std::tie(x.tile[2], x.tile[1], x.tile[0]) < std::tie(y.tile[2], y.tile[1], y.tile[0]);
  });
  for (TileBricks& t : tiles) merged.append(std::move(t));
  for (const std::string& out : args.outputs) io::write_voxels(out, merged);
  const double total_s = std::chrono::duration<double>(Clock::now() - t0).count();
  if (!args.quiet) {
    const Grid& g = merged.grid();
    std::string outs;
    for (const std::string& out : args.outputs) outs += (outs.empty() ? "" : ", ") + out;
    std::printf(
        "topovox: %llu voxels in %llu bricks, grid %lldx%lldx%lld, target %s, %zu regions on %zu "
        "servers (%d retried): %.3f s on the slowest server; total %.3f s -> %s\n",
        static_cast<unsigned long long>(merged.voxel_count()),
        static_cast<unsigned long long>(merged.brick_count()), static_cast<long long>(g.dims[0]),
        static_cast<long long>(g.dims[1]), static_cast<long long>(g.dims[2]), base.target().c_str(),
        regions.size(), servers.size(), retries.load(), total.total_seconds(), total_s,
        outs.c_str());
  }
  if (!args.stats_json.empty()) {
    std::FILE* f = std::fopen(args.stats_json.c_str(), "w");
    const bool ok =
        f &&
        std::fprintf(f,
                     "{\"input\": \"%s\", \"servers\": %zu, \"regions\": %zu, \"retries\": %d, "
                     "\"voxels\": %llu, \"bricks\": %llu, \"chunks\": %llu, "
                     "\"server_seconds\": %.6f, \"total_seconds\": %.6f}\n",
                     args.input.c_str(), servers.size(), regions.size(), retries.load(),
                     static_cast<unsigned long long>(merged.voxel_count()),
                     static_cast<unsigned long long>(merged.brick_count()),
                     static_cast<unsigned long long>(total.chunks()), total.total_seconds(),
                     total_s) > 0;
    if (f) std::fclose(f);
    if (!ok)
      throw Error(StatusCode::kInternal, "--stats-json " + args.stats_json + ": cannot write");
  }
  return 0;
}

}  // namespace topovox::shard
