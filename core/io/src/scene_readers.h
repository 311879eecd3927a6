// The JSON scene reader's one reader per geometry type: each checks the fields its type takes
// (through Fields, so messages name the geometry and the field) and appends to the scene.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "scene_fields.h"

namespace topovox::io::scene_input {

// One entry of the "geometry" array: its JSON object, where it is for messages
// ("geometry[2] ('ring')") and the name its parts get (its "name", else `where`).
struct GeometryEntry {
  const json& g;
  const std::string& where;
  const std::string& name;
};

// The geometry's "material" and "color" (scene_materials.h): the material it takes, if any.
std::optional<uint32_t> material_of(const Fields& f, const GeometryEntry& e);

// The readers of surfaces with triangles return how many triangles they add (for the scene's
// triangle count; a quad counts as two).
size_t read_mesh(const Fields& f, const GeometryEntry& e, Scene& scene);
size_t read_instances(const Fields& f, const GeometryEntry& e, Scene& scene);
size_t read_grid(const Fields& f, const GeometryEntry& e, Scene& scene);
void read_subdivision(const Fields& f, const GeometryEntry& e, Scene& scene);
void read_points(const Fields& f, const GeometryEntry& e, Scene& scene);
void read_curves(const Fields& f, const GeometryEntry& e, Scene& scene);
void read_analytic(const Fields& f, const GeometryEntry& e, Analytic::Kind kind, Scene& scene);

}  // namespace topovox::io::scene_input
