// voxelize(): validation of options, engine choice, and the tile pipeline (parallel tiles,
// delivered to the sink in deterministic order with a bounded number of tiles in flight).
#include "topovox/voxelize.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <thread>

#include "engine_internal.h"

namespace topovox {

void CancelToken::check() const {
  if (cancelled_.load(std::memory_order_relaxed))
    throw Error(StatusCode::kCancelled, "the job was cancelled");
  if (deadline_ && std::chrono::steady_clock::now() > *deadline_)
    throw Error(StatusCode::kDeadlineExceeded, "the job's deadline passed");
}

bool CancelToken::stop_requested() const {
  return cancelled_.load(std::memory_order_relaxed) ||
         (deadline_ && std::chrono::steady_clock::now() > *deadline_);
}

const char* engine_name(EngineKind engine) {
  switch (engine) {
    case EngineKind::kAuto:
      return "auto";
    case EngineKind::kEmbree:
      return "embree";
    case EngineKind::kProjection:
      return "projection";
  }
  return "?";
}

std::optional<EngineKind> parse_engine(std::string_view name) {
  for (EngineKind e : {EngineKind::kAuto, EngineKind::kEmbree, EngineKind::kProjection})
    if (name == engine_name(e)) return e;
  return std::nullopt;
}

Status validate(const VoxelizeOptions& o) {
  if (o.threads < 0 || o.threads > 1024)
    return {StatusCode::kInvalidArgument,
            "options.threads = " + std::to_string(o.threads) + " is outside [0, 1024]"};
  if (o.tile_size < 8 || o.tile_size > 1024 || o.tile_size % 8 != 0)
    return {StatusCode::kInvalidArgument, "options.tile_size = " + std::to_string(o.tile_size) +
                                              " must be a multiple of 8 in [8, 1024]"};
  // The cover target has its own engine (exact box overlap, no rays): only kAuto selects it.
  if (o.target == Target::kCover && o.engine != EngineKind::kAuto)
    return {StatusCode::kInvalidArgument,
            std::string("options.engine = ") + engine_name(o.engine) +
                ": the cover target is decided by exact box overlap; use engine auto"};
  if (o.target == Target::kCover && o.rays == RayMode::kShort)
    return {StatusCode::kInvalidArgument,
            "options.rays: the cover target casts no rays; short rays do not apply"};
  if (o.target == Target::kCenter && o.engine != EngineKind::kAuto)
    return {StatusCode::kInvalidArgument,
            std::string("options.engine = ") + engine_name(o.engine) +
                ": the center target counts windings with its own engine; use engine auto"};
  if (o.target == Target::kCenter && o.rays == RayMode::kShort)
    return {StatusCode::kInvalidArgument,
            "options.rays: the center target casts no rays; short rays do not apply"};
  if (o.solid_vote && !o.fill && o.target != Target::kCenter)
    return {StatusCode::kInvalidArgument,
            "options.solid_vote: applies only to the center target or with options.fill"};
  if (o.engine == EngineKind::kProjection && o.target != Target::kCrosshair)
    return {StatusCode::kInvalidArgument,
            "options.engine: the projection engine implements only the crosshair target"};
  if (o.engine == EngineKind::kProjection && o.rays == RayMode::kShort)
    return {StatusCode::kInvalidArgument,
            "options.rays: short rays belong to the embree engine, not projection"};
  return Status::Ok();
}

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Whether tile `coord` (tile_size voxels per edge) meets the region.
bool tile_meets(const std::array<int32_t, 3>& coord, int tile_size, const VoxelRegion& region) {
  for (size_t a = 0; a < 3; ++a) {
    const int64_t lo = int64_t(coord[a]) * tile_size, hi = lo + tile_size;
    if (hi <= region.lo[a] || lo >= region.hi[a]) return false;
  }
  return true;
}

// Clips the tile's bricks to the region and drops the bricks left empty.
void clip_to(TileBricks& tile, const VoxelRegion& region) {
  size_t kept = 0;
  for (Brick& b : tile.bricks) {
    const int64_t base[3] = {int64_t(b.coord.x) * kBrickSize, int64_t(b.coord.y) * kBrickSize,
                             int64_t(b.coord.z) * kBrickSize};
    int lo[3], hi[3];
    bool whole = true, none = false;
    for (size_t a = 0; a < 3; ++a) {
      lo[a] = int(std::clamp<int64_t>(region.lo[a] - base[a], 0, kBrickSize));
      hi[a] = int(std::clamp<int64_t>(region.hi[a] - base[a], 0, kBrickSize));
      none = none || lo[a] >= hi[a];
      whole = whole && lo[a] == 0 && hi[a] == kBrickSize;
    }
    if (none) continue;
    if (!whole) {
      const uint64_t row = ((uint64_t{1} << (hi[0] - lo[0])) - 1) << lo[0];
      uint64_t plane = 0;
      for (int y = lo[1]; y < hi[1]; ++y) plane |= row << (8 * y);
      for (int z = 0; z < kBrickSize; ++z)
        b.mask[size_t(z)] = (z >= lo[2] && z < hi[2]) ? b.mask[size_t(z)] & plane : 0;
      if (b.empty()) continue;
    }
    tile.bricks[kept++] = b;
  }
  tile.bricks.resize(kept);
}

class CollectingSink final : public VoxelSink {
 public:
  explicit CollectingSink(VoxelSet& set) : set_(set) {}
  void consume(TileBricks&& tile) override { set_.append(std::move(tile)); }

 private:
  VoxelSet& set_;
};

}  // namespace

VoxelizeStats voxelize(const std::vector<Mesh>& meshes, const Grid& grid,
                       const VoxelizeOptions& options, VoxelSink& sink) {
  const auto t0 = std::chrono::steady_clock::now();
  throw_if_error(validate(options));
  throw_if_error(validate(grid));
  if (options.region) {
    for (size_t a = 0; a < 3; ++a) {
      const int64_t lo = options.region->lo[a], hi = options.region->hi[a];
      if (lo < 0 || hi > grid.dims[a] || lo >= hi)
        throw Error(StatusCode::kInvalidArgument,
                    std::string("options.region: ") + "xyz"[a] + " range [" + std::to_string(lo) +
                        ", " + std::to_string(hi) + ") must be non-empty and inside [0, " +
                        std::to_string(grid.dims[a]) + ")");
    }
  }
  bool has_quads = false;
  for (const Mesh& m : meshes) has_quads = has_quads || !m.quads.empty();
  EngineKind engine = options.engine;
  // Cover and center: engine stays kAuto (their engines are neither kEmbree nor kProjection).
  const bool cover = options.target == Target::kCover;
  const bool center = options.target == Target::kCenter;
  const bool solid = center || options.fill;  // a center pass, alone or added to a surface
  if (engine == EngineKind::kAuto && !cover && !center)
    engine = (options.target == Target::kCrosshair && options.rays == RayMode::kLong && !has_quads)
                 ? EngineKind::kProjection
                 : EngineKind::kEmbree;
  if (engine == EngineKind::kProjection && has_quads)
    throw Error(StatusCode::kInvalidArgument,
                "options.engine: the projection engine takes triangles only; the scene has quads");

  const int threads = options.threads > 0 ? options.threads
                                          : int(std::max(1u, std::thread::hardware_concurrency()));
  const int tile_size = options.tile_size;
  // Fixed costs first, so an impossible job is refused before anything large is allocated.
  uint64_t prims = 0, verts = 0;
  for (const Mesh& m : meshes) {
    prims += m.triangle_count() + m.quad_count();
    verts += m.vertex_count();
  }
  const uint64_t tile_bytes = uint64_t(tile_size) * tile_size * tile_size / 8;
  // The vote keeps three more tiles per thread (one per axis).
  const uint64_t fixed = verts * 12 + prims * 16 +
                         (engine == EngineKind::kEmbree ? prims * 128 : 0) +
                         uint64_t(2 * threads + 2) * tile_bytes +
                         (solid && options.solid_vote ? uint64_t(3 * threads) * tile_bytes : 0);
  if (fixed > options.memory_budget)
    throw Error(StatusCode::kResourceExhausted,
                "memory_budget: " + std::to_string(options.memory_budget >> 20) +
                    " MiB is less than the job's fixed cost of about " +
                    std::to_string(fixed >> 20) + " MiB");

  VoxelizeStats stats;
  stats.engine_used = engine;
  tbb::task_arena arena(threads);
  arena.execute([&] {
    const detail::LatticeGeometry lattice = detail::to_lattice(meshes, grid);
    // The center target alone needs no surface bins (its tiles come from its own columns).
    const detail::TileBins bins =
        center ? detail::TileBins{}
               : detail::bin_primitives(lattice, grid, tile_size, options.memory_budget - fixed);
    std::unique_ptr<detail::TileEngine> eng =
        center  ? nullptr
        : cover ? detail::make_cover_engine(lattice)
        : engine == EngineKind::kProjection
            ? detail::make_projection_engine(lattice)
            : detail::make_embree_engine(lattice, options.target, options.foam_seed, options.rays,
                                         options.memory_budget - fixed);
    std::optional<detail::SolidTiles> solid_tiles;
    std::unique_ptr<detail::TileEngine> center_eng;
    if (solid) {
      const uint64_t binned = bins.prims.size() * 4 + bins.tiles.size() * 20;
      const uint64_t left = options.memory_budget - fixed;
      solid_tiles.emplace(lattice, grid, tile_size, options.solid_vote,
                          left - std::min(left, binned));
      center_eng = detail::make_center_engine(lattice, *solid_tiles);
    }
    stats.setup_seconds = seconds_since(t0);

    // The tile stream in z-y-x order: the surface bins' tiles, merged with the solid pass's tiles
    // one layer at a time (never a dense list of the grid's tiles).
    struct TileRef {
      std::array<int32_t, 3> coord;
      int64_t bin;  // index into bins, or -1: no primitive meets the tile
    };
    std::vector<TileRef> layer;
    size_t layer_next = 0, bin_next = 0;
    int32_t next_layer = 0;
    auto fill_layer = [&](int32_t z, size_t& bin_cursor, std::vector<TileRef>& refs) {
      refs.clear();
      std::vector<std::array<int32_t, 3>> coords;
      solid_tiles->layer(z, coords);
      size_t c = 0;
      while (c < coords.size() || (bin_cursor < bins.size() && bins.tiles[bin_cursor][2] == z)) {
        const bool has_bin = bin_cursor < bins.size() && bins.tiles[bin_cursor][2] == z;
        const auto yx_less = [](const std::array<int32_t, 3>& x, const std::array<int32_t, 3>& y) {
          return x[1] != y[1] ? x[1] < y[1] : x[0] < y[0];
        };
        if (has_bin && (c == coords.size() || !yx_less(coords[c], bins.tiles[bin_cursor]))) {
          if (c < coords.size() && coords[c] == bins.tiles[bin_cursor]) ++c;
          refs.push_back({bins.tiles[bin_cursor], int64_t(bin_cursor)});
          ++bin_cursor;
        } else {
          refs.push_back({coords[c++], -1});
        }
      }
    };
    size_t total_tiles = bins.size();
    if (solid) {
      total_tiles = 0;
      size_t cursor = 0;
      std::vector<TileRef> refs;
      for (int32_t z = 0; z < solid_tiles->layers(); ++z) {
        fill_layer(z, cursor, refs);
        total_tiles += refs.size();
      }
    }
    stats.tiles = total_tiles;
    auto job_for = [&](const TileRef& ref) {
      if (ref.bin >= 0) return bins.job(size_t(ref.bin), grid, tile_size);
      detail::TileJob job;
      job.coord = ref.coord;
      for (size_t a = 0; a < 3; ++a) {
        job.origin[a] = int64_t(ref.coord[a]) * tile_size;
        job.size[a] = int32_t(std::min<int64_t>(tile_size, grid.dims[a] - job.origin[a]));
      }
      return job;
    };

    struct Result {
      TileBricks bricks;
      detail::TileCounters counters;
    };
    // The next tile of the stream that meets the region; tiles outside it count as delivered.
    std::atomic<size_t> skipped{0};
    auto next_tile = [&](TileRef& ref) {
      for (;;) {
        if (!solid) {
          if (bin_next >= bins.size()) return false;
          const size_t t = bin_next++;
          ref = {bins.tiles[t], int64_t(t)};
        } else {
          while (layer_next >= layer.size() && next_layer < solid_tiles->layers()) {
            fill_layer(next_layer++, bin_next, layer);
            layer_next = 0;
          }
          if (layer_next >= layer.size()) return false;
          ref = layer[layer_next++];
        }
        if (!options.region || tile_meets(ref.coord, tile_size, *options.region)) return true;
        skipped.fetch_add(1, std::memory_order_relaxed);
      }
    };
    tbb::enumerable_thread_specific<detail::TileGrid> grids;
    size_t delivered = 0;
    int last_percent = -1;
    const uint64_t output_budget = options.memory_budget - fixed;
    tbb::parallel_pipeline(
        size_t(2 * threads),
        tbb::make_filter<void, TileRef>(tbb::filter_mode::serial_in_order,
                                        [&](tbb::flow_control& fc) -> TileRef {
                                          if (options.cancel) options.cancel->check();
                                          TileRef ref;
                                          if (!next_tile(ref)) {
                                            fc.stop();
                                            return {};
                                          }
                                          return ref;
                                        }) &
            tbb::make_filter<TileRef, std::shared_ptr<Result>>(
                tbb::filter_mode::parallel,
                [&](const TileRef& ref) {
                  const detail::TileJob job = job_for(ref);
                  detail::TileGrid& tg = grids.local();
                  tg.reset(job);
                  auto r = std::make_shared<Result>();
                  if (eng && ref.bin >= 0) eng->process(job, tg, r->counters, options.cancel);
                  if (center_eng) center_eng->process(job, tg, r->counters, options.cancel);
                  r->bricks = tg.extract();
                  if (options.region) clip_to(r->bricks, *options.region);
                  return r;
                }) &
            tbb::make_filter<std::shared_ptr<Result>, void>(
                tbb::filter_mode::serial_in_order, [&](std::shared_ptr<Result> r) {
                  stats.rays += r->counters.rays;
                  stats.hits += r->counters.hits;
                  ++delivered;
                  if (!r->bricks.bricks.empty()) {
                    for (const Brick& b : r->bricks.bricks) stats.voxels += uint64_t(b.count());
                    stats.bricks += r->bricks.bricks.size();
                    if (stats.bricks > options.max_bricks)
                      throw Error(StatusCode::kResourceExhausted,
                                  "max_bricks: the result exceeds " +
                                      std::to_string(options.max_bricks) + " bricks");
                    if (sink.keeps_bricks() && stats.bricks * sizeof(Brick) > output_budget)
                      throw Error(StatusCode::kResourceExhausted,
                                  "memory_budget: the result exceeds the memory budget after " +
                                      std::to_string(stats.bricks) + " bricks");
                    sink.consume(std::move(r->bricks));
                  }
                  if (options.progress) {
                    const size_t total = std::max<size_t>(1, total_tiles);
                    const size_t done =
                        std::min(total, delivered + skipped.load(std::memory_order_relaxed));
                    const int percent = int(100 * done / total);
                    if (percent != last_percent) {
                      last_percent = percent;
                      options.progress(double(done) / double(total));
                    }
                  }
                }));
    stats.tiles -= skipped.load();
  });
  stats.seconds = seconds_since(t0);
  return stats;
}

VoxelSet voxelize(const std::vector<Mesh>& meshes, const Grid& grid, const VoxelizeOptions& options,
                  VoxelizeStats* stats) {
  VoxelSet set(grid);
  CollectingSink sink(set);
  const VoxelizeStats s = voxelize(meshes, grid, options, sink);
  if (stats) *stats = s;
  return set;
}

}  // namespace topovox
