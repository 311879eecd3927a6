// The field layer of the JSON scene reader (see scene_fields.h).
#include "scene_fields.h"

#include <cmath>
#include <filesystem>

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

Vec3d Fields::vec3(const json& j, const std::string& where) const {
  if (!j.is_array() || j.size() != 3) fail(where, "must be an array of 3 numbers");
  return {number(j[0], where + "[0]"), number(j[1], where + "[1]"), number(j[2], where + "[2]")};
}

Affine Fields::transform(const json& j, const std::string& where) const {
  Affine a;
  if (j.is_array()) {
    if (j.size() != 12) fail(where, "must be 12 numbers (a row-major 3x4 matrix) or an object");
    for (size_t i = 0; i < 12; ++i) a.m[i] = number(j[i], where + "[" + std::to_string(i) + "]");
    return a;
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
  return a;
}

Dimension Fields::dimension(const json& g, const std::string& where) const {
  if (!g.contains("dimension")) return Dimension::kAuto;
  const json& d = g["dimension"];
  if (d.is_string() && d.get<std::string>() == "auto") return Dimension::kAuto;
  if (d.is_number_integer() && d.get<int>() == 1) return Dimension::kCurve;
  if (d.is_number_integer() && d.get<int>() == 2) return Dimension::kSurface;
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
        out.push_back(float(number(j[k][c], where + "[" + std::to_string(k) + "]")));
    } else {
      out.push_back(float(number(j[k], where + "[" + std::to_string(k) + "]")));
    }
  }
  if (out.size() % 4 != 0) fail(where, "must hold 4 numbers (x, y, z, radius) per point");
  return out;
}

Affine Fields::orient_z(const Vec3d& n, const std::string& where) const {
  const double l = std::sqrt(n.x * n.x + n.y * n.y + n.z * n.z);
  if (!(l > 0)) fail(where, "must not be zero");
  const Vec3d z{n.x / l, n.y / l, n.z / l};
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

Mesh Fields::load_mesh_file(const std::string& file, const std::string& where) const {
  std::filesystem::path p = file;
  if (p.is_relative()) p = std::filesystem::path(base_) / p;
  try {
    return load_mesh(p.string());
  } catch (const Error& e) {
    throw Error(e.code(), what_ + ": " + where + ".path: " + e.what());
  }
}

}  // namespace topovox::io::scene_input
