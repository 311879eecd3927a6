// Request messages to core types (the one gate), chunk encoding/decoding, content hashes.
#include "topovox/service/wire.h"

#include <openssl/evp.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <optional>
#include <string>

namespace topovox::service {

namespace {

Status invalid(const std::string& message) {
  return {StatusCode::kInvalidArgument, message};
}

std::string field(const char* base, size_t i) {
  return std::string(base) + "[" + std::to_string(i) + "]";
}

}  // namespace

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
  switch (d) {
    case v1::DIMENSION_AUTO:
      *out = Dimension::kAuto;
      return Status::Ok();
    case v1::DIMENSION_CURVE:
      *out = Dimension::kCurve;
      return Status::Ok();
    case v1::DIMENSION_SURFACE:
      *out = Dimension::kSurface;
      return Status::Ok();
    default:
      return invalid(where + ".effective_dimension = " + std::to_string(int(d)) +
                     " is not a known dimension (0 auto, 1 curve, 2 surface)");
  }
}

// A mesh in its own coordinates (its transform not applied), validated.
Status mesh_from_proto(const v1::TriangleMesh& m, const std::string& where, uint64_t max_primitives,
                       Mesh* out) {
  Mesh mesh;
  mesh.name = m.name();
  if (Status s = dimension_from_proto(m.effective_dimension(), where, &mesh.dimension); !s.ok())
    return s;
  mesh.positions.assign(m.positions().begin(), m.positions().end());
  mesh.triangles.assign(m.triangles().begin(), m.triangles().end());
  mesh.quads.assign(m.quads().begin(), m.quads().end());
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
  std::optional<Affine> t;
  if (Status s = transform_from_proto(p.transform(), where + ".transform", &t); !s.ok()) return s;
  if (t) a.transform = *t;
  if (Status s = validate(a); !s.ok()) return at_field(s, where);
  a.name = p.name().empty() ? where : p.name();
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
  if (Status s = validate(c); !s.ok()) return at_field(s, where);
  c.name = p.name().empty() ? where : p.name();
  *out = std::move(c);
  return Status::Ok();
}

Status subdivision_from_proto(const v1::SubdivisionMesh& p, const std::string& where,
                              SubdivisionMesh* out) {
  SubdivisionMesh m;
  switch (p.boundary()) {
    case v1::SUBDIVISION_BOUNDARY_SMOOTH:
      m.boundary = SubdivisionMesh::Boundary::kSmooth;
      break;
    case v1::SUBDIVISION_BOUNDARY_NONE:
      m.boundary = SubdivisionMesh::Boundary::kNone;
      break;
    case v1::SUBDIVISION_BOUNDARY_PIN_CORNERS:
      m.boundary = SubdivisionMesh::Boundary::kPinCorners;
      break;
    case v1::SUBDIVISION_BOUNDARY_PIN_BOUNDARY:
      m.boundary = SubdivisionMesh::Boundary::kPinBoundary;
      break;
    case v1::SUBDIVISION_BOUNDARY_PIN_ALL:
      m.boundary = SubdivisionMesh::Boundary::kPinAll;
      break;
    default:
      return invalid(where + ".boundary = " + std::to_string(int(p.boundary())) +
                     " is not a known boundary rule");
  }
  m.level_per_voxel = p.has_level_per_voxel() ? p.level_per_voxel() : 1.0f;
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
  m.name = p.name().empty() ? where : p.name();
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

}  // namespace

Status scene_from_proto(const v1::Scene& scene, uint64_t max_primitives, SceneData* out) {
  if (scene.meshes_size() == 0 && scene.subdivision_surfaces_size() == 0 &&
      scene.curves_size() == 0 && scene.analytic_size() == 0)
    return invalid("scene: has no geometry (no meshes, subdivision_surfaces, curves or analytic)");
  // Instances refer to meshes by index: checked first, since they decide the counts.
  std::vector<char> prototype(size_t(scene.meshes_size()), 0);
  for (int i = 0; i < scene.instances_size(); ++i) {
    const v1::Instances& in = scene.instances(i);
    const std::string where = field("scene.instances", size_t(i));
    if (in.mesh() >= uint32_t(scene.meshes_size()))
      return invalid(where + ".mesh = " + std::to_string(in.mesh()) + " is out of range (" +
                     std::to_string(scene.meshes_size()) + " meshes)");
    if (in.transforms_size() == 0) return invalid(where + ".transforms: needs at least one");
    prototype[in.mesh()] = 1;
  }
  // Counts first, so an oversized scene is refused before anything is copied. Each term is at
  // most 2^31 * 2^31, and the sum is checked after every step, so nothing overflows.
  uint64_t primitives = 0, points = 0;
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

  SceneData data;
  Scene& out_scene = data.scene;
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
    out_scene.meshes.push_back(std::move(mesh));
  }
  // Instances: the prototype once, placed by each transform without a copy (the engines transform
  // its vertices straight into lattice space); validate(Scene) checks every placement.
  std::vector<int64_t> proto_index(local.size(), -1);
  for (int i = 0; i < scene.instances_size(); ++i) {
    const v1::Instances& in = scene.instances(i);
    const std::string where = field("scene.instances", size_t(i));
    if (proto_index[in.mesh()] < 0) {
      proto_index[in.mesh()] = int64_t(out_scene.prototypes.size());
      out_scene.prototypes.push_back(std::move(local[in.mesh()]));
    }
    for (int k = 0; k < in.transforms_size(); ++k) {
      const std::string tw = where + ".transforms[" + std::to_string(k) + "]";
      std::optional<Affine> t;
      if (Status s = transform_from_proto(in.transforms(k), tw, &t); !s.ok()) return s;
      out_scene.instances.push_back({uint32_t(proto_index[in.mesh()]), t ? *t : Affine{}});
    }
  }
  for (int i = 0; i < scene.analytic_size(); ++i) {
    Analytic a;
    if (Status s = analytic_from_proto(scene.analytic(i), field("scene.analytic", size_t(i)), &a);
        !s.ok())
      return s;
    out_scene.analytic.push_back(std::move(a));
  }
  for (int i = 0; i < scene.curves_size(); ++i) {
    Curves c;
    if (Status s = curves_from_proto(scene.curves(i), field("scene.curves", size_t(i)), &c);
        !s.ok())
      return s;
    out_scene.curves.push_back(std::move(c));
  }
  for (int i = 0; i < scene.subdivision_surfaces_size(); ++i) {
    SubdivisionMesh m;
    if (Status s = subdivision_from_proto(scene.subdivision_surfaces(i),
                                          field("scene.subdivision_surfaces", size_t(i)), &m);
        !s.ok())
      return s;
    out_scene.subdivision.push_back(std::move(m));
  }
  // The core's gate over the whole scene (counts, emptiness): every part passed it above, so
  // this only fails for a scene whose parts are fine but whose whole is not.
  if (Status s = validate(out_scene, max_primitives); !s.ok()) return s;  // "scene: ..."

  uint64_t bytes = sizeof(Scene);
  for (const Mesh& m : out_scene.meshes)
    bytes += (m.positions.size() + m.triangles.size() + m.quads.size()) * 4 + sizeof(Mesh) +
             m.name.size();
  bytes += out_scene.analytic.size() * sizeof(Analytic);
  for (const Curves& c : out_scene.curves)
    bytes += (c.points.size() + c.tangents.size() + c.segments.size()) * 4 + sizeof(Curves) +
             c.name.size();
  for (const SubdivisionMesh& m : out_scene.subdivision)
    bytes += (m.positions.size() + m.face_sizes.size() + m.indices.size() + m.crease_edges.size() +
              m.crease_weights.size() + m.crease_vertices.size() + m.vertex_crease_weights.size()) *
                 4 +
             sizeof(SubdivisionMesh) + m.name.size();
  data.primitives = primitives;
  data.bytes = bytes;
  *out = std::move(data);
  return Status::Ok();
}

v1::Scene scene_to_proto(const std::vector<Mesh>& meshes) {
  v1::Scene scene;
  for (const Mesh& m : meshes) {
    v1::TriangleMesh* pm = scene.add_meshes();
    pm->set_name(m.name);
    pm->mutable_positions()->Add(m.positions.begin(), m.positions.end());
    pm->mutable_triangles()->Add(m.triangles.begin(), m.triangles.end());
    pm->mutable_quads()->Add(m.quads.begin(), m.quads.end());
    pm->set_effective_dimension(m.dimension == Dimension::kCurve     ? v1::DIMENSION_CURVE
                                : m.dimension == Dimension::kSurface ? v1::DIMENSION_SURFACE
                                                                     : v1::DIMENSION_AUTO);
  }
  return scene;
}

v1::Scene to_proto(const Scene& scene) {
  if (!scene.primitives.empty())
    throw Error(StatusCode::kInvalidArgument,
                "scene: user primitives (C++ topovox::Primitive) have no wire form");
  auto dim = [](Dimension d) {
    return d == Dimension::kCurve     ? v1::DIMENSION_CURVE
           : d == Dimension::kSurface ? v1::DIMENSION_SURFACE
                                      : v1::DIMENSION_AUTO;
  };
  v1::Scene out = scene_to_proto(scene.meshes);
  // Prototypes go as meshes that only their Instances entries place.
  const uint32_t first = uint32_t(out.meshes_size());
  const v1::Scene protos = scene_to_proto(scene.prototypes);
  for (const v1::TriangleMesh& m : protos.meshes()) *out.add_meshes() = m;
  // One Instances entry per prototype, its placements in the scene's order.
  std::vector<int> entry(scene.prototypes.size(), -1);
  for (const Instance& inst : scene.instances) {
    if (entry[inst.prototype] < 0) {
      entry[inst.prototype] = out.instances_size();
      out.add_instances()->set_mesh(first + inst.prototype);
    }
    out.mutable_instances(entry[inst.prototype])
        ->add_transforms()
        ->mutable_m()
        ->Add(inst.transform.m.begin(), inst.transform.m.end());
  }
  for (const Analytic& a : scene.analytic) {
    v1::Analytic* p = out.add_analytic();
    p->set_name(a.name);
    p->set_kind(v1::AnalyticKind(int(a.kind) + v1::ANALYTIC_KIND_SPHERE));
    p->set_a(a.a);
    p->set_b(a.b);
    p->set_c(a.c);
    p->mutable_transform()->mutable_m()->Add(a.transform.m.begin(), a.transform.m.end());
  }
  for (const Curves& c : scene.curves) {
    v1::Curves* p = out.add_curves();
    p->set_name(c.name);
    p->set_basis(v1::CurveBasis(int(c.basis) + v1::CURVE_BASIS_LINEAR));
    p->mutable_points()->Add(c.points.begin(), c.points.end());
    p->mutable_tangents()->Add(c.tangents.begin(), c.tangents.end());
    p->mutable_segments()->Add(c.segments.begin(), c.segments.end());
    p->set_effective_dimension(dim(c.dimension));
    p->set_ribbon(c.shape == Curves::Shape::kRibbon);
    p->mutable_normals()->Add(c.normals.begin(), c.normals.end());
  }
  for (const SubdivisionMesh& m : scene.subdivision) {
    v1::SubdivisionMesh* p = out.add_subdivision_surfaces();
    p->set_name(m.name);
    p->mutable_positions()->Add(m.positions.begin(), m.positions.end());
    p->mutable_face_sizes()->Add(m.face_sizes.begin(), m.face_sizes.end());
    p->mutable_indices()->Add(m.indices.begin(), m.indices.end());
    p->mutable_crease_edges()->Add(m.crease_edges.begin(), m.crease_edges.end());
    p->mutable_crease_weights()->Add(m.crease_weights.begin(), m.crease_weights.end());
    p->mutable_crease_vertices()->Add(m.crease_vertices.begin(), m.crease_vertices.end());
    p->mutable_vertex_crease_weights()->Add(m.vertex_crease_weights.begin(),
                                            m.vertex_crease_weights.end());
    switch (m.boundary) {
      case SubdivisionMesh::Boundary::kNone:
        p->set_boundary(v1::SUBDIVISION_BOUNDARY_NONE);
        break;
      case SubdivisionMesh::Boundary::kSmooth:
        p->set_boundary(v1::SUBDIVISION_BOUNDARY_SMOOTH);
        break;
      case SubdivisionMesh::Boundary::kPinCorners:
        p->set_boundary(v1::SUBDIVISION_BOUNDARY_PIN_CORNERS);
        break;
      case SubdivisionMesh::Boundary::kPinBoundary:
        p->set_boundary(v1::SUBDIVISION_BOUNDARY_PIN_BOUNDARY);
        break;
      case SubdivisionMesh::Boundary::kPinAll:
        p->set_boundary(v1::SUBDIVISION_BOUNDARY_PIN_ALL);
        break;
    }
    p->set_level_per_voxel(m.level_per_voxel);
  }
  return out;
}

Box3d scene_bounds(const std::vector<Mesh>& meshes) {
  Box3d box;
  for (const Mesh& m : meshes) {
    const Box3d b = referenced_bounds(m);
    if (b.empty()) continue;
    box.extend(b.lo);
    box.extend(b.hi);
  }
  return box;
}

v1::Grid grid_to_proto(const Grid& grid) {
  v1::Grid g;
  g.mutable_origin()->set_x(grid.origin.x);
  g.mutable_origin()->set_y(grid.origin.y);
  g.mutable_origin()->set_z(grid.origin.z);
  g.set_voxel_size(grid.voxel_size);
  for (int64_t d : grid.dims) g.add_dims(d);
  return g;
}

Status grid_from_proto(const v1::Grid& message, Grid* out) {
  if (message.dims_size() != 3)
    return invalid("header.grid.dims: has " + std::to_string(message.dims_size()) +
                   " values, not 3");
  Grid g;
  g.origin = {message.origin().x(), message.origin().y(), message.origin().z()};
  g.voxel_size = message.voxel_size();
  for (size_t a = 0; a < 3; ++a) g.dims[a] = message.dims(int(a));
  if (Status s = validate(g); !s.ok()) return s;
  *out = g;
  return Status::Ok();
}

v1::VoxelBox region_to_proto(const VoxelRegion& r) {
  v1::VoxelBox b;
  b.set_lo_x(r.lo[0]);
  b.set_lo_y(r.lo[1]);
  b.set_lo_z(r.lo[2]);
  b.set_hi_x(r.hi[0]);
  b.set_hi_y(r.hi[1]);
  b.set_hi_z(r.hi[2]);
  return b;
}

Status job_from_proto(const v1::VoxelizeRequest& request, const Box3d& bounds,
                      const RequestLimits& limits, JobSpec* out) {
  JobSpec job;
  // Target.
  const std::string target_name = request.target().empty() ? "crosshair" : request.target();
  const std::optional<Target> target = parse_target(target_name);
  if (!target) {
    std::string names;
    for (const TargetInfo& t : target_catalogue())
      names += (names.empty() ? "" : ", ") + std::string(t.name);
    return invalid("target: unknown target '" + target_name + "' (one of " + names + ")");
  }
  VoxelizeOptions& o = job.options;
  o.target = *target;

  // Grid.
  const v1::GridRequest& g = request.grid();
  GridSpec spec;
  switch (g.size_case()) {
    case v1::GridRequest::kResolution:
      spec.resolution = g.resolution();
      break;
    case v1::GridRequest::kVoxelSize:
      spec.voxel_size = g.voxel_size();
      break;
    default:
      return invalid("grid: resolution or voxel_size is required");
  }
  if (g.has_padding()) spec.padding = g.padding();
  if (g.dims_size() != 0 && g.dims_size() != 3)
    return invalid("grid.dims: has " + std::to_string(g.dims_size()) + " values, not 3");
  if (g.has_origin() != (g.dims_size() == 3))
    return invalid("grid: an explicit grid needs origin, dims and voxel_size together");
  if (g.has_origin()) {
    spec.origin = Vec3d{g.origin().x(), g.origin().y(), g.origin().z()};
    spec.dims = std::array<int64_t, 3>{g.dims(0), g.dims(1), g.dims(2)};
  }
  if (Status s = validate(spec); !s.ok()) return s;
  if (spec.resolution && *spec.resolution + 2 * spec.padding > limits.max_grid_dim)
    return {StatusCode::kResourceExhausted,
            "grid.resolution = " + std::to_string(*spec.resolution) + " (+ 2 * padding " +
                std::to_string(spec.padding) + ") exceeds the server's --max-grid-dim " +
                std::to_string(limits.max_grid_dim)};
  try {
    job.grid = make_grid(spec, bounds);  // decides in double; nothing allocated
  } catch (const Error& e) {
    return e.status();
  }
  for (size_t a = 0; a < 3; ++a)
    if (job.grid.dims[a] > limits.max_grid_dim)
      return {StatusCode::kResourceExhausted,
              std::string("grid: dims.") + "xyz"[a] + " = " + std::to_string(job.grid.dims[a]) +
                  " exceeds the server's --max-grid-dim " + std::to_string(limits.max_grid_dim)};

  // Region.
  job.region.hi = job.grid.dims;
  if (g.has_region()) {
    const v1::VoxelBox& r = g.region();
    job.region.lo = {r.lo_x(), r.lo_y(), r.lo_z()};
    job.region.hi = {r.hi_x(), r.hi_y(), r.hi_z()};
    for (size_t a = 0; a < 3; ++a) {
      const std::string axis(1, "xyz"[a]);
      if (job.region.lo[a] < 0 || job.region.hi[a] > job.grid.dims[a] ||
          job.region.lo[a] >= job.region.hi[a])
        return invalid("grid.region: lo_" + axis + " = " + std::to_string(job.region.lo[a]) +
                       ", hi_" + axis + " = " + std::to_string(job.region.hi[a]) +
                       " must satisfy 0 <= lo < hi <= dims." + axis + " = " +
                       std::to_string(job.grid.dims[a]));
    }
    job.options.region = job.region;
  }

  // Options.
  const v1::VoxelizeOptions& po = request.options();
  switch (po.engine()) {
    case v1::ENGINE_AUTO:
      o.engine = EngineKind::kAuto;
      break;
    case v1::ENGINE_EMBREE:
      o.engine = EngineKind::kEmbree;
      break;
    case v1::ENGINE_PROJECTION:
      o.engine = EngineKind::kProjection;
      break;
    default:
      return invalid("options.engine = " + std::to_string(int(po.engine())) +
                     " is not a known engine");
  }
  switch (po.rays()) {
    case v1::RAYS_LONG:
      o.rays = RayMode::kLong;
      break;
    case v1::RAYS_SHORT:
      o.rays = RayMode::kShort;
      break;
    default:
      return invalid("options.rays = " + std::to_string(int(po.rays())) + " is not a known mode");
  }
  o.fill = po.fill();
  o.solid_vote = po.solid_vote();
  if (po.has_seed()) o.foam_seed = po.seed();
  o.tile_size = po.tile_size() == 0 ? 128 : po.tile_size();
  o.threads = limits.engine_threads;
  o.memory_budget = limits.memory_budget;
  if (po.memory_budget_mib() != 0) {
    if (po.memory_budget_mib() > (limits.memory_budget >> 20))
      return {StatusCode::kResourceExhausted,
              "options.memory_budget_mib = " + std::to_string(po.memory_budget_mib()) +
                  " exceeds the server's per-job budget of " +
                  std::to_string(limits.memory_budget >> 20) + " MiB"};
    o.memory_budget = po.memory_budget_mib() << 20;
  }
  o.max_bricks = limits.max_bricks;
  if (po.max_bricks() != 0) {
    if (po.max_bricks() > limits.max_bricks)
      return {StatusCode::kResourceExhausted,
              "options.max_bricks = " + std::to_string(po.max_bricks()) +
                  " exceeds the server's limit of " + std::to_string(limits.max_bricks)};
    o.max_bricks = po.max_bricks();
  }
  if (Status s = validate(o); !s.ok()) return s;
  job.max_chunk_bytes = po.max_chunk_bytes();
  *out = std::move(job);
  return Status::Ok();
}

void encode_tile(const TileBricks& tile, size_t max_chunk_bytes,
                 const std::function<void(v1::BrickChunk&&)>& emit) {
  const size_t per_chunk = std::max<size_t>(1, max_chunk_bytes / kBrickWireBytes);
  v1::BrickChunk chunk;
  std::string* masks = nullptr;
  size_t in_chunk = 0;
  auto start = [&] {
    chunk.Clear();
    for (int32_t c : tile.tile) chunk.add_tile(c);
    chunk.mutable_brick_coords()->Reserve(int(3 * std::min(per_chunk, tile.bricks.size())));
    masks = chunk.mutable_masks();
    masks->reserve(64 * std::min(per_chunk, tile.bricks.size()));
    in_chunk = 0;
  };
  bool pending = false;  // a chunk with bricks is waiting to be emitted
  for (const Brick& b : tile.bricks) {
    if (pending && in_chunk == per_chunk) {
      emit(std::move(chunk));
      pending = false;
    }
    if (!pending) {
      start();
      pending = true;
    }
    chunk.add_brick_coords(b.coord.x);
    chunk.add_brick_coords(b.coord.y);
    chunk.add_brick_coords(b.coord.z);
    char bytes[64];
    if constexpr (std::endian::native == std::endian::little) {
      std::memcpy(bytes, b.mask.data(), 64);  // the wire's words are little-endian
    } else {
      for (size_t w = 0; w < 8; ++w)
        for (size_t k = 0; k < 8; ++k) bytes[8 * w + k] = char((b.mask[w] >> (8 * k)) & 0xFF);
    }
    masks->append(bytes, 64);
    ++in_chunk;
  }
  if (pending) {
    chunk.set_tile_done(true);
    emit(std::move(chunk));
  }
}

Status ChunkDecoder::add(const v1::BrickChunk& chunk) {
  if (chunk.tile_size() != 3)
    return invalid("chunk.tile: has " + std::to_string(chunk.tile_size()) + " values, not 3");
  const std::array<int32_t, 3> tile{chunk.tile(0), chunk.tile(1), chunk.tile(2)};
  if (chunk.brick_coords_size() % 3 != 0)
    return invalid("chunk.brick_coords: length " + std::to_string(chunk.brick_coords_size()) +
                   " is not a multiple of 3");
  const size_t n = size_t(chunk.brick_coords_size()) / 3;
  if (chunk.masks().size() != 64 * n)
    return invalid("chunk.masks: " + std::to_string(chunk.masks().size()) + " bytes for " +
                   std::to_string(n) + " bricks (64 per brick)");
  if (open_ && open_->tile != tile)
    return invalid("chunk.tile: a new tile began before the previous one's tile_done");
  if (!open_) {
    open_.emplace();
    open_->tile = tile;
  }
  const Grid& grid = out_.grid();
  const unsigned char* bytes = reinterpret_cast<const unsigned char*>(chunk.masks().data());
  for (size_t b = 0; b < n; ++b) {
    Brick brick;
    brick.coord = {chunk.brick_coords(int(3 * b)), chunk.brick_coords(int(3 * b + 1)),
                   chunk.brick_coords(int(3 * b + 2))};
    const int32_t c[3] = {brick.coord.x, brick.coord.y, brick.coord.z};
    for (size_t a = 0; a < 3; ++a)
      if (c[a] < 0 || int64_t(c[a]) * 8 >= grid.dims[a])
        return invalid("chunk.brick_coords[" + std::to_string(3 * b + a) +
                       "] = " + std::to_string(c[a]) + " is outside the grid");
    if constexpr (std::endian::native == std::endian::little) {
      std::memcpy(brick.mask.data(), bytes + 64 * b, 64);
    } else {
      for (size_t w = 0; w < 8; ++w) {
        uint64_t word = 0;
        for (size_t k = 0; k < 8; ++k) word |= uint64_t(bytes[64 * b + 8 * w + k]) << (8 * k);
        brick.mask[w] = word;
      }
    }
    open_->bricks.push_back(brick);
  }
  bricks_ += n;
  if (chunk.tile_done()) {
    out_.append(std::move(*open_));
    open_.reset();
  }
  return Status::Ok();
}

Status ChunkDecoder::finish() {
  if (open_) return invalid("chunk: the stream ended inside a tile (no tile_done)");
  return Status::Ok();
}

namespace {

int points_per_kind(v1::SegmentKind2D kind) {
  switch (kind) {
    case v1::SEGMENT_KIND_LINE:
      return 1;
    case v1::SEGMENT_KIND_QUADRATIC:
    case v1::SEGMENT_KIND_CONIC:
      return 2;
    case v1::SEGMENT_KIND_CUBIC:
      return 3;
    default:
      return -1;
  }
}

Status path_from_proto(const v1::Path2D& p, const std::string& where, raster2d::Path* out) {
  raster2d::Path path;
  path.name = p.name().empty() ? where : p.name();
  if (p.contour_segments_size() == 0) return invalid(where + ".contour_segments: has no contours");
  if (p.contour_closed_size() != 0 && p.contour_closed_size() != p.contour_segments_size())
    return invalid(where + ".contour_closed: has " + std::to_string(p.contour_closed_size()) +
                   " values for " + std::to_string(p.contour_segments_size()) +
                   " contours (give one per contour or none)");
  uint64_t segments = 0;
  for (int c = 0; c < p.contour_segments_size(); ++c) {
    if (p.contour_segments(c) == 0)
      return invalid(where + ".contour_segments[" + std::to_string(c) + "] = 0 (a contour needs " +
                     "at least one segment)");
    segments += p.contour_segments(c);
  }
  if (segments != uint64_t(p.kinds_size()))
    return invalid(where + ".kinds: has " + std::to_string(p.kinds_size()) +
                   " values, contour_segments add up to " + std::to_string(segments));
  uint64_t points = uint64_t(p.contour_segments_size()), conics = 0;
  for (int k = 0; k < p.kinds_size(); ++k) {
    const int n = points_per_kind(p.kinds(k));
    if (n < 0)
      return invalid(where + ".kinds[" + std::to_string(k) + "] = " + std::to_string(p.kinds(k)) +
                     " is not a known segment kind");
    points += uint64_t(n);
    if (p.kinds(k) == v1::SEGMENT_KIND_CONIC) ++conics;
  }
  if (uint64_t(p.points_size()) != 2 * points)
    return invalid(where + ".points: has " + std::to_string(p.points_size()) + " values, the " +
                   "contours and segment kinds need " + std::to_string(2 * points) +
                   " (x, y per point)");
  if (uint64_t(p.conic_weights_size()) != conics)
    return invalid(where + ".conic_weights: has " + std::to_string(p.conic_weights_size()) +
                   " values for " + std::to_string(conics) + " conic segments");
  for (int k = 0; k < p.points_size(); ++k)
    if (!std::isfinite(p.points(k)))
      return invalid(where + ".points[" + std::to_string(k) + "] is not finite");
  for (int k = 0; k < p.conic_weights_size(); ++k)
    if (!std::isfinite(p.conic_weights(k)) || !(p.conic_weights(k) > 0))
      return invalid(where + ".conic_weights[" + std::to_string(k) +
                     "] = " + std::to_string(p.conic_weights(k)) + " must be finite and > 0");
  if (p.fill_rule() != v1::FILL_RULE_NONZERO && p.fill_rule() != v1::FILL_RULE_EVENODD)
    return invalid(where + ".fill_rule = " + std::to_string(p.fill_rule()) +
                   " is not a known fill rule");
  if (p.cap() < v1::LINE_CAP_BUTT || p.cap() > v1::LINE_CAP_SQUARE)
    return invalid(where + ".cap = " + std::to_string(p.cap()) + " is not a known line cap");
  if (!std::isfinite(p.stroke_width()) || p.stroke_width() < 0)
    return invalid(where + ".stroke_width = " + std::to_string(p.stroke_width()) +
                   " must be finite and >= 0");
  path.fill = p.fill();
  path.fill_rule = p.fill_rule() == v1::FILL_RULE_EVENODD ? raster2d::FillRule::kEvenOdd
                                                          : raster2d::FillRule::kNonZero;
  path.stroke = p.has_stroke() ? p.stroke() : true;
  path.stroke_width = p.stroke_width();
  path.cap = raster2d::LineCap(int(p.cap()));
  int at = 0, kind = 0, weight = 0;
  auto next = [&] {
    const raster2d::Point q{p.points(at), p.points(at + 1)};
    at += 2;
    return q;
  };
  path.contours.resize(size_t(p.contour_segments_size()));
  for (int c = 0; c < p.contour_segments_size(); ++c) {
    raster2d::Contour& contour = path.contours[size_t(c)];
    contour.closed = p.contour_closed_size() != 0 && p.contour_closed(c);
    raster2d::Point current = next();
    contour.segments.resize(p.contour_segments(c));
    for (raster2d::Segment& seg : contour.segments) {
      const v1::SegmentKind2D k = p.kinds(kind++);
      seg.p[0] = current;
      switch (k) {
        case v1::SEGMENT_KIND_LINE:
          seg.kind = raster2d::SegmentKind::kLine;
          seg.p[1] = next();
          break;
        case v1::SEGMENT_KIND_QUADRATIC:
          seg.kind = raster2d::SegmentKind::kQuadratic;
          seg.p[1] = next();
          seg.p[2] = next();
          break;
        case v1::SEGMENT_KIND_CONIC:
          seg.kind = raster2d::SegmentKind::kConic;
          seg.p[1] = next();
          seg.p[2] = next();
          seg.weight = p.conic_weights(weight++);
          break;
        default:  // cubic (the kinds were checked above)
          seg.kind = raster2d::SegmentKind::kCubic;
          seg.p[1] = next();
          seg.p[2] = next();
          seg.p[3] = next();
          break;
      }
      current = seg.end();
    }
  }
  *out = std::move(path);
  return Status::Ok();
}

}  // namespace

Status raster_from_proto(const v1::RasterizeRequest& request, const RasterLimits& limits,
                         RasterJob* out) {
  // Sizes first: nothing image-sized (nor any path) is touched before these pass.
  const int64_t w = request.width(), h = request.height();
  for (auto [v, name] : {std::pair{w, "width"}, std::pair{h, "height"}})
    if (v < 1 || v > raster2d::kMaxRasterSide)
      return invalid(std::string(name) + " = " + std::to_string(v) + " must be in [1, " +
                     std::to_string(raster2d::kMaxRasterSide) + "]");
  if (uint64_t(w) * uint64_t(h) > limits.max_pixels)
    return {StatusCode::kResourceExhausted,
            "width * height = " + std::to_string(w) + " * " + std::to_string(h) + " = " +
                std::to_string(uint64_t(w) * uint64_t(h)) +
                " pixels exceed the server's limit of " + std::to_string(limits.max_pixels) +
                " (--max-raster-pixels)"};
  if (request.paths_size() == 0) return invalid("paths: no paths to rasterize");
  uint64_t segments = 0;
  for (const v1::Path2D& p : request.paths()) segments += uint64_t(p.kinds_size());
  if (segments > limits.max_segments)
    return {StatusCode::kResourceExhausted,
            "paths: " + std::to_string(segments) + " segments exceed the server's limit of " +
                std::to_string(limits.max_segments) + " (--max-raster-segments)"};
  RasterJob job;
  const std::string target = request.target().empty() ? "crosshair-2d" : request.target();
  const auto t = raster2d::parse_target2d(target);
  if (!t) {
    std::string names;
    for (const raster2d::Target2DInfo& i : raster2d::target2d_catalogue())
      names += (names.empty() ? "" : ", ") + std::string(i.name);
    return invalid("target: unknown 2D target '" + target + "' (one of " + names + ")");
  }
  job.options.target = *t;
  job.options.threads = limits.threads;
  job.options.max_image_pixels = limits.max_pixels;
  job.options.max_segments = limits.max_segments;
  job.options.path_index = request.options().path_index();
  if (request.options().has_seed()) job.options.foam_seed = request.options().seed();
  job.max_chunk_bytes = request.options().max_chunk_bytes();
  job.input.width = int(w);
  job.input.height = int(h);
  job.input.paths.resize(size_t(request.paths_size()));
  for (int i = 0; i < request.paths_size(); ++i)
    if (Status s = path_from_proto(request.paths(i), field("paths", size_t(i)),
                                   &job.input.paths[size_t(i)]);
        !s.ok())
      return s;
  if (Status s = raster2d::validate(job.input, job.options); !s.ok()) return s;
  *out = std::move(job);
  return Status::Ok();
}

v1::RasterizeRequest raster_to_proto(const raster2d::RasterInput& input) {
  v1::RasterizeRequest r;
  r.set_width(input.width);
  r.set_height(input.height);
  for (const raster2d::Path& path : input.paths) {
    v1::Path2D* p = r.add_paths();
    p->set_name(path.name);
    for (const raster2d::Contour& c : path.contours) {
      p->add_contour_segments(uint32_t(c.segments.size()));
      p->add_contour_closed(c.closed);
      if (c.segments.empty()) continue;
      p->add_points(c.segments[0].p[0].x);
      p->add_points(c.segments[0].p[0].y);
      for (const raster2d::Segment& s : c.segments) {
        int n = 1;
        switch (s.kind) {
          case raster2d::SegmentKind::kLine:
            p->add_kinds(v1::SEGMENT_KIND_LINE);
            break;
          case raster2d::SegmentKind::kQuadratic:
            p->add_kinds(v1::SEGMENT_KIND_QUADRATIC);
            n = 2;
            break;
          case raster2d::SegmentKind::kCubic:
            p->add_kinds(v1::SEGMENT_KIND_CUBIC);
            n = 3;
            break;
          case raster2d::SegmentKind::kConic:
            p->add_kinds(v1::SEGMENT_KIND_CONIC);
            p->add_conic_weights(s.weight);
            n = 2;
            break;
        }
        for (int k = 1; k <= n; ++k) {
          p->add_points(s.p[size_t(k)].x);
          p->add_points(s.p[size_t(k)].y);
        }
      }
    }
    p->set_fill(path.fill);
    p->set_fill_rule(path.fill_rule == raster2d::FillRule::kEvenOdd ? v1::FILL_RULE_EVENODD
                                                                    : v1::FILL_RULE_NONZERO);
    p->set_stroke(path.stroke);
    p->set_stroke_width(path.stroke_width);
    p->set_cap(v1::LineCap2D(int(path.cap)));
  }
  return r;
}

size_t pixels_per_chunk(size_t max_chunk_bytes, bool path_index) {
  return std::max<size_t>(1, max_chunk_bytes / (path_index ? 15 : 10));
}

std::string content_hash(std::string_view bytes) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  if (!EVP_Digest(bytes.data(), bytes.size(), digest, &len, EVP_sha256(), nullptr))
    throw Error(StatusCode::kInternal, "sha256 failed");
  static const char* hex = "0123456789abcdef";
  std::string out = "sha256:";
  for (unsigned int i = 0; i < len; ++i) {
    out += hex[digest[i] >> 4];
    out += hex[digest[i] & 15];
  }
  return out;
}

}  // namespace topovox::service
