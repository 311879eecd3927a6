// read_obj (obj_reader.h): the file split into chunks at line ends; a first parallel pass counts
// each chunk's lines and vertex statements, so that the second parallel pass knows every chunk's
// global offsets and writes positions in place and resolves (also relative) indices at once.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <string_view>

#include "import_mapped_file.h"
#include "import_materials.h"
#include "import_text_chunks.h"
#include "obj_polygon.h"
#include "obj_reader.h"

namespace topovox::io::detail {

namespace {

constexpr size_t kChunkBytes = size_t{1} << 20;
constexpr uint32_t kNoUv = 0xFFFFFFFF;         // a corner without vt
constexpr uint32_t kInherited = 0xFFFFFFFF;    // the material of the chunk's start
constexpr uint64_t kMaxVertices = 0xFFFFFFFF;  // Mesh indices are uint32

// A statement's keyword: its first word, from `p` (after leading spaces) to the next space.
std::string_view keyword_of(const char*& p, const char* end) {
  while (p != end && is_blank(*p)) ++p;
  const char* start = p;
  while (p != end && !is_blank(*p)) ++p;
  return {start, size_t(p - start)};
}

// The free-form geometry statements, which only Assimp's reader takes (and then ignores).
bool free_form(std::string_view k) {
  static constexpr std::string_view kWords[] = {"cstype", "curv", "curv2", "surf", "parm",
                                                "trim",   "hole", "scrp",  "sp",   "end",
                                                "con",    "bmat", "step",  "deg"};
  return std::find(std::begin(kWords), std::end(kWords), k) != std::end(kWords);
}

struct MaterialEvent {
  bool library = false;  // mtllib (else usemtl)
  std::string name;
};

// A face of more than 4 corners as parsed: fanned from its first corner.
struct Polygon {
  uint32_t first_triangle = 0, corners = 0;
};

struct Chunk {
  const char* begin = nullptr;
  const char* end = nullptr;
  // The counting pass, then the offsets of the chunks before this one.
  uint64_t lines = 0, v = 0, vt = 0, vn = 0;
  uint64_t first_line = 0, first_v = 0, first_vt = 0, first_vn = 0;
  // The parsing pass.
  std::vector<uint32_t> triangles;   // global vertex indices
  std::vector<uint32_t> uv_corners;  // per corner: global vt index or kNoUv (attributes only)
  std::vector<uint32_t> materials;   // per triangle: index into events, or kInherited
  std::vector<uint32_t> quads;       // the first of the two triangles of each 4-corner face
  std::vector<Polygon> polygons;     // the faces of 5 to kMaxClippedCorners corners
  std::vector<MaterialEvent> events;
  std::vector<float> colors;  // 3 per vertex of this chunk once one has a colour
  uint64_t skipped = 0;
  std::string error;  // the first error of this chunk ("<line>: ...")
  bool needs_assimp = false;
};

struct Totals {
  uint64_t v = 0, vt = 0, vn = 0;
};

// The chunks of `text` (import_text_chunks.h).
std::vector<Chunk> split(std::string_view text) {
  std::vector<Chunk> chunks;
  for (const std::string_view piece : split_at_lines(text, kChunkBytes)) {
    Chunk c;
    c.begin = piece.data();
    c.end = piece.data() + piece.size();
    chunks.push_back(std::move(c));
  }
  return chunks;
}

void count(Chunk& c) {
  for_each_line({c.begin, size_t(c.end - c.begin)}, [&](const char* p, const char* end) {
    ++c.lines;
    while (p != end && is_blank(*p)) ++p;
    if (end - p < 2 || p[0] != 'v') return;
    if (is_blank(p[1]))
      ++c.v;
    else if (end - p >= 3 && is_blank(p[2]))
      c.vt += p[1] == 't', c.vn += p[1] == 'n';
  });
}

// The statements of one chunk into its arrays and the mesh's positions and texture coordinates.
class ChunkParser {
 public:
  ChunkParser(Chunk& c, const Totals& totals, bool attributes, bool non_finite_positions,
              float* positions, float* uvs)
      : c_(c),
        totals_(totals),
        attributes_(attributes),
        non_finite_positions_(non_finite_positions),
        positions_(positions),
        uvs_(uvs) {}

  void run() {
    // Room for the triangles of a chunk of "f a b c" lines of 8 bytes and more (a chunk of longer
    // polygons grows as needed); pages never written are never made resident.
    c_.triangles.reserve(size_t(c_.end - c_.begin) / 8 * 3);
    uint64_t line = c_.first_line;
    for_each_line({c_.begin, size_t(c_.end - c_.begin)}, [&](const char* p, const char* end) {
      ++line;
      if (!c_.error.empty() || c_.needs_assimp) return;
      line_ = line;
      p_ = p, end_ = end;
      statement();
    });
  }

 private:
  struct Failure {};

  [[noreturn]] void fail(const std::string& what) {
    c_.error = std::to_string(line_) + ": " + what;
    throw Failure{};
  }

  void statement() {
    if (end_ != p_ && end_[-1] == '\\') {  // a continued line: Assimp joins them
      c_.needs_assimp = true;
      return;
    }
    const std::string_view k = keyword_of(p_, end_);
    if (k.empty() || k[0] == '#') return;
    try {
      if (k == "v")
        vertex();
      else if (k == "vt")
        texture_coordinate();
      else if (k == "vn")
        normal();
      else if (k == "f")
        face();
      else if (k == "p" || k == "l")
        c_.skipped += primitives(k == "l");
      else if (k == "usemtl" || k == "mtllib")
        material_event(k == "mtllib");
      else if (free_form(k))
        c_.needs_assimp = true;
      // o, g, s, vp, mg, lod, usemap, maplib, shadow_obj, trace_obj, ...: nothing to build.
    } catch (const Failure&) {
    }
  }

  void skip_space() {
    while (p_ != end_ && is_blank(*p_)) ++p_;
  }
  bool at_end() {
    skip_space();
    return p_ == end_;
  }

  // A coordinate as Assimp's fast_atof reads it: the longest number at the start of the word
  // (its rest, as in "3.1+e2", ignored); it must be finite.
  float coordinate(const char* what, bool finite = true) {
    skip_space();
    const char* start = p_;
    if (p_ != end_ && *p_ == '+') ++p_;  // from_chars takes no '+'
    float value = 0;
    const auto [ptr, ec] = std::from_chars(p_, end_, value);
    if (ec == std::errc::result_out_of_range) fail(std::string(what) + " is not a finite float");
    if (ec != std::errc() || ptr == p_)
      fail("expected " + std::string(what) + ", found '" +
           std::string(start, std::min<size_t>(size_t(end_ - start), 20)) + "'");
    if (finite && !std::isfinite(value)) fail(std::string(what) + " is not finite");
    p_ = ptr;
    while (p_ != end_ && !is_blank(*p_)) ++p_;
    return value;
  }

  void vertex() {
    const uint64_t local = v_++;
    float xyz[3];
    const bool finite = !non_finite_positions_;
    xyz[0] = coordinate("x", finite), xyz[1] = coordinate("y", finite);
    xyz[2] = coordinate("z", finite);
    if (!at_end()) {
      const float fourth = coordinate("w or red");
      if (at_end()) {  // homogeneous: divided by w, as Assimp does
        if (fourth == 0) fail("w is 0");
        for (float& x : xyz) x /= fourth;
      } else {
        const float rgb[3] = {fourth, coordinate("green"), coordinate("blue")};
        if (!at_end()) fail("more than 6 values after 'v'");
        if (attributes_) {
          if (c_.colors.empty()) c_.colors.assign(3 * size_t(c_.v), 1.0f);
          std::copy(rgb, rgb + 3, c_.colors.begin() + long(3 * local));
        }
      }
    }
    std::copy(xyz, xyz + 3, positions_ + 3 * (c_.first_v + local));
  }

  // Only counted (a Mesh has no normals), but it must have its values: the counting pass took a
  // "vn" with a blank after it for one.
  void normal() {
    ++vn_;
    if (at_end()) fail("expected a normal 'vn x y z'");
  }

  void texture_coordinate() {
    const uint64_t global = c_.first_vt + vt_++;
    const float u = coordinate("u");
    const float v = at_end() ? 0.0f : coordinate("v");
    if (uvs_) uvs_[2 * global] = u, uvs_[2 * global + 1] = v;
  }

  // One index of a face corner: 1-based, or negative counting back from the last of its kind
  // defined so far; the 0-based global index.
  uint32_t index(uint64_t defined, uint64_t total, const char* what) {
    int64_t i = 0;
    const auto [ptr, ec] = std::from_chars(p_, end_, i);
    if (ec != std::errc() || ptr == p_) fail(std::string("expected a ") + what + " index");
    p_ = ptr;
    if (i == 0) fail(std::string(what) + " index 0 (OBJ indices start at 1)");
    if (i > 0 && uint64_t(i) > total)
      fail(std::string(what) + " index " + std::to_string(i) + " is beyond the file's " +
           std::to_string(total));
    if (i < 0 && uint64_t(-(i + 1)) >= defined)
      fail(std::string(what) + " index " + std::to_string(i) + " reaches before the first (" +
           std::to_string(defined) + " defined so far)");
    return uint32_t(i > 0 ? uint64_t(i) - 1 : defined - uint64_t(-i));
  }

  struct Corner {
    uint32_t v = 0, vt = kNoUv;
  };

  // "v", "v/vt", "v//vn" or "v/vt/vn".
  Corner corner() {
    Corner c;
    c.v = index(c_.first_v + v_, totals_.v, "vertex");
    if (p_ != end_ && *p_ == '/') {
      ++p_;
      if (p_ != end_ && *p_ != '/') c.vt = index(c_.first_vt + vt_, totals_.vt, "texture");
      if (p_ != end_ && *p_ == '/') {
        ++p_;
        index(c_.first_vn + vn_, totals_.vn, "normal");
      }
    }
    if (p_ != end_ && !is_blank(*p_)) fail("unexpected '" + std::string(1, *p_) + "' in a face");
    return c;
  }

  void face() {
    Corner first, previous;
    uint64_t n = 0;
    while (!at_end()) {
      const Corner c = corner();
      if (n == 0) first = c;
      if (n >= 2) {
        c_.triangles.insert(c_.triangles.end(), {first.v, previous.v, c.v});
        if (attributes_) {
          c_.uv_corners.insert(c_.uv_corners.end(), {first.vt, previous.vt, c.vt});
          c_.materials.push_back(material_);
        }
      }
      previous = c;
      ++n;
    }
    if (n == 0) fail("a face without vertices");
    if (n < 3) ++c_.skipped;
    if (n == 4) c_.quads.push_back(uint32_t(c_.triangles.size() / 3 - 2));
    if (n > 4 && n <= kMaxClippedCorners)
      c_.polygons.push_back({uint32_t(c_.triangles.size() / 3 - (n - 2)), uint32_t(n)});
  }

  // Points ("p", one per index) and lines ("l", one per pair of consecutive indices).
  uint64_t primitives(bool line) {
    uint64_t n = 0;
    while (!at_end()) {
      while (p_ != end_ && !is_blank(*p_)) ++p_;
      ++n;
    }
    return line && n > 0 ? n - 1 : n;
  }

  // The rest of the line, trimmed: a material or library name (it may hold spaces).
  void material_event(bool library) {
    skip_space();
    const char* stop = end_;
    while (stop != p_ && is_blank(stop[-1])) --stop;
    if (!attributes_) return;
    if (!library) material_ = uint32_t(c_.events.size());
    std::string name(p_, size_t(stop - p_));
    if (name.empty() && !library) name = "DefaultMaterial";  // as Assimp names it
    c_.events.push_back({library, std::move(name)});
  }

  Chunk& c_;
  const Totals& totals_;
  const bool attributes_;
  const bool non_finite_positions_;
  float* const positions_;
  float* const uvs_;
  uint64_t line_ = 0, v_ = 0, vt_ = 0, vn_ = 0;
  uint32_t material_ = kInherited;
  const char* p_ = nullptr;
  const char* end_ = nullptr;
};

// The global offsets of each chunk; the totals.
Totals prefix_sums(std::vector<Chunk>& chunks) {
  Totals t;
  uint64_t lines = 0;
  for (Chunk& c : chunks) {
    c.first_line = lines, c.first_v = t.v, c.first_vt = t.vt, c.first_vn = t.vn;
    lines += c.lines, t.v += c.v, t.vt += c.vt, t.vn += c.vn;
  }
  return t;
}

// The index of material `name` in `materials`, appended with Assimp's defaults if new (a
// usemtl without a library defining it).
uint32_t material_named(const std::string& name, std::vector<ObjMaterial>& materials) {
  for (size_t k = 0; k < materials.size(); ++k)
    if (materials[k].name == name) return uint32_t(k);
  materials.push_back({name, {0.6f, 0.6f, 0.6f}, 1.0f, {}});
  return uint32_t(materials.size() - 1);
}

// The materials in file order and each triangle's: the chunks' usemtl and mtllib events
// replayed in order (a library loaded when met, so that names resolve as in Assimp).
std::vector<uint32_t> resolve_materials(const std::string& path, std::vector<Chunk>& chunks,
                                        ObjAttributes& attributes) {
  attributes.materials = {{"DefaultMaterial", {0.6f, 0.6f, 0.6f}, 1.0f, {}}};
  std::vector<uint32_t> per_triangle;
  size_t triangles = 0;
  for (const Chunk& c : chunks) triangles += c.materials.size();
  per_triangle.reserve(triangles);
  uint32_t current = 0;
  std::vector<uint32_t> event_material;
  for (Chunk& c : chunks) {
    event_material.assign(c.events.size(), 0);
    const uint32_t inherited = current;
    for (size_t e = 0; e < c.events.size(); ++e) {
      const MaterialEvent& event = c.events[e];
      if (!event.library) {
        current = material_named(event.name, attributes.materials);
        event_material[e] = current;
        continue;
      }
      // A library that is not there: the model's own name with .mtl, as Assimp falls back to.
      std::string mtl_path = resolve_texture(event.name, path);
      std::error_code ec;
      if (!std::filesystem::is_regular_file(mtl_path, ec))
        mtl_path = std::filesystem::path(path).replace_extension(".mtl").string();
      if (std::filesystem::is_regular_file(mtl_path, ec))
        read_mtl(mtl_path, attributes.materials);
      else
        attributes.warnings.push_back(path + ": material library '" + event.name + "' not found (" +
                                      mtl_path + ")");
    }
    for (uint32_t m : c.materials)
      per_triangle.push_back(m == kInherited ? inherited : event_material[m]);
    c.materials = {};
  }
  return per_triangle;
}

// The corner to fan a quad from, as Assimp's triangulation picks it: the one whose angles to its
// neighbours across the diagonal sum to more than pi (the concave corner of a concave quad; for
// a non-planar one, the corner where it folds), else the first.
int quad_start(const float* positions, const uint32_t q[4]) {
  const auto at = [&](int i) {
    const float* p = positions + 3 * size_t(q[i & 3]);
    return std::array<double, 3>{p[0], p[1], p[2]};
  };
  const auto unit_from = [](const std::array<double, 3>& from, const std::array<double, 3>& to) {
    std::array<double, 3> d{to[0] - from[0], to[1] - from[1], to[2] - from[2]};
    const double n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    for (double& x : d) x = n > 0 ? x / n : 0;
    return d;
  };
  const auto angle = [](const std::array<double, 3>& a, const std::array<double, 3>& b) {
    return std::acos(std::clamp(a[0] * b[0] + a[1] * b[1] + a[2] * b[2], -1.0, 1.0));
  };
  for (int i = 0; i < 4; ++i) {
    const std::array<double, 3> v = at(i);
    const auto left = unit_from(v, at(i + 3)), diagonal = unit_from(v, at(i + 2)),
               right = unit_from(v, at(i + 1));
    if (angle(left, diagonal) + angle(right, diagonal) > M_PI) return i;
  }
  return 0;
}

// Each quad of the chunk fanned from its quad_start corner (parsed as a fan from its first).
void fan_quads(Chunk& c, const float* positions) {
  for (const uint32_t t : c.quads) {
    uint32_t* tri = &c.triangles[3 * size_t(t)];
    const uint32_t q[4] = {tri[0], tri[1], tri[2], tri[5]};
    const int s = quad_start(positions, q);
    if (s == 0) continue;
    const auto refan = [&](uint32_t* corners) {
      const uint32_t k[4] = {corners[0], corners[1], corners[2], corners[5]};
      const int order[6] = {s, s + 1, s + 2, s, s + 2, s + 3};
      for (int j = 0; j < 6; ++j) corners[j] = k[order[j] & 3];
    };
    refan(tri);
    if (!c.uv_corners.empty()) refan(&c.uv_corners[3 * size_t(t)]);
  }
  c.quads = {};
}

// The corners of a polygon from its fan (k0 k1 k2, k0 k2 k3, ...) into `corners`.
void fan_corners(const uint32_t* fan, size_t n, std::vector<uint32_t>& corners) {
  corners.resize(n);
  corners[0] = fan[0], corners[1] = fan[1];
  for (size_t i = 2; i < n; ++i) corners[i] = fan[3 * (i - 2) + 2];
}

// Each concave polygon of the chunk ear-clipped in place of its fan (obj_polygon.h); its
// triangles keep their number and their material.
void clip_polygons(Chunk& c, const float* positions) {
  std::vector<uint32_t> corners, order;
  for (const Polygon& polygon : c.polygons) {
    uint32_t* tri = &c.triangles[3 * size_t(polygon.first_triangle)];
    fan_corners(tri, polygon.corners, corners);
    if (!clip_ears(positions, corners.data(), polygon.corners, order)) continue;
    const auto refill = [&](uint32_t* fan) {
      fan_corners(fan, polygon.corners, corners);
      for (size_t j = 0; j < order.size(); ++j) fan[j] = corners[order[j]];
    };
    refill(tri);
    if (!c.uv_corners.empty()) refill(&c.uv_corners[3 * size_t(polygon.first_triangle)]);
  }
  c.polygons = {};
}

// The vertex colours of all chunks, 4 per vertex (white where a chunk had none); empty if none.
std::vector<float> vertex_colors(const std::vector<Chunk>& chunks, uint64_t vertices) {
  if (std::all_of(chunks.begin(), chunks.end(), [](const Chunk& c) { return c.colors.empty(); }))
    return {};
  std::vector<float> rgba(4 * size_t(vertices), 1.0f);
  for (const Chunk& c : chunks)
    for (size_t v = 0; v < c.colors.size() / 3; ++v)
      std::copy_n(&c.colors[3 * v], 3, &rgba[4 * (c.first_v + v)]);
  return rgba;
}

// The chunks' triangles (and with texture coordinates, one vertex per corner: OBJ indexes
// positions and texture coordinates separately, a Mesh has one index per vertex).
void assemble(std::vector<Chunk>& chunks, const std::vector<float>& uvs, Mesh& mesh,
              const std::string& path) {
  const std::vector<float> colors = vertex_colors(chunks, mesh.vertex_count());
  const bool corner_uvs = std::any_of(chunks.begin(), chunks.end(), [](const Chunk& c) {
    return std::any_of(c.uv_corners.begin(), c.uv_corners.end(),
                       [](uint32_t t) { return t != kNoUv; });
  });
  size_t corners = 0;
  for (const Chunk& c : chunks) corners += c.triangles.size();
  if (!corner_uvs) {
    concatenate(chunks, &Chunk::triangles, mesh.triangles);
    mesh.colors = colors;
    return;
  }
  if (corners > kMaxVertices)
    throw Error(
        StatusCode::kInvalidArgument,
        path + ": " + std::to_string(corners) + " textured corners exceed the 2^32-1 index range");
  std::vector<float> positions(3 * corners);
  mesh.uvs.resize(2 * corners);
  if (!colors.empty()) mesh.colors.resize(4 * corners);
  mesh.triangles.resize(corners);
  size_t k = 0;
  for (Chunk& c : chunks) {
    for (size_t i = 0; i < c.triangles.size(); ++i, ++k) {
      const size_t v = c.triangles[i];
      std::copy_n(&mesh.positions[3 * v], 3, &positions[3 * k]);
      const uint32_t t = c.uv_corners[i];
      // A corner without vt: (0, 0) in the file's v-up space, as Assimp leaves it.
      mesh.uvs[2 * k] = t == kNoUv ? 0.0f : uvs[2 * size_t(t)];
      mesh.uvs[2 * k + 1] = 1.0f - (t == kNoUv ? 0.0f : uvs[2 * size_t(t) + 1]);
      if (!colors.empty()) std::copy_n(&colors[4 * v], 4, &mesh.colors[4 * k]);
      mesh.triangles[k] = uint32_t(k);
    }
    c.triangles = {}, c.uv_corners = {};
  }
  mesh.positions = std::move(positions);
}

}  // namespace

std::optional<Mesh> read_obj(const std::string& path, ImportStats& stats, ObjAttributes* attributes,
                             bool non_finite_positions) {
  const MappedFile file(path);
  std::string_view body = file.text();
  if (body.size() >= 2 && ((uint8_t(body[0]) == 0xFE && uint8_t(body[1]) == 0xFF) ||
                           (uint8_t(body[0]) == 0xFF && uint8_t(body[1]) == 0xFE)))
    return std::nullopt;  // UTF-16: Assimp converts it
  if (body.starts_with("\xEF\xBB\xBF")) body.remove_prefix(3);

  std::vector<Chunk> chunks = split(body);
  tbb::parallel_for(size_t{0}, chunks.size(), [&](size_t i) { count(chunks[i]); });
  const Totals totals = prefix_sums(chunks);
  if (totals.v > kMaxVertices)
    throw Error(StatusCode::kInvalidArgument,
                path + ": " + std::to_string(totals.v) + " vertices exceed the 2^32-1 index range");

  Mesh mesh;
  mesh.name = std::filesystem::path(path).filename().string();
  mesh.positions.resize(3 * size_t(totals.v));  // each 'v' line holds at least 7 bytes
  std::vector<float> uvs(attributes ? 2 * size_t(totals.vt) : 0);
  tbb::parallel_for(size_t{0}, chunks.size(), [&](size_t i) {
    ChunkParser(chunks[i], totals, attributes != nullptr, non_finite_positions,
                mesh.positions.data(), attributes ? uvs.data() : nullptr)
        .run();
  });
  for (const Chunk& c : chunks) {  // the first problem in file order
    if (c.needs_assimp) return std::nullopt;
    if (!c.error.empty()) throw Error(StatusCode::kInvalidArgument, path + ":" + c.error);
  }

  tbb::parallel_for(size_t{0}, chunks.size(), [&](size_t i) {
    fan_quads(chunks[i], mesh.positions.data());
    clip_polygons(chunks[i], mesh.positions.data());
  });
  size_t triangles = 0;
  for (const Chunk& c : chunks) {
    triangles += c.triangles.size() / 3;
    stats.skipped_primitives += c.skipped;
  }
  stats.meshes = 1;
  stats.triangles = triangles;
  if (attributes) mesh.face_materials = resolve_materials(path, chunks, *attributes);
  assemble(chunks, uvs, mesh, path);
  return mesh;
}

}  // namespace topovox::io::detail
