// Service benchmark against a running topovox-server: a big job remote end to end (scene already
// uploaded) against the in-process engine in the same run, time to first chunk, and the rate
// and tail latency of small requests by id. Prints one "key value" line per figure.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "topovox/client/rpc.h"
#include "topovox/io/mesh_io.h"
#include "topovox/v1/voxelizer.grpc.pb.h"
#include "topovox/voxelize.h"
#include "topovox/wire/scene.h"
#include "topovox/wire/voxelize_stream.h"

namespace {

using namespace topovox;
using Clock = std::chrono::steady_clock;

double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

std::unique_ptr<v1::Voxelizer::Stub> stub_for(const std::string& server) {
  client::ChannelOptions options;
  options.own_connection = true;  // one connection per client
  return v1::Voxelizer::NewStub(client::open_channel(server, options));
}

std::string upload(v1::Voxelizer::Stub& stub, const Mesh& mesh) {
  std::string id;
  const grpc::Status s =
      client::upload_scene(stub, wire::scene_to_proto({mesh}).SerializeAsString(), 0, &id);
  if (!s.ok()) throw Error(StatusCode::kInternal, "upload: " + s.error_message());
  return id;
}

struct Timed {
  double total = 0;        // request sent -> result decoded
  double first_chunk = 0;  // request sent -> first chunk received
  uint64_t voxels = 0;
};

Timed voxelize_by_id(v1::Voxelizer::Stub& stub, const std::string& id, int64_t resolution,
                     const std::string& target) {
  v1::VoxelizeRequest req;
  req.set_scene_id(id);
  req.mutable_grid()->set_resolution(resolution);
  req.set_target(target);
  Timed t;
  const auto t0 = Clock::now();
  grpc::ClientContext ctx;
  wire::VoxelizeStreamReader stream;
  const grpc::Status s =
      client::read_voxelize(stub, ctx, req, stream, [&](const v1::VoxelizeResponse& m) {
        if (m.has_chunk() && t.first_chunk == 0) t.first_chunk = since(t0);
      });
  if (!s.ok()) throw Error(StatusCode::kInternal, "voxelize: " + s.error_message());
  if (Status bad = stream.finish(); !bad.ok())
    throw Error(StatusCode::kInternal,
                "voxelize: the server's stream is malformed: " + bad.message());
  t.total = since(t0);
  t.voxels = stream.voxels().voxel_count();
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  std::string server, big_mesh, small_mesh;
  int64_t big_res = 1024, small_res = 128;
  int reps = 5, clients = 2, threads = 2;
  double seconds = 5;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--server") server = v;
    if (a == "--big") big_mesh = v;
    if (a == "--small") small_mesh = v;
    if (a == "--big-resolution") big_res = std::stoll(v);
    if (a == "--small-resolution") small_res = std::stoll(v);
    if (a == "--reps") reps = std::stoi(v);
    if (a == "--clients") clients = std::stoi(v);
    if (a == "--seconds") seconds = std::stod(v);
    if (a == "--threads") threads = std::stoi(v);
  }
  if (server.empty() || big_mesh.empty() || small_mesh.empty()) {
    std::fprintf(stderr,
                 "usage: topovox_service_bench --server HOST:PORT --big MESH --small MESH "
                 "[--big-resolution 1024] [--small-resolution 128] [--reps 5] [--clients 2] "
                 "[--seconds 5] [--threads 2]\n");
    return 2;
  }
  try {
    const Mesh big = io::load_mesh(big_mesh), small = io::load_mesh(small_mesh);
    auto stub = stub_for(server);
    const std::string big_id = upload(*stub, big), small_id = upload(*stub, small);

    // Big job: in-process engine and remote end to end, alternating, best of `reps` each.
    GridSpec spec;
    spec.resolution = big_res;
    const Grid grid = make_grid(spec, referenced_bounds(big));
    VoxelizeOptions o;
    o.threads = threads;
    double local_best = 1e9, remote_best = 1e9, first_best = 1e9;
    std::vector<double> firsts;
    uint64_t local_voxels = 0, remote_voxels = 0;
    voxelize_by_id(*stub, big_id, big_res, "crosshair");  // warm-up
    // A pause before each measured run: oneTBB's idle workers (here, or in the server after its
    // job) spin for a while before they sleep, and would steal the cores of the next run.
    const auto settle = [] { std::this_thread::sleep_for(std::chrono::milliseconds(100)); };
    for (int r = 0; r < reps; ++r) {
      settle();
      const auto t0 = Clock::now();
      const VoxelSet set = voxelize({big}, grid, o);
      local_best = std::min(local_best, since(t0));
      local_voxels = set.voxel_count();
      settle();
      const Timed t = voxelize_by_id(*stub, big_id, big_res, "crosshair");
      remote_best = std::min(remote_best, t.total);
      first_best = std::min(first_best, t.first_chunk);
      firsts.push_back(t.first_chunk);
      remote_voxels = t.voxels;
    }
    std::sort(firsts.begin(), firsts.end());
    std::printf("big_triangles %zu\n", big.triangle_count());
    std::printf("big_resolution %lld\n", static_cast<long long>(big_res));
    std::printf("big_voxels_local %llu\n", static_cast<unsigned long long>(local_voxels));
    std::printf("big_voxels_remote %llu\n", static_cast<unsigned long long>(remote_voxels));
    std::printf("big_inprocess_ms %.1f\n", 1e3 * local_best);
    std::printf("big_remote_ms %.1f\n", 1e3 * remote_best);
    std::printf("big_ratio %.2f\n", remote_best / local_best);
    std::printf("first_chunk_ms_best %.1f\n", 1e3 * first_best);
    std::printf("first_chunk_ms_median %.1f\n", 1e3 * firsts[firsts.size() / 2]);
    std::printf("first_chunk_ms_worst %.1f\n", 1e3 * firsts.back());

    // Small requests by id from `clients` concurrent clients for `seconds`.
    voxelize_by_id(*stub, small_id, small_res, "crosshair");  // warm-up
    std::vector<std::vector<double>> latencies(static_cast<size_t>(clients));
    std::atomic<bool> stop{false};
    std::vector<std::thread> pool;
    const auto t0 = Clock::now();
    for (int c = 0; c < clients; ++c)
      pool.emplace_back([&, c] {
        auto s = stub_for(server);
        while (!stop.load())
          latencies[size_t(c)].push_back(
              voxelize_by_id(*s, small_id, small_res, "crosshair").total);
      });
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
    stop = true;
    for (std::thread& t : pool) t.join();
    const double elapsed = since(t0);
    std::vector<double> all;
    for (const auto& l : latencies) all.insert(all.end(), l.begin(), l.end());
    std::sort(all.begin(), all.end());
    std::printf("small_triangles %zu\n", small.triangle_count());
    std::printf("small_resolution %lld\n", static_cast<long long>(small_res));
    std::printf("small_clients %d\n", clients);
    std::printf("small_requests %zu\n", all.size());
    std::printf("small_requests_per_s %.0f\n", double(all.size()) / elapsed);
    std::printf("small_p50_ms %.2f\n", 1e3 * all[all.size() / 2]);
    std::printf("small_p99_ms %.2f\n", 1e3 * all[std::min(all.size() - 1, all.size() * 99 / 100)]);
    std::printf("small_max_ms %.2f\n", 1e3 * all.back());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "topovox_service_bench: %s\n", e.what());
    return 1;
  }
}
