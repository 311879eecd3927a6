// InsideRule::kAuto: the generalized rule on open meshes, the winding rule on closed ones, and the
// choice reported in the stats.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "support/test_meshes.h"
#include "support/voxelize_helpers.h"
#include "topovox/voxelize.h"

namespace topovox {
namespace {

VoxelSet run(const std::vector<Mesh>& meshes, const Grid& g, InsideRule rule,
             VoxelizeStats* stats = nullptr, bool fill = false) {
  test::RunOptions o{
      .target = fill ? Target::kCrosshair : Target::kCenter, .threads = 2, .tile = 32};
  o.fill = fill;
  o.inside = rule;
  return voxelize(meshes, g, test::voxelize_options(o), stats);
}

// Bricks and masks in order: the same bytes a writer would see.
void expect_identical(const VoxelSet& a, const VoxelSet& b, const char* what) {
  ASSERT_EQ(a.tiles().size(), b.tiles().size()) << what;
  for (size_t t = 0; t < a.tiles().size(); ++t) {
    const auto& x = a.tiles()[t].bricks;
    const auto& y = b.tiles()[t].bricks;
    ASSERT_EQ(x.size(), y.size()) << what << " tile " << t;
    for (size_t i = 0; i < x.size(); ++i) {
      EXPECT_EQ(x[i].coord.x, y[i].coord.x) << what;
      EXPECT_EQ(x[i].coord.y, y[i].coord.y) << what;
      EXPECT_EQ(x[i].coord.z, y[i].coord.z) << what;
      EXPECT_EQ(x[i].mask, y[i].mask) << what << " tile " << t << " brick " << i;
    }
  }
}

// The sphere without the triangles whose vertices all lie below z = cut: open at the bottom.
Mesh sphere_cut_below(double cut) {
  const Mesh closed = test::make_sphere(1, {0, 0, 0}, 48, 24);
  Mesh out = closed;
  out.triangles.clear();
  for (size_t t = 0; t < closed.triangle_count(); ++t) {
    bool below = true;
    for (size_t k = 0; k < 3; ++k)
      below = below && closed.vertex(closed.triangles[3 * t + k]).z < cut;
    if (!below)
      out.triangles.insert(out.triangles.end(), &closed.triangles[3 * t],
                           &closed.triangles[3 * t + 3]);
  }
  return out;
}

TEST(InsideAuto, PicksGeneralizedOnAnOpenMeshAndReportsItsBoundary) {
  const Mesh open = sphere_cut_below(-0.85);
  ASSERT_LT(open.triangle_count(), test::make_sphere(1, {0, 0, 0}, 48, 24).triangle_count());
  const Grid g = test::grid_for(open, 40);
  VoxelizeStats auto_stats, generalized_stats, winding_stats;
  const VoxelSet chosen = run({open}, g, InsideRule::kAuto, &auto_stats);
  const VoxelSet generalized = run({open}, g, InsideRule::kGeneralized, &generalized_stats);
  const VoxelSet winding = run({open}, g, InsideRule::kWinding, &winding_stats);
  expect_identical(chosen, generalized, "auto vs generalized");
  // The open mesh streaks under the winding rule: the choice matters here.
  EXPECT_NE(chosen.voxel_count(), winding.voxel_count());
  EXPECT_EQ(auto_stats.inside_used, InsideRule::kGeneralized);
  EXPECT_EQ(generalized_stats.inside_used, InsideRule::kGeneralized);
  EXPECT_EQ(winding_stats.inside_used, InsideRule::kWinding);
  // The cut leaves one ring of 48 edges open.
  EXPECT_EQ(auto_stats.boundary_edges, 48u);
  EXPECT_EQ(generalized_stats.boundary_edges, 48u);
  EXPECT_EQ(auto_stats.winding_evaluations, generalized_stats.winding_evaluations);
  EXPECT_GT(auto_stats.winding_evaluations, 0u);
  // With --fill as well.
  expect_identical(run({open}, g, InsideRule::kAuto, nullptr, true),
                   run({open}, g, InsideRule::kGeneralized, nullptr, true), "fill");
}

TEST(InsideAuto, PicksWindingOnClosedMeshesWithTheSameBytes) {
  const Mesh sphere = test::make_sphere(1, {0, 0, 0}, 48, 24);
  // A triangle soup of the closed sphere welds closed by exact position.
  Mesh soup = sphere;
  soup.positions.clear();
  soup.triangles.clear();
  for (uint32_t v : sphere.triangles) {
    soup.triangles.push_back(uint32_t(soup.vertex_count()));
    for (size_t ax = 0; ax < 3; ++ax) soup.positions.push_back(sphere.positions[3 * v + ax]);
  }
  const std::vector<std::vector<Mesh>> cases = {
      {test::load_cgal_mesh("bunny00")},
      {sphere, test::make_sphere(0.5, {0.1, 0, 0})},                 // nested
      {sphere, test::make_box({0.2, -0.5, -0.5}, {1.5, 0.5, 0.5})},  // overlapping
      {soup},
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    const Grid g = test::grid_for(test::merge(cases[i]), 40);
    VoxelizeStats stats;
    const VoxelSet chosen = run(cases[i], g, InsideRule::kAuto, &stats);
    expect_identical(chosen, run(cases[i], g, InsideRule::kWinding), "closed");
    EXPECT_GT(chosen.voxel_count(), 500u) << i;
    EXPECT_EQ(stats.inside_used, InsideRule::kWinding) << i;
    EXPECT_EQ(stats.boundary_edges, 0u) << i;
    EXPECT_EQ(stats.winding_evaluations, 0u) << i;
    expect_identical(run(cases[i], g, InsideRule::kAuto, nullptr, true),
                     run(cases[i], g, InsideRule::kWinding, nullptr, true), "closed fill");
  }
}

TEST(InsideAuto, IsParsedNamedAndValidatedLikeTheOtherRules) {
  EXPECT_EQ(parse_inside("auto"), InsideRule::kAuto);
  EXPECT_STREQ(inside_name(InsideRule::kAuto), "auto");
  VoxelizeOptions o;
  o.target = Target::kCenter;
  o.inside = InsideRule::kAuto;
  EXPECT_TRUE(validate(o).ok());
  o.solid_vote = true;
  EXPECT_NE(validate(o).message().find("options.solid_vote"), std::string::npos);
  o.solid_vote = false;
  o.target = Target::kCrosshair;
  EXPECT_NE(validate(o).message().find("options.inside = auto"), std::string::npos);
  // Without a solid pass nothing is decided: the stats keep the default.
  VoxelizeStats stats;
  const Mesh sphere = test::make_sphere(1, {0, 0, 0});
  voxelize({sphere}, test::grid_for(sphere, 16), VoxelizeOptions{}, &stats);
  EXPECT_EQ(stats.inside_used, InsideRule::kWinding);
  EXPECT_EQ(stats.boundary_edges, 0u);
}

}  // namespace
}  // namespace topovox
