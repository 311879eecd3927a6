// Scene messages back from core scenes, for a client to send (the inverse of scene_gate.cpp).
#include "topovox/wire/scene.h"

#include "enum_tables.h"
#include "topovox/status.h"

namespace topovox::wire {

v1::Scene scene_to_proto(const std::vector<Mesh>& meshes) {
  v1::Scene scene;
  for (const Mesh& m : meshes) {
    v1::TriangleMesh* pm = scene.add_meshes();
    pm->set_name(m.name);
    pm->mutable_positions()->Add(m.positions.begin(), m.positions.end());
    pm->mutable_triangles()->Add(m.triangles.begin(), m.triangles.end());
    pm->mutable_quads()->Add(m.quads.begin(), m.quads.end());
    pm->set_effective_dimension(to_wire(kDimensions, m.dimension));
  }
  return scene;
}

v1::Scene to_proto(const Scene& scene) {
  if (!scene.primitives.empty())
    throw Error(StatusCode::kInvalidArgument,
                "scene: user primitives (C++ topovox::Primitive) have no wire form");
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
    p->set_effective_dimension(to_wire(kDimensions, c.dimension));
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
    p->set_boundary(to_wire(kBoundaries, m.boundary));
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

}  // namespace topovox::wire
