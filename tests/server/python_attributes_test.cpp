// The Python client's attribute decoding (client/python/topovox_client.py) against the C++
// encoder: chunks with hand-built attribute arrays, written by the C++ codec, decode in Python to
// the same value at the same voxel; arrays of the wrong size and unknown --attributes are refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "attribute_values.h"
#include "support/run_cli.h"
#include "support/scratch_dir.h"
#include "support/server_process.h"
#include "support/test_meshes.h"
#include "topovox/io/mesh_io.h"
#include "topovox/voxelize.h"
#include "topovox/wire/chunks.h"

namespace topovox {
namespace {

using test::CmdRun;
using test::shell;

// Reads length-prefixed BrickChunks and prints "i j k <columns>" per voxel with the client's own
// decode_chunk and decode_attributes (or "error: ..." for a chunk it refuses).
const char* const kDecodeScript = R"(
import struct, sys
sys.path[:0] = [sys.argv[1], sys.argv[2]]
import topovox_client as t
from topovox.v1 import voxelizer_pb2
names = t.parse_attributes(sys.argv[4])
data = open(sys.argv[3], "rb").read()
at = 0
while at < len(data):
    (n,) = struct.unpack_from("<I", data, at)
    chunk = voxelizer_pb2.BrickChunk.FromString(data[at + 4:at + 4 + n])
    at += 4 + n
    try:
        values = t.decode_attributes(chunk, names)
    except ValueError as e:
        print("error:", e)
        continue
    for ijk, v in zip(t.decode_chunk(chunk), values):
        print(" ".join(t.format_value(x) for x in ijk + v))
)";

std::string expected_line(int64_t i, int64_t j, int64_t k, const AttributeSet& want) {
  std::string line = std::to_string(i) + " " + std::to_string(j) + " " + std::to_string(k);
  char buf[64];
  if (want.color) {
    const uint32_t c = test::color_of(i, j, k);
    for (int ch = 0; ch < 4; ++ch) line += " " + std::to_string((c >> (8 * ch)) & 0xFF);
  }
  if (want.material) line += " " + std::to_string(test::material_of(i, j, k));
  if (want.normal)
    for (float n : test::normal_of(i, j, k)) {
      std::snprintf(buf, sizeof buf, " %.9g", double(n));
      line += buf;
    }
  if (want.primitive)
    line += " " + std::to_string(test::geometry_of(i, j, k)) + " " +
            std::to_string(test::primitive_of(i, j, k));
  return line + "\n";
}

class PythonAttributes : public ::testing::Test {
 protected:
  // Writes the chunks of `set` (bound `bound`), runs the script, returns its output.
  CmdRun decode(const VoxelSet& set, const AttributeSet& want, const std::string& names,
                const std::function<void(v1::BrickChunk&)>& tamper = {}) {
    std::ofstream out(dir_.file("chunks.bin"), std::ios::binary);
    for (const TileBricks& t : set.tiles())
      wire::encode_tile(t, 3000, want, [&](v1::BrickChunk&& c) {
        if (tamper) tamper(c);
        const std::string bytes = c.SerializeAsString();
        const uint32_t n = uint32_t(bytes.size());
        const char len[4] = {char(n & 0xFF), char((n >> 8) & 0xFF), char((n >> 16) & 0xFF),
                             char(n >> 24)};
        out.write(len, 4);
        out.write(bytes.data(), std::streamsize(bytes.size()));
      });
    out.close();
    test::write_text(dir_.file("decode.py"), kDecodeScript);
    const std::string client_dir =
        std::filesystem::path(TOPOVOX_PYTHON_CLIENT).parent_path().string();
    return shell("/usr/bin/python3 " + dir_.file("decode.py") + " " + TOPOVOX_PYTHON_STUBS + " " +
                 client_dir + " " + dir_.file("chunks.bin") + " " + names);
  }
  test::ScratchDir dir_{"python_attributes"};
};

TEST_F(PythonAttributes, PythonDecodesEachVoxelsAttributesAsTheCppEncoderWroteThem) {
  const VoxelSet plain = test::bunny_voxels(16, 24);
  for (auto [want, names] :
       {std::pair{AttributeSet{true, true, true, true},
                  std::string("primitive,normal,material,color")},
        std::pair{AttributeSet{false, true, false, false}, std::string("material")},
        std::pair{AttributeSet{true, false, true, false}, std::string("color,normal")}}) {
    VoxelSet set = plain;
    test::fill_attributes(set, want);
    std::string expected;
    for (const TileBricks& t : set.tiles())
      test::for_each_set_voxel(t.bricks, [&](int64_t i, int64_t j, int64_t k) {
        expected += expected_line(i, j, k, want);
      });
    const CmdRun r = decode(set, want, names);
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_GT(expected.size(), 1000u);
    EXPECT_TRUE(r.output == expected) << names << ": " << r.output.substr(0, 400);
  }
}

TEST_F(PythonAttributes, PythonRefusesArraysOfTheWrongSizeNamingTheField) {
  TileBricks tile;
  Brick b;
  b.set(1, 1, 1);
  b.set(2, 1, 1);
  tile.bricks.push_back(b);
  tile.attributes.normal = {0, 0, 1, 0, 1, 0};
  Grid grid;
  grid.dims = {8, 8, 8};
  VoxelSet set(grid);
  set.append(std::move(tile));
  const CmdRun r = decode(set, {false, false, true, false}, "normal",
                          [](v1::BrickChunk& c) { c.mutable_normals()->resize(20); });
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(r.output, "error: chunk.normals: 20 bytes for 2 set voxels\n");
  const CmdRun unknown = decode(set, {false, false, true, false}, "normal,texture");
  EXPECT_NE(unknown.code, 0);
  EXPECT_NE(unknown.output.find("--attributes: unknown attribute 'texture'"), std::string::npos)
      << unknown.output;
}

// The client against a real topovox-server: its .ijk columns are a local voxelize's attributes.
TEST(PythonAttributesServer, TheClientsIjkColumnsAreTheLocalAttributesOfEachVoxel) {
  test::ScratchDir dir("python_attributes_server");
  // A sphere as an OFF file; both sides read the same file.
  const Mesh sphere = test::make_sphere(1, {0.1, 0.2, 0.3}, 24, 12);
  std::string off = "OFF\n" + std::to_string(sphere.vertex_count()) + " " +
                    std::to_string(sphere.triangle_count()) + " 0\n";
  char buf[96];
  for (size_t v = 0; v < sphere.vertex_count(); ++v) {
    std::snprintf(buf, sizeof buf, "%.9g %.9g %.9g\n", double(sphere.positions[3 * v]),
                  double(sphere.positions[3 * v + 1]), double(sphere.positions[3 * v + 2]));
    off += buf;
  }
  for (size_t t = 0; t < sphere.triangle_count(); ++t)
    off += "3 " + std::to_string(sphere.triangles[3 * t]) + " " +
           std::to_string(sphere.triangles[3 * t + 1]) + " " +
           std::to_string(sphere.triangles[3 * t + 2]) + "\n";
  const std::string mesh_path = test::write_text(dir.file("sphere.off"), off);
  const Mesh mesh = io::load_mesh(mesh_path);
  GridSpec spec;
  spec.resolution = 20;
  VoxelizeOptions o;
  o.attributes = {false, true, true, true};
  o.threads = 2;
  const VoxelSet local = voxelize({mesh}, make_grid(spec, referenced_bounds(mesh)), o);
  if (local.tiles().empty() || local.tiles()[0].attributes.empty())
    GTEST_SKIP() << "the core attribute pass is not on this branch yet (core13)";
  std::vector<std::pair<std::array<int64_t, 3>, std::string>> rows;
  for (const TileBricks& t : local.tiles()) {
    size_t n = 0;
    const TileAttributes& a = t.attributes;
    test::for_each_set_voxel(t.bricks, [&](int64_t i, int64_t j, int64_t k) {
      std::string row = std::to_string(i) + " " + std::to_string(j) + " " + std::to_string(k) +
                        " " + std::to_string(a.material[n]);
      for (size_t c = 0; c < 3; ++c) {
        std::snprintf(buf, sizeof buf, " %.9g", double(a.normal[3 * n + c]));
        row += buf;
      }
      rows.push_back({{k, j, i},
                      row + " " + std::to_string(a.geometry[n]) + " " +
                          std::to_string(a.primitive[n]) + "\n"});
      ++n;
    });
  }
  std::sort(rows.begin(), rows.end());
  std::string expected = "# columns i j k material nx ny nz geometry primitive\n";
  for (const auto& r : rows) expected += r.second;

  test::ServerProcess server(TOPOVOX_SERVER_BIN, {"--threads", "2"}, dir.file("server.log"));
  ASSERT_GT(server.port(), 0);
  const CmdRun py = shell(std::string("/usr/bin/python3 ") + TOPOVOX_PYTHON_CLIENT + " --stubs " +
                          TOPOVOX_PYTHON_STUBS + " --server " + server.address() + " " + mesh_path +
                          " --resolution 20 --attributes normal,primitive,material" + " -o " +
                          dir.file("py.ijk"));
  ASSERT_EQ(py.code, 0) << py.output;
  const std::string got = test::read_text(dir.file("py.ijk"));
  const size_t columns = got.find("# columns");
  ASSERT_NE(columns, std::string::npos) << got.substr(0, 300);
  EXPECT_GT(rows.size(), 100u);
  EXPECT_TRUE(got.substr(columns) == expected) << got.substr(columns, 400);
}

}  // namespace
}  // namespace topovox
