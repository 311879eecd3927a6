// Tests of write_voxels' dispatch (core/io/src/export.cpp) and of the way every output is
// written (core/io/src/output_file.cpp): unique temporaries, checked writes, the previous file
// kept on failure.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <algorithm>
#include <csignal>
#include <filesystem>
#include <string>
#include <thread>

#include "output_file.h"
#include "support/scratch_dir.h"
#include "topovox/io/output.h"
#include "topovox/io/path_io.h"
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

// The files in `dir` whose names look like a writer's temporary (".NAME.topovox-XXXXXX.tmp").
std::vector<std::string> temporaries_in(const ScratchDir& dir) {
  std::vector<std::string> found;
  for (const auto& entry : fs::directory_iterator(dir.path())) {
    const std::string name = entry.path().filename().string();
    if (name.find(".topovox-") != std::string::npos) found.push_back(name);
  }
  return found;
}

TEST(AtomicWrite, UnwritablePathsAreInvalidArgumentNamingThePath) {
  ScratchDir dir("io_export");
  write_text(dir.file("plain"), "a file, not a directory");
  for (const std::string& ext : io::voxel_output_extensions()) {
    const std::string as_directory = dir.file("target" + ext);
    fs::create_directory(as_directory);
    for (const std::string& path :
         {as_directory, dir.file("missing/out" + ext), dir.file("plain/out" + ext)}) {
      try {
        io::write_voxels(path, small_set());
        ADD_FAILURE() << path << ": no error";
      } catch (const Error& e) {
        EXPECT_EQ(e.code(), StatusCode::kInvalidArgument) << e.what();
        EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      }
      EXPECT_FALSE(io::check_output_path(path).ok()) << path;
    }
    EXPECT_TRUE(fs::is_empty(as_directory)) << ext;
  }
  EXPECT_TRUE(temporaries_in(dir).empty());
  EXPECT_TRUE(io::check_output_path(dir.file("new.ijk")).ok());
}

// A user's own OUT.tmp (the fixed temporary name of old) is neither overwritten nor deleted, and a
// link planted there is not followed.
TEST(AtomicWrite, AUsersTmpFileAndAPlantedLinkAreLeftAlone) {
  ScratchDir dir("io_export");
  write_text(dir.file("victim"), "precious");
  for (const std::string& ext : io::voxel_output_extensions()) {
    const std::string path = dir.file("out" + ext);
    write_text(path + ".tmp", "mine");
    fs::create_symlink(dir.file("victim"), path + ".tmp.png");
    io::write_voxels(path, small_set(), {64, 64});
    EXPECT_EQ(read_text(path + ".tmp"), "mine") << ext;
    EXPECT_TRUE(fs::is_symlink(path + ".tmp.png")) << ext;
    EXPECT_GT(fs::file_size(path), 5u) << ext;
  }
  EXPECT_EQ(read_text(dir.file("victim")), "precious");
  EXPECT_TRUE(temporaries_in(dir).empty());
}

TEST(AtomicWrite, SuccessReplacesTheFileAndLeavesNoTemporary) {
  ScratchDir dir("io_export");
  for (const std::string& ext : io::voxel_output_extensions()) {
    const std::string path = dir.file("out" + ext);
    write_text(path, "stale");
    io::write_voxels(path, small_set(), {64, 64});
    EXPECT_GT(fs::file_size(path), 5u) << ext;
    EXPECT_NE(read_text(path), "stale") << ext;
  }
  EXPECT_EQ(dir.entries(), io::voxel_output_extensions().size());
}

// fsync is what OutputOptions::sync asks for and nothing else: every writer (voxels in each format,
// rasters, write_file) syncs its file exactly once with it and never without it, and the bytes
// are the same either way.
TEST(AtomicWrite, EveryWriterSyncsExactlyWhenAskedAndWritesTheSameBytes) {
  ScratchDir dir("io_export");
  const io::OutputOptions synced{.sync = true};
  const auto syncs_of = [](const auto& write) {
    const uint64_t before = io::detail::OutputFile::syncs();
    write();
    return io::detail::OutputFile::syncs() - before;
  };
  for (const std::string& ext : io::voxel_output_extensions()) {
    const std::string plain = dir.file("plain" + ext), sync = dir.file("sync" + ext);
    EXPECT_EQ(syncs_of([&] { io::write_voxels(plain, small_set(), {64, 64}); }), 0u) << ext;
    EXPECT_EQ(syncs_of([&] { io::write_voxels(sync, small_set(), {64, 64}, synced); }), 1u) << ext;
    if (ext != ".vdb")  // a .vdb holds a random UUID
      EXPECT_EQ(read_text(plain), read_text(sync)) << ext;
    else
      EXPECT_EQ(fs::file_size(plain), fs::file_size(sync));
  }
  raster2d::RasterResult raster;
  raster.width = 4;
  raster.height = 3;
  raster.pixels = {{3, 0}, {1, 2}};
  io::RasterWriteOptions raster_sync;
  raster_sync.output = synced;
  EXPECT_EQ(syncs_of([&] { io::write_raster(dir.file("r.txt"), raster); }), 0u);
  EXPECT_EQ(syncs_of([&] { io::write_raster(dir.file("rs.txt"), raster, raster_sync); }), 1u);
  EXPECT_EQ(read_text(dir.file("r.txt")), read_text(dir.file("rs.txt")));
  EXPECT_EQ(syncs_of([&] { io::write_file(dir.file("f"), "text"); }), 0u);
  EXPECT_EQ(syncs_of([&] { io::write_file(dir.file("fs"), "text", synced); }), 1u);
  EXPECT_EQ(read_text(dir.file("fs")), "text");
}

// Limits the files this process writes to `bytes` (RLIMIT_FSIZE) while in scope, with SIGXFSZ
// ignored: a write past the limit then fails with EFBIG, as a write on a full disk fails with
// ENOSPC, and nothing needs root or a small file system. (ctest runs each test in its own
// process.)
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    getrlimit(RLIMIT_FSIZE, &saved_);
    rlimit limited = saved_;
    limited.rlim_cur = bytes;
    saved_handler_ = std::signal(SIGXFSZ, SIG_IGN);
    EXPECT_EQ(setrlimit(RLIMIT_FSIZE, &limited), 0);
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &saved_);
    std::signal(SIGXFSZ, saved_handler_);
  }

 private:
  rlimit saved_{};
  void (*saved_handler_)(int) = nullptr;
};

// About 50,000 voxels spread at random: every format's file is far over 4 KiB.
VoxelSet scattered_set() {
  Grid g;
  g.dims = {64, 64, 64};
  std::vector<std::array<int64_t, 3>> v;
  uint64_t h = 12345;
  for (int64_t k = 0; k < 64; ++k)
    for (int64_t j = 0; j < 64; ++j)
      for (int64_t i = 0; i < 64; ++i) {
        h = h * 6364136223846793005ull + 1442695040888963407ull;
        if ((h >> 60) < 3) v.push_back({i, j, k});
      }
  return voxel_set_from_indices(g, v);
}

TEST(AtomicWrite, AFullDiskFailsEveryFormatAndKeepsThePreviousFile) {
  ScratchDir dir("io_export");
  const VoxelSet set = scattered_set();
  for (const std::string& ext : io::voxel_output_extensions()) {
    const std::string path = dir.file("out" + ext);
    write_text(path, "previous");
    try {
      FileSizeLimit limit(4096);
      io::write_voxels(path, set, {256, 256});
      ADD_FAILURE() << ext << ": the write past the file size limit succeeded";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), StatusCode::kResourceExhausted) << e.what();
      EXPECT_NE(std::string(e.what()).find(path + ": cannot write: File too large"),
                std::string::npos)
          << e.what();
    }
    EXPECT_EQ(read_text(path), "previous") << ext;
  }
  EXPECT_TRUE(temporaries_in(dir).empty());
}

TEST(AtomicWrite, AFullDiskFailsEveryRasterFormatAndKeepsThePreviousFile) {
  ScratchDir dir("io_export");
  raster2d::RasterResult r;
  r.width = r.height = 256;
  uint64_t h = 99;
  for (int32_t y = 0; y < r.height; ++y)
    for (int32_t x = 0; x < r.width; ++x) {
      h = h * 6364136223846793005ull + 1442695040888963407ull;
      if (h >> 63) r.pixels.push_back({x, y});
    }
  for (const char* ext : {".txt", ".png", ".tif", ".tiff", ".exr"}) {
    const std::string path = dir.file(std::string("raster") + ext);
    write_text(path, "previous");
    try {
      FileSizeLimit limit(4096);
      io::write_raster(path, r);
      ADD_FAILURE() << ext << ": the write past the file size limit succeeded";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), StatusCode::kResourceExhausted) << e.what();
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
    EXPECT_EQ(read_text(path), "previous") << ext;
  }
  EXPECT_TRUE(temporaries_in(dir).empty());
}

// Devices cannot be replaced by a rename: they are written directly, and their errors still
// reported (/dev/full fails every write with ENOSPC).
TEST(AtomicWrite, DevicesAreWrittenDirectlyWithTheirErrorsReported) {
  EXPECT_NO_THROW(io::write_file("/dev/null", "nothing"));
  try {
    io::write_file("/dev/full", std::string(100, 'x'));
    ADD_FAILURE() << "a write to /dev/full succeeded";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kResourceExhausted) << e.what();
    EXPECT_NE(std::string(e.what()).find("/dev/full: cannot write: No space left on device"),
              std::string::npos)
        << e.what();
  }
}

// Writers racing on one output: each writes its own temporary and the last rename wins, so the file
// is always one whole result (a fixed temporary name gave a mix of two).
TEST(AtomicWrite, ConcurrentWritersOfOneFileLeaveOneWholeResult) {
  ScratchDir dir("io_export");
  Grid g;
  g.dims = {40, 40, 40};
  std::vector<VoxelSet> sets;
  std::vector<std::string> expected;
  for (int64_t n = 0; n < 4; ++n) {
    std::vector<std::array<int64_t, 3>> v;
    for (int64_t i = 0; i < 40; ++i)
      for (int64_t j = 0; j < 40; ++j) v.push_back({i, j, 10 * n});
    sets.push_back(voxel_set_from_indices(g, v));
    const std::string alone = dir.file("alone" + std::to_string(n) + ".ply");
    io::write_voxels(alone, sets.back());
    expected.push_back(read_text(alone));
  }
  const std::string path = dir.file("shared.ply");
  std::vector<std::thread> writers;
  for (size_t n = 0; n < sets.size(); ++n)
    writers.emplace_back([&, n] {
      for (int round = 0; round < 20; ++round) io::write_voxels(path, sets[n]);
    });
  for (std::thread& t : writers) t.join();
  const std::string result = read_text(path);
  EXPECT_NE(std::find(expected.begin(), expected.end(), result), expected.end())
      << "the file is not one writer's whole output";
  EXPECT_TRUE(temporaries_in(dir).empty());
}

// A brick coordinate held twice (two tiles claiming one brick) would list its voxels twice: every
// writer that orders the bricks refuses it, naming the file and the brick, and writes nothing.
TEST(Export, ABrickHeldTwiceIsRefusedNamingIt) {
  ScratchDir dir("io_export");
  Grid g;
  g.dims = {32, 32, 32};
  VoxelSet set(g);
  for (int copy = 0; copy < 2; ++copy) {
    TileBricks t;
    t.tile = {copy, 0, 0};
    Brick b;
    b.coord = {1, 2, 3};
    b.set(1, 1, copy);
    t.bricks.push_back(b);
    set.append(std::move(t));
  }
  for (const char* ext : {".ijk", ".vdb"}) {
    const std::string path = dir.file(std::string("twice") + ext);
    try {
      io::write_voxels(path, set);
      ADD_FAILURE() << ext << " accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), StatusCode::kInvalidArgument);
      EXPECT_NE(std::string(e.what()).find(path + ": the voxel set holds brick 1 2 3 twice"),
                std::string::npos)
          << e.what();
    }
    EXPECT_FALSE(fs::exists(path)) << ext;
  }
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
