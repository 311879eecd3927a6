// Region sharding over several topovox-servers (see shard.h).
#include "shard.h"

#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <thread>

#include "stats_json.h"
#include "topovox/client/rpc.h"
#include "topovox/io/voxel_io.h"
#include "topovox/v1/voxelizer.grpc.pb.h"
#include "topovox/wire/grpc_status.h"
#include "topovox/wire/job.h"
#include "topovox/wire/scene.h"
#include "topovox/wire/voxelize_stream.h"

namespace topovox::shard {

namespace {

using Clock = std::chrono::steady_clock;

// Errors that the same request would get from every server: no point retrying elsewhere. (The
// deadline is the whole run's: once it has passed, no attempt can finish; the replicas of a
// deployment share their token file.)
bool is_final(grpc::StatusCode c) {
  return c == grpc::StatusCode::INVALID_ARGUMENT || c == grpc::StatusCode::UNIMPLEMENTED ||
         c == grpc::StatusCode::DEADLINE_EXCEEDED || c == grpc::StatusCode::UNAUTHENTICATED ||
         c == grpc::StatusCode::PERMISSION_DENIED;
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
  std::string malformed;  // non-empty: the stream broke the protocol
  Grid grid;
  VoxelSet voxels;
  v1::Summary summary;
};

// One region on one server (the scene uploaded there first when it lacks it), given up when the
// server sends nothing for `stall_seconds` (it may have stopped without closing the connection).
Attempt stream_region(v1::Voxelizer::Stub& stub, const v1::VoxelizeRequest& request,
                      const std::string& scene_bytes, const AttributeSet& attributes,
                      double deadline, double stall_seconds) {
  Attempt a;
  wire::VoxelizeStreamReader stream;
  stream.expect_attributes(attributes);
  a.status = client::voxelize(stub, request, scene_bytes, deadline, stream, nullptr, stall_seconds);
  if (!stream.error().ok() || (a.status.ok() && !stream.finish().ok()))
    a.malformed = stream.error().message();
  a.summary = stream.summary();
  a.grid = stream.voxels().grid();
  a.voxels = stream.take_voxels();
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

namespace {

// The replicas as the regions' workers share them: a stub each, and which were seen down.
class Replicas {
 public:
  Replicas(const std::vector<std::string>& servers, const client::TlsCredentials& tls)
      : servers_(servers), tls_(tls) {
    client::ChannelOptions channel;
    channel.tls = tls;
    for (const std::string& s : servers)
      stubs_.push_back(v1::Voxelizer::NewStub(client::open_channel(s, channel)));
    down_.assign(servers.size(), false);
  }
  size_t size() const { return servers_.size(); }
  const std::string& name(size_t i) const { return servers_[i]; }
  v1::Voxelizer::Stub& stub(size_t i) { return *stubs_[i]; }
  const client::TlsCredentials& tls() const { return tls_; }
  // The replica for a region's attempt: round-robin from the region's own, skipping those seen
  // down (unless all are).
  size_t pick(size_t region, size_t attempt) {
    size_t pick = (region + attempt) % servers_.size();
    std::lock_guard lock(mutex_);
    for (size_t step = 0; step < servers_.size() && down_[pick]; ++step)
      pick = (pick + 1) % servers_.size();
    return pick;
  }
  void mark_down(size_t i) {
    std::lock_guard lock(mutex_);
    down_[i] = true;
  }

 private:
  const std::vector<std::string>& servers_;
  const client::TlsCredentials& tls_;
  std::vector<std::unique_ptr<v1::Voxelizer::Stub>> stubs_;
  std::mutex mutex_;
  std::vector<bool> down_;
};

// Seconds left until the run's deadline (`until`; max(): none, given as 0 to the calls), or a
// negative number once it has passed.
double seconds_left(Clock::time_point until) {
  if (until == Clock::time_point::max()) return 0;
  const double left = std::chrono::duration<double>(until - Clock::now()).count();
  return left > 0 ? left : -1;
}

// Runs region `i` until a replica gives its result, a final error, or every attempt failed;
// *failure is then the last error ("" on success). Every attempt shares the run's deadline.
Attempt run_region(const cli::VoxelizeArgs& args, Replicas& replicas, const std::string& bytes,
                   v1::VoxelizeRequest request, size_t i, size_t regions, const Region& r,
                   Clock::time_point until, std::atomic<int>& retries, std::string* failure) {
  request.set_request_id("shard-" + std::to_string(i) + "/" + std::to_string(regions));
  VoxelRegion box;
  box.lo = r.lo;
  box.hi = r.hi;
  *request.mutable_grid()->mutable_region() = wire::region_to_proto(box);
  std::string last;
  const size_t max_attempts = 2 * replicas.size();
  for (size_t attempt = 0; attempt < max_attempts; ++attempt) {
    const size_t pick = replicas.pick(i, attempt);
    if (attempt > 0) {
      ++retries;
      // All replicas busy (RESOURCE_EXHAUSTED) or restarting: back off a little per round.
      if (attempt >= replicas.size())
        std::this_thread::sleep_for(std::chrono::milliseconds(100 * (attempt / replicas.size())));
    }
    const double left = seconds_left(until);
    if (left < 0) {
      *failure = (last.empty() ? "" : last + "; then ") + "--deadline " +
                 std::to_string(args.deadline_seconds) + " s passed";
      Attempt failed;
      failed.status = grpc::Status(grpc::StatusCode::DEADLINE_EXCEEDED, *failure);
      return failed;
    }
    Attempt a = stream_region(replicas.stub(pick), request, bytes, args.options.attributes, left,
                              args.stall_seconds);
    if (a.malformed.empty() && a.status.ok()) {
      failure->clear();
      return a;
    }
    last = "--server " + replicas.name(pick) + ": " +
           (a.malformed.empty() ? client::explain_transport(a.status, replicas.tls())
                                : "the server's stream is malformed: " + a.malformed);
    if (a.malformed.empty() && is_final(a.status.error_code())) {
      *failure = last;
      Attempt failed;
      failed.status = a.status;
      return failed;
    }
    // UNAVAILABLE: down, draining, or stopped answering (keepalive or the stall guard).
    if (a.status.error_code() == grpc::StatusCode::UNAVAILABLE) replicas.mark_down(pick);
    if (!args.quiet)
      std::fprintf(stderr,
                   "topovox: region %zu %s failed on %s after %llu bricks received (%s); "
                   "retrying elsewhere\n",
                   i, region_name(r).c_str(), replicas.name(pick).c_str(),
                   static_cast<unsigned long long>(a.voxels.brick_count()), last.c_str());
  }
  *failure = last.empty() ? "no attempt" : last;
  Attempt failed;
  failed.status = grpc::Status(grpc::StatusCode::UNAVAILABLE, last);
  return failed;
}

// The regions' results as one VoxelSet: the regions hold whole, disjoint tiles, put back in the
// engine's order (tiles by z, y, x). Adds the summaries up into *total.
VoxelSet merge(std::vector<Attempt>& results, v1::Summary* total) {
  VoxelSet merged(results[0].grid);
  std::vector<TileBricks> tiles;
  for (Attempt& a : results) {
    if (!same_grid(a.grid, results[0].grid))
      throw Error(StatusCode::kInternal, "--server: the servers decided different grids");
    for (const TileBricks& t : a.voxels.tiles()) tiles.push_back(t);
    total->set_voxels(total->voxels() + a.summary.voxels());
    total->set_bricks(total->bricks() + a.summary.bricks());
    total->set_chunks(total->chunks() + a.summary.chunks());
    total->set_total_seconds(std::max(total->total_seconds(), a.summary.total_seconds()));
    // Every region sees the whole scene: the same inside rule and boundary.
    total->set_inside_used(a.summary.inside_used());
    total->set_boundary_edges(a.summary.boundary_edges());
    a.voxels = VoxelSet();
  }
  std::sort(tiles.begin(), tiles.end(), [](const TileBricks& x, const TileBricks& y) {
    return std::tie(x.tile[2], x.tile[1], x.tile[0]) < std::tie(y.tile[2], y.tile[1], y.tile[0]);
  });
  for (TileBricks& t : tiles) merged.append(std::move(t));
  return merged;
}

}  // namespace

int run_sharded(const cli::VoxelizeArgs& args, const Scene& scene_in,
                const v1::VoxelizeRequest& base, const client::TlsCredentials& tls) {
  const auto t0 = Clock::now();
  // The grid exactly as the servers decide it: the same gate on the same bounds.
  wire::JobSpec spec;
  if (Status s = wire::job_from_proto(base, topovox::scene_bounds(scene_in), {}, &spec); !s.ok())
    throw Error(s.code(), "--server: " + s.message());
  const int tile = spec.options.tile_size > 0 ? spec.options.tile_size : 128;
  const std::vector<Region> regions = split_grid(spec.grid.dims, tile, args.shards);

  const client::SceneSource source(wire::to_proto(scene_in, args.options.attributes.color),
                                   args.upload);
  v1::VoxelizeRequest templ = base;
  source.attach(&templ);
  Replicas replicas(args.servers, tls);
  std::vector<Attempt> results(regions.size());
  std::vector<std::string> failures(regions.size());
  std::atomic<int> retries{0};
  const Clock::time_point until =
      args.deadline_seconds > 0 ? t0 + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(args.deadline_seconds))
                                : Clock::time_point::max();
  std::vector<std::thread> threads;
  for (size_t i = 0; i < regions.size(); ++i)
    threads.emplace_back([&, i] {
      results[i] = run_region(args, replicas, source.bytes, templ, i, regions.size(), regions[i],
                              until, retries, &failures[i]);
    });
  for (std::thread& t : threads) t.join();
  for (size_t i = 0; i < regions.size(); ++i)
    if (!failures[i].empty())
      throw Error(wire::from_grpc(results[i].status.error_code()),
                  "region " + std::to_string(i) + " " + region_name(regions[i]) +
                      " failed on every server: " + failures[i]);

  v1::Summary total;
  const VoxelSet merged = merge(results, &total);
  for (const std::string& out : args.outputs) io::write_voxels(out, merged, args.png, args.output);
  const double total_s = std::chrono::duration<double>(Clock::now() - t0).count();
  if (!args.quiet) {
    const Grid& g = merged.grid();
    std::printf(
        "topovox: %llu voxels in %llu bricks, grid %lldx%lldx%lld, target %s, %zu regions on %zu "
        "servers (%d retried): %.3f s on the slowest server; total %.3f s -> %s\n",
        static_cast<unsigned long long>(merged.voxel_count()),
        static_cast<unsigned long long>(merged.brick_count()), static_cast<long long>(g.dims[0]),
        static_cast<long long>(g.dims[1]), static_cast<long long>(g.dims[2]), base.target().c_str(),
        regions.size(), replicas.size(), retries.load(), total.total_seconds(), total_s,
        cli::joined(args.outputs).c_str());
  }
  report_inside(args, total);
  if (!args.stats_json.empty()) {
    cli::StatsJson json = {{"input", args.input},
                           {"servers", replicas.size()},
                           {"regions", regions.size()},
                           {"retries", retries.load()},
                           {"voxels", merged.voxel_count()},
                           {"bricks", merged.brick_count()},
                           {"chunks", total.chunks()},
                           {"server_seconds", total.total_seconds()},
                           {"total_seconds", total_s}};
    cli::add_inside_stats(json, args.options, inside_used(total), total.boundary_edges());
    cli::write_stats_json(args.stats_json, json, args.output);
  }
  return 0;
}

InsideRule inside_used(const v1::Summary& s) {
  const std::optional<InsideRule> rule = wire::inside_from_proto(s.inside_used());
  if (!rule)
    throw Error(StatusCode::kInternal, "the server's stream is malformed: Summary.inside_used = " +
                                           std::to_string(int(s.inside_used())) +
                                           " is not a known inside rule");
  return *rule;
}

void report_inside(const cli::VoxelizeArgs& args, const v1::Summary& s) {
  const std::string choice = cli::inside_choice(args.options, inside_used(s), s.boundary_edges());
  if (!args.quiet && !choice.empty()) std::fprintf(stderr, "topovox: %s\n", choice.c_str());
}

}  // namespace topovox::shard
