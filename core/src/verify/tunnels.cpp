// k-tunnel-freeness (Cohen-Or and Kaufman): no segment joining the centres of two k-neighbouring
// voxels outside the result meets the surface, decided by an exact closed segment/triangle test.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "topovox/grid.h"
#include "topovox/status.h"
#include "topovox/verify.h"
#include "verify/predicates.h"
#include "verify/segment_triangle.h"
#include "verify/triangles.h"
#include "verify/voxel_keys.h"

namespace topovox {

using namespace verify_detail;

namespace {

// The voxels of the grid whose centres lie in t's bounding box grown by one voxel: every
// neighbour pair whose segment can reach the triangle has both centres there. Empty: lo > hi.
void tunnel_candidate_range(const Triangle& t, const Grid& grid, Index3& lo, Index3& hi) {
  for (int a = 0; a < 3; ++a) {
    // Centre i + 0.5 in [t.lo - 1, t.hi + 1]. Past 2^52 the +-1.5 may round, but the grid clip
    // then decides anyway (grid indices are below 2^20).
    lo[a] = clamp_index(std::ceil(t.lo[a] - 1.5), 0, grid.dims[a]);
    hi[a] = clamp_index(std::floor(t.hi[a] + 0.5), -1, grid.dims[a] - 1);
  }
}

}  // namespace

TunnelReport check_tunnel_free(const std::vector<Mesh>& meshes, const VoxelSet& result, int k) {
  if (!valid_k(k))
    throw Error(StatusCode::kInvalidArgument,
                "check_tunnel_free: k = " + std::to_string(k) + " is not 6, 18 or 26");
  const Grid& grid = result.grid();
  throw_if_error(validate(grid));
  const std::vector<LatticeMesh> lattice = to_lattice(meshes, grid);
  const std::vector<Index3> offsets = half_neighbourhood(k);

  // Count the candidate (triangle, pair) checks first, so that an oversized job is refused
  // before any work (a 2-triangle quad across a 2^11 grid already needs ~10^11).
  constexpr uint64_t kMaxChecks = uint64_t{1} << 31;
  uint64_t checks = 0;
  for_each_triangle(lattice, [&](const Triangle& t) {
    Index3 lo, hi;
    tunnel_candidate_range(t, grid, lo, hi);
    uint64_t n = offsets.size();
    for (int a = 0; a < 3; ++a) n = hi[a] < lo[a] ? 0 : n * uint64_t(hi[a] - lo[a] + 1);
    checks += n;  // n < 13 * 2^60 and checks <= 2^31 before: no overflow
    if (checks > kMaxChecks)
      throw Error(StatusCode::kResourceExhausted,
                  "check_tunnel_free: over " + std::to_string(kMaxChecks) +
                      " segment checks (triangles spanning many voxels); use a coarser grid");
  });

  const VoxelLookup in_result(result);
  TunnelReport report;
  report.k = k;
  report.tunnel_free = true;
  report.segments_checked = checks;
  const std::string ks = std::to_string(k);
  size_t mesh_index = 0;
  for (const LatticeMesh& mesh : lattice) {
    for (size_t ti = 0; ti < mesh.triangles.size(); ++ti) {
      const auto& tri = mesh.triangles[ti];
      const Triangle t =
          make_triangle(mesh.vertices[tri[0]], mesh.vertices[tri[1]], mesh.vertices[tri[2]]);
      Index3 lo, hi;
      tunnel_candidate_range(t, grid, lo, hi);
      auto centre = [](const Index3& v) {
        return Vec3d{double(v[0]) + 0.5, double(v[1]) + 0.5, double(v[2]) + 0.5};
      };
      Index3 v;
      for (v[2] = lo[2]; v[2] <= hi[2]; ++v[2]) {
        for (v[1] = lo[1]; v[1] <= hi[1]; ++v[1]) {
          for (v[0] = lo[0]; v[0] <= hi[0]; ++v[0]) {
            const Vec3d p = centre(v);
            const int side_p = orient3d(t.v[0], t.v[1], t.v[2], p);
            for (const Index3& o : offsets) {
              const Index3 n{v[0] + o[0], v[1] + o[1], v[2] + o[2]};
              if (n[0] >= grid.dims[0] || n[1] >= grid.dims[1] || n[2] >= grid.dims[2] ||
                  n[0] < 0 || n[1] < 0)
                continue;  // pairs of grid voxels only (offsets never lower z)
              // The geometry first: few segments meet a triangle, and only those need lookups.
              const Vec3d q = centre(n);
              const int side_q = orient3d(t.v[0], t.v[1], t.v[2], q);
              if (!segment_meets_triangle(p, q, side_p, side_q, t.v[0], t.v[1], t.v[2])) continue;
              if (in_result.contains(v[0], v[1], v[2]) || in_result.contains(n[0], n[1], n[2]))
                continue;
              report.tunnel_free = false;
              report.a = v;
              report.b = n;
              report.message = "the segment joining the centres of " + voxel_string(v) + " and " +
                               voxel_string(n) + ", both outside the result, meets triangle " +
                               std::to_string(ti) + " of mesh " + std::to_string(mesh_index) +
                               " ('" + meshes[mesh_index].name + "')";
              return report;
            }
          }
        }
      }
    }
    ++mesh_index;
  }
  report.message = "no segment joining the centres of two " + ks +
                   "-neighbouring voxels outside the result meets the surface; " +
                   std::to_string(checks) + " segments checked";
  return report;
}

}  // namespace topovox
