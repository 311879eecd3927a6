// Tests of write_voxels' dispatch and temporary-file protocol (core/io/src/export.cpp).
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "support/scratch_dir.h"
#include "topovox/io/voxel_io.h"

namespace topovox {
namespace {

namespace fs = std::filesystem;

using test::read_text;
using test::ScratchDir;
using test::write_text;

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
  ScratchDir dir("io_export");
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
  ScratchDir dir("io_export");
  const std::string path = dir.file("keep.ijk");
  write_text(path, "previous contents\n");
  fs::create_directory(path + ".tmp");  // the temporary file cannot be created
  EXPECT_THROW(io::write_voxels(path, small_set()), Error);
  EXPECT_EQ(read_text(path), "previous contents\n");
}

TEST(AtomicWrite, SuccessReplacesTheFileAndLeavesNoTemporary) {
  ScratchDir dir("io_export");
  for (const std::string& ext : io::voxel_output_extensions()) {
    const std::string path = dir.file("out" + ext);
    write_text(path, "stale");
    io::write_voxels(path, small_set(), {64, 64});
    EXPECT_FALSE(fs::exists(temporary_of(path))) << ext;
    EXPECT_GT(fs::file_size(path), 5u) << ext;
    EXPECT_NE(read_text(path), "stale") << ext;
  }
  EXPECT_EQ(dir.entries(), io::voxel_output_extensions().size());
}

TEST(Export, ExtensionsAreCaseInsensitive) {
  ScratchDir dir("io_export");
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
  ScratchDir dir("io_export");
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
  ScratchDir dir("io_export");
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
