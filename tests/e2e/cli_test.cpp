// End-to-end tests of the `topovox` command: real files in, real files out, exit codes and
// messages for bad input.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "support/off_text.h"
#include "support/run_cli.h"
#include "support/scratch_dir.h"
#include "support/test_meshes.h"
#include "vdb_bytes.h"

namespace {

namespace fs = std::filesystem;
using topovox::test::read_text;
using topovox::test::without_uuid;
using topovox::test::write_text;

using CliRun = topovox::test::CmdRun;
using topovox::test::topovox;

class Cli : public ::testing::Test {
 protected:
  std::string path(const std::string& name) const { return dir_.file(name); }
  std::string write(const std::string& name, const std::string& text) const {
    return write_text(path(name), text);
  }
  static std::string bunny() { return topovox::test::testdata_path("bunny00.off"); }
  topovox::test::ScratchDir dir_{"cli"};
};

TEST_F(Cli, VoxelizesARealMeshIntoEveryFormat) {
  const std::string outs = " -o " + path("b.vdb") + " -o " + path("b.binvox") + " -o " +
                           path("b.vox") + " -o " + path("b.ply") + " -o " + path("b.ijk") +
                           " -o " + path("b.png");
  const CliRun r = topovox("voxelize " + bunny() + " --resolution 64" + outs);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("voxels in"), std::string::npos) << r.output;
  for (const char* f : {"b.vdb", "b.binvox", "b.vox", "b.ply", "b.ijk", "b.png"}) {
    ASSERT_TRUE(fs::exists(path(f))) << f;
    EXPECT_GT(fs::file_size(path(f)), 100u) << f;
    EXPECT_FALSE(fs::exists(path(std::string(f) + ".tmp"))) << f;
  }
  EXPECT_EQ(read_text(path("b.binvox")).rfind("#binvox 1", 0), 0u);
  EXPECT_EQ(read_text(path("b.vox")).rfind("VOX ", 0), 0u);
}

TEST_F(Cli, VerifyAcceptsEveryTargetsResultAndRejectsAHoledOne) {
  for (const char* target : {"crosshair", "diagonals", "edges", "single-diagonal"}) {
    const CliRun v = topovox("voxelize " + bunny() + " --resolution 48 --target " + target +
                             " -o " + path("r.ijk"));
    ASSERT_EQ(v.code, 0) << v.output;
    const CliRun ok = topovox("verify " + bunny() + " " + path("r.ijk") + " --target " + target);
    EXPECT_EQ(ok.code, 0) << target << ": " << ok.output;
    EXPECT_NE(ok.output.find("separating (target"), std::string::npos) << ok.output;
  }
  // Drop every third voxel: the bunny's shell leaks.
  std::ifstream in(path("r.ijk"));
  std::ofstream out(path("holed.ijk"));
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    if (line[0] == '#' || n++ % 3 != 0) out << line << "\n";
  }
  out.close();
  const CliRun bad = topovox("verify " + bunny() + " " + path("holed.ijk") + " --target crosshair");
  EXPECT_EQ(bad.code, 1) << bad.output;
  EXPECT_NE(bad.output.find("NO"), std::string::npos) << bad.output;
}

// A JSON scene: a mesh instanced twice beside an analytic torus voxelizes, and a bad field is
// named with its geometry (exit 2).
TEST_F(Cli, VoxelizesAJsonSceneAndNamesItsErrors) {
  topovox::test::write_text(path("scene.json"), std::string(R"({"geometry": [
      {"type": "instances", "path": ")") + bunny() + R"(",
       "transforms": [{"translate": [0, 0, 0]}, {"translate": [0.3, 0, 0], "scale": 0.5}]},
      {"type": "torus", "major_radius": 0.08, "minor_radius": 0.02, "center": [0.3, 0.1, 0]}]})");
  const CliRun r = topovox("voxelize " + path("scene.json") + " --resolution 96 -o " +
                           path("s.ijk") + " --target diagonals");
  ASSERT_EQ(r.code, 0) << r.output;
  size_t lines = 0;
  std::ifstream in(path("s.ijk"));
  for (std::string line; std::getline(in, line);) lines += line[0] != '#';
  EXPECT_GT(lines, 5000u);
  topovox::test::write_text(path("bad.json"),
                            R"({"geometry": [{"type": "torus", "name": "ring", "major_radius": 1,
                                 "minor_radius": 0}]})");
  const CliRun bad = topovox("voxelize " + path("bad.json") + " -o " + path("b.ijk"));
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.output.find("geometry[0] ('ring').minor_radius"), std::string::npos) << bad.output;
}

// --sync (fsync before each rename; io's AtomicWrite tests count the syncs) writes the same files.
TEST_F(Cli, SyncWritesTheSameFiles) {
  for (const char* sync : {"", " --sync"}) {
    const std::string tag = *sync ? "s" : "p";
    const CliRun r = topovox("voxelize " + bunny() + " -r 64" + sync + " -o " + path(tag + ".ijk") +
                             " -o " + path(tag + ".vdb") + " --stats-json " + path(tag + ".json"));
    ASSERT_EQ(r.code, 0) << r.output;
  }
  EXPECT_EQ(read_text(path("s.ijk")), read_text(path("p.ijk")));
  EXPECT_EQ(without_uuid(read_text(path("s.vdb"))), without_uuid(read_text(path("p.vdb"))));
  EXPECT_NE(read_text(path("s.json")).find("\"voxels\""), std::string::npos);
}

TEST_F(Cli, OutputIsTheSameWithOneAndTwoThreads) {
  for (const char* engine : {"embree", "projection"}) {
    ASSERT_EQ(topovox("voxelize " + bunny() + " -r 100 --threads 1 --engine " + engine + " -o " +
                      path("one.ijk"))
                  .code,
              0);
    ASSERT_EQ(topovox("voxelize " + bunny() + " -r 100 --threads 2 --engine " + engine + " -o " +
                      path("two.ijk"))
                  .code,
              0);
    EXPECT_EQ(read_text(path("one.ijk")), read_text(path("two.ijk"))) << engine;
  }
}

// Every voxel format lists the voxels in an order of their own (.ijk and .ply: sorted by k, then
// j, then i), never the tiles': the bytes do not depend on --tile or --threads.
TEST_F(Cli, EveryVoxelFormatIsTheSameWhateverTheTileSizeAndThreadCount) {
  const std::vector<std::string> exts = {".ijk", ".ply", ".binvox", ".vox", ".vdb"};
  std::vector<std::string> first;
  for (const char* tile : {"8", "32", "128"})
    for (const char* threads : {"1", "2"}) {
      std::string outs;
      for (const std::string& ext : exts) outs += " -o " + path("out" + ext);
      const CliRun r = topovox("voxelize " + bunny() + " -r 90 --quiet --tile " + tile +
                               " --threads " + threads + outs);
      ASSERT_EQ(r.code, 0) << r.output;
      std::vector<std::string> files;
      for (const std::string& ext : exts)
        files.push_back(ext == ".vdb" ? without_uuid(read_text(path("out" + ext)))
                                      : read_text(path("out" + ext)));
      if (first.empty()) first = files;
      for (size_t f = 0; f < exts.size(); ++f)
        EXPECT_TRUE(files[f] == first[f])
            << exts[f] << " differs with --tile " << tile << " --threads " << threads;
    }
  ASSERT_GT(first[0].size(), 1000u);
}

// A binary PLY whose header claims 900 million vertices and faces in a few bytes is refused from
// its header, under the 2 GB address-space limit of topovox(): nothing the size of the claim is
// allocated first.
TEST_F(Cli, APlyHeaderThatLiesAboutCountsIsRefusedBeforeAllocating) {
  std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 900000000\nproperty float x\n"
      "property float y\nproperty float z\nelement face 900000000\n"
      "property list uchar int vertex_indices\nend_header\n";
  ply += std::string(3 * 12 + 13, '\0');
  const CliRun r = topovox("voxelize " + write("lie.ply", ply) + " -r 32 -o " + path("x.ijk"));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("lie.ply: the header's 900000000 'vertex' elements"), std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("bad_alloc"), std::string::npos) << r.output;
}

TEST_F(Cli, RejectsANaNVertexNamingIt) {
  const std::string f = write("nan.off", "OFF\n3 1 0\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n");
  const CliRun r = topovox("voxelize " + f + " -o " + path("x.ijk"));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("finite"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(path("x.ijk")));
}

TEST_F(Cli, RejectsAnOutOfRangeIndex) {
  const std::string f = write("idx.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
  const CliRun r = topovox("voxelize " + f + " -o " + path("x.ijk"));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("index 7"), std::string::npos) << r.output;
}

TEST_F(Cli, RejectsEmptyAndMissingFiles) {
  const std::string empty = write("empty.off", "");
  CliRun r = topovox("voxelize " + empty + " -o " + path("x.ijk"));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("empty.off"), std::string::npos) << r.output;
  r = topovox("voxelize " + path("missing.obj") + " -o " + path("x.ijk"));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("missing.obj"), std::string::npos) << r.output;
}

TEST_F(Cli, RejectsAbsurdGridsBeforeAllocating) {
  CliRun r = topovox("voxelize " + bunny() + " --resolution 100000000 -o " + path("x.ijk"));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("resolution"), std::string::npos) << r.output;
  r = topovox("voxelize " + bunny() + " --voxel-size 1e-12 -o " + path("x.ijk"));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("voxels, over the limit"), std::string::npos) << r.output;
  r = topovox("voxelize " + bunny() + " --voxel-size -1 -o " + path("x.ijk"));
  EXPECT_EQ(r.code, 2) << r.output;
  r = topovox("voxelize " + bunny() + " --voxel-size nan -o " + path("x.ijk"));
  EXPECT_EQ(r.code, 2) << r.output;
  // A huge sparse grid is fine: the result never allocates anything dense in the grid size.
  r = topovox("voxelize " + bunny() + " --voxel-size 0.005 --origin -1000 -1000 -1000 " +
              "--dims 1048576 1048576 1048576 -o " + path("far.ijk"));
  EXPECT_EQ(r.code, 0) << r.output;
}

TEST_F(Cli, UnknownOptionsAndTargetsAreNamed) {
  CliRun r = topovox("voxelize " + bunny() + " --bogus 3 -o " + path("x.ijk"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--bogus"), std::string::npos) << r.output;
  r = topovox("voxelize " + bunny() + " --target spiral -o " + path("x.ijk"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("spiral"), std::string::npos) << r.output;
  r = topovox("voxelize " + bunny() + " -o " + path("x.unknown"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("x.unknown"), std::string::npos) << r.output;
  r = topovox("voxelize " + bunny() + " --engine projection --target cover -o " + path("x.ijk"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("projection"), std::string::npos) << r.output;
}

TEST_F(Cli, TargetsListsTheCatalogueWithGuarantees) {
  const CliRun r = topovox("targets");
  ASSERT_EQ(r.code, 0);
  for (const char* s :
       {"crosshair", "diagonals", "edges", "single-diagonal", "26-separating", "6-separating"})
    EXPECT_NE(r.output.find(s), std::string::npos) << s;
}

}  // namespace

namespace {

using topovox::test::topovox;

using topovox::test::off_text;

TEST_F(Cli, InsideRulesGeneralizedEqualsWindingWhenClosedAndVoteIsTheSolidVoteAlias) {
  const topovox::Mesh closed = topovox::test::make_sphere(1, {0, 0, 0}, 32, 16);
  topovox::Mesh holed = closed;
  holed.triangles.erase(holed.triangles.begin(), holed.triangles.begin() + 3 * 32);  // a cap
  const std::string closed_off = write("closed.off", off_text(closed));
  const std::string holed_off = write("holed.off", off_text(holed));
  auto run = [&](const std::string& input, const std::string& flags, const std::string& out) {
    const CliRun r = topovox("voxelize " + input + " --resolution 32 --target center " + flags +
                             " -o " + path(out));
    EXPECT_EQ(r.code, 0) << flags << ": " << r.output;
    return read_text(path(out));
  };
  EXPECT_EQ(run(closed_off, "--inside generalized", "g.ijk"), run(closed_off, "", "w.ijk"));
  EXPECT_EQ(run(holed_off, "--inside vote", "v.ijk"), run(holed_off, "--solid-vote", "s.ijk"));
  EXPECT_NE(run(holed_off, "--inside generalized", "hg.ijk"), run(holed_off, "", "hw.ijk"));
  EXPECT_EQ(run(holed_off, "--inside generalized --threads 1", "hg1.ijk"),
            read_text(path("hg.ijk")));
}

TEST_F(Cli, BadInsideRulesAreRefusedNamingTheFlag) {
  for (const std::string flags : {"--target center --inside nonzero", "--inside generalized",
                                  "--target center --inside generalized --solid-vote"}) {
    const CliRun r =
        topovox("voxelize " + bunny() + " --resolution 16 " + flags + " -o " + path("x.ijk"));
    EXPECT_EQ(r.code, 2) << flags << ": " << r.output;
    EXPECT_TRUE(r.output.find("--inside") != std::string::npos ||
                r.output.find("--solid-vote") != std::string::npos)
        << flags << ": " << r.output;
  }
}

}  // namespace
