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

#include "engines/engine.h"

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
  if (is_curve_target(o.target) && (o.engine != EngineKind::kAuto || o.rays != RayMode::kLong))
    return {StatusCode::kInvalidArgument,
            std::string("options.engine/rays: the ") + std::string(target_info(o.target).name) +
                " target solves curves against the lattice planes with its own engine; use "
                "engine auto and long rays"};
  if (is_curve_target(o.target) && o.fill)
    return {StatusCode::kInvalidArgument, "options.fill: curves bound no solid"};
  if (o.target == Target::kCenter && o.rays == RayMode::kShort)
    return {StatusCode::kInvalidArgument,
            "options.rays: the center target casts no rays; short rays do not apply"};
  if (o.solid_vote && !o.fill && o.target != Target::kCenter)
    return {StatusCode::kInvalidArgument,
            "options.solid_vote: applies only to the center target or with options.fill"};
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

namespace {

VoxelizeStats run(const std::vector<detail::MeshPlacement>& meshes,
                  const std::vector<const Primitive*>& shapes, const std::vector<Curves>& curves,
                  const std::vector<SubdivisionMesh>& subdivision, const Grid& grid,
                  const VoxelizeOptions& options, VoxelSink& sink) {
  const auto t0 = std::chrono::steady_clock::now();
  throw_if_error(validate(options));
  throw_if_error(validate(grid));
  const bool curve_target = is_curve_target(options.target);
  if (curve_target && (!shapes.empty() || !subdivision.empty()))
    throw Error(StatusCode::kInvalidArgument,
                std::string("options.target = ") + std::string(target_info(options.target).name) +
                    ": the 1D targets take curves and effectively 1D meshes (thin strips and "
                    "tubes); the scene also has analytic, user or subdivision primitives");
  // Subdivision surfaces and curve tubes exist only as Embree geometry.
  const bool embree_only = !subdivision.empty() || (!curve_target && !curves.empty());
  if (embree_only &&
      (options.target == Target::kCover || options.target == Target::kCenter || options.fill))
    throw Error(StatusCode::kInvalidArgument,
                std::string("options.target = ") + std::string(target_info(options.target).name) +
                    (options.fill ? " with fill" : "") +
                    ": subdivision surfaces and curve tubes take the segment targets and foam "
                    "(Embree engine)");
  if (embree_only && options.engine == EngineKind::kProjection)
    throw Error(StatusCode::kInvalidArgument,
                "options.engine = projection: subdivision surfaces and curve tubes are "
                "intersected by Embree; use engine auto or embree");
  if (!shapes.empty() && options.target == Target::kCover)
    throw Error(StatusCode::kInvalidArgument,
                "options.target = cover: exact box overlap is defined for meshes only; the scene "
                "has analytic or user primitives");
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
  for (const detail::MeshPlacement& m : meshes) has_quads = has_quads || !m.mesh->quads.empty();
  EngineKind engine = options.engine;
  // Cover and center: engine stays kAuto (their engines are neither kEmbree nor kProjection).
  const bool cover = options.target == Target::kCover;
  const bool center = options.target == Target::kCenter;
  const bool solid = center || options.fill;  // a center pass, alone or added to a surface
  // Auto: projection for every segment target and foam (no ray tracing), unless the caller
  // asks for the paper's literal short rays, which only the Embree engine casts.
  if (engine == EngineKind::kAuto && !cover && !center && !curve_target)
    engine = options.rays == RayMode::kLong && !embree_only ? EngineKind::kProjection
                                                            : EngineKind::kEmbree;

  const int threads = options.threads > 0 ? options.threads
                                          : int(std::max(1u, std::thread::hardware_concurrency()));
  const int tile_size = options.tile_size;
  // Fixed costs first, so an impossible job is refused before anything large is allocated.
  uint64_t prims = 0, verts = 0;
  for (const detail::MeshPlacement& m : meshes) {
    prims += m.mesh->triangle_count() + m.mesh->quad_count();
    verts += m.mesh->vertex_count();
  }
  prims += shapes.size();
  for (const Curves& c : curves) prims += c.segments.size();
  prims += subdivision.size();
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
    const std::vector<Curves> none;
    const detail::LatticeGeometry lattice =
        detail::to_lattice(meshes, shapes, curve_target ? curves : none,
                           curve_target ? none : curves, subdivision, grid);
    // The center target alone needs no surface bins (its tiles come from its own columns).
    const detail::TileBins bins =
        center ? detail::TileBins{}
               : detail::bin_primitives(lattice, grid, tile_size, options.memory_budget - fixed);
    std::unique_ptr<detail::TileEngine> eng =
        center         ? nullptr
        : cover        ? detail::make_cover_engine(lattice)
        : curve_target ? detail::make_sheet_engine(lattice, options.target)
        : engine == EngineKind::kProjection
            ? (options.target == Target::kCrosshair && !has_quads && shapes.empty()
                   ? detail::make_crosshair_projection_engine(lattice)
                   : detail::make_family_projection_engine(lattice, options.target,
                                                           options.foam_seed))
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

}  // namespace

VoxelizeStats voxelize(const std::vector<Mesh>& meshes, const Grid& grid,
                       const VoxelizeOptions& options, VoxelSink& sink) {
  std::vector<detail::MeshPlacement> placed;
  for (const Mesh& m : meshes) placed.push_back({&m, nullptr});
  return run(placed, {}, {}, {}, grid, options, sink);
}

namespace {

// Merges two results tile by tile (both in z-y-x tile order, bricks sorted) into the sink.
void merge_into(const VoxelSet& a, const VoxelSet& b, VoxelSink& sink, VoxelizeStats& stats) {
  auto key = [](const TileBricks& t) {
    return std::array<int32_t, 3>{t.tile[2], t.tile[1], t.tile[0]};
  };
  size_t i = 0, j = 0;
  stats.voxels = stats.bricks = 0;
  while (i < a.tiles().size() || j < b.tiles().size()) {
    TileBricks out;
    const bool take_a =
        j >= b.tiles().size() || (i < a.tiles().size() && key(a.tiles()[i]) <= key(b.tiles()[j]));
    const bool take_b =
        i >= a.tiles().size() || (j < b.tiles().size() && key(b.tiles()[j]) <= key(a.tiles()[i]));
    const std::vector<Brick> none;
    const std::vector<Brick>& x = take_a ? a.tiles()[i].bricks : none;
    const std::vector<Brick>& y = take_b ? b.tiles()[j].bricks : none;
    out.tile = take_a ? a.tiles()[i].tile : b.tiles()[j].tile;
    size_t p = 0, q = 0;
    while (p < x.size() || q < y.size()) {
      if (q >= y.size() || (p < x.size() && x[p].coord < y[q].coord)) {
        out.bricks.push_back(x[p++]);
      } else if (p >= x.size() || y[q].coord < x[p].coord) {
        out.bricks.push_back(y[q++]);
      } else {
        Brick m = x[p++];
        for (int w = 0; w < 8; ++w) m.mask[size_t(w)] |= y[q].mask[size_t(w)];
        ++q;
        out.bricks.push_back(m);
      }
    }
    i += take_a, j += take_b;
    for (const Brick& br : out.bricks) stats.voxels += uint64_t(br.count());
    stats.bricks += out.bricks.size();
    if (!out.bricks.empty()) sink.consume(std::move(out));
  }
}

}  // namespace

VoxelizeStats voxelize(const Scene& scene, const Grid& grid, const VoxelizeOptions& options,
                       VoxelSink& sink) {
  std::vector<std::shared_ptr<const Primitive>> owned;
  for (const Analytic& a : scene.analytic) owned.push_back(make_primitive(a));
  std::vector<const Primitive*> shapes;
  for (const auto& p : owned) shapes.push_back(p.get());
  for (const auto& p : scene.primitives) shapes.push_back(p.get());
  const bool line_target = is_curve_target(options.target);
  // Effective dimensions: split the curves and meshes into 1D and surface parts.
  std::vector<Curves> lines, tubes;
  std::vector<detail::MeshPlacement> line_meshes, surface_meshes;
  for (const Curves& c : scene.curves) {
    double r = 0;
    for (size_t i = 3; i < c.points.size(); i += 4) r = std::max(r, double(c.points[i]));
    const bool one_d = line_target || c.dimension == Dimension::kCurve ||
                       (c.dimension == Dimension::kAuto && r < 0.5 * grid.voxel_size);
    (one_d ? lines : tubes).push_back(c);
  }
  auto place = [&](const Mesh& m, const Affine* t) {
    (line_target || m.dimension == Dimension::kCurve ? line_meshes : surface_meshes)
        .push_back({&m, t});
  };
  for (const Mesh& m : scene.meshes) place(m, nullptr);
  for (const Instance& inst : scene.instances)
    place(scene.prototypes[inst.prototype], &inst.transform);
  std::string note;
  if (!scene.curves.empty() || !line_meshes.empty()) {
    const Target lt = line_target                                    ? options.target
                      : target_info(options.target).separation == 26 ? Target::kFaces
                                                                     : Target::kSheets;
    auto count = [](size_t n, const std::string& what) {
      return std::to_string(n) + " " + what + (n == 1 ? "" : what.back() == 'h' ? "es" : "s");
    };
    if (!lines.empty() || !line_meshes.empty())
      note = count(lines.size(), "curve") + " and " + count(line_meshes.size(), "mesh") +
             " as 1D (" + std::string(target_info(lt).name) + ")";
    if (!tubes.empty())
      note += std::string(note.empty() ? "" : ", ") + count(tubes.size(), "curve") + " as tubes";
  }
  const bool has_surface =
      !surface_meshes.empty() || !shapes.empty() || !tubes.empty() || !scene.subdivision.empty();
  const bool has_lines = !lines.empty() || !line_meshes.empty();
  VoxelizeStats stats;
  if (!has_lines || line_target) {
    // With a 1D target everything is 1D (run() refuses the rest with a message).
    stats = line_target
                ? run(line_meshes, shapes, lines, scene.subdivision, grid, options, sink)
                : run(surface_meshes, shapes, tubes, scene.subdivision, grid, options, sink);
  } else {
    VoxelizeOptions lo = options;
    lo.target = target_info(options.target).separation == 26 ? Target::kFaces : Target::kSheets;
    lo.engine = EngineKind::kAuto;
    lo.rays = RayMode::kLong;
    lo.fill = false;
    lo.solid_vote = false;
    if (!has_surface) {
      stats = run(line_meshes, {}, lines, {}, grid, lo, sink);
    } else {
      VoxelSet a(grid), b(grid);
      CollectingSink sa(a), sb(b);
      VoxelizeOptions so = options;
      so.progress = nullptr;
      lo.progress = nullptr;
      stats = run(surface_meshes, shapes, tubes, scene.subdivision, grid, so, sa);
      const VoxelizeStats ls = run(line_meshes, {}, lines, {}, grid, lo, sb);
      stats.setup_seconds += ls.setup_seconds;
      stats.tiles += ls.tiles;
      stats.hits += ls.hits;
      merge_into(a, b, sink, stats);
      stats.seconds += ls.seconds;
      if (options.progress) options.progress(1.0);
    }
  }
  stats.dimensions = note;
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

VoxelSet voxelize(const Scene& scene, const Grid& grid, const VoxelizeOptions& options,
                  VoxelizeStats* stats) {
  VoxelSet set(grid);
  CollectingSink sink(set);
  const VoxelizeStats s = voxelize(scene, grid, options, sink);
  if (stats) *stats = s;
  return set;
}

}  // namespace topovox
