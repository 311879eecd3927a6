// Helpers of the service tests: a channel to a server on 127.0.0.1, a Voxelize call decoded into a
// VoxelSet, an upload in pieces, and the exact comparison of two results tile by tile.
#pragma once

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <string>

#include "topovox/service/wire.h"
#include "topovox/v1/voxelizer.grpc.pb.h"

namespace topovox::test {

// A stub on a fresh connection (tests do not share HTTP/2 flow control); with `connect`, the
// connection is made before it returns, so that calls measure the server, not the handshake.
inline std::unique_ptr<v1::Voxelizer::Stub> voxelizer_stub(int port, bool connect = false) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(64 << 20);
  args.SetMaxSendMessageSize(64 << 20);
  args.SetInt("grpc.use_local_subchannel_pool", 1);
  auto channel = grpc::CreateCustomChannel("127.0.0.1:" + std::to_string(port),
                                           grpc::InsecureChannelCredentials(), args);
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

// One Voxelize call, read to the end.
inline RemoteResult voxelize_remote(v1::Voxelizer::Stub& stub, const v1::VoxelizeRequest& request,
                                    double deadline_seconds = 120) {
  RemoteResult r;
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() +
                   std::chrono::milliseconds(int64_t(deadline_seconds * 1e3)));
  auto reader = stub.Voxelize(&ctx, request);
  v1::VoxelizeResponse msg;
  std::optional<service::ChunkDecoder> decoder;
  while (reader->Read(&msg)) {
    if (msg.has_header()) {
      r.header = msg.header();
      Grid grid;
      const Status s = service::grid_from_proto(msg.header().grid(), &grid);
      if (!s.ok()) r.decode_error = s.message();
      r.voxels = VoxelSet(grid);
      decoder.emplace(r.voxels);
    } else if (msg.has_chunk()) {
      ++r.chunks;
      r.largest_chunk_payload =
          std::max(r.largest_chunk_payload,
                   msg.chunk().masks().size() + 4 * size_t(msg.chunk().brick_coords_size()));
      if (!decoder) {
        r.decode_error = "chunk before header";
        continue;
      }
      const Status s = decoder->add(msg.chunk());
      if (!s.ok()) r.decode_error = s.message();
    } else if (msg.has_progress()) {
      ++r.progress;
    } else if (msg.has_summary()) {
      r.summary = msg.summary();
    }
  }
  r.status = reader->Finish();
  if (decoder && r.status.ok()) {
    const Status s = decoder->finish();
    if (!s.ok()) r.decode_error = s.message();
  }
  return r;
}

// Uploads `scene` split into pieces of `piece` bytes; returns the status and fills `id`.
inline grpc::Status upload_scene(v1::Voxelizer::Stub& stub, const std::string& bytes, size_t piece,
                                 std::string* id) {
  grpc::ClientContext ctx;
  v1::UploadSceneResponse response;
  auto writer = stub.UploadScene(&ctx, &response);
  v1::UploadSceneRequest part;
  for (size_t off = 0; off < bytes.size(); off += piece) {
    part.set_scene_part(bytes.substr(off, piece));
    if (!writer->Write(part)) break;
  }
  writer->WritesDone();
  const grpc::Status s = writer->Finish();
  if (id) *id = response.scene_id();
  return s;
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
