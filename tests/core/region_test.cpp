// VoxelizeOptions::region: a sub-box of the grid gives exactly the whole result restricted to it,
// computes only the tiles that meet it, and disjoint regions reassemble the whole result.
#include <gtest/gtest.h>

#include "support/test_meshes.h"
#include "topovox/voxelize.h"

namespace topovox {
namespace {

std::vector<Brick> restricted(const VoxelSet& whole, const VoxelRegion& r) {
  std::vector<std::array<int64_t, 3>> kept;
  whole.for_each_voxel([&](int64_t i, int64_t j, int64_t k) {
    if (i >= r.lo[0] && i < r.hi[0] && j >= r.lo[1] && j < r.hi[1] && k >= r.lo[2] && k < r.hi[2])
      kept.push_back({i, j, k});
  });
  return voxel_set_from_indices(whole.grid(), kept).sorted_bricks();
}

TEST(Region, IsTheWholeResultRestrictedToTheBoxForEveryKindOfTarget) {
  const Mesh bunny = test::load_cgal_mesh("bunny00");
  const Grid grid = test::grid_for(bunny, 100);
  // Not aligned to bricks or tiles on purpose.
  const VoxelRegion region{{13, 29, 7}, {71, 90, 60}};
  for (Target target : {Target::kCrosshair, Target::kFoam, Target::kCover, Target::kCenter}) {
    VoxelizeOptions o;
    o.target = target;
    o.threads = 2;
    o.tile_size = 32;
    VoxelizeStats whole_stats, part_stats;
    const VoxelSet whole = voxelize({bunny}, grid, o, &whole_stats);
    o.region = region;
    const VoxelSet part = voxelize({bunny}, grid, o, &part_stats);
    EXPECT_EQ(part.sorted_bricks(), restricted(whole, region)) << target_info(target).name;
    EXPECT_GT(part.voxel_count(), 0u);
    EXPECT_LT(part_stats.tiles, whole_stats.tiles) << "tiles outside the region were computed";
  }
}

TEST(Region, DisjointRegionsReassembleTheWholeResult) {
  const Mesh torus = test::make_torus(10, 3, {0.3, -0.2, 0.1});
  const Grid grid = test::grid_for(torus, 90);
  VoxelizeOptions o;
  o.target = Target::kTunnelFree26;
  o.threads = 2;
  o.tile_size = 16;
  const VoxelSet whole = voxelize({torus}, grid, o);
  VoxelSet joined(grid);
  uint64_t voxels = 0;
  const int64_t cut_x = 37, cut_z = 11;
  for (int ix = 0; ix < 2; ++ix)
    for (int iz = 0; iz < 2; ++iz) {
      o.region = VoxelRegion{{ix ? cut_x : 0, 0, iz ? cut_z : 0},
                             {ix ? grid.dims[0] : cut_x, grid.dims[1], iz ? grid.dims[2] : cut_z}};
      VoxelSet part = voxelize({torus}, grid, o);
      voxels += part.voxel_count();
      for (const TileBricks& t : part.tiles()) joined.append(TileBricks(t));
    }
  EXPECT_EQ(voxels, whole.voxel_count()) << "regions overlap or lose voxels";
  EXPECT_EQ(joined.sorted_bricks(), whole.sorted_bricks());
}

TEST(Region, OutsideTheGridOrEmptyIsRejectedNamingTheField) {
  const Mesh box = test::make_box({0, 0, 0}, {1, 1, 1});
  const Grid grid = test::grid_for(box, 16);
  VoxelizeOptions o;
  for (const VoxelRegion& r :
       {VoxelRegion{{0, 0, 0}, {0, 5, 5}}, VoxelRegion{{-1, 0, 0}, {5, 5, 5}},
        VoxelRegion{{0, 0, 0}, {5, 5, grid.dims[2] + 1}}}) {
    o.region = r;
    try {
      voxelize({box}, grid, o);
      ADD_FAILURE() << "accepted a bad region";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), StatusCode::kInvalidArgument);
      EXPECT_NE(std::string(e.what()).find("options.region"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace topovox
