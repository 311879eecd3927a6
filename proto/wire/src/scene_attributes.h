// The scene gate's attribute part: materials (with inline textures), per-mesh uvs, colours and
// face materials, curve colours and every material index, checked field by field.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "topovox/attributes.h"
#include "topovox/geometry.h"
#include "topovox/scene.h"
#include "topovox/status.h"
#include "topovox/v1/scene.pb.h"
#include "topovox/wire/scene.h"

namespace topovox::wire {

// kInvalidArgument unless `index` names one of `materials` (0 only, the default, when the scene
// has none): "<where> = 7 is out of range (2 materials)".
Status check_material_index(uint32_t index, size_t materials, const std::string& where);

// Every material index of the scene's messages in range, and at most kMaxMaterials materials;
// checked before anything is converted.
Status check_material_indices(const v1::Scene& scene);

// The mesh's uvs, colors, face_materials and material: lengths checked before they are copied,
// values finite.
Status mesh_attributes_from_proto(const v1::TriangleMesh& m, const std::string& where, Mesh* out);

// The curves' material and colours (0 or 4 finite floats per control point).
Status curve_attributes_from_proto(const v1::Curves& c, const std::string& where, Curves* out);

// What the attribute arrays of the scene's messages take once converted (4 bytes an element),
// and the materials with their names and inline textures' bytes.
uint64_t attribute_message_bytes(const v1::Scene& scene);

// The scene's materials; inline textures go through limits.textures (kUnimplemented without
// one), each checked by its size first against `budget_left` bytes, which shrinks by what each
// decoded texture holds.
Status materials_from_proto(const v1::Scene& scene, const SceneLimits& limits, uint64_t budget_left,
                            std::vector<Material>* out);

// Memory the materials hold (names, textures).
uint64_t materials_bytes(const std::vector<Material>& materials);

}  // namespace topovox::wire
