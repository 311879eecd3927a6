// Tests of the fast OBJ and STL readers (core/io/src/obj_parse.cpp, obj_mtl.cpp, stl_parse.cpp):
// on every OBJ and STL of Debian's assimp-testmodels and on generated files, the same triangles,
// texture coordinates and materials as Assimp (read here directly, as the reference), the same
// mesh across chunk boundaries, every malformed statement refused naming its line, free-form
// OBJ files left to Assimp, and concave polygons covered exactly by their triangles.
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <gtest/gtest.h>

#include <tbb/global_control.h>
#include <algorithm>
#include <array>
#include <assimp/Importer.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "support/scratch_dir.h"
#include "support/test_meshes.h"
#include "topovox/io/mesh_io.h"
#include "topovox/voxelize.h"

namespace topovox {
namespace {

using test::ScratchDir;
using test::write_text;

const std::string kObjModels = "/usr/share/assimp/models/OBJ";

// One triangle as both readers give it: its corners' positions and texture coordinates (v down;
// NaN where the reference has none) and its material, rotated so that the smallest corner comes
// first (orientation kept).
struct Triangle {
  std::array<std::array<float, 5>, 3> corners;
  std::string material;
  auto key() const { return std::tie(corners, material); }
  bool operator<(const Triangle& o) const { return key() < o.key(); }
};

Triangle canonical(std::array<std::array<float, 5>, 3> c, std::string material) {
  const size_t first = size_t(std::min_element(c.begin(), c.end()) - c.begin());
  std::rotate(c.begin(), c.begin() + long(first), c.end());
  return {c, std::move(material)};
}

void PrintTo(const Triangle& t, std::ostream* os) {
  *os << "{" << t.material;
  for (const auto& c : t.corners)
    *os << " (" << c[0] << " " << c[1] << " " << c[2] << " uv " << c[3] << " " << c[4] << ")";
  *os << "}";
}

struct MaterialSummary {
  std::string name;
  std::array<float, 4> color;
  std::string texture_file;  // the file name of the diffuse texture, '\' read as '/'
  bool operator==(const MaterialSummary&) const = default;
};

void PrintTo(const MaterialSummary& m, std::ostream* os) {
  *os << "{'" << m.name << "' " << m.color[0] << " " << m.color[1] << " " << m.color[2] << " "
      << m.color[3] << " '" << m.texture_file << "'}";
}

std::string file_name(std::string path) {
  std::replace(path.begin(), path.end(), '\\', '/');
  return std::filesystem::path(path).filename().string();
}

struct Soup {
  std::vector<Triangle> triangles;  // sorted
  std::vector<MaterialSummary> materials;
  bool uvs = false;
};

// The reference: Assimp with the steps topovox used for OBJ before (triangulation, node
// transforms baked in); empty if Assimp cannot read the file.
std::optional<Soup> assimp_soup(const std::string& path) {
  Assimp::Importer importer;
  const aiScene* scene =
      importer.ReadFile(path, aiProcess_Triangulate | aiProcess_PreTransformVertices);
  if (!scene || scene->mNumMeshes == 0) return std::nullopt;
  Soup s;
  for (unsigned i = 0; i < scene->mNumMaterials; ++i) {
    const aiMaterial& m = *scene->mMaterials[i];
    aiString name, texture;
    aiColor4D c(1, 1, 1, 1);
    float opacity = 1;
    m.Get(AI_MATKEY_NAME, name);
    m.Get(AI_MATKEY_COLOR_DIFFUSE, c);
    m.Get(AI_MATKEY_OPACITY, opacity);
    std::string file;
    if (m.GetTexture(aiTextureType_DIFFUSE, 0, &texture) == AI_SUCCESS)
      file = file_name(texture.C_Str());
    s.materials.push_back({name.C_Str(), {c.r, c.g, c.b, opacity}, file});
  }
  for (unsigned k = 0; k < scene->mNumMeshes; ++k) {
    const aiMesh& mesh = *scene->mMeshes[k];
    s.uvs = s.uvs || mesh.HasTextureCoords(0);
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      if (mesh.mFaces[f].mNumIndices != 3) continue;
      std::array<std::array<float, 5>, 3> c;
      for (int j = 0; j < 3; ++j) {
        const unsigned v = mesh.mFaces[f].mIndices[j];
        const aiVector3D p = mesh.mVertices[v];
        const bool uv = mesh.HasTextureCoords(0);
        c[size_t(j)] = {p.x, p.y, p.z, uv ? mesh.mTextureCoords[0][v].x : NAN,
                        uv ? 1.0f - mesh.mTextureCoords[0][v].y : NAN};
      }
      s.triangles.push_back(canonical(c, s.materials.at(mesh.mMaterialIndex).name));
    }
  }
  std::sort(s.triangles.begin(), s.triangles.end());
  return s;
}

// The fast reader's result in the same form; texture coordinates only where `reference_uvs`
// says the reference has them (a corner without vt is Assimp's don't-care).
Soup topovox_soup(const io::MeshImport& in, const Soup& reference) {
  Soup s;
  for (const Material& m : in.materials)
    s.materials.push_back(
        {m.name, m.base_color, m.texture_path.empty() ? "" : file_name(m.texture_path)});
  s.uvs = !in.mesh.uvs.empty();
  for (size_t t = 0; t < in.mesh.triangle_count(); ++t) {
    std::array<std::array<float, 5>, 3> c;
    for (size_t j = 0; j < 3; ++j) {
      const size_t v = in.mesh.triangles[3 * t + j];
      c[j] = {in.mesh.positions[3 * v], in.mesh.positions[3 * v + 1], in.mesh.positions[3 * v + 2],
              s.uvs ? in.mesh.uvs[2 * v] : NAN, s.uvs ? in.mesh.uvs[2 * v + 1] : NAN};
    }
    const uint32_t k =
        in.mesh.face_materials.empty() ? in.mesh.material : in.mesh.face_materials[t];
    s.triangles.push_back(canonical(c, s.materials.at(k).name));
  }
  // Where the reference has no texture coordinates for a triangle, neither is compared: ours are
  // erased for the triangles whose corners and material are those of such a reference triangle.
  std::vector<Triangle> bare_reference;
  for (const Triangle& r : reference.triangles)
    if (std::isnan(r.corners[0][3])) bare_reference.push_back(r);
  const auto bare_less = [](const Triangle& a, const Triangle& b) {
    const auto positions = [](const Triangle& t) {
      return std::tuple(t.material, t.corners[0][0], t.corners[0][1], t.corners[0][2],
                        t.corners[1][0], t.corners[1][1], t.corners[1][2], t.corners[2][0],
                        t.corners[2][1], t.corners[2][2]);
    };
    return positions(a) < positions(b);
  };
  std::sort(bare_reference.begin(), bare_reference.end(), bare_less);
  if (s.uvs && !bare_reference.empty())
    for (Triangle& t : s.triangles) {
      Triangle bare = t;
      for (auto& corner : bare.corners) corner[3] = corner[4] = NAN;
      bare = canonical(bare.corners, bare.material);
      if (std::binary_search(bare_reference.begin(), bare_reference.end(), bare, bare_less))
        t = bare;
    }
  std::sort(s.triangles.begin(), s.triangles.end());
  return s;
}

// Equal within a float's rounding (Assimp's fast_atof is not correctly rounded, from_chars is),
// NaN == NaN for the corners' absent texture coordinates.
bool same_corners(const Triangle& a, const Triangle& b) {
  if (a.material != b.material) return false;
  for (size_t j = 0; j < 3; ++j)
    for (size_t k = 0; k < 5; ++k) {
      const float x = a.corners[j][k], y = b.corners[j][k];
      if (!(std::fabs(x - y) <= 1e-6f * std::max(1.0f, std::fabs(x)) ||
            (std::isnan(x) && std::isnan(y))))
        return false;
    }
  return true;
}

// The triangles of `ours` without a match in `reference` (both sorted; a match is searched near
// the same rank, since rounding can swap neighbours), and the number of them.
size_t unmatched(const std::vector<Triangle>& ours, const std::vector<Triangle>& reference) {
  std::vector<bool> used(reference.size(), false);
  size_t missing = 0;
  for (size_t t = 0; t < ours.size(); ++t) {
    bool found = false;
    const size_t lo = t < 16 ? 0 : t - 16, hi = std::min(reference.size(), t + 17);
    for (size_t r = lo; r < hi && !found; ++r)
      if (!used[r] && same_corners(ours[t], reference[r])) used[r] = found = true;
    if (!found && missing++ < 3)
      ADD_FAILURE() << "no match in Assimp's triangles for " << ::testing::PrintToString(ours[t]);
  }
  return missing;
}

// True if every face of the file has at most 4 corners: Assimp splits those as the reader does
// (both clip ears of concave larger polygons, not necessarily the same ones).
bool at_most_quads(const std::string& path) {
  const std::string text = test::read_text(path);
  size_t at = 0;
  while (at < text.size()) {
    size_t nl = text.find('\n', at);
    if (nl == std::string::npos) nl = text.size();
    const std::string line = text.substr(at, nl - at);
    at = nl + 1;
    if (!line.starts_with("f ")) continue;
    std::istringstream words(line.substr(2));
    size_t n = 0;
    for (std::string w; words >> w;) ++n;
    if (n > 4) return false;
  }
  return true;
}

void expect_same_as_assimp(const std::string& path) {
  SCOPED_TRACE(path);
  const std::optional<Soup> reference = assimp_soup(path);
  ASSERT_TRUE(reference) << "Assimp cannot read it";
  io::ImportOptions options;
  options.textures = false;
  if (reference->triangles.empty()) {  // points or lines only: no surface, an error for both
    EXPECT_THROW(io::import_mesh(path, options), Error);
    return;
  }
  const io::MeshImport in = io::import_mesh(path, options);
  const Soup ours = topovox_soup(in, *reference);
  EXPECT_EQ(ours.materials, reference->materials);
  ASSERT_EQ(ours.triangles.size(), reference->triangles.size());
  EXPECT_EQ(ours.uvs, reference->uvs);
  if (!at_most_quads(path)) return;
  EXPECT_EQ(unmatched(ours.triangles, reference->triangles), 0u)
      << "of " << ours.triangles.size() << " triangles";
  // load_mesh's geometry is import_mesh's: the same triangle corners.
  const Mesh geometry = io::load_mesh(path);
  EXPECT_EQ(geometry.triangle_count(), in.mesh.triangle_count());
}

// load_mesh and import_mesh both refuse `path` with kInvalidArgument and a message holding the
// path followed by `expected` (":<line>: ..." or ": ...").
void expect_refused(const std::string& path, const std::string& expected) {
  for (bool attributes : {false, true}) {
    try {
      if (attributes)
        io::import_mesh(path);
      else
        io::load_mesh(path);
      ADD_FAILURE() << path << " was accepted; expected " << expected;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), StatusCode::kInvalidArgument) << e.what();
      EXPECT_NE(std::string(e.what()).find(path + expected), std::string::npos)
          << e.what() << " does not say " << expected;
    }
  }
}

TEST(ObjImport, EveryAssimpTestModelGivesAssimpsTrianglesUvsAndMaterials) {
  if (!std::filesystem::exists(kObjModels)) GTEST_SKIP() << kObjModels << " is missing";
  size_t compared = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kObjModels)) {
    const std::string path = entry.path().string();
    if (entry.path().extension() != ".obj") continue;
    if (!assimp_soup(path)) continue;  // Assimp reads no triangles (points, lines)
    expect_same_as_assimp(path);
    ++compared;
  }
  EXPECT_GE(compared, 15u);
}

// A file of generated statements: quads and triangles over a grid, every form of corner, negative
// indices, faces without vt among faces with them, materials switched every few faces (one that
// no library defines), and a library with Kd, d, Tr and map_Kd with options.
std::string generated_obj(size_t rows, bool uvs) {
  std::string s = "# generated\nmtllib lib.mtl\n";
  const size_t cols = 64;
  for (size_t r = 0; r <= rows; ++r)
    for (size_t c = 0; c <= cols; ++c) {
      s += "v " + std::to_string(double(c) * 0.25) + " " + std::to_string(double(r) * 0.5) + " " +
           std::to_string(double((r * 7 + c * 3) % 11) / 8) + "\n";
      if (uvs)
        s += "vt " + std::to_string(double(c) / cols) + " " + std::to_string(double(r) / 9) + "\n";
    }
  s += "vn 0 0 1\n";
  const char* materials[] = {"wood", "stone", "undefined", "wood"};
  for (size_t r = 0; r < rows; ++r) {
    if (r % 3 == 0) s += std::string("usemtl ") + materials[(r / 3) % 4] + "\n";
    if (r % 5 == 2) s += "g group" + std::to_string(r) + "\ns off\n";
    for (size_t c = 0; c < cols; ++c) {
      const size_t a = r * (cols + 1) + c + 1, b = a + 1, d = a + cols + 1, e = d + 1;
      const auto corner = [&](size_t v, size_t form) {
        const std::string i = std::to_string(v);
        if (!uvs || form == 0) return form == 2 ? i + "//1" : i;
        return form == 1 ? i + "/" + i : i + "/" + i + "/1";
      };
      const size_t form = (r + c) % 4;  // 3: no vt
      if (c % 2 == 0) {
        s += "f " + corner(a, form) + " " + corner(b, form) + " " + corner(e, form) + " " +
             corner(d, form) + "\n";
      } else {  // the same quad as two triangles, the second with negative (relative) indices
        s += "f " + corner(a, form) + " " + corner(b, form) + " " + corner(e, form) + "\n";
        const long total = long((rows + 1) * (cols + 1));
        const auto rel = [&](size_t v) { return std::to_string(long(v) - total - 1); };
        s += uvs && form != 3 ? "f " + rel(a) + "/" + rel(a) + " " + rel(e) + "/" + rel(e) + " " +
                                    rel(d) + "/" + rel(d) + "\n"
                              : "f " + rel(a) + " " + rel(e) + " " + rel(d) + "\n";
      }
    }
  }
  return s;
}

const char* const kGeneratedMtl =
    "# library\nnewmtl wood\nKa 0 0 0\nKd 0.5 0.25 0.125\nd 0.75\n"
    "map_Kd -o 0.5 0.5 -s 2 2 1 -bm 0.3 -clamp on textures\\wood grain.png\n"
    "newmtl stone\nKd 0.2 0.3 0.4\nTr 0.25\n";

TEST(ObjImport, GeneratedFilesGiveAssimpsTrianglesUvsAndMaterials) {
  ScratchDir dir("io_obj");
  write_text(dir.file("lib.mtl"), kGeneratedMtl);
  for (bool uvs : {true, false}) {
    const std::string path =
        write_text(dir.file(uvs ? "uvs.obj" : "plain.obj"), generated_obj(9, uvs));
    expect_same_as_assimp(path);
  }
  // A convex pentagon and hexagon (fanned: the same triangle count as Assimp's ear clipping).
  expect_same_as_assimp(write_text(
      dir.file("polygons.obj"),
      "v 0 0 0\nv 2 0 0\nv 3 1 0\nv 1 3 0\nv -1 1 0\nv 0 0 1\nv 1 0 1\nv 2 1 1\nv 1 2 1\n"
      "v 0 2 1\nv -1 1 1\nf 1 2 3 4 5\nf 6 7 8 9 10 11\n"));
}

TEST(ObjImport, FilesOfManyChunksGiveAssimpsMeshAtEveryThreadCount) {
  ScratchDir dir("io_obj");
  write_text(dir.file("lib.mtl"), kGeneratedMtl);
  // About 3.7 MiB: four chunks, with relative indices and materials reaching across their ends.
  const std::string path = write_text(dir.file("big.obj"), generated_obj(520, true));
  ASSERT_GT(std::filesystem::file_size(path), size_t{3} << 20);
  expect_same_as_assimp(path);
  io::ImportOptions options;
  options.textures = false;
  const io::MeshImport parallel = io::import_mesh(path, options);
  io::MeshImport serial;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    serial = io::import_mesh(path, options);
  }
  EXPECT_EQ(serial.mesh.positions, parallel.mesh.positions);
  EXPECT_EQ(serial.mesh.triangles, parallel.mesh.triangles);
  EXPECT_EQ(serial.mesh.uvs, parallel.mesh.uvs);
  EXPECT_EQ(serial.mesh.face_materials, parallel.mesh.face_materials);
}

TEST(ObjImport, MalformedStatementsAreRefusedNamingTheFileAndLine) {
  ScratchDir dir("io_obj");
  const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";  // lines 1-3
  const std::pair<std::string, std::string> cases[] = {
      {tri + "f 1 2 0\n", ":4: vertex index 0"},
      {tri + "f 1 2 9\n", ":4: vertex index 9 is beyond"},
      {tri + "f 1 2 4294967300\n", ":4: vertex index 4294967300 is beyond"},
      {tri + "f -4 1 2\n", ":4: vertex index -4 reaches before"},
      {tri + "f 1 2 99999999999999999999\n", ":4: expected a vertex index"},
      {tri + "f 1 2 x\n", ":4: expected a vertex index"},
      {tri + "f 1/1 2/1 3/1\n", ":4: texture index 1 is beyond the file's 0"},
      {tri + "vn 0 0 1\nf 1//1 2//2 3//1\n", ":5: normal index 2 is beyond"},
      {tri + "f 1/ 2 3\n", ":4: expected a texture index"},
      {tri + "f 1 2 3x\n", ":4: unexpected 'x'"},
      {"v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n", ":2: y is not finite"},
      {"v 0 0 0\nv 1 0 1e39\nv 0 1 0\nf 1 2 3\n", ":2: z is not a finite float"},
      {"v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n", ":2: expected z"},
      {"v 0 0 0\nv 1 0 0 0\nv 0 1 0\nf 1 2 3\n", ":2: w is 0"},
      {"v 0 0 0\nv 1 0 0 1 1\nv 0 1 0\nf 1 2 3\n", ":2: expected blue"},
      {tri + "vt 0 inf\nf 1/1 2/1 3/1\n", ":4: v is not finite"},
      {tri + "\n# comment\nf\n", ":6: a face without vertices"},
      {tri + "vn\nf 1//1 2//1 3//1\n", ":4: expected a normal"},
      {tri + "vt\nf 1/1 2/1 3/1\n", ":4: expected u"},
      {tri + "v\nf 1 2 3\n", ":4: expected x"},
  };
  for (const auto& [text, expected] : cases)
    expect_refused(write_text(dir.file("bad.obj"), text), expected);
  // A material library's non-finite colour names the library and its line.
  write_text(dir.file("nan.mtl"), "newmtl m\nKd 1 nan 0\n");
  const std::string path =
      write_text(dir.file("m.obj"), "mtllib nan.mtl\nusemtl m\n" + tri + "f 1 2 3\n");
  try {
    io::import_mesh(path);
    ADD_FAILURE() << "a NaN Kd was accepted";
  } catch (const Error& e) {
    EXPECT_NE(
        std::string(e.what()).find(dir.file("nan.mtl") + ":2: Kd of material 'm' is not finite"),
        std::string::npos)
        << e.what();
  }
}

TEST(ObjImport, FreeFormGeometryAndUtf16GoToAssimp) {
  ScratchDir dir("io_obj");
  // A B-spline curve beside a triangle: Assimp reads the triangle (and ignores the curve).
  const std::string curve =
      write_text(dir.file("curve.obj"),
                 "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\ncstype bspline\ndeg 2\ncurv 0 1 1 2 3 4\n"
                 "parm u 0 0 0 1 1 1\nend\nf 1 2 3\n");
  EXPECT_EQ(io::load_mesh(curve).triangle_count(), 1u);
  // UTF-16 text: Assimp's error (its converted text holds no meshes it can read), not ours.
  const std::string utf16 = kObjModels + "/box_UTF16BE.obj";
  if (std::filesystem::exists(utf16)) {
    try {
      io::load_mesh(utf16);
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("scene has no meshes"), std::string::npos) << e.what();
    }
  }
}

TEST(ObjImport, GeometryOnlyKeepsSharedVerticesAndTheFilesTriangles) {
  ScratchDir dir("io_obj");
  write_text(dir.file("lib.mtl"), kGeneratedMtl);
  const std::string path = write_text(dir.file("uvs.obj"), generated_obj(9, true));
  const Mesh geometry = io::load_mesh(path);
  io::ImportOptions options;
  options.textures = false;
  const io::MeshImport in = io::import_mesh(path, options);
  // load_mesh indexes the file's vertices; import_mesh one vertex per corner (separate vt).
  EXPECT_EQ(geometry.vertex_count(), 10u * 65u);
  EXPECT_TRUE(geometry.uvs.empty() && geometry.face_materials.empty());
  ASSERT_EQ(geometry.triangle_count(), in.mesh.triangle_count());
  for (size_t t = 0; t < geometry.triangle_count(); ++t)
    for (size_t j = 0; j < 3; ++j)
      for (size_t a = 0; a < 3; ++a)
        ASSERT_EQ(geometry.positions[3 * geometry.triangles[3 * t + j] + a],
                  in.mesh.positions[3 * in.mesh.triangles[3 * t + j] + a]);
}

// Concave polygons (more than 4 corners): ear-clipped in their plane, so that the triangles cover
// exactly the polygon; convex, degenerate and self-intersecting ones keep the fan.
using Point2 = std::array<double, 2>;

std::vector<Point2> l_hexagon() {
  return {{0, 0}, {3, 0}, {3, 1}, {1, 1}, {1, 3}, {0, 3}};
}

std::vector<Point2> u_octagon() {
  return {{0, 0}, {3, 0}, {3, 3}, {2, 3}, {2, 1}, {1, 1}, {1, 3}, {0, 3}};
}

std::vector<Point2> star_decagon() {
  std::vector<Point2> p;
  for (int k = 0; k < 10; ++k) {
    const double r = k % 2 ? 0.8 : 2.0, a = M_PI / 2 + k * M_PI / 5;
    p.push_back({r * std::cos(a), r * std::sin(a)});
  }
  return p;
}

// Twice the signed area of a polygon (shoelace).
double twice_area(const std::vector<Point2>& p) {
  double s = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    const Point2 &a = p[i], &b = p[(i + 1) % p.size()];
    s += a[0] * b[1] - a[1] * b[0];
  }
  return s;
}

// Even-odd test of a point against the polygon's boundary.
bool inside_polygon(const std::vector<Point2>& p, const Point2& x) {
  bool in = false;
  for (size_t i = 0, j = p.size() - 1; i < p.size(); j = i++)
    if ((p[i][1] > x[1]) != (p[j][1] > x[1]) &&
        x[0] < p[j][0] + (p[i][0] - p[j][0]) * (x[1] - p[j][1]) / (p[i][1] - p[j][1]))
      in = !in;
  return in;
}

// The plane a 2D point is placed in, by isometries: z = 0.5, x = 0.25 (dominant axis x) and a
// plane tilted about the x axis (dominant axis z or y by the tilt).
std::array<double, 3> embed(int plane, const Point2& p) {
  switch (plane) {
    case 0:
      return {p[0], p[1], 0.5};
    case 1:
      return {0.25, p[0], p[1]};
    default:
      return {p[0], 0.6 * p[1], 0.8 * p[1]};
  }
}

// An OBJ of the polygon's corners as vertices (with vt = position / 10 if `uvs`) and one face
// listing them from corner `start` on, forwards or backwards.
std::string polygon_obj(const std::vector<Point2>& p, int plane, size_t start, bool backwards,
                        bool uvs) {
  std::ostringstream s;
  s.precision(9);
  for (const Point2& x : p) {
    const auto q = embed(plane, x);
    s << "v " << q[0] << " " << q[1] << " " << q[2] << "\n";
    if (uvs) s << "vt " << x[0] / 10 << " " << x[1] / 10 << "\n";
  }
  s << "f";
  const size_t n = p.size();
  for (size_t k = 0; k < n; ++k) {
    const size_t i = (backwards ? start + n - k : start + k) % n;
    s << " " << i + 1;
    if (uvs) s << "/" << i + 1;
  }
  s << "\n";
  return s.str();
}

// The polygon corner at `position` (of a mesh vertex), found among the embedded corners.
size_t corner_at(const std::vector<Point2>& p, int plane, const float* position) {
  for (size_t i = 0; i < p.size(); ++i) {
    const auto q = embed(plane, p[i]);
    if (std::fabs(position[0] - q[0]) < 1e-5 && std::fabs(position[1] - q[1]) < 1e-5 &&
        std::fabs(position[2] - q[2]) < 1e-5)
      return i;
  }
  ADD_FAILURE() << "a vertex at no corner";
  return 0;
}

// The triangles' corners as polygon corner numbers.
std::vector<std::array<size_t, 3>> polygon_triangles(const Mesh& m, const std::vector<Point2>& p,
                                                     int plane) {
  std::vector<std::array<size_t, 3>> t(m.triangle_count());
  for (size_t k = 0; k < t.size(); ++k)
    for (size_t j = 0; j < 3; ++j)
      t[k][j] = corner_at(p, plane, &m.positions[3 * size_t(m.triangles[3 * k + j])]);
  return t;
}

// n - 2 triangles, each with the polygon's orientation and its centroid inside the polygon, their
// areas summing to the polygon's.
void expect_exact_cover(const std::vector<std::array<size_t, 3>>& triangles,
                        const std::vector<Point2>& p, bool backwards) {
  ASSERT_EQ(triangles.size(), p.size() - 2);
  double sum = 0;
  for (const auto& t : triangles) {
    const std::vector<Point2> corners = {p[t[0]], p[t[1]], p[t[2]]};
    const double a = twice_area(corners) * (backwards ? -1 : 1);
    EXPECT_GT(a, 1e-9) << "a triangle " << t[0] << " " << t[1] << " " << t[2]
                       << " against the polygon's orientation or without area";
    sum += a;
    const Point2 centroid{(corners[0][0] + corners[1][0] + corners[2][0]) / 3,
                          (corners[0][1] + corners[1][1] + corners[2][1]) / 3};
    EXPECT_TRUE(inside_polygon(p, centroid))
        << "triangle " << t[0] << " " << t[1] << " " << t[2] << " lies outside";
  }
  EXPECT_NEAR(sum, twice_area(p), 1e-6 * std::fabs(twice_area(p)));
}

TEST(ObjImport, ConcavePolygonsAreCoveredExactlyInEveryCornerOrderPlaneAndOrientation) {
  ScratchDir dir("io_obj");
  const std::vector<std::vector<Point2>> shapes = {l_hexagon(), u_octagon(), star_decagon()};
  for (size_t s = 0; s < shapes.size(); ++s)
    for (int plane = 0; plane < 3; ++plane)
      for (bool backwards : {false, true})
        for (size_t start = 0; start < shapes[s].size(); ++start) {
          SCOPED_TRACE("shape " + std::to_string(s) + " plane " + std::to_string(plane) +
                       " start " + std::to_string(start) + (backwards ? " backwards" : ""));
          const std::string path =
              write_text(dir.file("p.obj"), polygon_obj(shapes[s], plane, start, backwards, false));
          const Mesh m = io::load_mesh(path);
          expect_exact_cover(polygon_triangles(m, shapes[s], plane), shapes[s], backwards);
        }
}

TEST(ObjImport, ClippedPolygonsKeepEachCornersTextureCoordinate) {
  ScratchDir dir("io_obj");
  const std::vector<Point2> u = u_octagon();
  for (size_t start = 0; start < u.size(); ++start) {
    SCOPED_TRACE(start);
    const std::string path = write_text(dir.file("p.obj"), polygon_obj(u, 2, start, false, true));
    io::ImportOptions options;
    options.textures = false;
    const io::MeshImport in = io::import_mesh(path, options);
    const std::vector<std::array<size_t, 3>> triangles = polygon_triangles(in.mesh, u, 2);
    expect_exact_cover(triangles, u, false);
    for (size_t k = 0; k < triangles.size(); ++k)
      for (size_t j = 0; j < 3; ++j) {
        const size_t v = in.mesh.triangles[3 * k + j];
        const Point2& x = u[triangles[k][j]];
        EXPECT_NEAR(in.mesh.uvs[2 * v], x[0] / 10, 1e-6);
        EXPECT_NEAR(1 - in.mesh.uvs[2 * v + 1], x[1] / 10, 1e-6);
      }
  }
}

// The fan from the face's first corner, in corner numbers.
std::vector<std::array<size_t, 3>> fan(const std::vector<size_t>& order) {
  std::vector<std::array<size_t, 3>> t;
  for (size_t i = 2; i < order.size(); ++i) t.push_back({order[0], order[i - 1], order[i]});
  return t;
}

TEST(ObjImport, ConvexDegenerateAndSelfIntersectingPolygonsKeepTheFan) {
  ScratchDir dir("io_obj");
  std::vector<Point2> heptagon;  // convex, with a straight corner
  for (int k = 0; k < 7; ++k) heptagon.push_back({std::cos(k * 0.8), std::sin(k * 0.8)});
  heptagon.insert(heptagon.begin() + 1,
                  {(heptagon[0][0] + heptagon[1][0]) / 2, (heptagon[0][1] + heptagon[1][1]) / 2});
  const std::vector<Point2> bowtie = {{0, 0}, {2, 2}, {4, 0},
                                      {4, 2}, {2, 0}, {0, 2}};                    // turns both ways
  const std::vector<Point2> crossing = {{0, 0}, {2, 0}, {0, 2}, {2, 2}, {1, 3}};  // edges cross
  const std::vector<Point2> doubled = {{0, 0}, {3, 0}, {3, 1}, {1, 1}, {3, 1}, {3, 3}, {0, 3}};
  std::vector<Point2> comb;  // concave, of more corners than are clipped
  for (int k = 0; k <= 256; ++k) comb.push_back({double(k), k % 2 ? 1.0 : 2.0});
  comb.push_back({256, 0});
  comb.push_back({0, 0});
  ASSERT_GT(comb.size(), 256u);
  for (const std::vector<Point2>& p : {heptagon, crossing, doubled, bowtie, comb})
    for (size_t start = 0; start < p.size(); ++start) {
      const std::string path =
          write_text(dir.file("p.obj"), polygon_obj(p, 0, start, false, false));
      const Mesh m = io::load_mesh(path);
      std::vector<size_t> order;
      for (size_t k = 0; k < p.size(); ++k) order.push_back((start + k) % p.size());
      // A repeated position: the corner numbers of the file's vertices, not of positions.
      std::vector<std::array<size_t, 3>> got(m.triangle_count());
      for (size_t k = 0; k < got.size(); ++k)
        for (size_t j = 0; j < 3; ++j) got[k][j] = m.triangles[3 * k + j];
      EXPECT_EQ(got, fan(order)) << "start " << start << " of " << p.size();
    }
}

// The U shape extruded along z (scaled and moved off the lattice): its caps as OBJ octagons, the
// sides as quads.
std::string u_prism_obj() {
  const std::vector<Point2> u = u_octagon();
  std::ostringstream s;
  s.precision(9);
  for (double z : {0.0, 1.3})
    for (const Point2& x : u)
      s << "v " << 0.123 + 0.37 * x[0] << " " << 0.071 + 0.41 * x[1] << " " << 0.033 + z << "\n";
  const size_t n = u.size();
  s << "f";
  for (size_t i = n; i-- > 0;) s << " " << i + 1;  // bottom, facing down
  s << "\nf";
  for (size_t i = 2; i < n + 2; ++i) s << " " << n + 1 + i % n;  // top, from corner 2
  s << "\n";
  for (size_t i = 0; i < n; ++i) {
    const size_t j = (i + 1) % n;
    s << "f " << i + 1 << " " << j + 1 << " " << n + j + 1 << " " << n + i + 1 << "\n";
  }
  return s.str();
}

// The same prism as OFF triangles: the caps triangulated by hand (or as the fan the OBJ face
// would give), the sides as the OBJ reader splits rectangles.
std::string u_prism_off(bool fanned_caps) {
  const std::string obj = u_prism_obj();
  std::istringstream lines(obj);
  std::string vertices, line;
  while (std::getline(lines, line))
    if (line.starts_with("v ")) vertices += line.substr(2) + "\n";
  const size_t n = 8;
  std::vector<std::array<size_t, 3>> top = {{0, 1, 4}, {1, 2, 3}, {1, 3, 4},
                                            {0, 4, 5}, {0, 5, 6}, {0, 6, 7}};
  if (fanned_caps) {
    std::vector<size_t> order;
    for (size_t i = 2; i < n + 2; ++i) order.push_back(i % n);
    top = fan(order);
  }
  std::vector<std::array<size_t, 3>> t;
  for (const auto& c : top) {
    t.push_back({n + c[0], n + c[1], n + c[2]});
    t.push_back({c[2], c[1], c[0]});
  }
  for (size_t i = 0; i < n; ++i) {
    const size_t j = (i + 1) % n;
    t.push_back({i, j, n + j});
    t.push_back({i, n + j, n + i});
  }
  std::string s =
      "OFF\n" + std::to_string(2 * n) + " " + std::to_string(t.size()) + " 0\n" + vertices;
  for (const auto& c : t)
    s += "3 " + std::to_string(c[0]) + " " + std::to_string(c[1]) + " " + std::to_string(c[2]) +
         "\n";
  return s;
}

TEST(ObjImport, ConcavePrismVoxelizesAsTheSamePrismGivenAsTriangles) {
  ScratchDir dir("io_obj");
  const Mesh obj = io::load_mesh(write_text(dir.file("u.obj"), u_prism_obj()));
  const Mesh off = io::load_mesh(write_text(dir.file("u.off"), u_prism_off(false)));
  const Mesh fanned = io::load_mesh(write_text(dir.file("fan.off"), u_prism_off(true)));
  ASSERT_EQ(obj.triangle_count(), off.triangle_count());
  const Grid grid = test::grid_for(off, 24);
  VoxelizeOptions options;
  options.threads = 2;
  for (bool fill : {false, true}) {
    options.fill = fill;
    const VoxelSet expected = voxelize({off}, grid, options);
    EXPECT_GT(expected.voxel_count(), 0u);
    EXPECT_TRUE(voxelize({obj}, grid, options).sorted_bricks() == expected.sorted_bricks())
        << "fill " << fill;
    // The fan's triangles outside the U give other voxels: the comparison can tell.
    EXPECT_FALSE(voxelize({fanned}, grid, options).sorted_bricks() == expected.sorted_bricks());
  }
}

const std::string kStlModels = "/usr/share/assimp/models/STL";

TEST(StlImport, EveryAssimpTestModelGivesAssimpsTrianglesAndMaterial) {
  if (!std::filesystem::exists(kStlModels)) GTEST_SKIP() << kStlModels << " is missing";
  size_t compared = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kStlModels)) {
    const std::string path = entry.path().string();
    if (!assimp_soup(path) || entry.path().filename() == "formatDetection") continue;
    expect_same_as_assimp(path);
    ++compared;
  }
  EXPECT_GE(compared, 6u);
}

// bunny00 as binary and ASCII STL, written here.
std::pair<std::string, std::string> stl_of(const Mesh& m) {
  std::string binary(80, ' ');
  const uint32_t n = uint32_t(m.triangle_count());
  binary.append(reinterpret_cast<const char*>(&n), 4);
  std::string ascii = "solid bunny\n";
  for (size_t t = 0; t < n; ++t) {
    const float normal[3] = {0, 0, 1};
    binary.append(reinterpret_cast<const char*>(normal), 12);
    ascii += "  facet normal 0 0 1\n    outer loop\n";
    for (size_t c = 0; c < 3; ++c) {
      const float* p = &m.positions[3 * m.triangles[3 * t + c]];
      binary.append(reinterpret_cast<const char*>(p), 12);
      char line[160];
      std::snprintf(line, sizeof line, "      vertex %.9g %.9g %.9g\n", double(p[0]), double(p[1]),
                    double(p[2]));
      ascii += line;
    }
    binary.append(2, '\0');
    ascii += "    endloop\n  endfacet\n";
  }
  return {binary, ascii + "endsolid bunny\n"};
}

TEST(StlImport, BinaryAndAsciiGiveTheSourceTrianglesInOrderAtEveryThreadCount) {
  ScratchDir dir("io_stl");
  const Mesh source = io::load_mesh(test::testdata_path("bunny00.off"));
  const auto [binary, ascii] = stl_of(source);  // the ASCII file is about 13 MiB: many chunks
  for (const auto& [name, text] : {std::pair{"b.stl", binary}, {"a.stl", ascii}}) {
    const std::string path = write_text(dir.file(name), text);
    for (int threads : {2, 1}) {
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
      const Mesh m = io::load_mesh(path);
      ASSERT_EQ(m.triangle_count(), source.triangle_count()) << name;
      ASSERT_EQ(m.vertex_count(), 3 * source.triangle_count()) << name << ": nothing merged";
      for (size_t t = 0; t < m.triangle_count(); ++t)
        for (size_t c = 0; c < 3; ++c)
          for (size_t a = 0; a < 3; ++a)
            ASSERT_EQ(m.positions[3 * m.triangles[3 * t + c] + a],
                      source.positions[3 * source.triangles[3 * t + c] + a])
                << name << " triangle " << t;
    }
  }
}

TEST(StlImport, MalformedFilesAreRefusedNamingTheFileAndPlace) {
  ScratchDir dir("io_stl");
  const std::string facet = " facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n";
  std::string nan_binary(80, ' ');
  const uint32_t one = 1;
  nan_binary.append(reinterpret_cast<const char*>(&one), 4);
  const float record[12] = {0, 0, 1, 0, 0, 0, 1, NAN, 0, 0, 1, 0};
  nan_binary.append(reinterpret_cast<const char*>(record), 48);
  nan_binary.append(2, '\0');
  std::string lying(80, ' ');  // claims 2^32-1 triangles in 84 bytes: neither format, no allocation
  const uint32_t many = 0xFFFFFFFF;
  lying.append(reinterpret_cast<const char*>(&many), 4);
  const std::pair<std::string, std::string> cases[] = {
      {"solid s\n" + facet + "  endloop\n endfacet\nendsolid s\n", ":6: a facet of 2 vertices"},
      {"solid s\n" + facet + "   vertex 0 1 0\n   vertex 1 1 0\n  endloop\n", ":8: a facet of 4"},
      {"solid s\n" + facet + "   vertex 0 nan 0\n  endloop\n",
       ":6: a vertex coordinate that is not finite"},
      {"solid s\n" + facet + "   vertex 0 1\n  endloop\n", ":6: expected 'vertex x y z'"},
      {"solid s\n" + facet + "   vertex 0 1 0\n", ": the file ends inside a facet"},
      {nan_binary, ": triangle 0 has a coordinate that is not finite"},
      {lying, ": neither a binary STL"},
      {"not an stl", ": too small for a binary STL"},
  };
  for (const auto& [text, expected] : cases)
    expect_refused(write_text(dir.file("bad.stl"), text), expected);
}

}  // namespace
}  // namespace topovox
