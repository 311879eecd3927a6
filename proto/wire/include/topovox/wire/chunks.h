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

// Bytes per set voxel of the requested attributes on the wire (color 4, material 4, normal 12,
// primitive 4 + 4 for geometry and primitive): 0 without attributes.
size_t attribute_wire_bytes(const AttributeSet& attributes);

// The payload of a chunk as the byte bound counts it: masks, 4 bytes per coordinate and the
// attribute arrays.
size_t chunk_payload_bytes(const v1::BrickChunk& chunk);

// The attributes as a request or header lists them (canonical order), and back: an unknown or
// repeated value is kInvalidArgument naming `where`[i].
void attributes_to_proto(const AttributeSet& attributes, google::protobuf::RepeatedField<int>* out);
Status attributes_from_proto(const google::protobuf::RepeatedField<int>& values, const char* where,
                             AttributeSet* out);

// Splits a tile's bricks into chunks of at most max(one brick, max_chunk_bytes) payload bytes
// each (a brick counts kBrickWireBytes plus attribute_wire_bytes per set voxel) and calls `emit`
// with each in order (the last has tile_done); nothing for a tile without bricks. The requested
// `attributes` travel beside the masks (tile.attributes must hold one entry per set voxel for
// each: kInternal otherwise); the others are not sent. Builds one chunk at a time: memory is one
// chunk.
void encode_tile(const TileBricks& tile, size_t max_chunk_bytes, const AttributeSet& attributes,
                 const std::function<void(v1::BrickChunk&&)>& emit);
inline void encode_tile(const TileBricks& tile, size_t max_chunk_bytes,
                        const std::function<void(v1::BrickChunk&&)>& emit) {
  encode_tile(tile, max_chunk_bytes, AttributeSet{}, emit);
}

// Rebuilds a VoxelSet from chunks: tiles are appended in arrival order, so the set equals the
// engine's own (tiles and brick order included), and with `attributes` each tile's
// TileAttributes (the chunks' arrays concatenated). The chunks may be untrusted: sizes,
// coordinates inside the grid, non-interleaved tiles and attribute arrays of exactly their size
// (empty for attributes not expected) are checked (kInvalidArgument naming the field).
class ChunkDecoder {
 public:
  explicit ChunkDecoder(VoxelSet& out, const AttributeSet& attributes = {})
      : out_(out), attributes_(attributes) {}
  Status add(const v1::BrickChunk& chunk);
  // kInvalidArgument if a tile was left unfinished.
  Status finish();
  uint64_t bricks() const { return bricks_; }

 private:
  Status add_attributes(const v1::BrickChunk& chunk, size_t voxels);

  VoxelSet& out_;
  AttributeSet attributes_;
  std::optional<TileBricks> open_;
  uint64_t bricks_ = 0;
};

}  // namespace topovox::wire
