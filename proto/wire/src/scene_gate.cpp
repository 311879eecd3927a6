// The scene gate: untrusted Scene messages (every kind) checked field by field into core scenes.
#include <cmath>
#include <optional>
#include <string>

#include "enum_tables.h"
#include "field_errors.h"
#include "scene_attributes.h"
#include "topovox/wire/client_text.h"
#include "topovox/wire/scene.h"

namespace topovox::wire {

namespace {

// A transform message: 0 values (identity, *out stays empty) or 12 finite ones.
Status transform_from_proto(const v1::Transform& t, const std::string& where,
                            std::optional<Affine>* out) {
  const int nt = t.m_size();
  if (nt != 0 && nt != 12)
    return invalid(where + ".m: has " + std::to_string(nt) +
                   " values; give 0 (identity) or 12 (3x4 row-major)");
  for (int k = 0; k < nt; ++k)
    if (!std::isfinite(t.m(k)))
      return invalid(where + ".m[" + std::to_string(k) + "] is not finite");
  out->reset();
  if (nt == 12) {
    Affine a;
    for (size_t k = 0; k < 12; ++k) a.m[k] = t.m(int(k));
    *out = a;
  }
  return Status::Ok();
}

// Maps 3-float positions through `a` in double and rounds to float (as the JSON reader does).
Status transform_positions(const Affine& a, const std::string& where, std::vector<float>& pos) {
  for (size_t v = 0; v < pos.size() / 3; ++v) {
    const Vec3d w = a.apply({pos[3 * v], pos[3 * v + 1], pos[3 * v + 2]});
    for (int r = 0; r < 3; ++r) {
      const float f = float(w[r]);
      if (!std::isfinite(f))
        return invalid(where + ": maps vertex " + std::to_string(v) +
                       " to a non-finite (or float-overflowing) position");
      pos[3 * v + size_t(r)] = f;
    }
  }
  return Status::Ok();
}

// A core validation message ("curves: segments[3] = ...") re-rooted at the proto field `where`
// ("scene.curves[0].segments[3] = ..."). The core object was validated without a name, so its
// message is "<kind>: <field or sentence>".
Status at_field(const Status& s, const std::string& where) {
  if (s.ok()) return s;
  const std::string& msg = s.message();
  const size_t colon = msg.find(": ");
  const std::string rest = colon == std::string::npos ? msg : msg.substr(colon + 2);
  const bool sentence = rest.rfind("has ", 0) == 0;
  return {s.code(), where + (sentence ? ": " : ".") + rest};
}

Status dimension_from_proto(v1::Dimension d, const std::string& where, Dimension* out) {
  const std::optional<Dimension> dimension = to_core(kDimensions, d);
  if (!dimension)
    return invalid(where + ".effective_dimension = " + std::to_string(int(d)) +
                   " is not a known dimension (0 auto, 1 curve, 2 surface)");
  *out = *dimension;
  return Status::Ok();
}

// A mesh in its own coordinates (its transform not applied), validated.
Status mesh_from_proto(const v1::TriangleMesh& m, const std::string& where, uint64_t max_primitives,
                       Mesh* out) {
  Mesh mesh;
  mesh.name = printable(m.name());  // names are for messages: escaped and cut once, here
  if (Status s = dimension_from_proto(m.effective_dimension(), where, &mesh.dimension); !s.ok())
    return s;
  mesh.positions.assign(m.positions().begin(), m.positions().end());
  mesh.triangles.assign(m.triangles().begin(), m.triangles().end());
  mesh.quads.assign(m.quads().begin(), m.quads().end());
  if (Status s = mesh_attributes_from_proto(m, where, &mesh); !s.ok()) return s;
  if (Status s = validate(mesh, max_primitives); !s.ok())
    return {s.code(), where + ": " + s.message()};
  *out = std::move(mesh);
  return Status::Ok();
}

Status analytic_from_proto(const v1::Analytic& p, const std::string& where, Analytic* out) {
  const int kind = int(p.kind());
  if (kind == v1::ANALYTIC_KIND_UNSPECIFIED)
    return invalid(where +
                   ".kind is required (sphere, ellipsoid, box, cylinder, cone, capsule, "
                   "torus, disc)");
  if (kind < v1::ANALYTIC_KIND_SPHERE || kind > v1::ANALYTIC_KIND_DISC)
    return invalid(where + ".kind = " + std::to_string(kind) + " is not a known analytic kind");
  Analytic a;
  a.kind = Analytic::Kind(kind - v1::ANALYTIC_KIND_SPHERE);
  a.a = p.a();
  a.b = p.b();
  a.c = p.c();
  a.material = p.material();
  std::optional<Affine> t;
  if (Status s = transform_from_proto(p.transform(), where + ".transform", &t); !s.ok()) return s;
  if (t) a.transform = *t;
  if (Status s = validate(a); !s.ok()) return at_field(s, where);
  a.name = p.name().empty() ? where : printable(p.name());
  *out = std::move(a);
  return Status::Ok();
}

Status curves_from_proto(const v1::Curves& p, const std::string& where, Curves* out) {
  const int basis = int(p.basis());
  if (basis == v1::CURVE_BASIS_UNSPECIFIED)
    return invalid(where + ".basis is required (linear, bezier, bspline, catmull-rom, hermite)");
  if (basis < v1::CURVE_BASIS_LINEAR || basis > v1::CURVE_BASIS_HERMITE)
    return invalid(where + ".basis = " + std::to_string(basis) + " is not a known curve basis");
  Curves c;
  c.basis = Curves::Basis(basis - v1::CURVE_BASIS_LINEAR);
  if (Status s = dimension_from_proto(p.effective_dimension(), where, &c.dimension); !s.ok())
    return s;
  c.points.assign(p.points().begin(), p.points().end());
  c.tangents.assign(p.tangents().begin(), p.tangents().end());
  c.segments.assign(p.segments().begin(), p.segments().end());
  c.shape = p.ribbon() ? Curves::Shape::kRibbon : Curves::Shape::kRound;
  c.normals.assign(p.normals().begin(), p.normals().end());
  if (Status s = curve_attributes_from_proto(p, where, &c); !s.ok()) return s;
  if (Status s = validate(c); !s.ok()) return at_field(s, where);
  c.name = p.name().empty() ? where : printable(p.name());
  *out = std::move(c);
  return Status::Ok();
}

Status subdivision_from_proto(const v1::SubdivisionMesh& p, const std::string& where,
                              SubdivisionMesh* out) {
  SubdivisionMesh m;
  const std::optional<SubdivisionMesh::Boundary> boundary = to_core(kBoundaries, p.boundary());
  if (!boundary)
    return invalid(where + ".boundary = " + std::to_string(int(p.boundary())) +
                   " is not a known boundary rule");
  m.boundary = *boundary;
  m.level_per_voxel = p.has_level_per_voxel() ? p.level_per_voxel() : 1.0f;
  m.material = p.material();
  std::optional<Affine> t;
  if (Status s = transform_from_proto(p.transform(), where + ".transform", &t); !s.ok()) return s;
  m.positions.assign(p.positions().begin(), p.positions().end());
  m.face_sizes.assign(p.face_sizes().begin(), p.face_sizes().end());
  m.indices.assign(p.indices().begin(), p.indices().end());
  m.crease_edges.assign(p.crease_edges().begin(), p.crease_edges().end());
  m.crease_weights.assign(p.crease_weights().begin(), p.crease_weights().end());
  m.crease_vertices.assign(p.crease_vertices().begin(), p.crease_vertices().end());
  m.vertex_crease_weights.assign(p.vertex_crease_weights().begin(),
                                 p.vertex_crease_weights().end());
  if (Status s = validate(m); !s.ok()) return at_field(s, where);
  if (t)
    if (Status s = transform_positions(*t, where + ".transform", m.positions); !s.ok()) return s;
  m.name = p.name().empty() ? where : printable(p.name());
  *out = std::move(m);
  return Status::Ok();
}

uint64_t mesh_primitives(const v1::TriangleMesh& m) {
  return uint64_t(m.triangles_size() / 3) + uint64_t(m.quads_size() / 4);
}

Status over_limit(const char* what, uint64_t count, uint64_t limit) {
  return {StatusCode::kResourceExhausted, std::string("scene: ") + std::to_string(count) + " " +
                                              what + " exceed the server's limit of " +
                                              std::to_string(limit) + " (--max-triangles)"};
}

// Instances refer to meshes by index: checked first, since they decide the counts. Marks the
// meshes that are prototypes (voxelized only where their instances place them).
Status check_instances(const v1::Scene& scene, std::vector<char>* prototype) {
  prototype->assign(size_t(scene.meshes_size()), 0);
  for (int i = 0; i < scene.instances_size(); ++i) {
    const v1::Instances& in = scene.instances(i);
    const std::string where = field("scene.instances", size_t(i));
    if (in.mesh() >= uint32_t(scene.meshes_size()))
      return invalid(where + ".mesh = " + std::to_string(in.mesh()) + " is out of range (" +
                     std::to_string(scene.meshes_size()) + " meshes)");
    if (in.transforms_size() == 0) return invalid(where + ".transforms: needs at least one");
    (*prototype)[in.mesh()] = 1;
  }
  return Status::Ok();
}

// What a message's arrays become in memory: 4-byte elements, one object, its name.
template <class Core, class Message>
uint64_t arrays_bytes(const Message& m, uint64_t elements) {
  return 4 * elements + sizeof(Core) + m.name().size();
}

// Memory of one placed copy of mesh `m` in lattice space: each vertex in float and in double
// (the exact decisions need the double), its indices, and the placement itself.
uint64_t placed_copy_bytes(const v1::TriangleMesh& m) {
  return uint64_t(m.positions_size() / 3) * 3 * (sizeof(float) + sizeof(double)) +
         4 * uint64_t(m.triangles_size() + m.quads_size()) + 2 * sizeof(void*);
}

// The scene as the array lengths give it, before anything is copied.
struct SceneCounts {
  uint64_t primitives = 0, points = 0;
  uint64_t converted_bytes = sizeof(Scene);  // the core scene the gate builds
  uint64_t expanded_bytes = 0;               // the instances' copies placed by a job
};

// The primitives and control points of the scene counted from the array lengths, so that an
// oversized scene is refused before anything is copied. Each term is at most 2^31 * 2^31, and
// the sum is checked after every step, so nothing overflows.
Status count_primitives(const v1::Scene& scene, const std::vector<char>& prototype,
                        uint64_t max_primitives, SceneCounts* counts) {
  uint64_t& primitives = counts->primitives;
  uint64_t& points = counts->points;
  auto add = [&](uint64_t& total, uint64_t n) {
    total += n;
    return total <= max_primitives;
  };
  for (int i = 0; i < scene.meshes_size(); ++i)
    if (!prototype[size_t(i)] && !add(primitives, mesh_primitives(scene.meshes(i))))
      return over_limit("triangles and quads", primitives, max_primitives);
  for (const v1::Instances& in : scene.instances()) {
    const v1::TriangleMesh& m = scene.meshes(int(in.mesh()));
    const uint64_t copies = uint64_t(in.transforms_size());
    if (!add(primitives, mesh_primitives(m) * copies))
      return over_limit("triangles and quads (instanced copies included)", primitives,
                        max_primitives);
    // The copies' vertices are allocated by the server, unlike the message's own arrays.
    if (!add(points, uint64_t(m.positions_size() / 3) * copies))
      return over_limit("control points and instanced vertices", points, max_primitives);
  }
  if (!add(primitives, uint64_t(scene.analytic_size())))
    return over_limit("primitives (with the analytic ones)", primitives, max_primitives);
  for (const v1::Curves& c : scene.curves()) {
    if (!add(primitives, uint64_t(c.segments_size())))
      return over_limit("primitives (with the curve segments)", primitives, max_primitives);
    if (!add(points, uint64_t(c.points_size() / 4)))
      return over_limit("control points", points, max_primitives);
  }
  for (const v1::SubdivisionMesh& m : scene.subdivision_surfaces()) {
    if (!add(primitives, uint64_t(m.face_sizes_size())))
      return over_limit("primitives (with the subdivision faces)", primitives, max_primitives);
    if (!add(points, uint64_t(m.positions_size() / 3)))
      return over_limit("control points", points, max_primitives);
  }
  return Status::Ok();
}

// The memory the gate's scene takes and what placing its instances adds, from the array
// lengths (each at most 2^31 elements, so no sum overflows).
void count_bytes(const v1::Scene& scene, SceneCounts* counts) {
  uint64_t& bytes = counts->converted_bytes;
  for (const v1::TriangleMesh& m : scene.meshes())
    bytes +=
        arrays_bytes<Mesh>(m, uint64_t(m.positions_size() + m.triangles_size() + m.quads_size()));
  for (const v1::Instances& in : scene.instances()) {
    bytes += uint64_t(in.transforms_size()) * sizeof(Instance);
    counts->expanded_bytes +=
        uint64_t(in.transforms_size()) * placed_copy_bytes(scene.meshes(int(in.mesh())));
  }
  for (const v1::Analytic& a : scene.analytic()) bytes += sizeof(Analytic) + a.name().size();
  for (const v1::Curves& c : scene.curves())
    bytes += arrays_bytes<Curves>(
        c, uint64_t(c.points_size() + c.tangents_size() + c.normals_size() + c.segments_size()));
  for (const v1::SubdivisionMesh& m : scene.subdivision_surfaces())
    bytes += arrays_bytes<SubdivisionMesh>(
        m, uint64_t(m.positions_size() + m.face_sizes_size() + m.indices_size() +
                    m.crease_edges_size() + m.crease_weights_size() + m.crease_vertices_size() +
                    m.vertex_crease_weights_size()));
  bytes += attribute_message_bytes(scene);
}

// The job's memory while the gate runs (what the caller holds and the converted scene) and
// while the engine places the instances (the scene and their copies), against the budget.
Status check_memory(const SceneCounts& counts, const SceneLimits& limits) {
  const uint64_t budget = limits.memory_budget;
  if (limits.held_bytes + counts.converted_bytes > budget)
    return {StatusCode::kResourceExhausted,
            "scene: converting it takes about " + mib_text(counts.converted_bytes) +
                (limits.held_bytes > 0
                     ? " besides the " + mib_text(limits.held_bytes) + " of the parsed request"
                     : "") +
                ", over the per-job memory budget of " + mib_text(budget) +
                " (--memory-budget-mib)"};
  if (counts.converted_bytes + counts.expanded_bytes > budget)
    return {StatusCode::kResourceExhausted,
            "scene.instances: placing the instanced copies takes about " +
                mib_text(counts.expanded_bytes) + " besides the scene's " +
                mib_text(counts.converted_bytes) + ", over the per-job memory budget of " +
                mib_text(budget) + " (--memory-budget-mib)"};
  return Status::Ok();
}

// kCancelled or kDeadlineExceeded once `cancel` fires (OK without a token).
Status stop_requested(const CancelToken* cancel) {
  if (!cancel || !cancel->stop_requested()) return Status::Ok();
  try {
    cancel->check();
  } catch (const Error& e) {
    return e.status();
  }
  return {StatusCode::kCancelled, "cancelled"};
}

// The meshes (transforms applied) and the instances: each prototype once, placed by each
// transform without a copy (the engines transform its vertices straight into lattice space);
// validate(Scene) checks every placement.
Status meshes_from_proto(const v1::Scene& scene, const std::vector<char>& prototype,
                         const SceneLimits& limits, Scene* out) {
  const uint64_t max_primitives = limits.max_primitives;
  std::vector<Mesh> local(size_t(scene.meshes_size()));  // prototypes, in their own coordinates
  for (int i = 0; i < scene.meshes_size(); ++i) {
    const v1::TriangleMesh& m = scene.meshes(i);
    const std::string where = field("scene.meshes", size_t(i));
    std::optional<Affine> t;
    if (Status s = transform_from_proto(m.transform(), where + ".transform", &t); !s.ok()) return s;
    Mesh mesh;
    if (Status s = mesh_from_proto(m, where, max_primitives, &mesh); !s.ok()) return s;
    if (prototype[size_t(i)]) {
      local[size_t(i)] = std::move(mesh);  // only its instances are voxelized
      continue;
    }
    if (t)
      if (Status s = transform_positions(*t, where + ".transform", mesh.positions); !s.ok())
        return s;
    out->meshes.push_back(std::move(mesh));
  }
  std::vector<int64_t> proto_index(local.size(), -1);
  size_t copies = 0;
  for (const v1::Instances& in : scene.instances()) copies += size_t(in.transforms_size());
  out->instances.reserve(copies);
  for (int i = 0; i < scene.instances_size(); ++i) {
    const v1::Instances& in = scene.instances(i);
    const std::string where = field("scene.instances", size_t(i));
    if (proto_index[in.mesh()] < 0) {
      proto_index[in.mesh()] = int64_t(out->prototypes.size());
      out->prototypes.push_back(std::move(local[in.mesh()]));
    }
    for (int k = 0; k < in.transforms_size(); ++k) {
      if (k % 4096 == 0)
        if (Status s = stop_requested(limits.cancel); !s.ok()) return s;
      const std::string tw = where + ".transforms[" + std::to_string(k) + "]";
      std::optional<Affine> t;
      if (Status s = transform_from_proto(in.transforms(k), tw, &t); !s.ok()) return s;
      out->instances.push_back({uint32_t(proto_index[in.mesh()]), t ? *t : Affine{},
                                in.has_material() ? std::optional(in.material()) : std::nullopt});
    }
  }
  return Status::Ok();
}

// Every element of the repeated field `name` through `convert` (the element's proto path
// "scene.<name>[i]" names it in errors), appended to `out`.
template <class Message, class Core>
Status convert_all(const google::protobuf::RepeatedPtrField<Message>& in, const char* name,
                   Status (*convert)(const Message&, const std::string&, Core*),
                   std::vector<Core>& out) {
  out.reserve(out.size() + size_t(in.size()));
  for (int i = 0; i < in.size(); ++i) {
    Core c;
    if (Status s = convert(in.Get(i), field(name, size_t(i)), &c); !s.ok()) return s;
    out.push_back(std::move(c));
  }
  return Status::Ok();
}

// Bytes of a vector's storage (its capacity: what it holds, used or not).
template <class T>
uint64_t held(const std::vector<T>& v) {
  return v.capacity() * sizeof(T);
}

uint64_t mesh_bytes(const Mesh& m) {
  return sizeof(Mesh) + held(m.positions) + held(m.triangles) + held(m.quads) + held(m.uvs) +
         held(m.colors) + held(m.face_materials) + m.name.capacity();
}

// Memory the scene holds (what the scene cache counts): every array by its capacity, every
// object, names, prototypes and the instances' transforms.
uint64_t geometry_bytes(const Scene& scene) {
  uint64_t bytes = sizeof(Scene) + held(scene.meshes) + held(scene.prototypes) +
                   held(scene.instances) + held(scene.analytic) + held(scene.curves) +
                   held(scene.subdivision);
  for (const Mesh& m : scene.meshes) bytes += mesh_bytes(m) - sizeof(Mesh);
  for (const Mesh& m : scene.prototypes) bytes += mesh_bytes(m) - sizeof(Mesh);
  for (const Analytic& a : scene.analytic) bytes += a.name.capacity();
  for (const Curves& c : scene.curves)
    bytes += held(c.points) + held(c.tangents) + held(c.normals) + held(c.segments) +
             held(c.colors) + c.name.capacity();
  for (const SubdivisionMesh& m : scene.subdivision)
    bytes += held(m.positions) + held(m.face_sizes) + held(m.indices) + held(m.crease_edges) +
             held(m.crease_weights) + held(m.crease_vertices) + held(m.vertex_crease_weights) +
             m.name.capacity();
  return bytes + materials_bytes(scene.materials);
}

}  // namespace

Status scene_from_proto(const v1::Scene& scene, const SceneLimits& limits, SceneData* out) {
  if (scene.meshes_size() == 0 && scene.subdivision_surfaces_size() == 0 &&
      scene.curves_size() == 0 && scene.analytic_size() == 0)
    return invalid("scene: has no geometry (no meshes, subdivision_surfaces, curves or analytic)");
  std::vector<char> prototype;
  if (Status s = check_instances(scene, &prototype); !s.ok()) return s;
  if (Status s = check_material_indices(scene); !s.ok()) return s;
  SceneCounts counts;
  if (Status s = count_primitives(scene, prototype, limits.max_primitives, &counts); !s.ok())
    return s;
  count_bytes(scene, &counts);
  if (Status s = check_memory(counts, limits); !s.ok()) return s;
  SceneData data;
  data.primitives = counts.primitives;
  data.expanded_bytes = counts.expanded_bytes;
  Scene& converted = data.scene;
  // The textures get what the budget leaves besides the request and the converted geometry.
  const uint64_t used = limits.held_bytes + counts.converted_bytes;
  if (Status s =
          materials_from_proto(scene, limits, limits.memory_budget - used, &converted.materials);
      !s.ok())
    return s;
  if (Status s = meshes_from_proto(scene, prototype, limits, &converted); !s.ok()) return s;
  if (Status s =
          convert_all(scene.analytic(), "scene.analytic", analytic_from_proto, converted.analytic);
      !s.ok())
    return s;
  if (Status s = convert_all(scene.curves(), "scene.curves", curves_from_proto, converted.curves);
      !s.ok())
    return s;
  if (Status s = convert_all(scene.subdivision_surfaces(), "scene.subdivision_surfaces",
                             subdivision_from_proto, converted.subdivision);
      !s.ok())
    return s;
  if (Status s = stop_requested(limits.cancel); !s.ok()) return s;
  // The core's gate over the whole scene (counts, emptiness): every part passed it above, so
  // this only fails for a scene whose parts are fine but whose whole is not.
  if (Status s = validate(converted, limits.max_primitives); !s.ok()) return s;  // "scene: ..."
  data.bytes = geometry_bytes(converted);
  *out = std::move(data);
  return Status::Ok();
}

Status scene_from_proto(const v1::Scene& scene, uint64_t max_primitives, SceneData* out) {
  SceneLimits limits;
  limits.max_primitives = max_primitives;
  return scene_from_proto(scene, limits, out);
}

}  // namespace topovox::wire
