// Helpers of the service tests: a channel to a server on 127.0.0.1, a Voxelize call decoded into a
// VoxelSet, an upload in pieces, and the exact comparison of two results tile by tile.
#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <string>

#include "topovox/client/rpc.h"
#include "topovox/v1/voxelizer.grpc.pb.h"
#include "topovox/wire/voxelize_stream.h"

namespace topovox::test {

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

}  // namespace topovox::test
