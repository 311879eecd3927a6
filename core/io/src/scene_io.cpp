// The JSON scene reader (nlohmann/json). Every field is checked against what its geometry type
// takes, so a typo is an error that names it rather than a silently ignored key.
#include "topovox/io/scene_io.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include "topovox/io/mesh_io.h"

namespace topovox::io {
namespace {

using nlohmann::json;

constexpr double kPi = 3.14159265358979323846;

class Reader {
 public:
  Reader(std::string what, std::string base) : what_(std::move(what)), base_(std::move(base)) {}

  [[noreturn]] void fail(const std::string& where, const std::string& msg) const {
    throw Error(StatusCode::kInvalidArgument, what_ + ": " + where + ": " + msg);
  }

  double number(const json& j, const std::string& where) const {
    if (!j.is_number()) fail(where, "must be a number");
    const double v = j.get<double>();
    if (!std::isfinite(v)) fail(where, "must be finite");
    return v;
  }
  double positive(const json& j, const std::string& where) const {
    const double v = number(j, where);
    if (!(v > 0)) fail(where, "must be positive");
    return v;
  }
  Vec3d vec3(const json& j, const std::string& where) const {
    if (!j.is_array() || j.size() != 3) fail(where, "must be an array of 3 numbers");
    return {number(j[0], where + "[0]"), number(j[1], where + "[1]"), number(j[2], where + "[2]")};
  }

  // "transform": 12 numbers (row-major 3x4), or {"translate", "rotate" (degrees about x, then y,
  // then z), "scale" (a number or 3)}: world = translate * rotate * scale * local.
  Affine transform(const json& j, const std::string& where) const {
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
      const Vec3d v = s.is_number()
                          ? Vec3d{number(s, where + ".scale"), number(s, where + ".scale"),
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

  // "dimension": "auto", 1 or 2 (3 is the center target or --fill, not a per-geometry choice).
  Dimension dimension(const json& g, const std::string& where) const {
    if (!g.contains("dimension")) return Dimension::kAuto;
    const json& d = g["dimension"];
    if (d.is_string() && d.get<std::string>() == "auto") return Dimension::kAuto;
    if (d.is_number_integer() && d.get<int>() == 1) return Dimension::kCurve;
    if (d.is_number_integer() && d.get<int>() == 2) return Dimension::kSurface;
    fail(where + ".dimension", "must be \"auto\", 1 or 2 (solids: --target center or --fill)");
  }

  // Points as [x, y, z, r] arrays or one flat array of 4 numbers per point.
  std::vector<float> floats4(const json& j, const std::string& where) const {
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

  // A rotation taking +z to the unit vector along n.
  Affine orient_z(const Vec3d& n, const std::string& where) const {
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

  void check_keys(const json& j, const std::set<std::string>& allowed,
                  const std::string& where) const {
    for (auto it = j.begin(); it != j.end(); ++it)
      if (!allowed.count(it.key())) {
        std::string list;
        for (const std::string& k : allowed) list += (list.empty() ? "" : ", ") + k;
        fail(where + "." + it.key(), "unknown field (this takes: " + list + ")");
      }
  }

  Scene read(const json& root, size_t* triangles) const {
    if (!root.is_object()) fail("top level", "must be an object with a \"geometry\" array");
    check_keys(root, {"geometry"}, "top level");
    if (!root.contains("geometry") || !root["geometry"].is_array())
      fail("geometry", "must be an array of geometries");
    Scene scene;
    size_t tris = 0;
    const json& list = root["geometry"];
    for (size_t i = 0; i < list.size(); ++i) {
      const json& g = list[i];
      std::string where = "geometry[" + std::to_string(i) + "]";
      if (!g.is_object()) fail(where, "must be an object");
      if (g.contains("name") && g["name"].is_string())
        where += " ('" + g["name"].get<std::string>() + "')";
      if (!g.contains("type") || !g["type"].is_string())
        fail(where + ".type", "is required: mesh, instances, or an analytic primitive");
      const std::string type = g["type"].get<std::string>();
      const std::string name =
          g.contains("name") && g["name"].is_string() ? g["name"].get<std::string>() : where;
      if (type == "mesh" || type == "instances") {
        const bool inst = type == "instances";
        check_keys(g, {"type", "name", "path", "dimension", inst ? "transforms" : "transform"},
                   where);
        if (!g.contains("path") || !g["path"].is_string()) fail(where + ".path", "is required");
        std::filesystem::path p = g["path"].get<std::string>();
        if (p.is_relative()) p = std::filesystem::path(base_) / p;
        ImportStats st;
        Mesh mesh;
        try {
          mesh = load_mesh(p.string(), &st);
        } catch (const Error& e) {
          throw Error(e.code(), what_ + ": " + where + ".path: " + e.what());
        }
        mesh.name = name;
        mesh.dimension = dimension(g, where);
        std::vector<Affine> xf;
        if (inst) {
          if (!g.contains("transforms") || !g["transforms"].is_array() || g["transforms"].empty())
            fail(where + ".transforms", "must be a non-empty array of transforms");
          for (size_t k = 0; k < g["transforms"].size(); ++k)
            xf.push_back(
                transform(g["transforms"][k], where + ".transforms[" + std::to_string(k) + "]"));
        } else if (g.contains("transform")) {
          xf.push_back(transform(g["transform"], where + ".transform"));
        }
        if (!inst) {  // one placement: transformed in place
          if (!xf.empty()) {
            for (size_t v = 0; v < mesh.vertex_count(); ++v) {
              const Vec3d w = xf[0].apply(mesh.vertex(v));
              for (int c = 0; c < 3; ++c) {
                mesh.positions[3 * v + size_t(c)] = float(w[c]);
                if (!std::isfinite(mesh.positions[3 * v + size_t(c)]))
                  fail(where, "the transform takes vertex " + std::to_string(v) + " out of range");
              }
            }
          }
          tris += mesh.triangle_count();
          scene.meshes.push_back(std::move(mesh));
          continue;
        }
        // Instances: one prototype, placed by each transform without a copy.
        tris += mesh.triangle_count() * xf.size();
        const uint32_t proto = uint32_t(scene.prototypes.size());
        scene.prototypes.push_back(std::move(mesh));
        for (const Affine& a : xf) scene.instances.push_back({proto, a});
        continue;
      }
      if (type == "grid") {
        // A W x H grid of vertices (row after row) as W-1 x H-1 quads (Embree's GRID geometry
        // in the form every engine takes).
        check_keys(g, {"type", "name", "width", "height", "positions", "transform", "dimension"},
                   where);
        const json& wj = require(g, "width", where);
        const json& hj = require(g, "height", where);
        if (!wj.is_number_unsigned() || wj.get<uint64_t>() < 2 || wj.get<uint64_t>() > (1u << 16))
          fail(where + ".width", "must be an integer in [2, 65536]");
        if (!hj.is_number_unsigned() || hj.get<uint64_t>() < 2 || hj.get<uint64_t>() > (1u << 16))
          fail(where + ".height", "must be an integer in [2, 65536]");
        const uint32_t W = wj.get<uint32_t>(), H = hj.get<uint32_t>();
        const json& pos = require(g, "positions", where);
        if (!pos.is_array() || pos.size() != uint64_t(W) * H)
          fail(where + ".positions", "must hold width x height = " +
                                         std::to_string(uint64_t(W) * H) + " [x, y, z] points");
        Mesh m;
        m.name = name;
        m.dimension = dimension(g, where);
        const Affine a =
            g.contains("transform") ? transform(g["transform"], where + ".transform") : Affine{};
        for (size_t k = 0; k < pos.size(); ++k) {
          const Vec3d v = a.apply(vec3(pos[k], where + ".positions[" + std::to_string(k) + "]"));
          m.positions.insert(m.positions.end(), {float(v.x), float(v.y), float(v.z)});
        }
        for (uint32_t y = 0; y + 1 < H; ++y)
          for (uint32_t x = 0; x + 1 < W; ++x)
            m.quads.insert(m.quads.end(),
                           {y * W + x, y * W + x + 1, (y + 1) * W + x + 1, (y + 1) * W + x});
        if (Status st = validate(m); !st.ok()) fail(where, st.message());
        tris += 2 * m.quad_count();
        scene.meshes.push_back(std::move(m));
        continue;
      }
      if (type == "subdivision") {
        check_keys(g,
                   {"type", "name", "path", "positions", "faces", "creases", "corners", "boundary",
                    "level_per_voxel", "transform"},
                   where);
        SubdivisionMesh m;
        m.name = name;
        if (g.contains("path")) {
          if (g.contains("positions") || g.contains("faces"))
            fail(where + ".path", "give either path or positions and faces");
          if (!g["path"].is_string()) fail(where + ".path", "must be a string");
          std::filesystem::path p = g["path"].get<std::string>();
          if (p.is_relative()) p = std::filesystem::path(base_) / p;
          Mesh mesh;
          try {
            mesh = load_mesh(p.string());
          } catch (const Error& e) {
            throw Error(e.code(), what_ + ": " + where + ".path: " + e.what());
          }
          m.positions = mesh.positions;
          for (size_t t = 0; t < mesh.triangle_count(); ++t) {
            m.face_sizes.push_back(3);
            m.indices.insert(m.indices.end(), &mesh.triangles[3 * t], &mesh.triangles[3 * t] + 3);
          }
          for (size_t q = 0; q < mesh.quad_count(); ++q) {
            m.face_sizes.push_back(4);
            m.indices.insert(m.indices.end(), &mesh.quads[4 * q], &mesh.quads[4 * q] + 4);
          }
        } else {
          const json& pos = require(g, "positions", where);
          if (!pos.is_array()) fail(where + ".positions", "must be an array of [x, y, z]");
          for (size_t k = 0; k < pos.size(); ++k) {
            const Vec3d v = vec3(pos[k], where + ".positions[" + std::to_string(k) + "]");
            m.positions.insert(m.positions.end(), {float(v.x), float(v.y), float(v.z)});
          }
          const json& faces = require(g, "faces", where);
          if (!faces.is_array()) fail(where + ".faces", "must be an array of vertex index lists");
          for (size_t f = 0; f < faces.size(); ++f) {
            const std::string fw = where + ".faces[" + std::to_string(f) + "]";
            if (!faces[f].is_array()) fail(fw, "must be an array of vertex indices");
            m.face_sizes.push_back(uint32_t(faces[f].size()));
            for (size_t k = 0; k < faces[f].size(); ++k) {
              if (!faces[f][k].is_number_unsigned()) fail(fw, "must hold indices >= 0");
              m.indices.push_back(faces[f][k].get<uint32_t>());
            }
          }
        }
        auto weight = [&](const json& j, const std::string& w) {
          if (j.is_string() && j.get<std::string>() == "inf")
            return std::numeric_limits<float>::infinity();
          return float(number(j, w));
        };
        if (g.contains("creases")) {  // [[v0, v1, weight or "inf"], ...]
          const json& c = g["creases"];
          if (!c.is_array()) fail(where + ".creases", "must be an array of [v0, v1, weight]");
          for (size_t k = 0; k < c.size(); ++k) {
            const std::string cw = where + ".creases[" + std::to_string(k) + "]";
            if (!c[k].is_array() || c[k].size() != 3 || !c[k][0].is_number_unsigned() ||
                !c[k][1].is_number_unsigned())
              fail(cw, "must be [v0, v1, weight]");
            m.crease_edges.push_back(c[k][0].get<uint32_t>());
            m.crease_edges.push_back(c[k][1].get<uint32_t>());
            m.crease_weights.push_back(weight(c[k][2], cw));
          }
        }
        if (g.contains("corners")) {  // [[v, weight or "inf"], ...]
          const json& c = g["corners"];
          if (!c.is_array()) fail(where + ".corners", "must be an array of [v, weight]");
          for (size_t k = 0; k < c.size(); ++k) {
            const std::string cw = where + ".corners[" + std::to_string(k) + "]";
            if (!c[k].is_array() || c[k].size() != 2 || !c[k][0].is_number_unsigned())
              fail(cw, "must be [v, weight]");
            m.crease_vertices.push_back(c[k][0].get<uint32_t>());
            m.vertex_crease_weights.push_back(weight(c[k][1], cw));
          }
        }
        if (g.contains("boundary")) {
          const std::string b = g["boundary"].is_string() ? g["boundary"].get<std::string>() : "";
          const char* names[] = {"none", "smooth", "pin-corners", "pin-boundary", "pin-all"};
          int found = -1;
          for (int k = 0; k < 5; ++k)
            if (b == names[k]) found = k;
          if (found < 0)
            fail(where + ".boundary",
                 "must be one of none, smooth, pin-corners, pin-boundary, pin-all");
          m.boundary = SubdivisionMesh::Boundary(found);
        }
        if (g.contains("level_per_voxel"))
          m.level_per_voxel = float(positive(g["level_per_voxel"], where + ".level_per_voxel"));
        if (g.contains("transform")) {
          const Affine a = transform(g["transform"], where + ".transform");
          for (size_t v = 0; v < m.vertex_count(); ++v) {
            const Vec3d w =
                a.apply({m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]});
            for (int c = 0; c < 3; ++c) m.positions[3 * v + size_t(c)] = float(w[c]);
          }
        }
        if (Status st = validate(m); !st.ok()) fail(where, st.message());
        scene.subdivision.push_back(std::move(m));
        continue;
      }
      if (type == "points") {
        // Spheres or (oriented) discs: one analytic primitive per point.
        check_keys(g, {"type", "name", "shape", "points", "normals"}, where);
        const std::string shape = g.contains("shape") && g["shape"].is_string()
                                      ? g["shape"].get<std::string>()
                                      : "sphere";
        if (shape != "sphere" && shape != "disc")
          fail(where + ".shape", "'" + shape + "' is not one of sphere, disc");
        const std::vector<float> p = floats4(require(g, "points", where), where + ".points");
        const bool disc = shape == "disc";
        if (disc && (!g.contains("normals") || !g["normals"].is_array() ||
                     g["normals"].size() != p.size() / 4))
          fail(where + ".normals", "discs need one [nx, ny, nz] normal per point");
        for (size_t k = 0; k < p.size() / 4; ++k) {
          Analytic s;
          s.kind = disc ? Analytic::Kind::kDisc : Analytic::Kind::kSphere;
          s.name = name + " #" + std::to_string(k);
          s.a = p[4 * k + 3];
          s.transform = Affine::translation({p[4 * k], p[4 * k + 1], p[4 * k + 2]});
          const std::string pw = where + ".points[" + std::to_string(k) + "]";
          if (disc)
            s.transform =
                orient_z(vec3(g["normals"][k], where + ".normals[" + std::to_string(k) + "]"),
                         where + ".normals[" + std::to_string(k) + "]")
                    .then(s.transform);
          if (Status st = validate(s); !st.ok()) fail(pw, st.message());
          scene.analytic.push_back(s);
        }
        continue;
      }
      if (type == "curves") {
        check_keys(g,
                   {"type", "name", "basis", "shape", "points", "tangents", "normals", "segments",
                    "dimension"},
                   where);
        Curves c;
        c.name = name;
        c.dimension = dimension(g, where);
        if (g.contains("shape")) {
          const std::string sh = g["shape"].is_string() ? g["shape"].get<std::string>() : "";
          if (sh != "round" && sh != "ribbon") fail(where + ".shape", "must be round or ribbon");
          c.shape = sh == "ribbon" ? Curves::Shape::kRibbon : Curves::Shape::kRound;
        }
        if (g.contains("normals")) {
          const json& nj = g["normals"];
          if (!nj.is_array()) fail(where + ".normals", "must be an array of [nx, ny, nz]");
          for (size_t k = 0; k < nj.size(); ++k) {
            const Vec3d n = vec3(nj[k], where + ".normals[" + std::to_string(k) + "]");
            c.normals.insert(c.normals.end(), {float(n.x), float(n.y), float(n.z)});
          }
        }
        if (g.contains("basis")) {
          if (!g["basis"].is_string()) fail(where + ".basis", "must be a string");
          const auto b = parse_curve_basis(g["basis"].get<std::string>());
          if (!b)
            fail(where + ".basis", "'" + g["basis"].get<std::string>() +
                                       "' is not one of linear, bezier, bspline, catmull-rom, "
                                       "hermite");
          c.basis = *b;
        }
        c.points = floats4(require(g, "points", where), where + ".points");
        if (g.contains("tangents")) c.tangents = floats4(g["tangents"], where + ".tangents");
        const size_t n = c.points.size() / 4, per = size_t(points_per_segment(c.basis));
        if (g.contains("segments")) {
          const json& sg = g["segments"];
          if (!sg.is_array()) fail(where + ".segments", "must be an array of indices");
          for (size_t k = 0; k < sg.size(); ++k) {
            if (!sg[k].is_number_unsigned())
              fail(where + ".segments[" + std::to_string(k) + "]", "must be an index >= 0");
            c.segments.push_back(sg[k].get<uint32_t>());
          }
        } else {  // consecutive: Bezier chains share ends (0, 3, 6, ...), the others step by 1
          const size_t stride = c.basis == Curves::Basis::kBezier ? 3 : 1;
          for (size_t k = 0; k + per <= n; k += stride) c.segments.push_back(uint32_t(k));
        }
        if (Status st = validate(c); !st.ok()) fail(where, st.message());
        scene.curves.push_back(std::move(c));
        continue;
      }
      const auto kind = parse_analytic_kind(type);
      if (!kind)
        fail(where + ".type",
             "'" + type +
                 "' is not one of mesh, instances, grid, subdivision, curves, points, "
                 "sphere, ellipsoid, box, cylinder, cone, capsule, torus, disc");
      Analytic s;
      s.kind = *kind;
      s.name = name;
      Vec3d centre{0, 0, 0};
      switch (*kind) {
        case Analytic::Kind::kSphere:
          check_keys(g, {"type", "name", "radius", "center", "transform"}, where);
          s.a = positive(require(g, "radius", where), where + ".radius");
          break;
        case Analytic::Kind::kEllipsoid: {
          check_keys(g, {"type", "name", "radii", "center", "transform"}, where);
          const Vec3d r = vec3(require(g, "radii", where), where + ".radii");
          s.a = r.x, s.b = r.y, s.c = r.z;
          break;
        }
        case Analytic::Kind::kBox: {
          check_keys(g, {"type", "name", "size", "center", "transform"}, where);
          const Vec3d r = vec3(require(g, "size", where), where + ".size");
          s.a = r.x / 2, s.b = r.y / 2, s.c = r.z / 2;
          break;
        }
        case Analytic::Kind::kCylinder:
        case Analytic::Kind::kCone:
          check_keys(g, {"type", "name", "radius", "height", "center", "transform"}, where);
          s.a = positive(require(g, "radius", where), where + ".radius");
          s.b = positive(require(g, "height", where), where + ".height") / 2;
          break;
        case Analytic::Kind::kCapsule:
          check_keys(g, {"type", "name", "radius", "length", "center", "transform"}, where);
          s.a = positive(require(g, "radius", where), where + ".radius");
          s.b = positive(require(g, "length", where), where + ".length") / 2;
          break;
        case Analytic::Kind::kDisc:
          check_keys(g, {"type", "name", "radius", "center", "normal", "transform"}, where);
          s.a = positive(require(g, "radius", where), where + ".radius");
          break;
        case Analytic::Kind::kTorus:
          check_keys(g, {"type", "name", "major_radius", "minor_radius", "center", "transform"},
                     where);
          s.a = positive(require(g, "major_radius", where), where + ".major_radius");
          s.b = positive(require(g, "minor_radius", where), where + ".minor_radius");
          break;
      }
      if (g.contains("center")) centre = vec3(g["center"], where + ".center");
      s.transform = Affine::translation(centre);
      if (g.contains("normal"))
        s.transform =
            orient_z(vec3(g["normal"], where + ".normal"), where + ".normal").then(s.transform);
      if (g.contains("transform"))
        s.transform = s.transform.then(transform(g["transform"], where + ".transform"));
      if (Status st = validate(s); !st.ok()) fail(where, st.message());
      scene.analytic.push_back(s);
    }
    if (scene.empty()) fail("geometry", "the scene has no geometry");
    if (Status st = validate(scene); !st.ok()) throw Error(st.code(), what_ + ": " + st.message());
    if (triangles) *triangles = tris;
    return scene;
  }

  const json& require(const json& g, const char* key, const std::string& where) const {
    if (!g.contains(key)) fail(where + "." + key, "is required");
    return g[key];
  }

 private:
  std::string what_, base_;
};

}  // namespace

Scene parse_scene(const std::string& text, const std::string& base_dir, const std::string& what,
                  size_t* triangles) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::parse_error& e) {
    throw Error(StatusCode::kInvalidArgument,
                what + ": not valid JSON at byte " + std::to_string(e.byte) + ": " + e.what());
  }
  return Reader(what, base_dir).read(root, triangles);
}

Scene load_scene(const std::string& path, size_t* triangles) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(StatusCode::kNotFound, path + ": cannot open the scene file");
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string dir = std::filesystem::path(path).parent_path().string();
  return parse_scene(ss.str(), dir.empty() ? "." : dir, path, triangles);
}

}  // namespace topovox::io
