// Channels, uploads and the read loops of the client's calls (see rpc.h).
#include "topovox/client/rpc.h"

#include <chrono>

#include "topovox/wire/content_hash.h"

namespace topovox::client {

std::shared_ptr<grpc::Channel> open_channel(const std::string& target,
                                            const ChannelOptions& options) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(64 << 20);
  args.SetMaxSendMessageSize(64 << 20);
  if (options.own_connection) args.SetInt("grpc.use_local_subchannel_pool", 1);
  if (!options.load_balancing.empty()) args.SetLoadBalancingPolicyName(options.load_balancing);
  if (options.tag) args.SetInt("topovox.connection", *options.tag);
  return grpc::CreateCustomChannel(target, grpc::InsecureChannelCredentials(), args);
}

void set_deadline(grpc::ClientContext& ctx, double seconds) {
  if (seconds > 0)
    ctx.set_deadline(std::chrono::system_clock::now() +
                     std::chrono::duration_cast<std::chrono::system_clock::duration>(
                         std::chrono::duration<double>(seconds)));
}

grpc::Status upload_scene(v1::Voxelizer::StubInterface& stub, const std::string& bytes,
                          double deadline_seconds, std::string* id, size_t piece_bytes) {
  grpc::ClientContext ctx;
  set_deadline(ctx, deadline_seconds);
  v1::UploadSceneResponse response;
  auto writer = stub.UploadScene(&ctx, &response);
  v1::UploadSceneRequest part;
  for (size_t off = 0; off < bytes.size(); off += piece_bytes) {
    part.set_scene_part(bytes.substr(off, piece_bytes));
    if (!writer->Write(part)) break;
  }
  writer->WritesDone();
  const grpc::Status status = writer->Finish();
  if (id) *id = response.scene_id();
  return status;
}

namespace {

// Reads `reader` to its end into `stream`, cancelling the call at the first violation.
template <class Response, class Stream>
grpc::Status read_all(grpc::ClientReaderInterface<Response>& reader, grpc::ClientContext& ctx,
                      Stream& stream, const std::function<void(const Response&)>& observe) {
  Response message;
  while (reader.Read(&message)) {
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
                           const MessageObserver& observe) {
  auto reader = stub.Voxelize(&ctx, request);
  return read_all(*reader, ctx, stream, observe);
}

grpc::Status voxelize(v1::Voxelizer::StubInterface& stub, const v1::VoxelizeRequest& request,
                      const std::string& scene_bytes, double deadline_seconds,
                      wire::VoxelizeStreamReader& stream, bool* uploaded) {
  if (uploaded) *uploaded = false;
  auto call = [&] {
    grpc::ClientContext ctx;
    set_deadline(ctx, deadline_seconds);
    return read_voxelize(stub, ctx, request, stream);
  };
  grpc::Status status = call();
  if (request.scene_source_case() != v1::VoxelizeRequest::kSceneId ||
      status.error_code() != grpc::StatusCode::NOT_FOUND || stream.got_header())
    return status;
  if (grpc::Status up = upload_scene(stub, scene_bytes, deadline_seconds, nullptr); !up.ok())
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
