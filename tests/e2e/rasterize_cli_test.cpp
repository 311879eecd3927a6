// End-to-end tests of `topovox rasterize`: SVG and JSON in, images and pixel lists out, warnings
// for unsupported SVG, exit codes and messages for bad input and absurd sizes.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

#include "support/run_cli.h"
#include "support/scratch_dir.h"

namespace {

using topovox::test::read_text;
using topovox::test::write_text;

using CliRun = topovox::test::CmdRun;
using topovox::test::topovox;

class RasterizeCli : public ::testing::Test {
 protected:
  std::string path(const std::string& name) const { return dir_.file(name); }
  std::string write(const std::string& name, const std::string& text) const {
    return write_text(path(name), text);
  }
  topovox::test::ScratchDir dir_{"rasterize_cli"};
};

constexpr const char* kSvg = R"svg(<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 32 32">
  <g transform="rotate(15 16 16)">
    <circle cx="16" cy="16" r="10" fill="none" stroke="red" stroke-width="0.1"/>
    <path d="M4 4 C 10 30, 20 -5, 28 28" fill="none" stroke="blue" stroke-width="0.1"/>
  </g>
  <text x="1" y="1">label</text>
</svg>
)svg";

TEST_F(RasterizeCli, WritesImagesAndThePixelListAndWarnsAboutUnsupportedSvg) {
  const std::string in = write("a.svg", kSvg);
  const CliRun r = topovox("rasterize " + in + " -o " + path("a.png") + " -o " + path("a.exr") +
                           " -o " + path("a.txt") + " --size 128 --target crosshair-2d --color");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("warning"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("<text>"), std::string::npos) << r.output;
  EXPECT_TRUE(std::filesystem::exists(path("a.png")));
  EXPECT_TRUE(std::filesystem::exists(path("a.exr")));
  const std::string txt = read_text(path("a.txt"));
  EXPECT_EQ(txt.rfind("# topovox raster 128 128", 0), 0u) << txt.substr(0, 80);
  EXPECT_GT(std::count(txt.begin(), txt.end(), '\n'), 100);
}

TEST_F(RasterizeCli, EveryTargetRunsAndThreadsDoNotChangeTheResult) {
  const std::string in = write("a.svg", kSvg);
  for (const char* t : {"cross-diagonal", "crosshair-2d", "diamond", "square", "single-diagonal-2d",
                        "foam-2d", "tunnel-free-8", "center"}) {
    const std::string t1 = path(std::string(t) + "1.txt"), t2 = path(std::string(t) + "2.txt");
    ASSERT_EQ(topovox("rasterize " + in + " -o " + t1 + " --size 96x64 --quiet --threads 1 " +
                      "--target " + t)
                  .code,
              0)
        << t;
    ASSERT_EQ(topovox("rasterize " + in + " -o " + t2 + " --size 96x64 --quiet --threads 2 " +
                      "--target " + t)
                  .code,
              0)
        << t;
    EXPECT_EQ(read_text(t1), read_text(t2)) << t;
    EXPECT_EQ(read_text(t1).rfind("# topovox raster 96 64", 0), 0u);
  }
}

TEST_F(RasterizeCli, JsonInput) {
  const std::string in = write("p.json", R"({"paths": [
    {"commands": [["M", 2, 2], ["C", 30, 2, 2, 30, 30, 30]], "stroke_width": 0.5},
    {"d": "M 5 25 L 25 5", "stroke_width": 3, "cap": "round"}]})");
  const CliRun r = topovox("rasterize " + in + " -o " + path("p.tif") + " --size 32 --stats-json " +
                           path("s.json"));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(read_text(path("s.json")).find("\"target\": \"crosshair-2d\""), std::string::npos);
}

TEST_F(RasterizeCli, BadInputIsNamedAndAbsurdSizesAreRefusedBeforeAllocating) {
  const std::string bad = write("b.svg",
                                "<svg xmlns=\"http://www.w3.org/2000/svg\">\n"
                                "<path id=\"curve\" d=\"M 0 0 Q 1\"/></svg>");
  CliRun r = topovox("rasterize " + bad + " -o " + path("b.png") + " --size 16");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("<path id=\"curve\"> (line 2) attribute d"), std::string::npos)
      << r.output;
  const std::string badj = write("b.json", R"({"paths": [{"commands": [["M", 0]]}]})");
  r = topovox("rasterize " + badj + " -o " + path("b.png") + " --size 16");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("paths[0].commands[0]: M takes 2 numbers, got 1"), std::string::npos)
      << r.output;
  const std::string good = write("g.svg", kSvg);
  r = topovox("rasterize " + good + " -o " + path("g.png") + " --size 65536");
  EXPECT_EQ(r.code, 3) << r.output;  // 2^32 pixels: over --max-pixels, refused up front
  EXPECT_NE(r.output.find("--max-pixels"), std::string::npos) << r.output;
  r = topovox("rasterize " + good + " -o " + path("g.png") + " --size 0");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--size"), std::string::npos);
  r = topovox("rasterize " + good + " -o " + path("g.bmpx") + " --size 8");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("unknown output format"), std::string::npos);
  r = topovox("rasterize " + good + " -o " + path("g.png") + " --size 8 --target crosshair3");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("unknown 2D target 'crosshair3'"), std::string::npos);
  r = topovox("rasterize " + path("missing.svg") + " -o " + path("g.png") + " --size 8");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("cannot open"), std::string::npos);
  r = topovox("rasterize --help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.output.find("--target NAME"), std::string::npos);
}

TEST_F(RasterizeCli, TheMemoryBudgetRefusesAJobOverItsEstimateBeforeAllocating) {
  // The issue's request: a 16384^2 fill with the path index (--color), about 3 GiB of pixel list
  // within the default --max-pixels; over --memory-budget 1024 it is refused (exit 3) up front.
  const std::string fill = write("f.svg",
                                 "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 16 16\">"
                                 "<path d=\"M 0 0 H 16 V 16 H 0 Z\" fill=\"red\"/></svg>");
  CliRun r = topovox("rasterize " + fill + " -o " + path("f.png") +
                     " --size 16384 --color --memory-budget 1024");
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("memory_budget"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(path("f.png")));
  // The same fill at 256^2 fits a 16 MiB budget.
  r = topovox("rasterize " + fill + " -o " + path("f.txt") + " --size 256 --color --quiet " +
              "--memory-budget 16");
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string txt = read_text(path("f.txt"));
  EXPECT_EQ(std::count(txt.begin(), txt.end(), '\n'), 256 * 256 + 1);
  for (const char* bad : {"0", "-5", "lots", "1099511627777"}) {
    r = topovox("rasterize " + fill + " -o " + path("g.png") + " --size 8 --memory-budget " + bad);
    EXPECT_EQ(r.code, 2) << bad << ": " << r.output;
    EXPECT_NE(r.output.find("--memory-budget"), std::string::npos) << r.output;
  }
}

}  // namespace
