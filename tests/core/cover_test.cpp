// The cover target: the voxels whose closed box meets the surface, checked against an independent
// integer reference, against every other target, for 26-separation, determinism and contacts.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>

#include "support/test_meshes.h"
#include "support/voxelize_helpers.h"
#include "topovox/verify.h"
#include "topovox/voxelize.h"

namespace topovox {
namespace {

using Tri = std::array<std::array<int64_t, 3>, 3>;  // vertices in quarter voxels

const test::RunOptions kCover{.target = Target::kCover, .threads = 2};

using test::unit_grid;

// Reference: the separating axis theorem in integers (coordinates times 4), the box projected by
// brute force over its 8 corners. Closed sets: only a strict gap separates.
bool reference_meets(const Tri& t, int64_t i, int64_t j, int64_t k) {
  const int64_t lo[3] = {4 * i, 4 * j, 4 * k};
  std::vector<std::array<int64_t, 3>> axes = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  auto sub = [](const std::array<int64_t, 3>& a, const std::array<int64_t, 3>& b) {
    return std::array<int64_t, 3>{a[0] - b[0], a[1] - b[1], a[2] - b[2]};
  };
  auto cross = [](const std::array<int64_t, 3>& a, const std::array<int64_t, 3>& b) {
    return std::array<int64_t, 3>{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                                  a[0] * b[1] - a[1] * b[0]};
  };
  axes.push_back(cross(sub(t[1], t[0]), sub(t[2], t[0])));
  for (int e = 0; e < 3; ++e)
    for (int c = 0; c < 3; ++c) {
      std::array<int64_t, 3> unit{0, 0, 0};
      unit[size_t(c)] = 1;
      axes.push_back(cross(sub(t[size_t((e + 1) % 3)], t[size_t(e)]), unit));
    }
  for (const auto& a : axes) {
    auto dot = [&](int64_t x, int64_t y, int64_t z) { return a[0] * x + a[1] * y + a[2] * z; };
    int64_t tmin = INT64_MAX, tmax = INT64_MIN, bmin = INT64_MAX, bmax = INT64_MIN;
    for (const auto& p : t) {
      tmin = std::min(tmin, dot(p[0], p[1], p[2]));
      tmax = std::max(tmax, dot(p[0], p[1], p[2]));
    }
    for (int c = 0; c < 8; ++c) {
      const int64_t d = dot(lo[0] + 4 * (c & 1), lo[1] + 2 * (c & 2), lo[2] + (c & 4));
      bmin = std::min(bmin, d);
      bmax = std::max(bmax, d);
    }
    if (tmax < bmin || tmin > bmax) return false;
  }
  return true;
}

// The mesh's triangles (quads split as Embree does) in quarter voxels; vertices must be on the
// quarter lattice of a unit grid at the origin.
std::vector<Tri> quarter_triangles(const Mesh& m) {
  auto vertex = [&](uint32_t v) {
    std::array<int64_t, 3> p{};
    for (int a = 0; a < 3; ++a) {
      const double x = 4.0 * double(m.positions[3 * size_t(v) + size_t(a)]);
      EXPECT_EQ(x, std::round(x)) << "vertex off the quarter lattice";
      p[size_t(a)] = int64_t(std::llround(x));
    }
    return p;
  };
  std::vector<Tri> out;
  for (size_t t = 0; t < m.triangle_count(); ++t)
    out.push_back({vertex(m.triangles[3 * t]), vertex(m.triangles[3 * t + 1]),
                   vertex(m.triangles[3 * t + 2])});
  for (size_t q = 0; q < m.quad_count(); ++q) {
    const uint32_t* v = &m.quads[4 * q];
    out.push_back({vertex(v[0]), vertex(v[1]), vertex(v[3])});
    out.push_back({vertex(v[2]), vertex(v[3]), vertex(v[1])});
  }
  return out;
}

// Number of voxels of the grid where cover and the reference disagree (first one reported).
uint64_t mismatches_with_reference(const Mesh& m, const Grid& g, int tile = 128) {
  const VoxelSet v =
      test::voxelize_with({m}, g, {.target = Target::kCover, .threads = 2, .tile = tile});
  const VoxelLookup got(v);
  const std::vector<Tri> tris = quarter_triangles(m);
  uint64_t bad = 0;
  for (int64_t k = 0; k < g.dims[2]; ++k)
    for (int64_t j = 0; j < g.dims[1]; ++j)
      for (int64_t i = 0; i < g.dims[0]; ++i) {
        bool want = false;
        for (const Tri& t : tris) want = want || reference_meets(t, i, j, k);
        if (want != got.contains(i, j, k)) {
          if (bad == 0)
            ADD_FAILURE() << m.name << ": voxel " << i << " " << j << " " << k << " expected "
                          << want << [&] {
                               std::string r;
                               for (const Tri& t : tris)
                                 if (reference_meets(t, i, j, k))
                                   for (const auto& p : t)
                                     r += " (" + std::to_string(p[0]) + "," + std::to_string(p[1]) +
                                          "," + std::to_string(p[2]) + ")";
                               return r;
                             }();
          ++bad;
        }
      }
  return bad;
}

Mesh quarter_mesh(const std::vector<Tri>& tris, bool as_quads = false) {
  Mesh m;
  m.name = as_quads ? "random quads" : "random triangles";
  for (const Tri& t : tris)
    for (const auto& p : t)
      for (int64_t c : p) m.positions.push_back(float(double(c) / 4));
  const uint32_t n = uint32_t(m.positions.size() / 3);
  for (uint32_t v = 0; v < n; ++v) m.triangles.push_back(v);
  return m;
}

TEST(Cover, EqualsExactReferenceOnRandomQuarterLatticeTriangles) {
  std::mt19937 rng(2024);
  // Coordinates biased to integers (voxel faces, edges, corners) so that contacts are common; tiles
  // of 8 put tile boundaries inside the 10^3 grid.
  auto coordinate = [&]() -> int64_t {
    const int64_t q = std::uniform_int_distribution<int64_t>(-2, 42)(rng);
    return rng() % 2 ? 4 * (q / 4) : q;
  };
  for (int round = 0; round < 300; ++round) {
    std::vector<Tri> tris;
    for (int t = 0; t < 4; ++t) {
      Tri tri;
      for (auto& p : tri)
        for (auto& c : p) c = coordinate();
      if (t == 3 && round % 3 == 0) tri[2] = tri[1];  // degenerate: a segment
      if (t == 3 && round % 3 == 1)                   // degenerate: collinear points
        for (int a = 0; a < 3; ++a) tri[2][size_t(a)] = 2 * tri[1][size_t(a)] - tri[0][size_t(a)];
      tris.push_back(tri);
    }
    const Mesh m = quarter_mesh(tris);
    EXPECT_EQ(mismatches_with_reference(m, unit_grid(10), round % 2 ? 8 : 128), 0u)
        << "round " << round;
  }
}

TEST(Cover, EqualsExactReferenceOnRandomNonPlanarQuads) {
  std::mt19937 rng(77);
  for (int round = 0; round < 30; ++round) {
    Mesh m;
    m.name = "random quad";
    for (int v = 0; v < 8; ++v)
      for (int a = 0; a < 3; ++a)
        m.positions.push_back(float(std::uniform_int_distribution<int>(0, 24)(rng)) / 4);
    m.quads = {0, 1, 2, 3, 4, 5, 6, 7};
    EXPECT_EQ(mismatches_with_reference(m, unit_grid(6)), 0u) << "round " << round;
  }
}

TEST(Cover, EqualsExactReferenceOnLatticeAlignedBoxesAndOctahedra) {
  const std::vector<Mesh> meshes = {
      test::make_box({1, 1, 1}, {5, 4, 6}),          test::make_box({1.25, 0.5, 2}, {3.75, 6, 2.5}),
      test::make_octahedron(3, {4, 4, 4}),           test::make_octahedron(2.5, {3.5, 4, 3.75}),
      test::make_octahedron(2.25, {3.25, 3.5, 4.5}),
  };
  for (const Mesh& m : meshes) EXPECT_EQ(mismatches_with_reference(m, unit_grid(8), 8), 0u);
}

uint64_t missing_from(const VoxelSet& a, const VoxelSet& b) {
  const VoxelLookup in_b(b);
  uint64_t missing = 0;
  a.for_each_voxel([&](int64_t i, int64_t j, int64_t k) { missing += !in_b.contains(i, j, k); });
  return missing;
}

TEST(Cover, ContainsTheResultOfEveryOtherTarget) {
  std::mt19937 rng(5);
  Mesh bunny = test::load_cgal_mesh("bunny00");
  test::random_pose(bunny, rng);
  Mesh sphere = test::make_sphere(1.0, {0.1, -0.2, 0.3});
  test::random_pose(sphere, rng);
  for (const auto& [mesh, res] : {std::pair<const Mesh&, int>{bunny, 64}, {sphere, 37}}) {
    const Grid g = test::grid_for(mesh, res);
    const VoxelSet cover = test::voxelize_with({mesh}, g, kCover);
    for (Target t : test::kSegmentTargets) {
      const VoxelSet other = test::voxelize_with({mesh}, g, {.target = t, .threads = 2});
      ASSERT_GT(other.voxel_count(), 0u);
      EXPECT_EQ(missing_from(other, cover), 0u) << target_info(t).name << " at " << res;
      EXPECT_LE(other.voxel_count(), cover.voxel_count());
    }
  }
}

TEST(Cover, IsTwentySixSeparatingOnASphereAndOnBunny) {
  std::mt19937 rng(9);
  Mesh sphere = test::make_sphere(1.0, {0, 0, 0});
  test::random_pose(sphere, rng);
  const Mesh bunny = test::load_cgal_mesh("bunny00");
  for (const auto& [mesh, res] : {std::pair<const Mesh&, int>{sphere, 40}, {bunny, 128}}) {
    const VoxelSet v = test::voxelize_with({mesh}, test::grid_for(mesh, res), kCover);
    const SeparationReport sep = check_separation({mesh}, v, 26);
    EXPECT_TRUE(sep.separating) << sep.message << " leak at " << sep.leak[0] << " " << sep.leak[1]
                                << " " << sep.leak[2];
    EXPECT_GT(sep.inside_voxels, 0u);
    EXPECT_EQ(check_within_cover({mesh}, v).stray_voxels, 0u);
  }
}

TEST(Cover, ResultsAreIdenticalWithOneAndTwoThreads) {
  std::mt19937 rng(11);
  Mesh bunny = test::load_cgal_mesh("bunny00");
  test::random_pose(bunny, rng);
  const Grid g = test::grid_for(bunny, 160);
  const auto one =
      test::voxelize_with({bunny}, g, {.target = Target::kCover, .threads = 1, .tile = 32})
          .sorted_bricks();
  const auto two =
      test::voxelize_with({bunny}, g, {.target = Target::kCover, .threads = 2, .tile = 32})
          .sorted_bricks();
  const auto big_tiles =
      test::voxelize_with({bunny}, g, {.target = Target::kCover, .threads = 2, .tile = 256})
          .sorted_bricks();
  ASSERT_FALSE(one.empty());
  EXPECT_TRUE(one == two);
  EXPECT_TRUE(one == big_tiles);
}

TEST(Cover, MarksAVoxelTouchedOnlyAtItsCorner) {
  // In the plane x + y + z = 6, which meets voxel (2,2,2) = [2,3]^3 only at its corner (2,2,2).
  const Mesh m = test::make_triangle({2, 2, 2}, {3.5, 2.5, 0}, {0.5, 3.5, 2});
  const VoxelLookup got(test::voxelize_with({m}, unit_grid(5), kCover));
  EXPECT_TRUE(got.contains(2, 2, 2));
  EXPECT_FALSE(got.contains(3, 2, 2));
  // All eight voxels sharing the corner hold the vertex.
  for (int c = 0; c < 8; ++c)
    EXPECT_TRUE(got.contains(1 + (c & 1), 1 + (c >> 1 & 1), 1 + (c >> 2)));
}

TEST(Cover, MarksAVoxelTouchedOnlyAlongAnEdgeAndNotOneMissedByATinyGap) {
  // x + y <= 0 on the triangle, equality only at (0,0,0.5) on voxel (0,0,0)'s edge x = y = 0: only
  // the edge axis (1,1,0) can tell. Moving the grid origin by 1e-300 opens a gap of 1e-300 there.
  const Mesh m = test::make_triangle({0, 0, 0.5}, {-3, 1, 0}, {1, -3, 1});
  EXPECT_TRUE(VoxelLookup(test::voxelize_with({m}, unit_grid(3), kCover)).contains(0, 0, 0));
  Grid shifted = unit_grid(3);
  shifted.origin = {1e-300, 1e-300, 0};
  EXPECT_FALSE(VoxelLookup(test::voxelize_with({m}, shifted, kCover)).contains(0, 0, 0));
  shifted.origin = {-1e-300, -1e-300, 0};  // now it crosses the edge by 1e-300
  EXPECT_TRUE(VoxelLookup(test::voxelize_with({m}, shifted, kCover)).contains(0, 0, 0));
}

TEST(Cover, IsInTheCatalogueAndRejectsEnginesAndShortRays) {
  const TargetInfo& info = target_info(Target::kCover);
  EXPECT_EQ(info.name, "cover");
  EXPECT_EQ(info.separation, 26);
  EXPECT_EQ(info.tunnel_free, 0);
  EXPECT_EQ(parse_target("cover"), Target::kCover);
  VoxelizeOptions o;
  o.target = Target::kCover;
  EXPECT_TRUE(validate(o).ok());
  for (EngineKind e : {EngineKind::kEmbree, EngineKind::kProjection}) {
    o.engine = e;
    EXPECT_EQ(validate(o).code(), StatusCode::kInvalidArgument);
    EXPECT_NE(validate(o).message().find("options.engine"), std::string::npos);
  }
  o.engine = EngineKind::kAuto;
  o.rays = RayMode::kShort;
  EXPECT_EQ(validate(o).code(), StatusCode::kInvalidArgument);
  EXPECT_NE(validate(o).message().find("options.rays"), std::string::npos);
  VoxelizeStats stats;
  VoxelizeOptions ok;
  ok.target = Target::kCover;
  const Mesh m = test::make_box({1, 1, 1}, {3, 3, 3});
  voxelize({m}, unit_grid(4), ok, &stats);
  EXPECT_EQ(stats.engine_used, EngineKind::kAuto);  // cover's engine is no EngineKind
}

}  // namespace
}  // namespace topovox
