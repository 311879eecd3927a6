// The wire format in C++: chunks round-trip tile by tile within their byte bound, the decoder
// refuses malformed chunks, the scene gate names fields, transforms, content hashes.
#include "topovox/service/wire.h"

#include <gtest/gtest.h>

#include "support/test_meshes.h"

namespace topovox {
namespace {

VoxelSet bunny_result(int tile) {
  const Mesh bunny = test::load_cgal_mesh("bunny00");
  VoxelizeOptions o;
  o.threads = 2;
  o.tile_size = tile;
  return voxelize({bunny}, test::grid_for(bunny, 120), o);
}

TEST(Chunks, RoundTripTileByTileWithinTheirByteBound) {
  const VoxelSet set = bunny_result(32);
  for (size_t bound : {size_t(1), size_t(76), size_t(1000), size_t(1) << 20}) {
    VoxelSet back(set.grid());
    service::ChunkDecoder decoder(back);
    size_t chunks = 0;
    for (const TileBricks& t : set.tiles())
      service::encode_tile(t, bound, [&](v1::BrickChunk&& c) {
        ++chunks;
        const size_t payload = c.masks().size() + 4 * size_t(c.brick_coords_size());
        EXPECT_LE(payload, std::max(bound, service::kBrickWireBytes));
        ASSERT_TRUE(decoder.add(c).ok());
      });
    ASSERT_TRUE(decoder.finish().ok());
    ASSERT_EQ(back.tiles().size(), set.tiles().size());
    for (size_t i = 0; i < set.tiles().size(); ++i) {
      EXPECT_EQ(back.tiles()[i].tile, set.tiles()[i].tile);
      EXPECT_EQ(back.tiles()[i].bricks, set.tiles()[i].bricks);
    }
    if (bound <= 76) {
      EXPECT_EQ(chunks, set.brick_count());
    }
  }
}

TEST(Chunks, MaskBytesAreLittleEndianWordsOfLocalZ) {
  TileBricks tile;
  Brick b;
  b.coord = {1, 2, 3};
  b.set(3, 5, 6);  // word 6, bit 3 + 8 * 5 = 43
  tile.bricks.push_back(b);
  v1::BrickChunk chunk;
  service::encode_tile(tile, 1 << 10, [&](v1::BrickChunk&& c) { chunk = std::move(c); });
  ASSERT_EQ(chunk.masks().size(), 64u);
  for (size_t i = 0; i < 64; ++i)
    EXPECT_EQ(uint8_t(chunk.masks()[i]), i == 6 * 8 + 43 / 8 ? uint8_t(1u << (43 % 8)) : 0) << i;
  EXPECT_EQ(chunk.brick_coords(0), 1);
  EXPECT_EQ(chunk.brick_coords(2), 3);
  EXPECT_TRUE(chunk.tile_done());
}

TEST(Chunks, DecoderRefusesMalformedChunksNamingTheField) {
  Grid grid;
  grid.dims = {64, 64, 64};
  VoxelSet out(grid);
  service::ChunkDecoder decoder(out);
  v1::BrickChunk c;
  EXPECT_NE(decoder.add(c).message().find("chunk.tile"), std::string::npos);
  for (int i = 0; i < 3; ++i) c.add_tile(0);
  c.add_brick_coords(0);
  EXPECT_NE(decoder.add(c).message().find("chunk.brick_coords"), std::string::npos);
  c.add_brick_coords(0);
  c.add_brick_coords(9);  // brick z 9 covers voxels 72..79, outside 64
  c.set_masks(std::string(64, '\1'));
  EXPECT_NE(decoder.add(c).message().find("outside the grid"), std::string::npos);
  c.set_brick_coords(2, 7);
  c.set_masks(std::string(63, '\1'));
  EXPECT_NE(decoder.add(c).message().find("chunk.masks"), std::string::npos);
  c.set_masks(std::string(64, '\1'));
  ASSERT_TRUE(decoder.add(c).ok());  // tile (0,0,0) is open
  c.set_tile(0, 1);
  EXPECT_NE(decoder.add(c).message().find("before the previous one's tile_done"),
            std::string::npos);
  EXPECT_FALSE(decoder.finish().ok());
}

TEST(SceneGate, AppliesTransformsAndNamesTheMeshOfABadField) {
  Mesh box = test::make_box({0, 0, 0}, {1, 1, 1});
  v1::Scene scene = service::scene_to_proto({box, box});
  // Second mesh: x' = 2x + 10.
  v1::Transform* t = scene.mutable_meshes(1)->mutable_transform();
  for (double v : {2.0, 0.0, 0.0, 10.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0}) t->add_m(v);
  service::SceneData data;
  ASSERT_TRUE(service::scene_from_proto(scene, 1000, &data).ok());
  EXPECT_EQ(data.primitives, 24u);
  const Box3d b = service::scene_bounds(data.scene.meshes);
  EXPECT_EQ(b.hi.x, 12.0);
  EXPECT_EQ(b.lo.x, 0.0);
  EXPECT_EQ(data.scene.meshes[0].positions, box.positions)
      << "identity must keep positions bit for bit";

  scene.mutable_meshes(1)->mutable_transform()->set_m(5, std::numeric_limits<double>::infinity());
  Status s = service::scene_from_proto(scene, 1000, &data);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("scene.meshes[1].transform.m[5]"), std::string::npos) << s.message();
  s = service::scene_from_proto(scene, 23, &data);
  EXPECT_EQ(s.code(), StatusCode::kResourceExhausted) << s.message();
}

TEST(ContentHash, IsSha256OfTheBytes) {
  EXPECT_EQ(service::content_hash("abc"),
            "sha256:ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

}  // namespace
}  // namespace topovox
