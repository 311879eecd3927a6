// The scene readers of shapes without triangles: the analytic primitives, "points" (one sphere or
// disc per point) and "curves" (1D curves, round tubes or ribbons).
#include <array>

#include "scene_readers.h"

namespace topovox::io::scene_input {

namespace {

// The fields of one analytic kind besides "center" and "transform", read into s.a, s.b, s.c.
void analytic_size(const Fields& f, const GeometryEntry& e, Analytic& s) {
  const json& g = e.g;
  const std::string& where = e.where;
  switch (s.kind) {
    case Analytic::Kind::kSphere:
      f.check_keys(g, {"type", "name", "material", "color", "radius", "center", "transform"},
                   where);
      s.a = f.positive(f.require(g, "radius", where), where + ".radius");
      break;
    case Analytic::Kind::kEllipsoid: {
      f.check_keys(g, {"type", "name", "material", "color", "radii", "center", "transform"}, where);
      const Vec3d r = f.vec3(f.require(g, "radii", where), where + ".radii");
      s.a = r.x, s.b = r.y, s.c = r.z;
      break;
    }
    case Analytic::Kind::kBox: {
      f.check_keys(g, {"type", "name", "material", "color", "size", "center", "transform"}, where);
      const Vec3d r = f.vec3(f.require(g, "size", where), where + ".size");
      s.a = r.x / 2, s.b = r.y / 2, s.c = r.z / 2;
      break;
    }
    case Analytic::Kind::kCylinder:
    case Analytic::Kind::kCone:
      f.check_keys(g,
                   {"type", "name", "material", "color", "radius", "height", "center", "transform"},
                   where);
      s.a = f.positive(f.require(g, "radius", where), where + ".radius");
      s.b = f.positive(f.require(g, "height", where), where + ".height") / 2;
      break;
    case Analytic::Kind::kCapsule:
      f.check_keys(g,
                   {"type", "name", "material", "color", "radius", "length", "center", "transform"},
                   where);
      s.a = f.positive(f.require(g, "radius", where), where + ".radius");
      s.b = f.positive(f.require(g, "length", where), where + ".length") / 2;
      break;
    case Analytic::Kind::kDisc:
      f.check_keys(g,
                   {"type", "name", "material", "color", "radius", "center", "normal", "transform"},
                   where);
      s.a = f.positive(f.require(g, "radius", where), where + ".radius");
      break;
    case Analytic::Kind::kTorus:
      f.check_keys(g,
                   {"type", "name", "material", "color", "major_radius", "minor_radius", "center",
                    "transform"},
                   where);
      s.a = f.positive(f.require(g, "major_radius", where), where + ".major_radius");
      s.b = f.positive(f.require(g, "minor_radius", where), where + ".minor_radius");
      break;
  }
}

// "segments" (indices of each segment's first point), or consecutive segments when absent.
void curve_segments(const Fields& f, const GeometryEntry& e, Curves& c) {
  const size_t n = c.points.size() / 4, per = size_t(points_per_segment(c.basis));
  if (e.g.contains("segments")) {
    const json& sg = e.g["segments"];
    if (!sg.is_array()) f.fail(e.where + ".segments", "must be an array of indices");
    for (size_t k = 0; k < sg.size(); ++k) {
      c.segments.push_back(f.index(sg[k], e.where + ".segments[" + std::to_string(k) + "]"));
    }
  } else {  // consecutive: Bezier chains share ends (0, 3, 6, ...), the others step by 1
    const size_t stride = c.basis == Curves::Basis::kBezier ? 3 : 1;
    for (size_t k = 0; k + per <= n; k += stride) c.segments.push_back(uint32_t(k));
  }
}

}  // namespace

void read_analytic(const Fields& f, const GeometryEntry& e, Analytic::Kind kind, Scene& scene) {
  const json& g = e.g;
  Analytic s;
  s.kind = kind;
  s.name = e.name;
  analytic_size(f, e, s);
  if (const std::optional<uint32_t> material = material_of(f, e)) s.material = *material;
  Vec3d centre{0, 0, 0};
  if (g.contains("center")) centre = f.vec3(g["center"], e.where + ".center");
  s.transform = Affine::translation(centre);
  if (g.contains("normal"))
    s.transform =
        f.orient_z(f.vec3(g["normal"], e.where + ".normal"), e.where + ".normal").then(s.transform);
  if (g.contains("transform"))
    s.transform = f.finite(s.transform.then(f.transform(g["transform"], e.where + ".transform")),
                           e.where + ".transform");
  if (Status st = validate(s); !st.ok()) f.fail(e.where, st.message());
  scene.analytic.push_back(s);
}

// Spheres or (oriented) discs: one analytic primitive per point.
void read_points(const Fields& f, const GeometryEntry& e, Scene& scene) {
  const json& g = e.g;
  const std::string& where = e.where;
  f.check_keys(g, {"type", "name", "material", "color", "shape", "points", "normals"}, where);
  const std::string shape =
      g.contains("shape") && g["shape"].is_string() ? g["shape"].get<std::string>() : "sphere";
  if (shape != "sphere" && shape != "disc")
    f.fail(where + ".shape", "'" + shape + "' is not one of sphere, disc");
  const std::vector<float> p = f.floats4(f.require(g, "points", where), where + ".points");
  const bool disc = shape == "disc";
  const uint32_t material = material_of(f, e).value_or(0);
  if (disc &&
      (!g.contains("normals") || !g["normals"].is_array() || g["normals"].size() != p.size() / 4))
    f.fail(where + ".normals", "discs need one [nx, ny, nz] normal per point");
  for (size_t k = 0; k < p.size() / 4; ++k) {
    Analytic s;
    s.kind = disc ? Analytic::Kind::kDisc : Analytic::Kind::kSphere;
    s.name = e.name + " #" + std::to_string(k);
    s.a = p[4 * k + 3];
    s.material = material;
    s.transform = Affine::translation({p[4 * k], p[4 * k + 1], p[4 * k + 2]});
    const std::string pw = where + ".points[" + std::to_string(k) + "]";
    if (disc) {
      const std::string nw = where + ".normals[" + std::to_string(k) + "]";
      s.transform = f.orient_z(f.vec3(g["normals"][k], nw), nw).then(s.transform);
    }
    if (Status st = validate(s); !st.ok()) f.fail(pw, st.message());
    scene.analytic.push_back(s);
  }
}

void read_curves(const Fields& f, const GeometryEntry& e, Scene& scene) {
  const json& g = e.g;
  const std::string& where = e.where;
  f.check_keys(g,
               {"type", "name", "material", "color", "basis", "shape", "points", "tangents",
                "normals", "segments", "dimension"},
               where);
  Curves c;
  c.name = e.name;
  c.dimension = f.dimension(g, where);
  if (const std::optional<uint32_t> material = material_of(f, e)) c.material = *material;
  if (g.contains("shape")) {
    const std::string sh = g["shape"].is_string() ? g["shape"].get<std::string>() : "";
    if (sh != "round" && sh != "ribbon") f.fail(where + ".shape", "must be round or ribbon");
    c.shape = sh == "ribbon" ? Curves::Shape::kRibbon : Curves::Shape::kRound;
  }
  if (g.contains("normals")) {
    const json& nj = g["normals"];
    if (!nj.is_array()) f.fail(where + ".normals", "must be an array of [nx, ny, nz]");
    for (size_t k = 0; k < nj.size(); ++k) {
      const std::string nw = where + ".normals[" + std::to_string(k) + "]";
      const std::array<float, 3> n = f.floats3(f.vec3(nj[k], nw), nw);
      c.normals.insert(c.normals.end(), n.begin(), n.end());
    }
  }
  if (g.contains("basis")) {
    if (!g["basis"].is_string()) f.fail(where + ".basis", "must be a string");
    const auto b = parse_curve_basis(g["basis"].get<std::string>());
    if (!b)
      f.fail(where + ".basis", "'" + g["basis"].get<std::string>() +
                                   "' is not one of linear, bezier, bspline, catmull-rom, "
                                   "hermite");
    c.basis = *b;
  }
  c.points = f.floats4(f.require(g, "points", where), where + ".points");
  if (g.contains("tangents")) c.tangents = f.floats4(g["tangents"], where + ".tangents");
  curve_segments(f, e, c);
  if (Status st = validate(c); !st.ok()) f.fail(where, st.message());
  scene.curves.push_back(std::move(c));
}

}  // namespace topovox::io::scene_input
