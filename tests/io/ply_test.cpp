// Tests of the .ply writer (core/io/src/export.cpp): binary little-endian voxel centres.
#include <gtest/gtest.h>

#include <array>
#include <cstring>
#include <string>
#include <vector>

#include "support/scratch_dir.h"
#include "topovox/io/voxel_io.h"

namespace topovox {
namespace {

TEST(Ply, WritesVoxelCentresInWorldUnitsSortedByKThenJThenI) {
  const test::ScratchDir dir("io_ply");
  const std::string path = dir.file("centres.ply");
  Grid g;
  g.origin = {-1, 2, 10};
  g.voxel_size = 0.25;
  g.dims = {64, 64, 64};
  const VoxelSet set = voxel_set_from_indices(g, {{0, 0, 0}, {1, 2, 3}, {63, 9, 40}, {8, 8, 8}});
  io::write_voxels(path, set);

  const std::string file = test::read_text(path);
  const std::string end = "end_header\n";
  const size_t body = file.find(end);
  ASSERT_NE(body, std::string::npos);
  const std::string header = file.substr(0, body + end.size());
  EXPECT_EQ(header.rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u) << header;
  EXPECT_NE(header.find("element vertex 4\nproperty float x\nproperty float y\nproperty float z\n"),
            std::string::npos)
      << header;
  ASSERT_EQ(file.size() - header.size(), 4 * 3 * sizeof(float));

  // The canonical order of the voxel files: sorted by k, then j, then i.
  std::vector<float> expected;
  for (const auto& [i, j, k] :
       std::vector<std::array<int64_t, 3>>{{0, 0, 0}, {1, 2, 3}, {8, 8, 8}, {63, 9, 40}}) {
    expected.push_back(float(g.origin.x + (double(i) + 0.5) * g.voxel_size));
    expected.push_back(float(g.origin.y + (double(j) + 0.5) * g.voxel_size));
    expected.push_back(float(g.origin.z + (double(k) + 0.5) * g.voxel_size));
  }
  std::vector<float> got(12);
  std::memcpy(got.data(), file.data() + header.size(), 12 * sizeof(float));
  EXPECT_EQ(got, expected);
  // Voxel (1,2,3), the second, has its centre at (-1 + 1.5 * 0.25, 2 + 2.5 * 0.25, 10 + 3.5 *
  // 0.25).
  EXPECT_EQ(got[3], -0.625f);
  EXPECT_EQ(got[4], 2.625f);
  EXPECT_EQ(got[5], 10.875f);
}

}  // namespace
}  // namespace topovox
