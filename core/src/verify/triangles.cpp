// Triangles in lattice space: the conservative overlap test (separating axes) and the meshes
// moved into the grid's lattice.
#include "verify/triangles.h"

#include <string>

#include "topovox/status.h"
#include "topovox/verify.h"

namespace topovox::verify_detail {

namespace {

// Lattice coordinates beyond this are rejected: cubes of differences then stay below 2^190.
constexpr double kMaxLatticeCoordinate = 0x1p60;

// Relative slack of the separating-axis tests. Each projection is a 3-term dot product (error at
// most 3.4e-16 |axis|_1 * magnitude), so separation is only declared when it is certain; voxels
// within ~1e-12 * magnitude of a triangle count as touched (erring toward touched is safe: it
// only removes voxels from I^d and O^d, or hides a stray voxel in check_within_cover).
constexpr double kTouchSlack = 1e-12;

bool separated_on_axis(const Triangle& t, const Vec3d& axis, const Vec3d& centre,
                       double magnitude) {
  const double axis_norm = std::fabs(axis.x) + std::fabs(axis.y) + std::fabs(axis.z);
  if (!(axis_norm > 0)) return false;
  const double p0 = dot(axis, t.v[0]), p1 = dot(axis, t.v[1]), p2 = dot(axis, t.v[2]);
  const double pc = dot(axis, centre);
  const double radius = 0.5 * axis_norm;
  const double tol = kTouchSlack * axis_norm * magnitude;
  const double lo = std::min({p0, p1, p2}), hi = std::max({p0, p1, p2});
  return lo - pc > radius + tol || pc - hi > radius + tol;
}

}  // namespace

Triangle make_triangle(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  Triangle t{{a, b, c}, a, a, 0};
  for (const Vec3d& p : t.v) {
    for (int i = 0; i < 3; ++i) {
      t.lo[i] = std::min(t.lo[i], p[i]);
      t.hi[i] = std::max(t.hi[i], p[i]);
      t.scale = std::max(t.scale, std::fabs(p[i]));
    }
  }
  return t;
}

bool triangle_meets_voxel(const Triangle& t, int64_t i, int64_t j, int64_t k) {
  const Vec3d lo{double(i), double(j), double(k)};
  for (int a = 0; a < 3; ++a)
    if (t.hi[a] < lo[a] || t.lo[a] > lo[a] + 1) return false;  // exact: bounds are exact
  const Vec3d centre{lo.x + 0.5, lo.y + 0.5, lo.z + 0.5};
  const double magnitude =
      std::max({t.scale, std::fabs(centre.x), std::fabs(centre.y), std::fabs(centre.z)}) + 1;
  const Vec3d e[3] = {sub(t.v[1], t.v[0]), sub(t.v[2], t.v[1]), sub(t.v[0], t.v[2])};
  if (separated_on_axis(t, cross(e[0], e[1]), centre, magnitude)) return false;
  for (const Vec3d& d : e) {
    if (separated_on_axis(t, {0, d.z, -d.y}, centre, magnitude)) return false;
    if (separated_on_axis(t, {-d.z, 0, d.x}, centre, magnitude)) return false;
    if (separated_on_axis(t, {d.y, -d.x, 0}, centre, magnitude)) return false;
  }
  return true;
}

std::vector<LatticeMesh> to_lattice(const std::vector<Mesh>& meshes, const Grid& grid) {
  std::vector<LatticeMesh> out;
  out.reserve(meshes.size());
  for (const Mesh& mesh : meshes) {
    throw_if_error(validate(mesh));
    LatticeMesh& lm = out.emplace_back();
    lm.vertices.resize(mesh.vertex_count());
    for (size_t v = 0; v < mesh.vertex_count(); ++v)
      lm.vertices[v] = grid.lattice_from_world(mesh.vertex(v));
    lm.triangles.reserve(mesh.triangle_count() + 2 * mesh.quad_count());
    for (size_t t = 0; t < mesh.triangle_count(); ++t)
      lm.triangles.push_back(
          {mesh.triangles[3 * t], mesh.triangles[3 * t + 1], mesh.triangles[3 * t + 2]});
    for (size_t q = 0; q < mesh.quad_count(); ++q) {
      const uint32_t* v = &mesh.quads[4 * q];
      lm.triangles.push_back({v[0], v[1], v[2]});
      lm.triangles.push_back({v[0], v[2], v[3]});
    }
    for (const auto& tri : lm.triangles) {
      for (const uint32_t v : tri) {
        const Vec3d& p = lm.vertices[v];
        if (!(std::fabs(p.x) <= kMaxLatticeCoordinate && std::fabs(p.y) <= kMaxLatticeCoordinate &&
              std::fabs(p.z) <= kMaxLatticeCoordinate)) {
          throw Error(StatusCode::kInvalidArgument,
                      "verify: mesh '" + mesh.name + "' vertex " + std::to_string(v) +
                          " is more than 2^60 voxels from the grid origin");
        }
      }
    }
  }
  return out;
}

bool triangle_meets_voxel(const std::array<Vec3d, 3>& triangle, int64_t i, int64_t j, int64_t k) {
  return triangle_meets_voxel(make_triangle(triangle[0], triangle[1], triangle[2]), i, j, k);
}

}  // namespace topovox::verify_detail
