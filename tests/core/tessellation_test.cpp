// Tessellation independence: under the perturbation rule the voxels depend on the surface, not on
// how it is cut into triangles. Vertices sit on a 1/4-voxel lattice so that every split point is
// exact in float and the split surface is the same point set.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

#include "support/test_meshes.h"
#include "support/voxelize_helpers.h"
#include "topovox/voxel_set.h"
#include "topovox/voxelize.h"

namespace topovox {
namespace {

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
  const Grid g = test::unit_grid(24);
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
    for (Target t : test::kSegmentTargets)
      for (EngineKind e : {EngineKind::kEmbree, EngineKind::kProjection})
        EXPECT_TRUE(test::voxelize_with({a}, g, t, e).sorted_bricks() ==
                    test::voxelize_with({b}, g, t, e).sorted_bricks())
            << target_info(t).name << " " << engine_name(e) << " quad " << c;
  }
  EXPECT_EQ(planar, 60);
}

TEST(Tessellation, SplittingEveryTriangleIntoFourKeepsTheVoxels) {
  const Grid g = test::unit_grid(24);
  std::mt19937 rng(9);
  std::vector<Mesh> meshes = {test::make_box({4, 4.5, 5.25}, {17, 14.75, 19}),
                              test::make_octahedron(7.5, {12, 12.5, 12.25})};
  for (int i = 0; i < (test::kSanitizedBuild ? 4 : 12); ++i)
    meshes.push_back(random_tetrahedron(rng, 2, 21));
  for (size_t i = 0; i < meshes.size(); ++i) {
    const Mesh& m = meshes[i];
    const Mesh m4 = split4(m), m16 = split4(m4);
    // The projection engine is exact (core/oracle_test.cpp): independent of the tessellation.
    const auto p =
        test::voxelize_with({m}, g, Target::kCrosshair, EngineKind::kProjection).sorted_bricks();
    EXPECT_TRUE(
        p ==
        test::voxelize_with({m4}, g, Target::kCrosshair, EngineKind::kProjection).sorted_bricks())
        << m.name << i;
    EXPECT_TRUE(
        p ==
        test::voxelize_with({m16}, g, Target::kCrosshair, EngineKind::kProjection).sorted_bricks())
        << m.name << i;
    for (Target t : test::kSegmentTargets)
      for (EngineKind e : {EngineKind::kEmbree, EngineKind::kProjection}) {
        const auto base = test::voxelize_with({m}, g, t, e).sorted_bricks();
        EXPECT_TRUE(base == test::voxelize_with({m4}, g, t, e).sorted_bricks())
            << target_info(t).name << " " << m.name;
        EXPECT_TRUE(base == test::voxelize_with({m16}, g, t, e).sorted_bricks())
            << target_info(t).name << " " << m.name;
        EXPECT_TRUE(base == test::voxelize_with({m}, g, t, EngineKind::kEmbree).sorted_bricks())
            << target_info(t).name << m.name;
      }
    EXPECT_TRUE(
        p == test::voxelize_with({m}, g, Target::kCrosshair, EngineKind::kEmbree).sorted_bricks())
        << m.name;
  }
}

// The same sphere tessellated twice: the second refines a random cap (every triangle there split
// into 4, the new vertices pushed out onto the sphere). Away from the cap the two surfaces are the
// same triangles, and there the voxels must be the same; inside it they may differ.
TEST(Tessellation, SphereRefinedInACapKeepsTheVoxelsWhereTheSurfacesCoincide) {
  std::mt19937 rng(31);
  std::normal_distribution<double> nd;
  for (int round = 0; round < 3; ++round) {
    const Vec3d c{0.1 * nd(rng), 0.1 * nd(rng), 0.1 * nd(rng)};
    Vec3d u{nd(rng), nd(rng), nd(rng)};
    const double ul = std::sqrt(u.x * u.x + u.y * u.y + u.z * u.z);
    u = {u.x / ul, u.y / ul, u.z / ul};
    const double r = 1.0;
    const Mesh a = test::make_sphere(r, c, 40, 20);
    Mesh b;
    b.name = "sphere, refined cap";
    b.positions = a.positions;
    auto vertex = [](const Mesh& m, uint32_t i) {
      return Vec3d{m.positions[3 * i], m.positions[3 * i + 1], m.positions[3 * i + 2]};
    };
    std::vector<std::array<Vec3d, 3>> changed;  // triangles of either mesh that are not shared
    for (size_t t = 0; t < a.triangle_count(); ++t) {
      const uint32_t* v = &a.triangles[3 * t];
      const Vec3d p[3] = {vertex(a, v[0]), vertex(a, v[1]), vertex(a, v[2])};
      bool cap = true;
      for (const Vec3d& q : p)
        cap = cap && (q.x - c.x) * u.x + (q.y - c.y) * u.y + (q.z - c.z) * u.z > 0.3;
      if (!cap) {
        b.triangles.insert(b.triangles.end(), {v[0], v[1], v[2]});
        continue;
      }
      changed.push_back({p[0], p[1], p[2]});
      uint32_t m[3];
      Vec3d mp[3];
      for (int e = 0; e < 3; ++e) {
        const Vec3d x = p[e], y = p[(e + 1) % 3];
        Vec3d q{0.5 * (x.x + y.x) - c.x, 0.5 * (x.y + y.y) - c.y, 0.5 * (x.z + y.z) - c.z};
        const double ql = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z);
        mp[e] = {c.x + r * q.x / ql, c.y + r * q.y / ql, c.z + r * q.z / ql};
        m[e] = uint32_t(b.vertex_count());
        b.positions.insert(b.positions.end(), {float(mp[e].x), float(mp[e].y), float(mp[e].z)});
        mp[e] = vertex(b, m[e]);
      }
      const uint32_t kids[4][3] = {
          {v[0], m[0], m[2]}, {m[0], v[1], m[1]}, {m[2], m[1], v[2]}, {m[0], m[1], m[2]}};
      for (const auto& k : kids) {
        b.triangles.insert(b.triangles.end(), {k[0], k[1], k[2]});
        changed.push_back({vertex(b, k[0]), vertex(b, k[1]), vertex(b, k[2])});
      }
    }
    ASSERT_GT(changed.size(), 20u);
    const Grid g = test::grid_for(a, round == 0 && !test::kSanitizedBuild ? 90 : 40);
    // Lattice bounds of the changed triangles, grown by one voxel.
    std::vector<std::array<double, 6>> boxes;
    for (const auto& t : changed) {
      std::array<double, 6> bx{1e300, 1e300, 1e300, -1e300, -1e300, -1e300};
      for (const Vec3d& p : t) {
        const Vec3d l = g.lattice_from_world(p);
        const double q[3] = {l.x, l.y, l.z};
        for (int i = 0; i < 3; ++i)
          bx[i] = std::min(bx[i], q[i] - 1), bx[3 + i] = std::max(bx[3 + i], q[i] + 1);
      }
      boxes.push_back(bx);
    }
    auto coincide = [&](int64_t i, int64_t j, int64_t k) {
      const double v[3] = {double(i), double(j), double(k)};
      for (const auto& bx : boxes) {
        bool apart = false;
        for (int x = 0; x < 3 && !apart; ++x) apart = v[x] + 1 < bx[x] || v[x] > bx[3 + x];
        if (!apart) return false;
      }
      return true;
    };
    uint64_t cap_differences = 0;
    for (Target t : test::kSegmentTargets)
      for (EngineKind e : {EngineKind::kEmbree, EngineKind::kProjection}) {
        const VoxelSet va = test::voxelize_with({a}, g, t, e),
                       vb = test::voxelize_with({b}, g, t, e);
        const VoxelLookup la(va), lb(vb);
        uint64_t compared = 0, differ = 0, differ_in_cap = 0;
        auto check = [&](const VoxelLookup& other) {
          return [&](int64_t i, int64_t j, int64_t k) {
            if (other.contains(i, j, k)) return;
            if (coincide(i, j, k))
              ++differ;
            else
              ++differ_in_cap;
          };
        };
        va.for_each_voxel([&](int64_t i, int64_t j, int64_t k) { compared += coincide(i, j, k); });
        va.for_each_voxel(check(lb));
        vb.for_each_voxel(check(la));
        const std::string what = std::string(target_info(t).name) + " " + engine_name(e) +
                                 " round " + std::to_string(round);
        EXPECT_EQ(differ, 0u) << what;
        EXPECT_GT(compared, va.voxel_count() / 2) << what;  // most of the sphere is compared
        cap_differences += differ_in_cap;
      }
    EXPECT_GT(cap_differences, 0u) << "round " << round;  // the cap is a different surface
  }
}

}  // namespace
}  // namespace topovox
