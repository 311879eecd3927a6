// The brick chunks of a Voxelize stream: a tile's bricks split into bounded BrickChunk messages
// (the server's side) and chunks checked and rebuilt into a VoxelSet (the client's side).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>

#include "topovox/status.h"
#include "topovox/v1/voxelizer.pb.h"
#include "topovox/voxel_set.h"

namespace topovox::wire {

// Bytes of one brick on the wire: 3 coordinates (counted as 4 bytes each) + a 64-byte mask.
inline constexpr size_t kBrickWireBytes = 12 + 64;

// The payload of a chunk as the byte bound counts it: masks plus 4 bytes per coordinate.
size_t chunk_payload_bytes(const v1::BrickChunk& chunk);

// Splits a tile's bricks into chunks of at most max(kBrickWireBytes, max_chunk_bytes) payload
// bytes each and calls `emit` with each in order (the last has tile_done); nothing for a tile
// without bricks. Builds one chunk at a time: memory is one chunk.
void encode_tile(const TileBricks& tile, size_t max_chunk_bytes,
                 const std::function<void(v1::BrickChunk&&)>& emit);

// Rebuilds a VoxelSet from chunks: tiles are appended in arrival order, so the set equals the
// engine's own (tiles and brick order included). The chunks may be untrusted: sizes, coordinates
// inside the grid and non-interleaved tiles are checked (kInvalidArgument naming the field).
class ChunkDecoder {
 public:
  explicit ChunkDecoder(VoxelSet& out) : out_(out) {}
  Status add(const v1::BrickChunk& chunk);
  // kInvalidArgument if a tile was left unfinished.
  Status finish();
  uint64_t bricks() const { return bricks_; }

 private:
  VoxelSet& out_;
  std::optional<TileBricks> open_;
  uint64_t bricks_ = 0;
};

}  // namespace topovox::wire
