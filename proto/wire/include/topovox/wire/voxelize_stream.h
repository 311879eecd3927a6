// The one reader of a Voxelize response stream, shared by the remote CLI, the sharded CLI, the
// tests and the benchmarks: the messages as they arrive in, a checked VoxelSet out.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>

#include "topovox/status.h"
#include "topovox/v1/voxelizer.pb.h"
#include "topovox/voxel_set.h"
#include "topovox/wire/chunks.h"

namespace topovox::wire {

// Decodes one Voxelize stream message by message and checks the protocol as it goes: exactly one
// header, first (its attributes decide which attribute arrays the chunks carry); then chunks
// (checked as ChunkDecoder checks them) and progress; a summary last,
// with nothing after it. The messages may be untrusted. One reader per stream; not thread-safe,
// not movable (the decoder refers to the set it fills).
class VoxelizeStreamReader {
 public:
  // `on_progress` (optional) receives each progress message's fraction.
  explicit VoxelizeStreamReader(std::function<void(double)> on_progress = {});
  VoxelizeStreamReader(const VoxelizeStreamReader&) = delete;
  VoxelizeStreamReader& operator=(const VoxelizeStreamReader&) = delete;

  // The next message of the stream. Returns the stream's first violation (kInvalidArgument
  // naming it, e.g. "a chunk before the header") and from then on returns it again without
  // decoding anything: the caller should cancel the call.
  Status add(const v1::VoxelizeResponse& message);
  // For a call that ended OK: the first violation, or a stream that ended without a summary or
  // inside a tile, or a summary whose brick count differs from the bricks received.
  Status finish();

  const Status& error() const { return error_; }  // the first violation so far (else OK)
  bool got_header() const { return got_header_; }
  const v1::VoxelizeHeader& header() const { return header_; }
  // The attributes the header lists (what the chunks carry).
  const AttributeSet& attributes() const { return attributes_; }
  // The attributes the request asked for: a header that lists others is a violation (e.g. a
  // server that predates attributes and ignored the request's). Without it any list is taken.
  void expect_attributes(const AttributeSet& asked) { expected_ = asked; }
  bool got_summary() const { return got_summary_; }
  const v1::Summary& summary() const { return summary_; }
  // The decoded result so far: the header's grid and every complete tile, in arrival order,
  // with the attributes the header lists (TileBricks::attributes).
  const VoxelSet& voxels() const { return voxels_; }
  VoxelSet take_voxels() { return std::move(voxels_); }

  uint64_t chunks() const { return chunks_; }
  uint64_t progress_messages() const { return progress_; }
  uint64_t bricks() const { return decoder_ ? decoder_->bricks() : 0; }
  size_t largest_chunk_payload() const { return largest_chunk_payload_; }

 private:
  Status fail(const Status& status);

  std::function<void(double)> on_progress_;
  Status error_;
  bool got_header_ = false, got_summary_ = false;
  v1::VoxelizeHeader header_;
  AttributeSet attributes_;
  std::optional<AttributeSet> expected_;
  v1::Summary summary_;
  VoxelSet voxels_;
  std::optional<ChunkDecoder> decoder_;
  uint64_t chunks_ = 0, progress_ = 0;
  size_t largest_chunk_payload_ = 0;
};

}  // namespace topovox::wire
