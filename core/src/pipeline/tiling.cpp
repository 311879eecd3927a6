// Lattice transform, binning of primitives into tiles, and the dense per-tile bitmask.
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cstring>

#include "engine_internal.h"
#include "geometry/curve_cubics.h"

namespace topovox::detail {

LatticeGeometry to_lattice(const std::vector<MeshPlacement>& meshes,
                           const std::vector<const Primitive*>& shapes,
                           const std::vector<Curves>& curves, const std::vector<Curves>& tubes,
                           const std::vector<SubdivisionMesh>& subdivision, const Grid& grid) {
  LatticeGeometry g;
  g.origin = grid.origin;
  g.voxel_size = grid.voxel_size;
  size_t verts = 0, tris = 0, quads = 0;
  for (const MeshPlacement& mp : meshes) {
    verts += mp.mesh->positions.size();
    tris += mp.mesh->triangles.size();
    quads += mp.mesh->quads.size();
  }
  g.positions.resize(verts);
  g.exact.resize(verts);
  g.triangles.reserve(tris);
  g.quads.reserve(quads);
  size_t base = 0;
  double max_coordinate = 0;
  for (const MeshPlacement& mp : meshes) {
    const Mesh& m = *mp.mesh;
    const Affine* T = mp.transform;
    const size_t n = m.positions.size();
    float* dst = g.positions.data() + base;
    double* exact = g.exact.data() + base;
    max_coordinate = std::max(max_coordinate,
                              tbb::parallel_reduce(
                                  tbb::blocked_range<size_t>(0, n / 3, 1 << 14), 0.0,
                                  [&](const auto& r, double mx) {
                                    for (size_t v = r.begin(); v < r.end(); ++v) {
                                      // Instances: the transform in double, then as
                                      // Grid::lattice_from_world, bit for bit.
                                      const Vec3d w = T ? T->apply(m.vertex(v)) : m.vertex(v);
                                      for (int a = 0; a < 3; ++a) {
                                        const double l = (w[a] - grid.origin[a]) / grid.voxel_size;
                                        exact[3 * v + a] = l;
                                        dst[3 * v + a] = float(l);
                                        mx = std::max(mx, std::fabs(l));
                                      }
                                    }
                                    return mx;
                                  },
                                  [](double x, double y) { return std::max(x, y); }));
    const uint32_t offset = uint32_t(base / 3);
    for (uint32_t i : m.triangles) g.triangles.push_back(i + offset);
    for (uint32_t i : m.quads) g.quads.push_back(i + offset);
    base += n;
  }
  for (const Primitive* p : shapes) {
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
  }
  for (const Curves& c : curves)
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
  // Subdivision surfaces and tubes: float lattice copies for Embree, bounds from the control
  // points (the limit surface lies in the control mesh's hull; a tube within its radius of the
  // centre line's bounds).
  auto to_float = [&](double v, int a) { return float((v - grid.origin[a]) / grid.voxel_size); };
  for (const SubdivisionMesh& m : subdivision) {
    LatticeEmbreeOnly e;
    e.subdivision = &m;
    e.points.resize(m.positions.size());
    for (int a = 0; a < 3; ++a) e.lo[a] = 1e300, e.hi[a] = -1e300;
    for (size_t i = 0; i < m.positions.size(); ++i) {
      const int a = int(i % 3);
      e.points[i] = to_float(m.positions[i], a);
      e.lo[a] = std::min(e.lo[a], double(e.points[i]) - 1e-3);
      e.hi[a] = std::max(e.hi[a], double(e.points[i]) + 1e-3);
    }
    g.embree_only.push_back(std::move(e));
  }
  for (const Curves& c : tubes) {
    LatticeEmbreeOnly e;
    e.curves = &c;
    e.points.resize(c.points.size());
    e.tangents.resize(c.tangents.size());
    const Box3d b = curve_bounds(c);
    double rmax = 0;
    for (size_t i = 0; i < c.points.size(); ++i) {
      const int a = int(i % 4);
      e.points[i] = a < 3 ? to_float(c.points[i], a) : float(c.points[i] / grid.voxel_size);
      if (a == 3) rmax = std::max(rmax, double(e.points[i]));
    }
    for (size_t i = 0; i < c.tangents.size(); ++i)
      e.tangents[i] = float(c.tangents[i] / grid.voxel_size);
    for (int a = 0; a < 3; ++a) {
      e.lo[a] = (b.lo[a] - grid.origin[a]) / grid.voxel_size - rmax - 1e-3;
      e.hi[a] = (b.hi[a] - grid.origin[a]) / grid.voxel_size + rmax + 1e-3;
    }
    g.embree_only.push_back(std::move(e));
  }
  for (const LatticeEmbreeOnly& e : g.embree_only)
    for (int a = 0; a < 3; ++a)
      max_coordinate = std::max({max_coordinate, std::fabs(e.lo[a]), std::fabs(e.hi[a])});
  g.max_coordinate = max_coordinate;
  return g;
}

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

}  // namespace

TileBins bin_primitives(const LatticeGeometry& g, const Grid& grid, int tile_size,
                        uint64_t budget) {
  const int64_t tiles[3] = {(grid.dims[0] + tile_size - 1) / tile_size,
                            (grid.dims[1] + tile_size - 1) / tile_size,
                            (grid.dims[2] + tile_size - 1) / tile_size};
  const size_t n = g.primitive_count();
  // Pass 1: how many (tile, primitive) pairs, so the memory is checked before it is taken.
  std::vector<uint32_t> counts(n);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const auto& r) {
    for (size_t p = r.begin(); p < r.end(); ++p) {
      const TileRange t = tile_range(g, uint32_t(p), tiles, tile_size);
      counts[p] = t.empty ? 0
                          : uint32_t(t.hi[0] - t.lo[0] + 1) * uint32_t(t.hi[1] - t.lo[1] + 1) *
                                uint32_t(t.hi[2] - t.lo[2] + 1);
    }
  });
  uint64_t pairs = 0;
  for (uint32_t c : counts) pairs += c;
  const uint64_t tile_total = uint64_t(tiles[0]) * uint64_t(tiles[1]) * uint64_t(tiles[2]);
  // A dense per-tile table when the grid has few enough tiles (the usual case): counting sort.
  // Otherwise sort (tile key, primitive) pairs. Both give primitives in ascending order per tile.
  const bool dense = tile_total <= (uint64_t(1) << 22);
  const uint64_t bytes = dense ? pairs * sizeof(uint32_t) + tile_total * 2 * sizeof(uint64_t)
                               : pairs * (sizeof(uint64_t) + 2 * sizeof(uint32_t));
  if (bytes > budget)
    throw Error(StatusCode::kResourceExhausted,
                "memory_budget: binning " + std::to_string(pairs) + " primitive-tile pairs needs " +
                    std::to_string(bytes >> 20) + " MiB; raise the budget or use larger tiles");
  counts = {};
  TileBins bins;
  if (dense) {
    auto index = [&](int32_t x, int32_t y, int32_t z) {
      return (uint64_t(z) * uint64_t(tiles[1]) + uint64_t(y)) * uint64_t(tiles[0]) + uint64_t(x);
    };
    std::vector<std::atomic<uint32_t>> per_tile(tile_total);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const auto& r) {
      for (size_t p = r.begin(); p < r.end(); ++p) {
        const TileRange t = tile_range(g, uint32_t(p), tiles, tile_size);
        if (t.empty) continue;
        for (int32_t z = t.lo[2]; z <= t.hi[2]; ++z)
          for (int32_t y = t.lo[1]; y <= t.hi[1]; ++y)
            for (int32_t x = t.lo[0]; x <= t.hi[0]; ++x)
              per_tile[index(x, y, z)].fetch_add(1, std::memory_order_relaxed);
      }
    });
    std::vector<uint64_t> cursor(tile_total);
    uint64_t at = 0;
    for (int32_t z = 0; z < tiles[2]; ++z)
      for (int32_t y = 0; y < tiles[1]; ++y)
        for (int32_t x = 0; x < tiles[0]; ++x) {
          const uint64_t i = index(x, y, z);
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
      const TileRange t = tile_range(g, uint32_t(p), tiles, tile_size);
      if (t.empty) continue;
      for (int32_t z = t.lo[2]; z <= t.hi[2]; ++z)
        for (int32_t y = t.lo[1]; y <= t.hi[1]; ++y)
          for (int32_t x = t.lo[0]; x <= t.hi[0]; ++x)
            bins.prims[cursor[index(x, y, z)]++] = uint32_t(p);
    }
    return bins;
  }
  std::vector<uint64_t> start(n + 1, 0);
  for (size_t p = 0; p < n; ++p) {
    const TileRange t = tile_range(g, uint32_t(p), tiles, tile_size);
    start[p + 1] =
        start[p] + (t.empty ? 0
                            : uint64_t(t.hi[0] - t.lo[0] + 1) * uint64_t(t.hi[1] - t.lo[1] + 1) *
                                  uint64_t(t.hi[2] - t.lo[2] + 1));
  }
  struct Pair {
    uint64_t key;
    uint32_t prim;
  };
  std::vector<Pair> all(pairs);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const auto& r) {
    for (size_t p = r.begin(); p < r.end(); ++p) {
      const TileRange t = tile_range(g, uint32_t(p), tiles, tile_size);
      if (t.empty) continue;
      uint64_t o = start[p];
      for (int32_t z = t.lo[2]; z <= t.hi[2]; ++z)
        for (int32_t y = t.lo[1]; y <= t.hi[1]; ++y)
          for (int32_t x = t.lo[0]; x <= t.hi[0]; ++x) all[o++] = {tile_key(x, y, z), uint32_t(p)};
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

TileJob TileBins::job(size_t t, const Grid& grid, int tile_size) const {
  TileJob job;
  job.coord = tiles[t];
  for (int a = 0; a < 3; ++a) {
    job.origin[a] = int64_t(tiles[t][a]) * tile_size;
    job.size[a] = int32_t(std::min<int64_t>(tile_size, grid.dims[a] - job.origin[a]));
  }
  job.primitives =
      std::span<const uint32_t>(prims.data() + offsets[t], offsets[t + 1] - offsets[t]);
  return job;
}

void TileGrid::reset(const TileJob& job) {
  coord_ = job.coord;
  origin_ = job.origin;
  size_ = job.size;
  for (int a = 0; a < 3; ++a) nb_[a] = size_t((size_[a] + 7) / 8);
  const size_t words = nb_[0] * nb_[1] * nb_[2] * 8;
  if (masks_.size() < words) masks_.resize(words, 0);  // extract() leaves it zeroed
}

TileBricks TileGrid::extract() {
  TileBricks out;
  out.tile = coord_;
  const int32_t bx0 = int32_t(origin_[0] / 8), by0 = int32_t(origin_[1] / 8),
                bz0 = int32_t(origin_[2] / 8);
  size_t brick = 0;
  for (size_t z = 0; z < nb_[2]; ++z)
    for (size_t y = 0; y < nb_[1]; ++y)
      for (size_t x = 0; x < nb_[0]; ++x, ++brick) {
        uint64_t* m = &masks_[brick * 8];
        if ((m[0] | m[1] | m[2] | m[3] | m[4] | m[5] | m[6] | m[7]) == 0) continue;
        Brick b;
        b.coord = {bx0 + int32_t(x), by0 + int32_t(y), bz0 + int32_t(z)};
        std::memcpy(b.mask.data(), m, 64);
        std::memset(m, 0, 64);
        out.bricks.push_back(b);
      }
  return out;
}

}  // namespace topovox::detail
