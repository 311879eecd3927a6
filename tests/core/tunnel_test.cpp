// Tests of check_tunnel_free (core/src/verify): the targets that promise k-tunnel-freeness keep
// it on procedural and real meshes, the check finds real tunnels where a target promises none, and
// the exact segment/triangle test decides single-point touches and coplanar cases by the closed
// definition.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "support/test_meshes.h"
#include "support/voxelize_helpers.h"
#include "topovox/verify.h"
#include "topovox/voxel_set.h"
#include "topovox/voxelize.h"

namespace topovox {
namespace {

using V3 = std::array<int64_t, 3>;

using test::unit_grid;

std::string str(const V3& v) {
  return "(" + std::to_string(v[0]) + "," + std::to_string(v[1]) + "," + std::to_string(v[2]) + ")";
}

// Whether b - a is a k-neighbour offset.
bool are_k_neighbours(const V3& a, const V3& b, int k) {
  int nonzero = 0;
  for (int i = 0; i < 3; ++i) {
    const int64_t d = std::llabs(b[size_t(i)] - a[size_t(i)]);
    if (d > 1) return false;
    nonzero += d != 0;
  }
  return nonzero >= 1 && ((k == 6 && nonzero == 1) || (k == 18 && nonzero <= 2) || k == 26);
}

// Every voxel of the grid except `holes`.
VoxelSet all_but(const Grid& g, const std::vector<V3>& holes) {
  std::vector<V3> voxels;
  for (int64_t k = 0; k < g.dims[2]; ++k)
    for (int64_t j = 0; j < g.dims[1]; ++j)
      for (int64_t i = 0; i < g.dims[0]; ++i) {
        const V3 v{i, j, k};
        bool hole = false;
        for (const V3& h : holes) hole = hole || h == v;
        if (!hole) voxels.push_back(v);
      }
  return voxel_set_from_indices(g, voxels);
}

void expect_tunnel_free(const Mesh& mesh, const VoxelSet& v, int k, const std::string& what) {
  ASSERT_GT(v.voxel_count(), 0u) << what;
  const TunnelReport r = check_tunnel_free({mesh}, v, k);
  EXPECT_EQ(r.k, k);
  EXPECT_GT(r.segments_checked, 0u) << what;
  EXPECT_TRUE(r.tunnel_free) << what << " k=" << k << ": " << r.message;
}

std::vector<Mesh> procedural_meshes() {
  return {test::make_sphere(1.0, {0, 0, 0}), test::make_torus(1.0, 0.35, {0, 0, 0}),
          test::make_box({-1, -0.7, -0.4}, {1, 0.7, 0.4}), test::make_octahedron(1.0, {0, 0, 0})};
}

// ---- The targets keep their promise.

TEST(TunnelFree, CrosshairResultsAreSixTunnelFreeOnProceduralMeshesInRandomPoses) {
  std::mt19937 rng(2024);
  for (Mesh m : procedural_meshes()) {
    test::random_pose(m, rng);
    for (const int res : {24, 64}) {
      const Grid g = test::grid_for(m, res);
      for (const EngineKind e : {EngineKind::kAuto, EngineKind::kEmbree}) {
        expect_tunnel_free(
            m, test::voxelize_with({m}, g, Target::kCrosshair, e), 6,
            m.name + " at " + std::to_string(res) + (e == EngineKind::kAuto ? " auto" : " embree"));
      }
    }
  }
}

TEST(TunnelFree, TunnelFree18ResultsAreEighteenTunnelFreeOnProceduralMeshesInRandomPoses) {
  std::mt19937 rng(77);
  for (Mesh m : procedural_meshes()) {
    test::random_pose(m, rng);
    for (const int res : {24, 64}) {
      const Grid g = test::grid_for(m, res);
      const VoxelSet v = test::voxelize_with({m}, g, Target::kTunnelFree18, EngineKind::kEmbree);
      expect_tunnel_free(m, v, 18, m.name + " at " + std::to_string(res));
      expect_tunnel_free(m, v, 6, m.name + " at " + std::to_string(res));
    }
  }
}

TEST(TunnelFree, TunnelFree26ResultsAreTwentySixTunnelFreeOnProceduralMeshesInRandomPoses) {
  std::mt19937 rng(4242);
  for (Mesh m : procedural_meshes()) {
    test::random_pose(m, rng);
    for (const int res : {24, 64}) {
      const Grid g = test::grid_for(m, res);
      const VoxelSet v = test::voxelize_with({m}, g, Target::kTunnelFree26, EngineKind::kAuto);
      for (const int k : {26, 18, 6})
        expect_tunnel_free(m, v, k, m.name + " at " + std::to_string(res));
    }
  }
}

TEST(TunnelFree, EachTargetKeepsItsTunnelPromiseOnRealMeshesInRandomPoses) {
  std::mt19937 rng(99);
  for (const char* name : {"bunny00", "fandisk"}) {
    Mesh m = test::load_cgal_mesh(name);
    test::random_pose(m, rng);
    for (const int res : test::sweep({40, 96}, 1)) {
      const Grid g = test::grid_for(m, res);
      const std::string what = std::string(name) + " at " + std::to_string(res);
      expect_tunnel_free(m, test::voxelize_with({m}, g, Target::kCrosshair, EngineKind::kAuto), 6,
                         what);
      expect_tunnel_free(m, test::voxelize_with({m}, g, Target::kTunnelFree18, EngineKind::kEmbree),
                         18, what);
      expect_tunnel_free(m, test::voxelize_with({m}, g, Target::kTunnelFree26, EngineKind::kEmbree),
                         26, what);
    }
  }
}

// ---- The check finds tunnels.

// Checks that a reported tunnel is one: both voxels outside the result and k-neighbours.
void expect_real_pair(const TunnelReport& r, const VoxelSet& v, int k) {
  const VoxelLookup in(v);
  EXPECT_FALSE(in.contains(r.a[0], r.a[1], r.a[2])) << str(r.a);
  EXPECT_FALSE(in.contains(r.b[0], r.b[1], r.b[2])) << str(r.b);
  EXPECT_TRUE(are_k_neighbours(r.a, r.b, k)) << str(r.a) << " " << str(r.b);
  auto spelled = [](const V3& c) {  // as the message spells a voxel
    return "(" + std::to_string(c[0]) + ", " + std::to_string(c[1]) + ", " + std::to_string(c[2]) +
           ")";
  };
  EXPECT_NE(r.message.find(spelled(r.a) + " and " + spelled(r.b)), std::string::npos) << r.message;
}

TEST(TunnelFree, CrosshairIsNotTwentySixTunnelFreeOnATiltedPlane) {
  const Mesh plane = test::make_plane({0.1, 0.2, 0.3}, {0.31, 0.47, 0.83}, 1.0);
  const Grid g = test::grid_for(plane, 32);
  const VoxelSet v = test::voxelize_with({plane}, g, Target::kCrosshair, EngineKind::kAuto);
  expect_tunnel_free(plane, v, 6, "tilted plane");  // what crosshair does promise
  const TunnelReport r = check_tunnel_free({plane}, v, 26);
  ASSERT_FALSE(r.tunnel_free) << r.message;
  expect_real_pair(r, v, 26);
  // The two centres are on opposite sides of the plane (in lattice coordinates).
  const Vec3d p0 = g.lattice_from_world(plane.vertex(0)),
              p1 = g.lattice_from_world(plane.vertex(1)),
              p2 = g.lattice_from_world(plane.vertex(2));
  const Vec3d e1{p1.x - p0.x, p1.y - p0.y, p1.z - p0.z}, e2{p2.x - p0.x, p2.y - p0.y, p2.z - p0.z};
  const Vec3d n{e1.y * e2.z - e1.z * e2.y, e1.z * e2.x - e1.x * e2.z, e1.x * e2.y - e1.y * e2.x};
  auto side = [&](const V3& c) {
    return n.x * (double(c[0]) + 0.5 - p0.x) + n.y * (double(c[1]) + 0.5 - p0.y) +
           n.z * (double(c[2]) + 0.5 - p0.z);
  };
  EXPECT_LE(side(r.a) * side(r.b), 0.0) << str(r.a) << " " << str(r.b);
}

TEST(TunnelFree, CrosshairIsNotTwentySixTunnelFreeOnASphere) {
  std::mt19937 rng(5);
  Mesh sphere = test::make_sphere(1.0, {0, 0, 0});
  test::random_pose(sphere, rng);
  const Grid g = test::grid_for(sphere, 24);
  const VoxelSet v = test::voxelize_with({sphere}, g, Target::kCrosshair, EngineKind::kEmbree);
  const TunnelReport r = check_tunnel_free({sphere}, v, 26);
  ASSERT_FALSE(r.tunnel_free) << r.message;
  expect_real_pair(r, v, 26);
}

// A wall one voxel thick: the box [1.2, 8.8]^2 x [4.3, 4.7] lies in layer z = 4 of a unit grid.
struct ThinWall {
  Grid grid = unit_grid(10);
  Mesh mesh = test::make_box({1.2, 1.2, 4.3}, {8.8, 8.8, 4.7});
  std::vector<V3> layer;  // (i, j, 4) for i, j in [1, 8]: every voxel the wall meets
  ThinWall() {
    for (int64_t j = 1; j <= 8; ++j)
      for (int64_t i = 1; i <= 8; ++i) layer.push_back({i, j, 4});
  }
};

TEST(TunnelFree, ThinWallWithAVoxelRemovedHasATunnelThroughTheHole) {
  const ThinWall wall;
  const VoxelSet whole = voxel_set_from_indices(wall.grid, wall.layer);
  for (const int k : {6, 18, 26}) expect_tunnel_free(wall.mesh, whole, k, "whole wall");

  const V3 hole{4, 6, 4};
  std::vector<V3> holed;
  for (const V3& v : wall.layer)
    if (v != hole) holed.push_back(v);
  const VoxelSet v = voxel_set_from_indices(wall.grid, holed);
  for (const int k : {6, 18, 26}) {
    const TunnelReport r = check_tunnel_free({wall.mesh}, v, k);
    ASSERT_FALSE(r.tunnel_free) << "k=" << k;
    expect_real_pair(r, v, k);
    // One end is the hole, the other is across one of the wall's faces (z = 4.3 or 4.7).
    const bool a_is_hole = r.a == hole, b_is_hole = r.b == hole;
    EXPECT_TRUE(a_is_hole || b_is_hole) << "k=" << k << ": " << r.message;
    const V3& other = a_is_hole ? r.b : r.a;
    EXPECT_TRUE(other[2] == 3 || other[2] == 5) << "k=" << k << ": " << r.message;
    if (k == 6) {
      EXPECT_TRUE(other == (V3{4, 6, 3}) || other == (V3{4, 6, 5})) << r.message;
    }
    EXPECT_NE(r.message.find("(4, 6, 4)"), std::string::npos) << r.message;
  }
}

TEST(TunnelFree, EmptyResultOnASurfaceHasATunnel) {
  const ThinWall wall;
  const VoxelSet empty(wall.grid);
  for (const int k : {6, 18, 26}) {
    const TunnelReport r = check_tunnel_free({wall.mesh}, empty, k);
    EXPECT_FALSE(r.tunnel_free) << "k=" << k;
    EXPECT_TRUE(are_k_neighbours(r.a, r.b, k));
  }
}

// ---- The exact closed segment/triangle test, on the only free pair (0,0,0)-(1,0,0), whose
// segment runs from (0.5, 0.5, 0.5) to (1.5, 0.5, 0.5).

bool free_pair_has_tunnel(const Mesh& m) {
  const Grid g = unit_grid(4);
  const VoxelSet v = all_but(g, {{0, 0, 0}, {1, 0, 0}});
  const TunnelReport r = check_tunnel_free({m}, v, 6);
  if (!r.tunnel_free) {
    EXPECT_EQ(r.a, (V3{0, 0, 0}));
    EXPECT_EQ(r.b, (V3{1, 0, 0}));
  }
  return !r.tunnel_free;
}

TEST(TunnelFree, SegmentTouchingATriangleVertexMeetsIt) {
  EXPECT_TRUE(
      free_pair_has_tunnel(test::make_triangle({1, 0.5, 0.5}, {2.5, 0.2, 3}, {2.5, 3, 0.2})));
  // The vertex moved off the segment by 2^-20: no tunnel.
  EXPECT_FALSE(free_pair_has_tunnel(
      test::make_triangle({1, 0.5 + 0x1p-20, 0.5}, {2.5, 0.2 + 0x1p-20, 3}, {2.5, 3, 0.2})));
}

TEST(TunnelFree, SegmentEndingOnATriangleMeetsIt) {
  // The triangle in the plane x = 1.5 through the end (1.5, 0.5, 0.5) of the segment.
  EXPECT_TRUE(
      free_pair_has_tunnel(test::make_triangle({1.5, 0.25, 0.25}, {1.5, 3, 0.25}, {1.5, 0.25, 3})));
  EXPECT_FALSE(free_pair_has_tunnel(
      test::make_triangle({1.75, 0.25, 0.25}, {1.75, 3, 0.25}, {1.75, 0.25, 3})));
}

TEST(TunnelFree, CoplanarSegmentMeetsTriangleOnlyWhereTheyOverlap) {
  // Triangles in the plane z = 0.5 of the segment, with a vertex at x = 1.25 (on the segment) and
  // at x = 1.75 (past its end).
  EXPECT_TRUE(
      free_pair_has_tunnel(test::make_triangle({1.25, 0.5, 0.5}, {3, 0.25, 0.5}, {3, 3, 0.5})));
  EXPECT_FALSE(
      free_pair_has_tunnel(test::make_triangle({1.75, 0.5, 0.5}, {3, 0.25, 0.5}, {3, 3, 0.5})));
}

TEST(TunnelFree, ZeroAreaTriangleCrossingTheSegmentMeetsIt) {
  // All three vertices on the line x = 1, y = 0.5: the triangle is the segment z in [0, 1].
  EXPECT_TRUE(free_pair_has_tunnel(test::make_triangle({1, 0.5, 0}, {1, 0.5, 1}, {1, 0.5, 0.25})));
  EXPECT_FALSE(
      free_pair_has_tunnel(test::make_triangle({1, 0.5, 0.75}, {1, 0.5, 1}, {1, 0.5, 0.875})));
}

// ---- Arguments and limits.

TEST(TunnelFree, RejectsKOutsideSixEighteenTwentySix) {
  const ThinWall wall;
  const VoxelSet v = voxel_set_from_indices(wall.grid, wall.layer);
  for (const int k : {0, 4, 8, 7, 19, 27, -6}) {
    try {
      check_tunnel_free({wall.mesh}, v, k);
      ADD_FAILURE() << "k=" << k << " accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), StatusCode::kInvalidArgument) << "k=" << k;
    }
  }
}

TEST(TunnelFree, RefusesOverTwoToTheThirtyOneChecksBeforeWorking) {
  // One tilted quad across a 2048^3 grid: ~1.1e11 candidate checks.
  const Mesh plane = test::make_plane({0, 0, 0}, {0.3, 0.5, 0.8}, 1.0);
  const Grid g = test::grid_for(plane, 2048);
  const VoxelSet empty(g);
  const auto start = std::chrono::steady_clock::now();
  try {
    check_tunnel_free({plane}, empty, 26);
    ADD_FAILURE() << "accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kResourceExhausted) << e.what();
  }
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(1));
}

}  // namespace
}  // namespace topovox
