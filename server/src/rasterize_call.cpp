// The Rasterize call: admitted like a Voxelize job (the same slots), parsed within the job's
// memory budget, validated, rasterized with the call's token (deadline, cancel) and the budget,
// then the pixels streamed chunk by chunk with backpressure: a header, PixelChunks in the
// result's order, a summary.
#include <algorithm>
#include <memory>
#include <string>

#include "raw_request.h"
#include "service.h"
#include "streaming_call.h"
#include "topovox/raster2d.h"
#include "topovox/wire/raster.h"
#include "tsan_handoff.h"

namespace topovox::service {

namespace {

using Call = StreamingCall<v1::RasterizeResponse>;

// Memory a result holds while it is streamed: its pixels and their path indices.
uint64_t result_bytes(const raster2d::RasterResult& r) {
  return r.pixels.capacity() * sizeof(raster2d::Pixel) +
         r.path_of_pixel.capacity() * sizeof(r.path_of_pixel[0]);
}

class RasterizeJob final : public StreamingJob<v1::RasterizeResponse> {
 public:
  explicit RasterizeJob(const grpc::ByteBuffer* request)
      : raw_(request), request_id_(raw_.peek_string(v1::RasterizeRequest::kRequestIdFieldNumber)) {}

  std::string request_fields() const override {
    return "request_id=" + quoted(request_id_) + " size=" + std::to_string(request_.width()) + "x" +
           std::to_string(request_.height()) + " paths=" + std::to_string(request_.paths_size());
  }

  JobReport run(Call& call) override {
    uint64_t pixels_sent = 0;
    const Status status = guarded([&] { return execute(call, &pixels_sent); });
    return {status, "pixels=" + std::to_string(pixels_sent)};
  }

 private:
  Status execute(Call& call, uint64_t* pixels_sent) {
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
    wire::RasterLimits limits;
    limits.max_pixels = cfg.max_raster_pixels;
    limits.max_segments = cfg.max_raster_segments;
    limits.threads = cfg.engine_threads;
    // The job's budget less the request it holds (the paths converted into job.input are about
    // as large as their message).
    limits.memory_budget = cfg.memory_budget - std::min(cfg.memory_budget, request_bytes);
    wire::RasterJob job;
    if (Status s = wire::raster_from_proto(request_, limits, &job); !s.ok()) return s;
    job.options.cancel = &call.token();
    call.token().check();  // a request that expired in the queue does no work
    const auto t0 = Clock::now();
    const raster2d::RasterResult result = raster2d::rasterize(job.input, job.options);
    const double engine_s = seconds_between(t0, Clock::now());
    const size_t chunk_bytes =
        job.max_chunk_bytes == 0 ? cfg.default_chunk_bytes
                                 : std::clamp<size_t>(job.max_chunk_bytes, 15, cfg.max_chunk_bytes);
    // The slot is held while streaming: a slow reader keeps its result and its slot, so the
    // results held at once are bounded by --max-jobs.
    stream(call, result, job.options, chunk_bytes, result_bytes(result));
    *pixels_sent = result.pixels.size();
    v1::RasterizeResponse sum;
    v1::RasterizeSummary* s = sum.mutable_summary();
    s->set_pixels(result.pixels.size());
    s->set_segments(result.stats.segments);
    s->set_crossings(result.stats.crossings);
    s->set_chunks(call.chunks());
    s->set_queue_seconds(seconds_between(call.arrived(), call.admitted()));
    s->set_engine_seconds(engine_s);
    s->set_total_seconds(seconds_between(call.arrived(), Clock::now()));
    call.write(sum);
    return Status::Ok();
  }

  // The header, then the pixels (and their path indices) in chunks of at most `chunk_bytes`.
  // `held`: the result's memory, counted in the job record's peak while it is streamed.
  static void stream(Call& call, const raster2d::RasterResult& result,
                     const raster2d::RasterOptions& options, size_t chunk_bytes, uint64_t held) {
    v1::RasterizeResponse head;
    v1::RasterizeHeader* h = head.mutable_header();
    h->set_width(result.width);
    h->set_height(result.height);
    h->set_target(std::string(raster2d::target2d_info(options.target).name));
    h->set_path_index(options.path_index);
    call.write(head, held);
    const size_t per = wire::pixels_per_chunk(chunk_bytes, options.path_index);
    for (size_t at = 0; at < result.pixels.size(); at += per) {
      call.token().check();
      const size_t n = std::min(per, result.pixels.size() - at);
      v1::RasterizeResponse r;
      v1::PixelChunk* c = r.mutable_chunk();
      c->mutable_xy()->Reserve(int(2 * n));
      for (size_t i = at; i < at + n; ++i) {
        c->add_xy(result.pixels[i].x);
        c->add_xy(result.pixels[i].y);
      }
      if (options.path_index)
        c->mutable_path_index()->Add(result.path_of_pixel.begin() + std::ptrdiff_t(at),
                                     result.path_of_pixel.begin() + std::ptrdiff_t(at + n));
      call.write(r, held);
    }
  }

  RawRequest raw_;
  std::string request_id_;  // peeked from the bytes, then the parsed one
  v1::RasterizeRequest request_;
};

}  // namespace

grpc::ServerWriteReactor<grpc::ByteBuffer>* VoxelizerService::Rasterize(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* request) {
  received_from_grpc(this);
  Caller caller;
  if (grpc::Status refused = authenticate(*context, "Rasterize", &caller); !refused.ok())
    return new RefusedCall<grpc::ServerWriteReactor<grpc::ByteBuffer>>(refused);
  return new Call(this, context, "Rasterize", std::move(caller),
                  std::make_unique<RasterizeJob>(request));
}

}  // namespace topovox::service
