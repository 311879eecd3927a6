// Scenes: affine placements, the scene's validation gate (every part, instances, limits), its
// meshes with instances expanded, and its bounds.
#include <algorithm>
#include <cmath>
#include <string>

#include "geometry/curve_cubics.h"
#include "topovox/scene.h"

namespace topovox {

Vec3d Affine::apply(const Vec3d& p) const {
  return {m[0] * p.x + m[1] * p.y + m[2] * p.z + m[3], m[4] * p.x + m[5] * p.y + m[6] * p.z + m[7],
          m[8] * p.x + m[9] * p.y + m[10] * p.z + m[11]};
}

Vec3d Affine::apply_linear(const Vec3d& v) const {
  return {m[0] * v.x + m[1] * v.y + m[2] * v.z, m[4] * v.x + m[5] * v.y + m[6] * v.z,
          m[8] * v.x + m[9] * v.y + m[10] * v.z};
}

Affine Affine::translation(const Vec3d& t) {
  Affine a;
  a.m[3] = t.x, a.m[7] = t.y, a.m[11] = t.z;
  return a;
}

Affine Affine::scaling(const Vec3d& s) {
  Affine a;
  a.m[0] = s.x, a.m[5] = s.y, a.m[10] = s.z;
  return a;
}

Affine Affine::then(const Affine& next) const {
  Affine r;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 4; ++j) {
      double v = j == 3 ? next.m[4 * i + 3] : 0;
      for (int k = 0; k < 3; ++k) v += next.m[4 * i + k] * m[4 * k + j];
      r.m[4 * i + j] = v;
    }
  }
  return r;
}

bool Primitive::may_meet(const Box3d& /*box*/) const {
  return true;
}

namespace {

// Every material index names one of the scene's materials (index 0 only when it has none), and
// the materials' numbers are finite. Messages name the geometry and the field.
Status check_materials(const Scene& scene) {
  const uint64_t count = std::max<uint64_t>(1, scene.materials.size());
  auto out_of_range = [&](const std::string& field, uint64_t value) {
    return Status{StatusCode::kInvalidArgument,
                  field + " = " + std::to_string(value) + " is out of range (the scene has " +
                      std::to_string(scene.materials.size()) + " materials)"};
  };
  auto check_mesh = [&](const Mesh& m, const std::string& where) {
    const std::string who = where + (m.name.empty() ? "" : " ('" + m.name + "')");
    if (m.material >= count) return out_of_range(who + ".material", m.material);
    for (size_t f = 0; f < m.face_materials.size(); ++f)
      if (m.face_materials[f] >= count)
        return out_of_range(who + ".face_materials[" + std::to_string(f) + "]",
                            m.face_materials[f]);
    return Status::Ok();
  };
  auto indexed = [](const char* what, size_t i) {
    return std::string("scene.") + what + "[" + std::to_string(i) + "]";
  };
  for (size_t i = 0; i < scene.meshes.size(); ++i)
    if (Status s = check_mesh(scene.meshes[i], indexed("meshes", i)); !s.ok()) return s;
  for (size_t i = 0; i < scene.prototypes.size(); ++i)
    if (Status s = check_mesh(scene.prototypes[i], indexed("prototypes", i)); !s.ok()) return s;
  for (size_t i = 0; i < scene.instances.size(); ++i)
    if (scene.instances[i].material && *scene.instances[i].material >= count)
      return out_of_range(indexed("instances", i) + ".material", *scene.instances[i].material);
  for (size_t i = 0; i < scene.analytic.size(); ++i)
    if (scene.analytic[i].material >= count)
      return out_of_range(indexed("analytic", i) + ".material", scene.analytic[i].material);
  for (size_t i = 0; i < scene.curves.size(); ++i)
    if (scene.curves[i].material >= count)
      return out_of_range(indexed("curves", i) + ".material", scene.curves[i].material);
  for (size_t i = 0; i < scene.subdivision.size(); ++i)
    if (scene.subdivision[i].material >= count)
      return out_of_range(indexed("subdivision", i) + ".material", scene.subdivision[i].material);
  if (!scene.primitive_materials.empty() &&
      scene.primitive_materials.size() != scene.primitives.size())
    return {StatusCode::kInvalidArgument,
            "scene.primitive_materials has " + std::to_string(scene.primitive_materials.size()) +
                " entries; it must be empty or one per user primitive (" +
                std::to_string(scene.primitives.size()) + ")"};
  for (size_t i = 0; i < scene.primitive_materials.size(); ++i)
    if (scene.primitive_materials[i] >= count)
      return out_of_range(indexed("primitive_materials", i), scene.primitive_materials[i]);
  for (size_t i = 0; i < scene.materials.size(); ++i) {
    const Material& m = scene.materials[i];
    for (size_t k = 0; k < 4; ++k)
      if (!std::isfinite(m.base_color[k]))
        return {StatusCode::kInvalidArgument,
                indexed("materials", i) + ".base_color[" + std::to_string(k) + "] is not finite"};
    for (size_t k = 0; k < 6; ++k)
      if (!std::isfinite(m.uv_transform[k]))
        return {StatusCode::kInvalidArgument,
                indexed("materials", i) + ".uv_transform[" + std::to_string(k) + "] is not finite"};
  }
  return Status::Ok();
}

}  // namespace

Status validate(const Scene& scene, uint64_t max_primitives) {
  if (scene.empty()) return {StatusCode::kInvalidArgument, "scene: it has no geometry"};
  uint64_t total = 0;
  for (const Mesh& m : scene.meshes) {
    if (Status s = validate(m, max_primitives); !s.ok()) return s;
    total += m.triangle_count() + m.quad_count();
  }
  for (const Mesh& m : scene.prototypes)
    if (Status s = validate(m, max_primitives); !s.ok()) return s;
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const Instance& inst = scene.instances[i];
    const std::string where = "scene.instances[" + std::to_string(i) + "]";
    if (inst.prototype >= scene.prototypes.size())
      return {StatusCode::kInvalidArgument,
              where + ".prototype = " + std::to_string(inst.prototype) + " is out of range (" +
                  std::to_string(scene.prototypes.size()) + " prototypes)"};
    for (size_t k = 0; k < inst.transform.m.size(); ++k)
      if (!std::isfinite(inst.transform.m[k]))
        return {StatusCode::kInvalidArgument,
                where + ".transform[" + std::to_string(k) + "] is not finite"};
    const Mesh& p = scene.prototypes[inst.prototype];
    total += p.triangle_count() + p.quad_count();
    for (size_t v = 0; v < p.vertex_count(); ++v) {
      const Vec3d w = inst.transform.apply(p.vertex(v));
      if (!std::isfinite(w.x) || !std::isfinite(w.y) || !std::isfinite(w.z))
        return {StatusCode::kInvalidArgument,
                where + ".transform takes vertex " + std::to_string(v) + " out of range"};
    }
  }
  for (const Analytic& a : scene.analytic)
    if (Status s = validate(a); !s.ok()) return s;
  total += scene.analytic.size() + scene.primitives.size();
  for (const Curves& c : scene.curves) {
    if (Status s = validate(c); !s.ok()) return s;
    total += c.segments.size();
  }
  for (const SubdivisionMesh& m : scene.subdivision) {
    if (Status s = validate(m); !s.ok()) return s;
    total += m.face_sizes.size();
  }
  for (size_t i = 0; i < scene.primitives.size(); ++i) {
    if (!scene.primitives[i])
      return {StatusCode::kInvalidArgument, "scene.primitives[" + std::to_string(i) + "] is null"};
    const Box3d b = scene.primitives[i]->bounds();
    for (int a = 0; a < 3; ++a)
      if (!std::isfinite(b.lo[a]) || !std::isfinite(b.hi[a]) || b.lo[a] > b.hi[a])
        return {StatusCode::kInvalidArgument,
                "scene.primitives[" + std::to_string(i) + "]: bounds() is empty or not finite"};
  }
  if (total > max_primitives)
    return {StatusCode::kResourceExhausted, "scene: " + std::to_string(total) +
                                                " primitives exceed the limit of " +
                                                std::to_string(max_primitives)};
  return check_materials(scene);
}

std::vector<Mesh> scene_meshes(const Scene& scene) {
  std::vector<Mesh> out = scene.meshes;
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const Instance& inst = scene.instances[i];
    Mesh m = scene.prototypes[inst.prototype];
    m.name += " #" + std::to_string(i);
    for (size_t v = 0; v < m.vertex_count(); ++v) {
      const Vec3d w = inst.transform.apply(m.vertex(v));
      for (int c = 0; c < 3; ++c) m.positions[3 * v + size_t(c)] = float(w[c]);
    }
    out.push_back(std::move(m));
  }
  return out;
}

Box3d scene_bounds(const Scene& scene) {
  Box3d b;
  for (const Mesh& m : scene.meshes) {
    const Box3d mb = referenced_bounds(m);
    if (!mb.empty()) b.extend(mb.lo), b.extend(mb.hi);
  }
  for (const Instance& inst : scene.instances) {
    const Mesh& p = scene.prototypes[inst.prototype];
    for (uint32_t i : p.triangles) b.extend(inst.transform.apply(p.vertex(i)));
    for (uint32_t i : p.quads) b.extend(inst.transform.apply(p.vertex(i)));
  }
  for (const Analytic& a : scene.analytic) {
    const Box3d ab = make_primitive(a)->bounds();
    b.extend(ab.lo), b.extend(ab.hi);
  }
  for (const auto& p : scene.primitives) {
    const Box3d pb = p->bounds();
    b.extend(pb.lo), b.extend(pb.hi);
  }
  for (const Curves& c : scene.curves) {
    Box3d cb = curve_bounds(c);
    const double r = max_radius(c);  // tubes reach their radius past the centre line
    cb.lo = {cb.lo.x - r, cb.lo.y - r, cb.lo.z - r};
    cb.hi = {cb.hi.x + r, cb.hi.y + r, cb.hi.z + r};
    b.extend(cb.lo), b.extend(cb.hi);
  }
  for (const SubdivisionMesh& m : scene.subdivision)
    for (size_t v = 0; v < m.vertex_count(); ++v)
      b.extend({m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]});
  return b;
}

}  // namespace topovox
