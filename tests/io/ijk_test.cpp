// Tests of the .ijk writer (core/io/src/export.cpp) and reader (core/io/src/read_voxels.cpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <tuple>

#include "support/scratch_dir.h"
#include "topovox/io/voxel_io.h"

namespace topovox {
namespace {

using test::read_text;
using test::ScratchDir;
using test::write_text;

std::vector<std::array<int64_t, 3>> random_voxels(const Grid& g, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<std::array<int64_t, 3>> v;
  for (int i = 0; i < n; ++i) {
    std::array<int64_t, 3> p;
    for (size_t a = 0; a < 3; ++a)
      p[a] = std::uniform_int_distribution<int64_t>(0, g.dims[a] - 1)(rng);
    v.push_back(p);
  }
  v.push_back({0, 0, 0});
  v.push_back({g.dims[0] - 1, g.dims[1] - 1, g.dims[2] - 1});
  return v;
}

// Expects read_voxels(path) to throw kInvalidArgument with every piece of `parts` in its message.
void expect_rejected(const std::string& path, const std::vector<std::string>& parts) {
  try {
    io::read_voxels(path);
    ADD_FAILURE() << path << " was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kInvalidArgument) << e.what();
    for (const std::string& p : parts)
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what() << " lacks " << p;
  }
}

TEST(IjkRoundTrip, PreservesGridAndVoxels) {
  ScratchDir dir("io_ijk");
  Grid g;
  // Values without short decimal forms: the round trip must still be bit-exact.
  g.origin = {0.1, -1.0 / 3.0, 1e-7 + 12345.678};
  g.voxel_size = 0.0123456789012345;
  g.dims = {37, 300, 9};
  const VoxelSet set = voxel_set_from_indices(g, random_voxels(g, 5000, 1));
  const std::string path = dir.file("round.ijk");
  io::write_voxels(path, set);
  const VoxelSet back = io::read_voxels(path);
  EXPECT_EQ(back.grid().origin.x, g.origin.x);
  EXPECT_EQ(back.grid().origin.y, g.origin.y);
  EXPECT_EQ(back.grid().origin.z, g.origin.z);
  EXPECT_EQ(back.grid().voxel_size, g.voxel_size);
  EXPECT_EQ(back.grid().dims, g.dims);
  EXPECT_EQ(back.voxel_count(), set.voxel_count());
  EXPECT_TRUE(back.sorted_bricks() == set.sorted_bricks());
}

// The voxels of `voxels` cut into tiles of `tile` bricks per edge, the tiles in `tile_order`
// (their z-y-x order, as the engine hands them over, or reversed), bricks sorted in each tile.
enum class TileOrder { kEngine, kReversed };
VoxelSet tiled(const Grid& g, const std::vector<std::array<int64_t, 3>>& voxels, int tile,
               TileOrder tile_order) {
  std::map<std::array<int32_t, 3>, std::map<BrickCoord, Brick>> tiles;  // keyed z, y, x
  for (const auto& v : voxels) {
    const BrickCoord c{int32_t(v[0] / kBrickSize), int32_t(v[1] / kBrickSize),
                       int32_t(v[2] / kBrickSize)};
    Brick& b = tiles[{c.z / tile, c.y / tile, c.x / tile}][c];
    b.coord = c;
    b.set(int(v[0] % kBrickSize), int(v[1] % kBrickSize), int(v[2] % kBrickSize));
  }
  std::vector<TileBricks> list;
  for (const auto& [key, bricks] : tiles) {
    TileBricks t;
    t.tile = {key[2], key[1], key[0]};
    for (const auto& [coord, brick] : bricks) t.bricks.push_back(brick);
    list.push_back(std::move(t));
  }
  if (tile_order == TileOrder::kReversed) std::reverse(list.begin(), list.end());
  VoxelSet set(g);
  for (TileBricks& t : list) set.append(std::move(t));
  return set;
}

// The .ijk body lists the voxels sorted by k, then j, then i, whatever tiles made the set and in
// whatever order they came: the same bytes for every tiling.
TEST(Ijk, ListsVoxelsSortedByKThenJThenIWhateverTheTiling) {
  ScratchDir dir("io_ijk");
  Grid g;
  g.dims = {70, 45, 50};
  std::vector<std::array<int64_t, 3>> voxels = random_voxels(g, 3000, 7);
  std::sort(voxels.begin(), voxels.end(), [](const auto& a, const auto& b) {
    return std::tie(a[2], a[1], a[0]) < std::tie(b[2], b[1], b[0]);
  });
  voxels.erase(std::unique(voxels.begin(), voxels.end()), voxels.end());
  std::string expected = "# origin 0 0 0\n# voxel_size 1\n# dims 70 45 50\n";
  for (const auto& v : voxels)
    expected +=
        std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]) + "\n";
  for (const int tile : {1, 2, 4, 16})
    for (const TileOrder order : {TileOrder::kEngine, TileOrder::kReversed}) {
      const std::string path = dir.file("order.ijk");
      io::write_voxels(path, tiled(g, voxels, tile, order));
      EXPECT_TRUE(read_text(path) == expected) << "tile " << tile << " order " << int(order);
    }
}

TEST(Ijk, RejectsMalformedLinesNamingFileAndLine) {
  ScratchDir dir("io_ijk");
  const std::string header = "# origin 0 0 0\n# voxel_size 1\n# dims 10 10 10\n";
  expect_rejected(write_text(dir.file("two.ijk"), header + "1 2 3\n\n4 5\n"), {"two.ijk:6:"});
  expect_rejected(write_text(dir.file("word.ijk"), header + "1 2 x\n"), {"word.ijk:4:"});
  expect_rejected(write_text(dir.file("four.ijk"), header + "1 2 3 4\n"), {"four.ijk:4:"});
  expect_rejected(write_text(dir.file("frac.ijk"), header + "1 2.5 3\n"), {"frac.ijk:4:"});
  expect_rejected(write_text(dir.file("origin.ijk"), "# origin 0 zero 0\n"), {"origin.ijk:1:"});
  expect_rejected(write_text(dir.file("nohead.ijk"), "# origin 0 0 0\n1 2 3\n"),
                  {"nohead.ijk:2:", "dims"});
  expect_rejected(write_text(dir.file("late.ijk"), header + "1 2 3\n# dims 20 20 20\n"),
                  {"late.ijk:5:"});
}

TEST(Ijk, RejectsVoxelsOutsideTheGrid) {
  ScratchDir dir("io_ijk");
  const std::string header = "# origin 0 0 0\n# voxel_size 1\n# dims 10 20 30\n";
  expect_rejected(write_text(dir.file("x.ijk"), header + "0 0 0\n10 0 0\n"),
                  {"x.ijk:5:", "outside"});
  expect_rejected(write_text(dir.file("neg.ijk"), header + "0 -1 0\n"), {"neg.ijk:4:", "outside"});
  expect_rejected(write_text(dir.file("z.ijk"), header + "9 19 30\n"), {"z.ijk:4:", "outside"});
}

TEST(Ijk, RejectsInvalidGridsBeforeBuilding) {
  ScratchDir dir("io_ijk");
  expect_rejected(
      write_text(dir.file("size.ijk"), "# origin 0 0 0\n# voxel_size 0\n# dims 10 10 10\n1 1 1\n"),
      {"size.ijk"});
  expect_rejected(
      write_text(dir.file("nan.ijk"), "# origin nan 0 0\n# voxel_size 1\n# dims 10 10 10\n"),
      {"nan.ijk"});
  expect_rejected(write_text(dir.file("huge.ijk"),
                             "# origin 0 0 0\n# voxel_size 1\n# dims 10 2000000 10\n1 1 1\n"),
                  {"huge.ijk"});
  expect_rejected(
      write_text(dir.file("zero.ijk"), "# origin 0 0 0\n# voxel_size 1\n# dims 0 1 1\n"),
      {"zero.ijk"});
}

TEST(Ijk, HeaderOnlyIsAnEmptySet) {
  ScratchDir dir("io_ijk");
  const VoxelSet set = io::read_voxels(
      write_text(dir.file("empty.ijk"),
                 "# origin 1 2 3\r\n# voxel_size 0.5\r\n# a comment\r\n# dims 4 5 6\r\n"));
  EXPECT_EQ(set.voxel_count(), 0u);
  EXPECT_EQ(set.grid().dims, (std::array<int64_t, 3>{4, 5, 6}));
  EXPECT_EQ(set.grid().origin.y, 2);
  EXPECT_EQ(set.grid().voxel_size, 0.5);
}

TEST(Ijk, MissingFileIsNotFound) {
  ScratchDir dir("io_ijk");
  try {
    io::read_voxels(dir.file("absent.ijk"));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kNotFound);
    EXPECT_NE(std::string(e.what()).find("absent.ijk"), std::string::npos);
  }
}

}  // namespace
}  // namespace topovox
