// The voxelize job: checking each pass's scene part against its target, the fixed cost and memory
// estimate, setting up each pass (lattice geometry, bins, engine, solid pass), and the tile
// pipeline: tiles of the job's one stream computed in parallel and delivered to the sink in
// z-y-x order with a bounded number of tiles in flight (backpressure from a blocking sink).
#include "pipeline/job.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "attributes/tile_attributes.h"
#include "engines/engine.h"
#include "engines/generalized_solid.h"
#include "pipeline/engine_choice.h"
#include "pipeline/saturating.h"
#include "pipeline/solid_columns.h"
#include "pipeline/tile_grid.h"
#include "pipeline/tile_stream.h"
#include "pipeline/tiling.h"

namespace topovox::detail {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

bool solid_pass(const VoxelizeOptions& o) {
  return o.target == Target::kCenter || o.fill;  // a center pass, alone or added to a surface
}

// --- Checking a pass against its target ----------------------------------------------------------

// Refuses geometry the pass's target cannot take (kInvalidArgument, naming the option).
void check_geometry(const ScenePart& part, const VoxelizeOptions& options) {
  const std::string target(target_info(options.target).name);
  if (is_curve_target(options.target) && (!part.shapes.empty() || !part.subdivision.empty()))
    throw Error(StatusCode::kInvalidArgument,
                "options.target = " + target +
                    ": the 1D targets take curves and effectively 1D meshes (thin strips and "
                    "tubes); the scene also has analytic, user or subdivision primitives");
  // Subdivision surfaces and curve tubes exist only as Embree geometry.
  const bool embree_only = part.has_embree_only();
  if (embree_only &&
      (options.target == Target::kCover || options.target == Target::kCenter || options.fill))
    throw Error(StatusCode::kInvalidArgument,
                "options.target = " + target + (options.fill ? " with fill" : "") +
                    ": subdivision surfaces and curve tubes take the segment targets and foam "
                    "(Embree engine)");
  if (embree_only && options.engine == EngineKind::kProjection)
    throw Error(StatusCode::kInvalidArgument,
                "options.engine = projection: subdivision surfaces and curve tubes are "
                "intersected by Embree; use engine auto or embree");
  if (!part.shapes.empty() && options.target == Target::kCover)
    throw Error(StatusCode::kInvalidArgument,
                "options.target = cover: exact box overlap is defined for meshes only; the scene "
                "has analytic or user primitives");
}

void check_region(const VoxelRegion& region, const Grid& grid) {
  for (size_t a = 0; a < 3; ++a) {
    const int64_t lo = region.lo[a], hi = region.hi[a];
    if (lo < 0 || hi > grid.dims[a] || lo >= hi)
      throw Error(StatusCode::kInvalidArgument,
                  std::string("options.region: ") + "xyz"[a] + " range [" + std::to_string(lo) +
                      ", " + std::to_string(hi) + ") must be non-empty and inside [0, " +
                      std::to_string(grid.dims[a]) + ")");
  }
}

void check_pass(const Pass& pass, const Grid& grid) {
  throw_if_error(validate(pass.options));
  throw_if_error(validate(grid));
  check_geometry(pass.part, pass.options);
  if (pass.options.region) check_region(*pass.options.region, grid);
}

// --- The fixed cost --------------------------------------------------------------------------

uint64_t part_primitives(const ScenePart& part) {
  uint64_t prims = part.shapes.size() + part.subdivision.size() + part.tubes.size();
  for (const MeshPlacement& m : part.meshes)
    prims = sat_add(prims, m.mesh->triangle_count() + m.mesh->quad_count());
  for (const Curves* c : part.centre_lines) prims = sat_add(prims, c->segments.size());
  return prims;
}

uint64_t part_vertices(const ScenePart& part) {
  uint64_t verts = 0;
  for (const MeshPlacement& m : part.meshes) verts = sat_add(verts, m.mesh->vertex_count());
  return verts;
}

// Primitives and vertices are named by 32-bit indices: a pass (instanced copies included) must
// have fewer of each than 2^32.
void check_index_limits(const ScenePart& part) {
  constexpr uint64_t kLimit = UINT32_MAX;
  const uint64_t prims = part_primitives(part), verts = part_vertices(part);
  if (prims >= kLimit || verts >= kLimit)
    throw Error(StatusCode::kResourceExhausted,
                "geometry: " + std::to_string(prims) + " primitives and " + std::to_string(verts) +
                    " vertices (instanced copies included); a job takes fewer than " +
                    std::to_string(kLimit) + " of each");
}

// What the job holds whatever its tiles: every pass's lattice geometry (instances counted once
// per placement), and the tile grids in flight (the vote keeps three more tiles per thread, one
// per axis). Checked before anything that grows with the scene is allocated; the binning, the
// BVH and the solid columns are checked where they are built, against what this leaves.
uint64_t fixed_cost(const std::vector<Pass>& passes, int threads, int tile_size) {
  const uint64_t tile_bytes = uint64_t(tile_size) * tile_size * tile_size / 8;
  uint64_t bytes = uint64_t(2 * threads + 2) * tile_bytes;
  for (const Pass& pass : passes) {
    bytes = sat_add(bytes, lattice_bytes(pass.part));
    if (solid_pass(pass.options) && inside_rule(pass.options) == InsideRule::kVote)
      bytes = sat_add(bytes, uint64_t(3 * threads) * tile_bytes);
  }
  return bytes;
}

// What the job may still allocate: the budget less what it holds so far.
class MemoryLedger {
 public:
  explicit MemoryLedger(uint64_t left) : left_(left) {}
  uint64_t left() const { return left_; }
  void take(uint64_t bytes) { left_ -= std::min(left_, bytes); }

 private:
  uint64_t left_;
};

// --- Setting up the passes -------------------------------------------------------------------

// One pass ready to voxelize tiles: its lattice geometry, its primitives binned into tiles, its
// engine and its solid pass. Engines hold references into it: it does not move.
struct PassSetup {
  LatticeGeometry lattice;
  TileBins bins;
  std::unique_ptr<TileEngine> engine;  // null: the center target alone
  std::optional<SolidTiles> solid;
  std::unique_ptr<GeneralizedSolid> generalized;  // --inside generalized (or auto on open meshes)
  InsideRule inside = InsideRule::kWinding;       // the solid pass's rule, auto resolved
  std::unique_ptr<TileEngine> center;             // the solid pass (center target or fill)
  std::unique_ptr<PassSources> sources;           // only when the job asks for attributes
  std::unique_ptr<GeometryWindings> windings;     // attributes under the generalized rule
};

// The job's attribute pass over every pass's geometry, or null when no attributes are asked for.
// Under the generalized rule (on open meshes) interior voxels are named by each geometry's own
// generalized winding number.
std::unique_ptr<AttributePass> attribute_pass(const std::vector<Pass>& passes,
                                              const std::vector<std::unique_ptr<PassSetup>>& setups,
                                              const VoxelizeOptions& job, MemoryLedger& ledger) {
  if (!job.attributes.any()) return nullptr;
  std::vector<AttributePassInput> inputs;
  for (size_t i = 0; i < setups.size(); ++i) {
    PassSetup& s = *setups[i];
    s.sources = std::make_unique<PassSources>(passes[i].part, s.lattice, job.attributes);
    if (s.solid && s.inside == InsideRule::kGeneralized && s.generalized &&
        !s.generalized->closed()) {
      s.windings = std::make_unique<GeometryWindings>(*s.sources, ledger.left(), job.cancel);
      ledger.take(s.windings->bytes());
    }
    inputs.push_back({s.sources.get(), &s.bins, s.solid ? &*s.solid : nullptr, s.windings.get()});
  }
  // The nearest triangle's search radius: smaller for surface passes of meshes alone (each pass
  // voxelizes its own options' target; AttributePass::compute searches again with the rule's
  // radius wherever the smaller one leaves a voxel without a triangle).
  std::vector<Target> targets;
  bool meshes_only = true, any_solid = false;
  for (size_t i = 0; i < setups.size(); ++i) {
    const PassSetup& s = *setups[i];
    targets.push_back(passes[i].options.target);
    meshes_only = meshes_only && s.lattice.meshes().end == s.lattice.primitive_count();
    any_solid = any_solid || s.solid || s.center || passes[i].options.fill;
  }
  auto pass = std::make_unique<AttributePass>(
      std::move(inputs), job.attributes, surface_search_radius(targets, meshes_only, any_solid));
  ledger.take(pass->bytes());  // its primitives' boxes, for the gather
  return pass;
}

// Sets up every pass within the ledger: the binning, the BVH and the solid columns each check
// what they need against what is left before they allocate it, and take what they hold.
std::vector<std::unique_ptr<PassSetup>> set_up(const std::vector<Pass>& passes,
                                               const std::vector<EngineChoice>& engines,
                                               const Grid& grid, const VoxelizeOptions& job,
                                               MemoryLedger& ledger) {
  std::vector<std::unique_ptr<PassSetup>> setups;
  for (size_t i = 0; i < passes.size(); ++i) {
    auto s = std::make_unique<PassSetup>();
    s->lattice = to_lattice(passes[i].part, grid, job.cancel);
    // The center target alone needs no surface bins (its tiles come from its own columns).
    if (engines[i].id != EngineId::kSolidOnly) {
      s->bins = bin_primitives(s->lattice, grid, job.tile_size, ledger.left(), job.cancel);
      ledger.take(s->bins.bytes());
    }
    s->engine =
        make_engine(engines[i].id, s->lattice, passes[i].options, ledger.left(), job.cancel);
    if (s->engine) ledger.take(s->engine->bytes());
    setups.push_back(std::move(s));
  }
  for (size_t i = 0; i < passes.size(); ++i) {
    if (!solid_pass(passes[i].options)) continue;
    PassSetup& s = *setups[i];
    s.inside = inside_rule(passes[i].options);
    s.solid.emplace(s.lattice, grid, job.tile_size, s.inside == InsideRule::kVote, ledger.left(),
                    job.cancel);
    ledger.take(s.solid->bytes());
    if (s.inside == InsideRule::kGeneralized || s.inside == InsideRule::kAuto) {
      s.generalized = std::make_unique<GeneralizedSolid>(s.lattice, ledger.left(), job.cancel);
      ledger.take(s.generalized->bytes());
      // auto: the winding rule on closed meshes (where the generalized rule gives its result).
      if (s.inside == InsideRule::kAuto) {
        s.inside = s.generalized->closed() ? InsideRule::kWinding : InsideRule::kGeneralized;
        if (s.inside == InsideRule::kWinding) s.generalized.reset();
      }
    }
    s.center = make_center_engine(s.lattice, *s.solid, s.generalized.get());
  }
  return setups;
}

// The solid pass's rule as it ran, and the boundary it measured (a job has one solid pass: the
// 1D pass of a mixed scene has none).
void record_inside(const std::vector<std::unique_ptr<PassSetup>>& setups, VoxelizeStats& stats) {
  for (const auto& s : setups) {
    if (!s->solid) continue;
    stats.inside_used = s->inside;
    if (s->generalized) stats.boundary_edges = s->generalized->boundary_edges();
  }
}

TileStream stream_of(const std::vector<std::unique_ptr<PassSetup>>& setups) {
  std::vector<PassTileCursor> cursors;
  for (const auto& s : setups) cursors.emplace_back(s->bins, s->solid ? &*s->solid : nullptr);
  return TileStream(std::move(cursors));
}

// --- The tile pipeline -----------------------------------------------------------------------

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

struct TileResult {
  TileBricks bricks;
  TileCounters counters;
};

// Every pass that has the tile marks the one tile grid: its engine where its primitives meet the
// tile, its solid pass on every tile of its stream.
// With attributes, the attribute pass then gives the set voxels of the clipped bricks theirs.
void compute_tile(const TileRef& ref, const std::vector<std::unique_ptr<PassSetup>>& setups,
                  const AttributePass* attributes, const Grid& grid, const VoxelizeOptions& job,
                  TileGrid& tg, TileResult& r) {
  const TileJob tile = tile_job(ref.coord, grid, job.tile_size);
  tg.reset(tile);
  for (size_t i = 0; i < setups.size(); ++i) {
    const PassTile& share = ref.passes[i];
    if (!share.present) continue;
    const PassSetup& s = *setups[i];
    const TileJob pass_job =
        share.bin >= 0 ? s.bins.job(size_t(share.bin), grid, job.tile_size) : tile;
    if (s.engine && share.bin >= 0) s.engine->process(pass_job, tg, r.counters, job.cancel);
    if (s.center) s.center->process(pass_job, tg, r.counters, job.cancel);
  }
  r.bricks = tg.extract();
  if (job.region) clip_to(r.bricks, *job.region);
  if (attributes) attributes->compute(tile, r.bricks, r.bricks.attributes);
}

// The pipeline's last, serial stage: counts, the output limits, the sink, progress.
class Delivery {
 public:
  Delivery(const VoxelizeOptions& job, VoxelSink& sink, VoxelizeStats& stats, size_t total_tiles,
           uint64_t output_budget, const std::atomic<size_t>& skipped)
      : job_(job),
        sink_(sink),
        stats_(stats),
        total_(std::max<size_t>(1, total_tiles)),
        output_budget_(output_budget),
        skipped_(skipped) {}

  void deliver(TileResult& r) {
    stats_.rays += r.counters.rays;
    stats_.hits += r.counters.hits;
    stats_.lines += r.counters.lines;
    stats_.winding_evaluations += r.counters.evaluations;
    ++delivered_;
    if (!r.bricks.bricks.empty()) {
      for (const Brick& b : r.bricks.bricks) stats_.voxels += uint64_t(b.count());
      stats_.bricks += r.bricks.bricks.size();
      attribute_bytes_ += r.bricks.attributes.bytes();
      if (stats_.bricks > job_.max_bricks)
        throw Error(
            StatusCode::kResourceExhausted,
            "max_bricks: the result exceeds " + std::to_string(job_.max_bricks) + " bricks");
      if (sink_.keeps_bricks() && stats_.bricks * sizeof(Brick) + attribute_bytes_ > output_budget_)
        throw Error(StatusCode::kResourceExhausted,
                    "memory_budget: the result exceeds the memory budget after " +
                        std::to_string(stats_.bricks) + " bricks");
      sink_.consume(std::move(r.bricks));
    }
    report_progress();
  }

 private:
  // Tiles outside the region count as done.
  void report_progress() {
    if (!job_.progress) return;
    const size_t done = std::min(total_, delivered_ + skipped_.load(std::memory_order_relaxed));
    const int percent = int(100 * done / total_);
    if (percent == last_percent_) return;
    last_percent_ = percent;
    job_.progress(double(done) / double(total_));
  }

  const VoxelizeOptions& job_;
  VoxelSink& sink_;
  VoxelizeStats& stats_;
  size_t total_;
  uint64_t output_budget_;
  const std::atomic<size_t>& skipped_;
  size_t delivered_ = 0;
  uint64_t attribute_bytes_ = 0;  // kept beside the bricks, counted against the same budget
  int last_percent_ = -1;
};

// Runs the stream through the tile pipeline: tiles taken in order (those outside the region
// skipped), computed in parallel with at most 2 * threads in flight, delivered in order.
void run_tiles(TileStream& stream, const std::vector<std::unique_ptr<PassSetup>>& setups,
               const AttributePass* attributes, const Grid& grid, const VoxelizeOptions& job,
               int threads, Delivery& delivery, std::atomic<size_t>& skipped) {
  auto next_tile = [&](TileRef& ref) {
    while (stream.next(ref)) {
      if (!job.region || tile_meets(ref.coord, job.tile_size, *job.region)) return true;
      skipped.fetch_add(1, std::memory_order_relaxed);
    }
    return false;
  };
  tbb::enumerable_thread_specific<TileGrid> grids;
  tbb::parallel_pipeline(size_t(2 * threads),
                         tbb::make_filter<void, TileRef>(tbb::filter_mode::serial_in_order,
                                                         [&](tbb::flow_control& fc) -> TileRef {
                                                           if (job.cancel) job.cancel->check();
                                                           TileRef ref;
                                                           if (!next_tile(ref)) {
                                                             fc.stop();
                                                             return {};
                                                           }
                                                           return ref;
                                                         }) &
                             tbb::make_filter<TileRef, std::shared_ptr<TileResult>>(
                                 tbb::filter_mode::parallel,
                                 [&](const TileRef& ref) {
                                   auto r = std::make_shared<TileResult>();
                                   compute_tile(ref, setups, attributes, grid, job, grids.local(),
                                                *r);
                                   return r;
                                 }) &
                             tbb::make_filter<std::shared_ptr<TileResult>, void>(
                                 tbb::filter_mode::serial_in_order,
                                 [&](std::shared_ptr<TileResult> r) { delivery.deliver(*r); }));
}

}  // namespace

VoxelizeStats run_job(const std::vector<Pass>& passes, const Grid& grid, const VoxelizeOptions& job,
                      VoxelSink& sink) {
  const auto t0 = std::chrono::steady_clock::now();
  if (passes.empty() || passes.size() > kMaxPasses)
    throw Error(StatusCode::kInternal, "voxelize: a job has one or two passes");
  for (const Pass& pass : passes) check_pass(pass, grid);
  std::vector<EngineChoice> engines;
  for (const Pass& pass : passes) engines.push_back(choose_engine(pass.part, pass.options));

  const int threads =
      job.threads > 0 ? job.threads : int(std::max(1u, std::thread::hardware_concurrency()));
  // Fixed costs first, so an impossible job is refused before anything large is allocated.
  for (const Pass& pass : passes) check_index_limits(pass.part);
  const uint64_t fixed = fixed_cost(passes, threads, job.tile_size);
  if (fixed > job.memory_budget)
    throw Error(StatusCode::kResourceExhausted,
                "memory_budget: " + std::to_string(job.memory_budget >> 20) +
                    " MiB is less than the job's fixed cost of about " +
                    std::to_string(fixed >> 20) + " MiB");
  MemoryLedger ledger(job.memory_budget - fixed);

  VoxelizeStats stats;
  stats.engine_used = engines.front().kind;
  tbb::task_arena arena(threads);
  arena.execute([&] {
    const std::vector<std::unique_ptr<PassSetup>> setups =
        set_up(passes, engines, grid, job, ledger);
    const std::unique_ptr<AttributePass> attributes = attribute_pass(passes, setups, job, ledger);
    record_inside(setups, stats);
    stats.setup_seconds = seconds_since(t0);
    TileStream stream = stream_of(setups);
    const size_t total = stream.count(job.cancel);
    std::atomic<size_t> skipped{0};
    Delivery delivery(job, sink, stats, total, ledger.left(), skipped);
    run_tiles(stream, setups, attributes.get(), grid, job, threads, delivery, skipped);
    stats.tiles = total - skipped.load();
  });
  stats.seconds = seconds_since(t0);
  return stats;
}

}  // namespace topovox::detail
