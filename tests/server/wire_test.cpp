// The wire format in C++: chunks round-trip tile by tile within their byte bound, the decoder
// refuses malformed chunks, the scene gate names fields, transforms, content hashes.
#include <gtest/gtest.h>

#include "attribute_values.h"
#include "support/test_meshes.h"
#include "topovox/wire/chunks.h"
#include "topovox/wire/content_hash.h"
#include "topovox/wire/raster.h"
#include "topovox/wire/scene.h"

namespace topovox {
namespace {

VoxelSet bunny_result(int tile) {
  return test::bunny_voxels(tile, 120);
}

TEST(Chunks, RoundTripTileByTileWithinTheirByteBound) {
  const VoxelSet set = bunny_result(32);
  for (size_t bound : {size_t(1), size_t(76), size_t(1000), size_t(1) << 20}) {
    VoxelSet back(set.grid());
    wire::ChunkDecoder decoder(back);
    size_t chunks = 0;
    for (const TileBricks& t : set.tiles())
      wire::encode_tile(t, bound, [&](v1::BrickChunk&& c) {
        ++chunks;
        const size_t payload = c.masks().size() + 4 * size_t(c.brick_coords_size());
        EXPECT_LE(payload, std::max(bound, wire::kBrickWireBytes));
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
  wire::encode_tile(tile, 1 << 10, [&](v1::BrickChunk&& c) { chunk = std::move(c); });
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
  wire::ChunkDecoder decoder(out);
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
  v1::Scene scene = wire::scene_to_proto({box, box});
  // Second mesh: x' = 2x + 10.
  v1::Transform* t = scene.mutable_meshes(1)->mutable_transform();
  for (double v : {2.0, 0.0, 0.0, 10.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0}) t->add_m(v);
  wire::SceneData data;
  ASSERT_TRUE(wire::scene_from_proto(scene, 1000, &data).ok());
  EXPECT_EQ(data.primitives, 24u);
  const Box3d b = wire::scene_bounds(data.scene.meshes);
  EXPECT_EQ(b.hi.x, 12.0);
  EXPECT_EQ(b.lo.x, 0.0);
  EXPECT_EQ(data.scene.meshes[0].positions, box.positions)
      << "identity must keep positions bit for bit";

  scene.mutable_meshes(1)->mutable_transform()->set_m(5, std::numeric_limits<double>::infinity());
  Status s = wire::scene_from_proto(scene, 1000, &data);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("scene.meshes[1].transform.m[5]"), std::string::npos) << s.message();
  s = wire::scene_from_proto(scene, 23, &data);
  EXPECT_EQ(s.code(), StatusCode::kResourceExhausted) << s.message();
}

TEST(SceneGate, EveryKindRoundTripsBitForBitThroughTheWire) {
  // Every analytic kind, curve basis, boundary rule and dimension: to_proto then the gate gives
  // back the same geometry (an enum mapped off by one, or a dropped array, shows here).
  Scene scene;
  Mesh mesh = test::make_box({0, 0, 0}, {1, 1, 1});
  for (Dimension d : {Dimension::kAuto, Dimension::kCurve, Dimension::kSurface}) {
    mesh.dimension = d;
    scene.meshes.push_back(mesh);
  }
  for (int k = 0; k < 8; ++k) {
    Analytic a;
    a.kind = Analytic::Kind(k);
    a.a = 1.25 + k, a.b = 0.5 + 0.1 * k, a.c = 0.75;
    a.transform = Affine::scaling({1, 2, 0.5}).then(Affine::translation({0.1 * k, -3, 1e-7}));
    a.transform.m[1] = 0.3;  // a shear
    scene.analytic.push_back(a);
  }
  for (int b = 0; b < 5; ++b) {
    Curves c;
    c.basis = Curves::Basis(b);
    c.dimension = Dimension(b % 3);
    for (int i = 0; i < 6; ++i)
      c.points.insert(c.points.end(),
                      {0.1f * float(i), float(i * i) / 7, -float(i), 0.01f * float(b)});
    if (c.basis == Curves::Basis::kHermite)
      for (int i = 0; i < 6; ++i) c.tangents.insert(c.tangents.end(), {1, 0.5f, float(i), 0});
    c.segments = {0, 1, 2};
    scene.curves.push_back(c);
  }
  for (int b = 0; b < 5; ++b) {
    SubdivisionMesh m;
    m.positions = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0.5f, 0.5f, 1};
    m.face_sizes = {4, 3, 3, 3, 3};
    m.indices = {0, 1, 2, 3, 0, 1, 4, 1, 2, 4, 2, 3, 4, 3, 0, 4};
    m.crease_edges = {0, 1, 2, 3};
    m.crease_weights = {std::numeric_limits<float>::infinity(), 1.5f};
    m.crease_vertices = {4};
    m.vertex_crease_weights = {2};
    m.boundary = SubdivisionMesh::Boundary(b);
    m.level_per_voxel = 0.5f + float(b);
    scene.subdivision.push_back(m);
  }
  ASSERT_TRUE(validate(scene).ok());
  const v1::Scene wire = wire::to_proto(scene);
  v1::Scene parsed;
  ASSERT_TRUE(parsed.ParseFromString(wire.SerializeAsString()));
  wire::SceneData data;
  const Status s = wire::scene_from_proto(parsed, 1000, &data);
  ASSERT_TRUE(s.ok()) << s.message();
  const Scene& got = data.scene;
  ASSERT_EQ(got.meshes.size(), scene.meshes.size());
  for (size_t i = 0; i < scene.meshes.size(); ++i) {
    EXPECT_EQ(got.meshes[i].positions, scene.meshes[i].positions);
    EXPECT_EQ(got.meshes[i].triangles, scene.meshes[i].triangles);
    EXPECT_EQ(got.meshes[i].dimension, scene.meshes[i].dimension) << i;
  }
  ASSERT_EQ(got.analytic.size(), scene.analytic.size());
  for (size_t i = 0; i < scene.analytic.size(); ++i) {
    EXPECT_EQ(got.analytic[i].kind, scene.analytic[i].kind) << i;
    EXPECT_EQ(got.analytic[i].a, scene.analytic[i].a);
    EXPECT_EQ(got.analytic[i].b, scene.analytic[i].b);
    EXPECT_EQ(got.analytic[i].c, scene.analytic[i].c);
    EXPECT_EQ(got.analytic[i].transform.m, scene.analytic[i].transform.m);
  }
  ASSERT_EQ(got.curves.size(), scene.curves.size());
  for (size_t i = 0; i < scene.curves.size(); ++i) {
    EXPECT_EQ(got.curves[i].basis, scene.curves[i].basis) << i;
    EXPECT_EQ(got.curves[i].dimension, scene.curves[i].dimension) << i;
    EXPECT_EQ(got.curves[i].points, scene.curves[i].points);
    EXPECT_EQ(got.curves[i].tangents, scene.curves[i].tangents);
    EXPECT_EQ(got.curves[i].segments, scene.curves[i].segments);
  }
  ASSERT_EQ(got.subdivision.size(), scene.subdivision.size());
  for (size_t i = 0; i < scene.subdivision.size(); ++i) {
    const SubdivisionMesh &a = got.subdivision[i], &b = scene.subdivision[i];
    EXPECT_EQ(a.boundary, b.boundary) << i;
    EXPECT_EQ(a.level_per_voxel, b.level_per_voxel);
    EXPECT_EQ(a.positions, b.positions);
    EXPECT_EQ(a.face_sizes, b.face_sizes);
    EXPECT_EQ(a.indices, b.indices);
    EXPECT_EQ(a.crease_edges, b.crease_edges);
    EXPECT_EQ(a.crease_weights, b.crease_weights);
    EXPECT_EQ(a.crease_vertices, b.crease_vertices);
    EXPECT_EQ(a.vertex_crease_weights, b.vertex_crease_weights);
  }
  EXPECT_EQ(data.primitives, 3 * 12 + 8 + 5 * 3 + 5 * 5u);
  // An absent level_per_voxel is 1; the smooth boundary is the wire's default (0).
  v1::Scene bare = wire;
  bare.clear_meshes();
  bare.clear_analytic();
  bare.clear_curves();
  bare.mutable_subdivision_surfaces(0)->clear_level_per_voxel();
  bare.mutable_subdivision_surfaces(0)->clear_boundary();
  ASSERT_TRUE(wire::scene_from_proto(bare, 1000, &data).ok());
  EXPECT_EQ(data.scene.subdivision[0].level_per_voxel, 1.0f);
  EXPECT_EQ(data.scene.subdivision[0].boundary, SubdivisionMesh::Boundary::kSmooth);
  // User primitives have no wire form.
  Scene user;
  user.primitives.push_back(make_primitive(scene.analytic[0]));
  EXPECT_THROW(wire::to_proto(user), Error);
}

TEST(RasterGate, PackedPathsRoundTripAndCountsAreCheckedFirst) {
  raster2d::RasterInput in;
  in.width = 100;
  in.height = 80;
  raster2d::Path p;
  raster2d::move_to(p, {1, 2});
  raster2d::line_to(p, {50, 3});
  raster2d::quad_to(p, {60, 40}, {20, 70});
  raster2d::cubic_to(p, {10, 60}, {5, 30}, {1.5, 2.5});
  raster2d::arc_to(p, {50, 40}, 20, 10, 0.3, 0, 4);
  raster2d::close_contour(p);
  raster2d::move_to(p, {70, 70});
  raster2d::line_to(p, {90, 75});
  p.fill = true;
  p.fill_rule = raster2d::FillRule::kEvenOdd;
  p.stroke_width = 2.5;
  p.cap = raster2d::LineCap::kSquare;
  in.paths.push_back(p);
  const v1::RasterizeRequest wire = wire::raster_to_proto(in);
  wire::RasterJob job;
  ASSERT_TRUE(wire::raster_from_proto(wire, {}, &job).ok());
  ASSERT_EQ(job.input.paths.size(), 1u);
  const raster2d::Path& q = job.input.paths[0];
  ASSERT_EQ(q.contours.size(), p.contours.size());
  for (size_t c = 0; c < p.contours.size(); ++c) {
    EXPECT_EQ(q.contours[c].closed, p.contours[c].closed);
    ASSERT_EQ(q.contours[c].segments.size(), p.contours[c].segments.size());
    for (size_t k = 0; k < p.contours[c].segments.size(); ++k) {
      const raster2d::Segment &a = q.contours[c].segments[k], &b = p.contours[c].segments[k];
      EXPECT_EQ(a.kind, b.kind);
      EXPECT_EQ(a.weight, b.weight);
      const int n = b.kind == raster2d::SegmentKind::kLine    ? 2
                    : b.kind == raster2d::SegmentKind::kCubic ? 4
                                                              : 3;
      for (int i = 0; i < n; ++i) {
        EXPECT_EQ(a.p[size_t(i)].x, b.p[size_t(i)].x) << c << " " << k << " " << i;
        EXPECT_EQ(a.p[size_t(i)].y, b.p[size_t(i)].y) << c << " " << k << " " << i;
      }
    }
  }
  EXPECT_EQ(q.fill, p.fill);
  EXPECT_EQ(q.fill_rule, p.fill_rule);
  EXPECT_EQ(q.stroke_width, p.stroke_width);
  EXPECT_EQ(q.cap, p.cap);
  // Segment counts against the limit before any path is converted.
  wire::RasterLimits tight;
  tight.max_segments = 3;
  const Status s = wire::raster_from_proto(wire, tight, &job);
  EXPECT_EQ(s.code(), StatusCode::kResourceExhausted) << s.message();
  EXPECT_NE(s.message().find("--max-raster-segments"), std::string::npos) << s.message();
}

TEST(ContentHash, IsSha256OfTheBytes) {
  EXPECT_EQ(wire::content_hash("abc"),
            "sha256:ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

}  // namespace
}  // namespace topovox
