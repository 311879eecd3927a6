// The field layer of the JSON scene reader (see scene_fields.h).
#include "scene_fields.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include "scene_materials.h"
#include "topovox/io/mesh_io.h"

namespace topovox::io::scene_input {

namespace {
constexpr double kPi = 3.14159265358979323846;
}  // namespace

void Fields::fail(const std::string& where, const std::string& msg) const {
  throw Error(StatusCode::kInvalidArgument, what_ + ": " + where + ": " + msg);
}

void Fields::check_keys(const json& j, const std::set<std::string>& allowed,
                        const std::string& where) const {
  for (auto it = j.begin(); it != j.end(); ++it)
    if (!allowed.count(it.key())) {
      std::string list;
      for (const std::string& k : allowed) list += (list.empty() ? "" : ", ") + k;
      fail(where + "." + it.key(), "unknown field (this takes: " + list + ")");
    }
}

const json& Fields::require(const json& g, const char* key, const std::string& where) const {
  if (!g.contains(key)) fail(where + "." + key, "is required");
  return g[key];
}

double Fields::number(const json& j, const std::string& where) const {
  if (!j.is_number()) fail(where, "must be a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) fail(where, "must be finite");
  return v;
}

double Fields::positive(const json& j, const std::string& where) const {
  const double v = number(j, where);
  if (!(v > 0)) fail(where, "must be positive");
  return v;
}

float Fields::single(const json& j, const std::string& where) const {
  const double v = number(j, where);
  if (std::fabs(v) > double(std::numeric_limits<float>::max()))
    fail(where, "is beyond the range of a float (" + std::to_string(v) + ")");
  return float(v);
}

uint32_t Fields::index(const json& j, const std::string& where) const {
  // nlohmann keeps integers beyond 64 bits as doubles: those are not is_number_integer().
  if (!j.is_number_integer() || j < 0 || j > std::numeric_limits<uint32_t>::max())
    fail(where, "must be an index: an integer in [0, 4294967295]");
  return j.get<uint32_t>();
}

void Fields::out_of_float_range(const Vec3d& v, const std::string& where) const {
  fail(where, "is out of range (" + std::to_string(v.x) + ", " + std::to_string(v.y) + ", " +
                  std::to_string(v.z) + ")");
}

const Affine& Fields::finite(const Affine& a, const std::string& where) const {
  for (size_t i = 0; i < a.m.size(); ++i)
    if (!std::isfinite(a.m[i]))
      fail(where, "gives a transform that is not finite (entry " + std::to_string(i) + ")");
  return a;
}

Vec3d Fields::vec3(const json& j, const std::string& where) const {
  if (!j.is_array() || j.size() != 3) fail(where, "must be an array of 3 numbers");
  return {number(j[0], where + "[0]"), number(j[1], where + "[1]"), number(j[2], where + "[2]")};
}

Affine Fields::transform(const json& j, const std::string& where) const {
  Affine a;
  if (j.is_array()) {
    if (j.size() != 12) fail(where, "must be 12 numbers (a row-major 3x4 matrix) or an object");
    for (size_t i = 0; i < 12; ++i) a.m[i] = number(j[i], where + "[" + std::to_string(i) + "]");
    return a;  // finite: each entry is
  }
  if (!j.is_object()) fail(where, "must be 12 numbers or an object");
  check_keys(j, {"translate", "rotate", "scale"}, where);
  if (j.contains("scale")) {
    const json& s = j["scale"];
    const Vec3d v = s.is_number() ? Vec3d{number(s, where + ".scale"), number(s, where + ".scale"),
                                          number(s, where + ".scale")}
                                  : vec3(s, where + ".scale");
    a = a.then(Affine::scaling(v));
  }
  if (j.contains("rotate")) {
    const Vec3d r = vec3(j["rotate"], where + ".rotate");
    for (int axis = 0; axis < 3; ++axis) {
      const double t = r[axis] * kPi / 180, c = std::cos(t), s = std::sin(t);
      Affine rot;
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      rot.m[size_t(4 * u + u)] = c, rot.m[size_t(4 * u + v)] = -s;
      rot.m[size_t(4 * v + u)] = s, rot.m[size_t(4 * v + v)] = c;
      a = a.then(rot);
    }
  }
  if (j.contains("translate"))
    a = a.then(Affine::translation(vec3(j["translate"], where + ".translate")));
  return finite(a, where);
}

Dimension Fields::dimension(const json& g, const std::string& where) const {
  if (!g.contains("dimension")) return Dimension::kAuto;
  const json& d = g["dimension"];
  if (d.is_string() && d.get<std::string>() == "auto") return Dimension::kAuto;
  // Compared as JSON numbers, not narrowed: 4294967297 is not 1.
  if (d.is_number_integer() && d == 1) return Dimension::kCurve;
  if (d.is_number_integer() && d == 2) return Dimension::kSurface;
  fail(where + ".dimension", "must be \"auto\", 1 or 2 (solids: --target center or --fill)");
}

std::vector<float> Fields::floats4(const json& j, const std::string& where) const {
  if (!j.is_array()) fail(where, "must be an array of [x, y, z, radius] points");
  std::vector<float> out;
  for (size_t k = 0; k < j.size(); ++k) {
    if (j[k].is_array()) {
      if (j[k].size() != 4)
        fail(where + "[" + std::to_string(k) + "]", "must be [x, y, z, radius]");
      for (size_t c = 0; c < 4; ++c)
        out.push_back(single(j[k][c], where + "[" + std::to_string(k) + "]"));
    } else {
      out.push_back(single(j[k], where + "[" + std::to_string(k) + "]"));
    }
  }
  if (out.size() % 4 != 0) fail(where, "must hold 4 numbers (x, y, z, radius) per point");
  return out;
}

Affine Fields::orient_z(const Vec3d& n, const std::string& where) const {
  // Scaled by its largest coordinate first, so that the length of (1e300, 1e300, 0) is no
  // overflow and that of (1e-300, 0, 0) no underflow.
  const double big = std::max({std::fabs(n.x), std::fabs(n.y), std::fabs(n.z)});
  if (!(big > 0)) fail(where, "must not be zero");
  const Vec3d s{n.x / big, n.y / big, n.z / big};
  const double l = std::sqrt(s.x * s.x + s.y * s.y + s.z * s.z);
  const Vec3d z{s.x / l, s.y / l, s.z / l};
  // Any unit x perpendicular to z, then y = z cross x.
  Vec3d x = std::fabs(z.x) < 0.9 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0};
  const double d = x.x * z.x + x.y * z.y + x.z * z.z;
  x = {x.x - d * z.x, x.y - d * z.y, x.z - d * z.z};
  const double xl = std::sqrt(x.x * x.x + x.y * x.y + x.z * x.z);
  x = {x.x / xl, x.y / xl, x.z / xl};
  const Vec3d y{z.y * x.z - z.z * x.y, z.z * x.x - z.x * x.z, z.x * x.y - z.y * x.x};
  Affine a;
  a.m = {x.x, y.x, z.x, 0, x.y, y.y, z.y, 0, x.z, y.z, z.z, 0};
  return a;
}

std::string Fields::relative_to_scene(const std::string& file) const {
  std::filesystem::path p = file;
  if (p.is_relative()) p = std::filesystem::path(base_) / p;
  return p.string();
}

Mesh Fields::load_mesh_file(const std::string& file, const std::string& where,
                            FileAttributes keep) const {
  const std::string path = relative_to_scene(file);
  try {
    if (keep == FileAttributes::kNone || !materials_ || !materials_->attributes())
      return load_mesh(path);
    ImportOptions options = materials_->import_options();
    if (keep == FileAttributes::kVertex) options.textures = false;  // its materials are unused
    MeshImport in = import_mesh(path, options);
    if (keep == FileAttributes::kVertex) {
      in.materials.clear();
      in.mesh.face_materials.clear();
      in.mesh.material = 0;
    }
    for (const std::string& w : in.warnings)
      materials_->warnings().push_back(what_ + ": " + where + ".path: " + w);
    materials_->adopt(in);
    return std::move(in.mesh);
  } catch (const Error& e) {
    throw Error(e.code(), what_ + ": " + where + ".path: " + e.what());
  }
}

}  // namespace topovox::io::scene_input
