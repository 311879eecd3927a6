// Attributes on the wire without a server: chunks carry each set voxel's values in the documented
// little-endian layout and decode back into the same TileAttributes; requests and headers name
// the attributes; the scene gate converts materials, uvs, colours and material indices and
// refuses bad ones naming the field, sizing inline textures before they are decoded.
#include <gtest/gtest.h>

#include <bit>
#include <cstring>
#include <limits>

#include "attribute_values.h"
#include "support/test_meshes.h"
#include "topovox/wire/chunks.h"
#include "topovox/wire/job.h"
#include "topovox/wire/scene.h"
#include "topovox/wire/voxelize_stream.h"

namespace topovox {
namespace {

using test::color_of;
using test::fill_attributes;
using test::geometry_of;
using test::material_of;
using test::normal_of;
using test::primitive_of;

uint32_t le32(const std::string& bytes, size_t at) {
  uint32_t w = 0;
  for (size_t k = 0; k < 4; ++k) w |= uint32_t(uint8_t(bytes[at + k])) << (8 * k);
  return w;
}

// Reads one chunk as a client without our code would, from the proto's layout comment alone, and
// checks every voxel's values against the functions above.
void expect_chunk_layout(const v1::BrickChunk& c, const AttributeSet& want) {
  size_t v = 0;
  for (int b = 0; b < c.brick_coords_size() / 3; ++b)
    for (size_t lz = 0; lz < 8; ++lz) {
      uint64_t word = 0;
      for (size_t k = 0; k < 8; ++k)
        word |= uint64_t(uint8_t(c.masks()[size_t(64 * b) + 8 * lz + k])) << (8 * k);
      for (int bit = 0; bit < 64; ++bit) {
        if (!((word >> bit) & 1)) continue;
        const int64_t i = 8 * c.brick_coords(3 * b) + (bit & 7),
                      j = 8 * c.brick_coords(3 * b + 1) + (bit >> 3),
                      k = 8 * c.brick_coords(3 * b + 2) + int64_t(lz);
        if (want.color) {
          const uint32_t rgba = color_of(i, j, k);
          for (size_t ch = 0; ch < 4; ++ch)
            ASSERT_EQ(uint8_t(c.colors()[4 * v + ch]), uint8_t(rgba >> (8 * ch))) << "R,G,B,A";
        }
        if (want.material) {
          ASSERT_EQ(le32(c.materials(), 4 * v), material_of(i, j, k));
        }
        if (want.normal) {
          for (size_t a = 0; a < 3; ++a)
            ASSERT_EQ(std::bit_cast<float>(le32(c.normals(), 12 * v + 4 * a)),
                      normal_of(i, j, k)[a]);
        }
        if (want.primitive) {
          ASSERT_EQ(le32(c.geometries(), 4 * v), geometry_of(i, j, k));
          ASSERT_EQ(le32(c.primitives(), 4 * v), primitive_of(i, j, k));
        }
        ++v;
      }
    }
  EXPECT_EQ(c.colors().size(), want.color ? 4 * v : 0);
  EXPECT_EQ(c.normals().size(), want.normal ? 12 * v : 0);
  EXPECT_EQ(c.primitives().size(), want.primitive ? 4 * v : 0);
}

VoxelSet bunny_result(int tile) {
  return test::bunny_voxels(tile, 64);
}

AttributeSet all_attributes() {
  return {true, true, true, true};
}

TEST(AttributeChunks, EveryAttributeSubsetRoundTripsInTheDocumentedLayoutWithinTheByteBound) {
  const VoxelSet plain = bunny_result(16);
  const std::vector<AttributeSet> subsets = {all_attributes(),
                                             {true, false, false, false},
                                             {false, true, false, true},
                                             {false, false, true, false}};
  for (const AttributeSet& want : subsets) {
    VoxelSet set = plain;
    fill_attributes(set, want);
    for (size_t bound : {size_t(1), size_t(2000), size_t(1) << 20}) {
      VoxelSet back(set.grid());
      wire::ChunkDecoder decoder(back, want);
      for (const TileBricks& t : set.tiles())
        wire::encode_tile(t, bound, want, [&](v1::BrickChunk&& c) {
          expect_chunk_layout(c, want);
          // Over the bound only when one brick alone is bigger.
          if (c.brick_coords_size() > 3) {
            EXPECT_LE(wire::chunk_payload_bytes(c), bound);
          }
          ASSERT_TRUE(decoder.add(c).ok());
        });
      ASSERT_TRUE(decoder.finish().ok());
      ASSERT_EQ(back.tiles().size(), set.tiles().size());
      for (size_t i = 0; i < set.tiles().size(); ++i) {
        const TileBricks &a = set.tiles()[i], &b = back.tiles()[i];
        ASSERT_EQ(a.bricks, b.bricks);
        ASSERT_EQ(a.attributes.color, b.attributes.color) << attributes_name(want) << " " << bound;
        ASSERT_EQ(a.attributes.material, b.attributes.material);
        ASSERT_EQ(a.attributes.normal, b.attributes.normal);
        ASSERT_EQ(a.attributes.geometry, b.attributes.geometry);
        ASSERT_EQ(a.attributes.primitive, b.attributes.primitive);
      }
    }
  }
}

TEST(AttributeChunks, WithoutAttributesTheChunksAreThoseOfTheOneBitPath) {
  VoxelSet set = bunny_result(32);
  VoxelSet with = set;
  fill_attributes(with, all_attributes());  // arrays present but not asked for: not sent
  for (size_t bound : {size_t(76), size_t(5000)})
    for (size_t t = 0; t < set.tiles().size(); ++t) {
      std::vector<std::string> plain, asked_none;
      wire::encode_tile(set.tiles()[t], bound,
                        [&](v1::BrickChunk&& c) { plain.push_back(c.SerializeAsString()); });
      wire::encode_tile(with.tiles()[t], bound, AttributeSet{},
                        [&](v1::BrickChunk&& c) { asked_none.push_back(c.SerializeAsString()); });
      ASSERT_EQ(plain, asked_none);
      // The one-bit split: floor(bound / 76) bricks a chunk.
      const size_t per = std::max<size_t>(1, bound / wire::kBrickWireBytes);
      EXPECT_EQ(plain.size(), (set.tiles()[t].bricks.size() + per - 1) / per);
    }
}

TEST(AttributeChunks, DecoderRefusesAttributeArraysOfTheWrongSizeNamingTheField) {
  Grid grid;
  grid.dims = {64, 64, 64};
  TileBricks tile;
  Brick b;
  b.set(1, 2, 3);
  b.set(4, 5, 6);
  tile.bricks.push_back(b);
  tile.attributes.color = {1, 2};
  tile.attributes.normal = {0, 0, 1, 0, 1, 0};
  const AttributeSet want{true, false, true, false};
  v1::BrickChunk good;
  wire::encode_tile(tile, 1 << 16, want, [&](v1::BrickChunk&& c) { good = std::move(c); });
  auto refusal = [&](const v1::BrickChunk& c, const AttributeSet& expect) {
    VoxelSet out(grid);
    wire::ChunkDecoder decoder(out, expect);
    const Status s = decoder.add(c);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
    return s.message();
  };
  v1::BrickChunk c = good;
  c.mutable_colors()->pop_back();
  EXPECT_NE(refusal(c, want).find("chunk.colors: 7 bytes for 2 set voxels"), std::string::npos);
  c = good;
  c.mutable_normals()->append(12, '\0');
  EXPECT_NE(refusal(c, want).find("chunk.normals: 36 bytes"), std::string::npos);
  c = good;
  EXPECT_NE(refusal(c, {true, false, false, false}).find("chunk.normals"), std::string::npos)
      << "an array the header does not list";
  c.set_materials("abcd");
  EXPECT_NE(refusal(c, want).find("chunk.materials"), std::string::npos);
  VoxelSet out(grid);
  wire::ChunkDecoder decoder(out, want);
  ASSERT_TRUE(decoder.add(good).ok());
  ASSERT_TRUE(decoder.finish().ok());
  EXPECT_EQ(out.tiles()[0].attributes.color, tile.attributes.color);
}

TEST(AttributeChunks, EncoderRefusesATileWhoseArraysDoNotMatchItsVoxels) {
  TileBricks tile;
  Brick b;
  b.set(0, 0, 0);
  tile.bricks.push_back(b);
  tile.attributes.material = {1, 2};  // two values for one voxel
  try {
    wire::encode_tile(tile, 1 << 16, {false, true, false, false}, [](v1::BrickChunk&&) {});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.status().code(), StatusCode::kInternal);
    EXPECT_NE(std::string(e.what()).find("material has 2 values for 1 set voxels"),
              std::string::npos)
        << e.what();
  }
}

TEST(AttributeRequest, AttributesRoundTripThroughTheJobGateAndHeader) {
  GridSpec spec;
  spec.resolution = 16;
  VoxelizeOptions o;
  o.attributes = {false, true, true, true};
  v1::VoxelizeRequest r = wire::request_to_proto(spec, o);
  ASSERT_EQ(r.options().attributes_size(), 3);
  EXPECT_EQ(r.options().attributes(0), v1::ATTRIBUTE_MATERIAL);
  const Box3d bounds{{0, 0, 0}, {1, 1, 1}};
  wire::JobSpec job;
  ASSERT_TRUE(wire::job_from_proto(r, bounds, {}, &job).ok());
  EXPECT_EQ(job.options.attributes, o.attributes);

  // Any order is fine; the header lists them canonically and the reader expects those arrays.
  r.mutable_options()->clear_attributes();
  r.mutable_options()->add_attributes(v1::ATTRIBUTE_PRIMITIVE);
  r.mutable_options()->add_attributes(v1::ATTRIBUTE_COLOR);
  ASSERT_TRUE(wire::job_from_proto(r, bounds, {}, &job).ok());
  EXPECT_EQ(job.options.attributes, (AttributeSet{true, false, false, true}));
  google::protobuf::RepeatedField<int> listed;
  wire::attributes_to_proto(job.options.attributes, &listed);
  EXPECT_EQ(std::vector<int>(listed.begin(), listed.end()),
            (std::vector<int>{v1::ATTRIBUTE_COLOR, v1::ATTRIBUTE_PRIMITIVE}));

  // None asked: the one-bit request, no attributes field at all.
  EXPECT_EQ(wire::request_to_proto(spec, VoxelizeOptions{}).options().attributes_size(), 0);

  for (auto [values, text] :
       {std::pair{std::vector<int>{1, 1}, "options.attributes[1]: ATTRIBUTE_COLOR is repeated"},
        std::pair{std::vector<int>{0}, "options.attributes[0] = 0 is not a known attribute"},
        std::pair{std::vector<int>{2, 9}, "options.attributes[1] = 9 is not a known attribute"}}) {
    r.mutable_options()->clear_attributes();
    for (int v : values) r.mutable_options()->add_attributes(v1::Attribute(v));
    const Status s = wire::job_from_proto(r, bounds, {}, &job);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
    EXPECT_NE(s.message().find(text), std::string::npos) << s.message();
  }
}

TEST(AttributeRequest, StreamReaderDecodesTheArraysTheHeaderLists) {
  VoxelSet set = bunny_result(32);
  const AttributeSet want{true, false, false, true};
  fill_attributes(set, want);
  wire::VoxelizeStreamReader reader;
  v1::VoxelizeResponse m;
  *m.mutable_header()->mutable_grid() = wire::grid_to_proto(set.grid());
  wire::attributes_to_proto(want, m.mutable_header()->mutable_attributes());
  ASSERT_TRUE(reader.add(m).ok());
  for (const TileBricks& t : set.tiles())
    wire::encode_tile(t, 4096, want, [&](v1::BrickChunk&& c) {
      v1::VoxelizeResponse r;
      *r.mutable_chunk() = std::move(c);
      ASSERT_TRUE(reader.add(r).ok());
    });
  m.mutable_summary()->set_bricks(set.brick_count());
  ASSERT_TRUE(reader.add(m).ok());
  ASSERT_TRUE(reader.finish().ok()) << reader.error().message();
  const VoxelSet back = reader.take_voxels();
  ASSERT_EQ(back.tiles().size(), set.tiles().size());
  for (size_t i = 0; i < set.tiles().size(); ++i) {
    EXPECT_EQ(back.tiles()[i].attributes.color, set.tiles()[i].attributes.color);
    EXPECT_EQ(back.tiles()[i].attributes.primitive, set.tiles()[i].attributes.primitive);
    EXPECT_TRUE(back.tiles()[i].attributes.normal.empty());
  }

  // A client that asked for attributes refuses a header without them (an older server).
  wire::VoxelizeStreamReader asked;
  asked.expect_attributes({false, true, false, false});
  v1::VoxelizeResponse old_header;
  *old_header.mutable_header()->mutable_grid() = wire::grid_to_proto(set.grid());
  EXPECT_NE(
      asked.add(old_header)
          .message()
          .find("header.attributes: the stream carries \"none\" but \"material\" was asked for"),
      std::string::npos)
      << asked.error().message();

  wire::VoxelizeStreamReader bad;
  *m.mutable_header()->mutable_grid() = wire::grid_to_proto(set.grid());
  wire::attributes_to_proto(want, m.mutable_header()->mutable_attributes());
  m.mutable_header()->add_attributes(v1::Attribute(7));
  EXPECT_NE(bad.add(m).message().find("header.attributes[2] = 7"), std::string::npos);
}

}  // namespace
}  // namespace topovox
