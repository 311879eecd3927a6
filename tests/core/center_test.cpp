// The center target (solid: voxel centres inside by non-zero winding): against analytic inside
// tests, exact perturbation answers on degenerate contacts, nested, overlapping and inverted
// shells, --fill, determinism, the axis vote on open meshes, and the verify checker's classes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <set>

#include "support/test_meshes.h"
#include "support/voxelize_helpers.h"
#include "topovox/verify.h"
#include "topovox/voxelize.h"

namespace topovox {
namespace {

using Voxel = std::array<int64_t, 3>;

// Every run on 2 threads unless a test varies them.
const test::RunOptions kSolid{.target = Target::kCenter, .threads = 2};

std::set<Voxel> voxels_of(const VoxelSet& v) {
  std::set<Voxel> out;
  for (const Brick& b : v.sorted_bricks())
    for (int z = 0; z < 8; ++z)
      for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x)
          if (b.mask[size_t(z)] >> (x + 8 * y) & 1)
            out.insert({int64_t(b.coord.x) * 8 + x, int64_t(b.coord.y) * 8 + y,
                        int64_t(b.coord.z) * 8 + z});
  return out;
}

using test::unit_grid;

void invert(Mesh& m) {
  for (size_t t = 0; t + 2 < m.triangles.size(); t += 3)
    std::swap(m.triangles[t + 1], m.triangles[t + 2]);
}

// A random rotation matrix (rows), applied about `c` to the mesh; inside tests use its inverse.
using Rot = std::array<std::array<double, 3>, 3>;
Rot random_rotation(std::mt19937& rng) {
  std::uniform_real_distribution<double> ang(0, 2 * std::numbers::pi);
  const double a = ang(rng), b = ang(rng), c = ang(rng);
  const Rot rx = {{{1, 0, 0}, {0, std::cos(a), -std::sin(a)}, {0, std::sin(a), std::cos(a)}}};
  const Rot ry = {{{std::cos(b), 0, std::sin(b)}, {0, 1, 0}, {-std::sin(b), 0, std::cos(b)}}};
  const Rot rz = {{{std::cos(c), -std::sin(c), 0}, {std::sin(c), std::cos(c), 0}, {0, 0, 1}}};
  auto mul = [](const Rot& p, const Rot& q) {
    Rot r{};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k)
          r[size_t(i)][size_t(j)] += p[size_t(i)][size_t(k)] * q[size_t(k)][size_t(j)];
    return r;
  };
  return mul(rz, mul(ry, rx));
}

void apply(Mesh& m, const Rot& r, const Vec3d& c) {
  for (size_t v = 0; v < m.vertex_count(); ++v) {
    const double p[3] = {m.positions[3 * v] - c.x, m.positions[3 * v + 1] - c.y,
                         m.positions[3 * v + 2] - c.z};
    const double q[3] = {c.x, c.y, c.z};
    for (size_t i = 0; i < 3; ++i)
      m.positions[3 * v + i] = float(q[i] + r[i][0] * p[0] + r[i][1] * p[1] + r[i][2] * p[2]);
  }
}

// Centre of voxel (i, j, k) in world units, in the shape's own frame (rotation undone).
Vec3d local_centre(const Grid& g, int64_t i, int64_t j, int64_t k, const Rot& r, const Vec3d& c) {
  const Vec3d w = g.world_from_lattice({double(i) + 0.5, double(j) + 0.5, double(k) + 0.5});
  const double p[3] = {w.x - c.x, w.y - c.y, w.z - c.z};
  double q[3];
  for (size_t i2 = 0; i2 < 3; ++i2) q[i2] = r[0][i2] * p[0] + r[1][i2] * p[1] + r[2][i2] * p[2];
  return {q[0], q[1], q[2]};
}

// Compares against an analytic signed distance-like function f (< 0 inside), skipping centres
// within `band` of the surface, where the polygonal mesh and the analytic shape disagree.
template <class F>
void expect_matches_analytic(const Mesh& mesh, const Grid& g, const Rot& r, const Vec3d& c, F f,
                             double band, const char* what) {
  const std::set<Voxel> got = voxels_of(test::voxelize_with({mesh}, g, kSolid));
  uint64_t checked = 0, wrong = 0;
  for (int64_t k = 0; k < g.dims[2]; ++k)
    for (int64_t j = 0; j < g.dims[1]; ++j)
      for (int64_t i = 0; i < g.dims[0]; ++i) {
        const double d = f(local_centre(g, i, j, k, r, c));
        if (std::fabs(d) < band) continue;
        ++checked;
        if ((d < 0) != (got.count({i, j, k}) > 0)) ++wrong;
      }
  EXPECT_EQ(wrong, 0u) << what << " (" << checked << " centres checked)";
  EXPECT_GT(checked, 1000u) << what;
}

TEST(Center, SphereAndTorusInRandomPosesEqualAnalyticInside) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 3; ++trial) {
    const Vec3d c{0.1, -0.2, 0.3};
    const Rot r = random_rotation(rng);
    {
      const double radius = 1.0;
      Mesh s = test::make_sphere(radius, c, 48, 24);
      apply(s, r, c);
      const Grid g = test::grid_for(s, 40);
      // Chord error of the UV sphere: under r (1 - cos(pi / 24)) ~ 0.0086 r.
      expect_matches_analytic(
          s, g, r, c,
          [&](const Vec3d& p) { return std::sqrt(p.x * p.x + p.y * p.y + p.z * p.z) - radius; },
          0.02 * radius, "sphere");
    }
    {
      const double R = 1.0, rr = 0.4;
      Mesh t = test::make_torus(R, rr, c, 64, 32);
      apply(t, r, c);
      const Grid g = test::grid_for(t, 48);
      expect_matches_analytic(
          t, g, r, c,
          [&](const Vec3d& p) {
            const double q = std::sqrt(p.x * p.x + p.y * p.y) - R;
            return std::sqrt(q * q + p.z * p.z) - rr;
          },
          0.02, "torus");
    }
  }
}

TEST(Center, BoxWithFacesThroughCentresFollowsThePerturbation) {
  // Faces on half-integer planes: whole layers of centres lie on them. Shifted by (e, e^2, e^3)
  // the box keeps a centre p iff lo < p <= hi on every axis.
  const Vec3d lo{2.5, 3.5, 1.5}, hi{10.5, 9.5, 12.5};
  const Grid g = unit_grid(16);
  const std::set<Voxel> got = voxels_of(test::voxelize_with({test::make_box(lo, hi)}, g, kSolid));
  std::set<Voxel> want;
  for (int64_t k = 0; k < 16; ++k)
    for (int64_t j = 0; j < 16; ++j)
      for (int64_t i = 0; i < 16; ++i) {
        const double p[3] = {double(i) + 0.5, double(j) + 0.5, double(k) + 0.5};
        const double l[3] = {lo.x, lo.y, lo.z}, h[3] = {hi.x, hi.y, hi.z};
        bool in = true;
        for (int a = 0; a < 3; ++a) in = in && l[a] < p[a] && p[a] <= h[a];
        if (in) want.insert({i, j, k});
      }
  EXPECT_EQ(want.size(), size_t(8 * 6 * 11));
  EXPECT_EQ(got, want);
}

TEST(Center, OctahedronWithEdgesThroughCentresFollowsThePerturbation) {
  // Centre and vertices on voxel centres: edges and faces pass through many centres. For
  // u = p - c (integers), |u - d|_1 = S + sum of (-1 if u_a > 0 else +1) e^(a+1): on the
  // boundary (S = r) the x term decides, inside iff u_x > 0.
  const Vec3d c{8.5, 8.5, 8.5};
  const int64_t r = 5;
  const Grid g = unit_grid(18);
  const std::set<Voxel> got =
      voxels_of(test::voxelize_with({test::make_octahedron(double(r), c)}, g, kSolid));
  std::set<Voxel> want;
  for (int64_t k = 0; k < 18; ++k)
    for (int64_t j = 0; j < 18; ++j)
      for (int64_t i = 0; i < 18; ++i) {
        const int64_t u = i - 8, v = j - 8, w = k - 8;
        const int64_t s = std::abs(u) + std::abs(v) + std::abs(w);
        if (s < r || (s == r && u > 0)) want.insert({i, j, k});
      }
  EXPECT_EQ(got, want);
}

TEST(Center, NestedShellsOfTheSameOrientationStayInside) {
  // Winding 2 inside the inner sphere: still non-zero, so the result is the outer ball.
  const Mesh outer = test::make_sphere(1.0, {0, 0, 0}), inner = test::make_sphere(0.5, {0.1, 0, 0});
  const Grid g = test::grid_for(outer, 40);
  const VoxelSet nested = test::voxelize_with({test::merge({outer, inner})}, g, kSolid);
  EXPECT_EQ(nested.sorted_bricks(), test::voxelize_with({outer}, g, kSolid).sorted_bricks());
  // The even-odd rule of the verify checker would hollow the inner ball instead.
  EXPECT_GT(voxels_of(test::voxelize_with({inner}, g, kSolid)).size(), 100u);
}

TEST(Center, OverlappingSpheresGiveTheirUnion) {
  const Mesh a = test::make_sphere(1.0, {0, 0, 0}), b = test::make_sphere(0.8, {0.9, 0.3, -0.2});
  const Mesh both = test::merge({a, b});
  const Grid g = test::grid_for(both, 48);
  std::set<Voxel> want = voxels_of(test::voxelize_with({a}, g, kSolid));
  const std::set<Voxel> vb = voxels_of(test::voxelize_with({b}, g, kSolid));
  want.insert(vb.begin(), vb.end());
  EXPECT_EQ(voxels_of(test::voxelize_with({both}, g, kSolid)), want);
}

TEST(Center, InvertedBoxInsideABoxIsAHollow) {
  // The reversed inner box counts -1 where the outer one counts +1: winding 0, outside.
  const Mesh outer = test::make_box({0.3, 0.2, 0.1}, {20.7, 19.6, 21.2});
  Mesh inner = test::make_box({5.2, 6.3, 4.9}, {12.1, 13.4, 15.8});
  const Grid g = unit_grid(24);
  const std::set<Voxel> in_inner = voxels_of(test::voxelize_with({inner}, g, kSolid));
  invert(inner);
  std::set<Voxel> want = voxels_of(test::voxelize_with({outer}, g, kSolid));
  for (const Voxel& v : in_inner) want.erase(v);
  EXPECT_GT(in_inner.size(), 100u);
  EXPECT_EQ(voxels_of(test::voxelize_with({test::merge({outer, inner})}, g, kSolid)), want);
  // The inverted box alone has winding -1 inside: non-zero, so it is still a solid.
  EXPECT_EQ(voxels_of(test::voxelize_with({inner}, g, kSolid)), in_inner);
}

TEST(Center, CrosshairWithFillIsTheUnionOfCrosshairAndCenter) {
  std::mt19937 rng(3);
  Mesh m = test::make_torus(1.0, 0.35, {0, 0, 0});
  test::random_pose(m, rng);
  const Grid g = test::grid_for(m, 64);
  std::set<Voxel> want =
      voxels_of(test::voxelize_with({m}, g, {.target = Target::kCrosshair, .threads = 2}));
  const std::set<Voxel> center = voxels_of(test::voxelize_with({m}, g, kSolid));
  const size_t shell = want.size();
  want.insert(center.begin(), center.end());
  EXPECT_GT(want.size(), shell + 1000);
  EXPECT_EQ(voxels_of(test::voxelize_with(
                {m}, g, {.target = Target::kCrosshair, .threads = 2, .fill = true})),
            want);
  // With Embree as the surface engine too.
  EXPECT_EQ(
      voxels_of(test::voxelize_with(
          {m}, g, {.target = Target::kCrosshair, .engine = EngineKind::kEmbree, .fill = true})),
      want);
}

TEST(Center, ResultIsIndependentOfThreadsAndTileSize) {
  std::mt19937 rng(11);
  Mesh m = test::load_cgal_mesh("bunny00");
  test::random_pose(m, rng);
  const Grid g = test::grid_for(m, 160);
  for (bool vote : {false, true}) {
    auto solid = [&](int threads, int tile) {
      return test::voxelize_with(
                 {m}, g,
                 {.target = Target::kCenter, .threads = threads, .tile = tile, .solid_vote = vote})
          .sorted_bricks();
    };
    const auto ref = solid(1, 16);
    EXPECT_GT(ref.size(), 100u);
    EXPECT_EQ(solid(2, 16), ref) << vote;
    EXPECT_EQ(solid(2, 128), ref) << vote;
    EXPECT_EQ(solid(1, 128), ref) << vote;
  }
}

size_t difference(const std::set<Voxel>& x, const std::set<Voxel>& y) {
  size_t n = 0;
  for (const Voxel& v : x) n += y.count(v) ? 0 : 1;
  for (const Voxel& v : y) n += x.count(v) ? 0 : 1;
  return n;
}

TEST(Center, VoteOnASphereWithAHoleStaysCloseToTheClosedAnswer) {
  const Mesh closed = test::make_sphere(1.0, {0, 0, 0}, 24, 12);
  // Remove the triangle whose centroid is nearest to elevation -60 degrees: z lines through it
  // miss their entry into the sphere.
  Mesh holed = closed;
  size_t best = 0;
  double best_d = 1e9;
  for (size_t t = 0; t < closed.triangles.size() / 3; ++t) {
    double z = 0;
    for (size_t c = 0; c < 3; ++c) z += closed.positions[3 * closed.triangles[3 * t + c] + 2];
    const double d = std::fabs(z / 3 + std::sin(std::numbers::pi / 3));
    if (d < best_d) best_d = d, best = t;
  }
  holed.triangles.erase(holed.triangles.begin() + std::ptrdiff_t(3 * best),
                        holed.triangles.begin() + std::ptrdiff_t(3 * best + 3));
  const Grid g = test::grid_for(closed, 64);
  const std::set<Voxel> want = voxels_of(test::voxelize_with({closed}, g, kSolid));
  const size_t z_only = difference(voxels_of(test::voxelize_with({holed}, g, kSolid)), want);
  const size_t vote =
      difference(voxels_of(test::voxelize_with(
                     {holed}, g, {.target = Target::kCenter, .threads = 2, .solid_vote = true})),
                 want);
  EXPECT_GT(z_only, 0u);
  EXPECT_LE(vote, z_only);
  EXPECT_LT(double(vote), 0.01 * double(want.size()));
  // On the closed sphere the vote agrees with z only.
  EXPECT_EQ(voxels_of(test::voxelize_with(
                {closed}, g, {.target = Target::kCenter, .threads = 2, .solid_vote = true})),
            want);
}

TEST(Center, EveryVoxelOfAClosedMeshIsInsideByTheVerifyChecker) {
  std::mt19937 rng(5);
  for (const char* name : {"bunny00", "fandisk"}) {
    Mesh m = test::load_cgal_mesh(name);
    test::random_pose(m, rng);
    const Grid g = test::grid_for(m, 96);
    const VoxelSet result = test::voxelize_with({m}, g, kSolid);
    const std::set<Voxel> got = voxels_of(result);
    const VoxelClassification cls = classify_voxels({m}, g, {0, 0, 0}, g.dims);
    uint64_t missing = 0, stray = 0, inside = 0;
    for (int64_t k = 0; k < g.dims[2]; ++k)
      for (int64_t j = 0; j < g.dims[1]; ++j)
        for (int64_t i = 0; i < g.dims[0]; ++i) {
          const VoxelClass c = cls.at(i, j, k);
          const bool in = got.count({i, j, k}) > 0;
          if (c == VoxelClass::kInside) ++inside, missing += in ? 0 : 1;
          if (c == VoxelClass::kOutside) stray += in ? 1 : 0;
        }
    EXPECT_GT(inside, 1000u) << name;
    EXPECT_EQ(missing, 0u) << name;
    EXPECT_EQ(stray, 0u) << name;
    EXPECT_TRUE(check_separation({m}, result, 6).separating) << name;
  }
}

TEST(Center, OptionsAreValidated) {
  VoxelizeOptions o;
  o.target = Target::kCenter;
  EXPECT_TRUE(validate(o).ok());
  o.engine = EngineKind::kEmbree;
  EXPECT_FALSE(validate(o).ok());
  o = {};
  o.target = Target::kCrosshair;
  o.solid_vote = true;
  EXPECT_FALSE(validate(o).ok());
  o.fill = true;
  EXPECT_TRUE(validate(o).ok());
  EXPECT_EQ(parse_target("center"), Target::kCenter);
}

TEST(Center, CancellationStopsTheJob) {
  const Mesh m = test::make_sphere(1.0, {0, 0, 0});
  CancelToken token;
  token.cancel();
  VoxelizeOptions o;
  o.target = Target::kCenter;
  o.cancel = &token;
  o.tile_size = 16;
  try {
    voxelize({m}, test::grid_for(m, 128), o);
    FAIL() << "not cancelled";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kCancelled);
  }
}

}  // namespace
}  // namespace topovox
