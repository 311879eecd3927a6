// gRPC channels and deadlines as every remote path of the CLI opens them.
#pragma once

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <memory>
#include <string>

#include "topovox/v1/voxelizer.grpc.pb.h"

namespace topovox::cli {

// An insecure channel to HOST:PORT taking messages up to 64 MiB each way.
inline std::shared_ptr<grpc::Channel> open_channel(const std::string& server) {
  grpc::ChannelArguments ch;
  ch.SetMaxReceiveMessageSize(64 << 20);
  ch.SetMaxSendMessageSize(64 << 20);
  return grpc::CreateCustomChannel(server, grpc::InsecureChannelCredentials(), ch);
}

// Sets a deadline `seconds` from now (none when seconds <= 0).
inline void set_deadline(grpc::ClientContext& ctx, double seconds) {
  if (seconds > 0)
    ctx.set_deadline(std::chrono::system_clock::now() +
                     std::chrono::duration_cast<std::chrono::system_clock::duration>(
                         std::chrono::duration<double>(seconds)));
}

// Uploads `bytes` (a serialized Scene) in 1 MiB pieces; returns the server's scene id and sets
// `status` to the call's outcome (a server that ends the call early says why in it).
inline std::string upload_scene(v1::Voxelizer::Stub& stub, const std::string& bytes,
                                double deadline, grpc::Status* status) {
  constexpr size_t kPiece = size_t{1} << 20;
  grpc::ClientContext ctx;
  set_deadline(ctx, deadline);
  v1::UploadSceneResponse response;
  auto writer = stub.UploadScene(&ctx, &response);
  v1::UploadSceneRequest part;
  for (size_t off = 0; off < bytes.size(); off += kPiece) {
    part.set_scene_part(bytes.substr(off, kPiece));
    if (!writer->Write(part)) break;
  }
  writer->WritesDone();
  *status = writer->Finish();
  return response.scene_id();
}

}  // namespace topovox::cli
