// The Embree engine's per-tile BVHs (mesh-only passes cast with long rays) against its BVH of the
// whole scene (taken as soon as the pass holds anything but triangles and quads): the same
// voxels for every segment target, tile size and thread count, on posed meshes and on meshes
// whose vertices and edges lie exactly on lattice lines (where the ties are settled).
#include <gtest/gtest.h>

#include <map>
#include <random>

#include "support/test_meshes.h"
#include "support/voxelize_helpers.h"
#include "topovox/scene.h"
#include "topovox/voxelize.h"

namespace topovox {
namespace {

// The voxel set of a and b together, as sorted bricks.
std::vector<Brick> unite(const std::vector<Brick>& a, const std::vector<Brick>& b) {
  std::map<BrickCoord, Brick> all;
  for (const std::vector<Brick>* set : {&a, &b})
    for (const Brick& brick : *set) {
      Brick& into = all.try_emplace(brick.coord, Brick{brick.coord, {}}).first->second;
      for (size_t w = 0; w < into.mask.size(); ++w) into.mask[w] |= brick.mask[w];
    }
  std::vector<Brick> out;
  for (const auto& [coord, brick] : all) out.push_back(brick);
  return out;
}

// A sphere of radius 0.02 grid widths in the grid's far corner, away from the meshes: with it the
// pass is no longer mesh-only, so the engine casts into its BVH of the whole scene.
Analytic far_sphere(const Grid& g) {
  Analytic s;
  s.kind = Analytic::Kind::kSphere;
  const double width = g.voxel_size * double(g.dims[0]);
  s.a = 0.02 * width;
  s.transform = Affine::translation(
      {g.origin.x + 0.05 * width, g.origin.y + 0.05 * width, g.origin.z + 0.05 * width});
  return s;
}

// Voxels of `meshes` cast into per-tile BVHs equal those of the whole-scene BVH: the scene with
// the far sphere gives the meshes' voxels and the sphere's, nothing else.
void expect_tile_bvhs_match(const std::vector<Mesh>& meshes, const Grid& g, const char* what) {
  Scene with_sphere;
  with_sphere.meshes = meshes;
  with_sphere.analytic.push_back(far_sphere(g));
  Scene sphere_only;
  sphere_only.analytic.push_back(far_sphere(g));
  for (Target t : test::kSegmentTargets) {
    for (int tile : {8, 128}) {
      const test::RunOptions run{
          .target = t, .engine = EngineKind::kEmbree, .threads = 2, .tile = tile};
      const auto tiles = test::voxelize_with(meshes, g, run).sorted_bricks();
      const auto whole = test::voxelize_with(with_sphere, g, run).sorted_bricks();
      const auto sphere = test::voxelize_with(sphere_only, g, run).sorted_bricks();
      ASSERT_FALSE(tiles.empty()) << what;
      EXPECT_TRUE(unite(tiles, sphere) == whole)
          << what << " " << target_info(t).name << " tile " << tile;
    }
  }
}

TEST(EmbreeTileBvhs, PosedMeshesGiveTheWholeSceneBvhsVoxels) {
  std::mt19937 rng(1414);
  Mesh bunny = test::load_cgal_mesh("bunny00");
  test::random_pose(bunny, rng);
  expect_tile_bvhs_match({bunny}, test::grid_for(bunny, test::kSanitizedBuild ? 32 : 48),
                         "bunny00");
}

// Quads and triangles with every vertex on a lattice point of a unit-voxel grid: lines of every
// family run exactly through vertices and along edges, and crossings fall on tile boundaries.
TEST(EmbreeTileBvhs, LatticeAlignedQuadsAndTrianglesGiveTheWholeSceneBvhsVoxels) {
  Mesh box = test::make_box({3, 3, 3}, {13, 11, 9});  // a tile boundary at 8 cuts it
  Mesh quads;
  quads.name = "lattice quads";
  quads.positions = {2, 2, 5, 14, 2, 5, 14, 12, 7, 2, 12, 7, 8, 7, 2, 8, 7, 12};
  quads.quads = {0, 1, 2, 3};
  quads.triangles = {0, 4, 5, 1, 4, 5};
  Grid g;
  g.origin = {0, 0, 0};
  g.voxel_size = 1;
  g.dims = {17, 16, 15};
  expect_tile_bvhs_match({box, quads}, g, "lattice-aligned");
}

// The engine's per-thread arrays (the tie settlement's near index, the footprint) are reused from
// tile to tile: on one thread with small tiles (edge tiles of other sizes) on lattice-aligned
// meshes, where the near index answers many queries per tile, and on a posed mesh, every segment
// target gives the projection engine's voxels (an implementation that shares none of them).
TEST(EmbreeScratch, ArraysReusedAcrossTilesOfEverySizeGiveTheProjectionEnginesVoxels) {
  Mesh box = test::make_box({3, 3, 3}, {13, 11, 9});
  Mesh octahedron = test::make_octahedron(5, {10, 8.5, 8});
  Grid g;
  g.origin = {0, 0, 0};
  g.voxel_size = 1;
  g.dims = {17, 16, 15};
  std::mt19937 rng(1818);
  Mesh bunny = test::load_cgal_mesh("bunny00");
  test::random_pose(bunny, rng);
  const Grid bunny_grid = test::grid_for(bunny, 40);
  struct Input {
    std::vector<Mesh> meshes;
    Grid grid;
    const char* what;
  };
  for (const Input& in :
       {Input{{box, octahedron}, g, "lattice-aligned"}, Input{{bunny}, bunny_grid, "bunny00"}}) {
    for (Target t : test::kSegmentTargets) {
      const auto projection =
          test::voxelize_with(in.meshes, in.grid,
                              {.target = t, .engine = EngineKind::kProjection, .threads = 1})
              .sorted_bricks();
      ASSERT_FALSE(projection.empty()) << in.what;
      for (int tile : {8, 16}) {
        const test::RunOptions run{
            .target = t, .engine = EngineKind::kEmbree, .threads = 1, .tile = tile};
        EXPECT_TRUE(test::voxelize_with(in.meshes, in.grid, run).sorted_bricks() == projection)
            << in.what << " " << target_info(t).name << " tile " << tile;
      }
    }
  }
}

// A tile's contact search looks at each shared vertex and edge once, however many of its
// triangles share it, and walks an edge one way only: on fans whose centre and edges lie exactly
// on lattice lines (centre lines for half-integer coordinates, corner lines for integer ones),
// open at one side and with every other triangle flipped (so that a shared edge runs the same way
// in both of its triangles), every segment target gives the projection engine's voxels, for tiles
// that cut the fans and for one tile that holds them whole.
TEST(EmbreeContacts, SharedEdgesOfFlippedAndOpenFansGiveTheProjectionEnginesVoxels) {
  auto fan = [](double c) {
    Mesh m;
    m.name = "fan";
    const double ring[8][3] = {{3, 0, 1},  {3, 3, 0},   {0, 3, -1},  {-3, 3, 0},
                               {-3, 0, 1}, {-3, -3, 0}, {0, -3, -1}, {3, -3, 0}};
    const double centre[3] = {c + 8, c + 7, c + 6};
    for (int a = 0; a < 3; ++a) m.positions.push_back(float(centre[a]));
    for (const auto& r : ring)
      for (int a = 0; a < 3; ++a) m.positions.push_back(float(centre[a] + r[a]));
    // An open triangle in the plane z = c + 6 (parallel to the x and y lines there), two of its
    // edges through lattice points every other voxel.
    const double wall[3][3] = {
        {c + 2, c + 2, c + 6}, {c + 12, c + 7, c + 6}, {c + 4, c + 11, c + 6}};
    for (const auto& v : wall)
      for (int a = 0; a < 3; ++a) m.positions.push_back(float(v[a]));
    m.triangles.insert(m.triangles.end(), {9, 10, 11});
    for (uint32_t i = 0; i < 7; ++i) {  // the ring left open between its last and first point
      const uint32_t b = i + 1, d = i + 2;
      if (i % 2 == 0)
        m.triangles.insert(m.triangles.end(), {0, b, d});
      else
        m.triangles.insert(m.triangles.end(), {0, d, b});
    }
    return m;
  };
  Grid g;
  g.origin = {0, 0, 0};
  g.voxel_size = 1;
  g.dims = {17, 16, 15};
  for (double c : {0.5, 0.0}) {
    const std::vector<Mesh> meshes = {fan(c)};
    for (Target t : test::kSegmentTargets) {
      const auto projection =
          test::voxelize_with(meshes, g, {.target = t, .engine = EngineKind::kProjection})
              .sorted_bricks();
      ASSERT_FALSE(projection.empty()) << c;
      for (int tile : {8, 16, 128}) {
        const test::RunOptions run{
            .target = t, .engine = EngineKind::kEmbree, .threads = 2, .tile = tile};
        EXPECT_TRUE(test::voxelize_with(meshes, g, run).sorted_bricks() == projection)
            << "fan at " << c << " " << target_info(t).name << " tile " << tile;
      }
    }
  }
}

}  // namespace
}  // namespace topovox
