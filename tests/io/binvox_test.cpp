// Tests of the .binvox writer (core/io/src/export_binvox.cpp) and reader (read_voxels.cpp).
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <random>
#include <string>

#include "support/scratch_dir.h"
#include "topovox/io/voxel_io.h"

namespace topovox {
namespace {

namespace fs = std::filesystem;

using test::read_text;
using test::ScratchDir;
using test::write_text;

// The (value, count) pairs after "data\n".
std::vector<std::pair<int, int>> runs_of(const std::string& file) {
  const size_t data = file.find("data\n");
  EXPECT_NE(data, std::string::npos);
  std::vector<std::pair<int, int>> runs;
  for (size_t p = data + 5; p + 1 < file.size(); p += 2)
    runs.push_back({uint8_t(file[p]), uint8_t(file[p + 1])});
  EXPECT_EQ((file.size() - data - 5) % 2, 0u);
  return runs;
}

void expect_rejected(const std::string& path, const std::string& part) {
  try {
    io::read_voxels(path);
    ADD_FAILURE() << path << " was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kInvalidArgument) << e.what();
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST(Binvox, HeaderAndVoxelOrderFollowTheBinvoxConvention) {
  ScratchDir dir("io_binvox");
  Grid g;
  g.origin = {1, 2, 3};
  g.voxel_size = 0.5;
  g.dims = {3, 4, 5};  // cubic binvox grid of D = 5
  const std::vector<std::array<int64_t, 3>> voxels = {{0, 0, 0}, {2, 3, 4}, {1, 0, 2}, {0, 3, 0}};
  const std::string path = dir.file("order.binvox");
  io::write_voxels(path, voxel_set_from_indices(g, voxels));
  const std::string file = read_text(path);
  ASSERT_EQ(file.rfind("#binvox 1\ndim 5 5 5\ntranslate 1 2 3\nscale 2.5\ndata\n", 0), 0u) << file;

  // Decode densely here (the test may; the writer must not) and compare with x*D*D + z*D + y.
  std::vector<int> dense;
  for (const auto& [value, count] : runs_of(file)) {
    EXPECT_TRUE(value == 0 || value == 1);
    EXPECT_GE(count, 1);
    dense.insert(dense.end(), size_t(count), value);
  }
  ASSERT_EQ(dense.size(), 125u);
  std::vector<int> expected(125, 0);
  for (const auto& v : voxels) expected[size_t(v[0] * 25 + v[2] * 5 + v[1])] = 1;
  EXPECT_EQ(dense, expected);
}

TEST(Binvox, RoundTripsSparseRuns) {
  ScratchDir dir("io_binvox");
  Grid g;
  g.origin = {1.5, -2, 0.25};
  g.voxel_size = 0.5;
  g.dims = {20, 300, 17};  // D = 300: a full y column is a run of 300 ones, longer than 255
  std::vector<std::array<int64_t, 3>> voxels;
  for (int64_t y = 0; y < 300; ++y) voxels.push_back({3, y, 4});
  for (int64_t y = 0; y < 300; ++y) voxels.push_back({3, y, 5});  // continues the run across z
  std::mt19937 rng(7);
  for (int n = 0; n < 3000; ++n)
    voxels.push_back({std::uniform_int_distribution<int64_t>(0, 19)(rng),
                      std::uniform_int_distribution<int64_t>(0, 299)(rng),
                      std::uniform_int_distribution<int64_t>(0, 16)(rng)});
  voxels.push_back({19, 299, 16});
  const VoxelSet set = voxel_set_from_indices(g, voxels);
  const std::string path = dir.file("sparse.binvox");
  io::write_voxels(path, set);

  uint64_t covered = 0;
  for (const auto& [value, count] : runs_of(read_text(path))) {
    ASSERT_TRUE(value == 0 || value == 1);
    ASSERT_GE(count, 1);
    covered += uint64_t(count);
  }
  EXPECT_EQ(covered, uint64_t{300} * 300 * 300);

  const VoxelSet back = io::read_voxels(path);
  EXPECT_EQ(back.grid().dims, (std::array<int64_t, 3>{300, 300, 300}));
  EXPECT_EQ(back.grid().origin.x, 1.5);
  EXPECT_EQ(back.grid().origin.y, -2);
  EXPECT_EQ(back.grid().origin.z, 0.25);
  EXPECT_EQ(back.grid().voxel_size, 0.5);
  EXPECT_EQ(back.voxel_count(), set.voxel_count());
  EXPECT_TRUE(back.sorted_bricks() == set.sorted_bricks());
}

TEST(Binvox, EmptyLargeGridIsWrittenAndReadWithoutDenseMemory) {
  ScratchDir dir("io_binvox");
  Grid g;
  g.dims = {1024, 1024, 1024};  // 2^30 voxels: a dense byte array would be 1 GiB
  const std::string path = dir.file("empty.binvox");
  const auto t0 = std::chrono::steady_clock::now();
  io::write_voxels(path, voxel_set_from_indices(g, {{512, 512, 512}}));
  const VoxelSet back = io::read_voxels(path);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(back.voxel_count(), 1u);
  EXPECT_EQ(back.sorted_bricks().at(0).coord, (BrickCoord{64, 64, 64}));
  // 2^30 / 255 zero pairs plus one run of ones.
  const uint64_t pairs = (fs::file_size(path) - read_text(path).find("data\n") - 5) / 2;
  EXPECT_LE(pairs, (uint64_t{1} << 30) / 255 + 4);
  EXPECT_LT(seconds, 10.0);
}

TEST(Binvox, RefusesCubesTooLargeForTheDenseFormat) {
  ScratchDir dir("io_binvox");
  Grid g;
  g.dims = {10000, 1, 1};  // D^3 = 10^12 voxels: at least 7.8 GB of zero runs
  const std::string path = dir.file("wide.binvox");
  try {
    io::write_voxels(path, voxel_set_from_indices(g, {{0, 0, 0}}));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kResourceExhausted) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".tmp"));
}

TEST(Binvox, RejectsOversizedDimsBeforeAllocating) {
  ScratchDir dir("io_binvox");
  expect_rejected(write_text(dir.file("huge.binvox"),
                             "#binvox 1\ndim 2000000 2000000 2000000\ntranslate 0 0 0\nscale 1\n"
                             "data\n"),
                  "dim 2000000");
  expect_rejected(write_text(dir.file("zero.binvox"), "#binvox 1\ndim 0 0 0\ndata\n"), "dim 0");
  expect_rejected(write_text(dir.file("cuboid.binvox"), "#binvox 1\ndim 4 4 8\ndata\n"),
                  "non-cubic");
}

TEST(Binvox, RejectsMalformedHeadersAndRuns) {
  ScratchDir dir("io_binvox");
  const std::string header = "#binvox 1\ndim 2 2 2\ntranslate 0 0 0\nscale 1\ndata\n";
  auto with_runs = [&](const std::string& name, std::initializer_list<int> bytes) {
    std::string s = header;
    for (int b : bytes) s += char(b);
    return write_text(dir.file(name), s);
  };
  expect_rejected(with_runs("short.binvox", {0, 7}), "ends after 7 of 8");
  expect_rejected(with_runs("long.binvox", {0, 7, 1, 2}), "passes the end");
  expect_rejected(with_runs("extra.binvox", {0, 8, 0, 1}), "beyond");
  expect_rejected(with_runs("value.binvox", {2, 8}), "run value 2");
  expect_rejected(with_runs("zero.binvox", {0, 0, 0, 8}), "length 0");
  expect_rejected(with_runs("odd.binvox", {0, 8, 1}), "odd");
  expect_rejected(write_text(dir.file("version.binvox"), "#binvox 2\ndim 2 2 2\ndata\n"),
                  "version 2");
  expect_rejected(write_text(dir.file("nodim.binvox"), "#binvox 1\ntranslate 0 0 0\ndata\n"),
                  "dim");
  expect_rejected(write_text(dir.file("nodata.binvox"), "#binvox 1\ndim 2 2 2\n"), "data");
  expect_rejected(write_text(dir.file("scale.binvox"), "#binvox 1\ndim 2 2 2\nscale -1\ndata\n"),
                  "scale.binvox");
  expect_rejected(write_text(dir.file("junk.binvox"), "#binvox 1\ndim 2 2 2\ncolour red\ndata\n"),
                  "colour red");
}

}  // namespace
}  // namespace topovox
