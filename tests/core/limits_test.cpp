// The 3D engine's limits and cost: jobs too big for the memory budget are refused before they
// allocate, a primitive's work is proportional to what it really meets, instances are counted
// per placement, and mixed-dimension scenes stream.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "support/test_meshes.h"
#include "support/voxelize_helpers.h"
#include "topovox/voxelize.h"

namespace topovox {
namespace {

// A sink that only counts what it receives (keeps nothing).
class CountingSink final : public VoxelSink {
 public:
  void consume(TileBricks&&) override { ++tiles; }
  bool keeps_bricks() const override { return false; }
  size_t tiles = 0;
};

// Runs voxelize expecting it to throw `code`; returns the message.
std::string expect_refused(const Scene& scene, const Grid& grid, const VoxelizeOptions& o,
                           StatusCode code) {
  CountingSink sink;
  try {
    voxelize(scene, grid, o, sink);
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), code) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "the job was not refused";
  return {};
}

Scene scene_of(Mesh m) {
  Scene s;
  s.meshes.push_back(std::move(m));
  return s;
}

// The triangle: diagonal, across the whole grid.
Mesh diagonal_triangle() {
  return test::make_triangle({0, 0, 0}, {1, 1, 0}, {0, 1, 1});
}

Grid grid_at(const Scene& s, int64_t resolution) {
  GridSpec spec;
  spec.resolution = resolution;
  return make_grid(spec, scene_bounds(s));
}

// Resolution 16382 with 8-voxel tiles: the triangle's bounds hold 2^33 tiles, more than 32 bits
// count (this crashed in the binning). Now it is binned only into the ~3.6 M tiles it crosses,
// which a small budget cannot hold: refused by the budget before the pairs are allocated.
TEST(Binning, HugeTriangleIsRefusedBeforeAllocating) {
  const Scene s = scene_of(diagonal_triangle());
  VoxelizeOptions o;
  o.tile_size = 8;
  o.threads = 2;
  o.memory_budget = uint64_t{4} << 20;
  const std::string msg = expect_refused(s, grid_at(s, 16382), o, StatusCode::kResourceExhausted);
  EXPECT_NE(msg.find("memory_budget"), std::string::npos) << msg;
}

// The same at the largest resolution, and an explicit grid of huge dims with a tiny voxel size:
// refused by the budget, never allocated (these segfaulted after allocating gigabytes).
TEST(Binning, HugeGridsAreRefusedByTheBudgetBeforeAllocating) {
  const Scene s = scene_of(diagonal_triangle());
  VoxelizeOptions o;
  o.threads = 2;
  o.memory_budget = uint64_t{64} << 20;
  Grid explicit_grid;
  explicit_grid.origin = {-1e-6, -1e-6, -1e-6};
  explicit_grid.voxel_size = 1e-6;
  explicit_grid.dims = {kMaxGridDim, kMaxGridDim, kMaxGridDim};
  for (const Grid& g : {grid_at(s, 1048574), explicit_grid}) {
    for (int tile : {8, 128, 1024}) {
      o.tile_size = tile;
      const std::string msg = expect_refused(s, g, o, StatusCode::kResourceExhausted);
      EXPECT_NE(msg.find("memory_budget"), std::string::npos) << tile << ": " << msg;
    }
  }
}

// A diagonal triangle goes only into the tiles it crosses: about (n/tile)^2 of them, not the
// (n/tile)^3 of its bounds. Its voxels are those of the same job with big tiles.
TEST(Binning, BigTriangleCostsTheTilesItCrossesNotItsBounds) {
  const Scene s = scene_of(diagonal_triangle());
  const Grid g = grid_at(s, 256);
  VoxelizeOptions o;
  o.tile_size = 8;
  o.threads = 2;
  VoxelizeStats st;
  const VoxelSet small_tiles = voxelize(s, g, o, &st);
  const uint64_t across = uint64_t(g.dims[0] + 7) / 8;  // tiles per axis
  EXPECT_LT(st.tiles, 3 * across * across) << "of " << across * across * across << " in the bounds";
  o.tile_size = 128;
  EXPECT_TRUE(small_tiles.sorted_bricks() == voxelize(s, g, o).sorted_bricks());
}

// Instances are counted once per placement, at what their lattice copies really take (double
// and float coordinates, indices), before any work: 200 k placements of one triangle need about
// 24 MiB of lattice geometry, which a 16 MiB budget refuses before expanding them.
TEST(Instances, ExpandedCostIsCountedAgainstTheBudgetBeforeWork) {
  Scene s;
  s.prototypes.push_back(diagonal_triangle());
  for (int i = 0; i < 200000; ++i) {
    Instance inst;
    inst.transform = Affine::translation({double(i % 50), double(i / 50 % 50), double(i / 2500)});
    s.instances.push_back(inst);
  }
  const Grid g = grid_at(s, 64);
  VoxelizeOptions o;
  o.threads = 2;
  o.memory_budget = uint64_t{16} << 20;
  const std::string msg = expect_refused(s, g, o, StatusCode::kResourceExhausted);
  EXPECT_NE(msg.find("memory_budget"), std::string::npos) << msg;
  o.memory_budget = uint64_t{256} << 20;
  CountingSink sink;
  voxelize(s, g, o, sink);
  EXPECT_GT(sink.tiles, 0u);
}

// Primitives are named by 32-bit indices: instances that would expand past 2^32 primitives are
// refused (naming the geometry) before anything is expanded.
TEST(Instances, ExpansionPastThirtyTwoBitIndicesIsRefused) {
  Scene s;
  s.prototypes.push_back(test::make_sphere(0.5, {0, 0, 0}, 256, 128));  // ~65 k triangles
  s.instances.resize(70000);                                            // 4.6 G triangles
  VoxelizeOptions o;
  o.threads = 2;
  o.memory_budget = ~uint64_t{0};
  const std::string msg = expect_refused(s, test::unit_grid(16), o, StatusCode::kResourceExhausted);
  EXPECT_NE(msg.find("geometry"), std::string::npos) << msg;
}

// A job cancelled before it starts does none of its setup (lattice expansion, binning, BVH):
// it throws kCancelled whatever engine it would run.
TEST(Cancellation, CancelledJobStopsInEveryEngineSetup) {
  Scene s;
  s.prototypes.push_back(test::make_sphere(0.5, {0, 0, 0}));
  s.instances.resize(20000);
  CancelToken token;
  token.cancel();
  for (EngineKind e : {EngineKind::kEmbree, EngineKind::kProjection}) {
    VoxelizeOptions o;
    o.threads = 2;
    o.engine = e;
    o.cancel = &token;
    expect_refused(s, test::unit_grid(64), o, StatusCode::kCancelled);
  }
}

// The Embree engine on a mesh with one vertex far out (1e12 voxels): its triangles cross every
// tile's lines. A sink that cancels at its first tile stops the job: only the tiles already in
// flight still arrive.
TEST(Cancellation, EmbreeJobWithAFarVertexStopsAtCancellation) {
  Mesh m = test::make_sphere(20, {32, 32, 32}, 24, 12);
  m.positions[0] = 1e12f;
  test::CancelAtFirstTileSink sink;
  VoxelizeOptions o;
  o.engine = EngineKind::kEmbree;
  o.threads = 2;
  o.tile_size = 16;
  o.cancel = &sink.token;
  try {
    voxelize(scene_of(m), test::unit_grid(64), o, sink);
    ADD_FAILURE() << "the cancelled job finished";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kCancelled) << e.what();
  }
  EXPECT_LE(sink.received, size_t(1 + 2 * o.threads));
}

// The crosshair projection on a triangle of normal (1, 1, 1) / sqrt 3 across the grid: each
// tile tries only the lines near its own part of the triangle, so the lines tried stay within a
// small multiple of the lines the triangle crosses (3 per voxel it marks, roughly), not the
// tiles of its bounds times their lines.
TEST(Projection, SpaceDiagonalTriangleTriesOnlyTheLinesItCrosses) {
  const double n = 300;
  const Scene s = scene_of(test::make_triangle({n, 0, 0}, {0, n, 0}, {0, 0, n}));
  const Grid g = test::unit_grid(int64_t(n) + 2);
  VoxelizeOptions o;
  o.engine = EngineKind::kProjection;
  o.threads = 2;
  o.tile_size = 32;
  VoxelizeStats st;
  const VoxelSet v = voxelize(s, g, o, &st);
  ASSERT_GT(st.voxels, 0u);
  EXPECT_LT(st.lines, 8 * st.voxels) << st.voxels << " voxels";
  // The same voxels as the Embree engine.
  o.engine = EngineKind::kEmbree;
  EXPECT_TRUE(v.sorted_bricks() == voxelize(s, g, o).sorted_bricks());
}

// A mesh plus a curve (two passes of different dimension) is one tile stream: the first tile
// arrives while most of the job's tiles are still to do.
TEST(MixedDimensions, FirstTileArrivesBeforeMostOfTheWork) {
  Scene s = scene_of(test::make_sphere(1, {0, 0, 0}));
  Curves c;
  c.basis = Curves::Basis::kLinear;
  c.points = {-1.2f, -1.2f, -1.2f, 0, 1.2f, 1.2f, 1.2f, 0};
  c.segments = {0};
  c.dimension = Dimension::kCurve;
  s.curves.push_back(c);
  const Grid g = grid_at(s, 128);
  struct FirstTileSink final : VoxelSink {
    double progress = 0, progress_at_first = -1;
    size_t tiles = 0;
    void consume(TileBricks&&) override {
      if (tiles++ == 0) progress_at_first = progress;
    }
    bool keeps_bricks() const override { return false; }
  } sink;
  VoxelizeOptions o;
  o.threads = 2;
  o.tile_size = 16;
  o.progress = [&](double f) { sink.progress = f; };
  const VoxelizeStats st = voxelize(s, g, o, sink);
  ASSERT_FALSE(st.dimensions.empty());
  ASSERT_GT(sink.tiles, 20u);
  EXPECT_LT(sink.progress_at_first, 0.5) << "of " << sink.tiles << " tiles";
}

}  // namespace
// Geometry 1e24 voxels from the grid (the fuzzer's huge vertices) made the engines convert
// out-of-range doubles to 64-bit indices (undefined behaviour). Past 2^40 voxels it is refused,
// naming the kind of geometry, on every engine; within it a far vertex still voxelizes.
TEST(Limits, GeometryFarFromTheGridIsRefusedNamingItsKind) {
  const Grid g = test::unit_grid(16);
  for (const EngineKind e : {EngineKind::kEmbree, EngineKind::kProjection}) {
    VoxelizeOptions o;
    o.engine = e;
    Mesh far = test::make_triangle({1, 1, 1}, {14, 2, 3}, {3, 14, 12});
    far.positions[3] = 1e24f;
    const std::string m = expect_refused(scene_of(far), g, o, StatusCode::kInvalidArgument);
    EXPECT_NE(m.find("meshes"), std::string::npos) << m;
    EXPECT_NE(m.find("2^40"), std::string::npos) << m;

    Scene sphere;
    Analytic a;
    a.transform = Affine::translation({1e20, 0, 0});
    sphere.analytic.push_back(a);
    const std::string ms = expect_refused(sphere, g, o, StatusCode::kInvalidArgument);
    EXPECT_NE(ms.find("analytic"), std::string::npos) << ms;

    // 2^39 voxels out is within the limit: the triangle's part inside the grid is voxelized.
    Mesh near = test::make_triangle({1, 1, 1}, {14, 2, 3}, {3, 14, 12});
    near.positions[3] = 549755813888.0f;
    o.threads = 2;
    CountingSink sink;
    EXPECT_NO_THROW(voxelize(scene_of(near), g, o, sink)) << engine_name(e);
    EXPECT_GT(sink.tiles, 0u) << engine_name(e);
  }
  Scene curve;
  Curves c;
  c.basis = Curves::Basis::kLinear;
  c.points = {1, 1, 1, 0, 1e30f, 2, 2, 0};
  c.segments = {0};
  curve.curves.push_back(c);
  const std::string mc =
      expect_refused(curve, test::unit_grid(16), VoxelizeOptions{}, StatusCode::kInvalidArgument);
  EXPECT_NE(mc.find("curves"), std::string::npos) << mc;
}

}  // namespace topovox
