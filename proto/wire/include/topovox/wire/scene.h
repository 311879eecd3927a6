// The scene gate of topovox.v1: untrusted Scene messages to core scenes, and core scenes back to
// messages for a client to send. No gRPC calls are made here.
#pragma once

#include <cstdint>
#include <memory>
#include <string_view>
#include <vector>

#include "topovox/attributes.h"
#include "topovox/geometry.h"
#include "topovox/scene.h"
#include "topovox/status.h"
#include "topovox/v1/scene.pb.h"
#include "topovox/voxelize.h"

namespace topovox::wire {

// A validated scene in world units (mesh and subdivision transforms applied, instances expanded)
// and its size.
struct SceneData {
  Scene scene;
  uint64_t primitives = 0;  // triangles + quads (instanced copies included) + analytic + curve
                            // segments + subdivision faces
  uint64_t bytes = 0;       // memory the scene holds: every array (by capacity) and object,
                            // prototypes and instance transforms included
  // What a job adds to place the instances' copies in lattice space (every copy's vertices in
  // float and double, its indices), an estimate from the counts; 0 without instances.
  uint64_t expanded_bytes = 0;
};

// Inline textures (scene.materials[i].base_color_texture): an image file's bytes to a Texture.
// Implemented outside wire (io decodes with OpenImageIO: its TextureCache with `max_bytes` as its
// budget does exactly this); must be thread-safe.
inline constexpr size_t kMaxMaterials = 65536;

class TextureDecoder {
 public:
  virtual ~TextureDecoder() = default;
  // Decodes `data`, an image file of `format` ("png", "jpeg", ...), into a texture holding at
  // most `max_bytes`. An image whose header says it needs more must be refused from the header,
  // before its texels are allocated (kResourceExhausted, or kInvalidArgument for a size no image
  // may have); bytes that are not such an image: kInvalidArgument. Messages need not name the
  // field (the gate prefixes it).
  virtual Status decode(std::string_view data, std::string_view format, uint64_t max_bytes,
                        std::shared_ptr<const Texture>* out) const = 0;
};

// What a scene is checked against besides its contents.
struct SceneLimits {
  // Primitives (all kinds together, instanced copies counted) and control points (instanced
  // vertices counted): over it kResourceExhausted naming --max-triangles.
  uint64_t max_primitives = uint64_t{1} << 32;
  // Bytes per job (--memory-budget-mib): `held_bytes` (what the caller holds meanwhile, e.g. the
  // parsed request) plus the converted scene, and the scene plus its expanded instances, must
  // each fit, else kResourceExhausted before anything is copied.
  uint64_t memory_budget = UINT64_MAX;
  uint64_t held_bytes = 0;
  // Checked while the instances are converted (a scene may hold millions): kCancelled or
  // kDeadlineExceeded when it fires.
  const CancelToken* cancel = nullptr;
  // Decodes inline textures; without one a scene with an inline texture is kInvalidArgument
  // ("... does not decode inline textures yet (unimplemented ...)").
  const TextureDecoder* textures = nullptr;
};

// The gate for untrusted scenes (every kind: meshes, subdivision surfaces, curves, analytic
// primitives, instances) and their attributes (materials, uvs, colours, material indices in
// range, inline textures through limits.textures): every array length, number, enum value and
// index is checked, as are the transforms, then the whole scene passes topovox::validate(Scene).
// The counts and the memory (see SceneLimits) are checked from the array lengths first ->
// kResourceExhausted before anything is copied. Messages name the proto field
// ("scene.meshes[2].positions[7] is not finite", "scene.curves[0].segments[3] = 9 needs ...").
// Thread-safe.
Status scene_from_proto(const v1::Scene& scene, const SceneLimits& limits, SceneData* out);
// The same with only a primitive limit (no memory budget, no cancellation).
Status scene_from_proto(const v1::Scene& scene, uint64_t max_primitives, SceneData* out);

// The meshes as a Scene message (identity transforms), e.g. for the client to send.
v1::Scene scene_to_proto(const std::vector<Mesh>& meshes);

// A whole core scene as a Scene message (identity transforms; analytic transforms as their 12
// doubles), so that scene_from_proto gives back the same geometry bit for bit, attributes and
// the instances' order included. User primitives have no wire form: kInvalidArgument (thrown as
// Error) if the scene has any. Textures are sent only `with_textures` (a request for colour),
// as the bytes of the material's texture_path file: kInvalidArgument if a textured material has
// no readable file (an embedded texture).
v1::Scene to_proto(const Scene& scene, bool with_textures = false);

// Bounds of every referenced vertex of every mesh.
Box3d scene_bounds(const std::vector<Mesh>& meshes);

}  // namespace topovox::wire
