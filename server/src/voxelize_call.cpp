// The Voxelize call: the request's bytes parsed within the job's memory budget, the scene (inline
// or from the cache) and the request through the gates, then the engine with a sink that encodes
// each finished tile into chunks written one at a time, so that a slow reader stalls the engine;
// a header first and a summary last.
#include <cstdio>
#include <memory>
#include <string>

#include "raw_request.h"
#include "service.h"
#include "streaming_call.h"
#include "topovox/targets.h"
#include "topovox/wire/chunks.h"
#include "topovox/wire/client_text.h"
#include "topovox/wire/job.h"
#include "topovox/wire/scene.h"
#include "tsan_handoff.h"

namespace topovox::service {

namespace {

using Call = StreamingCall<v1::VoxelizeResponse>;

// What the request log says of a Voxelize job, filled in as the job finds it out.
struct VoxelizeLog {
  std::string scene = "-";  // "inline", the scene id, or "-" before it is known
  uint64_t primitives = 0, voxels = 0, bricks = 0;
  Grid grid{{}, 1, {0, 0, 0}};
  std::string target;

  std::string fields() const {
    char dims[96] = "-";
    if (grid.dims[0] > 0)
      std::snprintf(dims, sizeof dims, "%lldx%lldx%lld", static_cast<long long>(grid.dims[0]),
                    static_cast<long long>(grid.dims[1]), static_cast<long long>(grid.dims[2]));
    return "scene=" + quoted(scene) + " primitives=" + std::to_string(primitives) +
           " grid=" + dims + " target=" + (target.empty() ? "-" : target) +
           " voxels=" + std::to_string(voxels) + " bricks=" + std::to_string(bricks);
  }
};

// The engine's sink: each finished tile becomes chunks, written one at a time.
class StreamingSink final : public VoxelSink {
 public:
  StreamingSink(Call& call, size_t chunk_bytes, const AttributeSet& attributes)
      : call_(call), chunk_bytes_(chunk_bytes), attributes_(attributes) {}
  void consume(TileBricks&& tile) override {
    const size_t held = tile.bricks.size() * sizeof(Brick) + tile.attributes.bytes();
    wire::encode_tile(tile, chunk_bytes_, attributes_, [&](v1::BrickChunk&& chunk) {
      v1::VoxelizeResponse r;
      *r.mutable_chunk() = std::move(chunk);
      call_.write(r, held);
    });
  }
  bool keeps_bricks() const override { return false; }

 private:
  Call& call_;
  size_t chunk_bytes_;
  AttributeSet attributes_;
};

class VoxelizeJob final : public StreamingJob<v1::VoxelizeResponse> {
 public:
  explicit VoxelizeJob(const grpc::ByteBuffer* request)
      : raw_(request), request_id_(raw_.peek_string(v1::VoxelizeRequest::kRequestIdFieldNumber)) {}

  std::string request_fields() const override { return "request_id=" + quoted(request_id_); }

  JobReport run(Call& call) override {
    VoxelizeLog log;
    const Status status = guarded([&] { return execute(call, log); });
    return {status, log.fields()};
  }

 private:
  // The request's scene: validated when inline (with what the parsed request holds, within the
  // job's budget), else from the cache by id. *job_bytes: what the job itself holds of it.
  Status find_scene(Call& call, uint64_t request_bytes, VoxelizeLog& log,
                    std::shared_ptr<const wire::SceneData>* out, uint64_t* job_bytes) {
    VoxelizerService& service = call.service();
    CancelToken& token = call.token();
    const ServerConfig& cfg = service.config();
    *job_bytes = 0;
    if (request_.has_scene()) {
      auto data = std::make_shared<wire::SceneData>();
      if (Status s = wire::scene_from_proto(request_.scene(),
                                            scene_limits(cfg, request_bytes, &token), data.get());
          !s.ok())
        return s;
      request_.clear_scene();  // the converted scene replaces it
      log.scene = "inline";
      *job_bytes = data->bytes;
      *out = std::move(data);
      return Status::Ok();
    }
    if (request_.scene_source_case() != v1::VoxelizeRequest::kSceneId)
      return {StatusCode::kInvalidArgument, "scene: give scene or scene_id"};
    log.scene = request_.scene_id();
    // Another token's scene is not found, in the same words as an id nobody uploaded.
    *out = service.cache().get(service.scene_key(call.caller(), request_.scene_id()));
    if (!*out)
      return {StatusCode::kNotFound, "scene_id: " + wire::echoed(request_.scene_id()) +
                                         " is not in the scene cache (upload it again)"};
    return Status::Ok();
  }

  Status execute(Call& call, VoxelizeLog& log) {
    const ServerConfig& cfg = call.service().config();
    uint64_t request_bytes = 0;
    if (Status s = raw_.parse(cfg.memory_budget, &request_, &request_bytes); !s.ok()) {
      // A call cancelled or past its deadline while its request was still arriving hands over no
      // request (parse says kCancelled): that is the call's end, not malformed input. Such a call
      // on a loaded machine once validated an empty request and was recorded INVALID_ARGUMENT.
      call.token().check();
      return s;
    }
    request_id_ = request_.request_id();
    std::shared_ptr<const wire::SceneData> scene;
    uint64_t scene_bytes = 0;
    if (Status s = find_scene(call, request_bytes, log, &scene, &scene_bytes); !s.ok()) return s;
    log.primitives = scene->primitives;
    wire::RequestLimits limits;
    limits.max_grid_dim = cfg.max_grid_dim;
    limits.max_bricks = cfg.max_bricks;
    // The engine gets what the job's budget leaves besides the inline scene the job holds.
    limits.memory_budget = cfg.memory_budget - std::min(cfg.memory_budget, scene_bytes);
    limits.engine_threads = cfg.engine_threads;
    wire::JobSpec job;
    if (Status s =
            wire::job_from_proto(request_, topovox::scene_bounds(scene->scene), limits, &job);
        !s.ok())
      return s;
    log.grid = job.grid;
    log.target = std::string(target_info(job.options.target).name);
    job.options.cancel = &call.token();
    call.token().check();  // a request that expired in the queue does no work

    v1::VoxelizeResponse head;
    v1::VoxelizeHeader* h = head.mutable_header();
    *h->mutable_grid() = wire::grid_to_proto(job.grid);
    h->set_brick_size(kBrickSize);
    h->set_tile_size(job.options.tile_size);
    h->set_target(log.target);
    *h->mutable_region() = wire::region_to_proto(job.region);
    if (log.scene != "inline") h->set_scene_id(log.scene);
    wire::attributes_to_proto(job.options.attributes, h->mutable_attributes());
    call.write(head);

    auto last_progress = Clock::now();
    job.options.progress = [&](double f) {
      const auto now = Clock::now();
      if (f < 1.0 && now - last_progress < std::chrono::milliseconds(100)) return;
      last_progress = now;
      v1::VoxelizeResponse p;
      p.mutable_progress()->set_fraction(f);
      call.write(p);
    };
    const size_t chunk_bytes =
        job.max_chunk_bytes == 0
            ? cfg.default_chunk_bytes
            : std::clamp<size_t>(job.max_chunk_bytes, wire::kBrickWireBytes, cfg.max_chunk_bytes);
    StreamingSink sink(call, chunk_bytes, job.options.attributes);
    const auto t_engine = Clock::now();
    const VoxelizeStats stats = voxelize(scene->scene, job.grid, job.options, sink);
    const auto engine_done = Clock::now();
    // With a region the counts are those of the clipped bricks actually sent.
    log.voxels = stats.voxels;
    log.bricks = stats.bricks;
    call.write(summary(call, stats, t_engine, engine_done));
    return Status::Ok();
  }

  static v1::VoxelizeResponse summary(const Call& call, const VoxelizeStats& stats,
                                      Clock::time_point t_engine, Clock::time_point engine_done) {
    v1::VoxelizeResponse sum;
    v1::Summary* s = sum.mutable_summary();
    s->set_voxels(stats.voxels);
    s->set_bricks(stats.bricks);
    s->set_tiles(stats.tiles);
    s->set_engine_used(engine_name(stats.engine_used));
    s->set_dimensions(stats.dimensions);
    s->set_inside_used(wire::inside_to_proto(stats.inside_used));
    s->set_boundary_edges(stats.boundary_edges);
    s->set_queue_seconds(seconds_between(call.arrived(), call.admitted()));
    s->set_setup_seconds(seconds_between(call.admitted(), t_engine) + stats.setup_seconds);
    s->set_engine_seconds(seconds_between(t_engine, engine_done));
    s->set_total_seconds(seconds_between(call.arrived(), Clock::now()));
    s->set_chunks(call.chunks());
    return sum;
  }

  RawRequest raw_;
  std::string request_id_;  // peeked from the bytes, then the parsed one
  v1::VoxelizeRequest request_;
};

}  // namespace

grpc::ServerWriteReactor<grpc::ByteBuffer>* VoxelizerService::Voxelize(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* request) {
  received_from_grpc(this);
  Caller caller;
  if (grpc::Status refused = authenticate(*context, "Voxelize", &caller); !refused.ok())
    return new RefusedCall<grpc::ServerWriteReactor<grpc::ByteBuffer>>(refused);
  return new Call(this, context, "Voxelize", std::move(caller),
                  std::make_unique<VoxelizeJob>(request));
}

}  // namespace topovox::service
