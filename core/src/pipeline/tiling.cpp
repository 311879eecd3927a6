// Binning of primitives into the tiles their bounds meet, and the job of one tile.
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <atomic>
#include <cmath>

#include "pipeline/tiling.h"

namespace topovox::detail {

namespace {

struct TileRange {
  int32_t lo[3], hi[3];
  bool empty;
};

TileRange tile_range(const LatticeGeometry& g, uint32_t p, const int64_t tiles[3], int tile_size) {
  double lo[3], hi[3];
  primitive_bounds(g, p, lo, hi);
  TileRange r{};
  r.empty = false;
  for (int a = 0; a < 3; ++a) {
    const double l = std::floor((double(lo[a]) - kBinMargin) / tile_size);
    const double h = std::floor((double(hi[a]) + kBinMargin) / tile_size);
    if (h < 0 || l >= double(tiles[a])) r.empty = true;
    r.lo[a] = int32_t(std::clamp(l, 0.0, double(tiles[a] - 1)));
    r.hi[a] = int32_t(std::clamp(h, 0.0, double(tiles[a] - 1)));
  }
  return r;
}

uint64_t tile_key(int32_t x, int32_t y, int32_t z) {
  return uint64_t(z) << 42 | uint64_t(y) << 21 | uint64_t(x);
}

// Calls f(x, y, z) for every tile of the range, z-y-x (none when it is empty).
template <typename F>
void for_each_tile(const TileRange& t, F&& f) {
  if (t.empty) return;
  for (int32_t z = t.lo[2]; z <= t.hi[2]; ++z)
    for (int32_t y = t.lo[1]; y <= t.hi[1]; ++y)
      for (int32_t x = t.lo[0]; x <= t.hi[0]; ++x) f(x, y, z);
}

uint64_t tile_count(const TileRange& t) {
  return t.empty ? 0
                 : uint64_t(t.hi[0] - t.lo[0] + 1) * uint64_t(t.hi[1] - t.lo[1] + 1) *
                       uint64_t(t.hi[2] - t.lo[2] + 1);
}

// The grid in tiles.
struct TileLattice {
  int64_t tiles[3];
  int tile_size;
  uint64_t total() const { return uint64_t(tiles[0]) * uint64_t(tiles[1]) * uint64_t(tiles[2]); }
  uint64_t index(int32_t x, int32_t y, int32_t z) const {
    return (uint64_t(z) * uint64_t(tiles[1]) + uint64_t(y)) * uint64_t(tiles[0]) + uint64_t(x);
  }
};

// How many (tile, primitive) pairs the binning holds, so its memory is checked before it is taken.
uint64_t count_pairs(const LatticeGeometry& g, const TileLattice& tl) {
  const size_t n = g.primitive_count();
  std::vector<uint32_t> counts(n);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const auto& r) {
    for (size_t p = r.begin(); p < r.end(); ++p)
      counts[p] = uint32_t(tile_count(tile_range(g, uint32_t(p), tl.tiles, tl.tile_size)));
  });
  uint64_t pairs = 0;
  for (uint32_t c : counts) pairs += c;
  return pairs;
}

// A dense per-tile table (a counting sort), for grids with few enough tiles.
TileBins dense_bins(const LatticeGeometry& g, const TileLattice& tl, uint64_t pairs) {
  const size_t n = g.primitive_count();
  TileBins bins;
  std::vector<std::atomic<uint32_t>> per_tile(tl.total());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const auto& r) {
    for (size_t p = r.begin(); p < r.end(); ++p)
      for_each_tile(tile_range(g, uint32_t(p), tl.tiles, tl.tile_size),
                    [&](int32_t x, int32_t y, int32_t z) {
                      per_tile[tl.index(x, y, z)].fetch_add(1, std::memory_order_relaxed);
                    });
  });
  std::vector<uint64_t> cursor(tl.total());
  uint64_t at = 0;
  for (int32_t z = 0; z < tl.tiles[2]; ++z)
    for (int32_t y = 0; y < tl.tiles[1]; ++y)
      for (int32_t x = 0; x < tl.tiles[0]; ++x) {
        const uint64_t i = tl.index(x, y, z);
        const uint32_t c = per_tile[i].load(std::memory_order_relaxed);
        cursor[i] = at;
        if (c == 0) continue;
        bins.tiles.push_back({x, y, z});
        bins.offsets.push_back(at);
        at += c;
      }
  bins.offsets.push_back(at);
  per_tile = std::vector<std::atomic<uint32_t>>();
  bins.prims.resize(pairs);
  // Sequential fill keeps primitives ascending within each tile (deterministic order).
  for (size_t p = 0; p < n; ++p)
    for_each_tile(tile_range(g, uint32_t(p), tl.tiles, tl.tile_size),
                  [&](int32_t x, int32_t y, int32_t z) {
                    bins.prims[cursor[tl.index(x, y, z)]++] = uint32_t(p);
                  });
  return bins;
}

// Sorted (tile key, primitive) pairs, for grids with too many tiles for a dense table.
TileBins sparse_bins(const LatticeGeometry& g, const TileLattice& tl, uint64_t pairs) {
  const size_t n = g.primitive_count();
  TileBins bins;
  std::vector<uint64_t> start(n + 1, 0);
  for (size_t p = 0; p < n; ++p)
    start[p + 1] = start[p] + tile_count(tile_range(g, uint32_t(p), tl.tiles, tl.tile_size));
  struct Pair {
    uint64_t key;
    uint32_t prim;
  };
  std::vector<Pair> all(pairs);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const auto& r) {
    for (size_t p = r.begin(); p < r.end(); ++p) {
      uint64_t o = start[p];
      for_each_tile(tile_range(g, uint32_t(p), tl.tiles, tl.tile_size),
                    [&](int32_t x, int32_t y, int32_t z) {
                      all[o++] = {tile_key(x, y, z), uint32_t(p)};
                    });
    }
  });
  start = {};
  tbb::parallel_sort(all.begin(), all.end(), [](const Pair& a, const Pair& b) {
    return a.key != b.key ? a.key < b.key : a.prim < b.prim;
  });
  bins.prims.resize(pairs);
  for (uint64_t i = 0; i < pairs; ++i) {
    if (i == 0 || all[i].key != all[i - 1].key) {
      const uint64_t k = all[i].key;
      bins.tiles.push_back(
          {int32_t(k & 0x1FFFFF), int32_t((k >> 21) & 0x1FFFFF), int32_t(k >> 42)});
      bins.offsets.push_back(i);
    }
    bins.prims[i] = all[i].prim;
  }
  bins.offsets.push_back(pairs);
  return bins;
}

}  // namespace

TileBins bin_primitives(const LatticeGeometry& g, const Grid& grid, int tile_size,
                        uint64_t budget) {
  const TileLattice tl{
      {(grid.dims[0] + tile_size - 1) / tile_size, (grid.dims[1] + tile_size - 1) / tile_size,
       (grid.dims[2] + tile_size - 1) / tile_size},
      tile_size};
  const uint64_t pairs = count_pairs(g, tl);
  // A dense per-tile table when the grid has few enough tiles (the usual case): counting sort.
  // Otherwise sort (tile key, primitive) pairs. Both give primitives in ascending order per tile.
  const bool dense = tl.total() <= (uint64_t(1) << 22);
  const uint64_t bytes = dense ? pairs * sizeof(uint32_t) + tl.total() * 2 * sizeof(uint64_t)
                               : pairs * (sizeof(uint64_t) + 2 * sizeof(uint32_t));
  if (bytes > budget)
    throw Error(StatusCode::kResourceExhausted,
                "memory_budget: binning " + std::to_string(pairs) + " primitive-tile pairs needs " +
                    std::to_string(bytes >> 20) + " MiB; raise the budget or use larger tiles");
  return dense ? dense_bins(g, tl, pairs) : sparse_bins(g, tl, pairs);
}

TileJob tile_job(const std::array<int32_t, 3>& coord, const Grid& grid, int tile_size) {
  TileJob job;
  job.coord = coord;
  for (size_t a = 0; a < 3; ++a) {
    job.origin[a] = int64_t(coord[a]) * tile_size;
    job.size[a] = int32_t(std::min<int64_t>(tile_size, grid.dims[a] - job.origin[a]));
  }
  return job;
}

TileJob TileBins::job(size_t t, const Grid& grid, int tile_size) const {
  TileJob job = tile_job(tiles[t], grid, tile_size);
  job.primitives =
      std::span<const uint32_t>(prims.data() + offsets[t], offsets[t + 1] - offsets[t]);
  return job;
}

}  // namespace topovox::detail
