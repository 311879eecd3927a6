// Tests of write_voxels' dispatch and temporary-file protocol (core/io/src/export.cpp).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "topovox/io/voxel_io.h"

namespace topovox {
namespace {

namespace fs = std::filesystem;

class ScratchDir {
 public:
  ScratchDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            ("topovox_io_export_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~ScratchDir() { fs::remove_all(path_); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  size_t entries() const {
    return size_t(std::distance(fs::directory_iterator(path_), fs::directory_iterator()));
  }

 private:
  fs::path path_;
};

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

VoxelSet small_set() {
  Grid g;
  g.origin = {1, 2, 3};
  g.voxel_size = 0.5;
  g.dims = {20, 10, 30};
  return voxel_set_from_indices(g, {{0, 0, 0}, {19, 9, 29}, {5, 5, 5}, {6, 5, 5}});
}

std::string temporary_of(const std::string& path) {
  return path.ends_with(".png") ? path + ".tmp.png" : path + ".tmp";
}

TEST(AtomicWrite, FailedWriteLeavesNoFile) {
  ScratchDir dir;
  // The target is a directory: every format writes its temporary file, then the rename fails.
  for (const std::string& ext : io::voxel_output_extensions()) {
    const std::string path = dir.file("target" + ext);
    fs::create_directory(path);
    try {
      io::write_voxels(path, small_set());
      ADD_FAILURE() << ext << ": no error";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), StatusCode::kInternal) << e.what();
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(temporary_of(path))) << ext;
    EXPECT_TRUE(fs::is_directory(path)) << ext;
    EXPECT_TRUE(fs::is_empty(path)) << ext;
  }
  EXPECT_EQ(dir.entries(), io::voxel_output_extensions().size());  // only the directories
}

TEST(AtomicWrite, FailedWriteKeepsThePreviousFile) {
  ScratchDir dir;
  const std::string path = dir.file("keep.ijk");
  std::ofstream(path) << "previous contents\n";
  fs::create_directory(path + ".tmp");  // the temporary file cannot be created
  EXPECT_THROW(io::write_voxels(path, small_set()), Error);
  EXPECT_EQ(read_text(path), "previous contents\n");
}

TEST(AtomicWrite, SuccessReplacesTheFileAndLeavesNoTemporary) {
  ScratchDir dir;
  for (const std::string& ext : io::voxel_output_extensions()) {
    const std::string path = dir.file("out" + ext);
    std::ofstream(path) << "stale";
    io::write_voxels(path, small_set(), {64, 64});
    EXPECT_FALSE(fs::exists(temporary_of(path))) << ext;
    EXPECT_GT(fs::file_size(path), 5u) << ext;
    EXPECT_NE(read_text(path), "stale") << ext;
  }
  EXPECT_EQ(dir.entries(), io::voxel_output_extensions().size());
}

TEST(Export, ExtensionsAreCaseInsensitive) {
  ScratchDir dir;
  EXPECT_TRUE(io::is_voxel_output("a/b.BinVox"));
  EXPECT_TRUE(io::is_voxel_output("x.PNG"));
  EXPECT_FALSE(io::is_voxel_output("x.obj"));
  EXPECT_FALSE(io::is_voxel_output("vdb"));
  EXPECT_FALSE(io::is_voxel_output("dir.vdb/file"));
  const std::string path = dir.file("UPPER.IJK");
  io::write_voxels(path, small_set());
  EXPECT_TRUE(io::read_voxels(path).sorted_bricks() == small_set().sorted_bricks());
  EXPECT_EQ(read_text(path).rfind("# origin 1 2 3\n", 0), 0u);
}

TEST(Export, UnknownExtensionIsInvalidArgument) {
  ScratchDir dir;
  const std::string path = dir.file("voxels.xyz");
  try {
    io::write_voxels(path, small_set());
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_EQ(dir.entries(), 0u);
}

TEST(Export, RejectsInvalidGridsAndVoxelsOutsideTheGrid) {
  ScratchDir dir;
  EXPECT_THROW(io::write_voxels(dir.file("nogrid.ijk"), VoxelSet()), Error);

  Grid g;
  g.dims = {5, 5, 5};
  VoxelSet stray(g);
  TileBricks tile;
  Brick b;
  b.coord = {0, 0, 0};
  b.set(6, 0, 0);  // x = 6 is outside dims 5
  tile.bricks.push_back(b);
  stray.append(std::move(tile));
  for (const std::string& ext : io::voxel_output_extensions()) {
    try {
      io::write_voxels(dir.file("stray" + ext), stray);
      ADD_FAILURE() << ext << ": no error";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), StatusCode::kInvalidArgument) << e.what();
      EXPECT_NE(std::string(e.what()).find("outside"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(dir.entries(), 0u);
}

}  // namespace
}  // namespace topovox
