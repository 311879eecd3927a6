// Geometry that topovox voxelizes: triangle and quad meshes in world space, and the one
// validation gate (validate) that untrusted meshes pass before any algorithm sees them.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "topovox/status.h"

namespace topovox {

struct Vec3d {
  double x = 0, y = 0, z = 0;
  double operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  double& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
};

// Axis-aligned box; empty() when lo > hi on any axis (the default).
struct Box3d {
  Vec3d lo{1e300, 1e300, 1e300};
  Vec3d hi{-1e300, -1e300, -1e300};
  bool empty() const { return lo.x > hi.x || lo.y > hi.y || lo.z > hi.z; }
  void extend(const Vec3d& p);
};

// Effective dimension of a geometry (paper section 3.1): what its voxels should look like.
// kCurve: a 1D object (hair, wire, a thin strip of triangles): the 1D targets sheets / faces.
// kSurface: the segment targets. kAuto: a curve whose radius is under half a voxel is 1D,
// thicker curves are tubes (2D); a mesh is 2D (1D with the 1D targets).
enum class Dimension { kAuto, kCurve, kSurface };

// An indexed polygon mesh: positions as packed xyz floats, and either triangles (3 indices each)
// or quads (4 indices each, planar or not; split, as Embree does, into (0,1,3) and (2,3,1)).
// The voxelizer never changes it; it may be shared read-only between threads.
struct Mesh {
  std::string name;                 // for messages: file name or scene geometry name
  std::vector<float> positions;     // 3 per vertex, world units
  std::vector<uint32_t> triangles;  // 3 per triangle, indices into the vertices
  std::vector<uint32_t> quads;      // 4 per quad, indices into the vertices
  Dimension dimension = Dimension::kAuto;
  // Attributes (see attributes.h), all optional: texture coordinates (2 per vertex), linear RGBA
  // vertex colours (4 per vertex), a material per primitive (triangles first, then quads; an index
  // into Scene::materials) and the material of every primitive when face_materials is empty.
  std::vector<float> uvs;
  std::vector<float> colors;
  std::vector<uint32_t> face_materials;
  uint32_t material = 0;

  size_t vertex_count() const { return positions.size() / 3; }
  size_t triangle_count() const { return triangles.size() / 3; }
  size_t quad_count() const { return quads.size() / 4; }
  Vec3d vertex(size_t i) const {
    return {positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]};
  }
};

// The validation gate for untrusted meshes: array lengths are multiples of 3/4, every coordinate
// is finite, every index is in range, the counts are within `max_primitives`, and there is at least
// one primitive; uvs, colors and face_materials are empty or of their exact size, uvs and colors
// finite. The message names the mesh and the offending field and element. Material indices are
// checked against the scene's materials by validate(Scene).
Status validate(const Mesh& mesh, uint64_t max_primitives = uint64_t{1} << 32);

// Bounds of the vertices that primitives reference (unreferenced vertices are ignored).
// Requires a valid mesh.
Box3d referenced_bounds(const Mesh& mesh);

}  // namespace topovox
