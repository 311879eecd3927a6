// Tests of the .vdb writer (core/io/src/export_vdb.cpp), read back with OpenVDB itself.
#include <gtest/gtest.h>

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <random>
#include <set>

#include "support/scratch_dir.h"
#include "topovox/io/voxel_io.h"

namespace topovox {
namespace {

TEST(Vdb, ReadBackHasSameActiveVoxelsAndTransform) {
  const test::ScratchDir dir("io_vdb");
  const std::string path = dir.file("voxels.vdb");

  Grid g;
  g.origin = {-3.5, 0.125, 100};
  g.voxel_size = 0.1;
  g.dims = {200, 90, 70};
  std::set<std::array<int64_t, 3>> voxels;
  std::mt19937 rng(3);
  for (int n = 0; n < 20000; ++n)
    voxels.insert({std::uniform_int_distribution<int64_t>(0, 199)(rng),
                   std::uniform_int_distribution<int64_t>(0, 89)(rng),
                   std::uniform_int_distribution<int64_t>(0, 69)(rng)});
  for (int64_t i = 16; i < 24; ++i)  // one completely full brick
    for (int64_t j = 8; j < 16; ++j)
      for (int64_t k = 0; k < 8; ++k) voxels.insert({i, j, k});
  const VoxelSet set =
      voxel_set_from_indices(g, std::vector<std::array<int64_t, 3>>(voxels.begin(), voxels.end()));
  io::write_voxels(path, set);

  openvdb::initialize();
  openvdb::io::File file(path);
  file.open();
  openvdb::GridBase::Ptr base = file.readGrid("voxels");
  file.close();
  openvdb::BoolGrid::Ptr grid = openvdb::gridPtrCast<openvdb::BoolGrid>(base);
  ASSERT_TRUE(grid) << "grid 'voxels' is not a BoolGrid";

  EXPECT_EQ(grid->activeVoxelCount(), voxels.size());
  std::set<std::array<int64_t, 3>> active;
  for (auto it = grid->cbeginValueOn(); it; ++it) {
    ASSERT_TRUE(it.isVoxelValue());
    EXPECT_TRUE(it.getValue());
    const openvdb::Coord c = it.getCoord();
    active.insert({c.x(), c.y(), c.z()});
  }
  EXPECT_TRUE(active == voxels);

  // Index (i,j,k) is the centre of topovox voxel (i,j,k).
  EXPECT_DOUBLE_EQ(grid->voxelSize().x(), 0.1);
  for (const openvdb::Coord c : {openvdb::Coord(0, 0, 0), openvdb::Coord(199, 3, 69)}) {
    const openvdb::Vec3d w = grid->indexToWorld(c);
    EXPECT_NEAR(w.x(), g.origin.x + (c.x() + 0.5) * g.voxel_size, 1e-12);
    EXPECT_NEAR(w.y(), g.origin.y + (c.y() + 0.5) * g.voxel_size, 1e-12);
    EXPECT_NEAR(w.z(), g.origin.z + (c.z() + 0.5) * g.voxel_size, 1e-12);
  }
  EXPECT_EQ(grid->metaValue<openvdb::Vec3i>("topovox_dims"), openvdb::Vec3i(200, 90, 70));
  EXPECT_EQ(grid->metaValue<openvdb::Vec3d>("topovox_origin"), openvdb::Vec3d(-3.5, 0.125, 100));
}

}  // namespace
}  // namespace topovox
