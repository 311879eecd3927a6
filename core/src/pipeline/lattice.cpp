// The lattice transform: meshes, analytic primitives, curves and Embree-only geometry moved into
// the grid's lattice space, exactly as Grid::lattice_from_world computes it.
#include "pipeline/lattice.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "geometry/curve_cubics.h"
#include "pipeline/saturating.h"

namespace topovox::detail {

namespace {

// The meshes' vertices in lattice space (instances transformed in double first), their
// triangles and quads on the shared vertex array. Returns the largest |coordinate|. Parallel over
// every vertex of every placement at once, so a million small instances cost what one big mesh
// of as many vertices does; checks `cancel` per chunk.
double add_meshes(const std::vector<MeshPlacement>& part_meshes, const Grid& grid,
                  LatticeGeometry& g, const CancelToken* cancel) {
  // first[i]: the first vertex of placement i in the shared array.
  std::vector<size_t> first(part_meshes.size() + 1, 0);
  size_t tris = 0, quads = 0;
  for (size_t i = 0; i < part_meshes.size(); ++i) {
    const Mesh& m = *part_meshes[i].mesh;
    first[i + 1] = first[i] + m.vertex_count();
    tris += m.triangles.size();
    quads += m.quads.size();
  }
  const size_t verts = first.back();
  g.positions.resize(3 * verts);
  g.exact.resize(3 * verts);
  g.triangles.reserve(tris);
  g.quads.reserve(quads);
  const double max_coordinate = tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, verts, 1 << 14), 0.0,
      [&](const auto& r, double mx) {
        if (cancel) cancel->check();
        // The placement holding vertex r.begin(), then on through the placements of the chunk.
        size_t i =
            size_t(std::upper_bound(first.begin(), first.end(), r.begin()) - first.begin()) - 1;
        for (size_t v = r.begin(); v < r.end(); ++v) {
          while (v >= first[i + 1]) ++i;
          const Mesh& m = *part_meshes[i].mesh;
          const Affine* T = part_meshes[i].transform;
          // Instances: the transform in double, then as Grid::lattice_from_world, bit for bit.
          const Vec3d w = T ? T->apply(m.vertex(v - first[i])) : m.vertex(v - first[i]);
          for (int a = 0; a < 3; ++a) {
            const double l = (w[a] - grid.origin[a]) / grid.voxel_size;
            g.exact[3 * v + size_t(a)] = l;
            g.positions[3 * v + size_t(a)] = float(l);
            mx = std::max(mx, std::fabs(l));
          }
        }
        return mx;
      },
      [](double x, double y) { return std::max(x, y); });
  for (size_t i = 0; i < part_meshes.size(); ++i) {
    if (cancel && (i & 4095) == 0) cancel->check();
    const Mesh& m = *part_meshes[i].mesh;
    const uint32_t offset = uint32_t(first[i]);
    for (uint32_t v : m.triangles) g.triangles.push_back(v + offset);
    for (uint32_t v : m.quads) g.quads.push_back(v + offset);
  }
  return max_coordinate;
}

// An analytic or user primitive: its lattice bounds, and a sphere's or ellipsoid's lattice
// quadric. Returns the largest |coordinate| of its bounds.
double add_shape(const Primitive* p, const Grid& grid, LatticeGeometry& g) {
  double max_coordinate = 0;
  const Box3d b = p->bounds();
  const Vec3d lo = grid.lattice_from_world(b.lo), hi = grid.lattice_from_world(b.hi);
  LatticeShape s{p, {}, {}, false, {}, {}};
  double Q[9], t[3];
  if (analytic_quadric(*p, Q, t)) {
    s.quadric = true;
    for (int i = 0; i < 9; ++i) s.Q[i] = Q[i] * grid.voxel_size * grid.voxel_size;
    const Vec3d lc = grid.lattice_from_world({t[0], t[1], t[2]});
    s.c[0] = lc.x, s.c[1] = lc.y, s.c[2] = lc.z;
  }
  for (int a = 0; a < 3; ++a) {
    // Padded by a relative hair: the transform to lattice space rounds.
    const double pad = 1e-9 * (1 + std::fabs(lo[a]) + std::fabs(hi[a]));
    s.lo[a] = lo[a] - pad;
    s.hi[a] = hi[a] + pad;
    max_coordinate = std::max({max_coordinate, std::fabs(s.lo[a]), std::fabs(s.hi[a])});
  }
  g.shapes.push_back(s);
  return max_coordinate;
}

// Every segment of the curves as a lattice cubic with its bounds. Returns the largest
// |coordinate| of the bounds.
double add_centre_lines(const Curves& c, const Grid& grid, LatticeGeometry& g) {
  double max_coordinate = 0;
  for (size_t seg = 0; seg < c.segments.size(); ++seg) {
    double q[3][4];
    segment_cubic(c, seg, q);
    LatticeCurve lc{};
    const double o[3] = {grid.origin.x, grid.origin.y, grid.origin.z};
    for (int a = 0; a < 3; ++a) {
      lc.q[a][0] = (q[a][0] - o[a]) / grid.voxel_size;
      for (int k = 1; k < 4; ++k) lc.q[a][k] = q[a][k] / grid.voxel_size;
      cubic_bounds(lc.q[a], lc.lo[a], lc.hi[a]);
      const double pad = 1e-9 * (1 + std::fabs(lc.lo[a]) + std::fabs(lc.hi[a]));
      lc.lo[a] -= pad, lc.hi[a] += pad;
      max_coordinate = std::max({max_coordinate, std::fabs(lc.lo[a]), std::fabs(lc.hi[a])});
    }
    g.curves.push_back(lc);
  }
  return max_coordinate;
}

// Subdivision surfaces and tubes: float lattice copies for Embree, bounds from the control
// points (the limit surface lies in the control mesh's hull; a tube within its radius of the
// centre line's bounds).
float to_float_lattice(double v, int a, const Grid& grid) {
  return float((v - grid.origin[a]) / grid.voxel_size);
}

LatticeEmbreeOnly subdivision_surface(const SubdivisionMesh& m, const Grid& grid) {
  LatticeEmbreeOnly e;
  e.subdivision = &m;
  e.points.resize(m.positions.size());
  for (int a = 0; a < 3; ++a) e.lo[a] = 1e300, e.hi[a] = -1e300;
  for (size_t i = 0; i < m.positions.size(); ++i) {
    const int a = int(i % 3);
    e.points[i] = to_float_lattice(m.positions[i], a, grid);
    e.lo[a] = std::min(e.lo[a], double(e.points[i]) - 1e-3);
    e.hi[a] = std::max(e.hi[a], double(e.points[i]) + 1e-3);
  }
  return e;
}

LatticeEmbreeOnly tube(const Curves& c, const Grid& grid) {
  LatticeEmbreeOnly e;
  e.curves = &c;
  e.points.resize(c.points.size());
  e.tangents.resize(c.tangents.size());
  const Box3d b = curve_bounds(c);
  double rmax = 0;
  for (size_t i = 0; i < c.points.size(); ++i) {
    const int a = int(i % 4);
    e.points[i] =
        a < 3 ? to_float_lattice(c.points[i], a, grid) : float(c.points[i] / grid.voxel_size);
    if (a == 3) rmax = std::max(rmax, double(e.points[i]));
  }
  for (size_t i = 0; i < c.tangents.size(); ++i)
    e.tangents[i] = float(c.tangents[i] / grid.voxel_size);
  for (int a = 0; a < 3; ++a) {
    e.lo[a] = (b.lo[a] - grid.origin[a]) / grid.voxel_size - rmax - 1e-3;
    e.hi[a] = (b.hi[a] - grid.origin[a]) / grid.voxel_size + rmax + 1e-3;
  }
  return e;
}

// Refuses a part whose `what` reaches `max_coordinate` voxels from the grid's origin when that is
// past kMaxLatticeCoordinate (NaN is refused by the scene's own gate before this).
void check_range(double max_coordinate, const char* what) {
  if (!(max_coordinate > kMaxLatticeCoordinate)) return;
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "%s: geometry lies %.3g voxels from the grid's origin; at most 2^40 (%.3g) are "
                "supported (scale the scene, or choose a grid nearer to it)",
                what, max_coordinate, kMaxLatticeCoordinate);
  throw Error(StatusCode::kInvalidArgument, buf);
}

}  // namespace

LatticeGeometry to_lattice(const ScenePart& part, const Grid& grid, const CancelToken* cancel) {
  // Before the vertex arrays are allocated (instances can make them hundreds of megabytes).
  if (cancel) cancel->check();
  LatticeGeometry g;
  g.origin = grid.origin;
  g.voxel_size = grid.voxel_size;
  double max_coordinate = add_meshes(part.meshes, grid, g, cancel);
  check_range(max_coordinate, "meshes");
  double shapes = 0;
  for (const Primitive* p : part.shapes) {
    if (cancel && (g.shapes.size() & 4095) == 0) cancel->check();
    shapes = std::max(shapes, add_shape(p, grid, g));
  }
  check_range(shapes, "analytic and user primitives");
  double curves = 0;
  for (const Curves* c : part.centre_lines) {
    if (cancel) cancel->check();
    curves = std::max(curves, add_centre_lines(*c, grid, g));
  }
  check_range(curves, "curves");
  if (cancel) cancel->check();
  for (const SubdivisionMesh* m : part.subdivision)
    g.embree_only.push_back(subdivision_surface(*m, grid));
  for (const Curves* c : part.tubes) g.embree_only.push_back(tube(*c, grid));
  double embree_only = 0;
  for (const LatticeEmbreeOnly& e : g.embree_only)
    for (int a = 0; a < 3; ++a)
      embree_only = std::max({embree_only, std::fabs(e.lo[a]), std::fabs(e.hi[a])});
  check_range(embree_only, "subdivision surfaces and tubes");
  g.max_coordinate = std::max({max_coordinate, shapes, curves, embree_only});
  return g;
}

uint64_t lattice_bytes(const ScenePart& part) {
  uint64_t bytes = 0;
  for (const MeshPlacement& m : part.meshes) {
    // Double and float coordinates per vertex (and the placement's first vertex), the indices.
    bytes = sat_add(bytes, sat_mul(m.mesh->vertex_count(), 3 * (sizeof(double) + sizeof(float))));
    bytes = sat_add(bytes, sizeof(size_t) + sizeof(uint32_t) *
                                                (m.mesh->triangles.size() + m.mesh->quads.size()));
  }
  bytes = sat_add(bytes, sat_mul(part.shapes.size(), sizeof(LatticeShape)));
  for (const Curves* c : part.centre_lines)
    bytes = sat_add(bytes, sat_mul(c->segments.size(), sizeof(LatticeCurve)));
  for (const Curves* c : part.tubes)
    bytes = sat_add(
        bytes, sizeof(LatticeEmbreeOnly) + sizeof(float) * (c->points.size() + c->tangents.size()));
  for (const SubdivisionMesh* m : part.subdivision)
    bytes = sat_add(bytes, sizeof(LatticeEmbreeOnly) + sizeof(float) * m->positions.size());
  return bytes;
}

}  // namespace topovox::detail
