// End-to-end tests of how the `topovox` command writes its files: a full disk (the file size limit
// standing in for it) fails with exit 3 and keeps the previous files, an unwritable path is exit 2
// before any work, a killed run leaves only a recognisable temporary, concurrent runs leave one
// whole file, and --stats-json is valid JSON whatever the paths hold.
#include <gtest/gtest.h>

#include <filesystem>
#include <regex>
#include <string>
#include <vector>

#include "support/run_cli.h"
#include "support/scratch_dir.h"
#include "support/test_meshes.h"

namespace {

namespace fs = std::filesystem;
using topovox::test::read_text;
using topovox::test::shell;
using topovox::test::write_text;

class OutputFiles : public ::testing::Test {
 protected:
  std::string path(const std::string& name) const { return dir_.file(name); }
  static std::string cli() { return TOPOVOX_CLI; }
  static std::string bunny() { return topovox::test::testdata_path("bunny00.off"); }
  // The names in the scratch directory that look like a writer's temporary.
  std::vector<std::string> temporaries() const {
    std::vector<std::string> found;
    for (const auto& e : fs::directory_iterator(dir_.path()))
      if (e.path().filename().string().find(".topovox-") != std::string::npos)
        found.push_back(e.path().filename().string());
    return found;
  }
  // A small SVG for rasterize.
  std::string drawing() const {
    return write_text(path("in.svg"),
                      "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 10 10\">"
                      "<circle cx=\"5\" cy=\"5\" r=\"4\" fill=\"black\"/></svg>");
  }
  topovox::test::ScratchDir dir_{"cli_out"};
};

// `ulimit -f 1` (1 KiB) with SIGXFSZ ignored: every write past 1 KiB fails with EFBIG, as a full
// disk fails with ENOSPC; the CLI must say so with exit 3 and leave the old file in place.
TEST_F(OutputFiles, AFullDiskFailsWithExitThreeAndKeepsThePreviousFile) {
  const std::string limited = "trap '' XFSZ; ulimit -f 1; ";
  for (const char* ext : {".vdb", ".png", ".ijk", ".ply", ".binvox", ".vox"}) {
    const std::string out = path(std::string("out") + ext);
    write_text(out, "previous");
    const auto r = shell(limited + cli() + " voxelize " + bunny() + " -r 96 --quiet -o " + out);
    EXPECT_EQ(r.code, 3) << ext << ": " << r.output;
    EXPECT_NE(r.output.find(out + ": cannot write: File too large"), std::string::npos) << r.output;
    EXPECT_TRUE(read_text(out) == "previous") << ext;
  }
  for (const char* ext : {".png", ".tif", ".exr", ".txt"}) {
    const std::string out = path(std::string("raster") + ext);
    write_text(out, "previous");
    const auto r = shell(limited + cli() + " rasterize " + drawing() +
                         " --size 1000 --target center --quiet -o " + out);
    EXPECT_EQ(r.code, 3) << ext << ": " << r.output;
    EXPECT_TRUE(read_text(out) == "previous") << ext;
  }
  // --stats-json: a file over the limit, and /dev/full (every write fails with ENOSPC).
  write_text(path("stats.json"), "previous");
  const std::string stats_run =
      cli() + " voxelize " + bunny() + " -r 16 --quiet -o " + path("small.ijk") + " --stats-json ";
  auto r = shell("trap '' XFSZ; ulimit -f 0; " + stats_run + path("stats.json"));
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_EQ(read_text(path("stats.json")), "previous");
  r = shell(stats_run + "/dev/full");
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("--stats-json /dev/full: cannot write: No space left on device"),
            std::string::npos)
      << r.output;
  EXPECT_TRUE(temporaries().empty());
}

TEST_F(OutputFiles, AnUnwritablePathExitsTwoNamingItBeforeAnyWork) {
  fs::create_directory(path("taken.ijk"));
  write_text(path("plain"), "a file");
  const std::string voxelize = cli() + " voxelize " + bunny() + " -r 16 ";
  for (const std::string& bad :
       {path("missing/out.ijk"), path("taken.ijk"), path("plain/out.ply")}) {
    const auto r = shell(voxelize + "-o " + bad);
    EXPECT_EQ(r.code, 2) << bad << ": " << r.output;
    EXPECT_NE(r.output.find("-o " + bad + ": "), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("voxels in"), std::string::npos) << "it voxelized first";
  }
  auto r = shell(voxelize + "-o " + path("ok.ijk") + " --stats-json " + path("missing/s.json"));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--stats-json " + path("missing/s.json")), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(path("ok.ijk")));
  r = shell(cli() + " rasterize " + drawing() + " --size 8 -o " + path("missing/r.png"));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find(path("missing/r.png")), std::string::npos) << r.output;
}

// A run killed while writing (here by SIGXFSZ, which ends the process at the 64 KiB limit as
// SIGKILL would) leaves the previous file and one temporary named after it, nothing else.
TEST_F(OutputFiles, AKilledRunLeavesThePreviousFileAndARecognisableTemporary) {
  write_text(path("out.ply"), "previous");
  const auto r = shell("ulimit -c 0; ulimit -f 64; exec " + cli() + " voxelize " + bunny() +
                       " -r 128 --quiet -o " + path("out.ply"));
  EXPECT_NE(r.code, 0) << r.output;
  EXPECT_EQ(read_text(path("out.ply")), "previous");
  const std::vector<std::string> left = temporaries();
  ASSERT_EQ(left.size(), 1u);
  EXPECT_TRUE(std::regex_match(left[0], std::regex(R"(\.out\.ply\.topovox-[0-9A-Za-z]{6}\.tmp)")))
      << left[0];
  EXPECT_EQ(dir_.entries(), 2u);
}

// Two runs writing the same output at once: both succeed and the file is one of them, whole.
TEST_F(OutputFiles, ConcurrentRunsOfOneOutputLeaveOneWholeFile) {
  const std::string run = cli() + " voxelize " + bunny() + " --quiet ";
  ASSERT_EQ(shell(run + "-r 200 -o " + path("a.ply")).code, 0);
  ASSERT_EQ(shell(run + "-r 210 -o " + path("b.ply")).code, 0);
  for (int round = 0; round < 3; ++round) {
    const auto r = shell("(" + run + "-r 200 -o " + path("shared.ply") + " && echo A-ok) & (" +
                         run + "-r 210 -o " + path("shared.ply") + " && echo B-ok) & wait");
    EXPECT_NE(r.output.find("A-ok"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("B-ok"), std::string::npos) << r.output;
    const std::string shared = read_text(path("shared.ply"));
    EXPECT_TRUE(shared == read_text(path("a.ply")) || shared == read_text(path("b.ply")))
        << "round " << round << ": the file is neither run's whole output";
  }
  EXPECT_TRUE(temporaries().empty());
}

// Paths with a quote, a backslash and a tab stay valid JSON (nlohmann escapes them).
TEST_F(OutputFiles, StatsJsonEscapesQuotesBackslashesAndControlCharacters) {
  const std::string odd = path("a\"b\\c\td.off");
  fs::copy_file(topovox::test::testdata_path("fandisk.off"), odd);
  const std::string quoted = "'" + odd + "'";
  auto r = shell(cli() + " voxelize " + quoted + " -r 16 --quiet -o " + path("x.ijk") +
                 " --stats-json " + path("s.json"));
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string read_input =
      "python3 -c 'import json,sys; sys.stdout.write(json.load(open(sys.argv[1]))[\"input\"])' ";
  r = shell(read_input + path("s.json"));
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(r.output, odd);
  const std::string svg = path("q\"uote.svg");
  fs::copy_file(drawing(), svg);
  r = shell(cli() + " rasterize '" + svg + "' --size 8 --quiet -o " + path("r.txt") +
            " --stats-json " + path("r.json"));
  ASSERT_EQ(r.code, 0) << r.output;
  r = shell(read_input + path("r.json"));
  EXPECT_EQ(r.output, svg);
}

}  // namespace
