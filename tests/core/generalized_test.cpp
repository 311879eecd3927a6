// The generalized solid (InsideRule::kGeneralized): equal to the winding rule on closed meshes,
// and on meshes damaged in the test different from the undamaged solid only near the damage,
// where the z winding streaks.
#include <gtest/gtest.h>

#include <malloc.h>

#include <cmath>
#include <numbers>
#include <random>
#include <set>
#include <vector>

#include "support/test_meshes.h"
#include "support/voxelize_helpers.h"
#include "topovox/voxelize.h"

namespace topovox {
namespace {

using Voxel = std::array<int64_t, 3>;

std::set<Voxel> voxels_of(const VoxelSet& v) {
  std::set<Voxel> out;
  v.for_each_voxel([&](int64_t i, int64_t j, int64_t k) { out.insert({i, j, k}); });
  return out;
}

std::set<Voxel> solid(const std::vector<Mesh>& meshes, const Grid& g, InsideRule rule,
                      int threads = 2, int tile = 32, VoxelizeStats* stats = nullptr) {
  test::RunOptions run{.target = Target::kCenter, .threads = threads, .tile = tile};
  run.inside = rule;
  return voxels_of(voxelize(meshes, g, test::voxelize_options(run), stats));
}

std::vector<Voxel> symmetric_difference(const std::set<Voxel>& x, const std::set<Voxel>& y) {
  std::vector<Voxel> out;
  for (const Voxel& v : x)
    if (!y.count(v)) out.push_back(v);
  for (const Voxel& v : y)
    if (!x.count(v)) out.push_back(v);
  return out;
}

// Distance in voxels from voxel v's centre to lattice point p.
double distance(const Voxel& v, const Vec3d& p) {
  const double dx = double(v[0]) + 0.5 - p.x, dy = double(v[1]) + 0.5 - p.y,
               dz = double(v[2]) + 0.5 - p.z;
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

Vec3d centroid(const Mesh& m, size_t t) {
  Vec3d c{0, 0, 0};
  for (size_t k = 0; k < 3; ++k) {
    const Vec3d v = m.vertex(m.triangles[3 * t + k]);
    c = {c.x + v.x / 3, c.y + v.y / 3, c.z + v.z / 3};
  }
  return c;
}

// The mesh without the triangles whose centroids lie within `radius` of `at`.
Mesh without_patch(const Mesh& m, Vec3d at, double radius) {
  Mesh out = m;
  out.triangles.clear();
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    const Vec3d c = centroid(m, t);
    const double d = std::hypot(c.x - at.x, c.y - at.y, c.z - at.z);
    if (d > radius)
      out.triangles.insert(out.triangles.end(), &m.triangles[3 * t], &m.triangles[3 * t + 3]);
  }
  return out;
}

// `count` tiny triangles far outside the grid: they make the mesh open (so the solid is
// evaluated, not taken from the crossings) while changing w by less than 1e-6 in the grid. With
// more than GeneralizedSolid's 256 boundary edges (86 triangles) w comes from the tree, else
// from the boundary.
Mesh far_soup(const Grid& g, int count = 1) {
  std::vector<Mesh> parts;
  for (int i = 0; i < count; ++i) {
    const double x = g.origin.x + g.voxel_size * double(g.dims[0]) * 50 + i;
    parts.push_back(test::make_triangle({x, 0, 0}, {x + 1e-3, 0, 0}, {x, 1e-3, 0}));
  }
  return test::merge(parts);
}

constexpr int kTreeSoup = 100;

TEST(Generalized, EqualsTheWindingRuleOnClosedMeshesEvaluatedOrNot) {
  std::mt19937 rng(3);
  std::vector<Mesh> cases;
  for (const char* name : {"bunny00", "fandisk", "femur"}) {
    cases.push_back(test::load_cgal_mesh(name));
    test::random_pose(cases.back(), rng);
  }
  // Nested shells of one orientation (winding 2 inside both) and overlapping shells.
  cases.push_back(
      test::merge({test::make_sphere(1, {0, 0, 0}), test::make_sphere(0.5, {0.1, 0, 0})}));
  cases.push_back(
      test::merge({test::make_sphere(1, {0, 0, 0}), test::make_sphere(0.8, {0.7, 0.2, 0.1})}));
  for (size_t i = 0; i < cases.size(); ++i) {
    const Grid g = test::grid_for(cases[i], 40);
    const std::set<Voxel> want = solid({cases[i]}, g, InsideRule::kWinding);
    ASSERT_GT(want.size(), 500u) << i;
    VoxelizeStats closed_stats, open_stats;
    EXPECT_EQ(solid({cases[i]}, g, InsideRule::kGeneralized, 2, 32, &closed_stats), want) << i;
    EXPECT_EQ(closed_stats.winding_evaluations, 0u) << i;
    for (int tile : {16, 64})
      EXPECT_EQ(solid({cases[i], far_soup(g)}, g, InsideRule::kGeneralized, 2, tile, &open_stats),
                want)
          << i << " tile " << tile;
    EXPECT_GT(open_stats.winding_evaluations, 0u) << i;
    EXPECT_EQ(solid({cases[i], far_soup(g, kTreeSoup)}, g, InsideRule::kGeneralized, 2, 64), want)
        << i << " from the tree";
  }
}

TEST(Generalized, AHoleChangesOnlyVoxelsNearItWhileTheWindingStreaks) {
  const Mesh closed = test::make_sphere(1, {0, 0, 0}, 96, 48);
  const Grid g = test::grid_for(closed, 48);
  // A hole around the south pole, 0.3 wide in world units: z lines through it miss their entry.
  const double radius_world = 0.3;
  const Mesh holed = without_patch(closed, {0, 0, -1}, radius_world);
  ASSERT_LT(holed.triangle_count(), closed.triangle_count());
  const double radius = radius_world / g.voxel_size;
  const Vec3d pole = g.lattice_from_world({0, 0, -1});
  const std::set<Voxel> want = solid({closed}, g, InsideRule::kWinding);
  VoxelizeStats stats;
  const auto diff =
      symmetric_difference(solid({holed}, g, InsideRule::kGeneralized, 2, 128, &stats), want);
  // Bound: every differing voxel within the hole's radius (+2 voxels) of its centre, so at most
  // the half ball over the hole: (2/3) pi (r + 2)^3 voxels.
  for (const Voxel& v : diff)
    EXPECT_LE(distance(v, pole), radius + 2) << v[0] << " " << v[1] << " " << v[2] << " pole "
                                             << pole.x << " " << pole.y << " " << pole.z;
  EXPECT_LE(double(diff.size()), 2.0 / 3 * std::numbers::pi * std::pow(radius + 2, 3));
  // Sparse: far fewer evaluations than voxels.
  EXPECT_LT(stats.winding_evaluations, want.size() / 4);
  // The tree's value (approximate far away) gives the same solid within a few voxels.
  EXPECT_LE(symmetric_difference(
                solid({holed, far_soup(g, kTreeSoup)}, g, InsideRule::kGeneralized, 2, 128),
                solid({holed}, g, InsideRule::kGeneralized, 2, 128))
                .size(),
            10u);
  size_t streak = 0;
  for (const Voxel& v : symmetric_difference(solid({holed}, g, InsideRule::kWinding), want))
    streak += distance(v, pole) > radius + 2;
  EXPECT_GT(streak, 100u);
}

TEST(Generalized, FlippedFacesChangeOnlyVoxelsNextToThem) {
  const Mesh closed = test::make_sphere(1, {0, 0, 0}, 96, 48);
  const Grid g = test::grid_for(closed, 32);
  Mesh flipped = closed;
  std::mt19937 rng(7);
  std::vector<Vec3d> damaged;
  for (size_t t = 0; t < flipped.triangle_count(); ++t)
    if (std::uniform_real_distribution<double>(0, 1)(rng) < 0.05) {
      std::swap(flipped.triangles[3 * t + 1], flipped.triangles[3 * t + 2]);
      damaged.push_back(g.lattice_from_world(centroid(closed, t)));
    }
  const std::set<Voxel> want = solid({closed}, g, InsideRule::kWinding);
  auto near_damage = [&](const Voxel& v) {
    for (const Vec3d& c : damaged)
      if (distance(v, c) <= 2.5) return true;
    return false;
  };
  // Bound: within 2.5 voxels of a flipped face (the faces are about a voxel wide).
  const auto diff = symmetric_difference(solid({flipped}, g, InsideRule::kGeneralized), want);
  for (const Voxel& v : diff) EXPECT_TRUE(near_damage(v)) << v[0] << " " << v[1] << " " << v[2];
  EXPECT_LE(diff.size(), 4 * damaged.size());
  size_t streak = 0;
  for (const Voxel& v : symmetric_difference(solid({flipped}, g, InsideRule::kWinding), want))
    streak += !near_damage(v);
  EXPECT_GT(streak, 10u);
}

TEST(Generalized, ADuplicatedOpenShellChangesOnlyVoxelsNearItsHole) {
  const Mesh closed = test::make_sphere(1, {0, 0, 0}, 96, 48);
  const Grid g = test::grid_for(closed, 48);
  const double radius_world = 0.3;
  const Mesh copy = without_patch(closed, {0, 0, -1}, radius_world);
  const double radius = radius_world / g.voxel_size;
  const Vec3d pole = g.lattice_from_world({0, 0, -1});
  const std::set<Voxel> want = solid({closed}, g, InsideRule::kWinding);
  for (const Voxel& v :
       symmetric_difference(solid({closed, copy}, g, InsideRule::kGeneralized), want))
    EXPECT_LE(distance(v, pole), radius + 2);
  size_t streak = 0;
  for (const Voxel& v : symmetric_difference(solid({closed, copy}, g, InsideRule::kWinding), want))
    streak += distance(v, pole) > radius + 2;
  EXPECT_GT(streak, 100u);
}

// A closed cylinder of radius r along z from 0 to h, with or without its top cap.
Mesh cylinder(double r, double h, int segments, bool top) {
  Mesh m;
  m.name = "cylinder";
  for (int i = 0; i < segments; ++i) {
    const double a = 2 * std::numbers::pi * i / segments;
    for (double z : {0.0, h})
      m.positions.insert(m.positions.end(),
                         {float(r * std::cos(a)), float(r * std::sin(a)), float(z)});
  }
  const uint32_t bottom = uint32_t(2 * segments), cap = bottom + 1;
  m.positions.insert(m.positions.end(), {0, 0, 0, 0, 0, float(h)});
  for (uint32_t i = 0; i < uint32_t(segments); ++i) {
    const uint32_t j = (i + 1) % uint32_t(segments);
    const uint32_t b0 = 2 * i, t0 = 2 * i + 1, b1 = 2 * j, t1 = 2 * j + 1;
    m.triangles.insert(m.triangles.end(), {b0, b1, t1, b0, t1, t0, bottom, b1, b0});
    if (top) m.triangles.insert(m.triangles.end(), {cap, t0, t1});
  }
  return m;
}

TEST(Generalized, ACylinderWithoutItsTopCapDiffersOnlyNearTheOpening) {
  const Mesh closed = cylinder(1, 3, 64, true), open = cylinder(1, 3, 64, false);
  // Twice as tall as the cylinder: room above it for the winding's streak.
  const Grid g = test::grid_for(cylinder(1, 6, 4, true), 48);
  const std::set<Voxel> want = solid({closed}, g, InsideRule::kWinding);
  ASSERT_EQ(solid({closed}, g, InsideRule::kGeneralized), want);
  // Bound: within the radius (+2 voxels) below the opening, never above it.
  const double top = g.lattice_from_world({0, 0, 3}).z, radius = 1 / g.voxel_size;
  const auto diff = symmetric_difference(solid({open}, g, InsideRule::kGeneralized), want);
  for (const Voxel& v : diff) {
    EXPECT_GE(double(v[2]) + 0.5, top - radius - 2);
    EXPECT_LE(double(v[2]) + 0.5, top + 2);
  }
  EXPECT_LE(double(diff.size()), std::numbers::pi * std::pow(radius + 2, 3));
  size_t streak = 0;
  for (const Voxel& v : symmetric_difference(solid({open}, g, InsideRule::kWinding), want))
    streak += double(v[2]) + 0.5 > top + 2;
  EXPECT_GT(streak, 100u);
}

TEST(Generalized, TriangleSoupAndZeroAreaTrianglesGiveTheIndexedMeshResult) {
  const Mesh holed = without_patch(test::make_sphere(1, {0, 0, 0}, 48, 24), {0.6, 0, -0.8}, 0.4);
  Mesh soup = holed;
  soup.positions.clear();
  soup.triangles.clear();
  for (uint32_t v : holed.triangles) {
    soup.triangles.push_back(uint32_t(soup.vertex_count()));
    for (int ax = 0; ax < 3; ++ax)
      soup.positions.push_back(holed.positions[3 * size_t(v) + size_t(ax)]);
  }
  Mesh degenerate = holed;
  degenerate.triangles.insert(degenerate.triangles.end(), {0, 0, 1, 5, 5, 5});
  const Grid g = test::grid_for(holed, 40);
  const std::set<Voxel> want = solid({holed}, g, InsideRule::kGeneralized);
  EXPECT_GT(want.size(), 1000u);
  EXPECT_EQ(solid({soup}, g, InsideRule::kGeneralized), want);
  EXPECT_EQ(solid({degenerate}, g, InsideRule::kGeneralized), want);
}

TEST(Generalized, ResultIsIndependentOfTheThreadCountAndWorksWithFill) {
  Mesh bunny = test::load_cgal_mesh("bunny00");
  const Mesh holed = without_patch(bunny, centroid(bunny, 100), 0.01);
  const Grid g = test::grid_for(holed, 32);
  const std::set<Voxel> one = solid({holed}, g, InsideRule::kGeneralized, 1);
  EXPECT_EQ(solid({holed}, g, InsideRule::kGeneralized, 2), one);
  EXPECT_EQ(solid({holed}, g, InsideRule::kGeneralized, 4), one);
  // --fill: the crosshair surface united with the same solid.
  test::RunOptions fill{.target = Target::kCrosshair, .threads = 2, .tile = 32, .fill = true};
  fill.inside = InsideRule::kGeneralized;
  const std::set<Voxel> filled = voxels_of(test::voxelize_with({holed}, g, fill));
  std::set<Voxel> united = voxels_of(test::voxelize_with({holed}, g, Target::kCrosshair));
  united.insert(one.begin(), one.end());
  EXPECT_EQ(filled, united);
}

TEST(Generalized, AnalyticPrimitivesAreInsideWhereTheyAreInside) {
  Scene scene;
  Analytic sphere;
  sphere.a = 1;
  scene.analytic.push_back(sphere);
  const Grid g = test::grid_for(scene, 32);
  test::RunOptions run{.target = Target::kCenter, .threads = 2, .tile = 16};
  const std::set<Voxel> want = voxels_of(test::voxelize_with(scene, g, run));
  ASSERT_GT(want.size(), 1000u);
  run.inside = InsideRule::kGeneralized;
  EXPECT_EQ(voxels_of(test::voxelize_with(scene, g, run)), want);
  // With an open mesh beside it the solid is evaluated; the sphere's voxels stay exactly its own.
  scene.meshes.push_back(far_soup(g));
  EXPECT_EQ(voxels_of(test::voxelize_with(scene, g, run)), want);
  scene.meshes.back() = far_soup(g, kTreeSoup);
  EXPECT_EQ(voxels_of(test::voxelize_with(scene, g, run)), want);
}

TEST(Generalized, CancellationAndTheMemoryBudgetStopTheJob) {
  const Mesh holed = without_patch(test::make_sphere(1, {0, 0, 0}, 96, 48), {0, 0, -1}, 0.3);
  const Grid g = test::grid_for(holed, 64);
  test::RunOptions run{.target = Target::kCenter, .threads = 2, .tile = 16};
  run.inside = InsideRule::kGeneralized;
  VoxelizeOptions o = test::voxelize_options(run);
  test::CancelAtFirstTileSink sink;
  o.cancel = &sink.token;
  try {
    voxelize({holed}, g, o, sink);
    FAIL() << "not cancelled";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kCancelled);
  }
  EXPECT_LE(sink.received, size_t(2 * 2 + 2));
  o.cancel = nullptr;
  o.memory_budget = uint64_t(1) << 20;  // the tree over 9k triangles needs more
  try {
    (void)voxelize({holed}, g, o);
    FAIL() << "not refused";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kResourceExhausted);
    EXPECT_NE(std::string(e.what()).find("memory_budget"), std::string::npos) << e.what();
  }
}

// What the allocator holds (glibc: every arena, and the mmapped blocks).
size_t heap_in_use() {
  const struct mallinfo2 m = mallinfo2();
  return m.uordblks + m.hblkhd;
}

// Records the heap in use when the first tile arrives: the setup (lattice, columns, winding tree)
// is then all allocated and the tiles in flight with it.
struct HeapAtFirstTileSink final : VoxelSink {
  size_t heap = 0;
  uint64_t voxels = 0;
  void consume(TileBricks&& tile) override {
    if (heap == 0) heap = heap_in_use();
    for (const Brick& b : tile.bricks) voxels += uint64_t(b.count());
  }
  bool keeps_bricks() const override { return false; }
};

// Issue 16's "10M tiny triangles stay within the memory budget", at a size for CI: an open mesh of
// 180k tiny triangles (w from the tree) runs within a budget of 128 MiB, the heap it holds at the
// first tile (the allocator's count, not the job's estimate) within that budget; a budget the tree
// does not fit is refused before the tree is built, naming memory_budget. (bench/winding.sh runs
// 12M triangles with the CLI.)
TEST(Generalized, TinyTrianglesStayWithinTheMemoryBudgetAndATooSmallOneIsRefused) {
  const Mesh fine = without_patch(test::make_sphere(1, {0, 0, 0}, 448, 224), {0, 0, -1}, 0.3);
  ASSERT_GT(fine.triangle_count(), 175'000u);
  const Grid g = test::grid_for(fine, 32);
  test::RunOptions run{.target = Target::kCenter, .threads = 2, .tile = 16};
  run.inside = InsideRule::kGeneralized;
  VoxelizeOptions o = test::voxelize_options(run);
  o.memory_budget = uint64_t{128} << 20;
  const size_t before = heap_in_use();
  HeapAtFirstTileSink bounded;
  const VoxelizeStats stats = voxelize({fine}, g, o, bounded);
  EXPECT_GT(stats.winding_evaluations, 0u);
  EXPECT_GT(bounded.voxels, 0u);
  EXPECT_LE(bounded.heap > before ? bounded.heap - before : 0, o.memory_budget);
  o.memory_budget = uint64_t{40} << 20;  // the lattice fits, the tree over 180k triangles does not
  try {
    (void)voxelize({fine}, g, o, bounded);
    FAIL() << "not refused";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kResourceExhausted);
    EXPECT_NE(std::string(e.what()).find("memory_budget"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("generalized winding number"), std::string::npos)
        << e.what();
  }
}

TEST(Generalized, OptionsAreValidated) {
  VoxelizeOptions o;
  o.inside = InsideRule::kGeneralized;
  EXPECT_FALSE(validate(o).ok());  // crosshair without fill
  EXPECT_NE(validate(o).message().find("options.inside"), std::string::npos);
  o.fill = true;
  EXPECT_TRUE(validate(o).ok());
  o.solid_vote = true;
  EXPECT_FALSE(validate(o).ok());
  o.inside = InsideRule::kVote;
  EXPECT_TRUE(validate(o).ok());
  EXPECT_EQ(inside_rule(o), InsideRule::kVote);
  for (InsideRule r : {InsideRule::kWinding, InsideRule::kVote, InsideRule::kGeneralized})
    EXPECT_EQ(parse_inside(inside_name(r)), r);
  EXPECT_EQ(parse_inside("nonzero"), std::nullopt);
}

}  // namespace
}  // namespace topovox

namespace topovox {
namespace {

TEST(Generalized, InstancesGiveTheResultOfTheirPlacedCopies) {
  Scene scene;
  scene.prototypes.push_back(
      without_patch(test::make_sphere(1, {0, 0, 0}, 48, 24), {0, 0, -1}, 0.4));
  for (double x : {0.0, 2.5}) {
    Instance inst;
    inst.prototype = 0;
    inst.transform = Affine::translation({x, 0.3 * x, 0});
    scene.instances.push_back(inst);
  }
  const Grid g = test::grid_for(scene, 48);
  test::RunOptions run{.target = Target::kCenter, .threads = 2, .tile = 32};
  run.inside = InsideRule::kGeneralized;
  const std::set<Voxel> want = voxels_of(test::voxelize_with(scene_meshes(scene), g, run));
  EXPECT_GT(want.size(), 5000u);
  EXPECT_EQ(voxels_of(test::voxelize_with(scene, g, run)), want);
}

TEST(Generalized, OnAnOpenMeshTheTileSizeMovesOnlyAFewVoxelsNearTheDamage) {
  const Mesh closed = test::make_sphere(1, {0, 0, 0}, 96, 48);
  const Mesh holed = without_patch(closed, {0, 0, -1}, 0.3);
  const Grid g = test::grid_for(closed, 48);
  const Vec3d pole = g.lattice_from_world({0, 0, -1});
  const auto diff = symmetric_difference(solid({holed}, g, InsideRule::kGeneralized, 2, 16),
                                         solid({holed}, g, InsideRule::kGeneralized, 2, 128));
  for (const Voxel& v : diff) EXPECT_LE(distance(v, pole), 0.3 / g.voxel_size + 2);
  EXPECT_LE(diff.size(), 50u);
}

}  // namespace
}  // namespace topovox
