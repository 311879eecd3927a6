// `topovox voxelize --server` and `topovox health`: gRPC calls to topovox-server, chunks decoded
// into the local VoxelSet, the same writers as a local run.
#include "remote.h"

#include "channel.h"
#include "progress.h"

#include "shard.h"

#include <grpcpp/grpcpp.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>

#include "grpc/health/v1/health.grpc.pb.h"
#include "topovox/io/mesh_io.h"
#include "topovox/io/scene_io.h"
#include "topovox/io/voxel_io.h"
#include "topovox/service/wire.h"
#include "topovox/v1/voxelizer.grpc.pb.h"

namespace topovox::remote {

using cli::open_channel;
using cli::ProgressBar;
using cli::set_deadline;

namespace {

using Clock = std::chrono::steady_clock;
constexpr size_t kUploadThreshold = size_t{1} << 20;  // bigger scenes go by id

double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// The one translation of gRPC status codes into the CLI's errors.
Error remote_error(const std::string& server, const grpc::Status& s) {
  StatusCode code = StatusCode::kInternal;
  std::string what;
  switch (s.error_code()) {
    case grpc::StatusCode::INVALID_ARGUMENT:
      code = StatusCode::kInvalidArgument;
      what = "the server rejected the request";
      break;
    case grpc::StatusCode::NOT_FOUND:
      code = StatusCode::kNotFound;
      what = "not found on the server";
      break;
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      code = StatusCode::kResourceExhausted;
      what = "over a server limit";
      break;
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      code = StatusCode::kDeadlineExceeded;
      what = "the deadline passed";
      break;
    case grpc::StatusCode::CANCELLED:
      code = StatusCode::kCancelled;
      what = "the call was cancelled";
      break;
    case grpc::StatusCode::UNAVAILABLE:
      what = "the server is unavailable (not running, unreachable or draining)";
      break;
    case grpc::StatusCode::UNIMPLEMENTED:
      what = "the server does not implement this call";
      break;
    default:
      what = "the server failed";
      break;
  }
  return Error(code, "--server " + server + ": " + what + ": " + s.error_message());
}

// Uploads `bytes` (a serialized Scene) in pieces; returns the server's scene id.
std::string upload(v1::Voxelizer::Stub& stub, const std::string& server, const std::string& bytes,
                   double deadline) {
  grpc::Status s;
  const std::string id = cli::upload_scene(stub, bytes, deadline, &s);
  if (!s.ok()) throw remote_error(server, s);
  return id;
}

struct StreamResult {
  grpc::Status status;
  bool got_header = false;
  v1::Summary summary;
};

StreamResult voxelize_stream(v1::Voxelizer::Stub& stub, const v1::VoxelizeRequest& request,
                             double deadline, VoxelSet& out, ProgressBar& bar) {
  StreamResult r;
  grpc::ClientContext ctx;
  set_deadline(ctx, deadline);
  auto reader = stub.Voxelize(&ctx, request);
  v1::VoxelizeResponse msg;
  std::optional<service::ChunkDecoder> decoder;
  Status bad;
  bool summary = false;
  while (reader->Read(&msg)) {
    if (msg.has_header()) {
      Grid grid;
      bad = service::grid_from_proto(msg.header().grid(), &grid);
      if (!bad.ok()) break;
      out = VoxelSet(grid);
      decoder.emplace(out);
      r.got_header = true;
    } else if (msg.has_chunk()) {
      if (!decoder) {
        bad = {StatusCode::kInternal, "the server sent a chunk before the header"};
        break;
      }
      bad = decoder->add(msg.chunk());
      if (!bad.ok()) break;
    } else if (msg.has_progress()) {
      bar.update(msg.progress().fraction());
    } else if (msg.has_summary()) {
      r.summary = msg.summary();
      summary = true;
    }
  }
  if (!bad.ok()) {
    ctx.TryCancel();
    reader->Finish();
    throw Error(StatusCode::kInternal, "the server's stream is malformed: " + bad.message());
  }
  r.status = reader->Finish();
  if (r.status.ok()) {
    if (!summary || !decoder)
      throw Error(StatusCode::kInternal, "the server's stream ended without a summary");
    if (Status s = decoder->finish(); !s.ok())
      throw Error(StatusCode::kInternal, "the server's stream is malformed: " + s.message());
    if (r.summary.bricks() != decoder->bricks())
      throw Error(StatusCode::kInternal,
                  "the server's summary counts " + std::to_string(r.summary.bricks()) +
                      " bricks but sent " + std::to_string(decoder->bricks()));
  }
  return r;
}

}  // namespace

int run_voxelize(const cli::VoxelizeArgs& args) {
  const auto t0 = Clock::now();
  for (const std::string& o : args.outputs)
    if (!io::is_voxel_output(o))
      throw Error(StatusCode::kInvalidArgument,
                  "-o " + o + ": unknown output format (use .binvox .vdb .vox .ply .ijk .png)");
  // The same loading as the local run (main.cpp): a .json scene with every kind, else one mesh.
  Scene local;
  if (args.input.size() > 5 && args.input.ends_with(".json"))
    local = io::load_scene(args.input);
  else
    local.meshes.push_back(io::load_mesh(args.input));

  v1::VoxelizeRequest request;
  v1::GridRequest* g = request.mutable_grid();
  if (args.grid.resolution) g->set_resolution(*args.grid.resolution);
  if (args.grid.voxel_size) g->set_voxel_size(*args.grid.voxel_size);
  if (args.grid.origin) {
    g->mutable_origin()->set_x(args.grid.origin->x);
    g->mutable_origin()->set_y(args.grid.origin->y);
    g->mutable_origin()->set_z(args.grid.origin->z);
  }
  if (args.grid.dims)
    for (int64_t d : *args.grid.dims) g->add_dims(d);
  g->set_padding(args.grid.padding);
  const VoxelizeOptions& o = args.options;
  request.set_target(std::string(target_info(o.target).name));
  v1::VoxelizeOptions* po = request.mutable_options();
  po->set_engine(o.engine == EngineKind::kEmbree       ? v1::ENGINE_EMBREE
                 : o.engine == EngineKind::kProjection ? v1::ENGINE_PROJECTION
                                                       : v1::ENGINE_AUTO);
  po->set_rays(o.rays == RayMode::kShort ? v1::RAYS_SHORT : v1::RAYS_LONG);
  po->set_fill(o.fill);
  po->set_solid_vote(o.solid_vote);
  po->set_seed(o.foam_seed);
  po->set_tile_size(o.tile_size);
  if (args.memory_budget_set) po->set_memory_budget_mib(args.memory_budget_mib);
  if (args.servers.size() > 1 || args.shards > 1) return shard::run_sharded(args, local, request);

  auto channel = open_channel(args.server);
  auto stub = v1::Voxelizer::NewStub(channel);
  const v1::Scene scene = service::to_proto(local);
  ProgressBar bar(!args.quiet);
  VoxelSet voxels;
  StreamResult result;
  std::string how = "inline";
  if (!args.upload && scene.ByteSizeLong() <= kUploadThreshold) {
    *request.mutable_scene() = scene;
    result = voxelize_stream(*stub, request, args.deadline_seconds, voxels, bar);
  } else {
    // By id: the server may have the scene already (same content, same hash); upload if not.
    const std::string bytes = scene.SerializeAsString();
    request.set_scene_id(service::content_hash(bytes));
    how = "cached";
    result = voxelize_stream(*stub, request, args.deadline_seconds, voxels, bar);
    if (result.status.error_code() == grpc::StatusCode::NOT_FOUND && !result.got_header) {
      request.set_scene_id(upload(*stub, args.server, bytes, args.deadline_seconds));
      how = "uploaded";
      result = voxelize_stream(*stub, request, args.deadline_seconds, voxels, bar);
    }
  }
  bar.finish();
  if (!result.status.ok()) throw remote_error(args.server, result.status);

  for (const std::string& out : args.outputs) io::write_voxels(out, voxels);
  const double total_s = since(t0);
  if (!args.quiet) {
    std::string outs;
    for (const std::string& out : args.outputs) outs += (outs.empty() ? "" : ", ") + out;
    const Grid& grid = voxels.grid();
    const v1::Summary& s = result.summary;
    std::printf(
        "topovox: %llu voxels in %llu bricks, grid %lldx%lldx%lld, target %s, engine %s on %s "
        "(scene %s): %.3f s on the server; total %.3f s -> %s\n",
        static_cast<unsigned long long>(s.voxels()), static_cast<unsigned long long>(s.bricks()),
        static_cast<long long>(grid.dims[0]), static_cast<long long>(grid.dims[1]),
        static_cast<long long>(grid.dims[2]), request.target().c_str(), s.engine_used().c_str(),
        args.server.c_str(), how.c_str(), s.total_seconds(), total_s, outs.c_str());
  }
  if (!args.stats_json.empty()) {
    const v1::Summary& s = result.summary;
    const Grid& grid = voxels.grid();
    char buf[1024];
    std::snprintf(
        buf, sizeof buf,
        "{\"input\": \"%s\", \"server\": \"%s\", \"scene\": \"%s\", \"target\": \"%s\", "
        "\"engine\": \"%s\", \"dims\": [%lld, %lld, %lld], \"voxel_size\": %.17g, "
        "\"voxels\": %llu, \"bricks\": %llu, \"tiles\": %llu, \"chunks\": %llu, "
        "\"queue_seconds\": %.6f, \"setup_seconds\": %.6f, \"engine_seconds\": %.6f, "
        "\"server_seconds\": %.6f, \"total_seconds\": %.6f}\n",
        args.input.c_str(), args.server.c_str(), how.c_str(), request.target().c_str(),
        s.engine_used().c_str(), static_cast<long long>(grid.dims[0]),
        static_cast<long long>(grid.dims[1]), static_cast<long long>(grid.dims[2]), grid.voxel_size,
        static_cast<unsigned long long>(s.voxels()), static_cast<unsigned long long>(s.bricks()),
        static_cast<unsigned long long>(s.tiles()), static_cast<unsigned long long>(s.chunks()),
        s.queue_seconds(), s.setup_seconds(), s.engine_seconds(), s.total_seconds(), since(t0));
    std::FILE* f = std::fopen(args.stats_json.c_str(), "w");
    const bool ok = f && std::fputs(buf, f) >= 0;
    if (f) std::fclose(f);
    if (!ok)
      throw Error(StatusCode::kInternal, "--stats-json " + args.stats_json + ": cannot write");
  }
  return 0;
}

raster2d::RasterResult rasterize(const std::string& server, const raster2d::RasterInput& input,
                                 const raster2d::RasterOptions& options, double deadline_seconds) {
  v1::RasterizeRequest request = service::raster_to_proto(input);
  request.set_target(std::string(raster2d::target2d_info(options.target).name));
  request.mutable_options()->set_seed(options.foam_seed);
  request.mutable_options()->set_path_index(options.path_index);
  auto stub = v1::Voxelizer::NewStub(open_channel(server));
  grpc::ClientContext ctx;
  set_deadline(ctx, deadline_seconds);
  auto reader = stub->Rasterize(&ctx, request);
  raster2d::RasterResult result;
  result.width = input.width;
  result.height = input.height;
  v1::RasterizeResponse msg;
  bool header = false, summary = false;
  std::string bad;  // the first inconsistency of the stream
  while (reader->Read(&msg)) {
    if (msg.has_header()) {
      header = true;
      if (msg.header().width() != input.width || msg.header().height() != input.height)
        bad = "the header's size differs from the request's";
    } else if (msg.has_chunk()) {
      const v1::PixelChunk& c = msg.chunk();
      const size_t n = size_t(c.xy_size()) / 2;
      if (!header || c.xy_size() % 2 != 0 ||
          (options.path_index && size_t(c.path_index_size()) != n)) {
        if (bad.empty()) bad = "a malformed chunk";
        continue;
      }
      for (size_t i = 0; i < n; ++i) {
        const raster2d::Pixel px{c.xy(int(2 * i)), c.xy(int(2 * i + 1))};
        if (px.x < 0 || px.y < 0 || px.x >= input.width || px.y >= input.height) {
          if (bad.empty()) bad = "a pixel outside the image";
          continue;
        }
        result.pixels.push_back(px);
      }
      result.path_of_pixel.insert(result.path_of_pixel.end(), c.path_index().begin(),
                                  c.path_index().end());
    } else if (msg.has_summary()) {
      summary = true;
      result.stats.segments = msg.summary().segments();
      result.stats.crossings = msg.summary().crossings();
      result.stats.seconds = msg.summary().engine_seconds();
      if (msg.summary().pixels() != result.pixels.size())
        bad = "the summary's pixel count differs from the pixels sent";
    }
  }
  const grpc::Status s = reader->Finish();
  if (!s.ok()) throw remote_error(server, s);
  if (!summary && bad.empty()) bad = "the stream ended without a summary";
  for (uint32_t p : result.path_of_pixel)
    if (p >= input.paths.size() && bad.empty()) bad = "a path index out of range";
  if (!bad.empty())
    throw Error(StatusCode::kInternal, "--server " + server + ": the server sent " + bad);
  return result;
}

int run_health(const std::vector<std::string>& argv) {
  std::string server, service_name;
  double timeout = 5;
  for (size_t i = 0; i < argv.size(); ++i) {
    const std::string& a = argv[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= argv.size()) throw Error(StatusCode::kInvalidArgument, a + ": needs a value");
      return argv[++i];
    };
    if (a == "--server")
      server = value();
    else if (a == "--service")
      service_name = value();
    else if (a == "--timeout")
      timeout = cli::parse_double(a, value());
    else
      throw Error(StatusCode::kInvalidArgument, "health: unexpected argument '" + a + "'");
  }
  if (server.empty())
    throw Error(StatusCode::kInvalidArgument, "health: --server HOST:PORT is required");
  auto stub = grpc::health::v1::Health::NewStub(open_channel(server));
  grpc::ClientContext ctx;
  set_deadline(ctx, timeout);
  grpc::health::v1::HealthCheckRequest req;
  req.set_service(service_name);
  grpc::health::v1::HealthCheckResponse resp;
  const grpc::Status s = stub->Check(&ctx, req, &resp);
  if (!s.ok()) throw remote_error(server, s);
  const bool serving = resp.status() == grpc::health::v1::HealthCheckResponse::SERVING;
  std::printf("%s: %s\n", server.c_str(),
              grpc::health::v1::HealthCheckResponse::ServingStatus_Name(resp.status()).c_str());
  return serving ? 0 : 1;
}

}  // namespace topovox::remote
