// Tessellation independence: under the perturbation rule the voxels depend on the surface, not on
// how it is cut into triangles. Vertices sit on a 1/4-voxel lattice so that every split point is
// exact in float and the split surface is the same point set.
#include <gtest/gtest.h>

#include <map>
#include <random>

#include "support/test_meshes.h"
#include "topovox/voxelize.h"

namespace topovox {
namespace {

const Target kSegmentTargets[] = {Target::kCrosshair,    Target::kDiagonals,
                                  Target::kEdges,        Target::kSingleDiagonal,
                                  Target::kTunnelFree18, Target::kTunnelFree26};

Grid lattice_grid(int64_t n) {
  GridSpec spec;
  spec.origin = Vec3d{0, 0, 0};
  spec.voxel_size = 1.0;
  spec.dims = std::array<int64_t, 3>{n, n, n};
  return make_grid(spec, {});
}

std::vector<Brick> run(const Mesh& m, const Grid& g, Target t, EngineKind e) {
  VoxelizeOptions o;
  o.target = t;
  o.engine = e;
  return voxelize({m}, g, o).sorted_bricks();
}

// Splits every triangle into 4 at its edge midpoints (shared midpoints, so it stays watertight).
Mesh split4(const Mesh& in) {
  Mesh out;
  out.name = in.name + "/4";
  out.positions = in.positions;
  std::map<std::pair<uint32_t, uint32_t>, uint32_t> mids;
  auto mid = [&](uint32_t a, uint32_t b) {
    const auto key = std::minmax(a, b);
    auto it = mids.find(key);
    if (it != mids.end()) return it->second;
    const uint32_t id = uint32_t(out.positions.size() / 3);
    for (int c = 0; c < 3; ++c)
      out.positions.push_back(0.5f * (in.positions[3 * a + c] + in.positions[3 * b + c]));
    mids.emplace(key, id);
    return id;
  };
  for (size_t t = 0; t < in.triangle_count(); ++t) {
    const uint32_t a = in.triangles[3 * t], b = in.triangles[3 * t + 1],
                   c = in.triangles[3 * t + 2];
    const uint32_t ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
    out.triangles.insert(out.triangles.end(), {a, ab, ca, ab, b, bc, ca, bc, c, ab, bc, ca});
  }
  return out;
}

// A closed tetrahedron with random vertices on the 1/4 lattice, outward facing.
Mesh random_tetrahedron(std::mt19937& rng, double lo, double hi) {
  std::uniform_int_distribution<int> q(int(lo * 4), int(hi * 4));
  Mesh m;
  m.name = "tetrahedron";
  for (int v = 0; v < 4; ++v)
    for (int c = 0; c < 3; ++c) m.positions.push_back(float(q(rng)) / 4.0f);
  auto p = [&](int v) { return m.vertex(size_t(v)); };
  const Vec3d a = p(0), b = p(1), c = p(2), d = p(3);
  const double vol = ((b.x - a.x) * ((c.y - a.y) * (d.z - a.z) - (c.z - a.z) * (d.y - a.y)) -
                      (b.y - a.y) * ((c.x - a.x) * (d.z - a.z) - (c.z - a.z) * (d.x - a.x)) +
                      (b.z - a.z) * ((c.x - a.x) * (d.y - a.y) - (c.y - a.y) * (d.x - a.x)));
  if (vol > 0)
    m.triangles = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
  else
    m.triangles = {0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2};
  return m;
}

TEST(Tessellation, APlanarQuadSplitAlongEitherDiagonalGivesTheSameVoxels) {
  const Grid g = lattice_grid(24);
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> q(8, 80);  // quarter-lattice coordinates in [2, 20]
  int planar = 0;
  for (int c = 0; c < 60; ++c) {
    // A parallelogram p0, p1 = p0 + u, p2 = p0 + u + w, p3 = p0 + w: planar by construction.
    float p0[3], u[3], w[3];
    for (int i = 0; i < 3; ++i) {
      p0[i] = float(q(rng)) / 4.0f * 0.5f + 2.0f;
      u[i] = float(q(rng) - 44) / 8.0f;
      w[i] = float(q(rng) - 44) / 8.0f;
    }
    Mesh a;
    a.name = "quad";
    for (int v = 0; v < 4; ++v)
      for (int i = 0; i < 3; ++i)
        a.positions.push_back(p0[i] + ((v == 1 || v == 2) ? u[i] : 0.f) + (v >= 2 ? w[i] : 0.f));
    Mesh b = a;
    a.triangles = {0, 1, 2, 0, 2, 3};
    b.triangles = {0, 1, 3, 1, 2, 3};
    ++planar;
    for (Target t : kSegmentTargets)
      EXPECT_TRUE(run(a, g, t, EngineKind::kEmbree) == run(b, g, t, EngineKind::kEmbree))
          << target_info(t).name << " quad " << c;
    EXPECT_TRUE(run(a, g, Target::kCrosshair, EngineKind::kProjection) ==
                run(b, g, Target::kCrosshair, EngineKind::kProjection))
        << "projection quad " << c;
  }
  EXPECT_EQ(planar, 60);
}

TEST(Tessellation, SplittingEveryTriangleIntoFourKeepsTheVoxels) {
  const Grid g = lattice_grid(24);
  std::mt19937 rng(9);
  std::vector<Mesh> meshes = {test::make_box({4, 4.5, 5.25}, {17, 14.75, 19}),
                              test::make_octahedron(7.5, {12, 12.5, 12.25})};
  for (int i = 0; i < 12; ++i) meshes.push_back(random_tetrahedron(rng, 2, 21));
  for (size_t i = 0; i < meshes.size(); ++i) {
    const Mesh& m = meshes[i];
    const Mesh m4 = split4(m), m16 = split4(m4);
    // The projection engine is exact (core/oracle_test.cpp): independent of the tessellation.
    const auto p = run(m, g, Target::kCrosshair, EngineKind::kProjection);
    EXPECT_TRUE(p == run(m4, g, Target::kCrosshair, EngineKind::kProjection)) << m.name << i;
    EXPECT_TRUE(p == run(m16, g, Target::kCrosshair, EngineKind::kProjection)) << m.name << i;
    for (Target t : kSegmentTargets) {
      const auto base = run(m, g, t, EngineKind::kEmbree);
      EXPECT_TRUE(base == run(m4, g, t, EngineKind::kEmbree))
          << target_info(t).name << " " << m.name;
      EXPECT_TRUE(base == run(m16, g, t, EngineKind::kEmbree))
          << target_info(t).name << " " << m.name;
    }
    EXPECT_TRUE(p == run(m, g, Target::kCrosshair, EngineKind::kEmbree)) << m.name;
  }
}

}  // namespace
}  // namespace topovox
