// Lattice space: the scene's geometry moved into the grid's lattice (voxel (i,j,k) = [i,i+1]^3),
// the primitive index space the engines and the binning share, and each primitive's bounds.
#pragma once

#include <array>
#include <cassert>
#include <cstdint>
#include <optional>
#include <vector>

#include "topovox/grid.h"
#include "topovox/scene.h"
#include "topovox/voxelize.h"

namespace topovox::detail {

// Analytic and user primitives stay in world space (they intersect world lines); `lo`/`hi` are
// their lattice bounds.
struct LatticeShape {
  const Primitive* prim;
  double lo[3], hi[3];
  // Spheres and ellipsoids: the lattice quadric (L - c)^T Q (L - c) = 1, which the projection
  // engine solves per line with a few multiplications instead of a call.
  bool quadric = false;
  double Q[9], c[3];
};

// The world quadric of an analytic sphere or ellipsoid (geometry/analytic.cpp).
bool analytic_quadric(const Primitive& p, double Q[9], double t[3]);

// A curve segment's centre line in lattice space: q[axis][k] t^k, t in [0, 1].
struct LatticeCurve {
  double q[3][4];
  double lo[3], hi[3];
};

// Geometry only the Embree engine intersects (in float, on Embree's own surfaces): subdivision
// surfaces and curve tubes, one primitive each, in lattice space.
struct LatticeEmbreeOnly {
  const SubdivisionMesh* subdivision = nullptr;  // or
  const Curves* curves = nullptr;
  std::vector<float> points;    // subdivision: xyz per vertex; curves: xyzr per control point
  std::vector<float> tangents;  // Hermite curves: xyzr per control point
  double lo[3], hi[3];
};

// The kinds of primitive, in the order in which they share one index space: primitive index p
// names the triangles first, then the quads, the shapes, the curves and the Embree-only geometry.
// Binning and the engines name primitives by p; kind_of and range say which kind p is.
enum class PrimitiveKind : uint8_t { kTriangle, kQuad, kShape, kCurve, kEmbreeOnly };
inline constexpr int kPrimitiveKinds = 5;

// A range [first, end) of primitive indices.
struct PrimitiveRange {
  uint32_t first = 0, end = 0;
  bool contains(uint32_t p) const { return p >= first && p < end; }
  uint32_t size() const { return end - first; }
};

// Every input mesh moved into lattice space (voxel (i,j,k) = [i,i+1]^3). `exact` holds the lattice
// coordinates in double, computed as Grid::lattice_from_world does (so verify sees the same
// geometry): every decision is made on them. `positions` rounds them to float for the BVH, which
// only finds hits; hits near a piece end are settled on `exact`. Quads stay quads for Embree.
// The farthest any geometry may lie from the grid's origin, in voxels (2^40): the engines turn
// lattice coordinates into 64-bit line and tile indices, and Embree's float BVH has a spacing
// of 2^16 voxels there already. Geometry beyond it is refused as invalid (naming the kind), not
// voxelized with indices that overflow.
inline constexpr double kMaxLatticeCoordinate = 1099511627776.0;

struct LatticeGeometry {
  std::vector<double> exact;         // xyz per vertex, lattice space
  std::vector<float> positions;      // the same, rounded to float (Embree's vertex buffer)
  double max_coordinate = 0;         // largest |lattice coordinate| of any vertex or shape bound
                                     // (at most kMaxLatticeCoordinate: to_lattice refuses more)
  std::vector<uint32_t> triangles;   // 3 per triangle
  std::vector<uint32_t> quads;       // 4 per quad
  std::vector<LatticeShape> shapes;  // analytic and user primitives
  std::vector<LatticeCurve> curves;  // curve segments as centre lines (the 1D targets)
  std::vector<LatticeEmbreeOnly> embree_only;  // subdivision surfaces and curve tubes
  Vec3d origin;                                // world = origin + voxel_size * lattice
  double voxel_size = 1;

  size_t triangle_count() const { return triangles.size() / 3; }
  size_t quad_count() const { return quads.size() / 4; }
  // The primitive indices of one kind.
  PrimitiveRange range(PrimitiveKind kind) const {
    const size_t counts[kPrimitiveKinds] = {triangle_count(), quad_count(), shapes.size(),
                                            curves.size(), embree_only.size()};
    size_t first = 0;
    for (int k = 0; k < int(kind); ++k) first += counts[k];
    return {uint32_t(first), uint32_t(first + counts[int(kind)])};
  }
  // Triangles and quads: the mesh primitives.
  PrimitiveRange meshes() const { return {0, range(PrimitiveKind::kQuad).end}; }
  size_t primitive_count() const { return range(PrimitiveKind::kEmbreeOnly).end; }
  PrimitiveKind kind_of(uint32_t p) const {
    for (int k = 0; k + 1 < kPrimitiveKinds; ++k)
      if (range(PrimitiveKind(k)).contains(p)) return PrimitiveKind(k);
    return PrimitiveKind::kEmbreeOnly;
  }
  bool is_mesh(uint32_t p) const { return meshes().contains(p); }
  // The primitive index of the i-th primitive of a kind (Embree's primitive ids are such i).
  uint32_t primitive(PrimitiveKind kind, uint32_t i) const { return range(kind).first + i; }

  // Primitive p of the kind named (p must be of that kind).
  const uint32_t* triangle(uint32_t p) const {
    return &triangles[3 * size_t(local(PrimitiveKind::kTriangle, p))];
  }
  const uint32_t* quad(uint32_t p) const {
    return &quads[4 * size_t(local(PrimitiveKind::kQuad, p))];
  }
  const LatticeShape& shape(uint32_t p) const { return shapes[local(PrimitiveKind::kShape, p)]; }
  const LatticeCurve& curve(uint32_t p) const { return curves[local(PrimitiveKind::kCurve, p)]; }
  const LatticeEmbreeOnly& embree_geometry(uint32_t p) const {
    return embree_only[local(PrimitiveKind::kEmbreeOnly, p)];
  }

  Vec3d world(const double lattice[3]) const {
    return {origin.x + voxel_size * lattice[0], origin.y + voxel_size * lattice[1],
            origin.z + voxel_size * lattice[2]};
  }
  // The world box of lattice box [lo, hi].
  Box3d world_box(const double lo[3], const double hi[3]) const {
    Box3d b;
    b.extend(world(lo));
    b.extend(world(hi));
    return b;
  }
  std::array<double, 3> vertex(uint32_t v) const {
    return {exact[3 * v], exact[3 * v + 1], exact[3 * v + 2]};
  }

 private:
  // p's index among the primitives of `kind`.
  uint32_t local(PrimitiveKind kind, uint32_t p) const {
    assert(kind_of(p) == kind);
    return p - range(kind).first;
  }
};

// A mesh where the scene puts it: its own coordinates, or through an instance's transform.
struct MeshPlacement {
  const Mesh* mesh;
  const Affine* transform = nullptr;  // null: the identity
  // For the attribute pass: the placement's index in the scene's geometry order (scene.h
  // geometry_index) and an instance's material override.
  uint32_t geometry = 0;
  std::optional<uint32_t> material;
};

// Where a part's other geometry comes from, for the attribute pass: each item's index in the
// scene's geometry order (parallel to the part's vectors; empty: the item's own position), the
// shapes' materials (empty: 0) and the materials the indices name (null or empty: the default).
struct PartSources {
  const std::vector<Material>* materials = nullptr;
  std::vector<uint32_t> shapes, shape_materials, centre_lines, tubes, subdivision;
};

// The part of a scene that one pass of a job voxelizes with one target (the scene outlives it).
// Curves are centre lines for the 1D targets and tubes (Embree round curves) for the others.
struct ScenePart {
  std::vector<MeshPlacement> meshes;
  std::vector<const Primitive*> shapes;  // analytic and user primitives
  std::vector<const Curves*> centre_lines;
  std::vector<const Curves*> tubes;
  std::vector<const SubdivisionMesh*> subdivision;
  PartSources sources;

  bool has_quads() const {
    for (const MeshPlacement& m : meshes)
      if (!m.mesh->quads.empty()) return true;
    return false;
  }
  // Geometry that exists only as Embree surfaces: subdivision surfaces and curve tubes.
  bool has_embree_only() const { return !subdivision.empty() || !tubes.empty(); }
  bool empty() const {
    return meshes.empty() && shapes.empty() && centre_lines.empty() && tubes.empty() &&
           subdivision.empty();
  }
};

// The part in lattice space: meshes (instances transformed in double), shapes with their lattice
// bounds, centre lines as lattice cubics, tubes and subdivision surfaces as Embree-only geometry.
// Checks `cancel` (may be null) as it goes. Holds lattice_bytes(part) bytes.
LatticeGeometry to_lattice(const ScenePart& part, const Grid& grid, const CancelToken* cancel);

// What to_lattice(part) allocates, from the part's sizes alone (saturating, never wrapping).
uint64_t lattice_bytes(const ScenePart& part);

// Closed lattice bounds of primitive p.
inline void primitive_bounds(const LatticeGeometry& g, uint32_t p, double lo[3], double hi[3]) {
  auto copy = [&](const double l[3], const double h[3]) {
    for (int a = 0; a < 3; ++a) lo[a] = l[a], hi[a] = h[a];
  };
  const PrimitiveKind kind = g.kind_of(p);
  switch (kind) {
    case PrimitiveKind::kShape:
      return copy(g.shape(p).lo, g.shape(p).hi);
    case PrimitiveKind::kCurve:
      return copy(g.curve(p).lo, g.curve(p).hi);
    case PrimitiveKind::kEmbreeOnly:
      return copy(g.embree_geometry(p).lo, g.embree_geometry(p).hi);
    case PrimitiveKind::kTriangle:
    case PrimitiveKind::kQuad:
      break;
  }
  const bool tri = kind == PrimitiveKind::kTriangle;
  const uint32_t* idx = tri ? g.triangle(p) : g.quad(p);
  const int n = tri ? 3 : 4;
  for (int a = 0; a < 3; ++a) lo[a] = hi[a] = g.exact[3 * size_t(idx[0]) + a];
  for (int c = 1; c < n; ++c)
    for (int a = 0; a < 3; ++a) {
      const double v = g.exact[3 * size_t(idx[c]) + a];
      lo[a] = v < lo[a] ? v : lo[a];
      hi[a] = v > hi[a] ? v : hi[a];
    }
}

// The triangles of mesh primitive p as vertex indices: a triangle, or a quad's two triangles
// (0, 1, 3) and (2, 3, 1), the split Embree uses. Returns how many.
inline int primitive_triangles(const LatticeGeometry& g, uint32_t p, uint32_t tri[2][3]) {
  if (g.kind_of(p) == PrimitiveKind::kTriangle) {
    const uint32_t* t = g.triangle(p);
    tri[0][0] = t[0], tri[0][1] = t[1], tri[0][2] = t[2];
    return 1;
  }
  const uint32_t* q = g.quad(p);
  tri[0][0] = q[0], tri[0][1] = q[1], tri[0][2] = q[3];
  tri[1][0] = q[2], tri[1][1] = q[3], tri[1][2] = q[1];
  return 2;
}

}  // namespace topovox::detail
