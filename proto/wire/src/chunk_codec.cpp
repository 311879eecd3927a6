// Brick chunks: a tile's bricks (and their attribute arrays) into bounded BrickChunk messages, and
// checked chunks back into a VoxelSet. Masks travel as little-endian 64-bit words and attributes
// as little-endian 32-bit values whatever the host's byte order.
#include "topovox/wire/chunks.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>
#include <string>

#include "field_errors.h"

namespace topovox::wire {

namespace {

// Appends values [first, first + count) of `values` as little-endian 32-bit words.
template <class T>
void append_words(const std::vector<T>& values, size_t first, size_t count, std::string* out) {
  static_assert(sizeof(T) == 4);
  const size_t at = out->size();
  out->resize(at + 4 * count);
  char* dst = out->data() + at;
  if constexpr (std::endian::native == std::endian::little) {
    std::memcpy(dst, values.data() + first, 4 * count);
  } else {
    for (size_t i = 0; i < count; ++i) {
      const uint32_t w = std::bit_cast<uint32_t>(values[first + i]);
      for (size_t k = 0; k < 4; ++k) dst[4 * i + k] = char((w >> (8 * k)) & 0xFF);
    }
  }
}

// Appends the little-endian 32-bit words of `bytes` (a multiple of 4 long) to `values`.
template <class T>
void read_words(const std::string& bytes, std::vector<T>* values) {
  static_assert(sizeof(T) == 4);
  const size_t n = bytes.size() / 4, at = values->size();
  values->resize(at + n);
  if constexpr (std::endian::native == std::endian::little) {
    std::memcpy(values->data() + at, bytes.data(), 4 * n);
  } else {
    const auto* b = reinterpret_cast<const unsigned char*>(bytes.data());
    for (size_t i = 0; i < n; ++i) {
      uint32_t w = 0;
      for (size_t k = 0; k < 4; ++k) w |= uint32_t(b[4 * i + k]) << (8 * k);
      (*values)[at + i] = std::bit_cast<T>(w);
    }
  }
}

size_t set_bits(const Brick& b) {
  size_t n = 0;
  for (uint64_t w : b.mask) n += size_t(std::popcount(w));
  return n;
}

// kInternal unless each requested array of the tile holds one entry (3 for normal) per voxel.
void check_tile_attributes(const TileBricks& tile, const AttributeSet& want) {
  size_t voxels = 0;
  for (const Brick& b : tile.bricks) voxels += set_bits(b);
  const TileAttributes& a = tile.attributes;
  auto check = [&](bool wanted, size_t size, size_t per, const char* name) {
    if (wanted && size != per * voxels)
      throw Error(StatusCode::kInternal, std::string("encode_tile: the tile's ") + name + " has " +
                                             std::to_string(size) + " values for " +
                                             std::to_string(voxels) + " set voxels");
  };
  check(want.color, a.color.size(), 1, "color");
  check(want.material, a.material.size(), 1, "material");
  check(want.normal, a.normal.size(), 3, "normal");
  check(want.primitive, a.geometry.size(), 1, "geometry");
  check(want.primitive, a.primitive.size(), 1, "primitive");
}

// The chunk's share of the tile's attribute arrays: voxels [first, first + count).
void append_attributes(const TileAttributes& a, const AttributeSet& want, size_t first,
                       size_t count, v1::BrickChunk* chunk) {
  if (want.color) append_words(a.color, first, count, chunk->mutable_colors());
  if (want.material) append_words(a.material, first, count, chunk->mutable_materials());
  if (want.normal) append_words(a.normal, 3 * first, 3 * count, chunk->mutable_normals());
  if (want.primitive) {
    append_words(a.geometry, first, count, chunk->mutable_geometries());
    append_words(a.primitive, first, count, chunk->mutable_primitives());
  }
}

void append_mask(const Brick& b, std::string* masks) {
  char bytes[64];
  if constexpr (std::endian::native == std::endian::little) {
    std::memcpy(bytes, b.mask.data(), 64);  // the wire's words are little-endian
  } else {
    for (size_t w = 0; w < 8; ++w)
      for (size_t k = 0; k < 8; ++k) bytes[8 * w + k] = char((b.mask[w] >> (8 * k)) & 0xFF);
  }
  masks->append(bytes, 64);
}

constexpr std::array<std::pair<v1::Attribute, bool AttributeSet::*>, 4> kAttributeFields{{
    {v1::ATTRIBUTE_COLOR, &AttributeSet::color},
    {v1::ATTRIBUTE_MATERIAL, &AttributeSet::material},
    {v1::ATTRIBUTE_NORMAL, &AttributeSet::normal},
    {v1::ATTRIBUTE_PRIMITIVE, &AttributeSet::primitive},
}};

}  // namespace

size_t attribute_wire_bytes(const AttributeSet& a) {
  return (a.color ? 4 : 0) + (a.material ? 4 : 0) + (a.normal ? 12 : 0) + (a.primitive ? 8 : 0);
}

size_t chunk_payload_bytes(const v1::BrickChunk& chunk) {
  return chunk.masks().size() + 4 * size_t(chunk.brick_coords_size()) + chunk.colors().size() +
         chunk.materials().size() + chunk.normals().size() + chunk.geometries().size() +
         chunk.primitives().size();
}

void attributes_to_proto(const AttributeSet& attributes,
                         google::protobuf::RepeatedField<int>* out) {
  out->Clear();
  for (const auto& [value, member] : kAttributeFields)
    if (attributes.*member) out->Add(value);
}

Status attributes_from_proto(const google::protobuf::RepeatedField<int>& values, const char* where,
                             AttributeSet* out) {
  AttributeSet set;
  for (int i = 0; i < values.size(); ++i) {
    const auto known = std::find_if(kAttributeFields.begin(), kAttributeFields.end(),
                                    [&](const auto& f) { return int(f.first) == values.Get(i); });
    if (known == kAttributeFields.end())
      return invalid(field(where, size_t(i)) + " = " + std::to_string(values.Get(i)) +
                     " is not a known attribute (1 color, 2 material, 3 normal, 4 primitive)");
    if (set.*(known->second))
      return invalid(field(where, size_t(i)) + ": " + v1::Attribute_Name(known->first) +
                     " is repeated");
    set.*(known->second) = true;
  }
  *out = set;
  return Status::Ok();
}

void encode_tile(const TileBricks& tile, size_t max_chunk_bytes, const AttributeSet& attributes,
                 const std::function<void(v1::BrickChunk&&)>& emit) {
  if (attributes.any()) check_tile_attributes(tile, attributes);
  const size_t per_voxel = attribute_wire_bytes(attributes);
  // Without attributes every brick costs the same: reserve for a chunk's worth up front.
  const size_t per_chunk = std::max<size_t>(1, max_chunk_bytes / kBrickWireBytes);
  v1::BrickChunk chunk;
  std::string* masks = nullptr;
  size_t in_chunk = 0, chunk_bytes = 0;
  size_t first_voxel = 0, voxel = 0;  // the chunk's voxels in the tile's numbering: [first, voxel)
  auto start = [&] {
    chunk.Clear();
    for (int32_t c : tile.tile) chunk.add_tile(c);
    const size_t expect = per_voxel == 0 ? std::min(per_chunk, tile.bricks.size()) : 0;
    chunk.mutable_brick_coords()->Reserve(int(3 * expect));
    masks = chunk.mutable_masks();
    masks->reserve(64 * expect);
    in_chunk = chunk_bytes = 0;
    first_voxel = voxel;
  };
  auto finish = [&] {
    if (per_voxel != 0)
      append_attributes(tile.attributes, attributes, first_voxel, voxel - first_voxel, &chunk);
    emit(std::move(chunk));
  };
  bool pending = false;  // a chunk with bricks is waiting to be emitted
  for (const Brick& b : tile.bricks) {
    const size_t voxels = per_voxel == 0 ? 0 : set_bits(b);
    const size_t brick_bytes = kBrickWireBytes + per_voxel * voxels;
    if (pending &&
        (per_voxel == 0 ? in_chunk == per_chunk : chunk_bytes + brick_bytes > max_chunk_bytes)) {
      finish();
      pending = false;
    }
    if (!pending) {
      start();
      pending = true;
    }
    chunk.add_brick_coords(b.coord.x);
    chunk.add_brick_coords(b.coord.y);
    chunk.add_brick_coords(b.coord.z);
    append_mask(b, masks);
    ++in_chunk;
    chunk_bytes += brick_bytes;
    voxel += voxels;
  }
  if (pending) {
    chunk.set_tile_done(true);
    finish();
  }
}

Status ChunkDecoder::add_attributes(const v1::BrickChunk& chunk, size_t voxels) {
  const AttributeSet& want = attributes_;
  auto check = [&](const std::string& bytes, bool wanted, size_t per, const char* name) {
    if (!wanted && !bytes.empty())
      return invalid(std::string("chunk.") + name + ": " + std::to_string(bytes.size()) +
                     " bytes, but the header does not list that attribute");
    if (wanted && bytes.size() != per * voxels)
      return invalid(std::string("chunk.") + name + ": " + std::to_string(bytes.size()) +
                     " bytes for " + std::to_string(voxels) + " set voxels (" +
                     std::to_string(per) + " per voxel)");
    return Status::Ok();
  };
  for (Status s : {check(chunk.colors(), want.color, 4, "colors"),
                   check(chunk.materials(), want.material, 4, "materials"),
                   check(chunk.normals(), want.normal, 12, "normals"),
                   check(chunk.geometries(), want.primitive, 4, "geometries"),
                   check(chunk.primitives(), want.primitive, 4, "primitives")})
    if (!s.ok()) return s;
  TileAttributes& a = open_->attributes;
  if (want.color) read_words(chunk.colors(), &a.color);
  if (want.material) read_words(chunk.materials(), &a.material);
  if (want.normal) read_words(chunk.normals(), &a.normal);
  if (want.primitive) {
    read_words(chunk.geometries(), &a.geometry);
    read_words(chunk.primitives(), &a.primitive);
  }
  return Status::Ok();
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
  const Grid& grid = out_.grid();
  const unsigned char* bytes = reinterpret_cast<const unsigned char*>(chunk.masks().data());
  std::vector<Brick> bricks(n);
  size_t voxels = 0;
  for (size_t b = 0; b < n; ++b) {
    Brick& brick = bricks[b];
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
    voxels += set_bits(brick);
  }
  if (!open_) {
    open_.emplace();
    open_->tile = tile;
  }
  if (Status s = add_attributes(chunk, voxels); !s.ok()) return s;
  open_->bricks.insert(open_->bricks.end(), bricks.begin(), bricks.end());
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
