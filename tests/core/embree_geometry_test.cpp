// Geometry only the Embree engine intersects: Catmull-Clark subdivision surfaces (sharp creases
// give back the control mesh exactly) and curve tubes (a closed Bezier loop is a torus), checked
// against exact references and by separation with an inside test written here.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "support/flood.h"
#include "support/test_meshes.h"
#include "support/voxelize_helpers.h"
#include "topovox/scene.h"
#include "topovox/verify.h"
#include "topovox/voxelize.h"

namespace topovox {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Rotation about the axis (1, 1, 1)/sqrt(3) by `angle`, then a shift.
Vec3d place(const Vec3d& p, double angle, const Vec3d& shift) {
  const double c = std::cos(angle), s = std::sin(angle), k = (1 - c) / 3, q = s / std::sqrt(3.0);
  return {(c + k) * p.x + (k - q) * p.y + (k + q) * p.z + shift.x,
          (k + q) * p.x + (c + k) * p.y + (k - q) * p.z + shift.y,
          (k - q) * p.x + (k + q) * p.y + (c + k) * p.z + shift.z};
}

// The cube [-1, 1]^3 as 8 vertices and 6 outward quads, placed.
SubdivisionMesh cube(double angle, const Vec3d& shift) {
  SubdivisionMesh m;
  m.name = "cube";
  for (int i = 0; i < 8; ++i) {
    const Vec3d p =
        place({(i & 1) ? 1.0 : -1.0, (i & 2) ? 1.0 : -1.0, (i & 4) ? 1.0 : -1.0}, angle, shift);
    m.positions.insert(m.positions.end(), {float(p.x), float(p.y), float(p.z)});
  }
  m.indices = {0, 2, 3, 1, 4, 5, 7, 6, 0, 1, 5, 4, 2, 6, 7, 3, 0, 4, 6, 2, 1, 3, 7, 5};
  m.face_sizes = {4, 4, 4, 4, 4, 4};
  return m;
}

Mesh as_triangles(const SubdivisionMesh& s) {
  Mesh m;
  m.name = "cube triangles";
  m.positions = s.positions;
  for (size_t f = 0; f < 6; ++f) {
    const uint32_t* q = &s.indices[4 * f];
    m.triangles.insert(m.triangles.end(), {q[0], q[1], q[2], q[0], q[2], q[3]});
  }
  return m;
}

// Flood leaks (see support/flood.h) with inside decided at voxel centres.
template <typename Inside>
std::pair<uint64_t, uint64_t> leaks(const Grid& g, const VoxelSet& v, int k, Inside inside) {
  auto at = [&](int64_t i, int64_t j, int64_t l) {
    return inside(g.world_from_lattice({double(i) + 0.5, double(j) + 0.5, double(l) + 0.5}));
  };
  return test::flood_leaks(g, v, k, at, at);
}

// All edges infinitely sharp: the limit surface is the control cube itself, so the voxels are
// those of its 12 triangles (exact, projection engine) up to Embree's float at piece ends.
TEST(Subdivision, SharpCreasesGiveTheControlMeshBack) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 2 * kPi), d(-0.1, 0.1);
  for (int round = 0; round < 3; ++round) {
    SubdivisionMesh m = cube(u(rng), {d(rng), d(rng), d(rng)});
    m.crease_edges = {0, 1, 2, 3, 4, 5, 6, 7, 0, 2, 1, 3, 4, 6, 5, 7, 0, 4, 1, 5, 2, 6, 3, 7};
    m.crease_weights.assign(12, std::numeric_limits<float>::infinity());
    ASSERT_TRUE(validate(m).ok()) << validate(m).message();
    Scene sub, tri;
    sub.subdivision.push_back(m);
    tri.meshes.push_back(as_triangles(m));
    const Grid g = test::grid_for(tri, 48);
    for (Target t : {Target::kCrosshair, Target::kDiagonals}) {
      const VoxelSet a = test::voxelize_with(sub, g, t), b = test::voxelize_with(tri, g, t);
      const VoxelLookup la(a), lb(b);
      uint64_t differ = 0;
      a.for_each_voxel([&](int64_t i, int64_t j, int64_t k) { differ += !lb.contains(i, j, k); });
      b.for_each_voxel([&](int64_t i, int64_t j, int64_t k) { differ += !la.contains(i, j, k); });
      EXPECT_GT(a.voxel_count(), 2000u);
      EXPECT_LE(differ, b.voxel_count() / 200) << target_info(t).name << " round " << round;
    }
  }
}

// The smooth limit of a cube is a closed rounded solid inside its cage and around its centre:
// crosshair is 6-separating and diagonals 26-separating there.
TEST(Subdivision, SmoothLimitSurfaceIsSeparating) {
  const Vec3d c{0.03, -0.02, 0.01};
  SubdivisionMesh m = cube(0.4, c);
  Scene s;
  s.subdivision.push_back(m);
  const Grid g = test::grid_for(s, 40);
  auto inside = [&](const Vec3d& p) {  // well inside the limit surface (it passes |p - c| ~ 0.6)
    return std::hypot(p.x - c.x, p.y - c.y, p.z - c.z) < 0.35;
  };
  for (Target t : {Target::kCrosshair, Target::kDiagonals}) {
    const VoxelSet v = test::voxelize_with(s, g, t);
    const auto [leak, inner] = leaks(g, v, target_info(t).separation, inside);
    EXPECT_EQ(leak, 0u) << target_info(t).name;
    EXPECT_GT(inner, 50u) << target_info(t).name;
    // Every voxel lies inside the cage's bounds (grown by a voxel).
    v.for_each_voxel([&](int64_t i, int64_t j, int64_t k) {
      const Vec3d p = g.world_from_lattice({double(i) + 0.5, double(j) + 0.5, double(k) + 0.5});
      ASSERT_LT(std::hypot(p.x - c.x, p.y - c.y, p.z - c.z), std::sqrt(3.0) + 2 * g.voxel_size);
    });
  }
}

// A closed loop of Bezier segments around a circle, as a tube of radius r: a torus, made of
// Embree round curves. Crosshair separates its inside (near the centre circle) from the outside,
// and every target agrees with the analytic torus except where the two surfaces differ (the
// Bezier circle is within 3e-4 of the ring radius; Embree approximates the swept sphere, and a
// line may slip through a segment joint on the inside of the bend: the 26-separating targets can
// lose a voxel or two there, see README).
TEST(Tubes, ABezierLoopIsATorus) {
  const double R = 1.0, r = 0.3;
  Curves c;
  c.name = "loop";
  const int n = 8;
  const double k = 4.0 / 3.0 * std::tan(kPi / (2 * n));  // Bezier handle for an arc of 2 pi / n
  for (int i = 0; i < n; ++i) {
    const double a0 = 2 * kPi * i / n, a1 = 2 * kPi * (i + 1) / n;
    const Vec3d p0{R * std::cos(a0), R * std::sin(a0), 0},
        p3{R * std::cos(a1), R * std::sin(a1), 0};
    const Vec3d p1{p0.x - k * R * std::sin(a0), p0.y + k * R * std::cos(a0), 0};
    const Vec3d p2{p3.x + k * R * std::sin(a1), p3.y - k * R * std::cos(a1), 0};
    for (const Vec3d& p : {p0, p1, p2})
      c.points.insert(c.points.end(), {float(p.x), float(p.y), float(p.z), float(r)});
    c.segments.push_back(uint32_t(3 * i));
  }
  c.points.insert(c.points.end(), {float(R), 0, 0, float(r)});  // closes the loop at point 3n
  ASSERT_TRUE(validate(c).ok()) << validate(c).message();
  Scene tube, torus;
  tube.curves.push_back(c);
  Analytic t;
  t.kind = Analytic::Kind::kTorus;
  t.a = R, t.b = r;
  torus.analytic.push_back(t);
  const Grid g = test::grid_for(torus, 60);
  auto inside = [&](const Vec3d& p) { return std::hypot(std::hypot(p.x, p.y) - R, p.z) < 0.8 * r; };
  for (Target tg : {Target::kCrosshair, Target::kDiagonals, Target::kTunnelFree26}) {
    const VoxelSet v = test::voxelize_with(tube, g, tg);
    if (tg == Target::kCrosshair) {
      const auto [leak, inner] = leaks(g, v, 6, inside);
      EXPECT_EQ(leak, 0u);
      EXPECT_GT(inner, 100u);
    }
    const VoxelSet a = test::voxelize_with(torus, g, tg);
    const VoxelLookup la(a), lv(v);
    uint64_t missing = 0, extra = 0;
    a.for_each_voxel([&](int64_t i, int64_t j, int64_t l) { missing += !lv.contains(i, j, l); });
    v.for_each_voxel([&](int64_t i, int64_t j, int64_t l) { extra += !la.contains(i, j, l); });
    EXPECT_LE(missing + extra, a.voxel_count() / 50) << target_info(tg).name;
    EXPECT_LE(missing, a.voxel_count() / 100) << target_info(tg).name;
  }
}

// A ribbon (Embree normal-oriented curve) with normals +z along a wavy path in the xy plane is a
// flat strip in that plane: crosshair keeps one voxel per z column, in one 26-connected piece,
// within a voxel of z = 0.
TEST(Tubes, ARibbonIsAFlatStrip) {
  Curves c;
  c.name = "ribbon";
  c.shape = Curves::Shape::kRibbon;
  c.basis = Curves::Basis::kCatmullRom;
  for (int i = 0; i < 12; ++i) {
    c.points.insert(c.points.end(), {float(0.3 * i), float(0.2 * std::sin(0.9 * i)), 0, 0.15f});
    c.normals.insert(c.normals.end(), {0, 0, 1});
  }
  for (uint32_t i = 0; i + 3 < 12; ++i) c.segments.push_back(i);
  ASSERT_TRUE(validate(c).ok()) << validate(c).message();
  Scene s;
  s.curves.push_back(c);
  const Grid g = test::grid_for(s, 80);
  const VoxelSet v = test::voxelize_with(s, g, Target::kCrosshair);
  ASSERT_GT(v.voxel_count(), 200u);
  EXPECT_EQ(max_voxels_per_column(v, 2), 1);
  EXPECT_EQ(connected_components(v, 26), 1u);
  v.for_each_voxel([&](int64_t i, int64_t j, int64_t k) {
    const Vec3d p = g.world_from_lattice({double(i) + 0.5, double(j) + 0.5, double(k) + 0.5});
    ASSERT_LE(std::fabs(p.z), g.voxel_size);
  });
  c.normals.pop_back();
  EXPECT_NE(validate(c).message().find("normals"), std::string::npos);
}

TEST(Subdivision, BadMeshesAreRejectedNamingTheField) {
  SubdivisionMesh m = cube(0, {0, 0, 0});
  m.face_sizes[2] = 2;
  EXPECT_NE(validate(m).message().find("face_sizes[2]"), std::string::npos);
  m = cube(0, {0, 0, 0});
  m.indices[5] = 8;
  EXPECT_NE(validate(m).message().find("indices[5]"), std::string::npos);
  m = cube(0, {0, 0, 0});
  m.crease_edges = {0, 1};
  EXPECT_NE(validate(m).message().find("crease_weights"), std::string::npos);
  m.crease_weights = {-1};
  EXPECT_NE(validate(m).message().find("crease_weights[0]"), std::string::npos);
  m = cube(0, {0, 0, 0});
  m.level_per_voxel = 100;
  EXPECT_NE(validate(m).message().find("level_per_voxel"), std::string::npos);
  // Cover, center and the projection engine cannot take them.
  Scene s;
  s.subdivision.push_back(cube(0, {0, 0, 0}));
  const Grid g = test::grid_for(s, 16);
  VoxelizeOptions o;
  o.target = Target::kCover;
  EXPECT_THROW(voxelize(s, g, o), Error);
  o.target = Target::kCrosshair;
  o.engine = EngineKind::kProjection;
  EXPECT_THROW(voxelize(s, g, o), Error);
}

}  // namespace
}  // namespace topovox
