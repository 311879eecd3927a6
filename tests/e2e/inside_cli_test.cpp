// The CLI's inside rules beyond the engine's: --inside auto says what it chose (stderr and
// --stats-json), and a scene file's "options" (target, fill, inside) under the command line's.
#include <gtest/gtest.h>

#include <string>

#include "support/off_text.h"
#include "support/run_cli.h"
#include "support/scratch_dir.h"
#include "support/test_meshes.h"

namespace {

using topovox::test::read_text;
using topovox::test::topovox;
using topovox::test::write_text;

using topovox::test::off_text;

class InsideCli : public ::testing::Test {
 protected:
  void SetUp() override {
    const topovox::Mesh closed = topovox::test::make_sphere(1, {0, 0, 0}, 32, 16);
    topovox::Mesh holed = closed;
    holed.triangles.erase(holed.triangles.begin(), holed.triangles.begin() + 3 * 32);  // a cap
    closed_ = write_text(path("closed.off"), off_text(closed));
    holed_ = write_text(path("holed.off"), off_text(holed));
  }
  std::string path(const std::string& name) const { return dir_.file(name); }
  // Runs voxelize on `input` and returns the output file's text; `output` gets what it printed.
  std::string run(const std::string& input, const std::string& flags, const std::string& out,
                  std::string* output = nullptr, int want_code = 0) {
    const topovox::test::CmdRun r =
        topovox("voxelize " + input + " --resolution 32 " + flags + " -o " + path(out));
    EXPECT_EQ(r.code, want_code) << flags << ": " << r.output;
    if (output) *output = r.output;
    return r.code == 0 ? read_text(path(out)) : "";
  }
  std::string scene(const std::string& name, const std::string& mesh, const std::string& options) {
    return write_text(path(name), "{\"options\": " + options +
                                      ", \"geometry\": [{\"type\": \"mesh\", \"path\": \"" + mesh +
                                      "\"}]}");
  }
  topovox::test::ScratchDir dir_{"inside-cli"};
  std::string closed_, holed_;
};

TEST_F(InsideCli, AutoIsGeneralizedOnAnOpenMeshAndSaysSo) {
  std::string said;
  const std::string chosen = run(
      holed_, "--target center --inside auto --stats-json " + path("auto.json"), "auto.ijk", &said);
  EXPECT_EQ(chosen, run(holed_, "--target center --inside generalized", "g.ijk"));
  EXPECT_NE(chosen, run(holed_, "--target center", "w.ijk"));
  // The cap's 32 triangles leave a ring of 32 edges.
  EXPECT_NE(said.find("topovox: inside: auto -> generalized (mesh open: 32 boundary edges)\n"),
            std::string::npos)
      << said;
  const std::string stats = read_text(path("auto.json"));
  EXPECT_NE(stats.find("\"inside\": \"generalized\", \"boundary_edges\": 32"), std::string::npos)
      << stats;
  // --quiet keeps quiet.
  run(holed_, "--target center --inside auto --quiet", "q.ijk", &said);
  EXPECT_EQ(said, "");
}

TEST_F(InsideCli, AutoIsWindingOnAClosedMeshWithTheSameFile) {
  std::string said;
  EXPECT_EQ(run(closed_, "--fill --inside auto --stats-json " + path("auto.json"), "a.ijk", &said),
            run(closed_, "--fill", "w.ijk"));
  EXPECT_NE(said.find("topovox: inside: auto -> winding (meshes closed)\n"), std::string::npos)
      << said;
  EXPECT_NE(read_text(path("auto.json")).find("\"inside\": \"winding\", \"boundary_edges\": 0"),
            std::string::npos);
  // Runs without a solid pass keep their keys and say nothing about inside rules.
  run(closed_, "--stats-json " + path("surface.json"), "s.ijk", &said);
  EXPECT_EQ(read_text(path("surface.json")).find("\"inside\":"), std::string::npos);
  EXPECT_EQ(said.find("topovox: inside"), std::string::npos) << said;
}

TEST_F(InsideCli, SceneOptionsApplyUnderTheCommandLinesFlags) {
  const std::string generalized = run(holed_, "--target center --inside generalized", "g.ijk");
  const std::string winding = run(holed_, "--target center", "w.ijk");
  const std::string filled = run(holed_, "--fill --inside generalized", "f.ijk");
  ASSERT_NE(generalized, winding);
  const std::string s =
      scene("s.json", "holed.off", R"({"target": "center", "inside": "generalized"})");
  EXPECT_EQ(run(s, "", "s.ijk"), generalized);
  // A flag overrides the file's option: the inside rule, the target (with fill from the flag).
  EXPECT_EQ(run(s, "--inside winding", "s2.ijk"), winding);
  EXPECT_EQ(run(s, "--solid-vote", "s3.ijk"), run(holed_, "--target center --solid-vote", "v.ijk"));
  EXPECT_EQ(run(s, "--target crosshair --fill", "s4.ijk"), filled);
  const std::string f = scene("f.json", "holed.off", R"({"fill": true, "inside": "auto"})");
  std::string said;
  EXPECT_EQ(run(f, "", "f2.ijk", &said), filled);
  EXPECT_NE(said.find("inside: auto -> generalized"), std::string::npos) << said;
  // A scene's inside rule with a surface target from the command line.
  EXPECT_EQ(run(scene("i.json", "holed.off", R"({"inside": "generalized"})"), "--fill", "f3.ijk"),
            filled);
}

TEST_F(InsideCli, BadSceneOptionsAreRefusedNamingTheField) {
  const struct {
    const char* options;
    const char* field;
  } cases[] = {
      {R"({"inside": "x"})", "options.inside: unknown value \"x\""},
      {R"({"inside": 2})", "options.inside: must be a string"},
      {R"({"fill": "yes"})", "options.fill: must be true or false"},
      {R"({"target": "middle"})", "options.target: unknown value \"middle\""},
      {R"({"resolution": 3})", "options.resolution: unknown field"},
      {R"([1])", "options: must be an object"},
      // Valid alone, not together: inside needs a solid (neither the file nor a flag gives one).
      {R"({"inside": "generalized"})", "options.inside = generalized"},
  };
  for (const auto& c : cases) {
    std::string said;
    run(scene("bad.json", "holed.off", c.options), "", "bad.ijk", &said, 2);
    EXPECT_NE(said.find(c.field), std::string::npos) << c.options << ": " << said;
    EXPECT_NE(said.find("bad.json"), std::string::npos) << said;
  }
}

}  // namespace
