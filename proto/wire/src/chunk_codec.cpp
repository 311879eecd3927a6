// Brick chunks: a tile's bricks into bounded BrickChunk messages, and checked chunks back into
// a VoxelSet. Masks travel as little-endian 64-bit words whatever the host's byte order.
#include "topovox/wire/chunks.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>
#include <string>

#include "field_errors.h"

namespace topovox::wire {

size_t chunk_payload_bytes(const v1::BrickChunk& chunk) {
  return chunk.masks().size() + 4 * size_t(chunk.brick_coords_size());
}

void encode_tile(const TileBricks& tile, size_t max_chunk_bytes,
                 const std::function<void(v1::BrickChunk&&)>& emit) {
  const size_t per_chunk = std::max<size_t>(1, max_chunk_bytes / kBrickWireBytes);
  v1::BrickChunk chunk;
  std::string* masks = nullptr;
  size_t in_chunk = 0;
  auto start = [&] {
    chunk.Clear();
    for (int32_t c : tile.tile) chunk.add_tile(c);
    chunk.mutable_brick_coords()->Reserve(int(3 * std::min(per_chunk, tile.bricks.size())));
    masks = chunk.mutable_masks();
    masks->reserve(64 * std::min(per_chunk, tile.bricks.size()));
    in_chunk = 0;
  };
  bool pending = false;  // a chunk with bricks is waiting to be emitted
  for (const Brick& b : tile.bricks) {
    if (pending && in_chunk == per_chunk) {
      emit(std::move(chunk));
      pending = false;
    }
    if (!pending) {
      start();
      pending = true;
    }
    chunk.add_brick_coords(b.coord.x);
    chunk.add_brick_coords(b.coord.y);
    chunk.add_brick_coords(b.coord.z);
    char bytes[64];
    if constexpr (std::endian::native == std::endian::little) {
      std::memcpy(bytes, b.mask.data(), 64);  // the wire's words are little-endian
    } else {
      for (size_t w = 0; w < 8; ++w)
        for (size_t k = 0; k < 8; ++k) bytes[8 * w + k] = char((b.mask[w] >> (8 * k)) & 0xFF);
    }
    masks->append(bytes, 64);
    ++in_chunk;
  }
  if (pending) {
    chunk.set_tile_done(true);
    emit(std::move(chunk));
  }
}

Status ChunkDecoder::add(const v1::BrickChunk& chunk) {
  if (chunk.tile_size() != 3)
    return invalid("chunk.tile: has " + std::to_string(chunk.tile_size()) + " values, not 3");
  const std::array<int32_t, 3> tile{chunk.tile(0), chunk.tile(1), chunk.tile(2)};
  if (chunk.brick_coords_size() % 3 != 0)
    return invalid("chunk.brick_coords: length " + std::to_string(chunk.brick_coords_size()) +
                   " is not a multiple of 3");
  const size_t n = size_t(chunk.brick_coords_size()) / 3;
  if (chunk.masks().size() != 64 * n)
    return invalid("chunk.masks: " + std::to_string(chunk.masks().size()) + " bytes for " +
                   std::to_string(n) + " bricks (64 per brick)");
  if (open_ && open_->tile != tile)
    return invalid("chunk.tile: a new tile began before the previous one's tile_done");
  if (!open_) {
    open_.emplace();
    open_->tile = tile;
  }
  const Grid& grid = out_.grid();
  const unsigned char* bytes = reinterpret_cast<const unsigned char*>(chunk.masks().data());
  for (size_t b = 0; b < n; ++b) {
    Brick brick;
    brick.coord = {chunk.brick_coords(int(3 * b)), chunk.brick_coords(int(3 * b + 1)),
                   chunk.brick_coords(int(3 * b + 2))};
    const int32_t c[3] = {brick.coord.x, brick.coord.y, brick.coord.z};
    for (size_t a = 0; a < 3; ++a)
      if (c[a] < 0 || int64_t(c[a]) * 8 >= grid.dims[a])
        return invalid("chunk.brick_coords[" + std::to_string(3 * b + a) +
                       "] = " + std::to_string(c[a]) + " is outside the grid");
    if constexpr (std::endian::native == std::endian::little) {
      std::memcpy(brick.mask.data(), bytes + 64 * b, 64);
    } else {
      for (size_t w = 0; w < 8; ++w) {
        uint64_t word = 0;
        for (size_t k = 0; k < 8; ++k) word |= uint64_t(bytes[64 * b + 8 * w + k]) << (8 * k);
        brick.mask[w] = word;
      }
    }
    open_->bricks.push_back(brick);
  }
  bricks_ += n;
  if (chunk.tile_done()) {
    out_.append(std::move(*open_));
    open_.reset();
  }
  return Status::Ok();
}

Status ChunkDecoder::finish() {
  if (open_) return invalid("chunk: the stream ended inside a tile (no tile_done)");
  return Status::Ok();
}

}  // namespace topovox::wire
