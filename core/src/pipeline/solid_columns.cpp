// Solid columns: primitives binned into columns of tiles along an axis, and the tiles of a solid
// pass, a layer at a time.
#include "pipeline/solid_columns.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>

#include "pipeline/tiling.h"

namespace topovox::detail {

namespace {

int64_t tiles_along(const Grid& grid, int axis, int tile_size) {
  return (grid.dims[size_t(axis)] + tile_size - 1) / tile_size;
}

bool column_less(const std::array<int32_t, 2>& x, const std::array<int32_t, 2>& y) {
  return x[1] != y[1] ? x[1] < y[1] : x[0] < y[0];
}

// Primitives into columns of tiles along w: sorted (column, primitive) pairs.
ColumnBins bin_columns(const LatticeGeometry& g, const Grid& grid, int tile_size, int w,
                       uint64_t budget) {
  ColumnBins bins;
  bins.w = w;
  bins.a = w == 0 ? 1 : 0;
  bins.b = w == 2 ? 1 : 2;
  const int64_t n_tiles[3] = {tiles_along(grid, 0, tile_size), tiles_along(grid, 1, tile_size),
                              tiles_along(grid, 2, tile_size)};
  struct Range {
    int32_t lo[3], hi[3];
    bool empty;
  };
  auto range = [&](uint32_t p) {
    double lo[3], hi[3];
    primitive_bounds(g, p, lo, hi);
    Range r{};
    r.empty = false;
    for (int ax = 0; ax < 3; ++ax) {
      const double l = std::floor((lo[ax] - kBinMargin) / tile_size);
      const double h = std::floor((hi[ax] + kBinMargin) / tile_size);
      // Along w a primitive outside the grid still crosses the grid's lines: it is kept, at the
      // nearest tile.
      if (ax != w && (h < 0 || l >= double(n_tiles[ax]))) r.empty = true;
      r.lo[ax] = int32_t(std::clamp(l, 0.0, double(n_tiles[ax] - 1)));
      r.hi[ax] = int32_t(std::clamp(h, 0.0, double(n_tiles[ax] - 1)));
    }
    return r;
  };
  const size_t n = g.primitive_count();
  std::vector<uint64_t> start(n + 1, 0);
  for (size_t p = 0; p < n; ++p) {
    const Range r = range(uint32_t(p));
    start[p + 1] = start[p] + (r.empty ? 0
                                       : uint64_t(r.hi[bins.a] - r.lo[bins.a] + 1) *
                                             uint64_t(r.hi[bins.b] - r.lo[bins.b] + 1));
  }
  const uint64_t pairs = start[n];
  struct Pair {
    uint64_t key;  // tile b, then tile a
    uint32_t prim;
  };
  const uint64_t bytes = pairs * (sizeof(Pair) + sizeof(uint32_t));
  if (bytes > budget)
    throw Error(StatusCode::kResourceExhausted,
                "memory_budget: binning " + std::to_string(pairs) +
                    " primitive-column pairs for the center target needs " +
                    std::to_string(bytes >> 20) + " MiB; raise the budget or use larger tiles");
  std::vector<Pair> all(pairs);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const auto& rg) {
    for (size_t p = rg.begin(); p < rg.end(); ++p) {
      const Range r = range(uint32_t(p));
      if (r.empty) continue;
      uint64_t o = start[p];
      for (int32_t tb = r.lo[bins.b]; tb <= r.hi[bins.b]; ++tb)
        for (int32_t ta = r.lo[bins.a]; ta <= r.hi[bins.a]; ++ta)
          all[o++] = {uint64_t(uint32_t(tb)) << 32 | uint32_t(ta), uint32_t(p)};
    }
  });
  start = {};
  tbb::parallel_sort(all.begin(), all.end(), [](const Pair& x, const Pair& y) {
    return x.key != y.key ? x.key < y.key : x.prim < y.prim;
  });
  bins.prims.resize(pairs);
  for (uint64_t i = 0; i < pairs; ++i) {
    if (i == 0 || all[i].key != all[i - 1].key) {
      bins.columns.push_back({int32_t(all[i].key & 0xFFFFFFFFu), int32_t(all[i].key >> 32)});
      bins.offsets.push_back(i);
      bins.first.push_back(INT32_MAX);
      bins.last.push_back(INT32_MIN);
    }
    bins.prims[i] = all[i].prim;
    const Range r = range(all[i].prim);
    bins.first.back() = std::min(bins.first.back(), r.lo[w]);
    bins.last.back() = std::max(bins.last.back(), r.hi[w]);
  }
  bins.offsets.push_back(pairs);
  return bins;
}

}  // namespace

int64_t ColumnBins::find(int32_t ta, int32_t tb) const {
  const std::array<int32_t, 2> key{ta, tb};
  const auto it = std::lower_bound(columns.begin(), columns.end(), key, column_less);
  if (it == columns.end() || (*it)[0] != ta || (*it)[1] != tb) return -1;
  return int64_t(it - columns.begin());
}

SolidTiles::SolidTiles(const LatticeGeometry& g, const Grid& grid, int tile_size, bool vote,
                       uint64_t budget)
    : vote_(vote), layers_(int32_t(tiles_along(grid, 2, tile_size))) {
  uint64_t used = 0;
  for (int w : {2, 0, 1}) {
    if (!vote && w != 2) continue;
    axes_[size_t(w)] = bin_columns(g, grid, tile_size, w, budget - std::min(budget, used));
    used += axes_[size_t(w)].prims.size() * sizeof(uint32_t) + axes_[size_t(w)].columns.size() * 24;
  }
}

uint64_t SolidTiles::bytes() const {
  uint64_t total = 0;
  for (const ColumnBins& c : axes_) total += c.prims.size() * 4 + c.columns.size() * 24;
  return total;
}

void SolidTiles::layer(int32_t z, std::vector<std::array<int32_t, 3>>& out) const {
  const size_t begin = out.size();
  const ColumnBins& zc = axes_[2];
  for (size_t c = 0; c < zc.columns.size(); ++c)
    if (zc.first[c] <= z && z <= zc.last[c]) out.push_back({zc.columns[c][0], zc.columns[c][1], z});
  if (!vote_) return;
  // Columns along x (a = y, b = z) and y (a = x, b = z) of this layer: sorted by b first.
  for (int w : {0, 1}) {
    const ColumnBins& cb = axes_[size_t(w)];
    auto it = std::lower_bound(cb.columns.begin(), cb.columns.end(),
                               std::array<int32_t, 2>{INT32_MIN, z}, column_less);
    for (; it != cb.columns.end() && (*it)[1] == z; ++it) {
      const size_t c = size_t(it - cb.columns.begin());
      for (int32_t t = cb.first[c]; t <= cb.last[c]; ++t)
        out.push_back(w == 0 ? std::array<int32_t, 3>{t, (*it)[0], z}
                             : std::array<int32_t, 3>{(*it)[0], t, z});
    }
  }
  std::sort(out.begin() + std::ptrdiff_t(begin), out.end(),
            [](const auto& x, const auto& y) { return x[1] != y[1] ? x[1] < y[1] : x[0] < y[0]; });
  out.erase(std::unique(out.begin() + std::ptrdiff_t(begin), out.end()), out.end());
}

}  // namespace topovox::detail
