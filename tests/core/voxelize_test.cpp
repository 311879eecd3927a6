// Properties of the voxelizer: each target's separation guarantee on real and procedural closed
// meshes in random poses, thinness, engine agreement, determinism, degenerate alignments.
#include "topovox/voxelize.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <random>
#include <set>
#include <vector>

#include "support/test_meshes.h"
#include "support/voxelize_helpers.h"
#include "topovox/verify.h"

namespace topovox {
namespace {

using test::grid_for;

struct Case {
  Target target;
  EngineKind engine;
};

// Every segment target and foam on both engines (projection is what auto runs).
const Case kCases[] = {
    {Target::kCrosshair, EngineKind::kEmbree},
    {Target::kCrosshair, EngineKind::kProjection},
    {Target::kDiagonals, EngineKind::kEmbree},
    {Target::kDiagonals, EngineKind::kProjection},
    {Target::kEdges, EngineKind::kEmbree},
    {Target::kEdges, EngineKind::kProjection},
    {Target::kSingleDiagonal, EngineKind::kEmbree},
    {Target::kSingleDiagonal, EngineKind::kProjection},
    {Target::kTunnelFree18, EngineKind::kEmbree},
    {Target::kTunnelFree18, EngineKind::kProjection},
    {Target::kTunnelFree26, EngineKind::kEmbree},
    {Target::kTunnelFree26, EngineKind::kProjection},
    {Target::kFoam, EngineKind::kEmbree},
    {Target::kFoam, EngineKind::kProjection},
};

std::string describe(const Case& c) {
  return std::string(target_info(c.target).name) + "/" + engine_name(c.engine);
}

void expect_guarantee(const Mesh& mesh, const Grid& grid, const Case& c, const std::string& what) {
  const VoxelSet v =
      test::voxelize_with({mesh}, grid, {.target = c.target, .engine = c.engine, .threads = 2});
  ASSERT_GT(v.voxel_count(), 0u) << what;
  const int k = target_info(c.target).separation;
  const SeparationReport sep = check_separation({mesh}, v, k);
  EXPECT_TRUE(sep.separating) << what << " " << describe(c) << ": " << sep.message << " leak at "
                              << sep.leak[0] << " " << sep.leak[1] << " " << sep.leak[2];
  EXPECT_GT(sep.inside_voxels, 0u) << what;
  const CoverReport cover = check_within_cover({mesh}, v);
  EXPECT_EQ(cover.stray_voxels, 0u)
      << what << " " << describe(c) << ": stray voxel at " << cover.first_stray[0] << " "
      << cover.first_stray[1] << " " << cover.first_stray[2];
}

TEST(Separation, EveryTargetKeepsItsGuaranteeOnProceduralMeshesInRandomPoses) {
  std::mt19937 rng(12345);
  for (int res : test::sweep({16, 23, 64, 128}, 3)) {
    for (int shape = 0; shape < 2; ++shape) {
      Mesh m =
          shape == 0 ? test::make_sphere(1.0, {0, 0, 0}) : test::make_torus(1.0, 0.35, {0, 0, 0});
      test::random_pose(m, rng);
      const Grid g = grid_for(m, res);
      for (const Case& c : kCases) expect_guarantee(m, g, c, m.name + " at " + std::to_string(res));
    }
  }
}

class RealMesh : public ::testing::TestWithParam<std::string> {};

TEST_P(RealMesh, EveryTargetKeepsItsGuaranteeInRandomPoses) {
  const Mesh base = test::load_cgal_mesh(GetParam());
  std::mt19937 rng(777 + uint32_t(GetParam().size()));
  for (int res : test::sweep({16, 61, 160}, 1)) {
    Mesh m = base;
    test::random_pose(m, rng);
    const Grid g = grid_for(m, res);
    for (const Case& c : kCases)
      expect_guarantee(m, g, c, GetParam() + " at " + std::to_string(res));
  }
}

INSTANTIATE_TEST_SUITE_P(Cgal, RealMesh,
                         ::testing::Values("bunny00", "fandisk", "elephant", "femur"));

TEST(Separation, BunnyAt256KeepsCrosshairAndDiagonalsGuarantees) {
  Mesh m = test::load_cgal_mesh("bunny00");
  test::rotate(m, 0.3, -0.2, 0.9);
  const Grid g = grid_for(m, 256);
  expect_guarantee(m, g, {Target::kCrosshair, EngineKind::kProjection}, "bunny00 at 256");
  expect_guarantee(m, g, {Target::kDiagonals, EngineKind::kEmbree}, "bunny00 at 256");
}

TEST(Crosshair, IsThinOnTiltedPlanes) {
  std::mt19937 rng(99);
  std::normal_distribution<double> nd;
  std::uniform_real_distribution<double> off(-0.5, 0.5);
  for (int i = 0; i < 40; ++i) {
    const Vec3d n{nd(rng), nd(rng), nd(rng)};
    const Mesh plane = test::make_plane({off(rng), off(rng), off(rng)}, n, 20.0);
    GridSpec spec;
    spec.voxel_size = 0.37;
    const Grid g = make_grid(spec, referenced_bounds(plane));
    int axis = 0;
    for (int a = 1; a < 3; ++a)
      if (std::fabs(n[a]) > std::fabs(n[axis])) axis = a;
    for (EngineKind e : {EngineKind::kEmbree, EngineKind::kProjection}) {
      const VoxelSet v = test::voxelize_with(
          {plane}, g, {.target = Target::kCrosshair, .engine = e, .threads = 2});
      ASSERT_GT(v.voxel_count(), 100u);
      EXPECT_EQ(max_voxels_per_column(v, axis), 1) << "plane " << i << " " << engine_name(e);
      // A thin plane voxelization is 26-connected... and its crosshair result is 6-separating
      // locally; at least it must be one 26-connected piece.
      EXPECT_EQ(connected_components(v, 26), 1u) << "plane " << i << " " << engine_name(e);
    }
  }
}

// Two independent implementations of every target (rays against a float BVH settled on the
// exact geometry, and projection in double with exact fallbacks) agree voxel for voxel.
TEST(Projection, GivesTheSameVoxelsAsEmbree) {
  std::mt19937 rng(4242);
  for (const char* name : {"bunny00", "fandisk", "femur"}) {
    for (int res : test::sweep({96, 300}, 1)) {
      Mesh m = test::load_cgal_mesh(name);
      test::random_pose(m, rng);
      const Grid g = grid_for(m, res);
      for (Target t :
           {Target::kCrosshair, Target::kDiagonals, Target::kEdges, Target::kSingleDiagonal,
            Target::kTunnelFree18, Target::kTunnelFree26, Target::kFoam}) {
        if (res > 100 && t != Target::kCrosshair && t != Target::kTunnelFree26) continue;
        const auto a =
            test::voxelize_with({m}, g, {.target = t, .engine = EngineKind::kEmbree, .threads = 2})
                .sorted_bricks();
        const auto b = test::voxelize_with(
                           {m}, g, {.target = t, .engine = EngineKind::kProjection, .threads = 2})
                           .sorted_bricks();
        EXPECT_FALSE(a.empty());
        EXPECT_TRUE(a == b) << name << " at " << res << " " << target_info(t).name;
      }
    }
  }
}

TEST(Determinism, ResultIsIdenticalWithOneAndTwoThreads) {
  Mesh m = test::load_cgal_mesh("bunny00");
  test::rotate(m, 1.0, 0.5, -0.3);
  const Grid g = grid_for(m, test::kSanitizedBuild ? 96 : 200);
  for (const Case& c : kCases) {
    const VoxelSet one = test::voxelize_with(
        {m}, g, {.target = c.target, .engine = c.engine, .threads = 1, .tile = 32});
    const VoxelSet two = test::voxelize_with(
        {m}, g, {.target = c.target, .engine = c.engine, .threads = 2, .tile = 32});
    ASSERT_EQ(one.tiles().size(), two.tiles().size()) << describe(c);
    for (size_t t = 0; t < one.tiles().size(); ++t) {
      ASSERT_EQ(one.tiles()[t].tile, two.tiles()[t].tile) << describe(c);
      ASSERT_TRUE(one.tiles()[t].bricks == two.tiles()[t].bricks) << describe(c);
    }
  }
}

TEST(Tiling, TileSizeDoesNotChangeTheVoxelSet) {
  std::mt19937 rng(5);
  Mesh m = test::make_torus(1.0, 0.4, {0, 0, 0});
  test::random_pose(m, rng);
  const Grid g = grid_for(m, 100);
  for (const Case& c : kCases) {
    const auto big =
        test::voxelize_with({m}, g,
                            {.target = c.target, .engine = c.engine, .threads = 2, .tile = 128})
            .sorted_bricks();
    for (int tile : {8, 16, 40}) {
      const auto small =
          test::voxelize_with({m}, g,
                              {.target = c.target, .engine = c.engine, .threads = 2, .tile = tile})
              .sorted_bricks();
      EXPECT_TRUE(big == small) << describe(c) << " tile " << tile;
    }
  }
}

// A grid that cuts through the mesh (same origin and voxel size, fewer voxels) holds exactly the
// whole grid's voxels inside it: primitives reaching past the grid are binned into its tiles, and
// the center target still counts the crossings outside it.
TEST(Tiling, AGridThatCutsThroughTheMeshKeepsTheWholeGridsVoxelsInside) {
  std::mt19937 rng(12);
  Mesh m = test::make_torus(1.0, 0.4, {0, 0, 0});
  test::random_pose(m, rng);
  const Grid whole = grid_for(m, 80);
  Grid cut = whole;
  cut.dims = {whole.dims[0] / 2, whole.dims[1] - 20, whole.dims[2] / 2 + 3};
  for (const Case& c :
       {Case{Target::kCrosshair, EngineKind::kProjection},
        Case{Target::kEdges, EngineKind::kEmbree}, Case{Target::kCenter, EngineKind::kAuto},
        Case{Target::kCover, EngineKind::kAuto}}) {
    for (int tile : {16, 128}) {
      std::vector<std::array<int64_t, 3>> inside, got;
      const test::RunOptions o{.target = c.target, .engine = c.engine, .threads = 2, .tile = tile};
      test::voxelize_with({m}, whole, o).for_each_voxel([&](int64_t i, int64_t j, int64_t k) {
        if (i < cut.dims[0] && j < cut.dims[1] && k < cut.dims[2]) inside.push_back({i, j, k});
      });
      test::voxelize_with({m}, cut, o).for_each_voxel([&](int64_t i, int64_t j, int64_t k) {
        got.push_back({i, j, k});
      });
      std::sort(inside.begin(), inside.end());
      std::sort(got.begin(), got.end());
      ASSERT_FALSE(got.empty()) << describe(c);
      EXPECT_TRUE(got == inside) << describe(c) << " tile " << tile;
    }
  }
}

TEST(ShortRays, GiveTheSameVoxelsAsLongRays) {
  std::mt19937 rng(8);
  Mesh sphere = test::make_sphere(1.0, {0, 0, 0});
  test::random_pose(sphere, rng);
  Mesh bunny = test::load_cgal_mesh("bunny00");
  test::random_pose(bunny, rng);
  for (const Mesh* m : {&sphere, &bunny}) {
    const Grid g = grid_for(*m, 48);
    for (Target t :
         {Target::kCrosshair, Target::kDiagonals, Target::kEdges, Target::kSingleDiagonal}) {
      const auto lng =
          test::voxelize_with(
              {*m}, g,
              {.target = t, .engine = EngineKind::kEmbree, .rays = RayMode::kLong, .threads = 2})
              .sorted_bricks();
      const auto shrt =
          test::voxelize_with(
              {*m}, g,
              {.target = t, .engine = EngineKind::kEmbree, .rays = RayMode::kShort, .threads = 2})
              .sorted_bricks();
      EXPECT_FALSE(lng.empty());
      EXPECT_TRUE(lng == shrt) << m->name << " " << target_info(t).name;
    }
  }
}

// Geometry on the lattice: faces on lattice planes, edges through voxel centres and corners.
// Here the tie rule decides; a hole would break separation.
TEST(Degenerate, LatticeAlignedShapesHaveNoHolesForEveryTarget) {
  struct Shape {
    Mesh mesh;
    const char* what;
  };
  // Lattice space equals world space with this explicit grid (origin 0, voxel size 1).
  const Grid g = test::unit_grid(24);
  std::vector<Shape> shapes;
  shapes.push_back({test::make_box({4, 4, 4}, {18, 17, 16}), "box on integer planes"});
  shapes.push_back({test::make_box({4.5, 4.5, 4.5}, {17.5, 16.5, 15.5}), "box on centre planes"});
  shapes.push_back({test::make_box({4, 4.5, 4}, {18.5, 17, 16.5}), "box on mixed planes"});
  shapes.push_back({test::make_octahedron(8, {12.5, 12.5, 12.5}), "octahedron about a centre"});
  shapes.push_back({test::make_octahedron(8, {12, 12, 12}), "octahedron about a corner"});
  shapes.push_back({test::make_octahedron(7.5, {12, 12.5, 12}), "octahedron, mixed"});
  for (const Shape& s : shapes) {
    for (const Case& c : kCases) {
      const VoxelSet v =
          test::voxelize_with({s.mesh}, g, {.target = c.target, .engine = c.engine, .threads = 2});
      const SeparationReport sep = check_separation({s.mesh}, v, target_info(c.target).separation);
      EXPECT_TRUE(sep.separating) << s.what << " " << describe(c) << ": " << sep.message
                                  << " leak at " << sep.leak[0] << " " << sep.leak[1] << " "
                                  << sep.leak[2];
      EXPECT_GT(sep.inside_voxels, 0u) << s.what;
      EXPECT_EQ(check_within_cover({s.mesh}, v).stray_voxels, 0u) << s.what << " " << describe(c);
      if (c.engine == EngineKind::kEmbree) {
        const auto shrt = test::voxelize_with({s.mesh}, g,
                                              {.target = c.target,
                                               .engine = EngineKind::kEmbree,
                                               .rays = RayMode::kShort,
                                               .threads = 2});
        EXPECT_TRUE(v.sorted_bricks() == shrt.sorted_bricks()) << s.what << " " << describe(c);
      }
    }
  }
}

// --- An exact oracle for axis-aligned boxes under the perturbation d = (e, e^2, e^3) ----------

// A number plus infinitesimal parts: value + c[0] e + c[1] e^2 + c[2] e^3, compared
// lexicographically (e is infinitesimal).
struct Perturbed {
  double v;
  double c[3];
  bool operator<(const Perturbed& o) const {
    if (v != o.v) return v < o.v;
    for (int i = 0; i < 3; ++i)
      if (c[i] != o.c[i]) return c[i] < o.c[i];
    return false;
  }
};

// Does segment p0 -> p0 + dir (dir components in {-1, 0, 1}) meet the surface of the box
// [lo, hi] shifted by d? It does iff the part of the segment inside the open shifted box is
// neither empty nor the whole segment.
bool segment_meets_shifted_box(const double p0[3], const int dir[3], const Vec3d& lo,
                               const Vec3d& hi) {
  Perturbed tlo{-1e300, {0, 0, 0}}, thi{1e300, {0, 0, 0}};
  for (int a = 0; a < 3; ++a) {
    if (dir[a] == 0) {
      // lo + e^(a+1) < p < hi + e^(a+1)  <=>  lo < p <= hi
      if (!(p0[a] > lo[a] && p0[a] <= hi[a])) return false;
      continue;
    }
    Perturbed t1{(lo[a] - p0[a]) / dir[a], {0, 0, 0}}, t2{(hi[a] - p0[a]) / dir[a], {0, 0, 0}};
    t1.c[a] = t2.c[a] = 1.0 / dir[a];
    if (t2 < t1) std::swap(t1, t2);
    if (tlo < t1) tlo = t1;
    if (t2 < thi) thi = t2;
  }
  const Perturbed zero{0, {0, 0, 0}}, one{1, {0, 0, 0}};
  const Perturbed a = tlo < zero ? zero : tlo, b = one < thi ? one : thi;
  if (!(a < b)) return false;         // never inside
  return !(tlo < zero && one < thi);  // not inside all along
}

// The segments of a voxel's target as (start, direction).
std::vector<std::pair<std::array<double, 3>, std::array<int, 3>>> target_segments(Target t,
                                                                                  int64_t i,
                                                                                  int64_t j,
                                                                                  int64_t k) {
  std::vector<std::pair<std::array<double, 3>, std::array<int, 3>>> s;
  const double x = double(i), y = double(j), z = double(k);
  switch (t) {
    case Target::kCrosshair:
      s.push_back({{x, y + 0.5, z + 0.5}, {1, 0, 0}});
      s.push_back({{x + 0.5, y, z + 0.5}, {0, 1, 0}});
      s.push_back({{x + 0.5, y + 0.5, z}, {0, 0, 1}});
      break;
    case Target::kDiagonals:
      for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b) s.push_back({{x + a, y + b, z}, {a ? -1 : 1, b ? -1 : 1, 1}});
      break;
    case Target::kEdges:
      for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b) {
          s.push_back({{x, y + a, z + b}, {1, 0, 0}});
          s.push_back({{x + a, y, z + b}, {0, 1, 0}});
          s.push_back({{x + a, y + b, z}, {0, 0, 1}});
        }
      break;
    case Target::kTunnelFree18:
    case Target::kTunnelFree26:
      // Centre to face centres (the axis arms), centre to edge midpoints (face diagonals through
      // the centre, from one edge midpoint to the opposite one), centre to corners (diagonals).
      for (const auto& arm : target_segments(Target::kCrosshair, i, j, k)) s.push_back(arm);
      for (int sgn : {1, -1}) {
        const double lo = sgn > 0 ? 0 : 1;
        s.push_back({{x, y + lo, z + 0.5}, {1, sgn, 0}});
        s.push_back({{x, y + 0.5, z + lo}, {1, 0, sgn}});
        s.push_back({{x + 0.5, y, z + lo}, {0, 1, sgn}});
      }
      if (t == Target::kTunnelFree26)
        for (const auto& d : target_segments(Target::kDiagonals, i, j, k)) s.push_back(d);
      break;
    case Target::kCenter:
    case Target::kSheets:  // curves only (curves_test.cpp)
    case Target::kFaces:
    case Target::kFoam:   // seeded points: compared with the oracle below only by separation
    case Target::kCover:  // not a set of segments; cover_test.cpp has its own reference
      break;
    case Target::kSingleDiagonal: {
      // From the all-even corner to the all-odd one.
      const int64_t v[3] = {i, j, k};
      std::array<double, 3> e;
      std::array<int, 3> d;
      for (int a = 0; a < 3; ++a) {
        const bool even = v[a] % 2 == 0;
        e[a] = double(even ? v[a] : v[a] + 1);
        d[a] = even ? 1 : -1;
      }
      s.push_back({e, d});
      break;
    }
  }
  return s;
}

std::vector<std::array<int64_t, 3>> box_oracle(Target t, const Vec3d& lo, const Vec3d& hi,
                                               const Grid& g) {
  std::vector<std::array<int64_t, 3>> out;
  for (int64_t k = 0; k < g.dims[2]; ++k)
    for (int64_t j = 0; j < g.dims[1]; ++j)
      for (int64_t i = 0; i < g.dims[0]; ++i)
        for (const auto& [p, d] : target_segments(t, i, j, k))
          if (segment_meets_shifted_box(p.data(), d.data(), lo, hi)) {
            out.push_back({i, j, k});
            break;
          }
  return out;
}

// Boxes with faces on lattice planes: the tie rule decides every hit. A one-sided rule ("a hit on
// a face goes to the + side") drops the faces whose normal disagrees with the ray direction, and
// leaves single-diagonal with holes; marking both sides of every tie doubles the walls. The
// result must equal the exact perturbed answer for every target and engine.
TEST(Degenerate, LatticePlaneBoxesMatchTheExactPerturbationOracle) {
  const Grid g = test::unit_grid(20);
  const std::pair<Vec3d, Vec3d> boxes[] = {{{4, 4, 4}, {14, 15, 16}},
                                           {{4.5, 4.5, 4.5}, {14.5, 13.5, 15.5}},
                                           {{4, 4.5, 5}, {13.5, 15, 14.5}}};
  for (const auto& [lo, hi] : boxes) {
    const Mesh box = test::make_box(lo, hi);
    for (const Case& c : kCases) {
      if (c.target == Target::kFoam) continue;  // random points: no oracle here (separation is)
      const VoxelSet v =
          test::voxelize_with({box}, g, {.target = c.target, .engine = c.engine, .threads = 2});
      const auto want = box_oracle(c.target, lo, hi, g);
      const VoxelLookup got(v);
      size_t missing = 0;
      for (const auto& w : want) missing += got.contains(w[0], w[1], w[2]) ? 0 : 1;
      EXPECT_EQ(missing, 0u) << describe(c) << " box at " << lo.x << " " << lo.y << " " << lo.z;
      // Nothing extra either: ties on faces, edges and corners follow the perturbation exactly.
      std::set<std::array<int64_t, 3>> wanted(want.begin(), want.end());
      uint64_t extra = 0;
      v.for_each_voxel([&](int64_t i, int64_t j, int64_t k) {
        if (!wanted.count({i, j, k}) && ++extra <= 3)
          ADD_FAILURE() << describe(c) << " extra voxel " << i << " " << j << " " << k;
      });
      EXPECT_EQ(extra, 0u) << describe(c) << " box at " << lo.x << " " << lo.y << " " << lo.z;
      EXPECT_TRUE(check_separation({box}, v, target_info(c.target).separation).separating)
          << describe(c);
    }
  }
}

TEST(Limits, MemoryBudgetAndBrickLimitRefuseWorkCleanly) {
  const Mesh m = test::make_sphere(1.0, {0, 0, 0});
  const Grid g = grid_for(m, 64);
  VoxelizeOptions o;
  o.engine = EngineKind::kEmbree;
  o.memory_budget = 1024;
  try {
    voxelize({m}, g, o);
    FAIL() << "expected kResourceExhausted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kResourceExhausted);
    EXPECT_NE(std::string(e.what()).find("memory_budget"), std::string::npos) << e.what();
  }
  o.memory_budget = uint64_t{1} << 30;
  o.max_bricks = 3;
  try {
    voxelize({m}, g, o);
    FAIL() << "expected kResourceExhausted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kResourceExhausted);
    EXPECT_NE(std::string(e.what()).find("max_bricks"), std::string::npos) << e.what();
  }
}

TEST(Cancellation, ACancelledJobStopsWithCancelled) {
  const Mesh m = test::load_cgal_mesh("bunny00");
  const Grid g = grid_for(m, 512);
  for (EngineKind e : {EngineKind::kEmbree, EngineKind::kProjection}) {
    CancelToken token;
    VoxelizeOptions o;
    o.engine = e;
    o.tile_size = 32;
    o.cancel = &token;
    int calls = 0;
    o.progress = [&](double) {
      if (++calls == 2) token.cancel();
    };
    const auto t0 = std::chrono::steady_clock::now();
    try {
      voxelize({m}, g, o);
      FAIL() << "expected kCancelled";
    } catch (const Error& err) {
      EXPECT_EQ(err.code(), StatusCode::kCancelled);
    }
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 30.0);
    CancelToken expired;
    expired.set_deadline(std::chrono::steady_clock::now());
    o.cancel = &expired;
    o.progress = nullptr;
    try {
      voxelize({m}, g, o);
      FAIL() << "expected kDeadlineExceeded";
    } catch (const Error& err) {
      EXPECT_EQ(err.code(), StatusCode::kDeadlineExceeded);
    }
  }
}

TEST(Options, InvalidOptionsAreRejectedNamingTheField) {
  VoxelizeOptions o;
  o.tile_size = 12;
  EXPECT_NE(validate(o).message().find("tile_size"), std::string::npos);
  o = {};
  o.engine = EngineKind::kProjection;
  o.target = Target::kDiagonals;
  EXPECT_TRUE(validate(o).ok());
  o.rays = RayMode::kShort;  // short rays are the Embree engine's
  EXPECT_NE(validate(o).message().find("options.rays"), std::string::npos);
  o = {};
  o.engine = EngineKind::kProjection;
  o.target = Target::kCover;
  EXPECT_NE(validate(o).message().find("options.engine"), std::string::npos);
  o = {};
  o.threads = -1;
  EXPECT_NE(validate(o).message().find("threads"), std::string::npos);
}

// Auto projects every segment target and foam, on triangles and quads; short rays go to Embree.
TEST(Auto, PicksProjectionUnlessShortRaysAreAsked) {
  const Mesh m = test::make_sphere(1.0, {0, 0, 0});
  const Grid g = grid_for(m, 32);
  VoxelizeOptions o;
  VoxelizeStats s;
  voxelize({m}, g, o, &s);
  EXPECT_EQ(s.engine_used, EngineKind::kProjection);
  o.target = Target::kEdges;
  voxelize({m}, g, o, &s);
  EXPECT_EQ(s.engine_used, EngineKind::kProjection);
  o.rays = RayMode::kShort;
  voxelize({m}, g, o, &s);
  EXPECT_EQ(s.engine_used, EngineKind::kEmbree);
  o.rays = RayMode::kLong;
  Mesh quads = test::make_box({0, 0, 0}, {1, 1, 1});
  quads.quads = {0, 2, 3, 1, 4, 5, 7, 6, 0, 1, 5, 4, 2, 6, 7, 3, 0, 4, 6, 2, 1, 3, 7, 5};
  quads.triangles.clear();
  const Mesh box = test::make_box({0, 0, 0}, {1, 1, 1});
  for (Target t : {Target::kCrosshair, Target::kDiagonals, Target::kFoam}) {
    o.target = t;
    const VoxelSet qv = voxelize({quads}, grid_for(quads, 16), o, &s);
    EXPECT_EQ(s.engine_used, EngineKind::kProjection);
    EXPECT_TRUE(check_separation({box}, qv, target_info(t).separation).separating);
    o.engine = EngineKind::kEmbree;
    EXPECT_TRUE(voxelize({quads}, grid_for(quads, 16), o).sorted_bricks() == qv.sorted_bricks())
        << target_info(t).name;
    o.engine = EngineKind::kAuto;
  }
}

}  // namespace
}  // namespace topovox

namespace topovox {
namespace {

// A target that contains another gives a superset of its voxels: crosshair is part of
// tunnel-free-18, which is part of tunnel-free-26, which also contains diagonals.
TEST(TunnelFree, ResultsContainThoseOfTheTargetsTheyContain) {
  std::mt19937 rng(31);
  Mesh m = test::load_cgal_mesh("fandisk");
  test::random_pose(m, rng);
  const Grid g = grid_for(m, 90);
  auto get = [&](Target t) {
    return test::voxelize_with({m}, g, {.target = t, .engine = EngineKind::kEmbree, .threads = 2});
  };
  const VoxelSet cross = get(Target::kCrosshair), diag = get(Target::kDiagonals),
                 tf18 = get(Target::kTunnelFree18), tf26 = get(Target::kTunnelFree26);
  auto subset = [](const VoxelSet& a, const VoxelSet& b) {
    const VoxelLookup in_b(b);
    uint64_t missing = 0;
    a.for_each_voxel([&](int64_t i, int64_t j, int64_t k) { missing += !in_b.contains(i, j, k); });
    return missing;
  };
  EXPECT_EQ(subset(cross, tf18), 0u);
  EXPECT_EQ(subset(tf18, tf26), 0u);
  EXPECT_EQ(subset(diag, tf26), 0u);
  EXPECT_GT(tf18.voxel_count(), cross.voxel_count());
  EXPECT_GT(tf26.voxel_count(), tf18.voxel_count());
}

}  // namespace
}  // namespace topovox

namespace topovox {
namespace {

// Foam's points depend on the seed alone: another seed moves them (a different pattern, still
// 6-separating), the same seed reproduces the result bit for bit.
TEST(Foam, SeedChoosesThePatternAndTheResultKeepsSeparating) {
  std::mt19937 rng(17);
  Mesh m = test::load_cgal_mesh("bunny00");
  test::random_pose(m, rng);
  const Grid g = grid_for(m, 80);
  VoxelizeOptions o;
  o.target = Target::kFoam;
  o.threads = 2;
  const auto a = voxelize({m}, g, o).sorted_bricks();
  o.tile_size = 16;
  o.threads = 1;
  const auto again = voxelize({m}, g, o).sorted_bricks();
  EXPECT_TRUE(a == again);
  o.foam_seed = 12345;
  const VoxelSet other = voxelize({m}, g, o);
  EXPECT_FALSE(a == other.sorted_bricks());
  EXPECT_TRUE(check_separation({m}, other, 6).separating);
  EXPECT_EQ(check_within_cover({m}, other).stray_voxels, 0u);
}

}  // namespace
}  // namespace topovox
