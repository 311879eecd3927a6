// The scene gate of topovox.v1: untrusted Scene messages to core scenes, and core scenes back to
// messages for a client to send. No gRPC calls are made here.
#pragma once

#include <cstdint>
#include <vector>

#include "topovox/geometry.h"
#include "topovox/scene.h"
#include "topovox/status.h"
#include "topovox/v1/scene.pb.h"

namespace topovox::wire {

// A validated scene in world units (mesh and subdivision transforms applied, instances expanded)
// and its size.
struct SceneData {
  Scene scene;
  uint64_t primitives = 0;  // triangles + quads (instanced copies included) + analytic + curve
                            // segments + subdivision faces
  uint64_t bytes = 0;       // memory held by the geometry's arrays
};

// The gate for untrusted scenes (every kind: meshes, subdivision surfaces, curves, analytic
// primitives, instances): every array length, number, enum value and index is checked, as are
// the transforms, then the whole scene passes topovox::validate(Scene). Primitives over
// `max_primitives` (all kinds together, instanced copies counted) or control points over it ->
// kResourceExhausted before anything is copied. Messages name the proto field
// ("scene.meshes[2].positions[7] is not finite", "scene.curves[0].segments[3] = 9 needs ...").
// Thread-safe.
Status scene_from_proto(const v1::Scene& scene, uint64_t max_primitives, SceneData* out);

// The meshes as a Scene message (identity transforms), e.g. for the client to send.
v1::Scene scene_to_proto(const std::vector<Mesh>& meshes);

// A whole core scene as a Scene message (identity transforms; analytic transforms as their 12
// doubles), so that scene_from_proto gives back the same geometry bit for bit. User primitives
// have no wire form: kInvalidArgument (thrown as Error) if the scene has any.
v1::Scene to_proto(const Scene& scene);

// Bounds of every referenced vertex of every mesh.
Box3d scene_bounds(const std::vector<Mesh>& meshes);

}  // namespace topovox::wire
