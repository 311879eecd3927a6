// The generalized rule in scenes: interior material labels by each geometry's own generalized
// winding number (nested solids, one of them opened), and instances and analytic primitives
// inside an open mesh keeping their exact inside.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <vector>

#include "support/test_meshes.h"
#include "support/voxelize_helpers.h"
#include "topovox/voxelize.h"

namespace topovox {
namespace {

using Voxel = std::array<int64_t, 3>;

struct Label {
  uint32_t material, geometry;
  bool operator==(const Label&) const = default;
};

// Each set voxel's material and geometry, read from the tiles' attribute arrays (voxel n of a
// tile: its n-th set bit, bricks in order, words by z, bits from 0 up).
std::map<Voxel, Label> labels_of(const VoxelSet& set) {
  std::map<Voxel, Label> out;
  for (const TileBricks& tile : set.tiles()) {
    size_t n = 0;
    for (const Brick& b : tile.bricks)
      for (size_t z = 0; z < 8; ++z)
        for (int bit = 0; bit < 64; ++bit) {
          if (!(b.mask[z] >> bit & 1)) continue;
          const Voxel v{int64_t(b.coord.x) * 8 + (bit & 7), int64_t(b.coord.y) * 8 + (bit >> 3),
                        int64_t(b.coord.z) * 8 + int64_t(z)};
          out[v] = {tile.attributes.material.at(n), tile.attributes.geometry.at(n)};
          ++n;
        }
  }
  return out;
}

std::map<Voxel, Label> labelled(const Scene& scene, const Grid& g, InsideRule rule, int threads,
                                int tile, bool fill = false) {
  VoxelizeOptions o;
  o.target = fill ? Target::kCrosshair : Target::kCenter;
  o.fill = fill;
  o.inside = rule;
  o.threads = threads;
  o.tile_size = tile;
  o.attributes = {.material = true, .primitive = true};
  return labels_of(voxelize(scene, g, o));
}

std::set<Voxel> solid_of(const Scene& scene, const Grid& g, InsideRule rule, int tile = 32) {
  VoxelizeOptions o;
  o.target = Target::kCenter;
  o.inside = rule;
  o.threads = 2;
  o.tile_size = tile;
  std::set<Voxel> out;
  voxelize(scene, g, o).for_each_voxel([&](int64_t i, int64_t j, int64_t k) {
    out.insert({i, j, k});
  });
  return out;
}

Vec3d centre_of(const Grid& g, const Voxel& v) {
  return g.world_from_lattice({double(v[0]) + 0.5, double(v[1]) + 0.5, double(v[2]) + 0.5});
}

double length(const Vec3d& a) {
  return std::sqrt(a.x * a.x + a.y * a.y + a.z * a.z);
}
Vec3d minus(const Vec3d& a, const Vec3d& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}

// The sphere (radius r about the origin) without the triangles whose centroids lie within `hole`
// of `at`.
Mesh holed_sphere(double r, const Vec3d& at, double hole) {
  const Mesh closed = test::make_sphere(r, {0, 0, 0}, 64, 32);
  Mesh out = closed;
  out.triangles.clear();
  for (size_t t = 0; t < closed.triangle_count(); ++t) {
    Vec3d c{0, 0, 0};
    for (size_t k = 0; k < 3; ++k) {
      const Vec3d v = closed.vertex(closed.triangles[3 * t + k]);
      c = {c.x + v.x / 3, c.y + v.y / 3, c.z + v.z / 3};
    }
    if (length(minus(c, at)) > hole)
      out.triangles.insert(out.triangles.end(), &closed.triangles[3 * t],
                           &closed.triangles[3 * t + 3]);
  }
  return out;
}

// Two nested spheres about the origin, radii 1 (geometry 0, material 1) and 0.5 (geometry 1,
// material 2).
Scene nested(Mesh outer, Mesh inner) {
  Scene scene;
  scene.materials.resize(3);
  outer.material = 1;
  inner.material = 2;
  scene.meshes = {std::move(outer), std::move(inner)};
  return scene;
}

struct NestedCase {
  const char* what;
  Scene scene;
  Vec3d hole;  // the hole's centre (world)
  double hole_radius;
};

std::vector<NestedCase> nested_cases() {
  const Mesh outer = test::make_sphere(1, {0, 0, 0}, 64, 32);
  const Mesh inner = test::make_sphere(0.5, {0, 0, 0}, 64, 32);
  return {
      {"outer opened below", nested(holed_sphere(1, {0, 0, -1}, 0.35), inner), {0, 0, -1}, 0.35},
      {"inner opened below",
       nested(outer, holed_sphere(0.5, {0, 0, -0.5}, 0.2)),
       {0, 0, -0.5},
       0.2},
  };
}

// Interior voxels (no surface within 1.5 voxels) take the innermost sphere's label: material 2
// inside the inner sphere, 1 between them; the wrong ones lie within the hole's radius (+2 voxels)
// of its centre, and there are fewer of them than a ball of that radius holds.
TEST(GeneralizedScene, NestedSolidsWithAHoleTakeTheInnermostLabelAwayFromTheDamage) {
  for (const NestedCase& c : nested_cases()) {
    const Grid g = test::grid_for(c.scene, 40);
    const double margin = 1.5 * g.voxel_size, reach = c.hole_radius + 2 * g.voxel_size;
    const std::map<Voxel, Label> labels = labelled(c.scene, g, InsideRule::kGeneralized, 2, 16);
    size_t checked = 0, wrong = 0, above_the_hole = 0;
    for (const auto& [v, label] : labels) {
      const Vec3d p = centre_of(g, v);
      const double r = length(p);
      if (std::fabs(r - 1) < margin || std::fabs(r - 0.5) < margin || r > 1) continue;
      const Label want = r < 0.5 ? Label{2, 1} : Label{1, 0};
      const bool right = label == want;
      const bool near_damage = length(minus(p, c.hole)) <= reach;
      if (!right) {
        ++wrong;
        EXPECT_TRUE(near_damage) << c.what << ": " << v[0] << " " << v[1] << " " << v[2]
                                 << " material " << label.material << " want " << want.material;
      }
      // The z lines through the hole (where the winding rule's label is wrong or missing).
      above_the_hole += std::hypot(p.x - c.hole.x, p.y - c.hole.y) < c.hole_radius - g.voxel_size &&
                        p.z > c.hole.z && !near_damage && right;
      ++checked;
    }
    EXPECT_GT(checked, 5000u) << c.what;
    EXPECT_GT(above_the_hole, 50u) << c.what;
    const double ball = 4.0 / 3 * M_PI * std::pow(reach / g.voxel_size, 3);
    EXPECT_LE(double(wrong), ball) << c.what;
  }
}

// The labels are a function of the voxel: the same for any thread count and tile size (on the
// voxels both results set; the tile size may move a few voxels of the solid at the damage).
TEST(GeneralizedScene, LabelsAreIdenticalAcrossThreadsAndTileSizes) {
  for (const NestedCase& c : nested_cases()) {
    const Grid g = test::grid_for(c.scene, 32);
    const std::map<Voxel, Label> want = labelled(c.scene, g, InsideRule::kGeneralized, 1, 32);
    ASSERT_GT(want.size(), 5000u);
    for (auto [threads, tile] : {std::pair{4, 8}, std::pair{2, 64}}) {
      const std::map<Voxel, Label> got =
          labelled(c.scene, g, InsideRule::kGeneralized, threads, tile);
      size_t common = 0;
      for (const auto& [v, label] : got) {
        const auto it = want.find(v);
        if (it == want.end()) continue;
        ++common;
        EXPECT_EQ(label, it->second) << c.what << " threads " << threads << " tile " << tile;
      }
      EXPECT_GT(common + 50, want.size()) << c.what;
    }
    // With --fill the interior voxels keep the same labels.
    const std::map<Voxel, Label> filled =
        labelled(c.scene, g, InsideRule::kGeneralized, 2, 32, true);
    size_t interior = 0;
    for (const auto& [v, label] : want) {
      const Vec3d p = centre_of(g, v);
      const double r = length(p);
      if (std::fabs(r - 1) < 1.5 * g.voxel_size || std::fabs(r - 0.5) < 1.5 * g.voxel_size)
        continue;
      ASSERT_TRUE(filled.count(v));
      EXPECT_EQ(filled.at(v), label);
      ++interior;
    }
    EXPECT_GT(interior, 1000u);
  }
}

// Closed meshes: the generalized rule is the winding rule, labels included (and auto picks it).
TEST(GeneralizedScene, ClosedNestedSolidsKeepTheWindingRulesLabels) {
  const Scene scene =
      nested(test::make_sphere(1, {0, 0, 0}, 64, 32), test::make_sphere(0.5, {0.1, 0, 0}, 64, 32));
  const Grid g = test::grid_for(scene, 32);
  const std::map<Voxel, Label> want = labelled(scene, g, InsideRule::kWinding, 2, 16);
  EXPECT_EQ(labelled(scene, g, InsideRule::kGeneralized, 2, 16), want);
  EXPECT_EQ(labelled(scene, g, InsideRule::kAuto, 2, 16), want);
}

// An instanced closed mesh and analytic primitives inside an open mesh (a sphere with a hole at
// the bottom): each is inside exactly where it is inside (a voxel centre strictly inside it is in
// the solid; its own label names the interior voxels away from its surface), and the rest of the
// solid is the open mesh's own generalized solid but near the hole.
TEST(GeneralizedScene, InstancesAndAnalyticPrimitivesInsideAnOpenMeshKeepTheirInside) {
  const Vec3d hole{0, 0, -1};
  const double hole_radius = 0.35;
  Scene open_only;
  open_only.materials.resize(5);
  open_only.meshes.push_back(holed_sphere(1, hole, hole_radius));
  open_only.meshes.back().material = 1;
  Scene scene = open_only;
  // Instances (geometries 1 and 2): a cube, once translated, once stretched. (A mirroring
  // placement reverses its winding: inside the open mesh it would cancel it, as a closed shell of
  // the opposite orientation does under either rule.)
  scene.prototypes.push_back(test::make_box({-0.15, -0.15, -0.15}, {0.15, 0.15, 0.15}));
  scene.instances.push_back({0, Affine::translation({0.4, 0.1, 0.3}), 2});
  scene.instances.push_back(
      {0, Affine::scaling({1, 1, 1.5}).then(Affine::translation({-0.4, 0.2, 0.35})), 2});
  // Analytic (geometries 3 and 4): a sphere above the hole, a box beside it.
  Analytic sphere;
  sphere.a = 0.25;
  sphere.transform = Affine::translation({0, 0, -0.55});
  sphere.material = 3;
  Analytic box;
  box.kind = Analytic::Kind::kBox;
  box.a = box.b = box.c = 0.15;
  box.transform = Affine::translation({0.1, -0.45, -0.2});
  box.material = 4;
  scene.analytic = {sphere, box};
  ASSERT_TRUE(validate(scene).ok());
  const Grid g = test::grid_for(open_only, 40);
  struct Part {
    Vec3d centre, half;  // a sphere's radius in half.x, or a box's half extents
    bool round;
    uint32_t material, geometry;
  };
  const Part parts[] = {{{0.4, 0.1, 0.3}, {0.15, 0.15, 0.15}, false, 2, 1},
                        {{-0.4, 0.2, 0.35}, {0.15, 0.15, 0.225}, false, 2, 2},
                        {{0, 0, -0.55}, {0.25, 0, 0}, true, 3, 3},
                        {{0.1, -0.45, -0.2}, {0.15, 0.15, 0.15}, false, 4, 4}};
  // Signed distance to the part's surface (negative inside; exact inside a box).
  auto depth = [](const Part& part, const Vec3d& p) {
    const Vec3d d = minus(p, part.centre);
    if (part.round) return length(d) - part.half.x;
    return std::max(
        {std::fabs(d.x) - part.half.x, std::fabs(d.y) - part.half.y, std::fabs(d.z) - part.half.z});
  };
  const std::set<Voxel> alone = solid_of(open_only, g, InsideRule::kGeneralized);
  for (int tile : {16, 32}) {
    const std::map<Voxel, Label> labels = labelled(scene, g, InsideRule::kGeneralized, 2, tile);
    size_t inside_parts = 0;
    // Every voxel a part contains is set, and away from its surface it takes the part's label.
    for (int64_t k = 0; k < g.dims[2]; ++k)
      for (int64_t j = 0; j < g.dims[1]; ++j)
        for (int64_t i = 0; i < g.dims[0]; ++i) {
          const Voxel v{i, j, k};
          const Vec3d p = centre_of(g, v);
          for (const Part& part : parts) {
            const double d = depth(part, p);
            if (d >= -1e-9) continue;
            ASSERT_TRUE(labels.count(v)) << "tile " << tile << " " << i << " " << j << " " << k;
            if (d < -1.5 * g.voxel_size) {
              EXPECT_EQ(labels.at(v), (Label{part.material, part.geometry})) << i << " " << j;
              ++inside_parts;
            }
          }
        }
    EXPECT_GT(inside_parts, 200u);
    // Elsewhere the open mesh's own solid, but near the hole (the crossings of the parts split
    // the runs that are evaluated differently there).
    for (const auto& [v, label] : labels) {
      bool in_part = false;
      for (const Part& part : parts) in_part = in_part || depth(part, centre_of(g, v)) < 1e-9;
      if (!in_part && !alone.count(v)) {
        EXPECT_LE(length(minus(centre_of(g, v), hole)), hole_radius + 2 * g.voxel_size)
            << v[0] << " " << v[1] << " " << v[2];
      }
    }
    for (const Voxel& v : alone) {
      if (!labels.count(v)) {
        EXPECT_LE(length(minus(centre_of(g, v), hole)), hole_radius + 2 * g.voxel_size)
            << v[0] << " " << v[1] << " " << v[2];
      }
    }
  }
  // The instances give the result of their placed copies.
  Scene copies = scene;
  copies.prototypes.clear();
  copies.instances.clear();
  for (Mesh& m : scene_meshes(scene)) copies.meshes.push_back(std::move(m));
  copies.meshes.erase(copies.meshes.begin());  // scene_meshes lists the open mesh too
  EXPECT_EQ(solid_of(copies, g, InsideRule::kGeneralized),
            solid_of(scene, g, InsideRule::kGeneralized));
}

}  // namespace
}  // namespace topovox
