// End-to-end tests of `topovox voxelize --attributes` (client/cli_args.cpp, client/main.cpp): the
// flag's errors, the refusals made before any work (.binvox), that asking for attributes leaves
// the voxels of every format unchanged, that verify reads them back, and that remote runs write
// the local files.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "support/run_cli.h"
#include "support/scratch_dir.h"
#include "support/server_process.h"
#include "support/test_meshes.h"
#include "topovox/io/voxel_io.h"
#include "vdb_bytes.h"

namespace {

using topovox::test::read_text;
using topovox::test::topovox;
using topovox::test::without_uuid;

const char* const kAll = "color,material,normal,primitive";

class AttributesCli : public ::testing::Test {
 protected:
  std::string path(const std::string& name) const { return dir_.file(name); }
  static std::string bunny() { return topovox::test::testdata_path("bunny00.off"); }
  topovox::test::ScratchDir dir_{"cli_attributes"};
};

TEST_F(AttributesCli, UnknownAndRepeatedWordsAreExit2NamingTheFlagAndTheWord) {
  for (const auto& [list, word] : std::vector<std::pair<std::string, std::string>>{
           {"colour", "'colour'"},
           {"color,material,color", "repeated attribute 'color'"},
           {"color,,normal", "''"}}) {
    const auto r =
        topovox("voxelize " + bunny() + " -r 16 --attributes " + list + " -o " + path("a.ply"));
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("--attributes"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(word), std::string::npos) << r.output;
  }
  const auto missing = topovox("voxelize " + bunny() + " -o " + path("a.ply") + " --attributes");
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.output.find("--attributes: needs a value"), std::string::npos)
      << missing.output;
}

// Refused while the arguments are read: the input is not even opened (it does not exist here),
// and no output is written, not even the ones beside the .binvox.
TEST_F(AttributesCli, BinvoxWithAttributesIsRefusedBeforeAnyWork) {
  const auto r = topovox("voxelize " + path("no-such-mesh.off") + " --attributes material -o " +
                         path("a.ply") + " -o " + path("a.BINVOX"));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("binvox has no attributes"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("a.BINVOX"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(path("a.ply")));
  // Without attributes the same .binvox is fine.
  const auto plain = topovox("voxelize " + bunny() + " -r 16 -q -o " + path("b.binvox"));
  EXPECT_EQ(plain.code, 0) << plain.output;
}

// "none" and "" ask for nothing: the files are those of a run without the flag, byte for byte.
TEST_F(AttributesCli, NoneIsTheOneBitRunByteForByte) {
  const std::string formats[] = {".ijk", ".ply", ".vox", ".vdb", ".binvox"};
  std::string plain_outs, none_outs;
  for (const std::string& ext : formats) {
    plain_outs += " -o " + path("plain" + ext);
    none_outs += " -o " + path("none" + ext);
  }
  ASSERT_EQ(topovox("voxelize " + bunny() + " -r 24 -q" + plain_outs).code, 0);
  const auto r = topovox("voxelize " + bunny() + " -r 24 -q --attributes none" + none_outs);
  ASSERT_EQ(r.code, 0) << r.output;
  for (const std::string& ext : formats) {
    const auto bytes = [&](const std::string& name) {
      return ext == ".vdb" ? without_uuid(read_text(path(name + ext)))
                           : read_text(path(name + ext));
    };
    EXPECT_TRUE(bytes("plain") == bytes("none")) << ext;  // not EXPECT_EQ: binary files
  }
}

TEST_F(AttributesCli, StatsJsonNamesTheAttributesAndTheirBytesOnlyWhenAsked) {
  ASSERT_EQ(topovox("voxelize " + bunny() + " -r 16 -q -o " + path("a.ply") + " --stats-json " +
                    path("plain.json"))
                .code,
            0);
  EXPECT_EQ(read_text(path("plain.json")).find("attribute"), std::string::npos);
  const auto r = topovox("voxelize " + bunny() + " -r 16 -q --attributes normal,material -o " +
                         path("a.ply") + " --stats-json " + path("with.json"));
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string json = read_text(path("with.json"));
  EXPECT_NE(json.find("\"attributes\": \"material,normal\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"attribute_bytes\": "), std::string::npos) << json;
}

TEST_F(AttributesCli, PreviewAxisAndSliceAreCheckedAndNamed) {
  const std::string out = " -o " + path("s.png");
  const auto bad_axis = topovox("voxelize " + bunny() + " -r 16 --preview-axis w" + out);
  EXPECT_EQ(bad_axis.code, 2);
  EXPECT_NE(bad_axis.output.find("--preview-axis: 'w' is not x, y or z"), std::string::npos)
      << bad_axis.output;
  const auto lone_slice = topovox("voxelize " + bunny() + " -r 16 --slice 3" + out);
  EXPECT_EQ(lone_slice.code, 2);
  EXPECT_NE(lone_slice.output.find("--slice: only with --preview-axis"), std::string::npos)
      << lone_slice.output;
  const auto outside = topovox("voxelize " + bunny() + " -r 16 --preview-axis z --slice 900" + out);
  EXPECT_EQ(outside.code, 2);
  EXPECT_NE(outside.output.find("png slice 900 is outside the grid"), std::string::npos)
      << outside.output;
  const auto ok = topovox("voxelize " + bunny() + " -r 16 -q --preview-axis y" + out);
  EXPECT_EQ(ok.code, 0) << ok.output;
  EXPECT_TRUE(std::filesystem::exists(path("s.png")));
}

// `topovox verify` reads an .ijk written with attribute columns: it passes, as the one-bit file
// does, and the reader returns the one-bit file's voxels.
TEST_F(AttributesCli, VerifyReadsAnAttributedIjkAsTheOneBitVoxels) {
  ASSERT_EQ(topovox("voxelize " + bunny() + " -r 24 -q -o " + path("plain.ijk")).code, 0);
  const auto r =
      topovox("voxelize " + bunny() + " -r 24 -q --attributes " + kAll + " -o " + path("all.ijk"));
  ASSERT_EQ(r.code, 0) << r.output;
  ASSERT_NE(read_text(path("all.ijk")).find("# columns i j k r g b a"), std::string::npos);
  const auto plain = topovox("verify " + bunny() + " " + path("plain.ijk"));
  const auto all = topovox("verify " + bunny() + " " + path("all.ijk"));
  EXPECT_EQ(plain.code, 0) << plain.output;
  EXPECT_EQ(all.code, 0) << all.output;
  const topovox::VoxelSet a = topovox::io::read_voxels(path("all.ijk"));
  const topovox::VoxelSet p = topovox::io::read_voxels(path("plain.ijk"));
  EXPECT_GT(p.voxel_count(), 100u);
  EXPECT_EQ(a.voxel_count(), p.voxel_count());
  EXPECT_TRUE(a.sorted_bricks() == p.sorted_bricks());
  EXPECT_TRUE(topovox::carried_attributes(a) == topovox::AttributeSet({true, true, true, true}));
}

// The server binary (TOPOVOX_SERVER_BIN when the service is built; else where it would be, and
// the remote test skips when it is absent).
std::string server_binary() {
#ifdef TOPOVOX_SERVER_BIN
  return TOPOVOX_SERVER_BIN;
#else
  return (std::filesystem::path(TOPOVOX_CLI).parent_path().parent_path() / "server" /
          "topovox-server")
      .string();
#endif
}

// With --server (and with --shards over it) a real topovox-server computes the attributes: every
// attribute-carrying format is the local run's, byte for byte, surface and filled interiors, and
// so is the .png preview with the picture options (a slice with --preview-axis).
TEST_F(AttributesCli, RemoteRunsWriteTheLocalAttributeFilesByteForByte) {
  if (!std::filesystem::exists(server_binary()))
    GTEST_SKIP() << "no topovox-server in this build (" << server_binary() << ")";
  topovox::test::ServerProcess server(server_binary(), {"--threads", "2"}, path("server.log"));
  ASSERT_GT(server.port(), 0);
  const std::string formats[] = {".ijk", ".ply", ".vox", ".vdb", ".png"};
  for (const std::string& job :
       {std::string(" --attributes ") + kAll,
        std::string(" --fill --attributes material,normal,primitive --preview-axis x")}) {
    SCOPED_TRACE(job);
    const std::string remote = " --server " + server.address();
    const std::string sharded = remote + "," + server.address() + " --shards 2";
    for (const auto& [name, where] : std::vector<std::pair<std::string, std::string>>{
             {"local", ""}, {"remote", remote}, {"sharded", sharded}}) {
      std::string outs;
      for (const std::string& ext : formats) outs += " -o " + path(name + ext);
      const auto r = topovox("voxelize " + bunny() + " -r 24 -q --threads 2" + job + where + outs);
      ASSERT_EQ(r.code, 0) << name << ": " << r.output;
    }
    ASSERT_NE(read_text(path("local.ijk")).find("# columns"), std::string::npos);
    for (const std::string& ext : formats) {
      const auto bytes = [&](const std::string& name) {
        return ext == ".vdb" ? without_uuid(read_text(path(name + ext)))
                             : read_text(path(name + ext));
      };
      EXPECT_TRUE(bytes("remote") == bytes("local")) << ext;  // not EXPECT_EQ: binary files
      EXPECT_TRUE(bytes("sharded") == bytes("local")) << ext;
    }
  }
}

}  // namespace
