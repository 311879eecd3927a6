// The client's side of the topovox.v1 calls, shared by the CLI (remote and sharded runs),
// topovox-load, the tests and the service benchmark: channels, deadlines, the scene upload, and
// Voxelize and Rasterize calls read through the wire library's stream readers.
#pragma once

#include <grpcpp/grpcpp.h>

#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "topovox/client/tls.h"
#include "topovox/v1/voxelizer.grpc.pb.h"
#include "topovox/wire/raster.h"
#include "topovox/wire/voxelize_stream.h"

namespace topovox::client {

// Scenes whose serialized size is over this go by id (UploadScene, then scene_id); smaller ones
// inline in the request.
inline constexpr size_t kInlineSceneLimit = size_t{1} << 20;
// The pieces of an upload (each one UploadSceneRequest message).
inline constexpr size_t kUploadPieceBytes = size_t{1} << 20;

struct ChannelOptions {
  // A connection of its own (grpc.use_local_subchannel_pool): not shared with other channels of
  // the process to the same address, so that each client has its own HTTP/2 flow control.
  bool own_connection = false;
  std::string load_balancing;  // e.g. "round_robin"; empty: gRPC's default (pick_first)
  // Channels with distinct tags are distinct channels (and connections) to the same target.
  std::optional<int> tag;
  TlsCredentials tls;  // TLS when enabled (client/rpc/tls.h), else plaintext
};

// A channel (plaintext, or TLS as options.tls says) to `target` (HOST:PORT, or any gRPC target such
// as ipv4:A,B) taking messages up to 64 MiB each way. It pings a server that has sent nothing for
// 20 s during a call and drops the connection (the calls fail UNAVAILABLE) when no answer comes
// within 10 s: a stopped or vanished server does not hang its calls.
std::shared_ptr<grpc::Channel> open_channel(const std::string& target,
                                            const ChannelOptions& options = {});

// Sets a deadline `seconds` from now (none when seconds <= 0).
void set_deadline(grpc::ClientContext& ctx, double seconds);

// Cancels the call of `ctx` when nothing has come from the server for `seconds` (<= 0: never):
// a server that stopped answering without closing the connection. Each message received (or
// sent, for an upload) calls progressed(). One thread per guard; its destructor joins it.
class StallGuard {
 public:
  StallGuard(grpc::ClientContext& ctx, double seconds);
  ~StallGuard();
  StallGuard(const StallGuard&) = delete;
  StallGuard& operator=(const StallGuard&) = delete;
  void progressed();
  // Whether the guard cancelled the call; then `status` becomes UNAVAILABLE saying why.
  bool stalled() const;
  grpc::Status explain(const grpc::Status& status) const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// Uploads `bytes` (a serialized Scene) in pieces of `piece_bytes`; returns the call's status (a
// server that ends the call early says why in it) and sets *id to the server's scene id.
// `stall_seconds` > 0: UNAVAILABLE when the server takes no piece (or gives no answer) for that
// long (see StallGuard).
grpc::Status upload_scene(v1::Voxelizer::StubInterface& stub, const std::string& bytes,
                          double deadline_seconds, std::string* id,
                          size_t piece_bytes = kUploadPieceBytes, double stall_seconds = 0);

// Called with each received message before the stream reader sees it (e.g. to time a chunk).
using MessageObserver = std::function<void(const v1::VoxelizeResponse&)>;

// Runs one Voxelize call on `ctx` and feeds every message to `stream`. A stream that breaks the
// protocol is cancelled at once (stream.error() says how). Returns the call's status; for an OK
// call, stream.finish() tells whether the result is complete. `stall_seconds` > 0: a server that
// sends nothing for that long is given up (UNAVAILABLE, see StallGuard).
grpc::Status read_voxelize(v1::Voxelizer::StubInterface& stub, grpc::ClientContext& ctx,
                           const v1::VoxelizeRequest& request, wire::VoxelizeStreamReader& stream,
                           const MessageObserver& observe = {}, double stall_seconds = 0);

// read_voxelize with a context of its own and `deadline_seconds` (<= 0: none). A request by
// scene id that the server does not have (NOT_FOUND before any header, so nothing was read)
// uploads `scene_bytes` and runs again; *uploaded (optional) says whether it did. Returns the
// status of the last call, or of the upload when that failed. `stall_seconds` applies to each
// call (see read_voxelize).
grpc::Status voxelize(v1::Voxelizer::StubInterface& stub, const v1::VoxelizeRequest& request,
                      const std::string& scene_bytes, double deadline_seconds,
                      wire::VoxelizeStreamReader& stream, bool* uploaded = nullptr,
                      double stall_seconds = 0);

// How a request carries its scene: inline under kInlineSceneLimit unless `by_id`, else by its
// content hash (the bytes kept for an upload).
struct SceneSource {
  SceneSource(const v1::Scene& scene, bool by_id);
  void attach(v1::VoxelizeRequest* request) const;  // sets scene or scene_id
  bool by_id = false;
  std::string bytes;  // the serialized scene
  std::string id;     // its content hash, when by id
  v1::Scene scene;    // inline only
};

// Runs one Rasterize call on `ctx` and feeds every message to `stream`, as read_voxelize.
grpc::Status read_rasterize(v1::Voxelizer::StubInterface& stub, grpc::ClientContext& ctx,
                            const v1::RasterizeRequest& request,
                            wire::RasterizeStreamReader& stream);

}  // namespace topovox::client
