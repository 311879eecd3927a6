// Solid columns: primitives binned into columns of tiles along an axis, and the tiles of a solid
// pass, a layer at a time.
#include "pipeline/solid_columns.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>

#include "pipeline/saturating.h"
#include "pipeline/tiling.h"

namespace topovox::detail {

namespace {

int64_t tiles_along(const Grid& grid, int axis, int tile_size) {
  return (grid.dims[size_t(axis)] + tile_size - 1) / tile_size;
}

bool column_less(const std::array<int32_t, 2>& x, const std::array<int32_t, 2>& y) {
  return x[1] != y[1] ? x[1] < y[1] : x[0] < y[0];
}

// A primitive's tile range per axis; along w a primitive outside the grid still crosses the
// grid's lines: it is kept, at the nearest tile.
struct ColumnRange {
  int32_t lo[3], hi[3];
  bool empty;
};

ColumnRange column_range(const LatticeGeometry& g, uint32_t p, const int64_t n_tiles[3],
                         int tile_size, int w) {
  double lo[3], hi[3];
  primitive_bounds(g, p, lo, hi);
  ColumnRange r{};
  r.empty = false;
  for (int ax = 0; ax < 3; ++ax) {
    const double l = std::floor((lo[ax] - kBinMargin) / tile_size);
    const double h = std::floor((hi[ax] + kBinMargin) / tile_size);
    if (ax != w && !(h >= 0 && l < double(n_tiles[ax]))) r.empty = true;
    r.lo[ax] = int32_t(std::clamp(l, 0.0, double(n_tiles[ax] - 1)));
    r.hi[ax] = int32_t(std::clamp(h, 0.0, double(n_tiles[ax] - 1)));
  }
  return r;
}

// Columns of primitive range r (the product of two ranges of at most 2^17 tiles: no overflow).
uint64_t column_count(const ColumnRange& r, int a, int b) {
  return r.empty ? 0 : uint64_t(r.hi[a] - r.lo[a] + 1) * uint64_t(r.hi[b] - r.lo[b] + 1);
}

struct ColumnPair {
  uint64_t key;  // tile b, then tile a
  uint32_t prim;
};

// Peak bytes of binning `pairs` pairs of n primitives into at most `columns` columns: the
// per-primitive offsets and the pairs, then the pairs with the bins made from them.
uint64_t column_bytes(size_t n, uint64_t pairs, uint64_t columns) {
  const uint64_t counting = sat_add(sat_mul(n + 1, 8), sat_mul(pairs, sizeof(ColumnPair)));
  const uint64_t sorted = sat_add(sat_mul(pairs, sizeof(ColumnPair) + sizeof(uint32_t)),
                                  sat_mul(std::min(pairs, columns), kColumnBytes));
  return std::max(counting, sorted);
}

// Primitives into columns of tiles along w: sorted (column, primitive) pairs, counted and checked
// against the budget before anything that grows with them is allocated.
ColumnBins bin_columns(const LatticeGeometry& g, const Grid& grid, int tile_size, int w,
                       uint64_t budget, const CancelToken* cancel) {
  ColumnBins bins;
  bins.w = w;
  bins.a = w == 0 ? 1 : 0;
  bins.b = w == 2 ? 1 : 2;
  const int64_t n_tiles[3] = {tiles_along(grid, 0, tile_size), tiles_along(grid, 1, tile_size),
                              tiles_along(grid, 2, tile_size)};
  auto range = [&](uint32_t p) { return column_range(g, p, n_tiles, tile_size, w); };
  const size_t n = g.primitive_count();
  const uint64_t pairs = tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, n, 4096), uint64_t{0},
      [&](const auto& rg, uint64_t sum) {
        if (cancel) cancel->check();
        for (size_t p = rg.begin(); p < rg.end(); ++p)
          sum = sat_add(sum, column_count(range(uint32_t(p)), bins.a, bins.b));
        return sum;
      },
      sat_add);
  const uint64_t bytes =
      column_bytes(n, pairs, uint64_t(n_tiles[bins.a]) * uint64_t(n_tiles[bins.b]));
  if (bytes > budget)
    throw Error(StatusCode::kResourceExhausted,
                "memory_budget: binning " + std::to_string(pairs) +
                    " primitive-column pairs for the center target needs " +
                    std::to_string(bytes >> 20) + " MiB, more than the " +
                    std::to_string(budget >> 20) +
                    " MiB left of the budget; raise the budget or use larger tiles");
  std::vector<uint64_t> start(n + 1, 0);
  for (size_t p = 0; p < n; ++p) {
    if (cancel && (p & 4095) == 0) cancel->check();
    start[p + 1] = start[p] + column_count(range(uint32_t(p)), bins.a, bins.b);
  }
  std::vector<ColumnPair> all(pairs);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const auto& rg) {
    if (cancel) cancel->check();
    for (size_t p = rg.begin(); p < rg.end(); ++p) {
      const ColumnRange r = range(uint32_t(p));
      if (r.empty) continue;
      uint64_t o = start[p];
      for (int32_t tb = r.lo[bins.b]; tb <= r.hi[bins.b]; ++tb)
        for (int32_t ta = r.lo[bins.a]; ta <= r.hi[bins.a]; ++ta)
          all[o++] = {uint64_t(uint32_t(tb)) << 32 | uint32_t(ta), uint32_t(p)};
    }
  });
  start = {};
  if (cancel) cancel->check();
  tbb::parallel_sort(all.begin(), all.end(), [](const ColumnPair& x, const ColumnPair& y) {
    return x.key != y.key ? x.key < y.key : x.prim < y.prim;
  });
  if (cancel) cancel->check();
  bins.prims.resize(pairs);
  for (uint64_t i = 0; i < pairs; ++i) {
    if (i == 0 || all[i].key != all[i - 1].key) {
      bins.columns.push_back({int32_t(all[i].key & 0xFFFFFFFFu), int32_t(all[i].key >> 32)});
      bins.offsets.push_back(i);
      bins.first.push_back(INT32_MAX);
      bins.last.push_back(INT32_MIN);
    }
    bins.prims[i] = all[i].prim;
    const ColumnRange r = range(all[i].prim);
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
                       uint64_t budget, const CancelToken* cancel)
    : vote_(vote), layers_(int32_t(tiles_along(grid, 2, tile_size))) {
  uint64_t used = 0;
  for (int w : {2, 0, 1}) {
    if (!vote && w != 2) continue;
    axes_[size_t(w)] = bin_columns(g, grid, tile_size, w, budget - std::min(budget, used), cancel);
    used += axes_[size_t(w)].bytes();
  }
}

uint64_t ColumnBins::bytes() const {
  return prims.size() * sizeof(uint32_t) + columns.size() * kColumnBytes;
}

uint64_t SolidTiles::bytes() const {
  uint64_t total = 0;
  for (const ColumnBins& c : axes_) total += c.bytes();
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
