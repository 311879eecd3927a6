// Tests of the PLY reader (core/io/src/import_ply.cpp) through load_mesh: ASCII and both binary
// byte orders with any numeric types, unknown properties and elements skipped, and every lie of a
// hostile file (counts, list lengths, indices, values, truncation) refused with a clear message.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <iterator>
#include <string>
#include <vector>

#include "support/scratch_dir.h"
#include "support/test_meshes.h"
#include "topovox/io/mesh_io.h"

namespace topovox {
namespace {

using test::ScratchDir;
using test::write_text;

// One property of a PLY element: scalar (count empty) or list.
struct Prop {
  std::string type, name, count;
};
struct Elem {
  std::string name;
  std::vector<Prop> props;
  std::vector<std::vector<double>> items;  // per item its values; a list is its length then items
};

enum class Format { kAscii, kLittle, kBig };

void put(std::string& out, const std::string& type, double v, bool big) {
  const auto bytes = [&](auto value) {
    char b[sizeof(value)];
    std::memcpy(b, &value, sizeof(value));
    if (big) std::reverse(b, b + sizeof(value));
    out.append(b, sizeof(value));
  };
  if (type == "char")
    bytes(int8_t(v));
  else if (type == "uchar")
    bytes(uint8_t(v));
  else if (type == "short")
    bytes(int16_t(v));
  else if (type == "ushort")
    bytes(uint16_t(v));
  else if (type == "int")
    bytes(int32_t(v));
  else if (type == "uint")
    bytes(uint32_t(v));
  else if (type == "float")
    bytes(float(v));
  else if (type == "double")
    bytes(v);
  else
    ADD_FAILURE() << type;
}

std::string ply(Format f, const std::vector<Elem>& elems, const std::string& extra_header = "") {
  std::string out = "ply\nformat ";
  out += f == Format::kAscii    ? "ascii"
         : f == Format::kLittle ? "binary_little_endian"
                                : "binary_big_endian";
  out += " 1.0\ncomment made by a test\n" + extra_header;
  for (const Elem& e : elems) {
    out += "element " + e.name + " " + std::to_string(e.items.size()) + "\n";
    for (const Prop& p : e.props)
      out += p.count.empty() ? "property " + p.type + " " + p.name + "\n"
                             : "property list " + p.count + " " + p.type + " " + p.name + "\n";
  }
  out += "end_header\n";
  for (const Elem& e : elems)
    for (const std::vector<double>& item : e.items) {
      size_t v = 0;
      std::string line;
      for (const Prop& p : e.props) {
        // A negative length (a lie under test) is written as such, with no items after it.
        const size_t n = p.count.empty() ? 1 : item[v] < 0 ? 0 : size_t(item[v]);
        if (!p.count.empty()) {
          if (f == Format::kAscii)
            line += std::to_string(int64_t(item[v])) + " ";
          else
            put(out, p.count, item[v], f == Format::kBig);
          ++v;
        }
        for (size_t k = 0; k < n; ++k, ++v) {
          if (f == Format::kAscii) {
            char buf[32];
            std::snprintf(buf, sizeof buf, "%.9g ", item[v]);
            line += buf;
          } else {
            put(out, p.type, item[v], f == Format::kBig);
          }
        }
      }
      if (f == Format::kAscii) out += line + "\n";
    }
  return out;
}

// The unit cube as 8 vertices and 6 quads; `vertex_values(v)` gives the values of vertex v in the
// element's property order.
const double kCube[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                            {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
const uint32_t kQuads[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                               {2, 3, 7, 6}, {1, 2, 6, 5}, {0, 4, 7, 3}};

std::vector<uint32_t> cube_fan() {
  std::vector<uint32_t> t;
  for (const auto& q : kQuads) t.insert(t.end(), {q[0], q[1], q[2], q[0], q[2], q[3]});
  return t;
}

void expect_cube(const Mesh& m, const std::string& what) {
  ASSERT_EQ(m.positions.size(), 24u) << what;
  for (size_t v = 0; v < 8; ++v)
    for (size_t a = 0; a < 3; ++a) EXPECT_EQ(m.positions[3 * v + a], kCube[v][a]) << what;
  EXPECT_EQ(m.triangles, cube_fan()) << what;
}

std::string load_error(const std::string& path) {
  try {
    io::load_mesh(path);
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kInvalidArgument) << e.what();
    EXPECT_EQ(std::string(e.what()).find("bad_alloc"), std::string::npos) << e.what();
    return e.what();
  }
  ADD_FAILURE() << path << " was accepted";
  return "";
}

TEST(PlyImport, ReadsAsciiAndBothBinaryByteOrdersWithAnyNumericTypes) {
  ScratchDir dir("io_ply_import");
  struct Layout {
    std::vector<Prop> vertex, face;
  };
  // x, y, z in other orders and types, among properties to skip (scalars and lists).
  const Layout layouts[] = {
      {{{"float", "x", ""}, {"float", "y", ""}, {"float", "z", ""}},
       {{"int", "vertex_indices", "uchar"}}},
      {{{"double", "nx", ""},
        {"double", "x", ""},
        {"uchar", "red", ""},
        {"double", "y", ""},
        {"float", "tex", "uchar"},
        {"double", "z", ""}},
       {{"uchar", "flags", ""}, {"uint", "vertex_indices", "ushort"}, {"float", "uv", "int"}}},
      {{{"short", "z", ""}, {"char", "y", ""}, {"int", "x", ""}, {"uint", "id", ""}},
       {{"ushort", "vertex_index", "uint"}, {"double", "quality", ""}}},
  };
  for (size_t l = 0; l < std::size(layouts); ++l) {
    Elem vertex{"vertex", layouts[l].vertex, {}}, face{"face", layouts[l].face, {}};
    for (size_t v = 0; v < 8; ++v) {
      std::vector<double> item;
      for (const Prop& p : vertex.props) {
        if (p.name.size() == 1)
          item.push_back(kCube[v][size_t(p.name[0] - 'x')]);
        else if (!p.count.empty())
          item.insert(item.end(), {2, 0.25, 0.5});
        else
          item.push_back(7);
      }
      vertex.items.push_back(item);
    }
    for (const auto& q : kQuads) {
      std::vector<double> item;
      for (const Prop& p : face.props) {
        if (p.name.rfind("vertex_ind", 0) == 0)
          item.insert(item.end(), {4, double(q[0]), double(q[1]), double(q[2]), double(q[3])});
        else if (!p.count.empty())
          item.insert(item.end(), {1, 0.5});
        else
          item.push_back(3);
      }
      face.items.push_back(item);
    }
    const Elem edge{"edge", {{"int", "vertex1", ""}, {"int", "vertex2", ""}}, {{0, 1}, {1, 2}}};
    for (const Format f : {Format::kAscii, Format::kLittle, Format::kBig}) {
      const std::string what = "layout " + std::to_string(l) + " format " + std::to_string(int(f));
      io::ImportStats stats;
      expect_cube(
          io::load_mesh(write_text(dir.file("cube.ply"), ply(f, {vertex, edge, face})), &stats),
          what);
      EXPECT_EQ(stats.triangles, 12u) << what;
      // The faces may come before the vertices.
      expect_cube(io::load_mesh(write_text(dir.file("cube.ply"), ply(f, {face, vertex}))), what);
    }
  }
}

// The same bunny as OFF, ASCII PLY and binary PLY: the same mesh, float for float, so the same
// voxels.
TEST(PlyImport, BunnyAsPlyIsTheSameMeshAsItsOff) {
  ScratchDir dir("io_ply_import");
  const Mesh off = io::load_mesh(test::testdata_path("bunny00.off"));
  Elem vertex{"vertex", {{"float", "x", ""}, {"float", "y", ""}, {"float", "z", ""}}, {}};
  for (size_t v = 0; v < off.vertex_count(); ++v)
    vertex.items.push_back(
        {off.positions[3 * v], off.positions[3 * v + 1], off.positions[3 * v + 2]});
  Elem face{"face", {{"uint", "vertex_indices", "uchar"}}, {}};
  for (size_t t = 0; t < off.triangle_count(); ++t)
    face.items.push_back({3, double(off.triangles[3 * t]), double(off.triangles[3 * t + 1]),
                          double(off.triangles[3 * t + 2])});
  for (const Format f : {Format::kAscii, Format::kLittle, Format::kBig}) {
    const Mesh m = io::load_mesh(write_text(dir.file("bunny.ply"), ply(f, {vertex, face})));
    EXPECT_TRUE(m.positions == off.positions) << int(f);
    EXPECT_TRUE(m.triangles == off.triangles) << int(f);
  }
}

// The parallel path of binary triangle files (extra scalar properties and elements skipped by
// their size) gives the mesh the general path gives the same file as ASCII, in both byte orders,
// at every thread count; a quad among the triangles (the general path then) too.
TEST(PlyImport, BinaryTriangleFilesEqualTheirAsciiTwinsWithExtraPropertiesAndElements) {
  ScratchDir dir("io_ply_import");
  const Mesh off = io::load_mesh(test::testdata_path("bunny00.off"));
  Elem vertex{"vertex",
              {{"uchar", "flags", ""},
               {"double", "x", ""},
               {"float", "nx", ""},
               {"float", "y", ""},
               {"double", "z", ""}},
              {}};
  for (size_t v = 0; v < off.vertex_count(); ++v)
    vertex.items.push_back({double(v % 7), off.positions[3 * v], 0.5, off.positions[3 * v + 1],
                            off.positions[3 * v + 2]});
  const Elem before{"camera", {{"float", "a", ""}, {"short", "b", ""}}, {{1, 2}, {3, 4}}};
  const Elem after{"edge", {{"int", "v1", ""}, {"int", "v2", ""}}, {{0, 1}}};
  for (const bool with_quad : {false, true}) {
    Elem face{"face", {{"int", "vertex_indices", "short"}}, {}};
    for (size_t t = 0; t < off.triangle_count(); ++t)
      face.items.push_back({3, double(off.triangles[3 * t]), double(off.triangles[3 * t + 1]),
                            double(off.triangles[3 * t + 2])});
    if (with_quad) face.items.push_back({4, 0, 1, 2, 3});
    const Mesh ascii = io::load_mesh(
        write_text(dir.file("a.ply"), ply(Format::kAscii, {before, vertex, face, after})));
    ASSERT_EQ(ascii.triangle_count(), off.triangle_count() + (with_quad ? 2 : 0));
    for (const Format f : {Format::kLittle, Format::kBig})
      for (const int threads : {2, 1}) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
        const Mesh m =
            io::load_mesh(write_text(dir.file("b.ply"), ply(f, {before, vertex, face, after})));
        EXPECT_TRUE(m.positions == ascii.positions) << int(f) << " " << with_quad;
        EXPECT_TRUE(m.triangles == ascii.triangles) << int(f) << " " << with_quad;
      }
  }
  // A trailing element cut short is refused as before (the general pass's message).
  Elem face{"face", {{"int", "vertex_indices", "uchar"}}, {{3, 0, 1, 2}}};
  std::string text = ply(Format::kLittle, {vertex, face, after});
  text.resize(text.size() - 4);
  EXPECT_NE(load_error(write_text(dir.file("c.ply"), text)).find("edge"), std::string::npos);
}

// Counts the file cannot hold are refused from the header, before anything is allocated.
TEST(PlyImport, CountsBeyondTheBytesPresentAreRefusedBeforeAllocating) {
  ScratchDir dir("io_ply_import");
  const Elem one_vertex{
      "vertex", {{"float", "x", ""}, {"float", "y", ""}, {"float", "z", ""}}, {{0, 0, 0}}};
  for (const Format f : {Format::kAscii, Format::kLittle, Format::kBig}) {
    std::string text = ply(f, {one_vertex});
    for (const char* count : {"100000000", "4000000000", "18446744073709551615"}) {
      std::string lie = text;
      lie.replace(lie.find("element vertex 1"), 16, std::string("element vertex ") + count);
      const std::string e = load_error(write_text(dir.file("lie.ply"), lie));
      EXPECT_NE(e.find("vert"), std::string::npos) << e;
      EXPECT_TRUE(e.find("do not fit") != std::string::npos ||
                  e.find("exceed the 2^32-1") != std::string::npos)
          << e;
    }
    // A face element claiming millions of faces after the vertices.
    const std::string faces =
        ply(f, {one_vertex, {"face", {{"int", "vertex_indices", "uchar"}}, {{3, 0, 0, 0}}}});
    std::string lie = faces;
    lie.replace(lie.find("element face 1"), 14, "element face 50000000");
    const std::string e = load_error(write_text(dir.file("lie.ply"), lie));
    EXPECT_NE(e.find("50000000 'face' elements"), std::string::npos) << e;
  }
  EXPECT_NE(load_error(write_text(dir.file("big.ply"),
                                  "ply\nformat ascii 1.0\nelement vertex "
                                  "99999999999999999999\nend_header\n"))
                .find("element NAME COUNT"),
            std::string::npos);
}

TEST(PlyImport, AsciiItemsHoldExactlyTheirDeclaredValues) {
  ScratchDir dir("io_ply_import");
  const std::string head =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n";
  std::string e = load_error(write_text(dir.file("a.ply"), head + "255 0 1 2\n"));
  EXPECT_NE(e.find("a.ply:13: element 'face' 0: the line ends before its vertex_indices"),
            std::string::npos)
      << e;
  e = load_error(write_text(dir.file("a.ply"), head + "3 0 1 2 2\n"));
  EXPECT_NE(e.find("a.ply:13: element 'face' 0: the line holds 5 values"), std::string::npos) << e;
  e = load_error(write_text(dir.file("a.ply"), head + "300 0 1 2\n"));
  EXPECT_NE(e.find("'300' is not an integer of its type"), std::string::npos) << e;
  e = load_error(write_text(dir.file("a.ply"), head + "3 0 1 2.5\n"));
  EXPECT_NE(e.find("'2.5' is not an integer of its type"), std::string::npos) << e;
  e = load_error(write_text(dir.file("a.ply"), head + "3 0 1 -1\n"));
  EXPECT_NE(e.find("index -1 is not below the 3 vertices"), std::string::npos) << e;
  e = load_error(write_text(dir.file("a.ply"), head + "3 0 1 3\n"));
  EXPECT_NE(e.find("index 3 is not below the 3 vertices"), std::string::npos) << e;
  e = load_error(write_text(dir.file("a.ply"), head));
  EXPECT_NE(e.find("the header's 1 'face' elements (at least 2 bytes each) do not fit in the 0 "
                   "bytes left"),
            std::string::npos)
      << e;
  e = load_error(write_text(dir.file("a.ply"), head + "\n\n\n"));  // room for it, but no face
  EXPECT_NE(e.find("element 'face' 0: the file ends before it"), std::string::npos) << e;
  std::string bad_vertex = head;
  bad_vertex.replace(bad_vertex.find("1 0 0\n"), 6, "1 nan 0\n");
  e = load_error(write_text(dir.file("a.ply"), bad_vertex + "3 0 1 2\n"));
  EXPECT_NE(e.find("a.ply:11: element 'vertex' 1: y nan is not a finite float"), std::string::npos)
      << e;
  bad_vertex = head;
  bad_vertex.replace(bad_vertex.find("1 0 0\n"), 6, "1 1e39 0\n");
  e = load_error(write_text(dir.file("a.ply"), bad_vertex + "3 0 1 2\n"));
  EXPECT_NE(e.find("y '1e39' is not a number of its type"), std::string::npos) << e;
  EXPECT_EQ(io::load_mesh(write_text(dir.file("a.ply"), head + "3 0 1 2\n")).triangle_count(), 1u);
}

TEST(PlyImport, BinaryListsIndicesAndTruncationAreChecked) {
  ScratchDir dir("io_ply_import");
  const Elem vertex{"vertex",
                    {{"float", "x", ""}, {"float", "y", ""}, {"float", "z", ""}},
                    {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}};
  const auto face = [](const std::string& count, const std::string& type,
                       std::vector<double> item) {
    return Elem{"face", {{type, "vertex_indices", count}}, {std::move(item)}};
  };
  for (const Format f : {Format::kLittle, Format::kBig}) {
    // Byte offsets are of the file: the body starts after the header.
    const std::string negative = ply(f, {vertex, face("uchar", "int", {3, 0, 1, -2})});
    const size_t body = negative.find("end_header\n") + 11;
    std::string e = load_error(write_text(dir.file("b.ply"), negative));
    EXPECT_NE(e.find("element 'face' 0 (byte offset " + std::to_string(body + 36) +
                     "): index -2 is not below the 3 vertices"),
              std::string::npos)
        << e;
    e = load_error(write_text(dir.file("b.ply"), ply(f, {vertex, face("char", "int", {-1})})));
    EXPECT_NE(e.find("a negative vertex_indices length"), std::string::npos) << e;
    e = load_error(
        write_text(dir.file("b.ply"), ply(f, {vertex, face("uint", "uint", {3, 0, 1, 7})})));
    EXPECT_NE(e.find("index 7 is not below the 3 vertices"), std::string::npos) << e;
    // A list claiming 255 indices where the file holds 3.
    std::string text = ply(f, {vertex, face("uchar", "int", {3, 0, 1, 2})});
    text[text.size() - 13] = char(255);
    e = load_error(write_text(dir.file("b.ply"), text));
    EXPECT_NE(e.find("the file ends inside its vertex_indices"), std::string::npos) << e;
    text = ply(f, {vertex, face("uchar", "int", {3, 0, 1, 2})});
    text.resize(text.size() - 20);  // the counts no longer fit: refused from the header
    e = load_error(write_text(dir.file("b.ply"), text));
    EXPECT_NE(
        e.find("the header's 3 'vertex' elements (at least 12 bytes each) do not fit in the 29 "
               "bytes left"),
        std::string::npos)
        << e;
    e = load_error(
        write_text(dir.file("b.ply"), ply(f, {vertex, face("uchar", "float", {3, 0, 1, 2})})));
    EXPECT_NE(e.find("no integer list property 'vertex_indices'"), std::string::npos) << e;
    Elem huge = vertex;
    huge.props = {{"double", "x", ""}, {"double", "y", ""}, {"double", "z", ""}};
    huge.items[1][0] = 1e300;
    e = load_error(
        write_text(dir.file("b.ply"), ply(f, {huge, face("uchar", "int", {3, 0, 1, 2})})));
    EXPECT_NE(e.find("element 'vertex' 1 ("), std::string::npos) << e;
    EXPECT_NE(e.find("): x "), std::string::npos) << e;
    EXPECT_NE(e.find("is not a finite float"), std::string::npos) << e;
  }
}

TEST(PlyImport, MalformedHeadersNameTheLine) {
  ScratchDir dir("io_ply_import");
  const struct {
    std::string text, expect;
  } bad[] = {
      {"plx\n", "b.ply:1: PLY header: not a PLY file"},
      {"ply\nformat ascii 1.0\nelement vertex 0\n", "the file ends before 'end_header'"},
      {"ply\nformat ascii 2.0\nend_header\n", "b.ply:2: PLY header: expected 'format"},
      {"ply\nformat binary_middle_endian 1.0\nend_header\n", "unknown format"},
      {"ply\nelement vertex 1\nend_header\n0 0 0\n", "no 'format' line"},
      {"ply\nformat ascii 1.0\nproperty float x\nend_header\n", "a property before any element"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty real x\nend_header\n",
       "b.ply:4: PLY header: unknown property type 'real'"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty list float int x\nend_header\n",
       "length type must be an integer"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n"
       "0 0\n",
       "element 'vertex' has no scalar property 'z'"},
      {"ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int "
       "vertex_indices\nend_header\n",
       "no 'vertex' element"},
      {"ply\nformat ascii 1.0\nbogus line\nend_header\n", "b.ply:3: PLY header: unknown header"},
  };
  for (const auto& b : bad) {
    const std::string e = load_error(write_text(dir.file("b.ply"), b.text));
    EXPECT_NE(e.find(b.expect), std::string::npos) << b.text << "\n  -> " << e;
  }
}

}  // namespace
}  // namespace topovox
