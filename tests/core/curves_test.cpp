// Curves as centre lines with the 1D targets: sheets gives 26-connected voxels, faces
// 6-connected ones, every voxel within reach of the curve, on random Bezier splines, helices and
// a knot in every basis, in random poses; ties on lattice planes follow the perturbation.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "support/test_meshes.h"
#include "support/voxelize_helpers.h"
#include "topovox/scene.h"
#include "topovox/verify.h"
#include "topovox/voxelize.h"

namespace topovox {
namespace {

constexpr double kPi = 3.14159265358979323846;

// An independent evaluation of a segment (the bases written out as weights, not as the
// library's power form).
Vec3d eval(const Curves& c, size_t s, double t) {
  const size_t i = c.segments[s];
  auto P = [&](size_t k) {
    return Vec3d{c.points[4 * (i + k)], c.points[4 * (i + k) + 1], c.points[4 * (i + k) + 2]};
  };
  double w[4] = {0, 0, 0, 0};
  const double u = 1 - t;
  switch (c.basis) {
    case Curves::Basis::kLinear:
      w[0] = u, w[1] = t;
      break;
    case Curves::Basis::kBezier:
      w[0] = u * u * u, w[1] = 3 * u * u * t, w[2] = 3 * u * t * t, w[3] = t * t * t;
      break;
    case Curves::Basis::kBSpline:
      w[0] = u * u * u / 6, w[1] = (3 * t * t * t - 6 * t * t + 4) / 6;
      w[2] = (-3 * t * t * t + 3 * t * t + 3 * t + 1) / 6, w[3] = t * t * t / 6;
      break;
    case Curves::Basis::kCatmullRom:
      w[0] = 0.5 * (-t + 2 * t * t - t * t * t), w[1] = 0.5 * (2 - 5 * t * t + 3 * t * t * t);
      w[2] = 0.5 * (t + 4 * t * t - 3 * t * t * t), w[3] = 0.5 * (-t * t + t * t * t);
      break;
    case Curves::Basis::kHermite: {
      const Vec3d p0 = P(0), p1 = P(1);
      const Vec3d m0{c.tangents[4 * i], c.tangents[4 * i + 1], c.tangents[4 * i + 2]};
      const Vec3d m1{c.tangents[4 * i + 4], c.tangents[4 * i + 5], c.tangents[4 * i + 6]};
      const double h00 = 2 * t * t * t - 3 * t * t + 1, h10 = t * t * t - 2 * t * t + t;
      const double h01 = -2 * t * t * t + 3 * t * t, h11 = t * t * t - t * t;
      return {h00 * p0.x + h10 * m0.x + h01 * p1.x + h11 * m1.x,
              h00 * p0.y + h10 * m0.y + h01 * p1.y + h11 * m1.y,
              h00 * p0.z + h10 * m0.z + h01 * p1.z + h11 * m1.z};
    }
  }
  Vec3d r;
  for (int k = 0; k < points_per_segment(c.basis); ++k) {
    const Vec3d p = P(size_t(k));
    r.x += w[k] * p.x, r.y += w[k] * p.y, r.z += w[k] * p.z;
  }
  return r;
}

void add_point(Curves& c, const Vec3d& p) {
  c.points.insert(c.points.end(), {float(p.x), float(p.y), float(p.z), 0.01f});
}

// A curve through `pts` (a smooth path) in the given basis; consecutive segments share ends.
Curves through(const std::vector<Vec3d>& pts, Curves::Basis basis) {
  Curves c;
  c.basis = basis;
  c.name = std::string(curve_basis_name(basis));
  const size_t n = pts.size();
  switch (basis) {
    case Curves::Basis::kLinear:
      for (const Vec3d& p : pts) add_point(c, p);
      for (uint32_t i = 0; i + 1 < n; ++i) c.segments.push_back(i);
      break;
    case Curves::Basis::kBezier:  // Catmull-Rom tangents as Bezier handles
      for (size_t i = 0; i + 1 < n; ++i) {
        const Vec3d a = pts[i], b = pts[i + 1];
        const Vec3d pa = pts[i == 0 ? 0 : i - 1], nb = pts[std::min(n - 1, i + 2)];
        if (i == 0) add_point(c, a);
        add_point(c, {a.x + (b.x - pa.x) / 6, a.y + (b.y - pa.y) / 6, a.z + (b.z - pa.z) / 6});
        add_point(c, {b.x - (nb.x - a.x) / 6, b.y - (nb.y - a.y) / 6, b.z - (nb.z - a.z) / 6});
        add_point(c, b);
        c.segments.push_back(uint32_t(3 * i));
      }
      break;
    case Curves::Basis::kBSpline:
    case Curves::Basis::kCatmullRom:
      for (const Vec3d& p : pts) add_point(c, p);
      for (uint32_t i = 0; i + 3 < n; ++i) c.segments.push_back(i);
      break;
    case Curves::Basis::kHermite:
      for (size_t i = 0; i < n; ++i) {
        add_point(c, pts[i]);
        const Vec3d a = pts[i == 0 ? 0 : i - 1], b = pts[std::min(n - 1, i + 1)];
        c.tangents.insert(c.tangents.end(), {float((b.x - a.x) / 2), float((b.y - a.y) / 2),
                                             float((b.z - a.z) / 2), 0});
      }
      for (uint32_t i = 0; i + 1 < n; ++i) c.segments.push_back(i);
      break;
  }
  return c;
}

std::vector<Vec3d> helix(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> u(-1, 1);
  const double r = 0.6 + 0.2 * u(rng), pitch = 0.3 + 0.1 * u(rng), phase = 3 * u(rng);
  std::vector<Vec3d> p;
  for (int i = 0; i < n; ++i) {
    const double t = 0.35 * i + phase;
    p.push_back({r * std::cos(t), r * std::sin(t), pitch * t});
  }
  return p;
}

std::vector<Vec3d> trefoil(int n) {
  std::vector<Vec3d> p;
  for (int i = 0; i <= n; ++i) {
    const double t = 2 * kPi * i / n;
    p.push_back(
        {std::sin(t) + 2 * std::sin(2 * t), std::cos(t) - 2 * std::cos(2 * t), -std::sin(3 * t)});
  }
  return p;
}

std::vector<Vec3d> random_walk(std::mt19937& rng, int n) {
  std::normal_distribution<double> nd;
  std::vector<Vec3d> p{{0, 0, 0}};
  Vec3d d{1, 0, 0};
  for (int i = 1; i < n; ++i) {
    d = {d.x + 0.6 * nd(rng), d.y + 0.6 * nd(rng), d.z + 0.6 * nd(rng)};
    const double l = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
    d = {d.x / l, d.y / l, d.z / l};
    p.push_back({p.back().x + 0.4 * d.x, p.back().y + 0.4 * d.y, p.back().z + 0.4 * d.z});
  }
  return p;
}

// A random rotation and offset of the path.
void pose(std::vector<Vec3d>& pts, std::mt19937& rng) {
  std::uniform_real_distribution<double> ang(0, 2 * kPi), off(-0.3, 0.3);
  const double a = ang(rng), b = ang(rng), c = ang(rng);
  const Vec3d o{off(rng), off(rng), off(rng)};
  for (Vec3d& p : pts) {
    Vec3d q{p.x * std::cos(a) - p.y * std::sin(a), p.x * std::sin(a) + p.y * std::cos(a), p.z};
    q = {q.x, q.y * std::cos(b) - q.z * std::sin(b), q.y * std::sin(b) + q.z * std::cos(b)};
    q = {q.x * std::cos(c) + q.z * std::sin(c), q.y, -q.x * std::sin(c) + q.z * std::cos(c)};
    p = {q.x + o.x, q.y + o.y, q.z + o.z};
  }
}

uint64_t voxel_count(const std::vector<Brick>& bricks) {
  uint64_t n = 0;
  for (const Brick& b : bricks) n += uint64_t(b.count());
  return n;
}

TEST(Curves, SheetsAre26ConnectedAndFaces6ConnectedInEveryBasis) {
  std::mt19937 rng(99);
  const Curves::Basis bases[] = {Curves::Basis::kLinear, Curves::Basis::kBezier,
                                 Curves::Basis::kBSpline, Curves::Basis::kCatmullRom,
                                 Curves::Basis::kHermite};
  int checked = 0;
  for (int shape = 0; shape < 3; ++shape)
    for (Curves::Basis basis : bases) {
      std::vector<Vec3d> pts = shape == 0   ? helix(rng, 30)
                               : shape == 1 ? trefoil(40)
                                            : random_walk(rng, 30);
      pose(pts, rng);
      const Curves c = through(pts, basis);
      ASSERT_TRUE(validate(c).ok()) << validate(c).message();
      for (int res : {40, 150}) {
        const Grid g = test::grid_for(test::scene_of(c), res);
        // Dense samples of the curve (world), for the distance check.
        std::vector<Vec3d> samples;
        for (size_t s = 0; s < c.segments.size(); ++s)
          for (int k = 0; k <= 400; ++k) samples.push_back(eval(c, s, k / 400.0));
        for (Target t : {Target::kSheets, Target::kFaces}) {
          const VoxelSet v = test::voxelize_with(test::scene_of(c), g, t);
          const std::string what = std::string(curve_basis_name(basis)) + " shape " +
                                   std::to_string(shape) + " at " + std::to_string(res) + " " +
                                   std::string(target_info(t).name);
          ASSERT_GT(v.voxel_count(), 10u) << what;
          EXPECT_EQ(connected_components(v, target_info(t).curve_connectivity), 1u) << what;
          // Every voxel holds a point of the curve (on a mid-plane or a face of it): its centre
          // is within sqrt(3)/2 voxel of the curve, up to the sampling's spacing.
          double worst = 0;
          v.for_each_voxel([&](int64_t i, int64_t j, int64_t k) {
            const Vec3d m =
                g.world_from_lattice({double(i) + 0.5, double(j) + 0.5, double(k) + 0.5});
            double best = 1e300;
            for (const Vec3d& p : samples)
              best = std::min(best, std::hypot(p.x - m.x, p.y - m.y, p.z - m.z));
            worst = std::max(worst, best / g.voxel_size);
          });
          EXPECT_LE(worst, std::sqrt(3.0) / 2 + 0.05) << what;
          ++checked;
        }
      }
    }
  EXPECT_EQ(checked, 60);
}

// The paper's "hair made of triangles": a thin tube of triangles around a curve is effectively
// 1D; the 1D targets slice its triangles with the planes and stay connected.
TEST(Curves, ThinTriangleTubesAreConnectedToo) {
  std::mt19937 rng(21);
  for (int shape = 0; shape < 3; ++shape) {
    std::vector<Vec3d> pts = shape == 0   ? helix(rng, 30)
                             : shape == 1 ? trefoil(40)
                                          : random_walk(rng, 40);
    pose(pts, rng);
    const Curves c = through(pts, Curves::Basis::kCatmullRom);
    const Grid g = test::grid_for(test::scene_of(c), 120);
    // Samples of the centre line, then a 5-sided tube of radius 0.2 voxel around them.
    std::vector<Vec3d> line;
    for (size_t s = 0; s < c.segments.size(); ++s)
      for (int k = 0; k < 20; ++k) line.push_back(eval(c, s, k / 20.0));
    const double r = 0.2 * g.voxel_size;
    Mesh tube;
    tube.name = "tube";
    const int sides = 5;
    for (size_t i = 0; i < line.size(); ++i) {
      const Vec3d& p = line[i];
      const Vec3d& q = line[std::min(i + 1, line.size() - 1)];
      const Vec3d& o = line[i == 0 ? 0 : i - 1];
      Vec3d t{q.x - o.x, q.y - o.y, q.z - o.z};
      const double tl = std::sqrt(t.x * t.x + t.y * t.y + t.z * t.z);
      t = {t.x / tl, t.y / tl, t.z / tl};
      Vec3d a = std::fabs(t.x) < 0.9 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0};
      const double d = a.x * t.x + a.y * t.y + a.z * t.z;
      a = {a.x - d * t.x, a.y - d * t.y, a.z - d * t.z};
      const double al = std::sqrt(a.x * a.x + a.y * a.y + a.z * a.z);
      a = {a.x / al, a.y / al, a.z / al};
      const Vec3d b{t.y * a.z - t.z * a.y, t.z * a.x - t.x * a.z, t.x * a.y - t.y * a.x};
      for (int k = 0; k < sides; ++k) {
        const double ang = 2 * kPi * k / sides;
        const double ca = r * std::cos(ang), sa = r * std::sin(ang);
        tube.positions.insert(tube.positions.end(),
                              {float(p.x + ca * a.x + sa * b.x), float(p.y + ca * a.y + sa * b.y),
                               float(p.z + ca * a.z + sa * b.z)});
      }
      if (i == 0) continue;
      const uint32_t r0 = uint32_t((i - 1) * sides), r1 = uint32_t(i * sides);
      for (uint32_t k = 0; k < uint32_t(sides); ++k) {
        const uint32_t k1 = (k + 1) % uint32_t(sides);
        tube.triangles.insert(tube.triangles.end(),
                              {r0 + k, r0 + k1, r1 + k, r0 + k1, r1 + k1, r1 + k});
      }
    }
    ASSERT_TRUE(validate(tube).ok());
    Scene s;
    s.meshes.push_back(tube);
    for (Target t : {Target::kSheets, Target::kFaces}) {
      const VoxelSet v = test::voxelize_with(s, g, t);
      ASSERT_GT(v.voxel_count(), 50u);
      EXPECT_EQ(connected_components(v, target_info(t).curve_connectivity), 1u)
          << "shape " << shape << " " << target_info(t).name;
      // And it is about the curve's own voxelization: nearly the same voxels.
      const VoxelSet cv = test::voxelize_with(test::scene_of(c), g, t);
      const VoxelLookup lc(cv);
      uint64_t shared = 0;
      v.for_each_voxel([&](int64_t i, int64_t j, int64_t k) { shared += lc.contains(i, j, k); });
      EXPECT_GT(shared, cv.voxel_count() * 8 / 10) << "shape " << shape;
    }
  }
}

// Effective dimension: with a surface target, a curve thinner than half a voxel is 1D (sheets for
// a 6-separating target, faces for a 26-separating one), a thick one is a tube; the scene's
// result is the union of its parts, and the stats say what was chosen.
TEST(Curves, EffectiveDimensionMixesOneAndTwoDimensionalParts) {
  std::mt19937 rng(8);
  std::vector<Vec3d> pts = helix(rng, 20);
  Curves hair = through(pts, Curves::Basis::kBezier);  // radius 0.01: 1D at this resolution
  Analytic ball;
  ball.a = 0.5;
  ball.transform = Affine::translation({0, 0, 4});
  Scene mixed, only_ball, only_hair;
  mixed.curves.push_back(hair);
  mixed.analytic.push_back(ball);
  only_ball.analytic.push_back(ball);
  only_hair.curves.push_back(hair);
  GridSpec spec;
  spec.resolution = 100;
  const Grid g = make_grid(spec, scene_bounds(mixed));
  for (auto [t, line] : {std::pair{Target::kCrosshair, Target::kSheets},
                         std::pair{Target::kDiagonals, Target::kFaces}}) {
    VoxelizeOptions o;
    o.target = t;
    VoxelizeStats st;
    const auto got = voxelize(mixed, g, o, &st).sorted_bricks();
    EXPECT_NE(st.dimensions.find("1 curve and 0 meshes as 1D (" +
                                 std::string(target_info(line).name) + ")"),
              std::string::npos)
        << st.dimensions;
    // The union of the sphere with t and the hair with its 1D target.
    VoxelSet want = voxelize(only_ball, g, o);
    o.target = line;
    const VoxelSet h = voxelize(only_hair, g, o);
    for (const TileBricks& tb : h.tiles()) want.append(TileBricks(tb));
    EXPECT_TRUE(got == want.sorted_bricks()) << target_info(t).name;
    EXPECT_EQ(st.voxels, voxel_count(got));
  }
  // A thick curve (radius 0.3 here) is a tube: 2D.
  for (size_t i = 3; i < hair.points.size(); i += 4) hair.points[i] = 0.3f;
  Scene thick;
  thick.curves.push_back(hair);
  VoxelizeStats st;
  voxelize(thick, g, VoxelizeOptions{}, &st);
  EXPECT_NE(st.dimensions.find("1 curve as tubes"), std::string::npos) << st.dimensions;
}

// A mixed-dimension scene: its surfaces (a sphere, a torus mesh and, with `tube`, a curve thick
// enough to be a tube), and its 1D parts (a hair thinner than half a voxel and a strip mesh
// marked 1D). `surfaces` and `lines` receive the two parts as scenes of their own.
Scene mixed_scene(bool tube, Scene* surfaces = nullptr, Scene* lines = nullptr) {
  std::mt19937 rng(21);
  Scene surface, line;
  Analytic ball;
  ball.a = 0.5;
  ball.transform = Affine::translation({0, 0, 2.5});
  surface.analytic.push_back(ball);
  surface.meshes.push_back(test::make_torus(0.8, 0.2, {0.5, -0.5, 0.5}));
  if (tube) {
    Curves thick = through(random_walk(rng, 12), Curves::Basis::kCatmullRom);
    for (size_t i = 3; i < thick.points.size(); i += 4) thick.points[i] = 0.15f;
    surface.curves.push_back(thick);
  }
  line.curves.push_back(through(helix(rng, 24), Curves::Basis::kBezier));  // radius 0.01
  Mesh strip = test::make_plane({-1.2, 1, 1}, {0.3, 1, 0.2}, 0.6);
  strip.dimension = Dimension::kCurve;
  line.meshes.push_back(strip);
  Scene mixed = surface;
  mixed.curves.insert(mixed.curves.end(), line.curves.begin(), line.curves.end());
  mixed.meshes.insert(mixed.meshes.end(), line.meshes.begin(), line.meshes.end());
  if (surfaces) *surfaces = surface;
  if (lines) *lines = line;
  return mixed;
}

// The union of two results tile by tile: tiles in z-y-x order, bricks sorted, a brick in both
// ORed (what voxelizing a scene's parts together must give).
VoxelSet union_by_tiles(const VoxelSet& a, const VoxelSet& b) {
  auto key = [](const TileBricks& t) {
    return std::array<int32_t, 3>{t.tile[2], t.tile[1], t.tile[0]};
  };
  VoxelSet out(a.grid());
  size_t i = 0, j = 0;
  const auto &ta = a.tiles(), &tb = b.tiles();
  while (i < ta.size() || j < tb.size()) {
    const bool take_a = j >= tb.size() || (i < ta.size() && key(ta[i]) <= key(tb[j]));
    const bool take_b = i >= ta.size() || (j < tb.size() && key(tb[j]) <= key(ta[i]));
    TileBricks t;
    t.tile = take_a ? ta[i].tile : tb[j].tile;
    std::vector<Brick> bricks;
    if (take_a) bricks = ta[i].bricks;
    if (take_b) bricks.insert(bricks.end(), tb[j].bricks.begin(), tb[j].bricks.end());
    std::sort(bricks.begin(), bricks.end(),
              [](const Brick& x, const Brick& y) { return x.coord < y.coord; });
    for (const Brick& br : bricks) {
      if (!t.bricks.empty() && t.bricks.back().coord == br.coord) {
        for (size_t w = 0; w < 8; ++w) t.bricks.back().mask[w] |= br.mask[w];
      } else {
        t.bricks.push_back(br);
      }
    }
    i += take_a, j += take_b;
    out.append(std::move(t));
  }
  return out;
}

void expect_same_tiles(const VoxelSet& got, const VoxelSet& want, const std::string& what) {
  ASSERT_EQ(got.tiles().size(), want.tiles().size()) << what;
  for (size_t t = 0; t < got.tiles().size(); ++t) {
    ASSERT_EQ(got.tiles()[t].tile, want.tiles()[t].tile) << what << ", tile " << t;
    ASSERT_TRUE(got.tiles()[t].bricks == want.tiles()[t].bricks) << what << ", tile " << t;
  }
}

// One tile stream for the whole scene: the result, tile for tile and in the same order, is the
// union of the surface part voxelized alone (with fill and the vote where asked) and the 1D part
// voxelized alone, also within a region.
TEST(Curves, MixedDimensionSceneIsTheUnionOfItsPartsTileByTile) {
  struct Case {
    bool tube;
    Target target;
    bool fill, vote, region;
  };
  const Case cases[] = {
      {true, Target::kCrosshair, false, false, false},
      {true, Target::kDiagonals, false, false, false},
      {true, Target::kCrosshair, false, false, true},
      {false, Target::kCrosshair, true, false, false},
      {false, Target::kEdges, true, true, false},
      {false, Target::kCenter, false, true, true},
  };
  for (const Case& c : cases) {
    Scene surfaces, lines;
    const Scene mixed = mixed_scene(c.tube, &surfaces, &lines);
    GridSpec spec;
    spec.resolution = 90;
    const Grid g = make_grid(spec, scene_bounds(mixed));
    VoxelizeOptions o;
    o.target = c.target;
    o.fill = c.fill;
    o.solid_vote = c.vote;
    o.tile_size = 16;
    o.threads = 2;
    if (c.region) o.region = VoxelRegion{{5, 10, 0}, {g.dims[0] - 7, g.dims[1], g.dims[2] - 20}};
    const std::string what = std::string(target_info(c.target).name) + (c.fill ? " fill" : "") +
                             (c.vote ? " vote" : "") + (c.region ? " region" : "") +
                             (c.tube ? " with a tube" : "");
    VoxelizeStats st;
    const VoxelSet got = voxelize(mixed, g, o, &st);
    const VoxelSet surface = voxelize(surfaces, g, o);
    const VoxelSet line = voxelize(lines, g, o);  // the 1D part alone takes its 1D target
    ASSERT_GT(surface.voxel_count(), 0u) << what;
    ASSERT_GT(line.voxel_count(), 0u) << what;
    expect_same_tiles(got, union_by_tiles(surface, line), what);
    EXPECT_EQ(st.voxels, got.voxel_count()) << what;
    EXPECT_NE(st.dimensions.find("1 curve and 1 mesh as 1D"), std::string::npos) << st.dimensions;
  }
}

// Records, for every tile it receives, the job's progress reported before it.
class ProgressRecordingSink final : public VoxelSink {
 public:
  void consume(TileBricks&& tile) override {
    progress_at_tile.push_back(progress);
    set.append(std::move(tile));
  }
  double progress = 0;  // the last fraction the job reported
  std::vector<double> progress_at_tile;
  VoxelSet set{Grid{}};
};

// A mixed-dimension scene streams like any other: the sink receives tiles while the job still
// works (between its progress reports, not all at the end), and a job cancelled by the sink at
// its first tile stops there instead of delivering the rest.
TEST(Curves, MixedDimensionSceneStreamsItsTilesAsTheyFinish) {
  const Scene mixed = mixed_scene(true);
  GridSpec spec;
  spec.resolution = 90;
  const Grid g = make_grid(spec, scene_bounds(mixed));
  VoxelizeOptions o;
  o.tile_size = 16;
  o.threads = 2;
  ProgressRecordingSink sink;
  sink.set = VoxelSet(g);
  o.progress = [&](double f) { sink.progress = f; };
  const VoxelizeStats st = voxelize(mixed, g, o, sink);
  ASSERT_FALSE(st.dimensions.empty());
  const size_t tiles = sink.progress_at_tile.size();
  ASSERT_GT(tiles, size_t(2 * o.threads + 1)) << "too few tiles to tell streaming apart";
  EXPECT_LT(sink.progress_at_tile.front(), 1.0) << "the first tile came after the job finished";
  EXPECT_GT(sink.progress_at_tile.back(), 0.0) << "no progress before the last tile";
  EXPECT_LT(sink.progress_at_tile.back(), 1.0) << "the last tile came after the job finished";
  EXPECT_EQ(sink.progress, 1.0);
  EXPECT_TRUE(sink.set.sorted_bricks() == voxelize(mixed, g, o).sorted_bricks());

  // The sink stops the job at its first tile: the tiles already in flight (at most 2 * threads)
  // may still arrive, the others are never computed.
  test::CancelAtFirstTileSink cancelling;
  o.progress = nullptr;
  o.cancel = &cancelling.token;
  try {
    voxelize(mixed, g, o, cancelling);
    ADD_FAILURE() << "the cancelled job finished";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kCancelled) << e.what();
  }
  EXPECT_GE(cancelling.received, 1u);
  EXPECT_LE(cancelling.received, size_t(1 + 2 * o.threads)) << "of " << tiles << " tiles";
}

TEST(Curves, ResultDoesNotDependOnTiles) {
  std::mt19937 rng(5);
  std::vector<Vec3d> pts = random_walk(rng, 60);
  const Scene s = test::scene_of(through(pts, Curves::Basis::kBezier));
  const Grid g = test::grid_for(s, 200);
  for (Target t : {Target::kSheets, Target::kFaces}) {
    const auto a = test::voxelize_with(s, g, t).sorted_bricks();
    EXPECT_TRUE(a == test::voxelize_with(s, g, {.target = t, .tile = 16}).sorted_bricks());
    EXPECT_TRUE(a == test::voxelize_with(s, g, {.target = t, .tile = 40}).sorted_bricks());
  }
}

// A straight line on lattice planes: the perturbation shifts it by +e, so a line exactly on a
// mid-plane does not cross it, and a line along a lattice edge lies on its 4 faces.
TEST(Curves, LinesOnLatticePlanesFollowThePerturbation) {
  const Grid g = test::unit_grid(12);
  Curves c;
  c.basis = Curves::Basis::kLinear;
  add_point(c, {1.3, 5.5, 6.5});  // along x, in the mid-planes y = 5.5 and z = 6.5
  add_point(c, {9.3, 5.5, 6.5});
  c.segments = {0};
  VoxelSet v = test::voxelize_with(test::scene_of(c), g, Target::kSheets);
  EXPECT_EQ(v.voxel_count(), 8u);  // the x mid-planes 1.5 .. 8.5, each in voxel (m, 5, 6)
  const VoxelLookup l(v);
  for (int m = 1; m <= 8; ++m) EXPECT_TRUE(l.contains(m, 5, 6)) << m;
  // Along the lattice edge y = 5, z = 6: each x face crossing marks 2 x 4 voxels.
  c.points = {1.3f, 5, 6, 0, 9.3f, 5, 6, 0};
  v = test::voxelize_with(test::scene_of(c), g, Target::kFaces);
  EXPECT_EQ(v.voxel_count(), 9u * 4u);  // voxels 1..9 along x, 4 around the edge
  const VoxelLookup f(v);
  for (int x = 1; x <= 9; ++x)
    for (int y = 4; y <= 5; ++y)
      for (int z = 5; z <= 6; ++z) EXPECT_TRUE(f.contains(x, y, z)) << x << y << z;
}

TEST(Curves, BadCurvesAreRejectedNamingTheField) {
  Curves c;
  c.name = "hair";
  c.basis = Curves::Basis::kBezier;
  c.points = {0, 0, 0, 1, 1, 0, 0, 1, 2, 0, 0, 1};
  c.segments = {0};
  EXPECT_NE(validate(c).message().find("segments[0]"), std::string::npos);
  EXPECT_NE(validate(c).message().find("'hair'"), std::string::npos);
  c.points.push_back(3), c.points.push_back(0), c.points.push_back(0), c.points.push_back(-1);
  EXPECT_NE(validate(c).message().find("radius is negative"), std::string::npos);
  c.points.back() = 1;
  EXPECT_TRUE(validate(c).ok());
  c.points[5] = std::nanf("");
  EXPECT_NE(validate(c).message().find("points[1]"), std::string::npos);
  c.points[5] = 0;
  c.basis = Curves::Basis::kHermite;
  EXPECT_NE(validate(c).message().find("tangents"), std::string::npos);
  // The 1D targets take curves only; with surface targets curves are tubes, which have no
  // solid for center.
  c.basis = Curves::Basis::kBezier;
  Scene s;
  s.curves.push_back(c);
  const Grid g = test::grid_for(test::scene_of(c), 16);
  VoxelizeOptions o;
  EXPECT_GT(voxelize(s, g, o).voxel_count(), 0u);  // crosshair: the tube
  o.target = Target::kCenter;
  try {
    voxelize(s, g, o);
    FAIL() << "center on curves";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("options.target"), std::string::npos);
  }
  s.analytic.push_back({});
  o.target = Target::kSheets;
  EXPECT_THROW(voxelize(s, g, o), Error);
}

}  // namespace
}  // namespace topovox
