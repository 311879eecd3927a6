// Helpers of the service tests: a channel to a server on 127.0.0.1, a Voxelize call decoded into a
// VoxelSet, an upload in pieces, the exact comparison of two results tile by tile, and waits on
// an in-process server's own job records (never on the clock alone).
#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "topovox/client/rpc.h"
#include "topovox/service/server.h"
#include "topovox/v1/voxelizer.grpc.pb.h"
#include "topovox/wire/voxelize_stream.h"

namespace topovox::test {

// The service tests' server: an ephemeral port on 127.0.0.1, 2 engine threads, no request log;
// every other limit at its default (tests change the fields they exercise).
inline service::ServerConfig server_config() {
  service::ServerConfig c;
  c.listen = "127.0.0.1:0";
  c.engine_threads = 2;
  c.log = false;
  return c;
}

// A stub on a fresh connection (tests do not share HTTP/2 flow control); with `connect`, the
// connection is made before it returns, so that calls measure the server, not the handshake.
inline std::unique_ptr<v1::Voxelizer::Stub> voxelizer_stub(int port, bool connect = false) {
  client::ChannelOptions options;
  options.own_connection = true;
  auto channel = client::open_channel("127.0.0.1:" + std::to_string(port), options);
  if (connect)
    channel->WaitForConnected(std::chrono::system_clock::now() + std::chrono::seconds(30));
  return v1::Voxelizer::NewStub(channel);
}

struct RemoteResult {
  grpc::Status status;
  VoxelSet voxels;
  v1::VoxelizeHeader header;
  v1::Summary summary;
  uint64_t chunks = 0;
  uint64_t progress = 0;
  size_t largest_chunk_payload = 0;
  std::string decode_error;
};

// One Voxelize call, read to the end through the clients' stream reader.
inline RemoteResult voxelize_remote(v1::Voxelizer::Stub& stub, const v1::VoxelizeRequest& request,
                                    double deadline_seconds = 120) {
  RemoteResult r;
  grpc::ClientContext ctx;
  client::set_deadline(ctx, deadline_seconds);
  wire::VoxelizeStreamReader stream;
  r.status = client::read_voxelize(stub, ctx, request, stream);
  if (!stream.error().ok() || (r.status.ok() && !stream.finish().ok()))
    r.decode_error = stream.error().message();
  r.header = stream.header();
  r.summary = stream.summary();
  r.chunks = stream.chunks();
  r.progress = stream.progress_messages();
  r.largest_chunk_payload = stream.largest_chunk_payload();
  r.voxels = stream.take_voxels();
  return r;
}

// Uploads `scene` split into pieces of `piece` bytes; returns the status and fills `id`.
inline grpc::Status upload_scene(v1::Voxelizer::Stub& stub, const std::string& bytes, size_t piece,
                                 std::string* id) {
  return client::upload_scene(stub, bytes, 0, id, piece);
}

// The same tiles, in the same order, with the same bricks.
inline void expect_same_result(const VoxelSet& expected, const VoxelSet& actual,
                               const std::string& what) {
  ASSERT_EQ(expected.tiles().size(), actual.tiles().size()) << what;
  EXPECT_EQ(expected.voxel_count(), actual.voxel_count()) << what;
  for (size_t t = 0; t < expected.tiles().size(); ++t) {
    ASSERT_EQ(expected.tiles()[t].tile, actual.tiles()[t].tile) << what << " tile " << t;
    ASSERT_EQ(expected.tiles()[t].bricks, actual.tiles()[t].bricks) << what << " tile " << t;
  }
  EXPECT_EQ(expected.grid().dims, actual.grid().dims) << what;
  EXPECT_EQ(expected.grid().voxel_size, actual.grid().voxel_size) << what;
  EXPECT_EQ(expected.grid().origin.x, actual.grid().origin.x) << what;
}

// Polls the server's accounting until its latest job record satisfies `done` (at most
// `timeout_s`, a generous bound: the wait ends as soon as the record says so). Returns that
// record, or the latest one after a failure.
inline service::JobRecord wait_for_job(const service::Server& server,
                                       const std::function<bool(const service::JobRecord&)>& done,
                                       double timeout_s = 60, const char* what = "the job") {
  const auto until =
      std::chrono::steady_clock::now() + std::chrono::milliseconds(int64_t(timeout_s * 1e3));
  for (;;) {
    const service::ServiceStats s = server.stats();
    if (!s.recent.empty() && done(s.recent.back())) return s.recent.back();
    if (std::chrono::steady_clock::now() > until) {
      ADD_FAILURE() << what << ": not seen in the server's job record within " << timeout_s << " s";
      return s.recent.empty() ? service::JobRecord{} : s.recent.back();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

// The latest job once it has stopped.
inline service::JobRecord wait_for_job_end(const service::Server& server, double timeout_s = 60) {
  return wait_for_job(
      server, [](const service::JobRecord& r) { return !r.running; }, timeout_s, "the job's end");
}

// The latest job once it has sent at least one chunk (it is streaming, past every earlier stage).
inline service::JobRecord wait_for_streaming(const service::Server& server, double timeout_s = 60) {
  return wait_for_job(
      server, [](const service::JobRecord& r) { return r.chunks > 0 || !r.running; }, timeout_s,
      "a chunk");
}

}  // namespace topovox::test
