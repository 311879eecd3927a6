// `topovox inspect`: exit status 0 for any report and 2 for bad input, JSON that parses and says
// what the text says, the same output for one and two threads, and the last line's advice.
#include <gtest/gtest.h>

#include <string>
#include <tuple>

#include "support/run_cli.h"
#include "support/scratch_dir.h"
#include "support/test_meshes.h"

namespace {

using topovox::test::CmdRun;
using topovox::test::shell;
using topovox::test::topovox;
using topovox::test::write_text;

// A unit cube as OBJ; without its z = 0 side when `open`, with crossing triangles added when
// `crossing` (two of them through the cube's x = 1 side).
std::string cube_obj(bool open, bool crossing) {
  std::string s = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 0 0 1\nv 1 0 1\nv 0 1 1\nv 1 1 1\n";
  if (!open) s += "f 1 3 4\nf 1 4 2\n";
  s += "f 5 6 8\nf 5 8 7\nf 1 2 6\nf 1 6 5\nf 3 7 8\nf 3 8 4\nf 1 5 7\nf 1 7 3\nf 2 4 8\nf 2 8 6\n";
  if (crossing) s += "v 0.5 0.7 0.2\nv 1.5 0.7 0.2\nv 1.5 0.8 0.3\nf 9 10 11\n";
  return s;
}

class InspectCli : public ::testing::Test {
 protected:
  std::string write(const std::string& name, const std::string& text) const {
    return write_text(dir_.file(name), text);
  }
  // Runs inspect --json on `path` and prints what `python` computes from the document `d`.
  static CmdRun json_query(const std::string& args, const std::string& python) {
    return shell(std::string(TOPOVOX_CLI) + " inspect " + args +
                 " --json 2>/dev/null | python3 -c \"import json, sys; d = json.load(sys.stdin); "
                 "print(" +
                 python + ")\"");
  }
  topovox::test::ScratchDir dir_{"inspect"};
};

TEST_F(InspectCli, AClosedMeshIsReportedExactWithExitZero) {
  const CmdRun r = topovox("inspect " + topovox::test::testdata_path("bunny00.off"));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("75408 triangles"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("boundary edges (one face): 0"), std::string::npos) << r.output;
  const std::string last = r.output.substr(r.output.rfind('\n', r.output.size() - 2) + 1);
  EXPECT_NE(last.find("the z-winding solid (center, --fill) is exact"), std::string::npos) << last;
}

TEST_F(InspectCli, AnOpenMeshIsAReportNotAnErrorAndItsLastLineSaysWhatToDo) {
  const std::string obj = write("open.obj", cube_obj(true, false));
  const CmdRun r = topovox("inspect " + obj + " --examples 2");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("boundary edges (one face): 4\n    edge 0-1 at (0.5, 0, 0)\n    edge "
                          "0-2 at (0, 0.5, 0)\n  non-manifold"),
            std::string::npos)
      << r.output;
  const std::string last = r.output.substr(r.output.rfind('\n', r.output.size() - 2) + 1);
  EXPECT_EQ(last,
            "open mesh (4 boundary edges): solids from z-winding may streak; use --inside "
            "generalized\n");
}

TEST_F(InspectCli, TheJsonParsesAndHoldsTheCountsAndExamples) {
  const std::string obj = write("cross.obj", cube_obj(false, true));
  CmdRun r = json_query(obj,
                        "d['meshes'][0]['self_intersections']['count'], "
                        "d['meshes'][0]['self_intersections']['examples'][0]['faces'], "
                        "d['meshes'][0]['boundary_edges']['count'], "
                        "d['meshes'][0]['closed'], d['advice']");
  ASSERT_EQ(r.code, 0) << r.output;
  // The crossing triangle (face 12) pierces the x = 1 side's triangle (2, 4, 8) (face 10), and
  // its own three edges are boundary edges.
  EXPECT_EQ(r.output.substr(0, r.output.find(" open")), "1 [10, 12] 3 False") << r.output;
  EXPECT_NE(r.output.find("use --inside generalized"), std::string::npos);
  r = json_query(topovox::test::testdata_path("fandisk.off"),
                 "d['meshes'][0]['winding_exact'], d['meshes'][0]['shells'], "
                 "d['meshes'][0]['self_intersections']['capped']");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(r.output, "True 1 False\n");
}

TEST_F(InspectCli, TheOutputIsTheSameForOneAndTwoThreads) {
  const std::string obj = write("cross.obj", cube_obj(true, true));
  for (const std::string& mesh : {obj, topovox::test::testdata_path("femur.off")}) {
    for (const char* json : {"", " --json"}) {
      const CmdRun one = topovox("inspect " + mesh + " --threads 1" + json);
      const CmdRun two = topovox("inspect " + mesh + " --threads 2" + json);
      ASSERT_EQ(one.code, 0) << one.output;
      EXPECT_EQ(one.output, two.output);
    }
  }
}

// A mesh file with a NaN or infinite coordinate is a report, not an error: the faces that use the
// vertex are counted as non-finite, the rest is reported as usual, and the advice says voxelize
// refuses it; whatever the file's format. voxelize itself still refuses it (exit 2).
TEST_F(InspectCli, NonFiniteCoordinatesAreCountedNotRefusedInEveryMeshFormat) {
  // A tetrahedron whose vertex 3 is not finite: faces 1, 2 and 3 use it.
  const std::string off =
      "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\nnan 0 1\n"
      "3 0 2 1\n3 0 1 3\n3 1 2 3\n3 2 0 3\n";
  const std::string obj =
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv inf 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 4\n";
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
      "property float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n0 nan 1\n3 0 2 1\n3 0 1 3\n3 1 2 3\n3 2 0 3\n";
  const std::string stl =
      "solid t\nfacet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 0 1 0\nvertex 1 0 0\n"
      "endloop\nendfacet\nfacet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
      "vertex 0 0 nan\nendloop\nendfacet\nendsolid t\n";
  for (const auto& [name, text, faces] :
       {std::tuple<std::string, std::string, int>{"nan.off", off, 3},
        {"inf.obj", obj, 3},
        {"nan.ply", ply, 3},
        {"nan.stl", stl, 1}}) {
    const std::string path = write(name, text);
    const CmdRun r = json_query(path, "d['meshes'][0]['non_finite_faces']['count'], d['advice']");
    ASSERT_EQ(r.code, 0) << name << ": " << r.output;
    EXPECT_EQ(r.output.substr(0, r.output.find(' ')), std::to_string(faces)) << name << r.output;
    EXPECT_NE(r.output.find("non-finite coordinates"), std::string::npos) << name << r.output;
    const CmdRun v = topovox("voxelize " + path + " -r 8 -o " + dir_.file("out.ijk"));
    EXPECT_EQ(v.code, 2) << name << ": " << v.output;
    EXPECT_NE(v.output.find("finite"), std::string::npos) << name << ": " << v.output;
  }
}

TEST_F(InspectCli, BadInputExitsTwoAndLimitsExitThree) {
  EXPECT_EQ(topovox("inspect").code, 2);
  EXPECT_EQ(topovox("inspect " + dir_.file("missing.obj")).code, 2);
  const std::string obj = write("open.obj", cube_obj(true, false));
  CmdRun r = topovox("inspect " + obj + " --examples -1");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--examples"), std::string::npos) << r.output;
  r = topovox("inspect " + obj + " --frobnicate");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--frobnicate"), std::string::npos) << r.output;
  r = topovox("inspect " + write("bad.obj", "v 0 0 0\nv 1 0 0\nf 1 2 7\n"));
  EXPECT_EQ(r.code, 2) << r.output;
  r = topovox("inspect " + topovox::test::testdata_path("bunny00.off") + " --memory-budget 1");
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("memory budget"), std::string::npos) << r.output;
}

}  // namespace
