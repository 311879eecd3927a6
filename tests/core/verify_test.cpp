// Tests of the independent judge (core/src/verify) against hand counts, analytic shapes and
// brute-force oracles written here (polygon clipping for overlap, byte-array BFS for the fill).
#include "topovox/verify.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "support/test_meshes.h"

namespace topovox {
namespace {

using V3 = std::array<int64_t, 3>;

using test::unit_grid;

double mid(int64_t i) {
  return double(i) + 0.5;
}  // voxel centre coordinate

// test::grid_for puts the mesh bounds on a lattice plane, so the extreme vertices land within
// rounding (1e-15) of voxel faces; the clipping oracle below has a 1e-9 tolerance and cannot judge
// such near-ties (verify judges them exactly; exact ties are tested with lattice-aligned shapes
// and analytic oracles). Shifting the grid by an odd fraction of a voxel avoids them.
Grid shifted_grid_for(const Mesh& mesh, int resolution) {
  Grid g = test::grid_for(mesh, resolution);
  g.origin = {g.origin.x - 0.3141 * g.voxel_size, g.origin.y - 0.2718 * g.voxel_size,
              g.origin.z - 0.1618 * g.voxel_size};
  return g;
}

// The checked box of check_separation: the grid plus one layer.
VoxelClassification classify_checked_box(const std::vector<Mesh>& meshes, const Grid& g) {
  return classify_voxels(meshes, g, {-1, -1, -1}, {g.dims[0] + 2, g.dims[1] + 2, g.dims[2] + 2});
}

template <class F>
void for_each_box_voxel(const VoxelClassification& c, F&& f) {
  for (int64_t k = c.lo[2]; k < c.lo[2] + c.size[2]; ++k)
    for (int64_t j = c.lo[1]; j < c.lo[1] + c.size[1]; ++j)
      for (int64_t i = c.lo[0]; i < c.lo[0] + c.size[0]; ++i) f(i, j, k);
}

uint64_t count_class(const VoxelClassification& c, VoxelClass which) {
  return uint64_t(std::count(c.classes.begin(), c.classes.end(), which));
}

std::string str(const V3& v) {
  return "(" + std::to_string(v[0]) + "," + std::to_string(v[1]) + "," + std::to_string(v[2]) + ")";
}

// ---- Independent overlap oracle: clip the triangle polygon against the voxel's six half-spaces.

constexpr double kClipTolerance = 1e-9;

bool clipped_polygon_is_nonempty(std::vector<Vec3d> poly, const V3& v) {
  for (int a = 0; a < 3; ++a) {
    for (int side = 0; side < 2; ++side) {
      const double bound =
          side == 0 ? double(v[a]) - kClipTolerance : double(v[a]) + 1 + kClipTolerance;
      auto s = [&](const Vec3d& p) { return side == 0 ? p[a] - bound : bound - p[a]; };
      std::vector<Vec3d> out;
      for (size_t i = 0; i < poly.size(); ++i) {
        const Vec3d& p = poly[i];
        const Vec3d& q = poly[(i + 1) % poly.size()];
        const double sp = s(p), sq = s(q);
        if (sp >= 0) out.push_back(p);
        if ((sp >= 0) != (sq >= 0)) {
          const double t = sp / (sp - sq);
          out.push_back({p.x + t * (q.x - p.x), p.y + t * (q.y - p.y), p.z + t * (q.z - p.z)});
        }
      }
      poly = std::move(out);
      if (poly.empty()) return false;
    }
  }
  return true;
}

std::vector<std::array<Vec3d, 3>> lattice_triangles(const Mesh& m, const Grid& g) {
  std::vector<std::array<Vec3d, 3>> out;
  auto p = [&](uint32_t i) { return g.lattice_from_world(m.vertex(i)); };
  for (size_t t = 0; t < m.triangle_count(); ++t)
    out.push_back({p(m.triangles[3 * t]), p(m.triangles[3 * t + 1]), p(m.triangles[3 * t + 2])});
  for (size_t q = 0; q < m.quad_count(); ++q) {
    const uint32_t* v = &m.quads[4 * q];
    out.push_back({p(v[0]), p(v[1]), p(v[2])});
    out.push_back({p(v[0]), p(v[2]), p(v[3])});
  }
  return out;
}

// All grid voxels that some triangle meets (the cover), by brute-force clipping.
std::set<V3> brute_force_cover(const std::vector<Mesh>& meshes, const Grid& g) {
  std::set<V3> cover;
  for (const Mesh& m : meshes) {
    for (const auto& tri : lattice_triangles(m, g)) {
      V3 lo, hi;
      for (int a = 0; a < 3; ++a) {
        const double mn = std::min({tri[0][a], tri[1][a], tri[2][a]});
        const double mx = std::max({tri[0][a], tri[1][a], tri[2][a]});
        lo[a] = std::max<int64_t>(0, int64_t(std::floor(mn)) - 1);
        hi[a] = std::min<int64_t>(g.dims[a] - 1, int64_t(std::floor(mx)));
      }
      for (int64_t k = lo[2]; k <= hi[2]; ++k)
        for (int64_t j = lo[1]; j <= hi[1]; ++j)
          for (int64_t i = lo[0]; i <= hi[0]; ++i) {
            const V3 v{i, j, k};
            if (!cover.count(v) && clipped_polygon_is_nonempty({tri[0], tri[1], tri[2]}, v))
              cover.insert(v);
          }
    }
  }
  return cover;
}

VoxelSet to_set(const Grid& g, const std::set<V3>& voxels) {
  return voxel_set_from_indices(g, std::vector<V3>(voxels.begin(), voxels.end()));
}

// ---- Independent fill oracle: plain BFS on bytes from every free O^d voxel.

bool adjacent(int dx, int dy, int dz, int k) {
  const int nonzero = (dx != 0) + (dy != 0) + (dz != 0);
  return nonzero > 0 && (k == 26 || (k == 18 && nonzero <= 2) || (k == 6 && nonzero == 1));
}

// Returns the reached flags over the classification box; `leaks` counts reached free I^d voxels.
std::vector<uint8_t> brute_force_fill(const VoxelClassification& c, const std::set<V3>& result,
                                      int k, uint64_t& leaks) {
  const int64_t nx = c.size[0], ny = c.size[1], nz = c.size[2];
  auto index = [&](int64_t x, int64_t y, int64_t z) { return size_t(x + nx * (y + ny * z)); };
  std::vector<uint8_t> blocked(c.classes.size(), 0), reached(c.classes.size(), 0);
  for (const V3& v : result) blocked[index(v[0] - c.lo[0], v[1] - c.lo[1], v[2] - c.lo[2])] = 1;
  std::deque<V3> queue;
  for (int64_t z = 0; z < nz; ++z)
    for (int64_t y = 0; y < ny; ++y)
      for (int64_t x = 0; x < nx; ++x) {
        const size_t i = index(x, y, z);
        if (c.classes[i] == VoxelClass::kOutside && !blocked[i]) {
          reached[i] = 1;
          queue.push_back({x, y, z});
        }
      }
  while (!queue.empty()) {
    const V3 v = queue.front();
    queue.pop_front();
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          if (!adjacent(dx, dy, dz, k)) continue;
          const int64_t x = v[0] + dx, y = v[1] + dy, z = v[2] + dz;
          if (x < 0 || y < 0 || z < 0 || x >= nx || y >= ny || z >= nz) continue;
          const size_t i = index(x, y, z);
          if (blocked[i] || reached[i]) continue;
          reached[i] = 1;
          queue.push_back({x, y, z});
        }
  }
  leaks = 0;
  for (size_t i = 0; i < reached.size(); ++i)
    leaks += reached[i] && c.classes[i] == VoxelClass::kInside;
  return reached;
}

// A sphere (radius r, centre c, both world) rotated about its centre, with the analytic test.
struct PosedSphere {
  Mesh mesh;
  Vec3d centre;
  double radius;
};
PosedSphere posed_sphere(double r, Vec3d c, std::mt19937& rng, int slices = 48, int stacks = 24) {
  std::uniform_real_distribution<double> angle(0, 6.283185307179586);
  PosedSphere s{test::make_sphere(r, c, slices, stacks), c, r};
  test::rotate(s.mesh, angle(rng), angle(rng), angle(rng));
  return s;
}

Mesh make_quad_box(Vec3d lo, Vec3d hi) {
  Mesh m = test::make_box(lo, hi);  // same vertices; faces as quads instead
  m.triangles.clear();
  m.quads = {0, 2, 3, 1, 4, 5, 7, 6, 0, 1, 5, 4, 2, 6, 7, 3, 0, 4, 6, 2, 1, 3, 7, 5};
  return m;
}

// The voxels of the box [lo, hi] (integer lattice indices) whose voxel index has some coordinate on
// the shell's layers lo or hi: the cover of a box with faces on the half-integer planes lo + 0.5,
// hi + 0.5.
std::set<V3> half_integer_box_shell(int64_t lo, int64_t hi) {
  std::set<V3> shell;
  for (int64_t k = lo; k <= hi; ++k)
    for (int64_t j = lo; j <= hi; ++j)
      for (int64_t i = lo; i <= hi; ++i)
        if (i == lo || i == hi || j == lo || j == hi || k == lo || k == hi) shell.insert({i, j, k});
  return shell;
}

int64_t chebyshev(const V3& a, const V3& b) {
  return std::max({std::abs(a[0] - b[0]), std::abs(a[1] - b[1]), std::abs(a[2] - b[2])});
}

// ================================================================================================
// The exact predicates, against an integer oracle: inputs are multiples of 2^-scale_bits, so
// scaled to integers their differences and products are exact in __int128.

__extension__ typedef __int128 Int128;

Int128 scaled(double v, int scale_bits) {
  return Int128(std::ldexp(v, scale_bits));
}
int sign_of(Int128 v) {
  return v > 0 ? 1 : (v < 0 ? -1 : 0);
}

int exact_orient2d(double ax, double ay, double bx, double by, double cx, double cy) {
  constexpr int s = 40;
  const Int128 d1 = scaled(bx, s) - scaled(ax, s), d2 = scaled(cy, s) - scaled(ay, s);
  const Int128 d3 = scaled(by, s) - scaled(ay, s), d4 = scaled(cx, s) - scaled(ax, s);
  return sign_of(d1 * d2 - d3 * d4);
}

int exact_orient3d(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& p) {
  constexpr int s = 30;
  Int128 u[3], v[3], w[3];
  for (int i = 0; i < 3; ++i) {
    u[i] = scaled(b[i], s) - scaled(a[i], s);
    v[i] = scaled(c[i], s) - scaled(a[i], s);
    w[i] = scaled(p[i], s) - scaled(a[i], s);
  }
  return sign_of(w[0] * (u[1] * v[2] - u[2] * v[1]) + w[1] * (u[2] * v[0] - u[0] * v[2]) +
                 w[2] * (u[0] * v[1] - u[1] * v[0]));
}

TEST(ExactPredicates, Orient2dIsExactWhenDifferencesAreNotDoubles) {
  // a tiny (multiples of 2^-40 below 2^-20), b and c big (integers below 2^20) and nearly collinear
  // with a: the differences need ~60 bits, so doubles say 0 where the truth is (B - Q)(t1 - t2).
  std::mt19937_64 rng(1);
  std::uniform_int_distribution<int64_t> big(-(int64_t{1} << 20), int64_t{1} << 20);
  std::uniform_int_distribution<int64_t> tiny(-(int64_t{1} << 20), int64_t{1} << 20);
  int positive = 0, negative = 0, zero = 0;
  for (int n = 0; n < 20000; ++n) {
    const double t1 = std::ldexp(double(tiny(rng)), -40);
    const double t2 = n % 5 == 0 ? t1 : std::ldexp(double(tiny(rng)), -40);
    const double bq = double(big(rng)), qq = double(big(rng));
    const double pts[3][2] = {{t1, t2}, {bq, bq}, {qq, qq}};
    for (int r = 0; r < 3; ++r) {  // every vertex in first place
      const auto& a = pts[r];
      const auto& b = pts[(r + 1) % 3];
      const auto& c = pts[(r + 2) % 3];
      const int expected = exact_orient2d(a[0], a[1], b[0], b[1], c[0], c[1]);
      ASSERT_EQ(verify_detail::orient2d(a[0], a[1], b[0], b[1], c[0], c[1]), expected)
          << t1 << " " << t2 << " " << bq << " " << qq;
      positive += expected > 0;
      negative += expected < 0;
      zero += expected == 0;
    }
  }
  EXPECT_GT(positive, 1000);
  EXPECT_GT(negative, 1000);
  EXPECT_GT(zero, 1000);
}

TEST(ExactPredicates, Orient2dIsExactWhenProductsAreNotDoubles) {
  // Points on a line through lattice points, moved off it by a few 2^-40: the differences are exact
  // doubles but their products need ~104 bits.
  std::mt19937_64 rng(2);
  std::uniform_int_distribution<int64_t> coord(-(int64_t{1} << 11), int64_t{1} << 11);
  std::uniform_int_distribution<int64_t> nudge(-3, 3);
  int zero = 0, nonzero = 0;
  for (int n = 0; n < 50000; ++n) {
    const double ax = double(coord(rng)), ay = double(coord(rng));
    const double bx = double(coord(rng)), by = double(coord(rng));
    const double cx = 0.5 * (ax + bx) + std::ldexp(double(nudge(rng)), -39);
    const double cy = 0.5 * (ay + by) + std::ldexp(double(nudge(rng)), -40);
    const int expected = exact_orient2d(ax, ay, bx, by, cx, cy);
    ASSERT_EQ(verify_detail::orient2d(ax, ay, bx, by, cx, cy), expected);
    ASSERT_EQ(verify_detail::orient2d(bx, by, ax, ay, cx, cy), -expected);
    (expected == 0 ? zero : nonzero) += 1;
  }
  EXPECT_GT(zero, 500);  // both nudges zero: 1 in 49
  EXPECT_GT(nonzero, 1000);
}

TEST(ExactPredicates, Orient3dIsExactNearCoplanarPoints) {
  std::mt19937_64 rng(3);
  std::uniform_int_distribution<int64_t> coord(-(int64_t{1} << 7), int64_t{1} << 7);
  std::uniform_int_distribution<int64_t> eighths(0, 8), nudge(-3, 3);
  int zero = 0, nonzero = 0;
  for (int n = 0; n < 50000; ++n) {
    Vec3d a, b, c;
    for (int i = 0; i < 3; ++i) {
      a[i] = double(coord(rng));
      b[i] = double(coord(rng));
      c[i] = double(coord(rng));
    }
    if (n % 3 == 0) a = {std::ldexp(double(nudge(rng)), -27), 0.125, std::ldexp(1.0, -27)};
    const double s = double(eighths(rng)) / 8, t = double(eighths(rng)) / 8;
    Vec3d p;
    for (int i = 0; i < 3; ++i) p[i] = a[i] + s * (b[i] - a[i]) + t * (c[i] - a[i]);
    if (n % 4) p[n % 3] += std::ldexp(double(nudge(rng)), -30);
    const int expected = exact_orient3d(a, b, c, p);
    ASSERT_EQ(verify_detail::orient3d(a, b, c, p), expected) << n;
    ASSERT_EQ(verify_detail::orient3d(b, a, c, p), -expected) << n;
    (expected == 0 ? zero : nonzero) += 1;
  }
  EXPECT_GT(zero, 1000);
  EXPECT_GT(nonzero, 1000);
}

TEST(ExactPredicates, TriangleVoxelOverlapIsInclusiveAndSeparatesTinyGaps) {
  using verify_detail::triangle_meets_voxel;
  // A vertex exactly on the voxel's corner, then just beyond it along every axis.
  EXPECT_TRUE(triangle_meets_voxel({Vec3d{1, 1, 1}, Vec3d{3, 1, 2}, Vec3d{1, 3, 2}}, 0, 0, 0));
  const double e = std::ldexp(1.0, -45);
  EXPECT_FALSE(triangle_meets_voxel(
      {Vec3d{1 + e, 1 + e, 1 + e}, Vec3d{3, 1 + e, 2}, Vec3d{1 + e, 3, 2}}, 0, 0, 0));
  // The plane x + y + z = 3 + d cuts off the corner (1, 1, 1) of voxel 0 when d <= 0; only the
  // triangle's normal separates them otherwise.
  for (const double d : {-1e-6, 0.0, 1e-6, 1e-3}) {
    const double h = 3 + d;
    EXPECT_EQ(triangle_meets_voxel({Vec3d{h, 0, 0}, Vec3d{0, h, 0}, Vec3d{0, 0, h}}, 0, 0, 0),
              d <= 0)
        << d;
  }
  // An edge lying along the voxel's edge x = 1, y = 1; and one crossing the voxel without a vertex
  // inside it.
  EXPECT_TRUE(triangle_meets_voxel({Vec3d{1, 1, -5}, Vec3d{1, 1, 5}, Vec3d{4, 7, 0}}, 0, 0, 0));
  EXPECT_TRUE(
      triangle_meets_voxel({Vec3d{-5, 0.5, 0.5}, Vec3d{5, 0.5, 0.5}, Vec3d{0, 9, 9}}, 0, 0, 0));
  // The triangle A = (c + 5, -5), B = (-5, c + 5), C = (10, 10) in z = 0.5 lies in x + y >= c; its
  // bounds and plane meet voxel 0, and only the axis AB x z separates them when c > 2.
  for (const double c : {1.9, 2.0, 2.0 + 1e-9, 2.1}) {
    EXPECT_EQ(triangle_meets_voxel(
                  {Vec3d{c + 5, -5, 0.5}, Vec3d{-5, c + 5, 0.5}, Vec3d{10, 10, 0.5}}, 0, 0, 0),
              c <= 2)
        << c;
  }
}

// ================================================================================================
// check_separation

TEST(CheckSeparation, CoverOfSphereIsSixEighteenAndTwentySixSeparating) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 4; ++trial) {
    const PosedSphere s = posed_sphere(1.0, {0.013 * trial, -0.021 * trial, 0.007}, rng);
    const Grid g = shifted_grid_for(s.mesh, 24 + 7 * trial);
    const std::set<V3> cover = brute_force_cover({s.mesh}, g);
    const VoxelSet result = to_set(g, cover);
    for (int k : {6, 18, 26}) {
      const SeparationReport r = check_separation({s.mesh}, result, k);
      EXPECT_TRUE(r.separating) << "trial " << trial << " k " << k << ": " << r.message;
      EXPECT_EQ(r.k, k);
      EXPECT_GT(r.inside_voxels, 1000u);
      EXPECT_GT(r.outside_voxels, 1000u);
    }
  }
}

TEST(CheckSeparation, CoverOfTorusIsSeparating) {
  const Mesh torus = test::make_torus(12, 5, {20.3, 20.1, 8.2});
  const Grid g = unit_grid(41, 41, 17);
  const VoxelSet result = to_set(g, brute_force_cover({torus}, g));
  for (int k : {6, 26}) {
    const SeparationReport r = check_separation({torus}, result, k);
    EXPECT_TRUE(r.separating) << r.message;
  }
}

TEST(CheckSeparation, RemovingOneVoxelOfAThinWallLeaksNextToIt) {
  // Faces on the half-integer planes 2.5 and 10.5: the cover is a one-voxel-thick shell.
  const Mesh box = test::make_box({2.5, 2.5, 2.5}, {10.5, 10.5, 10.5});
  const Grid g = unit_grid(13);
  std::set<V3> shell = half_integer_box_shell(2, 10);
  ASSERT_EQ(shell, brute_force_cover({box}, g));
  for (int k : {6, 18, 26})
    EXPECT_TRUE(check_separation({box}, to_set(g, shell), k).separating) << k;
  const VoxelClassification cls = classify_checked_box({box}, g);
  for (const V3 hole : {V3{2, 6, 6}, V3{6, 10, 4}, V3{5, 7, 2}}) {
    std::set<V3> holed = shell;
    holed.erase(hole);
    for (int k : {6, 18, 26}) {
      const SeparationReport r = check_separation({box}, to_set(g, holed), k);
      EXPECT_FALSE(r.separating) << "hole " << str(hole) << " k " << k;
      EXPECT_LE(chebyshev(r.leak, hole), 2) << "leak " << str(r.leak) << " hole " << str(hole);
      EXPECT_EQ(cls.at(r.leak[0], r.leak[1], r.leak[2]), VoxelClass::kInside) << str(r.leak);
      EXPECT_FALSE(holed.count(r.leak));
      EXPECT_NE(r.message.find("not " + std::to_string(k) + "-separating"), std::string::npos);
    }
  }
}

TEST(CheckSeparation, DrillingThroughTheSphereCoverLeaksAtTheDrill) {
  const Mesh sphere = test::make_sphere(1.0, {0.01, -0.02, 0.03});
  const Grid g = shifted_grid_for(sphere, 32);
  std::set<V3> cover = brute_force_cover({sphere}, g);
  const Vec3d c = g.lattice_from_world({0.01, -0.02, 0.03});
  const int64_t ci = int64_t(c.x), cj = int64_t(c.y), ck = int64_t(c.z);
  for (int64_t k = ck; k < g.dims[2]; ++k) cover.erase({ci, cj, k});
  for (int k : {6, 26}) {
    const SeparationReport r = check_separation({sphere}, to_set(g, cover), k);
    EXPECT_FALSE(r.separating) << k;
    EXPECT_LE(std::abs(r.leak[0] - ci), 1) << str(r.leak);
    EXPECT_LE(std::abs(r.leak[1] - cj), 1) << str(r.leak);
    EXPECT_GT(r.leak[2], ck);
  }
}

TEST(CheckSeparation, ShellWithoutItsEdgeVoxelsIsSixButNotEighteenOrTwentySixSeparating) {
  // Without the 12 edge lines (corners included) of the shell, an outside voxel reaches an inside
  // one diagonally through a missing edge voxel, but never through faces.
  const Mesh box = test::make_box({2.5, 2.5, 2.5}, {10.5, 10.5, 10.5});
  const Grid g = unit_grid(13);
  std::set<V3> wire_cut;
  for (const V3& v : half_integer_box_shell(2, 10)) {
    const int on_layer =
        (v[0] == 2 || v[0] == 10) + (v[1] == 2 || v[1] == 10) + (v[2] == 2 || v[2] == 10);
    if (on_layer < 2) wire_cut.insert(v);
  }
  const VoxelSet result = to_set(g, wire_cut);
  EXPECT_TRUE(check_separation({box}, result, 6).separating);
  for (int k : {18, 26}) {
    const SeparationReport r = check_separation({box}, result, k);
    EXPECT_FALSE(r.separating) << k;
    // The leak is an inside voxel diagonal to an edge line.
    const int near_faces = (r.leak[0] == 3 || r.leak[0] == 9) + (r.leak[1] == 3 || r.leak[1] == 9) +
                           (r.leak[2] == 3 || r.leak[2] == 9);
    EXPECT_GE(near_faces, 2) << str(r.leak);
  }
}

TEST(CheckSeparation, ShellWithoutItsCornerVoxelsIsEighteenButNotTwentySixSeparating) {
  const Mesh box = test::make_box({2.5, 2.5, 2.5}, {10.5, 10.5, 10.5});
  const Grid g = unit_grid(13);
  std::set<V3> no_corners;
  for (const V3& v : half_integer_box_shell(2, 10)) {
    const int on_layer =
        (v[0] == 2 || v[0] == 10) + (v[1] == 2 || v[1] == 10) + (v[2] == 2 || v[2] == 10);
    if (on_layer < 3) no_corners.insert(v);
  }
  const VoxelSet result = to_set(g, no_corners);
  EXPECT_TRUE(check_separation({box}, result, 6).separating);
  EXPECT_TRUE(check_separation({box}, result, 18).separating);
  const SeparationReport r = check_separation({box}, result, 26);
  EXPECT_FALSE(r.separating);
  for (int a = 0; a < 3; ++a) EXPECT_TRUE(r.leak[a] == 3 || r.leak[a] == 9) << str(r.leak);
}

TEST(CheckSeparation, SingleInsideVoxelReachedAlongItsRowIsALeak) {
  // The box [2.5, 4.5]^3 has one voxel wholly inside, (3, 3, 3), walled in by its shell; a hole
  // on either x side opens it along the row only.
  const Mesh box = test::make_box({2.5, 2.5, 2.5}, {4.5, 4.5, 4.5});
  const Grid g = unit_grid(8);
  for (const V3 hole : {V3{2, 3, 3}, V3{4, 3, 3}, V3{3, 2, 3}, V3{3, 3, 4}}) {
    std::set<V3> shell = half_integer_box_shell(2, 4);
    EXPECT_TRUE(check_separation({box}, to_set(g, shell), 26).separating);
    shell.erase(hole);
    for (int k : {6, 18, 26}) {
      const SeparationReport r = check_separation({box}, to_set(g, shell), k);
      EXPECT_EQ(r.inside_voxels, 1u);
      EXPECT_FALSE(r.separating) << "hole " << str(hole) << " k " << k;
      EXPECT_EQ(r.leak, (V3{3, 3, 3}));
    }
  }
}

// A corridor of free voxels that are touched (each holds a tiny closed cube, so it is neither
// inside nor outside and the fill cannot start in it), walled in by a tube of result voxels, from
// an opening to a hole in the one-voxel shell of a half-integer box (layers x0..x0+8, y, z 2..10).
// The fill must walk the whole corridor: long x-runs across the 64-bit word boundary (x = 62 | 63),
// in both directions, and the steps where the corridor changes row.
struct Corridor {
  std::vector<Mesh> meshes;
  std::set<V3> result;
};

std::set<V3> box_shell(const V3& lo, const V3& hi) {
  std::set<V3> shell;
  for (int64_t k = lo[2]; k <= hi[2]; ++k)
    for (int64_t j = lo[1]; j <= hi[1]; ++j)
      for (int64_t i = lo[0]; i <= hi[0]; ++i)
        if (i == lo[0] || i == hi[0] || j == lo[1] || j == hi[1] || k == lo[2] || k == hi[2])
          shell.insert({i, j, k});
  return shell;
}

// The corridor's voxels from next to the hole (10, 5, 5) or (68, 5, 5) to its far end, along x in
// row (5, 5), moving by `step` in (y, z) where it crosses between x = 62 and x = 63.
std::vector<V3> corridor_path(bool box_at_low_x, const V3& step) {
  std::vector<V3> path;
  const int64_t dir = box_at_low_x ? 1 : -1;
  for (int64_t x = box_at_low_x ? 11 : 67; box_at_low_x ? x <= 75 : x >= 3; x += dir) {
    const bool past_step = box_at_low_x ? x >= 63 : x <= 62;
    path.push_back({x, 5 + (past_step ? step[1] : 0), 5 + (past_step ? step[2] : 0)});
  }
  return path;
}

Corridor make_corridor(bool box_at_low_x, const std::vector<V3>& path, bool with_hole) {
  Corridor c;
  const int64_t x0 = box_at_low_x ? 2 : 68, dir = box_at_low_x ? 1 : -1;
  const double xl = double(x0) + 0.5;
  c.meshes.push_back(test::make_box({xl, 2.5, 2.5}, {xl + 8, 10.5, 10.5}));
  const V3 hole{box_at_low_x ? x0 + 8 : x0, 5, 5};
  const V3 opening{path.back()[0] + dir, path.back()[1], path.back()[2]};
  std::set<V3> keep_free(path.begin(), path.end());
  keep_free.insert(opening);
  keep_free.insert(hole);
  for (const V3& v : path) {
    const Vec3d a{double(v[0]) + 0.3, double(v[1]) + 0.3, double(v[2]) + 0.3};
    c.meshes.push_back(test::make_box(a, {a.x + 0.4, a.y + 0.4, a.z + 0.4}));
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const V3 t{v[0] + dx, v[1] + dy, v[2] + dz};
          if (!keep_free.count(t)) c.result.insert(t);
        }
  }
  for (const V3& v : box_shell({x0, 2, 2}, {x0 + 8, 10, 10})) c.result.insert(v);
  if (with_hole) c.result.erase(hole);
  return c;
}

void expect_corridor_leaks(const Corridor& c, const bool (&leaks_for)[3], const std::string& what) {
  const Grid g = unit_grid(80, 13, 13);
  const VoxelClassification cls = classify_checked_box(c.meshes, g);
  const int ks[3] = {6, 18, 26};
  for (int i = 0; i < 3; ++i) {
    uint64_t leaks = 0;
    brute_force_fill(cls, c.result, ks[i], leaks);
    ASSERT_EQ(leaks > 0, leaks_for[i]) << "oracle disagrees with the case: " << what;
    const SeparationReport r = check_separation(c.meshes, to_set(g, c.result), ks[i]);
    EXPECT_EQ(r.separating, !leaks_for[i]) << what << " k " << ks[i];
    if (!r.separating) {
      EXPECT_EQ(cls.at(r.leak[0], r.leak[1], r.leak[2]), VoxelClass::kInside) << what;
      EXPECT_FALSE(c.result.count(r.leak)) << what;
    }
  }
}

TEST(CheckSeparation, FillWalksLongCorridorsAcrossWordBoundariesInBothDirections) {
  struct Case {
    V3 step;
    bool leaks[3];  // for k = 6, 18, 26
  };
  for (const bool low : {true, false}) {
    for (const Case& cs :
         {Case{{0, 0, 0}, {true, true, true}}, Case{{0, 1, 0}, {false, true, true}},
          Case{{0, 0, -1}, {false, true, true}}, Case{{0, 1, 1}, {false, false, true}}}) {
      expect_corridor_leaks(
          make_corridor(low, corridor_path(low, cs.step), true), cs.leaks,
          std::string(low ? "box at low x" : "box at high x") + ", step " + str(cs.step));
    }
    const bool none[3] = {false, false, false};
    expect_corridor_leaks(make_corridor(low, corridor_path(low, {0, 0, 0}), false), none,
                          "no hole");
  }
}

TEST(CheckSeparation, YzDiagonalStepIsAnEighteenNeighbour) {
  // (62, 5, 5) -> (62, 6, 6) -> (63, 6, 6): an edge neighbour across the diagonal row at the same
  // x, then a face step, so 18- and 26-paths pass and 6-paths do not.
  std::vector<V3> path = corridor_path(true, {0, 1, 1});
  const auto at = std::find(path.begin(), path.end(), V3{63, 6, 6});
  ASSERT_NE(at, path.end());
  path.insert(at, V3{62, 6, 6});
  const bool leaks[3] = {false, true, true};
  expect_corridor_leaks(make_corridor(true, path, true), leaks, "yz edge step");
}

TEST(CheckSeparation, EmptyResultOnAClosedSphereIsNotSeparating) {
  const Mesh sphere = test::make_sphere(1.0, {0, 0, 0});
  const Grid g = test::grid_for(sphere, 20);
  const VoxelClassification cls = classify_checked_box({sphere}, g);
  for (int k : {6, 18, 26}) {
    const SeparationReport r = check_separation({sphere}, VoxelSet(g), k);
    EXPECT_FALSE(r.separating);
    EXPECT_EQ(cls.at(r.leak[0], r.leak[1], r.leak[2]), VoxelClass::kInside);
    EXPECT_EQ(r.inside_voxels, count_class(cls, VoxelClass::kInside));
    EXPECT_EQ(r.outside_voxels, count_class(cls, VoxelClass::kOutside));
  }
}

TEST(CheckSeparation, NoVoxelWhollyInsideIsSeparatingWithNothingToSeparate) {
  // A sphere of radius 0.4 voxels has no untouched voxel inside it.
  const Mesh sphere = test::make_sphere(0.4, {5.5, 5.5, 5.5});
  const SeparationReport r = check_separation({sphere}, VoxelSet(unit_grid(10)), 26);
  EXPECT_TRUE(r.separating);
  EXPECT_EQ(r.inside_voxels, 0u);
  EXPECT_NE(r.message.find("nothing to separate"), std::string::npos) << r.message;
}

TEST(CheckSeparation, AgreesWithABruteForceFillOnRandomlyHoledCovers) {
  // 74 voxels wide: rows span two 64-bit words, so the fill crosses word boundaries.
  const Mesh sphere = test::make_sphere(1.0, {0.003, 0.011, -0.017});
  const Grid g = shifted_grid_for(sphere, 70);
  const std::set<V3> cover = brute_force_cover({sphere}, g);
  const std::vector<V3> cover_list(cover.begin(), cover.end());
  const VoxelClassification cls = classify_checked_box({sphere}, g);
  std::mt19937 rng(11);
  int separating = 0, leaking = 0;
  for (const double removed : {0.0, 0.01, 0.05, 0.15, 0.4}) {
    std::set<V3> holed;
    std::bernoulli_distribution drop(removed);
    for (const V3& v : cover_list)
      if (!drop(rng)) holed.insert(v);
    const VoxelSet result = to_set(g, holed);
    for (int k : {6, 18, 26}) {
      uint64_t leaks = 0;
      const std::vector<uint8_t> reached = brute_force_fill(cls, holed, k, leaks);
      const SeparationReport r = check_separation({sphere}, result, k);
      EXPECT_EQ(r.separating, leaks == 0) << "removed " << removed << " k " << k;
      EXPECT_EQ(r.inside_voxels, count_class(cls, VoxelClass::kInside));
      EXPECT_EQ(r.outside_voxels, count_class(cls, VoxelClass::kOutside));
      if (!r.separating) {
        ++leaking;
        const size_t i = size_t((r.leak[0] + 1) +
                                cls.size[0] * ((r.leak[1] + 1) + cls.size[1] * (r.leak[2] + 1)));
        EXPECT_TRUE(reached[i]) << str(r.leak);
        EXPECT_EQ(cls.classes[i], VoxelClass::kInside);
        EXPECT_FALSE(holed.count(r.leak));
      } else {
        ++separating;
      }
    }
  }
  EXPECT_GT(separating, 0);
  EXPECT_GT(leaking, 0);
}

TEST(CheckSeparation, GridOverTheLimitIsRefusedBeforeAllocating) {
  const Mesh sphere = test::make_sphere(1.0, {0, 0, 0});
  const auto start = std::chrono::steady_clock::now();
  Grid huge = unit_grid(kMaxGridDim);
  try {
    check_separation({sphere}, VoxelSet(huge), 26);
    FAIL() << "a 2^20-cubed grid was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kResourceExhausted) << e.what();
  }
  try {
    check_separation({sphere}, VoxelSet(unit_grid(10)), 6, 1000);  // 12^3 = 1728 > 1000
    FAIL() << "a box over max_voxels was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kResourceExhausted) << e.what();
  }
  EXPECT_NO_THROW(check_separation({sphere}, VoxelSet(unit_grid(10)), 6, 1728));
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 1.0);
}

TEST(CheckSeparation, RejectsUnsupportedConnectivityAndInvalidInput) {
  const Mesh sphere = test::make_sphere(1.0, {0, 0, 0});
  const Grid g = test::grid_for(sphere, 10);
  for (int k : {0, 4, 8, 27}) {
    try {
      check_separation({sphere}, VoxelSet(g), k);
      FAIL() << k;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), StatusCode::kInvalidArgument);
    }
  }
  Mesh bad = sphere;
  bad.triangles[5] = 1u << 30;
  EXPECT_THROW(check_separation({bad}, VoxelSet(g), 6), Error);
  EXPECT_THROW(check_within_cover({bad}, VoxelSet(g)), Error);
  EXPECT_THROW(check_separation({sphere}, VoxelSet(), 6), Error);  // no grid
}

TEST(CheckSeparation, TwoHundredFiftyEightCubedBoxAroundASphereShellIsSeparatingAndEmptyIsNot) {
  // The time is printed, not asserted: speed belongs in bench/, and this machine may be loaded.
  // Grid 256^3 (checked box 258^3) around a finely tessellated sphere; the result is the analytic
  // shell of voxels whose centre is within one voxel of the sphere, which is 26-separating: a
  // 26-step moves the centre by at most sqrt(3) < 2, and the tessellation is within 0.2 voxels.
  const double r = 1.0;
  const Mesh sphere = test::make_sphere(r, {0, 0, 0}, 192, 96);
  Grid g;
  g.dims = {256, 256, 256};
  g.voxel_size = 2.2 / 256;
  g.origin = {-1.1, -1.1, -1.1};
  const double rl = r / g.voxel_size;
  const Vec3d c = g.lattice_from_world({0, 0, 0});
  std::vector<V3> shell;
  for (int64_t k = 0; k < 256; ++k)
    for (int64_t j = 0; j < 256; ++j)
      for (int64_t i = 0; i < 256; ++i) {
        const double d = std::hypot(mid(i) - c.x, mid(j) - c.y, mid(k) - c.z);
        if (std::fabs(d - rl) <= 1.0) shell.push_back({i, j, k});
      }
  const VoxelSet result = voxel_set_from_indices(g, shell);
  for (int k : {6, 26}) {
    const auto start = std::chrono::steady_clock::now();
    const SeparationReport rep = check_separation({sphere}, result, k);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("check_separation 258^3, k=%d: %.3f s (|I^d| = %llu, |O^d| = %llu)\n", k, seconds,
                static_cast<unsigned long long>(rep.inside_voxels),
                static_cast<unsigned long long>(rep.outside_voxels));
    EXPECT_TRUE(rep.separating) << rep.message;
    EXPECT_GT(rep.inside_voxels, 0u);
    EXPECT_GT(rep.outside_voxels, 0u);
    // The empty result leaks; the fill has to get inside first.
  }
  const auto start = std::chrono::steady_clock::now();
  const SeparationReport empty = check_separation({sphere}, VoxelSet(g), 26);
  std::printf("check_separation 258^3, empty result: %.3f s\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  EXPECT_FALSE(empty.separating);
}

// ================================================================================================
// The classification behind it: exact counts on lattice-aligned shapes.

// Voxel v meets the surface of the closed box [lo, hi]^3 iff it meets the box and is not inside
// its open interior.
bool meets_box_surface(const V3& v, double lo, double hi) {
  bool meets = true, on_surface = false;
  for (int a = 0; a < 3; ++a) {
    meets = meets && double(v[a]) <= hi && double(v[a]) + 1 >= lo;
    on_surface = on_surface || double(v[a]) <= lo || double(v[a]) + 1 >= hi;
  }
  return meets && on_surface;
}
bool centre_in_open_box(const V3& v, double lo, double hi) {
  for (int a = 0; a < 3; ++a)
    if (!(double(v[a]) + 0.5 > lo && double(v[a]) + 0.5 < hi)) return false;
  return true;
}

void expect_box_classified_exactly(const Mesh& box, const Grid& g, double lo, double hi,
                                   uint64_t inside, uint64_t touched) {
  const VoxelClassification cls = classify_checked_box({box}, g);
  uint64_t wrong = 0;
  for_each_box_voxel(cls, [&](int64_t i, int64_t j, int64_t k) {
    const V3 v{i, j, k};
    const VoxelClass expected = meets_box_surface(v, lo, hi)    ? VoxelClass::kTouched
                                : centre_in_open_box(v, lo, hi) ? VoxelClass::kInside
                                                                : VoxelClass::kOutside;
    if (cls.at(i, j, k) != expected && wrong++ == 0)
      ADD_FAILURE() << "voxel " << str(v) << " is " << int(cls.at(i, j, k)) << ", expected "
                    << int(expected);
  });
  EXPECT_EQ(wrong, 0u);
  EXPECT_EQ(count_class(cls, VoxelClass::kInside), inside);
  EXPECT_EQ(count_class(cls, VoxelClass::kTouched), touched);
  const SeparationReport r = check_separation({box}, VoxelSet(g), 6);
  EXPECT_EQ(r.inside_voxels, inside);
  EXPECT_EQ(r.outside_voxels, cls.classes.size() - inside - touched);
}

TEST(Classification, BoxWithFacesOnIntegerPlanesHasTheExactInteriorCount) {
  // Faces x = 2 and x = 10 touch voxel layers 1, 2 and 9, 10; interior voxels 3..8: 6^3. The
  // face diagonals y = x pass through column centres: ties must count one crossing.
  expect_box_classified_exactly(test::make_box({2, 2, 2}, {10, 10, 10}), unit_grid(12), 2, 10, 216,
                                1000 - 216);
}

TEST(Classification, BoxWithFacesOnHalfIntegerPlanesHasTheExactInteriorCount) {
  // Faces through voxel centres: columns x = 2.5 lie in the side faces and on the edges of the
  // top and bottom. Touched layers 2 and 10; interior 3..9: 7^3.
  expect_box_classified_exactly(test::make_box({2.5, 2.5, 2.5}, {10.5, 10.5, 10.5}), unit_grid(13),
                                2.5, 10.5, 343, 729 - 343);
}

TEST(Classification, BoxOfQuadsIsClassifiedLikeTheBoxOfTriangles) {
  expect_box_classified_exactly(make_quad_box({2.5, 2.5, 2.5}, {10.5, 10.5, 10.5}), unit_grid(13),
                                2.5, 10.5, 343, 729 - 343);
  expect_box_classified_exactly(make_quad_box({2, 2, 2}, {10, 10, 10}), unit_grid(12), 2, 10, 216,
                                1000 - 216);
}

TEST(Classification, TiesWithCoordinatesWhoseDifferencesAreInexactAreExact) {
  // The face diagonals run from (1e-30, 1e-30) to (4, 4), through the column centres (1.5, 1.5)
  // and (2.5, 2.5), and 4 - 1e-30 is no double: the tie needs the exact expansion stage.
  const Mesh box = test::make_box({1e-30, 1e-30, 1e-30}, {4, 4, 4});
  const Grid g = unit_grid(6);
  const VoxelClassification cls = classify_checked_box({box}, g);
  for (int64_t k = 1; k <= 2; ++k)
    for (int64_t j = 1; j <= 2; ++j)
      for (int64_t i = 1; i <= 2; ++i)
        EXPECT_EQ(cls.at(i, j, k), VoxelClass::kInside) << i << j << k;
  EXPECT_EQ(count_class(cls, VoxelClass::kInside), 8u);
  EXPECT_EQ(cls.at(5, 5, 5), VoxelClass::kOutside);
  EXPECT_EQ(cls.at(1, 1, 5), VoxelClass::kOutside);
  EXPECT_EQ(cls.at(2, 2, -1), VoxelClass::kOutside);
}

// L1 distance from c to the nearest / farthest point of voxel v.
double l1_min(const V3& v, const Vec3d& c) {
  double s = 0;
  for (int a = 0; a < 3; ++a) s += std::max({0.0, double(v[a]) - c[a], c[a] - double(v[a]) - 1});
  return s;
}
double l1_max(const V3& v, const Vec3d& c) {
  double s = 0;
  for (int a = 0; a < 3; ++a)
    s += std::max(std::fabs(double(v[a]) - c[a]), std::fabs(double(v[a]) + 1 - c[a]));
  return s;
}

TEST(Classification, OctahedronOnLatticeCentresMatchesTheAnalyticTestAtEveryVoxel) {
  // Vertices, edges and faces run through voxel centres, lattice points and voxel edges. A voxel
  // meets the surface |x-c|_1 = r iff min over it <= r <= max; an untouched centre is inside iff
  // |centre - c|_1 < r.
  struct Case {
    double r;
    Vec3d c;
  };
  for (const Case& cs : {Case{5, {8.5, 8.5, 8.5}}, Case{4.5, {8.5, 8.5, 8.5}}, Case{5, {8, 8, 8}},
                         Case{6, {8.5, 8, 9.5}}}) {
    const Mesh oct = test::make_octahedron(cs.r, cs.c);
    const Grid g = unit_grid(17);
    const VoxelClassification cls = classify_checked_box({oct}, g);
    uint64_t wrong = 0, inside = 0;
    for_each_box_voxel(cls, [&](int64_t i, int64_t j, int64_t k) {
      const V3 v{i, j, k};
      const double centre_l1 =
          std::fabs(mid(i) - cs.c.x) + std::fabs(mid(j) - cs.c.y) + std::fabs(mid(k) - cs.c.z);
      const VoxelClass expected = (l1_min(v, cs.c) <= cs.r && cs.r <= l1_max(v, cs.c))
                                      ? VoxelClass::kTouched
                                  : centre_l1 < cs.r ? VoxelClass::kInside
                                                     : VoxelClass::kOutside;
      inside += expected == VoxelClass::kInside;
      if (cls.at(i, j, k) != expected && wrong++ == 0)
        ADD_FAILURE() << "r " << cs.r << " voxel " << str(v) << " is " << int(cls.at(i, j, k))
                      << ", expected " << int(expected);
    });
    EXPECT_EQ(wrong, 0u) << "r " << cs.r;
    EXPECT_GT(inside, 10u);
  }
}

TEST(Classification, SphereParityMatchesTheAnalyticInsideAtEveryUntouchedVoxel) {
  // The tessellation is inscribed and deviates < 0.1 voxel from the sphere, while an untouched
  // centre is > 0.5 voxel from it: both tests must agree everywhere.
  std::mt19937 rng(3);
  for (int trial = 0; trial < 5; ++trial) {
    const PosedSphere s = posed_sphere(15, {20 + 0.137 * trial, 19.71, 20.3 - 0.29 * trial}, rng);
    const Grid g = unit_grid(41);
    const VoxelClassification cls = classify_checked_box({s.mesh}, g);
    uint64_t wrong = 0, inside = 0;
    for_each_box_voxel(cls, [&](int64_t i, int64_t j, int64_t k) {
      const VoxelClass got = cls.at(i, j, k);
      if (got == VoxelClass::kTouched) return;
      const double d = std::hypot(mid(i) - s.centre.x, mid(j) - s.centre.y, mid(k) - s.centre.z);
      const VoxelClass expected = d < s.radius ? VoxelClass::kInside : VoxelClass::kOutside;
      inside += expected == VoxelClass::kInside;
      if (got != expected && wrong++ == 0)
        ADD_FAILURE() << "voxel " << i << "," << j << "," << k << " d " << d;
    });
    EXPECT_EQ(wrong, 0u);
    EXPECT_GT(inside, 10000u);
  }
}

TEST(Classification, TorusHoleIsOutsideAndTheTubeIsInside) {
  const double big = 12, small = 5;
  const Vec3d c{20.3, 20.1, 8.2};
  const Mesh torus = test::make_torus(big, small, c);
  const Grid g = unit_grid(41, 41, 17);
  const VoxelClassification cls = classify_checked_box({torus}, g);
  EXPECT_EQ(cls.at(20, 20, 8), VoxelClass::kOutside);  // the centre of the hole
  EXPECT_EQ(cls.at(20, 20, 0), VoxelClass::kOutside);
  EXPECT_EQ(cls.at(32, 20, 8), VoxelClass::kInside);  // in the tube
  uint64_t wrong = 0;
  for_each_box_voxel(cls, [&](int64_t i, int64_t j, int64_t k) {
    const VoxelClass got = cls.at(i, j, k);
    if (got == VoxelClass::kTouched) return;
    const double rho = std::hypot(mid(i) - c.x, mid(j) - c.y);
    const bool in = std::hypot(rho - big, mid(k) - c.z) < small;
    if ((got == VoxelClass::kInside) != in && wrong++ == 0)
      ADD_FAILURE() << "voxel " << i << "," << j << "," << k;
  });
  EXPECT_EQ(wrong, 0u);
}

TEST(Classification, VoxelsTouchedAreExactlyTheBruteForceCover) {
  std::mt19937 rng(5);
  const PosedSphere s = posed_sphere(1.0, {0.02, 0.03, -0.01}, rng);
  const Grid g = shifted_grid_for(s.mesh, 30);
  const std::set<V3> cover = brute_force_cover({s.mesh}, g);
  const VoxelClassification cls =
      classify_voxels({s.mesh}, g, {0, 0, 0}, {g.dims[0], g.dims[1], g.dims[2]});
  std::set<V3> touched;
  for_each_box_voxel(cls, [&](int64_t i, int64_t j, int64_t k) {
    if (cls.at(i, j, k) == VoxelClass::kTouched) touched.insert({i, j, k});
  });
  EXPECT_EQ(touched, cover);
}

TEST(Classification, TrianglesThroughLatticePointsTouchExactlyTheBruteForceCover) {
  // Integer vertices P + u, P + v, P - u - v: the lattice point P (the centroid) is on the
  // triangle, so the eight voxels around it touch it at a corner, and the plane's slopes are
  // rounded ratios. Distances to other voxels are 0 or at least ~1e-3, so the oracle is reliable.
  std::mt19937 rng(17);
  std::uniform_int_distribution<int> offset(-4, 4);
  const Grid g = unit_grid(16);
  for (int n = 0; n < 300; ++n) {
    const V3 p{8, 8, 8};
    V3 u, v;
    for (int a = 0; a < 3; ++a) {
      u[a] = offset(rng);
      v[a] = offset(rng);
    }
    Mesh m;
    for (const V3& q :
         {V3{p[0] + u[0], p[1] + u[1], p[2] + u[2]}, V3{p[0] + v[0], p[1] + v[1], p[2] + v[2]},
          V3{p[0] - u[0] - v[0], p[1] - u[1] - v[1], p[2] - u[2] - v[2]}})
      for (int a = 0; a < 3; ++a) m.positions.push_back(float(q[a]));
    m.triangles = {0, 1, 2};
    const std::set<V3> cover = brute_force_cover({m}, g);
    const VoxelClassification cls = classify_voxels({m}, g, {0, 0, 0}, {16, 16, 16});
    std::set<V3> touched;
    for_each_box_voxel(cls, [&](int64_t i, int64_t j, int64_t k) {
      if (cls.at(i, j, k) == VoxelClass::kTouched) touched.insert({i, j, k});
    });
    ASSERT_EQ(touched, cover) << "u " << str(u) << " v " << str(v);
    for (int dz = -1; dz <= 0; ++dz)
      for (int dy = -1; dy <= 0; ++dy)
        for (int dx = -1; dx <= 0; ++dx) EXPECT_TRUE(touched.count({8 + dx, 8 + dy, 8 + dz}));
  }
}

// ================================================================================================
// check_within_cover

TEST(CheckWithinCover, TrueCoverHasNoStrayVoxels) {
  std::mt19937 rng(9);
  const PosedSphere s = posed_sphere(1.0, {0, 0, 0}, rng);
  const Grid g = shifted_grid_for(s.mesh, 40);
  const CoverReport r = check_within_cover({s.mesh}, to_set(g, brute_force_cover({s.mesh}, g)));
  EXPECT_EQ(r.stray_voxels, 0u);
  const Mesh box = test::make_box({2, 2, 2}, {10, 10, 10});  // faces touching voxels exactly
  EXPECT_EQ(
      check_within_cover({box}, to_set(unit_grid(12), brute_force_cover({box}, unit_grid(12))))
          .stray_voxels,
      0u);
}

TEST(CheckWithinCover, FindsAPlantedStrayVoxelFarFromTheMesh) {
  const Mesh sphere = test::make_sphere(1.0, {0, 0, 0});
  const Grid g = shifted_grid_for(sphere, 30);
  std::set<V3> voxels = brute_force_cover({sphere}, g);
  voxels.insert({0, 0, 1});
  const CoverReport r = check_within_cover({sphere}, to_set(g, voxels));
  EXPECT_EQ(r.stray_voxels, 1u);
  EXPECT_EQ(r.first_stray, (V3{0, 0, 1}));
}

TEST(CheckWithinCover, VoxelsJustOutsideTheCoverAreStrays) {
  // Every 26-neighbour of the cover that is not in it fails to meet the surface; add them all.
  const Mesh box = test::make_box({2, 2, 2}, {10, 10, 10});
  const Grid g = unit_grid(13);
  const std::set<V3> cover = brute_force_cover({box}, g);
  std::set<V3> grown = cover;
  for (const V3& v : cover)
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) grown.insert({v[0] + dx, v[1] + dy, v[2] + dz});
  uint64_t extra = 0;
  for (const V3& v : grown)
    extra += !cover.count(v) && v[0] >= 0 && v[1] >= 0 && v[2] >= 0 && v[0] < 13 && v[1] < 13 &&
             v[2] < 13;
  ASSERT_GT(extra, 0u);
  EXPECT_EQ(check_within_cover({box}, to_set(g, grown)).stray_voxels, extra);
}

TEST(CheckWithinCover, StaysSparseOnA2048CubedGrid) {
  // A dense bitmap of this grid would be 1 GiB; the cover check, the column count and the
  // components only touch the result's bricks.
  const Mesh sphere = test::make_sphere(1.0, {0, 0, 0});
  Grid g;
  g.dims = {2048, 2048, 2048};
  g.voxel_size = 1.0 / 20;
  g.origin = {-51.2 - 0.0157, -51.2 - 0.0131, -51.2 - 0.0093};
  std::set<V3> voxels = brute_force_cover({sphere}, g);
  ASSERT_GT(voxels.size(), 5000u);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(check_within_cover({sphere}, to_set(g, voxels)).stray_voxels, 0u);
  voxels.insert({2000, 2000, 2000});
  const VoxelSet with_stray = to_set(g, voxels);
  const CoverReport r = check_within_cover({sphere}, with_stray);
  EXPECT_EQ(r.stray_voxels, 1u);
  EXPECT_EQ(r.first_stray, (V3{2000, 2000, 2000}));
  EXPECT_EQ(connected_components(with_stray, 26), 2u);
  EXPECT_GE(max_voxels_per_column(with_stray, 2), 2);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 2.0);
  EXPECT_THROW(check_separation({sphere}, with_stray, 26), Error);  // 2050^3 > 2^30 voxels
}

TEST(CheckWithinCover, EmptyResultHasNoStrays) {
  EXPECT_EQ(
      check_within_cover({test::make_sphere(1, {0, 0, 0})}, VoxelSet(unit_grid(8))).stray_voxels,
      0u);
}

// ================================================================================================
// max_voxels_per_column and connected_components

TEST(MaxVoxelsPerColumn, CountsTheFullestColumnAlongEachAxisAcrossBricks) {
  const Grid g = unit_grid(40);
  const VoxelSet set = voxel_set_from_indices(
      g, {{1, 1, 1}, {1, 1, 2}, {1, 1, 5}, {1, 1, 20}, {2, 1, 1}, {30, 1, 1}, {3, 3, 3}});
  EXPECT_EQ(max_voxels_per_column(set, 2), 4);  // x = 1, y = 1: z = 1, 2, 5, 20 (two bricks)
  EXPECT_EQ(max_voxels_per_column(set, 0), 3);  // y = 1, z = 1: x = 1, 2, 30
  EXPECT_EQ(max_voxels_per_column(set, 1), 1);
  EXPECT_EQ(max_voxels_per_column(VoxelSet(g), 2), 0);
  EXPECT_THROW(max_voxels_per_column(set, 3), Error);
}

TEST(MaxVoxelsPerColumn, AHalfIntegerBoxShellIsThickAlongEveryAxis) {
  const VoxelSet set = to_set(unit_grid(13), half_integer_box_shell(2, 10));
  for (int axis = 0; axis < 3; ++axis) EXPECT_EQ(max_voxels_per_column(set, axis), 9);
}

TEST(ConnectedComponents, HandMadeSetsCountByConnectivity) {
  const Grid g = unit_grid(20);
  const VoxelSet l_shape =
      voxel_set_from_indices(g, {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {2, 1, 0}, {2, 2, 0}});
  for (int k : {6, 18, 26}) EXPECT_EQ(connected_components(l_shape, k), 1u) << k;
  const VoxelSet corner = voxel_set_from_indices(g, {{0, 0, 0}, {1, 1, 1}});
  EXPECT_EQ(connected_components(corner, 26), 1u);
  EXPECT_EQ(connected_components(corner, 18), 2u);
  EXPECT_EQ(connected_components(corner, 6), 2u);
  const VoxelSet edge = voxel_set_from_indices(g, {{4, 4, 4}, {5, 5, 4}});
  EXPECT_EQ(connected_components(edge, 26), 1u);
  EXPECT_EQ(connected_components(edge, 18), 1u);
  EXPECT_EQ(connected_components(edge, 6), 2u);
  // Across brick corners (7 -> 8 is a brick boundary on every axis).
  const VoxelSet across = voxel_set_from_indices(g, {{7, 7, 7}, {8, 8, 8}, {8, 7, 7}});
  EXPECT_EQ(connected_components(across, 26), 1u);
  EXPECT_EQ(connected_components(across, 6), 2u);
  EXPECT_EQ(connected_components(VoxelSet(g), 6), 0u);
  const VoxelSet apart = voxel_set_from_indices(g, {{0, 0, 0}, {2, 0, 0}, {15, 15, 15}});
  EXPECT_EQ(connected_components(apart, 26), 3u);
  EXPECT_THROW(connected_components(apart, 8), Error);
}

TEST(ConnectedComponents, AgreesWithABruteForceSearchOnRandomSets) {
  const int64_t n = 21;
  const Grid g = unit_grid(n);
  std::mt19937 rng(13);
  for (const double density : {0.1, 0.25, 0.4}) {
    std::bernoulli_distribution on(density);
    std::vector<uint8_t> dense(size_t(n * n * n));
    std::vector<V3> voxels;
    for (int64_t k = 0; k < n; ++k)
      for (int64_t j = 0; j < n; ++j)
        for (int64_t i = 0; i < n; ++i)
          if (on(rng)) {
            dense[size_t(i + n * (j + n * k))] = 1;
            voxels.push_back({i, j, k});
          }
    const VoxelSet set = voxel_set_from_indices(g, voxels);
    for (int kk : {6, 18, 26}) {
      std::vector<uint8_t> seen(dense.size(), 0);
      uint64_t components = 0;
      for (const V3& start : voxels) {
        if (seen[size_t(start[0] + n * (start[1] + n * start[2]))]) continue;
        ++components;
        std::vector<V3> stack{start};
        seen[size_t(start[0] + n * (start[1] + n * start[2]))] = 1;
        while (!stack.empty()) {
          const V3 v = stack.back();
          stack.pop_back();
          for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
              for (int dx = -1; dx <= 1; ++dx) {
                if (!adjacent(dx, dy, dz, kk)) continue;
                const int64_t x = v[0] + dx, y = v[1] + dy, z = v[2] + dz;
                if (x < 0 || y < 0 || z < 0 || x >= n || y >= n || z >= n) continue;
                const size_t i = size_t(x + n * (y + n * z));
                if (!dense[i] || seen[i]) continue;
                seen[i] = 1;
                stack.push_back({x, y, z});
              }
        }
      }
      EXPECT_EQ(connected_components(set, kk), components) << "density " << density << " k " << kk;
    }
  }
}

}  // namespace
}  // namespace topovox
