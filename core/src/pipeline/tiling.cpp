// Binning of primitives into the tiles they meet, and the job of one tile. The pairs are counted
// before anything is allocated for them, so a job whose binning cannot fit is refused first.
#include "pipeline/tiling.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <atomic>
#include <string>

#include "pipeline/saturating.h"

namespace topovox::detail {

namespace {

constexpr size_t kGrain = 1024;  // primitives per parallel chunk (and per cancellation check)

// Calls visit for every tile of primitive p, checking `cancel` every 2^16 tiles (a primitive
// across a huge grid meets millions).
template <typename F>
void primitive_tiles(const LatticeGeometry& g, uint32_t p, const TileLattice& tl,
                     const CancelToken* cancel, F&& visit) {
  uint64_t n = 0;
  for_each_primitive_tile(g, p, tl, [&](int32_t x, int32_t y, int32_t z) {
    if (cancel && (++n & 0xFFFF) == 0) cancel->check();
    visit(x, y, z);
  });
}

uint64_t tile_key(int32_t x, int32_t y, int32_t z) {
  return uint64_t(z) << 42 | uint64_t(y) << 21 | uint64_t(x);
}

// Thrown by the counting to stop as soon as the count passes its cap.
struct OverCap {};

// How many (tile, primitive) pairs the binning holds, counted without allocating; the count
// stops early (returning more than `cap`) once it passes `cap`, even inside one primitive.
uint64_t count_pairs(const LatticeGeometry& g, const TileLattice& tl, uint64_t cap,
                     const CancelToken* cancel) {
  const size_t n = g.primitive_count();
  // A lower bound first, in constant time per primitive: a surely impossible job is refused
  // without walking its tiles.
  const uint64_t lower = tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, n, kGrain), uint64_t{0},
      [&](const auto& r, uint64_t sum) {
        if (cancel) cancel->check();
        for (size_t p = r.begin(); p < r.end(); ++p)
          sum = sat_add(sum, primitive_tile_lower_bound(g, uint32_t(p), tl));
        return sum;
      },
      sat_add);
  if (lower > cap) return lower;
  std::atomic<uint64_t> total{0};
  try {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, kGrain), [&](const auto& r) {
      if (cancel) cancel->check();
      uint64_t pairs = 0;
      for (size_t p = r.begin(); p < r.end(); ++p)
        primitive_tiles(g, uint32_t(p), tl, cancel, [&](int32_t, int32_t, int32_t) {
          // Checked every 2^16 pairs against what the other chunks have counted so far.
          if ((++pairs & 0xFFFF) == 0 && total.load(std::memory_order_relaxed) + pairs > cap)
            throw OverCap{};
        });
      if (total.fetch_add(pairs, std::memory_order_relaxed) + pairs > cap) throw OverCap{};
    });
  } catch (const OverCap&) {
    return sat_add(cap, 1);
  }
  return total.load();
}

// A dense per-tile table (a counting sort), for grids with few enough tiles.
uint64_t dense_bytes(const TileLattice& tl, uint64_t pairs) {
  const uint64_t tiles = tl.total();
  return sat_add(sat_add(sat_mul(tiles, 12), sat_mul(std::min(tiles, pairs), 20)),
                 sat_mul(pairs, 4));
}

TileBins dense_bins(const LatticeGeometry& g, const TileLattice& tl, uint64_t pairs,
                    const CancelToken* cancel) {
  const size_t n = g.primitive_count();
  TileBins bins;
  std::vector<std::atomic<uint32_t>> per_tile(tl.total());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, kGrain), [&](const auto& r) {
    if (cancel) cancel->check();
    for (size_t p = r.begin(); p < r.end(); ++p)
      primitive_tiles(g, uint32_t(p), tl, cancel, [&](int32_t x, int32_t y, int32_t z) {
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
  for (size_t p = 0; p < n; ++p) {
    if (cancel && (p & (kGrain - 1)) == 0) cancel->check();
    primitive_tiles(g, uint32_t(p), tl, cancel, [&](int32_t x, int32_t y, int32_t z) {
      bins.prims[cursor[tl.index(x, y, z)]++] = uint32_t(p);
    });
  }
  return bins;
}

// Sorted (tile key, primitive) pairs, for grids with too many tiles for a dense table. Peak: the
// per-primitive offsets and the pairs, then the pairs with the bins made from them.
struct Pair {
  uint64_t key;
  uint32_t prim;
};

uint64_t sparse_bytes(size_t primitives, uint64_t pairs) {
  const uint64_t counting = sat_add(sat_mul(primitives + 1, 8), sat_mul(pairs, sizeof(Pair)));
  const uint64_t sorted = sat_mul(pairs, sizeof(Pair) + sizeof(uint32_t) + 20);
  return std::max(counting, sorted);
}

TileBins sparse_bins(const LatticeGeometry& g, const TileLattice& tl, uint64_t pairs,
                     const CancelToken* cancel) {
  const size_t n = g.primitive_count();
  TileBins bins;
  std::vector<uint64_t> start(n + 1, 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, kGrain), [&](const auto& r) {
    if (cancel) cancel->check();
    for (size_t p = r.begin(); p < r.end(); ++p)
      primitive_tiles(g, uint32_t(p), tl, cancel,
                      [&](int32_t, int32_t, int32_t) { ++start[p + 1]; });
  });
  for (size_t p = 0; p < n; ++p) start[p + 1] += start[p];
  std::vector<Pair> all(pairs);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, kGrain), [&](const auto& r) {
    if (cancel) cancel->check();
    for (size_t p = r.begin(); p < r.end(); ++p) {
      uint64_t o = start[p];
      primitive_tiles(g, uint32_t(p), tl, cancel, [&](int32_t x, int32_t y, int32_t z) {
        all[o++] = {tile_key(x, y, z), uint32_t(p)};
      });
    }
  });
  start = {};
  if (cancel) cancel->check();
  tbb::parallel_sort(all.begin(), all.end(), [](const Pair& a, const Pair& b) {
    return a.key != b.key ? a.key < b.key : a.prim < b.prim;
  });
  if (cancel) cancel->check();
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

TileBins bin_primitives(const LatticeGeometry& g, const Grid& grid, int tile_size, uint64_t budget,
                        const CancelToken* cancel) {
  const TileLattice tl = TileLattice::of(grid, tile_size);
  // Every pair costs at least 4 bytes: counting stops once that is over the budget.
  const uint64_t pairs = count_pairs(g, tl, budget / 4, cancel);
  // A dense per-tile table when the grid has few enough tiles (the usual case): counting sort.
  // Otherwise sort (tile key, primitive) pairs. Both give primitives in ascending order per tile.
  const bool dense = tl.total() <= (uint64_t(1) << 22);
  const uint64_t bytes = dense ? dense_bytes(tl, pairs) : sparse_bytes(g.primitive_count(), pairs);
  if (pairs > budget / 4 || bytes > budget) {
    const std::string at_least = pairs > budget / 4 ? "at least " : "";
    throw Error(StatusCode::kResourceExhausted,
                "memory_budget: binning " + at_least + std::to_string(pairs) +
                    " primitive-tile pairs needs " + at_least + std::to_string(bytes >> 20) +
                    " MiB, more than the " + std::to_string(budget >> 20) +
                    " MiB left of the budget; raise the budget or use larger tiles");
  }
  return dense ? dense_bins(g, tl, pairs, cancel) : sparse_bins(g, tl, pairs, cancel);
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

uint64_t TileBins::bytes() const {
  return prims.size() * sizeof(uint32_t) + tiles.size() * (sizeof(tiles[0]) + sizeof(offsets[0])) +
         sizeof(offsets[0]);
}

}  // namespace topovox::detail
