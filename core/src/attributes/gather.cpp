// The attribute pass's candidates for one tile: the neighbouring bins that can matter (from the
// tile's set voxels in its outermost layers) and the primitives of those bins near the tile.
#include "attributes/gather.h"

#include <algorithm>
#include <cmath>
#include <tuple>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace topovox::detail {

namespace {

// The index of tile `coord` in the bins (z-y-x sorted), or -1.
int64_t find_tile(const TileBins& bins, const std::array<int32_t, 3>& coord) {
  auto less = [](const std::array<int32_t, 3>& a, const std::array<int32_t, 3>& b) {
    return std::tie(a[2], a[1], a[0]) < std::tie(b[2], b[1], b[0]);
  };
  const auto it = std::lower_bound(bins.tiles.begin(), bins.tiles.end(), coord, less);
  if (it == bins.tiles.end() || *it != coord) return -1;
  return int64_t(it - bins.tiles.begin());
}

// Rounded outward to float by far more than float's rounding (half a unit in the last place): a
// float box of these holds the double one.
float float_below(double x) {
  return float(x - (std::fabs(x) * 1e-6 + 1e-6));
}
float float_above(double x) {
  return float(x + (std::fabs(x) * 1e-6 + 1e-6));
}

}  // namespace

PrimitiveBoxes::PrimitiveBoxes(const LatticeGeometry& g, const TileBins* bins) {
  auto box = [&g](uint32_t p) {
    double lo[3], hi[3];
    primitive_bounds(g, p, lo, hi);
    std::array<float, 6> b;
    for (size_t a = 0; a < 3; ++a) b[a] = float_below(lo[a]), b[a + 3] = float_above(hi[a]);
    return b;
  };
  // In parallel (the job's set-up waits for it), each entry written by one range only. The gather
  // reads the binned boxes where there are bins, else the per-primitive ones: only those are kept.
  auto build = [](std::vector<std::array<float, 6>>& out, size_t n, auto&& box_of) {
    out.resize(n);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const auto& range) {
      for (size_t i = range.begin(); i < range.end(); ++i) out[i] = box_of(i);
    });
  };
  build(boxes, g.primitive_count(), [&](size_t p) { return box(uint32_t(p)); });
  if (bins && bins->size() > 0) {
    // Copied from the per-primitive boxes (each computed once, its vertices read in order), which
    // the gather then no longer needs.
    build(binned, bins->prims.size(), [&](size_t i) { return boxes[bins->prims[i]]; });
    std::vector<std::array<float, 6>>().swap(boxes);
  }
}

// Which of the 26 neighbouring tiles (index (dz + 1) * 9 + (dy + 1) * 3 + dx + 1; 13 is the tile)
// can hold a primitive that matters here and is not in the tile's own bin. Such a primitive has a
// point within the radius (at most 1) of a set voxel's centre outside the tile (else it would meet
// the tile), in the neighbour across the sides that point is beyond; the binning holds it there (a
// point within rounding of another tile's side may be binned there instead: that tile is across a
// side as near). Only set voxels in the tile's outermost layer have a centre within the radius
// (plus any rounding below half a voxel) of a side, so a neighbour is needed only if one set voxel
// lies in the outermost layer of every side it is across.
std::array<bool, 27> neighbours_in_reach(const TileJob& tile, const TileBricks& bricks) {
  std::array<bool, 27> needed{};
  needed[13] = true;
  int64_t last_brick[3], last_voxel[3], first_brick[3];
  for (size_t a = 0; a < 3; ++a) {
    first_brick[a] = tile.origin[a] / kBrickSize;
    last_brick[a] = (tile.size[a] - 1) / kBrickSize;
    last_voxel[a] = (tile.size[a] - 1) % kBrickSize;
  }
  constexpr uint64_t kColumn = 0x0101010101010101ull, kRow = 0xFF;
  for (const Brick& b : bricks.bricks) {
    const int64_t local[3] = {b.coord.x - first_brick[0], b.coord.y - first_brick[1],
                              b.coord.z - first_brick[2]};
    // Per axis and side (-1, 0: none, +1) whether this brick touches it, and which bits.
    bool at[3][3];
    for (size_t a = 0; a < 3; ++a)
      at[a][0] = local[a] == 0, at[a][1] = true, at[a][2] = local[a] == last_brick[a];
    if (!at[0][0] && !at[0][2] && !at[1][0] && !at[1][2] && !at[2][0] && !at[2][2]) continue;
    const uint64_t x_bits[3] = {kColumn, ~uint64_t{0}, kColumn << last_voxel[0]};
    const uint64_t y_bits[3] = {kRow, ~uint64_t{0}, kRow << (8 * last_voxel[1])};
    for (int dz = 0; dz < 3; ++dz) {
      if (!at[2][dz]) continue;
      const int z0 = dz == 0 ? 0 : dz == 2 ? int(last_voxel[2]) : 0;
      const int z1 = dz == 0 ? 0 : dz == 2 ? int(last_voxel[2]) : kBrickSize - 1;
      for (int dy = 0; dy < 3; ++dy) {
        if (!at[1][dy]) continue;
        for (int dx = 0; dx < 3; ++dx) {
          if (!at[0][dx] || needed[size_t(dz * 9 + dy * 3 + dx)]) continue;
          const uint64_t bits = x_bits[dx] & y_bits[dy];
          for (int z = z0; z <= z1; ++z)
            if (b.mask[size_t(z)] & bits) needed[size_t(dz * 9 + dy * 3 + dx)] = true;
        }
      }
    }
  }
  return needed;
}

// The pass's primitives whose bounds come within the radius of a voxel centre of the tile: from
// the bins of the tile and its neighbours (or the neighbouring solid columns), each once. Their
// order does not matter (the nearest point rule is a total order on distance, geometry and
// primitive; the two triangles of a quad stay in their order), except for the fallback among
// Embree-only geometry: with any primitive but a mesh's they are sorted, as they always were.
void gather(const AttributePassInput& in, const PrimitiveBoxes& boxes, const TileJob& tile,
            const std::array<bool, 27>& needed, double radius, SeenPrimitives& seen,
            std::vector<uint32_t>& ids) {
  ids.clear();
  const LatticeGeometry& g = in.sources->lattice();
  seen.next(g.primitive_count());
  // The box the primitives' bounds must meet, rounded outward to float.
  float first[3], last[3];
  for (size_t a = 0; a < 3; ++a) {
    first[a] = float_below(double(tile.origin[a]) + 0.5 - radius);
    last[a] = float_above(double(tile.origin[a]) + tile.size[a] - 0.5 + radius);
  }
  // `box_of` gives entry i's box: from the binned boxes in sequence where there are any.
  auto add_near = [&](const std::vector<uint32_t>& prims, uint64_t begin, uint64_t end,
                      auto box_of) {
    for (uint64_t i = begin; i < end; ++i) {
      const std::array<float, 6>& b = box_of(i);
      if (b[3] >= first[0] && b[0] <= last[0] && b[4] >= first[1] && b[1] <= last[1] &&
          b[5] >= first[2] && b[2] <= last[2] && seen.first_time(prims[i]))
        ids.push_back(prims[i]);
    }
  };
  const std::array<int32_t, 3>& t = tile.coord;
  if (in.bins && in.bins->size() > 0) {
    const std::vector<std::array<float, 6>>& binned = boxes.binned;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          if (!needed[size_t((dz + 1) * 9 + (dy + 1) * 3 + dx + 1)]) continue;
          const int64_t i = find_tile(*in.bins, {t[0] + dx, t[1] + dy, t[2] + dz});
          if (i >= 0)
            add_near(in.bins->prims, in.bins->offsets[size_t(i)], in.bins->offsets[size_t(i) + 1],
                     [&](uint64_t e) -> const std::array<float, 6>& { return binned[e]; });
        }
  } else if (in.solid) {
    const ColumnBins& c = in.solid->axis(2);
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if (!needed[size_t(9 + (dy + 1) * 3 + dx + 1)]) continue;  // columns: no z side
        const int64_t i = c.find(t[0] + dx, t[1] + dy);
        if (i >= 0)
          add_near(
              c.prims, c.offsets[size_t(i)], c.offsets[size_t(i) + 1],
              [&](uint64_t e) -> const std::array<float, 6>& { return boxes.boxes[c.prims[e]]; });
      }
  }
  seen.clear(ids);
  const uint32_t meshes_end = g.meshes().end;
  if (std::any_of(ids.begin(), ids.end(), [&](uint32_t p) { return p >= meshes_end; }))
    std::sort(ids.begin(), ids.end());
}

}  // namespace topovox::detail
