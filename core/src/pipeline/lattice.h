// Lattice space: the scene's geometry moved into the grid's lattice (voxel (i,j,k) = [i,i+1]^3),
// the primitive index space the engines and the binning share, and each primitive's bounds.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "topovox/grid.h"
#include "topovox/scene.h"

namespace topovox::detail {

// Every input mesh moved into lattice space (voxel (i,j,k) = [i,i+1]^3). `exact` holds the lattice
// coordinates in double, computed as Grid::lattice_from_world does (so verify sees the same
// geometry): every decision is made on them. `positions` rounds them to float for the BVH, which
// only finds hits; hits near a piece end are settled on `exact`. Quads stay quads for Embree.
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

struct LatticeGeometry {
  std::vector<double> exact;         // xyz per vertex, lattice space
  std::vector<float> positions;      // the same, rounded to float (Embree's vertex buffer)
  double max_coordinate = 0;         // largest |lattice coordinate| of any vertex or shape bound
  std::vector<uint32_t> triangles;   // 3 per triangle
  std::vector<uint32_t> quads;       // 4 per quad
  std::vector<LatticeShape> shapes;  // primitive indices after the quads
  std::vector<LatticeCurve> curves;  // primitive indices after the shapes
  std::vector<LatticeEmbreeOnly> embree_only;  // primitive indices after the curves
  Vec3d origin;                                // world = origin + voxel_size * lattice
  double voxel_size = 1;
  size_t triangle_count() const { return triangles.size() / 3; }
  size_t quad_count() const { return quads.size() / 4; }
  size_t mesh_primitive_count() const { return triangle_count() + quad_count(); }
  size_t primitive_count() const {
    return mesh_primitive_count() + shapes.size() + curves.size() + embree_only.size();
  }
  bool is_mesh(uint32_t p) const { return p < mesh_primitive_count(); }
  bool is_shape(uint32_t p) const {
    return p >= mesh_primitive_count() && p < mesh_primitive_count() + shapes.size();
  }
  bool is_curve(uint32_t p) const {
    return p >= mesh_primitive_count() + shapes.size() &&
           p < mesh_primitive_count() + shapes.size() + curves.size();
  }
  bool is_embree_only(uint32_t p) const {
    return p >= mesh_primitive_count() + shapes.size() + curves.size();
  }
  const LatticeShape& shape(uint32_t p) const { return shapes[p - mesh_primitive_count()]; }
  const LatticeCurve& curve(uint32_t p) const {
    return curves[p - mesh_primitive_count() - shapes.size()];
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
  // Primitive p: triangles first, then quads.
  std::array<double, 3> vertex(uint32_t v) const {
    return {exact[3 * v], exact[3 * v + 1], exact[3 * v + 2]};
  }
};

// A mesh where the scene puts it: its own coordinates, or through an instance's transform.
struct MeshPlacement {
  const Mesh* mesh;
  const Affine* transform = nullptr;  // null: the identity
};

// `curves` become centre lines (the 1D targets); `tubes` and `subdivision` go to embree_only.
LatticeGeometry to_lattice(const std::vector<MeshPlacement>& meshes,
                           const std::vector<const Primitive*>& shapes,
                           const std::vector<Curves>& curves, const std::vector<Curves>& tubes,
                           const std::vector<SubdivisionMesh>& subdivision, const Grid& grid);

// Closed lattice bounds of primitive p.
inline void primitive_bounds(const LatticeGeometry& g, uint32_t p, double lo[3], double hi[3]) {
  if (g.is_shape(p)) {
    const LatticeShape& s = g.shape(p);
    for (int a = 0; a < 3; ++a) lo[a] = s.lo[a], hi[a] = s.hi[a];
    return;
  }
  if (g.is_curve(p)) {
    const LatticeCurve& c = g.curve(p);
    for (int a = 0; a < 3; ++a) lo[a] = c.lo[a], hi[a] = c.hi[a];
    return;
  }
  if (g.is_embree_only(p)) {
    const LatticeEmbreeOnly& e =
        g.embree_only[p - g.mesh_primitive_count() - g.shapes.size() - g.curves.size()];
    for (int a = 0; a < 3; ++a) lo[a] = e.lo[a], hi[a] = e.hi[a];
    return;
  }
  const bool tri = p < g.triangle_count();
  const uint32_t* idx =
      tri ? &g.triangles[3 * size_t(p)] : &g.quads[4 * (size_t(p) - g.triangle_count())];
  const int n = tri ? 3 : 4;
  for (int a = 0; a < 3; ++a) lo[a] = hi[a] = g.exact[3 * size_t(idx[0]) + a];
  for (int c = 1; c < n; ++c)
    for (int a = 0; a < 3; ++a) {
      const double v = g.exact[3 * size_t(idx[c]) + a];
      lo[a] = v < lo[a] ? v : lo[a];
      hi[a] = v > hi[a] ? v : hi[a];
    }
}

// The triangles of primitive p as vertex indices: a triangle, or a quad's two triangles
// (0, 1, 3) and (2, 3, 1), the split Embree uses. Returns how many.
inline int primitive_triangles(const LatticeGeometry& g, uint32_t p, uint32_t tri[2][3]) {
  if (p < g.triangle_count()) {
    const uint32_t* t = &g.triangles[3 * size_t(p)];
    tri[0][0] = t[0], tri[0][1] = t[1], tri[0][2] = t[2];
    return 1;
  }
  const uint32_t* q = &g.quads[4 * (size_t(p) - g.triangle_count())];
  tri[0][0] = q[0], tri[0][1] = q[1], tri[0][2] = q[3];
  tri[1][0] = q[2], tri[1][1] = q[3], tri[1][2] = q[1];
  return 2;
}

}  // namespace topovox::detail
