// Scene messages back from core scenes, for a client to send (the inverse of scene_gate.cpp).
#include "topovox/wire/scene.h"

#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "enum_tables.h"
#include "topovox/status.h"

namespace topovox::wire {

namespace {

// The texture file's bytes and its format from the extension (lowercase, no dot).
v1::Image texture_file(const Material& m) {
  const std::string what = "material '" + m.name + "'";
  if (m.texture_path.empty())
    throw Error(StatusCode::kInvalidArgument,
                what + ": its texture has no file (embedded?) to send to the server");
  std::ifstream in(m.texture_path, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  if (!in || bytes.str().empty())
    throw Error(StatusCode::kInvalidArgument,
                what + ": cannot read its texture " + m.texture_path + " to send to the server");
  v1::Image image;
  image.set_data(bytes.str());
  std::string format = std::filesystem::path(m.texture_path).extension().string();
  if (!format.empty()) format.erase(0, 1);
  for (char& c : format) c = char(std::tolower(static_cast<unsigned char>(c)));
  image.set_format(format);
  return image;
}

v1::Material material_to_proto(const Material& m, bool with_textures) {
  v1::Material p;
  p.set_name(m.name);
  if (m.base_color != std::array<float, 4>{1, 1, 1, 1})
    p.mutable_base_color()->Add(m.base_color.begin(), m.base_color.end());
  if (m.uv_transform != std::array<float, 6>{1, 0, 0, 0, 1, 0})
    p.mutable_uv_transform()->Add(m.uv_transform.begin(), m.uv_transform.end());
  if (with_textures && m.base_color_texture) *p.mutable_base_color_texture() = texture_file(m);
  return p;
}

}  // namespace

v1::Scene scene_to_proto(const std::vector<Mesh>& meshes) {
  v1::Scene scene;
  for (const Mesh& m : meshes) {
    v1::TriangleMesh* pm = scene.add_meshes();
    pm->set_name(m.name);
    pm->mutable_positions()->Add(m.positions.begin(), m.positions.end());
    pm->mutable_triangles()->Add(m.triangles.begin(), m.triangles.end());
    pm->mutable_quads()->Add(m.quads.begin(), m.quads.end());
    pm->set_effective_dimension(to_wire(kDimensions, m.dimension));
    pm->mutable_uvs()->Add(m.uvs.begin(), m.uvs.end());
    pm->mutable_colors()->Add(m.colors.begin(), m.colors.end());
    pm->mutable_face_materials()->Add(m.face_materials.begin(), m.face_materials.end());
    pm->set_material(m.material);
  }
  return scene;
}

v1::Scene to_proto(const Scene& scene, bool with_textures) {
  if (!scene.primitives.empty())
    throw Error(StatusCode::kInvalidArgument,
                "scene: user primitives (C++ topovox::Primitive) have no wire form");
  v1::Scene out = scene_to_proto(scene.meshes);
  // Prototypes go as meshes that only their Instances entries place.
  const uint32_t first = uint32_t(out.meshes_size());
  const v1::Scene protos = scene_to_proto(scene.prototypes);
  for (const v1::TriangleMesh& m : protos.meshes()) *out.add_meshes() = m;
  // One Instances entry per run of placements of one prototype with one material, so that the
  // server's instances come in the scene's order (the geometry attribute counts them).
  const Instance* previous = nullptr;
  for (const Instance& inst : scene.instances) {
    if (!previous || previous->prototype != inst.prototype || previous->material != inst.material) {
      v1::Instances* entry = out.add_instances();
      entry->set_mesh(first + inst.prototype);
      if (inst.material) entry->set_material(*inst.material);
    }
    previous = &inst;
    out.mutable_instances(out.instances_size() - 1)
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
    p->set_material(a.material);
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
    p->set_material(c.material);
    p->mutable_colors()->Add(c.colors.begin(), c.colors.end());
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
    p->set_material(m.material);
  }
  for (const Material& m : scene.materials)
    *out.add_materials() = material_to_proto(m, with_textures);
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
