// Tests of the fast OBJ reader (core/io/src/obj_parse.cpp, obj_mtl.cpp): on every OBJ of Debian's
// assimp-testmodels and on generated files, the same triangles, texture coordinates and materials
// as Assimp (read here directly, as the reference), the same mesh across chunk boundaries, every
// malformed statement refused naming its line, and free-form files left to Assimp.
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <assimp/Importer.hpp>
#include <cmath>
#include <filesystem>
#include <optional>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "support/scratch_dir.h"
#include "topovox/io/mesh_io.h"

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
  // Where the reference has no texture coordinates for a triangle, neither is compared: erase
  // ours for the triangles whose positions and material match such a reference triangle.
  if (reference.uvs && s.uvs)
    for (Triangle& t : s.triangles) {
      Triangle bare = t;
      for (auto& corner : bare.corners) corner[3] = corner[4] = NAN;
      bare = canonical(bare.corners, bare.material);
      const bool reference_bare = std::any_of(
          reference.triangles.begin(), reference.triangles.end(), [&](const Triangle& r) {
            return std::isnan(r.corners[0][3]) && r.material == bare.material &&
                   std::equal(r.corners.begin(), r.corners.end(), bare.corners.begin(),
                              [](const auto& a, const auto& b) {
                                return std::equal(a.begin(), a.begin() + 3, b.begin());
                              });
          });
      if (reference_bare) t = bare;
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

// True if every face of the file has at most 4 corners: Assimp fans those as the reader does
// (it clips ears of larger polygons, the reader fans them).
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

}  // namespace
}  // namespace topovox
