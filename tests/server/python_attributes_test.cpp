// The Python client's attribute decoding (client/python/topovox_client.py) against the C++
// encoder: chunks with hand-built attribute arrays, written by the C++ codec, decode in Python to
// the same value at the same voxel, printed as the C++ .ijk writer prints it (the client's .ijk is
// the CLI's byte for byte); arrays of the wrong size and unknown --attributes are refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "attribute_values.h"
#include "support/run_cli.h"
#include "support/scratch_dir.h"
#include "support/server_process.h"
#include "support/test_meshes.h"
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

// A float as the C++ .ijk writer prints it (std::to_chars: shortest form that reads back).
std::string shortest(float value) {
  char buf[32];
  return std::string(buf, std::to_chars(buf, buf + sizeof buf, value).ptr);
}

// Voxel n of `a` as the C++ .ijk writer prints its columns after "i j k": indices as int32.
std::string expected_columns(const TileAttributes& a, size_t n) {
  std::string line;
  for (int ch = 0; ch < 4 && !a.color.empty(); ++ch)
    line += " " + std::to_string((a.color[n] >> (8 * ch)) & 0xFF);
  if (!a.material.empty()) line += " " + std::to_string(int32_t(a.material[n]));
  for (size_t c = 0; c < 3 && !a.normal.empty(); ++c) line += " " + shortest(a.normal[3 * n + c]);
  if (!a.geometry.empty())
    line += " " + std::to_string(int32_t(a.geometry[n])) + " " +
            std::to_string(int32_t(a.primitive[n]));
  return line;
}

// Every third voxel of each tile with no geometry or primitive (kNoIndex), and normals whose
// shortest forms need exponents, nine digits or are integers.
void add_hard_values(VoxelSet& set) {
  VoxelSet out(set.grid());
  for (const TileBricks& t : set.tiles()) {
    TileBricks copy = t;
    TileAttributes& a = copy.attributes;
    for (size_t n = 0; n < a.geometry.size(); n += 3) a.geometry[n] = a.primitive[n] = kNoIndex;
    const float hard[] = {1e-7f, -0.70710677f, 3.4028235e38f, 1.4e-45f, 123456792.f, -0.f};
    for (size_t n = 0; n < a.normal.size(); n += 5) a.normal[n] = hard[n / 5 % 6];
    out.append(std::move(copy));
  }
  set = std::move(out);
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

TEST_F(PythonAttributes, PythonDecodesEachVoxelsAttributesAsTheCppEncoderWroteAndCppPrintsThem) {
  const VoxelSet plain = test::bunny_voxels(16, 24);
  for (const auto& asked :
       {std::pair{AttributeSet{true, true, true, true},
                  std::string("primitive,normal,material,color")},
        std::pair{AttributeSet{false, true, false, false}, std::string("material")},
        std::pair{AttributeSet{true, false, true, false}, std::string("color,normal")}}) {
    // Not a structured binding: clang 14 cannot capture one in the lambdas below.
    const AttributeSet want = asked.first;
    const std::string& names = asked.second;
    VoxelSet set = plain;
    test::fill_attributes(set, want);
    add_hard_values(set);
    std::string expected;
    for (const TileBricks& t : set.tiles()) {
      size_t n = 0;
      test::for_each_set_voxel(t.bricks, [&](int64_t i, int64_t j, int64_t k) {
        expected += std::to_string(i) + " " + std::to_string(j) + " " + std::to_string(k) +
                    expected_columns(t.attributes, n++) + "\n";
      });
    }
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

// The client against a real topovox-server: its .ijk is the local CLI's, byte for byte.
TEST(PythonAttributesServer, TheClientsIjkIsTheLocalCliIjkByteForByte) {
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
  test::ServerProcess server(TOPOVOX_SERVER_BIN, {"--threads", "2"}, dir.file("server.log"));
  ASSERT_GT(server.port(), 0);
  // The solid (center) run has interior voxels: normal 0, 0, 0.
  for (const auto& [target, list] : {std::pair{"crosshair", "color,material,normal,primitive"},
                                     std::pair{"center", "normal,primitive,material"}}) {
    SCOPED_TRACE(std::string(target) + " " + list);
    const std::string job =
        mesh_path + " --resolution 20 --target " + target + " --attributes " + list + " -o ";
    const CmdRun cli =
        test::topovox("voxelize " + job + dir.file("cli.ijk") + " --threads 2 --quiet");
    ASSERT_EQ(cli.code, 0) << cli.output;
    const std::string local = test::read_text(dir.file("cli.ijk"));
    ASSERT_NE(local.find("# columns"), std::string::npos) << local.substr(0, 300);
    EXPECT_GT(std::count(local.begin(), local.end(), '\n'), 100);
    const CmdRun py = shell(std::string("/usr/bin/python3 ") + TOPOVOX_PYTHON_CLIENT + " --stubs " +
                            TOPOVOX_PYTHON_STUBS + " --server " + server.address() + " " + job +
                            dir.file("py.ijk"));
    ASSERT_EQ(py.code, 0) << py.output;
    const std::string got = test::read_text(dir.file("py.ijk"));
    EXPECT_TRUE(got == local) << "python:\n"
                              << got.substr(0, 400) << "\nC++:\n"
                              << local.substr(0, 400);
  }
}

// format_float32 against std::to_chars on floats of every kind: random bit patterns (subnormals,
// huge, tiny), unit-range normals, powers of two (their rounding intervals are lopsided).
TEST(PythonFloats, TheClientsFloatFormIsStdToCharsShortestFloat) {
  test::ScratchDir dir("python_floats");
  std::mt19937_64 rng(13);
  std::vector<float> values = {0.f, -0.f, 1.f, 0.1f, 1e-5f, 1e-4f, 1e-3f, 1e7f, 1e8f, 1e20f};
  for (int n = 0; n < 3000; ++n) {
    const float f = std::bit_cast<float>(uint32_t(rng()));
    if (std::isfinite(f)) values.push_back(f);
  }
  std::uniform_real_distribution<float> unit(-1, 1);
  for (int n = 0; n < 1000; ++n) values.push_back(unit(rng));
  for (int e = -149; e < 128; ++e) values.push_back(std::ldexp(1.0f, e));
  std::string bits, expected;
  for (float f : values) {
    bits += std::to_string(std::bit_cast<uint32_t>(f)) + "\n";
    expected += shortest(f) + "\n";
  }
  test::write_text(dir.file("bits.txt"), bits);
  test::write_text(dir.file("format.py"), R"(
import struct, sys
sys.path[:0] = [sys.argv[1]]
import topovox_client as t
for line in open(sys.argv[2]):
    print(t.format_float32(struct.unpack("<f", struct.pack("<I", int(line)))[0]))
)");
  const std::string client_dir =
      std::filesystem::path(TOPOVOX_PYTHON_CLIENT).parent_path().string();
  const CmdRun r = shell("/usr/bin/python3 " + dir.file("format.py") + " " + client_dir + " " +
                         dir.file("bits.txt"));
  ASSERT_EQ(r.code, 0) << r.output.substr(0, 400);
  std::istringstream got(r.output), want(expected);
  size_t mismatches = 0;
  for (std::string g, w; std::getline(want, w);) {
    std::getline(got, g);
    if (g != w && ++mismatches < 10) ADD_FAILURE() << "python " << g << ", C++ " << w;
  }
  EXPECT_EQ(mismatches, 0u);
}

}  // namespace
}  // namespace topovox
