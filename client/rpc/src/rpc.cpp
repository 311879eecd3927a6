// Channels, uploads and the read loops of the client's calls (see rpc.h).
#include "topovox/client/rpc.h"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <memory>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include "topovox/wire/content_hash.h"

namespace topovox::client {
namespace {

// A call that ends UNAVAILABLE before any response arrived is tried again, up to twice, after a
// short backoff. Every Voxelizer call is a pure function of its request, so a repeat is harmless.
// This covers the race of a call started just as the server's GOAWAY (--max-connection-age-seconds)
// is on the wire ("GOAWAY received"), and a replica that has begun draining when a load balancer
// spreads the channel. gRPC stops retrying as soon as response headers arrive, so a call that was
// streaming is never repeated. The health service is left out: a probe reports what it sees.
constexpr const char* kRetryServiceConfig = R"({"methodConfig": [{
  "name": [{"service": "topovox.v1.Voxelizer"}],
  "retryPolicy": {"maxAttempts": 3, "initialBackoff": "0.05s", "maxBackoff": "0.5s",
                  "backoffMultiplier": 2, "retryableStatusCodes": ["UNAVAILABLE"]}}]})";

// Adds `authorization: Bearer TOKEN` to every call's initial metadata. (Call credentials would do
// it too, but gRPC sends them over TLS only; the server also takes tokens in plaintext on
// loopback.)
class BearerInterceptor final : public grpc::experimental::Interceptor {
 public:
  explicit BearerInterceptor(std::string header) : header_(std::move(header)) {}
  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(
            grpc::experimental::InterceptionHookPoints::PRE_SEND_INITIAL_METADATA))
      methods->GetSendInitialMetadata()->insert({"authorization", header_});
    methods->Proceed();
  }

 private:
  const std::string header_;
};

class BearerInterceptorFactory final
    : public grpc::experimental::ClientInterceptorFactoryInterface {
 public:
  explicit BearerInterceptorFactory(const std::string& token) : header_("Bearer " + token) {}
  grpc::experimental::Interceptor* CreateClientInterceptor(
      grpc::experimental::ClientRpcInfo*) override {
    return new BearerInterceptor(header_);
  }

 private:
  std::string header_;
};

}  // namespace

std::shared_ptr<grpc::Channel> open_channel(const std::string& target,
                                            const ChannelOptions& options) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(64 << 20);
  args.SetMaxSendMessageSize(64 << 20);
  if (options.own_connection) args.SetInt("grpc.use_local_subchannel_pool", 1);
  if (!options.load_balancing.empty()) args.SetLoadBalancingPolicyName(options.load_balancing);
  if (options.tag) args.SetInt("topovox.connection", *options.tag);
  // Keepalive during calls only; the server permits pings every 5 s (server/src/server.cpp).
  args.SetInt(GRPC_ARG_KEEPALIVE_TIME_MS, 20000);
  args.SetInt(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, 10000);
  args.SetInt(GRPC_ARG_HTTP2_MAX_PINGS_WITHOUT_DATA, 0);  // a long setup sends no data
  if (!options.tls.server_name.empty()) args.SetSslTargetNameOverride(options.tls.server_name);
  args.SetServiceConfigJSON(kRetryServiceConfig);
  if (options.tls.token.empty())
    return grpc::CreateCustomChannel(target, channel_credentials(options.tls), args);
  std::vector<std::unique_ptr<grpc::experimental::ClientInterceptorFactoryInterface>> bearer;
  bearer.push_back(std::make_unique<BearerInterceptorFactory>(options.tls.token));
  return grpc::experimental::CreateCustomChannelWithInterceptors(
      target, channel_credentials(options.tls), args, std::move(bearer));
}

struct StallGuard::State {
  grpc::ClientContext& ctx;
  std::chrono::steady_clock::duration limit;
  std::mutex mutex;
  std::condition_variable cv;
  std::chrono::steady_clock::time_point last = std::chrono::steady_clock::now();
  bool done = false, stalled = false;
  double seconds = 0;
  std::thread watcher;

  State(grpc::ClientContext& c, double s)
      : ctx(c),
        limit(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
            std::chrono::duration<double>(s))),
        seconds(s) {}
  void watch() {
    std::unique_lock lock(mutex);
    while (!done) {
      if (cv.wait_until(lock, last + limit) == std::cv_status::timeout && !done &&
          std::chrono::steady_clock::now() >= last + limit) {
        stalled = true;
        ctx.TryCancel();
        return;
      }
    }
  }
};

StallGuard::StallGuard(grpc::ClientContext& ctx, double seconds) {
  if (seconds <= 0) return;
  state_ = std::make_unique<State>(ctx, seconds);
  state_->watcher = std::thread([s = state_.get()] { s->watch(); });
}

StallGuard::~StallGuard() {
  if (!state_) return;
  {
    std::lock_guard lock(state_->mutex);
    state_->done = true;
  }
  state_->cv.notify_all();
  state_->watcher.join();
}

void StallGuard::progressed() {
  if (!state_) return;
  std::lock_guard lock(state_->mutex);
  state_->last = std::chrono::steady_clock::now();
}

bool StallGuard::stalled() const {
  if (!state_) return false;
  std::lock_guard lock(state_->mutex);
  return state_->stalled;
}

grpc::Status StallGuard::explain(const grpc::Status& status) const {
  if (!stalled()) return status;
  char seconds[32];
  std::snprintf(seconds, sizeof seconds, "%g", state_->seconds);
  return {grpc::StatusCode::UNAVAILABLE, std::string("the server sent nothing for ") + seconds +
                                             " s (--stall-seconds); the call was given up"};
}

void set_deadline(grpc::ClientContext& ctx, double seconds) {
  if (seconds > 0)
    ctx.set_deadline(std::chrono::system_clock::now() +
                     std::chrono::duration_cast<std::chrono::system_clock::duration>(
                         std::chrono::duration<double>(seconds)));
}

grpc::Status upload_scene(v1::Voxelizer::StubInterface& stub, const std::string& bytes,
                          double deadline_seconds, std::string* id, size_t piece_bytes,
                          double stall_seconds) {
  grpc::ClientContext ctx;
  set_deadline(ctx, deadline_seconds);
  v1::UploadSceneResponse response;
  StallGuard guard(ctx, stall_seconds);
  auto writer = stub.UploadScene(&ctx, &response);
  v1::UploadSceneRequest part;
  for (size_t off = 0; off < bytes.size(); off += piece_bytes) {
    part.set_scene_part(bytes.substr(off, piece_bytes));
    if (!writer->Write(part)) break;
    guard.progressed();
  }
  writer->WritesDone();
  const grpc::Status status = guard.explain(writer->Finish());
  if (id) *id = response.scene_id();
  return status;
}

namespace {

// Reads `reader` to its end into `stream`, cancelling the call at the first violation.
template <class Response, class Stream>
grpc::Status read_all(grpc::ClientReaderInterface<Response>& reader, grpc::ClientContext& ctx,
                      Stream& stream, const std::function<void(const Response&)>& observe,
                      StallGuard* guard = nullptr) {
  Response message;
  while (reader.Read(&message)) {
    if (guard) guard->progressed();
    if (observe) observe(message);
    if (!stream.add(message).ok()) {
      ctx.TryCancel();
      while (reader.Read(&message)) {
      }
      break;
    }
  }
  return reader.Finish();
}

}  // namespace

grpc::Status read_voxelize(v1::Voxelizer::StubInterface& stub, grpc::ClientContext& ctx,
                           const v1::VoxelizeRequest& request, wire::VoxelizeStreamReader& stream,
                           const MessageObserver& observe, double stall_seconds) {
  StallGuard guard(ctx, stall_seconds);
  auto reader = stub.Voxelize(&ctx, request);
  return guard.explain(read_all(*reader, ctx, stream, observe, &guard));
}

grpc::Status voxelize(v1::Voxelizer::StubInterface& stub, const v1::VoxelizeRequest& request,
                      const std::string& scene_bytes, double deadline_seconds,
                      wire::VoxelizeStreamReader& stream, bool* uploaded, double stall_seconds) {
  if (uploaded) *uploaded = false;
  // Both calls and the upload between them share one deadline.
  const auto until = std::chrono::steady_clock::now() +
                     std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                         std::chrono::duration<double>(deadline_seconds));
  auto left = [&] {
    if (deadline_seconds <= 0) return 0.0;
    // A passed deadline still gives the call one (already expired) rather than none.
    return std::max(
        1e-6, std::chrono::duration<double>(until - std::chrono::steady_clock::now()).count());
  };
  auto call = [&] {
    grpc::ClientContext ctx;
    set_deadline(ctx, left());
    return read_voxelize(stub, ctx, request, stream, {}, stall_seconds);
  };
  grpc::Status status = call();
  if (request.scene_source_case() != v1::VoxelizeRequest::kSceneId ||
      status.error_code() != grpc::StatusCode::NOT_FOUND || stream.got_header())
    return status;
  if (grpc::Status up =
          upload_scene(stub, scene_bytes, left(), nullptr, kUploadPieceBytes, stall_seconds);
      !up.ok())
    return up;
  if (uploaded) *uploaded = true;
  return call();
}

SceneSource::SceneSource(const v1::Scene& message, bool force_by_id)
    : bytes(message.SerializeAsString()) {
  by_id = force_by_id || bytes.size() > kInlineSceneLimit;
  if (by_id)
    id = wire::content_hash(bytes);
  else
    scene = message;
}

void SceneSource::attach(v1::VoxelizeRequest* request) const {
  if (by_id)
    request->set_scene_id(id);
  else
    *request->mutable_scene() = scene;
}

grpc::Status read_rasterize(v1::Voxelizer::StubInterface& stub, grpc::ClientContext& ctx,
                            const v1::RasterizeRequest& request,
                            wire::RasterizeStreamReader& stream) {
  auto reader = stub.Rasterize(&ctx, request);
  return read_all(*reader, ctx, stream, {});
}

}  // namespace topovox::client
