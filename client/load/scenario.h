// topovox-load's scenarios: the meshes (uploaded once, requested by id) and the weighted mix of
// request kinds, with the fractions of invalid, cancelled and slow-reading calls.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "options.h"

namespace topovox::load {

struct MeshSpec {
  std::string name;
  std::string bytes;  // serialized Scene
  std::string id;     // its content hash
};

// One kind of request in the mix.
struct Kind {
  std::string name, mesh, target = "crosshair";
  int64_t resolution = 16;
  double weight = 1;
  bool has_region = false;
  std::array<int64_t, 6> region{};  // lo_x, lo_y, lo_z, hi_x, hi_y, hi_z
  uint32_t chunk_bytes = 0;
  size_t mesh_index = 0;
};

struct Scenario {
  std::vector<MeshSpec> meshes;
  std::vector<Kind> kinds;
  double invalid = 0, cancel = 0, slow = 0;
  int slow_ms = 2;
};

// The --scenario file, or one kind from --mesh/--resolution/--target. Throws
// Error(kInvalidArgument) naming the file and field.
Scenario load_scenario(const Options& o);

}  // namespace topovox::load
