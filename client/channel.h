// gRPC channels and deadlines as every remote path of the CLI opens them.
#pragma once

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <memory>
#include <string>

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

}  // namespace topovox::cli
