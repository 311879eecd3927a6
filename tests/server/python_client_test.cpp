// The Python client (client/python/topovox_client.py) against the C++ CLI on every OFF variant:
// it reads what the C++ reader reads (the same .ijk through the same server) and refuses what it
// refuses (exit 2 both).
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "support/run_cli.h"
#include "support/scratch_dir.h"
#include "support/server_process.h"

namespace topovox {
namespace {

using test::CmdRun;
using test::read_text;
using test::shell;
using test::write_text;

// A tetrahedron's vertices and faces, the lines of every accepted variant below.
const char* const kVertices[] = {"0 0 0", "1 0 0", "0 1 0", "0 0 1"};
const char* const kFaces[] = {"3 0 2 1", "3 0 1 3", "3 0 3 2", "3 1 2 3"};

std::string tetrahedron(const std::string& header, const std::string& vertex_suffix = "",
                        const std::string& face_suffix = "", const std::string& eol = "\n") {
  std::string text = header;
  for (const char* v : kVertices) text += v + vertex_suffix + eol;
  for (const char* f : kFaces) text += f + face_suffix + eol;
  return text;
}

class PythonClient : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    server_ = new test::ServerProcess(TOPOVOX_SERVER_BIN, {"--threads", "2"},
                                      std::string(::testing::TempDir()) + "python_client.log");
  }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }
  CmdRun python(const std::string& mesh, const std::string& out) const {
    return shell(std::string("/usr/bin/python3 ") + TOPOVOX_PYTHON_CLIENT + " --stubs " +
                 TOPOVOX_PYTHON_STUBS + " --server " + server_->address() + " " + mesh +
                 " --resolution 20 -o " + out);
  }
  CmdRun cpp(const std::string& mesh, const std::string& out) const {
    return shell(std::string(TOPOVOX_CLI) + " voxelize " + mesh + " --resolution 20 --quiet -o " +
                 out + " --server " + server_->address());
  }
  test::ScratchDir dir_{"python_client"};
  static test::ServerProcess* server_;
};

test::ServerProcess* PythonClient::server_ = nullptr;

TEST_F(PythonClient, ReadsEveryOffVariantTheCliReadsIntoTheSameVoxels) {
  ASSERT_GT(server_->port(), 0);
  const std::vector<std::string> variants = {
      tetrahedron("OFF\n4 4 0\n"),
      tetrahedron("OFF\n4 4\n"),   // two numbers on the counts line
      tetrahedron("OFF 4 4 0\n"),  // counts on the header line
      tetrahedron("4 4 0\n"),      // no header keyword
      tetrahedron("# a comment\n\nOFF # here too\n\n4 4 0 # and here\n", " # vertex", " # face"),
      tetrahedron("COFF\n4 4 0\n", " 255 0 0 255"),       // colours after the coordinates
      tetrahedron("OFF\n4 4 0\n", "", " 255 128 0"),      // colours after the face indices
      tetrahedron("OFF\n4 4 0\n", "", " 0.5 0.5 0.5 1"),  // float colours after the face indices
      tetrahedron("NOFF\n4 4 0\n", " 0 0 1"),             // normals
      tetrahedron("STCNOFF\n4 4 0\n", " 0 0 1 1 1 1 1 0.5 0.5"),
      tetrahedron("OFF\r\n4 4 0\r\n", "", "", "\r\n"),  // CRLF
      tetrahedron("OFF\n4 4 0\n", "\t", "  \t"),        // tabs and trailing blanks
      tetrahedron("\n\n  OFF  \n   4   4   0   \n"),
      // Signs, exponents and leading zeros as the C++ reader's from_chars takes them.
      "OFF\n4 4 0\n+0 -0 0.\n1e0 0 .0\n0 +1.0E+0 0\n0 0 0001\n3 00 2 1\n3 0 1 3\n3 0 3 2\n"
      "3 1 2 3\n",
      // A quad and a pentagon, fan-triangulated; a two-index face skipped.
      "OFF\n6 4 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0.5 0.5 1\n0.5 1.5 0.5\n4 0 1 2 3\n"
      "5 0 1 4 2 3\n2 0 4\n3 2 5 3\n",
      // Trailing text after the last face is ignored.
      tetrahedron("OFF\n4 4 0\n") + "anything at all\n",
  };
  for (size_t v = 0; v < variants.size(); ++v) {
    const std::string mesh = write_text(dir_.file("v" + std::to_string(v) + ".off"), variants[v]);
    const CmdRun c = cpp(mesh, dir_.file("cpp.ijk"));
    ASSERT_EQ(c.code, 0) << "variant " << v << ": " << c.output;
    const CmdRun py = python(mesh, dir_.file("py.ijk"));
    ASSERT_EQ(py.code, 0) << "variant " << v << ": " << py.output;
    const std::string a = read_text(dir_.file("py.ijk")), b = read_text(dir_.file("cpp.ijk"));
    EXPECT_GT(b.size(), 100u) << "variant " << v;
    EXPECT_TRUE(a == b) << "variant " << v << ": the Python client read another mesh";
  }
}

TEST_F(PythonClient, RefusesEveryOffVariantTheCliRefuses) {
  ASSERT_GT(server_->port(), 0);
  struct Refused {
    std::string text, message;  // the message both print
  };
  const std::vector<Refused> variants = {
      {"", "empty file"},
      {"# only a comment\n\n", "empty file"},
      {"OFF\n", "file ends before the vertex count"},
      {tetrahedron("4OFF\n4 4 0\n"), "is not a 3D OFF file"},
      {tetrahedron("nOFF\n4 4 0\n"), "is not a 3D OFF file"},
      {tetrahedron("XOFF\n4 4 0\n"), "unknown OFF header keyword"},
      {"OFF\nBINARY\n", "binary OFF is not supported"},
      {tetrahedron("OFF\n4\n"), "expected the counts"},
      {tetrahedron("OFF\n4 4 0 0\n"), "expected the counts"},
      {tetrahedron("OFF\n-4 4 0\n"), "expected the counts"},
      {tetrahedron("OFF\n+4 4 0\n"), "expected the counts"},
      {tetrahedron("OFF\n4 4x 0\n"), "expected the counts"},
      {tetrahedron("OFF\n4000000 4 0\n"), "do not fit in the file's"},
      {tetrahedron("OFF\n4 18446744073709551616 0\n"), "expected the counts"},
      {"OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n", "file ends after 3 of 4 vertices"},
      {"OFF\n4 4 0\n0 0 0\n1 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 3\n3 0 3 2\n3 1 2 3\n",
       "expected vertex 1 as 'x y z'"},
      {"OFF\n4 4 0\n0 0 0\n1 0 x\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 3\n3 0 3 2\n3 1 2 3\n",
       "expected vertex 1"},
      {"OFF\n4 4 0\n0 0 0\n1e39 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 3\n3 0 3 2\n3 1 2 3\n",
       "expected vertex 1"},  // beyond a float
      {"OFF\n4 4 0\n0 0 0\n1e-50 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 3\n3 0 3 2\n3 1 2 3\n",
       "expected vertex 1"},  // below the smallest float
      {"OFF\n4 4 0\n0 0 0\n1e 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 3\n3 0 3 2\n3 1 2 3\n",
       "expected vertex 1"},
      {"OFF\n4 4 0\n0 0 0\n0x1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 3\n3 0 3 2\n3 1 2 3\n",
       "expected vertex 1"},
      {"OFF\n4 4 0\n0 0 0\nnan 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 3\n3 0 3 2\n3 1 2 3\n",
       "not finite"},
      {"OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 3\n3 0 3 2\n", "file ends after 3"},
      {tetrahedron("OFF\n4 5 0\n") + "3 0 1 4\n", "index 4 is not below the 4 vertices"},
      {tetrahedron("OFF\n4 5 0\n") + "3 0 1 -1\n", "has fewer than its 3 indices"},
      {tetrahedron("OFF\n4 5 0\n") + "3 0 1\n", "has fewer than its 3 indices"},
      {tetrahedron("OFF\n4 5 0\n") + "255 0 1 2\n", "has fewer than its 255 indices"},
      {tetrahedron("OFF\n4 5 0\n") + "0\n", "expected face 4"},
      {tetrahedron("OFF\n4 5 0\n") + "4294967296 0 1 2\n", "expected face 4"},
      {tetrahedron("OFF\n4 5 0\n") + "3 0 1 4294967296\n", "has fewer than its 3 indices"},
      {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n", "no triangles"},
  };
  for (size_t v = 0; v < variants.size(); ++v) {
    const std::string mesh =
        write_text(dir_.file("r" + std::to_string(v) + ".off"), variants[v].text);
    const CmdRun c = cpp(mesh, dir_.file("cpp.ijk"));
    EXPECT_EQ(c.code, 2) << "variant " << v << ": " << c.output;
    EXPECT_NE(c.output.find(variants[v].message), std::string::npos)
        << "variant " << v << ": " << c.output;
    const CmdRun py = python(mesh, dir_.file("py.ijk"));
    EXPECT_EQ(py.code, 2) << "variant " << v << ": " << py.output;
    EXPECT_NE(py.output.find(variants[v].message), std::string::npos)
        << "variant " << v << ": " << py.output;
    EXPECT_NE(py.output.find(mesh), std::string::npos) << "variant " << v << ": " << py.output;
  }
}

}  // namespace
}  // namespace topovox
