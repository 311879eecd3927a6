// Tests of the fast glTF/GLB reader (core/io/src/gltf_*.cpp): on every glTF of Debian's
// assimp-testmodels it accepts, the same triangles, UVs, colours and materials as the Assimp path
// of import_mesh; the files it declines or refuses listed with the reason, the malformed ones an
// error, never a crash; generated hostile GLBs refused naming the JSON field before anything is
// allocated from their counts; generated valid ones equal to an independent decoding; and
// `voxelize --attributes color` giving the same voxels and colours through both readers.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <unordered_map>
#include <vector>

#include "gltf_reader.h"
#include "support/run_cli.h"
#include "support/scratch_dir.h"
#include "support/test_meshes.h"
#include "support/voxelize_helpers.h"
#include "topovox/io/mesh_io.h"
#include "topovox/io/texture_io.h"

namespace topovox {
namespace {

using nlohmann::json;
using test::ScratchDir;

const std::string kGltfModels = "/usr/share/assimp/models/glTF2";

#define REQUIRE_MODELS()                                             \
  if (!std::filesystem::exists(kGltfModels))                         \
  GTEST_SKIP() << kGltfModels                                        \
               << " is missing: install Debian's assimp-testmodels " \
                  "(scripts/install-deps.sh)"

std::vector<std::string> gltf_files() {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(kGltfModels)) {
    const std::string ext = e.path().extension().string();
    if (e.is_regular_file() && (ext == ".gltf" || ext == ".glb")) out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// --- one triangle with everything import_mesh gives it, and the comparison of two imports ----

struct Corner {
  std::array<double, 3> p;
  std::array<float, 2> uv;
  std::array<float, 4> color;
};
struct Triangle {
  std::array<Corner, 3> c;
  const Material* material;
};

std::vector<Triangle> triangles_of(const io::MeshImport& in) {
  const Mesh& m = in.mesh;
  std::vector<Triangle> out(m.triangle_count());
  for (size_t t = 0; t < out.size(); ++t) {
    const uint32_t k = m.face_materials.empty() ? m.material : m.face_materials[t];
    out[t].material = k < in.materials.size() ? &in.materials[k] : nullptr;
    for (size_t j = 0; j < 3; ++j) {
      const uint32_t v = m.triangles[3 * t + j];
      Corner& c = out[t].c[j];
      c.p = {m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]};
      c.uv = m.uvs.empty() ? std::array<float, 2>{0, 0}
                           : std::array<float, 2>{m.uvs[2 * v], m.uvs[2 * v + 1]};
      c.color = m.colors.empty() ? std::array<float, 4>{1, 1, 1, 1}
                                 : std::array<float, 4>{m.colors[4 * v], m.colors[4 * v + 1],
                                                        m.colors[4 * v + 2], m.colors[4 * v + 3]};
    }
  }
  return out;
}

bool near(double a, double b, double tolerance) {
  return std::abs(a - b) <= tolerance;
}

bool same_material(const Material* a, const Material* b) {
  if (!a || !b) return a == b;
  if (a->name != b->name || a->texture_path != b->texture_path) return false;
  if (bool(a->base_color_texture) != bool(b->base_color_texture)) return false;
  for (size_t k = 0; k < 4; ++k)
    if (!near(a->base_color[k], b->base_color[k], 1e-6)) return false;
  for (size_t k = 0; k < 6; ++k)
    if (!near(a->uv_transform[k], b->uv_transform[k], 1e-5)) return false;
  return true;
}

// Triangle a with its corners rotated by `r` (orientation kept) equals b within `tolerance` in
// position, 1e-6 in UV and colour, with the same material.
bool same_triangle(const Triangle& a, const Triangle& b, size_t r, double tolerance) {
  for (size_t j = 0; j < 3; ++j) {
    const Corner& x = a.c[(j + r) % 3];
    const Corner& y = b.c[j];
    for (size_t k = 0; k < 3; ++k)
      if (!near(x.p[k], y.p[k], tolerance)) return false;
    for (size_t k = 0; k < 2; ++k)
      if (!near(x.uv[k], y.uv[k], 1e-6)) return false;
    for (size_t k = 0; k < 4; ++k)
      if (!near(x.color[k], y.color[k], 1e-6)) return false;
  }
  return same_material(a.material, b.material);
}

// "" when the two imports hold the same multiset of triangles (positions within 1e-5 of the
// model's size), else the first one of `ours` without a partner. Partners are looked up by the
// cell of their centroid on a grid much coarser than the tolerance, in the 27 cells around.
std::string compare_triangles(const io::MeshImport& ours, const io::MeshImport& assimp) {
  const std::vector<Triangle> a = triangles_of(ours), b = triangles_of(assimp);
  if (a.size() != b.size())
    return std::to_string(a.size()) + " triangles against Assimp's " + std::to_string(b.size());
  double size = 0;
  for (const Triangle& t : b)
    for (const Corner& c : t.c)
      for (double x : c.p) size = std::max(size, std::abs(x));
  const double tolerance = 1e-5 * std::max(size, 1e-30), cell = 1000 * tolerance;
  const auto key = [&](const Triangle& t, int dx, int dy, int dz) {
    std::array<int64_t, 3> k{};
    const int d[3] = {dx, dy, dz};
    for (size_t i = 0; i < 3; ++i)
      k[i] = int64_t(std::floor((t.c[0].p[i] + t.c[1].p[i] + t.c[2].p[i]) / 3 / cell)) + d[i];
    return (k[0] * 73856093) ^ (k[1] * 19349663) ^ (k[2] * 83492791);
  };
  std::unordered_multimap<int64_t, size_t> cells;
  for (size_t i = 0; i < b.size(); ++i) cells.emplace(key(b[i], 0, 0, 0), i);
  std::vector<bool> used(b.size(), false);
  for (size_t i = 0; i < a.size(); ++i) {
    bool found = false;
    for (int dx = -1; dx <= 1 && !found; ++dx)
      for (int dy = -1; dy <= 1 && !found; ++dy)
        for (int dz = -1; dz <= 1 && !found; ++dz) {
          const auto [first, last] = cells.equal_range(key(a[i], dx, dy, dz));
          for (auto it = first; it != last && !found; ++it)
            for (size_t r = 0; r < 3 && !found; ++r)
              if (!used[it->second] && same_triangle(a[i], b[it->second], r, tolerance)) {
                used[it->second] = true;
                found = true;
              }
        }
    if (!found) {
      const Corner& c = a[i].c[0];
      return "triangle " + std::to_string(i) + " (corner " + std::to_string(c.p[0]) + " " +
             std::to_string(c.p[1]) + " " + std::to_string(c.p[2]) + ", uv " +
             std::to_string(c.uv[0]) + " " + std::to_string(c.uv[1]) + ", material " +
             (a[i].material ? a[i].material->name : "none") + ") has no partner in Assimp's";
    }
  }
  return "";
}

// What the fast reader makes of a file: accepted, declined (to Assimp) or refused (an error).
struct Outcome {
  enum Kind { kAccepted, kDeclined, kRefused } kind;
  std::string reason;
};

Outcome read_fast(const std::string& path) {
  io::MeshImport out;
  std::string declined;
  try {
    io::TextureCache cache;
    return io::detail::read_gltf(path, true, &cache, out, &declined)
               ? Outcome{Outcome::kAccepted, ""}
               : Outcome{Outcome::kDeclined, declined};
  } catch (const Error& e) {
    return {Outcome::kRefused, e.what()};
  }
}

// import_mesh through one reader; the error's message when it throws.
std::string import_with(const std::string& path, bool assimp, io::MeshImport& out) {
  io::ImportOptions options;
  options.assimp = assimp;
  try {
    out = io::import_mesh(path, options);
    return "";
  } catch (const Error& e) {
    return std::string("error: ") + e.what();
  }
}

TEST(GltfImport, EveryAcceptedTestModelGivesAssimpsTrianglesAttributesAndMaterials) {
  REQUIRE_MODELS();
  size_t compared = 0, refused_alike = 0;
  std::string listing;
  for (const std::string& path : gltf_files()) {
    const std::string name = path.substr(kGltfModels.size() + 1);
    // Under the sanitizers the 1.8 MB engine (Assimp's read of it alone takes seconds there) is
    // left to the Release run; its smaller files reach the same code.
    if (test::kSanitizedBuild && std::filesystem::file_size(path) > (1u << 20)) continue;
    const Outcome fast = read_fast(path);
    if (fast.kind != Outcome::kAccepted) {
      listing += "  " + name + (fast.kind == Outcome::kDeclined ? ": declined: " : ": refused: ") +
                 fast.reason + "\n";
      continue;
    }
    io::MeshImport ours, assimp;
    const std::string our_error = import_with(path, false, ours);
    const std::string assimp_error = import_with(path, true, assimp);
    if (!assimp_error.empty()) {
      listing += "  " + name + ": accepted, Assimp " + assimp_error + "\n";
      // Refused after either reader (no triangles, NaN): by the same check of import_mesh.
      if (assimp_error.find("cannot import") == std::string::npos &&
          assimp_error.find("has no meshes") == std::string::npos) {
        EXPECT_EQ(our_error, assimp_error) << name;
        ++refused_alike;
      }
      continue;
    }
    ASSERT_EQ(our_error, "") << name;
    EXPECT_EQ(compare_triangles(ours, assimp), "") << name;
    EXPECT_EQ(ours.mesh.uvs.empty(), assimp.mesh.uvs.empty()) << name;
    EXPECT_EQ(ours.stats.triangles, assimp.stats.triangles) << name;
    EXPECT_EQ(ours.stats.skipped_primitives, assimp.stats.skipped_primitives) << name;
    // The same materials, ours in the file's order (Assimp's in the order meshes name them).
    EXPECT_EQ(ours.materials.size(), assimp.materials.size()) << name;
    for (const Material& m : assimp.materials)
      EXPECT_TRUE(std::any_of(ours.materials.begin(), ours.materials.end(),
                              [&](const Material& x) { return same_material(&x, &m); }))
          << name << ": " << m.name;
    EXPECT_EQ(ours.warnings, assimp.warnings) << name;
    ++compared;
  }
  std::cout << "glTF models compared with Assimp: " << compared << ", refused alike (no "
            << "triangles, not finite): " << refused_alike << "; the others:\n"
            << listing;
  RecordProperty("compared", int(compared));
  // Debian 12's assimp-testmodels: 20 compared (the boxes, the engine, the clear-coat spheres,
  // the texture transforms, the strip and fan modes, ...), 8 point/line files and the box with
  // infinities refused alike.
  EXPECT_GE(compared, test::kSanitizedBuild ? 19u : 20u) << listing;
  EXPECT_GE(refused_alike, 9u) << listing;
}

// The malformed files of the folder: the reader that reads them (ours, else Assimp's) gives
// import_mesh an Error naming the file; nothing else escapes and nothing crashes.
TEST(GltfImport, MalformedTestModelsAreClearErrorsNamingTheFileAndField) {
  REQUIRE_MODELS();
  const std::map<std::string, std::string> expected{
      {"IndexOutOfRange/IndexOutOfRange.gltf", "accessors[0]"},
      {"IndexOutOfRange/AllIndicesOutOfRange.gltf", "accessors[0]"},
      {"MissingBin/BoxTextured.gltf", "buffers[0].uri"},
      {"RecursiveNodes/RecursiveNodes.gltf", "nodes[0]"},
      // Its .bin is missing too, and buffers are opened before the scene is read.
      {"SchemaFailures/sceneWrongType.gltf", "buffers[0].uri"},
      {"BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb", "not finite"},
      {"wrongTypes/badArray.gltf", "primitives"},
      {"wrongTypes/badExtension.gltf", "KHR_texture_transform"},
      {"wrongTypes/badObject.gltf", "pbrMetallicRoughness"},
      {"wrongTypes/badUint.gltf", "index"},
      {"TestNoRootNode/NoScene.gltf", "scene"},
      {"TestNoRootNode/SceneWithoutNodes.gltf", "no triangles"},
  };
  for (const auto& [name, field] : expected) {
    const std::string path = kGltfModels + "/" + name;
    if (!std::filesystem::exists(path)) continue;
    io::MeshImport out;
    const std::string error = import_with(path, false, out);
    EXPECT_NE(error.find(path), std::string::npos) << name << ": " << error;
    EXPECT_NE(error.find(field), std::string::npos) << name << ": " << error;
    std::cout << "  " << name << ": " << error << "\n";
  }
  // badNumber.gltf and badString.gltf are read: their wrong types are in fields the reader does
  // not read (normalTexture.scale, scenes[0].name). Every file of the folder, through import_mesh
  // and load_mesh: a result or an Error.
  for (const std::string& path : gltf_files()) {
    if (test::kSanitizedBuild && std::filesystem::file_size(path) > (1u << 20)) continue;
    io::MeshImport out;
    import_with(path, false, out);
    try {
      io::load_mesh(path);
    } catch (const Error&) {
    }
  }
}

// --- generated files ---------------------------------------------------------------------------

template <typename T>
void append(std::string& bytes, const std::vector<T>& values) {
  bytes.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
}

// A .glb of the JSON `text` with `bin` as its BIN chunk (both padded to 4 bytes as the format
// says).
std::string glb_of_text(std::string text, std::string bin) {
  text.append((4 - text.size() % 4) % 4, ' ');
  bin.append((4 - bin.size() % 4) % 4, '\0');
  std::string out;
  const auto u32 = [&](uint32_t v) { out.append(reinterpret_cast<const char*>(&v), 4); };
  u32(0x46546C67);
  u32(2);
  u32(uint32_t(12 + 8 + text.size() + (bin.empty() ? 0 : 8 + bin.size())));
  u32(uint32_t(text.size()));
  u32(0x4E4F534A);
  out += text;
  if (!bin.empty()) {
    u32(uint32_t(bin.size()));
    u32(0x004E4942);
    out += bin;
  }
  return out;
}

std::string glb(const json& doc, std::string bin) {
  return glb_of_text(doc.dump(), std::move(bin));
}

void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
}

// A square of two triangles: positions (4 x VEC3 float, 48 bytes) then u16 indices (12 bytes).
struct Square {
  std::string bin;
  json doc;
};

Square square() {
  Square s;
  append(s.bin, std::vector<float>{0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0});
  append(s.bin, std::vector<uint16_t>{0, 1, 2, 0, 2, 3});
  s.doc = {
      {"asset", {{"version", "2.0"}}},
      {"scene", 0},
      {"scenes", {{{"nodes", {0}}}}},
      {"nodes", {{{"mesh", 0}}}},
      {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}, {"indices", 1}}}}}}},
      {"accessors",
       {{{"bufferView", 0}, {"componentType", 5126}, {"count", 4}, {"type", "VEC3"}},
        {{"bufferView", 1}, {"componentType", 5123}, {"count", 6}, {"type", "SCALAR"}}}},
      {"bufferViews",
       {{{"buffer", 0}, {"byteLength", 48}},
        {{"buffer", 0}, {"byteOffset", 48}, {"byteLength", 12}}}},
      {"buffers", {{{"byteLength", 60}}}},
  };
  return s;
}

long peak_rss_kib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

// The error read_gltf throws for the file, "" when it reads it.
std::string refusal(const std::string& path) {
  io::MeshImport out;
  try {
    io::detail::read_gltf(path, true, nullptr, out);
    return "";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kInvalidArgument) << e.what();
    return e.what();
  }
}

TEST(GltfImport, TheGeneratedSquareReadsAsItsTwoTriangles) {
  ScratchDir dir("gltf");
  const Square s = square();
  write_file(dir.file("square.glb"), glb(s.doc, s.bin));
  const io::MeshImport in = io::import_mesh(dir.file("square.glb"));
  EXPECT_EQ(in.mesh.positions, (std::vector<float>{0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}));
  EXPECT_EQ(in.mesh.triangles, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3}));
  ASSERT_EQ(in.materials.size(), 1u);  // Assimp's default material only
  EXPECT_EQ(in.materials[0].name, "material 0");
}

// Each lie of a hostile file is refused naming the field it is in, and the reader allocates
// nothing near what the lie claims (the process's peak RSS stays where it was).
TEST(GltfImport, LyingCountsOffsetsStridesAndIndicesAreRefusedNamingTheField) {
  ScratchDir dir("gltf");
  struct Case {
    const char* name;
    void (*lie)(Square&);
    const char* field;
  };
  const Case cases[] = {
      {"count over the view", [](Square& s) { s.doc["accessors"][0]["count"] = 5; },
       "accessors[0].count"},
      {"huge count in a tiny file", [](Square& s) { s.doc["accessors"][1]["count"] = 2000000000; },
       "accessors[1].count"},
      {"count beyond any buffer",
       [](Square& s) { s.doc["accessors"][0]["count"] = uint64_t{1} << 40; }, "accessors[0].count"},
      {"accessor offset past the view",
       [](Square& s) { s.doc["accessors"][0]["byteOffset"] = 400; }, "accessors[0].byteOffset"},
      {"view offset past the buffer", [](Square& s) { s.doc["bufferViews"][1]["byteOffset"] = 56; },
       "bufferViews[1]"},
      {"view longer than the buffer",
       [](Square& s) { s.doc["bufferViews"][0]["byteLength"] = 4000000000u; }, "bufferViews[0]"},
      {"buffer longer than the BIN chunk",
       [](Square& s) {
         s.doc["buffers"][0]["byteLength"] = 4000000000u;
         s.doc["bufferViews"][0]["byteLength"] = 3999999000u;
         s.doc["accessors"][0]["count"] = 300000000;
       },
       "buffers[0].byteLength"},
      {"stride overlapping the end", [](Square& s) { s.doc["bufferViews"][0]["byteStride"] = 16; },
       "accessors[0].count"},
      {"stride below the element", [](Square& s) { s.doc["bufferViews"][0]["byteStride"] = 8; },
       "bufferViews[0].byteStride"},
      {"index out of range", [](Square& s) { s.bin[48 + 2 * 4] = 9; }, "accessors[1]"},
      {"accessor index out of range",
       [](Square& s) { s.doc["meshes"][0]["primitives"][0]["indices"] = 7; },
       "meshes[0].primitives[0].indices"},
      {"negative count", [](Square& s) { s.doc["accessors"][0]["count"] = -3; },
       "accessors[0].count"},
      {"fractional offset", [](Square& s) { s.doc["accessors"][0]["byteOffset"] = 0.5; },
       "accessors[0].byteOffset"},
      {"unknown component type", [](Square& s) { s.doc["accessors"][0]["componentType"] = 5130; },
       "accessors[0].componentType"},
      {"float indices", [](Square& s) { s.doc["accessors"][1]["componentType"] = 5126; },
       "accessors[1]"},
      {"node cycle", [](Square& s) { s.doc["nodes"][0]["children"] = {0}; }, "nodes[0]"},
      {"node with two parents",
       [](Square& s) {
         s.doc["nodes"] = {{{"children", {2}}}, {{"children", {2}}}, {{"mesh", 0}}};
         s.doc["scenes"][0]["nodes"] = {0, 1};
       },
       "nodes[2]"},
      {"mode out of range", [](Square& s) { s.doc["meshes"][0]["primitives"][0]["mode"] = 9; },
       "meshes[0].primitives[0].mode"},
      {"UVs of another count",
       [](Square& s) {
         s.doc["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"] = 2;
         s.doc["accessors"].push_back(
             {{"bufferView", 0}, {"componentType", 5126}, {"count", 3}, {"type", "VEC2"}});
       },
       "accessors[2].count"},
      {"texture of no image",
       [](Square& s) {
         s.doc["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}};
         s.doc["textures"] = {{{"source", 3}}};
         s.doc["meshes"][0]["primitives"][0]["material"] = 0;
       },
       "textures[0].source"},
  };
  for (const Case& c : cases) {
    Square s = square();
    c.lie(s);
    const std::string path = dir.file("lie.glb");
    write_file(path, glb(s.doc, s.bin));
    const long before = peak_rss_kib();
    const std::string error = refusal(path);
    EXPECT_LT(peak_rss_kib() - before, 64 * 1024) << c.name;
    EXPECT_NE(error.find(path), std::string::npos) << c.name << ": " << error;
    EXPECT_NE(error.find(c.field), std::string::npos) << c.name << ": " << error;
  }
}

// One mesh drawn by many nodes is not bounded by the file's bytes: a 3 MB file asking for 80
// copies of a million triangles (1.3 GiB of mesh) is refused before the mesh is allocated.
// The square's mesh as a million triangles (3 MB of u8 indices), the bytes in s.bin.
Square million_triangle_square() {
  Square s = square();
  constexpr uint32_t kTriangles = 1'000'000;
  s.bin.clear();
  append(s.bin, std::vector<float>{0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0});
  std::vector<uint8_t> indices(3 * kTriangles);
  for (size_t i = 0; i < indices.size(); ++i) indices[i] = uint8_t(i % 3);
  append(s.bin, indices);
  s.doc["accessors"][1] = {
      {"bufferView", 1}, {"componentType", 5121}, {"count", 3 * kTriangles}, {"type", "SCALAR"}};
  s.doc["bufferViews"][1] = {{"buffer", 0}, {"byteOffset", 48}, {"byteLength", 3 * kTriangles}};
  s.doc["buffers"][0]["byteLength"] = s.bin.size();
  return s;
}

// `count` root nodes, node n drawing mesh 0 moved by n along x.
void draw_by_nodes(json& doc, int count) {
  json nodes = json::array(), roots = json::array();
  for (int n = 0; n < count; ++n) {
    nodes.push_back({{"mesh", 0}, {"translation", {n, 0, 0}}});
    roots.push_back(n);
  }
  doc["nodes"] = nodes;
  doc["scenes"][0]["nodes"] = roots;
}

// The message of the kResourceExhausted refusal of `path` (through import_mesh, or read_gltf).
std::string size_refusal(const std::string& path, bool through_import_mesh = false) {
  io::MeshImport out;
  try {
    if (through_import_mesh)
      out = io::import_mesh(path);
    else
      io::detail::read_gltf(path, true, nullptr, out);
    ADD_FAILURE() << path << " accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kResourceExhausted) << e.what();
    return e.what();
  }
  return "";
}

TEST(GltfImport, ANodeTreeDrawingAMeshTooOftenIsRefusedBeforeAllocating) {
  ScratchDir dir("gltf");
  Square s = million_triangle_square();
  draw_by_nodes(s.doc, 80);
  const std::string path = dir.file("copies.glb");
  write_file(path, glb(s.doc, s.bin));
  const long before = peak_rss_kib();
  for (const bool through_import_mesh : {false, true}) {
    const std::string what = size_refusal(path, through_import_mesh);
    EXPECT_NE(what.find("draws 80000000 triangles"), std::string::npos) << what;
  }
  EXPECT_LT(peak_rss_kib() - before, 64 * 1024);
}

// Thousands of nodes drawing a mesh of thousands of tiny primitives (a 600 KB file drawing 9 M
// pieces), and one buffer file named by thousands of buffers (which must not lift the bound by
// counting the file once per buffer): both refused before the mesh, or any per-piece list, is
// allocated.
TEST(GltfImport, ManyTinyPrimitivesAndOneFileNamedByManyBuffersAreRefusedBeforeAllocating) {
  ScratchDir dir("gltf");
  const long before = peak_rss_kib();
  {
    Square s = square();
    json primitives = json::array();
    for (int k = 0; k < 3000; ++k)
      primitives.push_back({{"attributes", {{"POSITION", 0}}}, {"indices", 1}});
    s.doc["meshes"][0]["primitives"] = primitives;
    draw_by_nodes(s.doc, 3000);
    const std::string path = dir.file("pieces.glb");
    write_file(path, glb(s.doc, s.bin));
    const std::string what = size_refusal(path);
    EXPECT_NE(what.find("draws 18000000 triangles"), std::string::npos) << what;
  }
  {
    // 200 nodes drawing a 1 M-triangle mesh from copies.bin (3 MB): 200 M triangles, over the
    // bound of a 3 MB input; 2000 buffers naming the file must not make that 6 GB of input.
    Square s = million_triangle_square();
    write_file(dir.file("copies.bin"), s.bin);
    s.doc["buffers"] = json::array();
    for (int b = 0; b < 2000; ++b)
      s.doc["buffers"].push_back({{"uri", "copies.bin"}, {"byteLength", s.bin.size()}});
    draw_by_nodes(s.doc, 200);
    const std::string path = dir.file("buffers.gltf");
    test::write_text(path, s.doc.dump());
    size_refusal(path);
  }
  EXPECT_LT(peak_rss_kib() - before, 64 * 1024);
}

// A value of the wrong type nested as deep as the parser allows is named by its type: the message
// does not print it (printing is recursive).
TEST(GltfImport, ADeeplyNestedValueOfTheWrongTypeIsRefusedNamingItsType) {
  ScratchDir dir("gltf");
  const Square s = square();
  std::string text = s.doc.dump();
  const std::string count = "\"count\":4";
  const size_t at = text.find(count);
  ASSERT_NE(at, std::string::npos);
  constexpr size_t kDepth = 100000;
  text.replace(at, count.size(),
               "\"count\":" + std::string(kDepth, '[') + std::string(kDepth, ']'));
  const std::string path = dir.file("nested.glb");
  write_file(path, glb_of_text(text, s.bin));
  const std::string why = refusal(path);
  EXPECT_NE(why.find("accessors[0].count"), std::string::npos) << why.substr(0, 300);
  EXPECT_NE(why.find("a JSON array"), std::string::npos) << why.substr(0, 300);
}

TEST(GltfImport, BrokenGlbContainersAreRefused) {
  ScratchDir dir("gltf");
  const Square s = square();
  const std::string good = glb(s.doc, s.bin);
  const std::string path = dir.file("broken.glb");
  const auto with = [&](size_t at, uint32_t v) {
    std::string b = good;
    std::memcpy(b.data() + at, &v, 4);
    return b;
  };
  for (const auto& [name, bytes] : std::vector<std::pair<std::string, std::string>>{
           {"length over the file", with(8, uint32_t(good.size() + 1))},
           {"JSON chunk over the file", with(12, 1u << 30)},
           {"first chunk not JSON", with(16, 0x004E4942)},
           {"truncated header", good.substr(0, 14)},
           {"truncated BIN chunk", with(8, uint32_t(good.size() - 8))}}) {
    write_file(path, bytes);
    const std::string error = refusal(path);
    EXPECT_NE(error.find(path), std::string::npos) << name << ": " << error;
  }
}

TEST(GltfImport, WhatTheReaderDoesNotImplementGoesToAssimp) {
  ScratchDir dir("gltf");
  for (const auto& [name, change] : std::vector<std::pair<std::string, void (*)(Square&)>>{
           {"draco", [](Square& s) { s.doc["extensionsUsed"] = {"KHR_draco_mesh_compression"}; }},
           {"required", [](Square& s) { s.doc["extensionsRequired"] = {"EXT_unknown"}; }},
           {"sparse", [](Square& s) { s.doc["accessors"][0]["sparse"] = json::object(); }},
           {"second UV set",
            [](Square& s) {
              s.doc["materials"] = {{{"pbrMetallicRoughness",
                                      {{"baseColorTexture", {{"index", 0}, {"texCoord", 1}}}}}}};
              s.doc["textures"] = {{{"source", 0}}};
              s.doc["images"] = {{{"uri", "missing.png"}}};
            }},
           {"matrix accessor", [](Square& s) { s.doc["accessors"][0]["type"] = "MAT3"; }},
           {"quantized", [](Square& s) { s.doc["accessors"][0]["componentType"] = 5123; }},
           {"glTF 1", [](Square& s) { s.doc["asset"]["version"] = "1.0"; }}}) {
    Square s = square();
    change(s);
    const std::string path = dir.file("declined.glb");
    write_file(path, glb(s.doc, s.bin));
    io::MeshImport out;
    std::string reason;
    EXPECT_FALSE(io::detail::read_gltf(path, true, nullptr, out, &reason)) << name;
    EXPECT_FALSE(reason.empty()) << name;
  }
}

// An interleaved vertex buffer (stride 20: position, u16 normalized UV, u8 normalized RGB
// colour), u8 indices, a node tree of matrix and TRS nodes, a strip and a fan: every value
// equals the test's own decoding of the bytes, transformed here in double.
TEST(GltfImport, InterleavedNormalizedAttributesAndNodeTransformsDecodeAsTheSpecificationSays) {
  ScratchDir dir("gltf");
  const std::vector<std::array<float, 3>> p{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0.5f}};
  const std::vector<std::array<uint16_t, 2>> uv{{0, 0}, {65535, 0}, {65535, 65535}, {1000, 30000}};
  const std::vector<std::array<uint8_t, 3>> rgb{
      {255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {10, 20, 30}};
  std::string bin;
  for (size_t i = 0; i < 4; ++i) {
    append(bin, std::vector<float>(p[i].begin(), p[i].end()));
    append(bin, std::vector<uint16_t>(uv[i].begin(), uv[i].end()));
    append(bin, std::vector<uint8_t>{rgb[i][0], rgb[i][1], rgb[i][2], 0});
  }
  append(bin, std::vector<uint8_t>{0, 1, 2, 3});  // at 80: a strip and a fan over the 4 vertices
  const json prim_strip = {{"attributes", {{"POSITION", 0}, {"TEXCOORD_0", 1}, {"COLOR_0", 2}}},
                           {"indices", 3},
                           {"mode", 5},
                           {"material", 0}};
  json prim_fan = prim_strip;
  prim_fan["mode"] = 6;
  prim_fan.erase("material");
  const json doc = {
      {"asset", {{"version", "2.0"}}},
      {"scene", 0},
      {"scenes", {{{"nodes", {0}}}}},
      {"nodes",
       {{{"matrix", {2, 0, 0, 0, 0, 0, 3, 0, 0, -3, 0, 0, 10, 20, 30, 1}}, {"children", {1}}},
        {{"translation", {1, 2, 3}},
         {"rotation", {0, 0, 0.7071067811865476, 0.7071067811865476}},
         {"scale", {1, 2, 1}},
         {"mesh", 0}}}},
      {"meshes", {{{"primitives", {prim_strip, prim_fan}}}}},
      {"materials",
       {{{"name", "red"}, {"pbrMetallicRoughness", {{"baseColorFactor", {1, 0, 0, 0.5}}}}}}},
      {"accessors",
       {{{"bufferView", 0}, {"componentType", 5126}, {"count", 4}, {"type", "VEC3"}},
        {{"bufferView", 0},
         {"byteOffset", 12},
         {"componentType", 5123},
         {"normalized", true},
         {"count", 4},
         {"type", "VEC2"}},
        {{"bufferView", 0},
         {"byteOffset", 16},
         {"componentType", 5121},
         {"normalized", true},
         {"count", 4},
         {"type", "VEC3"}},
        {{"bufferView", 1}, {"componentType", 5121}, {"count", 4}, {"type", "SCALAR"}}}},
      {"bufferViews",
       {{{"buffer", 0}, {"byteLength", 80}, {"byteStride", 20}},
        {{"buffer", 0}, {"byteOffset", 80}, {"byteLength", 4}}}},
      {"buffers", {{{"byteLength", 84}}}},
  };
  write_file(dir.file("interleaved.glb"), glb(doc, bin));
  const io::MeshImport in = io::import_mesh(dir.file("interleaved.glb"));
  // World = parent matrix (column-major: x' = 2x + 10, y' = -3z + 20, z' = 3y + 30) times
  // T(1, 2, 3) R(90 degrees about z: (x, y) -> (-y, x)) S(1, 2, 1).
  const auto world = [](const std::array<float, 3>& v) {
    const double sx = v[0], sy = 2.0 * v[1], sz = v[2];
    const double rx = -sy + 1, ry = sx + 2, rz = sz + 3;
    return std::array<double, 3>{2 * rx + 10, -3 * rz + 20, 3 * ry + 30};
  };
  ASSERT_EQ(in.mesh.vertex_count(), 8u);
  for (size_t v = 0; v < 8; ++v) {
    const std::array<double, 3> want = world(p[v % 4]);
    for (size_t k = 0; k < 3; ++k) EXPECT_NEAR(in.mesh.positions[3 * v + k], want[k], 1e-5) << v;
    EXPECT_FLOAT_EQ(in.mesh.uvs[2 * v], uv[v % 4][0] / 65535.0f) << v;
    EXPECT_FLOAT_EQ(in.mesh.uvs[2 * v + 1], uv[v % 4][1] / 65535.0f) << v;
    for (size_t k = 0; k < 3; ++k)
      EXPECT_FLOAT_EQ(in.mesh.colors[4 * v + k], rgb[v % 4][k] / 255.0f);
    EXPECT_EQ(in.mesh.colors[4 * v + 3], 1.0f) << "VEC3 colours are opaque";
  }
  // The strip's second triangle keeps the winding (1, 0... as 2, 1, 3), the fan turns about 0.
  EXPECT_EQ(in.mesh.triangles, (std::vector<uint32_t>{0, 1, 2, 2, 1, 3, 4, 5, 6, 4, 6, 7}));
  EXPECT_EQ(in.mesh.face_materials, (std::vector<uint32_t>{0, 0, 1, 1}));
  ASSERT_EQ(in.materials.size(), 2u);
  EXPECT_EQ(in.materials[0].name, "red");
  EXPECT_EQ(in.materials[0].base_color, (std::array<float, 4>{1, 0, 0, 0.5f}));
  EXPECT_EQ(in.materials[1].name, "material 1");  // the default one, as Assimp appends it
}

// Every number of `j` (below `at`), as a JSON pointer.
void number_fields(const json& j, const json::json_pointer& at,
                   std::vector<json::json_pointer>& out) {
  if (j.is_number()) out.push_back(at);
  if (j.is_object())
    for (const auto& [key, value] : j.items()) number_fields(value, at / key, out);
  if (j.is_array())
    for (size_t i = 0; i < j.size(); ++i) number_fields(j[i], at / i, out);
}

// Seeded, structured corruption: one to three numbers of the document set to extremes (and
// the BIN chunk's bytes flipped now and then). Whatever the reader makes of it: a valid mesh
// or an Error, nothing else, never a crash (run under ASan in CI).
TEST(GltfImport, CorruptedNumbersAndBytesGiveAValidMeshOrAnError) {
  ScratchDir dir("gltf");
  const Square base = square();
  std::vector<json::json_pointer> fields;
  number_fields(base.doc, json::json_pointer(), fields);
  const json extremes[] = {0,
                           1,
                           -1,
                           3,
                           255,
                           65535,
                           uint64_t{1} << 31,
                           uint64_t{1} << 32,
                           uint64_t{1} << 63,
                           0.5,
                           1e300,
                           "x",
                           nullptr,
                           json::array(),
                           5126,
                           5121};
  uint64_t state = 12345;
  const auto next = [&] {
    state = state * 6364136223846793005u + 1442695040888963407u;
    return state >> 33;
  };
  const std::string path = dir.file("corrupt.glb");
  size_t read = 0, refused = 0;
  for (int round = 0; round < (test::kSanitizedBuild ? 100 : 400); ++round) {
    Square s = base;
    for (uint64_t k = 0, n = 1 + next() % 3; k < n; ++k)
      s.doc[fields[next() % fields.size()]] = extremes[next() % std::size(extremes)];
    if (next() % 4 == 0) s.bin[next() % s.bin.size()] = char(next());
    write_file(path, glb(s.doc, s.bin));
    try {
      const io::MeshImport in = io::import_mesh(path);
      EXPECT_TRUE(validate(in.mesh).ok()) << s.doc.dump();
      ++read;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      ++refused;
    }
  }
  EXPECT_GT(read, 0u);
  EXPECT_GT(refused, 0u);
}

// A .gltf whose buffer is a data: URI and whose image is a buffer view: the texture decoded
// from memory through the cache, named "<path>*0" as Assimp names embedded images.
TEST(GltfImport, DataUriBuffersAndBufferViewImagesDecodeThroughTheCache) {
  const std::string png = kGltfModels + "/BoxTextured-glTF/CesiumLogoFlat.png";
  if (!std::filesystem::exists(png)) GTEST_SKIP() << png << " is missing";
  ScratchDir dir("gltf");
  Square s = square();
  const std::string image = test::read_text(png);
  const size_t image_at = s.bin.size();
  s.bin += image;
  s.doc["bufferViews"].push_back(
      {{"buffer", 0}, {"byteOffset", image_at}, {"byteLength", image.size()}});
  s.doc["buffers"][0]["byteLength"] = s.bin.size();
  s.doc["images"] = {{{"bufferView", 2}, {"mimeType", "image/png"}}};
  s.doc["textures"] = {{{"source", 0}}};
  s.doc["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}};
  s.doc["meshes"][0]["primitives"][0]["material"] = 0;
  // The buffer as base64, written here.
  static const char* const kAlphabet =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string b64;
  for (size_t i = 0; i < s.bin.size(); i += 3) {
    const size_t left = std::min<size_t>(3, s.bin.size() - i);
    uint32_t v = uint32_t(uint8_t(s.bin[i])) << 16;
    if (left > 1) v |= uint32_t(uint8_t(s.bin[i + 1])) << 8;
    if (left > 2) v |= uint8_t(s.bin[i + 2]);
    b64 += kAlphabet[(v >> 18) & 63];
    b64 += kAlphabet[(v >> 12) & 63];
    b64 += left > 1 ? kAlphabet[(v >> 6) & 63] : '=';
    b64 += left > 2 ? kAlphabet[v & 63] : '=';
  }
  s.doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + b64;
  test::write_text(dir.file("embedded.gltf"), s.doc.dump());
  io::TextureCache cache;
  io::ImportOptions options;
  options.texture_cache = &cache;
  const io::MeshImport in = io::import_mesh(dir.file("embedded.gltf"), options);
  EXPECT_TRUE(in.warnings.empty()) << in.warnings[0];
  EXPECT_EQ(in.mesh.triangle_count(), 2u);
  ASSERT_GE(in.materials.size(), 1u);
  EXPECT_EQ(in.materials[0].texture_path, dir.file("embedded.gltf") + "*0");
  ASSERT_TRUE(in.materials[0].base_color_texture);
  EXPECT_EQ(cache.bytes(), in.materials[0].base_color_texture->bytes());
  // The same image through a budget too small for it: a warning, the base colour kept.
  io::ImportOptions small;
  small.texture_budget = 1024;
  const io::MeshImport refused = io::import_mesh(dir.file("embedded.gltf"), small);
  EXPECT_FALSE(refused.materials[0].base_color_texture);
  EXPECT_EQ(refused.warnings.size(), 1u);
}

// File URIs are RFC 3986: "%XX" escapes name the file with that byte ("my%20box.bin" is
// "my box.bin", "tex%231.png" is "tex#1.png"); a '%' that starts no escape is kept, and a name
// that only exists as written (an exporter that did not escape its '%') is read as written.
TEST(GltfImport, PercentEscapedFileUrisNameTheFilesTheyEscape) {
  const std::string png = kGltfModels + "/BoxTextured-glTF/CesiumLogoFlat.png";
  if (!std::filesystem::exists(png)) GTEST_SKIP() << png << " is missing";
  ScratchDir dir("gltf");
  const Square s = square();
  io::TextureCache cache;
  io::ImportOptions options;
  options.texture_cache = &cache;
  struct Case {
    std::string bin_uri, bin_file, image_uri, image_file;
  };
  for (const Case& c : {Case{"my%20box.bin", "my box.bin", "tex%231.png", "tex#1.png"},
                        Case{"100%.bin", "100%.bin", "50%zz.png", "50%zz.png"},
                        Case{"a%41.bin", "a%41.bin", "b%2542.png", "b%42.png"}}) {
    write_file(dir.file(c.bin_file), s.bin);
    std::filesystem::copy_file(png, dir.file(c.image_file),
                               std::filesystem::copy_options::overwrite_existing);
    json doc = s.doc;
    doc["buffers"][0]["uri"] = c.bin_uri;
    doc["images"] = {{{"uri", c.image_uri}}};
    doc["textures"] = {{{"source", 0}}};
    doc["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}};
    doc["meshes"][0]["primitives"][0]["material"] = 0;
    test::write_text(dir.file("escaped.gltf"), doc.dump());
    const io::MeshImport in = io::import_mesh(dir.file("escaped.gltf"), options);
    EXPECT_EQ(in.mesh.triangle_count(), 2u) << c.bin_uri;
    ASSERT_GE(in.materials.size(), 1u);
    EXPECT_EQ(in.materials[0].texture_path, dir.file(c.image_file)) << c.image_uri;
    EXPECT_TRUE(in.materials[0].base_color_texture) << c.image_uri;
    EXPECT_TRUE(in.warnings.empty()) << in.warnings[0];
    std::filesystem::remove(dir.file(c.bin_file));
  }
  // An escape naming a file that is not there is refused naming the field, as any missing file;
  // so is "%00", which must not cut the name short at "box.bin".
  write_file(dir.file("box.bin"), s.bin);
  for (const char* uri : {"gone%20away.bin", "box.bin%00x"}) {
    json doc = s.doc;
    doc["buffers"][0]["uri"] = uri;
    test::write_text(dir.file("missing.gltf"), doc.dump());
    EXPECT_NE(refusal(dir.file("missing.gltf")).find("buffers[0].uri"), std::string::npos) << uri;
  }
}

// `topovox voxelize --attributes color` on the textured boxes: the .ijk (voxels and their RGBA)
// is byte for byte the same through our reader and through Assimp (TOPOVOX_ASSIMP=1).
TEST(GltfImport, VoxelizeWithColoursGivesTheSameVoxelsAndColoursThroughBothReaders) {
  REQUIRE_MODELS();
  if (!std::filesystem::exists(TOPOVOX_CLI)) GTEST_SKIP() << TOPOVOX_CLI << " is not built";
  // Two CLI runs per model, each loading the image module: seconds under the sanitizers, where
  // the in-process tests above already reach the reader's code.
  if (test::kSanitizedBuild) GTEST_SKIP() << "left to the Release build";
  ScratchDir dir("gltf");
  size_t compared = 0;
  for (const std::string name :
       {"BoxTextured-glTF-Binary/BoxTextured.glb", "textureTransform/TextureTransformTest.gltf"}) {
    const std::string model = kGltfModels + "/" + name;
    if (!std::filesystem::exists(model)) continue;
    const std::string args = "voxelize " + model + " -r 48 -q --attributes color -o ";
    const auto ours = test::topovox(args + dir.file("ours.ijk"));
    const auto assimp = test::shell("TOPOVOX_ASSIMP=1 " + std::string(TOPOVOX_CLI) + " " + args +
                                    dir.file("assimp.ijk"));
    ASSERT_EQ(ours.code, 0) << name << ": " << ours.output;
    ASSERT_EQ(assimp.code, 0) << name << ": " << assimp.output;
    const std::string a = test::read_text(dir.file("ours.ijk"));
    EXPECT_GT(std::count(a.begin(), a.end(), '\n'), 100) << name;
    EXPECT_TRUE(a == test::read_text(dir.file("assimp.ijk"))) << name;
    ++compared;
  }
  EXPECT_GE(compared, 2u);
}

}  // namespace
}  // namespace topovox
