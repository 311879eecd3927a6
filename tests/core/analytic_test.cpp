// Analytic and user primitives: closed-form crossings with no tessellation. Checked against an
// inside test written here (separation), a fine tessellation (equal except where the two
// surfaces differ by more than the tessellation error), the lattice symmetries, the two engines
// against each other, and a primitive defined through the extension point.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

#include "support/flood.h"
#include "support/test_meshes.h"
#include "support/voxelize_helpers.h"
#include "topovox/scene.h"
#include "topovox/verify.h"
#include "topovox/voxelize.h"

namespace topovox {
namespace {

// The local frame's inside test, independent of the library's intersectors.
bool inside_local(const Analytic& s, double x, double y, double z) {
  const double a = s.a, b = s.b;
  switch (s.kind) {
    case Analytic::Kind::kSphere:
      return x * x + y * y + z * z < a * a;
    case Analytic::Kind::kEllipsoid:
      return x * x / (a * a) + y * y / (b * b) + z * z / (s.c * s.c) < 1;
    case Analytic::Kind::kBox:
      return std::fabs(x) < a && std::fabs(y) < b && std::fabs(z) < s.c;
    case Analytic::Kind::kCylinder:
      return x * x + y * y < a * a && std::fabs(z) < b;
    case Analytic::Kind::kCone: {
      const double r = a * (b - z) / (2 * b);
      return z > -b && z < b && x * x + y * y < r * r;
    }
    case Analytic::Kind::kCapsule: {
      const double c = std::clamp(z, -b, b);
      return x * x + y * y + (z - c) * (z - c) < a * a;
    }
    case Analytic::Kind::kTorus: {
      const double q = std::hypot(x, y) - a;
      return q * q + z * z < b * b;
    }
    case Analytic::Kind::kDisc:
      return false;
  }
  return false;
}

// World -> local by solving M p = w - t (Cramer's rule).
Vec3d to_local(const Affine& T, const Vec3d& w) {
  const auto& m = T.m;
  const double r[3] = {w.x - m[3], w.y - m[7], w.z - m[11]};
  auto det3 = [](double a, double b, double c, double d, double e, double f, double g, double h,
                 double i) {
    return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g);
  };
  const double det = det3(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
  return {det3(r[0], m[1], m[2], r[1], m[5], m[6], r[2], m[9], m[10]) / det,
          det3(m[0], r[0], m[2], m[4], r[1], m[6], m[8], r[2], m[10]) / det,
          det3(m[0], m[1], r[0], m[4], m[5], r[1], m[8], m[9], r[2]) / det};
}

bool inside(const Analytic& s, const Vec3d& w) {
  const Vec3d l = to_local(s.transform, w);
  return inside_local(s, l.x, l.y, l.z);
}

Vec3d centre_of(const Grid& g, int64_t i, int64_t j, int64_t k) {
  return g.world_from_lattice({double(i) + 0.5, double(j) + 0.5, double(k) + 0.5});
}

// k-separation: a flood from the grid's border through voxels outside the result (k-adjacency)
// must reach no voxel inside the shape. For the lattice targets a voxel outside the result has
// its whole target, centre included, on one side, so "inside" is its centre's side; foam's
// target avoids the centre, so there a leak is a reached voxel with all 8 corners inside.
// Returns the number of leaks, and of inside voxels (by centre) the flood could not reach.
std::pair<uint64_t, uint64_t> leaks(const Analytic& s, const Grid& g, const VoxelSet& v, int k,
                                    bool by_corners = false) {
  auto in = [&](int64_t i, int64_t j, int64_t l) { return inside(s, centre_of(g, i, j, l)); };
  auto leak = [&](int64_t i, int64_t j, int64_t l) {
    if (!by_corners) return in(i, j, l);
    for (int c = 0; c < 8; ++c)
      if (!inside(s, g.world_from_lattice(
                         {double(i + (c & 1)), double(j + ((c >> 1) & 1)), double(l + (c >> 2))})))
        return false;
    return true;
  };
  return test::flood_leaks(g, v, k, leak, in);
}

Affine random_transform(std::mt19937& rng, double stretch) {
  std::normal_distribution<double> nd;
  std::uniform_real_distribution<double> u(1 - stretch, 1 + stretch);
  // A random rotation (Gram-Schmidt of a Gaussian matrix), non-uniform scaling, a translation.
  double r[3][3];
  for (auto& row : r)
    for (double& x : row) x = nd(rng);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < i; ++j) {
      double d = 0;
      for (int c = 0; c < 3; ++c) d += r[i][c] * r[j][c];
      for (int c = 0; c < 3; ++c) r[i][c] -= d * r[j][c];
    }
    const double n = std::sqrt(r[i][0] * r[i][0] + r[i][1] * r[i][1] + r[i][2] * r[i][2]);
    for (int c = 0; c < 3; ++c) r[i][c] /= n;
  }
  const double sc[3] = {u(rng), u(rng), u(rng)};
  Affine a;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) a.m[size_t(4 * i + j)] = r[i][j] * sc[j];
    a.m[size_t(4 * i + 3)] = 0.05 * nd(rng);
  }
  return a;
}

TEST(Analytic, EveryKindAndTargetSeparatesInsideFromOutsideInRandomPoses) {
  std::mt19937 rng(2024);
  const Analytic::Kind kinds[] = {Analytic::Kind::kSphere, Analytic::Kind::kEllipsoid,
                                  Analytic::Kind::kBox,    Analytic::Kind::kCylinder,
                                  Analytic::Kind::kCone,   Analytic::Kind::kCapsule,
                                  Analytic::Kind::kTorus};
  for (Analytic::Kind kind : kinds) {
    Analytic s;
    s.kind = kind;
    s.a = 1.0, s.b = kind == Analytic::Kind::kTorus ? 0.35 : 0.8, s.c = 0.6;
    s.transform = random_transform(rng, 0.2);
    ASSERT_TRUE(validate(s).ok()) << validate(s).message();
    Scene scene;
    scene.analytic.push_back(s);
    const Grid g = test::grid_for(scene, 36);
    for (Target t : test::kSegmentTargets) {
      const VoxelSet v = test::voxelize_with(scene, g, t);
      ASSERT_GT(v.voxel_count(), 50u);
      const auto [leak, inner] = leaks(s, g, v, target_info(t).separation);
      EXPECT_EQ(leak, 0u) << analytic_kind_name(kind) << " " << target_info(t).name;
      EXPECT_GT(inner, 0u) << analytic_kind_name(kind) << " " << target_info(t).name;
    }
    // Foam (6-separating) and center (exactly the voxel centres inside).
    const VoxelSet foam = test::voxelize_with(scene, g, Target::kFoam);
    EXPECT_EQ(leaks(s, g, foam, 6, true).first, 0u) << analytic_kind_name(kind) << " foam";
    const VoxelSet center = test::voxelize_with(scene, g, Target::kCenter);
    const VoxelLookup c(center);
    uint64_t wrong = 0, count = 0;
    for (int64_t k = 0; k < g.dims[2]; ++k)
      for (int64_t j = 0; j < g.dims[1]; ++j)
        for (int64_t i = 0; i < g.dims[0]; ++i) {
          const bool want = inside(s, centre_of(g, i, j, k));
          count += want;
          wrong += want != c.contains(i, j, k);
        }
    EXPECT_GT(count, 100u) << analytic_kind_name(kind);
    EXPECT_EQ(wrong, 0u) << analytic_kind_name(kind) << " center";
  }
}

// Both engines (projection: the lines cast in closed form; Embree: user geometry whose crossings
// all pass through the intersection filter) give the same voxels.
TEST(Analytic, EmbreeUserGeometryEqualsProjection) {
  std::mt19937 rng(7);
  Scene scene;
  for (Analytic::Kind kind :
       {Analytic::Kind::kTorus, Analytic::Kind::kCone, Analytic::Kind::kBox}) {
    Analytic s;
    s.kind = kind;
    s.a = 1.0, s.b = 0.4, s.c = 0.7;
    s.transform = random_transform(rng, 0.3);
    s.transform.m[3] += 2.5 * double(scene.analytic.size());
    scene.analytic.push_back(s);
  }
  const Grid g = test::grid_for(scene, 70);
  for (Target t : {Target::kCrosshair, Target::kDiagonals, Target::kSingleDiagonal,
                   Target::kTunnelFree26, Target::kFoam}) {
    const auto a = test::voxelize_with(scene, g, t, EngineKind::kEmbree).sorted_bricks();
    const auto b = test::voxelize_with(scene, g, t, EngineKind::kProjection).sorted_bricks();
    EXPECT_FALSE(a.empty());
    EXPECT_TRUE(a == b) << target_info(t).name;
  }
  EXPECT_TRUE(
      test::voxelize_with(scene, g, {.engine = EngineKind::kEmbree, .rays = RayMode::kShort})
          .sorted_bricks() == test::voxelize_with(scene, g, Target::kCrosshair).sorted_bricks());
}

// Curved input with no tessellation against a fine tessellation of it: a voxel may differ only
// where one of its segments could be decided differently by two surfaces that far apart (the
// sagitta of the mesh): an end within that distance of the surface, or a segment that grazes it
// (its closest approach, sampled finely, within that distance).
void expect_equal_but_for_tessellation_error(const Scene& analytic, const Scene& tess,
                                             const std::function<double(const Vec3d&)>& dist,
                                             double eps, const std::string& what) {
  const Grid g = test::grid_for(tess, 64);
  for (Target t : {Target::kCrosshair, Target::kDiagonals}) {
    const VoxelSet va = test::voxelize_with(analytic, g, t), vb = test::voxelize_with(tess, g, t);
    const VoxelLookup la(va), lb(vb);
    uint64_t differ = 0, unexplained = 0;
    auto explained = [&](int64_t i, int64_t j, int64_t k) {
      // The voxel's segments as (end, end) in lattice space.
      std::vector<std::pair<Vec3d, Vec3d>> segs;
      const Vec3d m{double(i) + 0.5, double(j) + 0.5, double(k) + 0.5};
      if (t == Target::kCrosshair) {
        for (int a = 0; a < 3; ++a) {
          Vec3d p = m, q = m;
          p[a] -= 0.5, q[a] += 0.5;
          segs.push_back({p, q});
        }
      } else {
        for (int d = 0; d < 4; ++d) {
          const Vec3d p{double(i) + (d & 1), double(j) + ((d >> 1) & 1), double(k)};
          const Vec3d q{double(i) + 1 - (d & 1), double(j) + 1 - ((d >> 1) & 1), double(k) + 1};
          segs.push_back({p, q});
        }
      }
      for (const auto& [p, q] : segs) {
        const Vec3d pw = g.world_from_lattice(p), qw = g.world_from_lattice(q);
        for (int k2 = 0; k2 <= 400; ++k2) {
          const double u = k2 / 400.0;
          if (dist({pw.x + u * (qw.x - pw.x), pw.y + u * (qw.y - pw.y),
                    pw.z + u * (qw.z - pw.z)}) <= eps)
            return true;
        }
      }
      return false;
    };
    auto check = [&](const VoxelLookup& other) {
      return [&](int64_t i, int64_t j, int64_t k) {
        if (other.contains(i, j, k)) return;
        ++differ;
        unexplained += !explained(i, j, k);
      };
    };
    va.for_each_voxel(check(lb));
    vb.for_each_voxel(check(la));
    EXPECT_EQ(unexplained, 0u) << what << " " << target_info(t).name;
    EXPECT_LT(differ, va.voxel_count() / 100) << what << " " << target_info(t).name;
    EXPECT_GT(va.voxel_count(), 5000u) << what;
  }
}

// A sphere (400 x 200 quads: sagitta 3e-5 of the radius, 1e-3 voxel here) and a torus (600 x 200:
// under 6e-5) with no tessellation against the fine meshes.
TEST(Analytic, SphereAndTorusEqualAFineTessellationExceptWithinTheTessellationError) {
  const Vec3d c{0.0123, -0.0311, 0.0207};
  {
    Scene analytic, tess;
    Analytic s;
    s.a = 1.0;
    s.transform = Affine::translation(c);
    analytic.analytic.push_back(s);
    tess.meshes.push_back(test::make_sphere(1.0, c, 400, 200));
    expect_equal_but_for_tessellation_error(
        analytic, tess,
        [&](const Vec3d& p) {
          return std::fabs(std::hypot(p.x - c.x, p.y - c.y, p.z - c.z) - 1.0);
        },
        3e-5 + 1e-6, "sphere");
  }
  {
    const double R = 1.0, r = 0.35;
    Scene analytic, tess;
    Analytic t;
    t.kind = Analytic::Kind::kTorus;
    t.a = R, t.b = r;
    t.transform = Affine::translation(c);
    analytic.analytic.push_back(t);
    tess.meshes.push_back(test::make_torus(R, r, c, 600, 200));
    expect_equal_but_for_tessellation_error(
        analytic, tess,
        [&](const Vec3d& p) {
          return std::fabs(std::hypot(std::hypot(p.x - c.x, p.y - c.y) - R, p.z - c.z) - r);
        },
        6e-5 + 1e-6, "torus");
  }
}

// A sphere centred on a lattice point: the result is symmetric under the 48 symmetries of the
// lattice about that point, except at degenerate contacts (a piece end exactly on the sphere),
// where the tie rule, which is not symmetric, decides.
TEST(Analytic, SphereOnALatticePointIsSymmetricExceptAtTies) {
  const Grid g = test::unit_grid(32);
  const double cc = 16;
  for (double r : {10.37, 10.0}) {
    Scene scene;
    Analytic s;
    s.a = r;
    s.transform = Affine::translation({cc, cc, cc});
    scene.analytic.push_back(s);
    for (Target t : {Target::kCrosshair, Target::kDiagonals, Target::kTunnelFree26}) {
      const VoxelSet v = test::voxelize_with(scene, g, t);
      const VoxelLookup in(v);
      uint64_t asym = 0, asym_untied = 0;
      // A voxel has a tie when a point of its segments' lattice (corners, edge midpoints, face
      // centres) lies exactly on the sphere.
      auto tied = [&](int64_t i, int64_t j, int64_t k) {
        for (int x = 0; x <= 2; ++x)
          for (int y = 0; y <= 2; ++y)
            for (int z = 0; z <= 2; ++z) {
              const double p[3] = {double(i) + 0.5 * x - cc, double(j) + 0.5 * y - cc,
                                   double(k) + 0.5 * z - cc};
              if (p[0] * p[0] + p[1] * p[1] + p[2] * p[2] == r * r) return true;
            }
        return false;
      };
      v.for_each_voxel([&](int64_t i, int64_t j, int64_t k) {
        const int64_t q[3] = {i - 16, j - 16, k - 16};  // voxel i spans [i, i+1]: mirror is -1-q
        const int perm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
        for (const auto& p : perm)
          for (int sgn = 0; sgn < 8; ++sgn) {
            int64_t m[3];
            for (int a = 0; a < 3; ++a) {
              const int64_t x = q[p[a]];
              m[a] = 16 + ((sgn >> a) & 1 ? -1 - x : x);
            }
            if (in.contains(m[0], m[1], m[2])) continue;
            ++asym;
            asym_untied += !tied(i, j, k);
          }
      });
      EXPECT_EQ(asym_untied, 0u) << "r " << r << " " << target_info(t).name;
      if (r == 10.37) {
        EXPECT_EQ(asym, 0u) << target_info(t).name;
      }
    }
  }
}

// The extension point: a primitive written here (an axis-aligned slab-bounded sphere by a
// different formula) voxelizes like the analytic sphere with every target.
class MySphere final : public Primitive {
 public:
  MySphere(Vec3d c, double r) : c_(c), r_(r) {}
  Box3d bounds() const override {
    return {{c_.x - r_, c_.y - r_, c_.z - r_}, {c_.x + r_, c_.y + r_, c_.z + r_}};
  }
  void intersect(const Vec3d& o, const Vec3d& d, double tmin, double tmax,
                 LineHits& hits) const override {
    // Geometric form: the closest approach, then half chords.
    const Vec3d oc{c_.x - o.x, c_.y - o.y, c_.z - o.z};
    const double dd = d.x * d.x + d.y * d.y + d.z * d.z;
    const double tc = (oc.x * d.x + oc.y * d.y + oc.z * d.z) / dd;
    const Vec3d p{o.x + tc * d.x - c_.x, o.y + tc * d.y - c_.y, o.z + tc * d.z - c_.z};
    const double h2 = (r_ * r_ - (p.x * p.x + p.y * p.y + p.z * p.z)) / dd;
    if (!(h2 > 0)) return;
    for (double t : {tc - std::sqrt(h2), tc + std::sqrt(h2)})
      if (t >= tmin && t <= tmax)
        hits.hit(t, {o.x + t * d.x - c_.x, o.y + t * d.y - c_.y, o.z + t * d.z - c_.z});
  }

 private:
  Vec3d c_;
  double r_;
};

TEST(UserPrimitive, VoxelizesLikeTheAnalyticSphereWithEveryTarget) {
  // Not a round radius in voxels: a grid fitted to the sphere (radius 20 voxels at resolution 40,
  // centred) makes lattice lines exactly tangent, which each formula rounds its own way.
  const Vec3d c{0.31, -0.17, 0.05};
  Scene mine, analytic;
  mine.primitives.push_back(std::make_shared<MySphere>(c, 0.9317));
  Analytic s;
  s.a = 0.9317;
  s.transform = Affine::translation(c);
  analytic.analytic.push_back(s);
  ASSERT_TRUE(validate(mine).ok());
  GridSpec spec;
  spec.voxel_size = 0.0471;
  const Grid g = make_grid(spec, scene_bounds(analytic));
  for (Target t : {Target::kCrosshair, Target::kDiagonals, Target::kEdges, Target::kSingleDiagonal,
                   Target::kTunnelFree18, Target::kTunnelFree26, Target::kFoam, Target::kCenter}) {
    for (EngineKind e : {EngineKind::kAuto, EngineKind::kEmbree}) {
      if (t == Target::kCenter && e == EngineKind::kEmbree) continue;
      const auto a = test::voxelize_with(mine, g, t, e).sorted_bricks();
      EXPECT_FALSE(a.empty()) << target_info(t).name;
      EXPECT_TRUE(a == test::voxelize_with(analytic, g, t, e).sorted_bricks())
          << target_info(t).name << " " << engine_name(e);
    }
  }
  EXPECT_THROW(test::voxelize_with(mine, g, Target::kCover), Error);
}

// A disc is a flat surface: crosshair keeps one voxel per column along its dominant axis and one
// 26-connected piece; center skips it (no inside).
TEST(Analytic, DiscIsThinAndConnectedAndHasNoInside) {
  std::mt19937 rng(3);
  for (int i = 0; i < 6; ++i) {
    Analytic d;
    d.kind = Analytic::Kind::kDisc;
    d.a = 1;
    d.transform = random_transform(rng, 0);
    Scene scene;
    scene.analytic.push_back(d);
    const Grid g = test::grid_for(scene, 48);
    const VoxelSet v = test::voxelize_with(scene, g, Target::kCrosshair);
    // The disc's normal: the transform's third column.
    const double n[3] = {d.transform.m[2], d.transform.m[6], d.transform.m[10]};
    int axis = 0;
    for (int a = 1; a < 3; ++a)
      if (std::fabs(n[a]) > std::fabs(n[axis])) axis = a;
    ASSERT_GT(v.voxel_count(), 500u);
    EXPECT_EQ(max_voxels_per_column(v, axis), 1) << i;
    EXPECT_EQ(connected_components(v, 26), 1u) << i;
    EXPECT_EQ(test::voxelize_with(scene, g, Target::kCenter).voxel_count(), 0u);
  }
}

TEST(Analytic, BadParametersAreRejectedNamingTheField) {
  Analytic s;
  s.kind = Analytic::Kind::kTorus;
  s.a = 1, s.b = 2;
  EXPECT_NE(validate(s).message().find("b (tube radius)"), std::string::npos);
  s.b = std::nan("");
  EXPECT_NE(validate(s).message().find("b = "), std::string::npos);
  s = {};
  s.name = "flat";
  s.transform = Affine::scaling({1, 0, 1});
  EXPECT_NE(validate(s).message().find("not invertible"), std::string::npos);
  EXPECT_NE(validate(s).message().find("'flat'"), std::string::npos);
  s = {};
  s.transform.m[5] = std::numeric_limits<double>::infinity();
  EXPECT_NE(validate(s).message().find("transform[5]"), std::string::npos);
  s = {};
  s.kind = Analytic::Kind::kBox;
  s.c = -1;
  EXPECT_NE(validate(s).message().find("c = "), std::string::npos);
  EXPECT_FALSE(validate(Scene{}).ok());
}

// A sphere of radius 1e160 or 1e-160 came out empty and was reported as a success: sizes past
// [1e-100, 1e100] ([1e-60, 1e60] for the torus's quartic) are refused naming the field. Within
// them the size does not matter: the same scene scaled by 2^300 or 2^-300 (2^180 for the torus;
// exact in double), through its parameters or its transform,
// gives the same voxels on a grid scaled alike.
TEST(Analytic, HugeAndTinyPrimitivesVoxelizeLikeUnitOnesOrAreRefusedNamingTheField) {
  for (const double far : {1e160, 1e-160}) {
    Analytic s;
    s.a = far;
    EXPECT_NE(validate(s).message().find("a = "), std::string::npos) << far;
    s.kind = Analytic::Kind::kTorus;  // a quartic: radii within [1e-60, 1e60]
    s.a = far > 1 ? 1e70 : 1e-70;
    s.b = s.a / 4;
    EXPECT_NE(validate(s).message().find("outside [1e-60, 1e+60]"), std::string::npos)
        << validate(s).message();
    s = {};
    s.transform = Affine::scaling({far, far, far});
    const std::string m = validate(s).message();
    EXPECT_TRUE(m.find("transform[0]") != std::string::npos ||
                m.find("not invertible") != std::string::npos)
        << m;
  }
  Grid unit;
  unit.origin = {-2.1, -1.9, -1.7};  // Vec3d
  unit.voxel_size = 0.13;
  unit.dims = {32, 30, 28};
  for (const Analytic::Kind kind :
       {Analytic::Kind::kSphere, Analytic::Kind::kTorus, Analytic::Kind::kBox}) {
    Analytic base;
    base.kind = kind;
    base.a = 1.5, base.b = 0.5, base.c = 1.1;
    base.transform = Affine::translation({0.1, -0.2, 0.05});
    Scene one;
    one.analytic.push_back(base);
    const auto expected =
        test::voxelize_with(one, unit, Target::kCrosshair, EngineKind::kProjection).sorted_bricks();
    ASSERT_FALSE(expected.empty());
    const int scale = kind == Analytic::Kind::kTorus ? 180 : 300;  // within the kind's range
    for (const int e : {scale, -scale}) {
      const double k = std::ldexp(1.0, e);
      Grid g = unit;
      g.origin = {unit.origin.x * k, unit.origin.y * k, unit.origin.z * k};
      g.voxel_size *= k;
      Analytic by_size = base;  // the parameters scaled, the translation scaled
      by_size.a *= k, by_size.b *= k, by_size.c *= k;
      by_size.transform = Affine::translation({0.1 * k, -0.2 * k, 0.05 * k});
      Analytic by_transform = base;  // unit parameters, the transform scales
      by_transform.transform = Affine::translation({0.1 * k, -0.2 * k, 0.05 * k});
      for (int a = 0; a < 3; ++a) by_transform.transform.m[size_t(5 * a)] = k;
      for (const Analytic* ap : {&by_size, &by_transform}) {
        const Analytic& a = *ap;
        const char* how = ap == &by_size ? "parameters" : "transform";
        ASSERT_TRUE(validate(a).ok()) << validate(a).message();
        Scene scaled;
        scaled.analytic.push_back(a);
        for (const EngineKind engine : {EngineKind::kProjection, EngineKind::kEmbree})
          EXPECT_TRUE(test::voxelize_with(scaled, g, Target::kCrosshair, engine).sorted_bricks() ==
                      expected)
              << analytic_kind_name(kind) << " scaled by 2^" << e << " through its " << how << " "
              << engine_name(engine);
      }
    }
  }
}

}  // namespace
}  // namespace topovox
