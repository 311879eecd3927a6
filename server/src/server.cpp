// The gRPC server hosting the Voxelizer service, grpc.health.v1 and reflection; drain on SIGTERM.
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/impl/server_builder_option.h>

#include "service.h"
#include "tls.h"
#include "topovox/service/server.h"

namespace topovox::service {

namespace {

// Takes reflection off one builder: linking gRPC's reflection library registers its plugin for
// every server of the process (a static initializer), so --no-reflection removes it here.
class WithoutReflection final : public grpc::ServerBuilderOption {
 public:
  void UpdateArguments(grpc::ChannelArguments*) override {}
  void UpdatePlugins(std::vector<std::unique_ptr<grpc::ServerBuilderPlugin>>* plugins) override {
    std::erase_if(*plugins, [](const std::unique_ptr<grpc::ServerBuilderPlugin>& p) {
      return dynamic_cast<const grpc::reflection::ProtoServerReflectionPlugin*>(p.get()) != nullptr;
    });
  }
};

// A channel argument in milliseconds (gRPC's ints) from seconds, at most INT32_MAX.
int milliseconds_arg(double seconds) {
  return int(std::min(seconds * 1e3, double(INT32_MAX)));
}

}  // namespace

Server::Server(const ServerConfig& config) : config_(config) {
  service_ = std::make_unique<VoxelizerService>(config_);
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  if (!config_.reflection) builder.SetOption(std::make_unique<WithoutReflection>());
  builder.AddListeningPort(config_.listen, server_credentials(config_), &port_);
  builder.SetMaxReceiveMessageSize(int(std::min<uint64_t>(config_.max_message_bytes, INT32_MAX)));
  builder.SetMaxSendMessageSize(int(std::min<uint64_t>(
      uint64_t(config_.max_chunk_bytes) + 4096 + config_.max_chunk_bytes / 8, INT32_MAX)));
  // Clients ping idle calls to find a replica that stopped answering (client::open_channel):
  // allowed every 5 s. The server pings its clients too, so that a vanished one frees its calls.
  builder.AddChannelArgument(GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS, 5000);
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIME_MS, 60000);
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, 20000);
  if (config_.max_connection_age_seconds > 0) {
    // The calls of an aged connection get as long to finish as a SIGTERM drain gives them.
    builder.AddChannelArgument(GRPC_ARG_MAX_CONNECTION_AGE_MS,
                               milliseconds_arg(config_.max_connection_age_seconds));
    builder.AddChannelArgument(GRPC_ARG_MAX_CONNECTION_AGE_GRACE_MS,
                               milliseconds_arg(config_.drain_seconds));
  }
  builder.RegisterService(service_.get());
  server_ = builder.BuildAndStart();
  if (!server_ || port_ == 0)
    throw Error(StatusCode::kInternal, "--listen " + config_.listen + ": cannot listen there");
  server_->GetHealthCheckService()->SetServingStatus(true);
  server_->GetHealthCheckService()->SetServingStatus("topovox.v1.Voxelizer", true);
}

Server::~Server() {
  if (server_) {
    service_->start_draining();
    service_->cancel_all();
    server_->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(1));
    server_->Wait();
  }
  service_->wait_workers(Clock::time_point::max());
}

ServiceStats Server::stats() const {
  return service_->stats();
}

std::pair<bool, std::string> Server::reload_tokens() {
  const TokenReload r = service_->reload_tokens();
  return {r.ok, r.message};
}

bool Server::drain() {
  server_->GetHealthCheckService()->SetServingStatus(false);
  service_->start_draining();
  const bool finished = service_->wait_workers(Clock::now() + seconds(config_.drain_seconds));
  if (!finished) service_->cancel_all();
  server_->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
  return finished;
}

void Server::wait() {
  server_->Wait();
}

}  // namespace topovox::service
