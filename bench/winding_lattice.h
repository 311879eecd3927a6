// Shared by the winding number bench tools: a mesh loaded at a resolution, in the lattice space
// of its grid, as the winding number tree takes it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "topovox/io/mesh_io.h"
#include "topovox/voxelize.h"

namespace topovox::bench {

struct LatticeMesh {
  Mesh mesh;
  Grid grid;
  std::vector<double> xyz;          // 3 per vertex, lattice space
  std::vector<uint32_t> triangles;  // quads split as Embree does
};

inline LatticeMesh load_lattice_mesh(const std::string& path, const std::string& resolution) {
  LatticeMesh l;
  l.mesh = io::load_mesh(path);
  GridSpec spec;
  spec.resolution = std::stoll(resolution);
  l.grid = make_grid(spec, referenced_bounds(l.mesh));
  for (size_t v = 0; v < l.mesh.vertex_count(); ++v) {
    const Vec3d p = l.grid.lattice_from_world(l.mesh.vertex(v));
    l.xyz.insert(l.xyz.end(), {p.x, p.y, p.z});
  }
  l.triangles = l.mesh.triangles;
  for (size_t q = 0; q < l.mesh.quad_count(); ++q) {
    const uint32_t* v = &l.mesh.quads[4 * q];
    l.triangles.insert(l.triangles.end(), {v[0], v[1], v[3], v[2], v[3], v[1]});
  }
  return l;
}

}  // namespace topovox::bench
