// Triangles in lattice space for the judge: the meshes moved into the grid's lattice, the
// conservative triangle/voxel overlap test, and the cells a triangle may meet.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "topovox/geometry.h"
#include "topovox/grid.h"

namespace topovox::verify_detail {

inline Vec3d sub(const Vec3d& a, const Vec3d& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
inline Vec3d cross(const Vec3d& a, const Vec3d& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double dot(const Vec3d& a, const Vec3d& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}

struct Triangle {
  Vec3d v[3];
  Vec3d lo, hi;  // bounds (exact)
  double scale;  // largest coordinate magnitude
};

Triangle make_triangle(const Vec3d& a, const Vec3d& b, const Vec3d& c);

// Whether the closed triangle meets the closed voxel box [i,i+1]x[j,j+1]x[k,k+1]; conservative
// (see kTouchSlack). The 13 axes of the separating axis theorem; a rounded axis is still an axis,
// so rounding in the axes themselves cannot cause a wrong "separated".
bool triangle_meets_voxel(const Triangle& t, int64_t i, int64_t j, int64_t k);

inline int64_t clamp_index(double v, int64_t lo, int64_t hi) {
  if (!(v > double(lo))) return lo;  // also NaN
  if (v > double(hi)) return hi;
  return int64_t(v);
}

using Index3 = std::array<int64_t, 3>;

// Calls f(c) for a superset of the cells (cell c covers [c * cell, (c + 1) * cell] per axis,
// inclusive cell range [clip_lo, clip_hi]) that the closed triangle meets: its bounding box cut to
// the slab around its plane along the dominant normal axis, column by column. `cell` is 1 (voxels)
// or 8 (bricks). The slab is widened by the largest deviation of the vertices from the computed
// plane, so a badly rounded normal (slivers) only widens the candidate set.
template <class F>
void for_each_candidate_cell(const Triangle& t, double cell, const Index3& clip_lo,
                             const Index3& clip_hi, F&& f) {
  Index3 lo, hi;
  for (int a = 0; a < 3; ++a) {
    lo[a] = clamp_index(std::ceil(t.lo[a] / cell) - 1, clip_lo[a], clip_hi[a] + 1);
    hi[a] = clamp_index(std::floor(t.hi[a] / cell), clip_lo[a] - 1, clip_hi[a]);
    if (lo[a] > hi[a]) return;
  }
  const Vec3d n = cross(sub(t.v[1], t.v[0]), sub(t.v[2], t.v[0]));
  int d = 0;
  for (int a = 1; a < 3; ++a)
    if (std::fabs(n[a]) > std::fabs(n[d])) d = a;
  const int a1 = (d + 1) % 3, a2 = (d + 2) % 3;
  Index3 c;
  if (!(std::fabs(n[d]) > 0) || !std::isfinite(n[d])) {
    for (c[2] = lo[2]; c[2] <= hi[2]; ++c[2])
      for (c[1] = lo[1]; c[1] <= hi[1]; ++c[1])
        for (c[0] = lo[0]; c[0] <= hi[0]; ++c[0]) f(c);
    return;
  }
  const double g1 = -n[a1] / n[d], g2 = -n[a2] / n[d];  // |g| <= 1
  const Vec3d& o = t.v[0];
  auto plane = [&](double x1, double x2) { return o[d] + g1 * (x1 - o[a1]) + g2 * (x2 - o[a2]); };
  double deviation = 0;
  for (const Vec3d& p : t.v) deviation = std::max(deviation, std::fabs(plane(p[a1], p[a2]) - p[d]));
  const double slack = deviation * (1 + 1e-9) + 1e-9 * (1 + t.scale + cell);
  const double g_lo = cell * (std::min(g1, 0.0) + std::min(g2, 0.0));
  const double g_hi = cell * (std::max(g1, 0.0) + std::max(g2, 0.0));
  for (c[a2] = lo[a2]; c[a2] <= hi[a2]; ++c[a2]) {
    for (c[a1] = lo[a1]; c[a1] <= hi[a1]; ++c[a1]) {
      const double z = plane(double(c[a1]) * cell, double(c[a2]) * cell);
      const double z_lo = std::max(z + g_lo - slack, t.lo[d]);
      const double z_hi = std::min(z + g_hi + slack, t.hi[d]);
      if (z_lo > z_hi) continue;
      const int64_t k_lo = clamp_index(std::ceil(z_lo / cell) - 1, lo[d], hi[d] + 1);
      const int64_t k_hi = clamp_index(std::floor(z_hi / cell), lo[d] - 1, hi[d]);
      for (c[d] = k_lo; c[d] <= k_hi; ++c[d]) f(c);
    }
  }
}

// The meshes in lattice coordinates (double), quads split along their 0-2 diagonal.
struct LatticeMesh {
  std::vector<Vec3d> vertices;
  std::vector<std::array<uint32_t, 3>> triangles;
};

// Validates the meshes (kInvalidArgument) and refuses vertices more than 2^60 voxels from the
// grid's origin.
std::vector<LatticeMesh> to_lattice(const std::vector<Mesh>& meshes, const Grid& grid);

template <class F>
void for_each_triangle(const std::vector<LatticeMesh>& meshes, F&& f) {
  for (const LatticeMesh& m : meshes)
    for (const auto& tri : m.triangles)
      f(make_triangle(m.vertices[tri[0]], m.vertices[tri[1]], m.vertices[tri[2]]));
}

}  // namespace topovox::verify_detail
