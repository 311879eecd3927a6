// The sparse property checks of a result: within the cover, thinness (voxels per column) and
// connected components, over the result's bricks (never dense in the grid).
#include <algorithm>
#include <bit>
#include <unordered_map>
#include <utility>
#include <vector>

#include "topovox/grid.h"
#include "topovox/status.h"
#include "topovox/verify.h"
#include "verify/triangles.h"
#include "verify/voxel_keys.h"

namespace topovox {

using namespace verify_detail;

CoverReport check_within_cover(const std::vector<Mesh>& meshes, const VoxelSet& result) {
  const Grid& grid = result.grid();
  throw_if_error(validate(grid));
  const std::vector<LatticeMesh> lattice = to_lattice(meshes, grid);
  const std::vector<Brick> bricks = result.sorted_bricks();
  CoverReport report;
  if (bricks.empty()) return report;

  std::unordered_map<uint64_t, uint32_t, KeyHash> brick_index;
  brick_index.reserve(bricks.size());
  Index3 lo{bricks[0].coord.x, bricks[0].coord.y, bricks[0].coord.z}, hi = lo;
  for (size_t b = 0; b < bricks.size(); ++b) {
    const Index3 c{bricks[b].coord.x, bricks[b].coord.y, bricks[b].coord.z};
    brick_index.emplace(brick_key(c[0], c[1], c[2]), uint32_t(b));
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], c[a]);
      hi[a] = std::max(hi[a], c[a]);
    }
  }
  // Bin the triangles into the result's bricks only (sparse, however large the grid): pairs of
  // (brick, triangle id), the id counting triangles over all meshes in order.
  std::vector<std::pair<uint32_t, uint64_t>> pairs;
  uint64_t id = 0;
  for_each_triangle(lattice, [&](const Triangle& t) {
    for_each_candidate_cell(t, double(kBrickSize), lo, hi, [&](const Index3& c) {
      const auto it = brick_index.find(brick_key(c[0], c[1], c[2]));
      if (it != brick_index.end()) pairs.emplace_back(it->second, id);
    });
    ++id;
  });
  std::sort(pairs.begin(), pairs.end());
  std::vector<uint64_t> first_id{0};  // first triangle id of each mesh
  for (const LatticeMesh& m : lattice) first_id.push_back(first_id.back() + m.triangles.size());
  auto triangle = [&](uint64_t tid) {
    const size_t m =
        size_t(std::upper_bound(first_id.begin(), first_id.end(), tid) - first_id.begin() - 1);
    const LatticeMesh& mesh = lattice[m];
    const auto& tri = mesh.triangles[size_t(tid - first_id[m])];
    return make_triangle(mesh.vertices[tri[0]], mesh.vertices[tri[1]], mesh.vertices[tri[2]]);
  };

  size_t p = 0;
  for (size_t b = 0; b < bricks.size(); ++b) {
    const Brick& brick = bricks[b];
    std::array<uint64_t, 8> uncovered = brick.mask;
    const int64_t bx = int64_t(brick.coord.x) * kBrickSize,
                  by = int64_t(brick.coord.y) * kBrickSize,
                  bz = int64_t(brick.coord.z) * kBrickSize;
    for (; p < pairs.size() && pairs[p].first == b; ++p) {
      const Triangle t = triangle(pairs[p].second);
      for (int lz = 0; lz < kBrickSize; ++lz) {
        uint64_t w = uncovered[size_t(lz)];
        while (w) {
          const int bit = std::countr_zero(w);
          w &= w - 1;
          if (triangle_meets_voxel(t, bx + (bit & 7), by + (bit >> 3), bz + lz))
            uncovered[size_t(lz)] &= ~(uint64_t{1} << bit);
        }
      }
    }
    for (int lz = 0; lz < kBrickSize; ++lz) {
      const uint64_t w = uncovered[size_t(lz)];
      if (!w) continue;
      if (report.stray_voxels == 0) {
        const int bit = std::countr_zero(w);
        report.first_stray = {bx + (bit & 7), by + (bit >> 3), bz + lz};
      }
      report.stray_voxels += uint64_t(std::popcount(w));
    }
  }
  return report;
}

int64_t max_voxels_per_column(const VoxelSet& result, int axis) {
  if (axis < 0 || axis > 2)
    throw Error(StatusCode::kInvalidArgument,
                "max_voxels_per_column: axis = " + std::to_string(axis) + " is not 0, 1 or 2");
  const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
  std::unordered_map<uint64_t, int64_t, KeyHash> columns;
  int64_t best = 0;
  for (const Brick& brick : result.sorted_bricks()) {
    const Index3 base{int64_t(brick.coord.x) * kBrickSize, int64_t(brick.coord.y) * kBrickSize,
                      int64_t(brick.coord.z) * kBrickSize};
    // Count per column of the brick first, then add the 64 local counts to the global columns.
    std::array<int, 64> local{};
    for (int lz = 0; lz < kBrickSize; ++lz) {
      uint64_t w = brick.mask[size_t(lz)];
      while (w) {
        const int bit = std::countr_zero(w);
        w &= w - 1;
        const int l[3] = {bit & 7, bit >> 3, lz};
        ++local[size_t(l[a1] + 8 * l[a2])];
      }
    }
    for (int c = 0; c < 64; ++c) {
      if (!local[size_t(c)]) continue;
      const uint64_t key = uint64_t(base[a1] + (c & 7)) << 32 | uint64_t(base[a2] + (c >> 3));
      int64_t& n = columns[key];
      n += local[size_t(c)];
      best = std::max(best, n);
    }
  }
  return best;
}

namespace {

template <class Index>
uint64_t count_components(const std::vector<Brick>& bricks, int k) {
  std::unordered_map<uint64_t, uint32_t, KeyHash> brick_index;
  brick_index.reserve(bricks.size());
  // First voxel index of each brick and of each of its z-words, for ranks of set bits.
  std::vector<Index> first(bricks.size() * 8);
  Index total = 0;
  for (size_t b = 0; b < bricks.size(); ++b) {
    brick_index.emplace(brick_key(bricks[b].coord.x, bricks[b].coord.y, bricks[b].coord.z),
                        uint32_t(b));
    for (int lz = 0; lz < 8; ++lz) {
      first[b * 8 + size_t(lz)] = total;
      total = Index(total + Index(std::popcount(bricks[b].mask[size_t(lz)])));
    }
  }
  std::vector<Index> parent(total);
  for (Index i = 0; i < total; ++i) parent[i] = i;
  auto find = [&](Index x) {
    while (parent[x] != x) {
      parent[x] = parent[parent[x]];
      x = parent[x];
    }
    return x;
  };
  uint64_t components = total;
  // Neighbours later in (z, y, x) order: half of the k-neighbourhood.
  const std::vector<Index3> offsets = half_neighbourhood(k);
  auto rank = [&](size_t b, int lx, int ly, int lz) {
    const int bit = Brick::bit(lx, ly);
    const uint64_t below = bricks[b].mask[size_t(lz)] & ((uint64_t{1} << bit) - 1);
    return Index(first[b * 8 + size_t(lz)] + Index(std::popcount(below)));
  };
  for (size_t b = 0; b < bricks.size(); ++b) {
    const BrickCoord& bc = bricks[b].coord;
    // The 27 bricks around this one (-1 when absent).
    std::array<int64_t, 27> around;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const auto it = brick_index.find(brick_key(bc.x + dx, bc.y + dy, bc.z + dz));
          around[size_t((dz + 1) * 9 + (dy + 1) * 3 + (dx + 1))] =
              it == brick_index.end() ? -1 : int64_t(it->second);
        }
    for (int lz = 0; lz < 8; ++lz) {
      uint64_t w = bricks[b].mask[size_t(lz)];
      while (w) {
        const int bit = std::countr_zero(w);
        w &= w - 1;
        const int lx = bit & 7, ly = bit >> 3;
        const Index self = rank(b, lx, ly, lz);
        for (const auto& o : offsets) {
          int nx = lx + int(o[0]), ny = ly + int(o[1]), nz = lz + int(o[2]);
          const int sx = nx < 0 ? -1 : (nx > 7 ? 1 : 0), sy = ny < 0 ? -1 : (ny > 7 ? 1 : 0),
                    sz = nz < 0 ? -1 : (nz > 7 ? 1 : 0);
          const int64_t nb = around[size_t((sz + 1) * 9 + (sy + 1) * 3 + (sx + 1))];
          if (nb < 0) continue;
          nx -= 8 * sx;
          ny -= 8 * sy;
          nz -= 8 * sz;
          if (!bricks[size_t(nb)].test(nx, ny, nz)) continue;
          const Index ra = find(self), rb = find(rank(size_t(nb), nx, ny, nz));
          if (ra != rb) {
            parent[std::max(ra, rb)] = std::min(ra, rb);
            --components;
          }
        }
      }
    }
  }
  return components;
}

}  // namespace

uint64_t connected_components(const VoxelSet& result, int k) {
  if (!valid_k(k))
    throw Error(StatusCode::kInvalidArgument,
                "connected_components: k = " + std::to_string(k) + " is not 6, 18 or 26");
  const std::vector<Brick> bricks = result.sorted_bricks();
  uint64_t voxels = 0;
  for (const Brick& b : bricks) voxels += uint64_t(b.count());
  if (voxels < (uint64_t{1} << 32)) return count_components<uint32_t>(bricks, k);
  return count_components<uint64_t>(bricks, k);
}

}  // namespace topovox
