// The voxelizer: meshes in, sparse voxels out, tile by tile, with cancellation and a memory budget.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "topovox/attributes.h"
#include "topovox/geometry.h"
#include "topovox/grid.h"
#include "topovox/scene.h"
#include "topovox/status.h"
#include "topovox/targets.h"
#include "topovox/voxel_set.h"

namespace topovox {

// Cooperative cancellation, checked at tile and ray-packet-row grain. Thread-safe.
class CancelToken {
 public:
  void cancel() { cancelled_.store(true, std::memory_order_relaxed); }
  void set_deadline(std::chrono::steady_clock::time_point t) { deadline_ = t; }
  // Throws Error(kCancelled) or Error(kDeadlineExceeded) when it should stop.
  void check() const;
  bool stop_requested() const;

 private:
  std::atomic<bool> cancelled_{false};
  std::optional<std::chrono::steady_clock::time_point> deadline_;
};

enum class EngineKind {
  kAuto,    // projection for segment targets and foam (Embree with short rays); cover and
            // center use their own engines
  kEmbree,  // target segments cast as rays against an Embree BVH
  // Triangles and quads projected along each of the target's line families, no ray tracing;
  // crosshair on triangles uses the paper's single 2D projection (section 5.2.2). Foam tests
  // each candidate voxel's seeded segments against the triangle directly.
  kProjection,
};

enum class RayMode {
  kLong,   // one ray per lattice line through the tile, every hit collected (fast)
  kShort,  // each candidate voxel's own target segments as short rays (the paper's literal test)
};

// A box of voxel indices: voxels (i, j, k) with lo <= (i, j, k) < hi on every axis.
struct VoxelRegion {
  std::array<int64_t, 3> lo{}, hi{};
};

// How the center target and fill decide that a voxel centre is inside (VoxelizeOptions::inside).
enum class InsideRule {
  kWinding,  // non-zero winding along the z line through the centre: exact for closed meshes
  kVote,     // at least 2 of the x, y and z line windings non-zero (= solid_vote)
  // |generalized winding number| >= 1/2 (Jacobson et al. 2013; hierarchical, Barill et al. 2018):
  // exactly kWinding's result on closed meshes (a closed 2-cycle by exact vertex positions: nested,
  // overlapping and self-intersecting shells, either orientation), and robust to holes, missing
  // caps, flipped faces and duplicated shells, which make kWinding streak. See
  // engines/generalized_solid.h for how it is evaluated (once per run of voxels between the
  // crossings of each z line) and topovox/winding.h for the far field's error bound. Analytic and
  // user primitives add their exact inside test (their winding).
  kGeneralized,
  // kGeneralized when the solid pass's meshes are open (some edge, welded by exact position, is
  // not used as often in each direction: GeneralizedSolid's own test), else kWinding; the choice
  // is reported in VoxelizeStats::inside_used. Not the default: kWinding stays the default so that
  // open meshes' solids are unchanged for existing callers. It needs kGeneralized's setup memory
  // (the boundary search, and its budget check) even when it picks kWinding.
  kAuto,
};

struct VoxelizeOptions {
  Target target = Target::kCrosshair;
  EngineKind engine = EngineKind::kAuto;
  RayMode rays = RayMode::kLong;
  int threads = 0;         // 0: all hardware threads
  uint64_t foam_seed = 1;  // the foam target's random points are a function of this seed
  int tile_size = 128;     // voxels per tile edge; a multiple of 8 in [8, 1024]
  // Adds the center target's voxels (centres inside by non-zero winding) to the result of
  // `target`: the union, the usual "solid voxelization" (crosshair + fill: a shell with its
  // inside). With target kCenter it changes nothing.
  bool fill = false;
  // Center target / fill only (else kInvalidArgument). false: inside iff the winding along z is
  // non-zero. true: inside iff at least 2 of the 3 axis windings (x, y, z lines through the
  // centre) are non-zero; about three times the work.
  // Open meshes (holes, missing faces, surfaces that do not bound a solid) have no well-defined
  // winding: a line through a hole misses one crossing, so with z only every voxel of its column
  // past the hole flips (a column artefact: a hollow streak inside, or a streak above or below the
  // object out to the end of the geometry's tiles). The vote suppresses most of them, since a hole
  // spoils only the lines through it along one axis at a time; it is a fallback, not a repair:
  // large openings still give wrong voxels. Closed meshes give the same answer either way except
  // where the shells intersect themselves.
  bool solid_vote = false;
  // The inside rule of the center target / fill (else, unless kWinding, kInvalidArgument).
  // solid_vote = true is the same as kVote (and conflicts with kGeneralized and kAuto:
  // kInvalidArgument).
  // kGeneralized on open meshes: voxels outside the tiles the solid pass visits (those between
  // the geometry's first and last tile along each z column of tiles) stay outside.
  InsideRule inside = InsideRule::kWinding;
  // Attributes each set voxel carries (attributes.h), delivered in TileBricks::attributes. They
  // never change which voxels are set. None by default: no attribute work at all.
  AttributeSet attributes;
  // Bytes the call may hold: BVH, binning, tiles in flight and the output kept by the caller's
  // sink are estimated against it; over budget -> Error(kResourceExhausted), checked before the
  // allocation where the size is known up front and per tile for the output.
  uint64_t memory_budget = uint64_t{8} << 30;
  uint64_t max_bricks = uint64_t{1} << 32;  // output bricks over this -> kResourceExhausted
  // Optional sub-box of the grid (0 <= lo < hi <= dims per axis, else kInvalidArgument): only
  // tiles that meet it are computed and their bricks are clipped to it. The result is exactly the
  // whole grid's result restricted to the box (same tiles, bricks and order), so a big job can be
  // split into disjoint regions computed apart whose union is the whole result.
  std::optional<VoxelRegion> region;
  const CancelToken* cancel = nullptr;  // optional
  // Called (from the sink's thread) with the fraction of tiles done, at most ~100 times.
  std::function<void(double)> progress;
};

// Receives finished tiles in deterministic order (tiles by z, then y, then x), one at a time,
// never concurrently. It may block (backpressure): the engine then stops taking new tiles. It may
// throw to abort the job (the exception propagates out of voxelize).
class VoxelSink {
 public:
  virtual ~VoxelSink() = default;
  virtual void consume(TileBricks&& tile) = 0;
  // Whether the sink keeps what it consumes (counted against the memory budget) or streams it on.
  virtual bool keeps_bricks() const { return true; }
};

struct VoxelizeStats {
  EngineKind engine_used = EngineKind::kEmbree;
  uint64_t voxels = 0;
  uint64_t bricks = 0;
  uint64_t tiles = 0;  // tiles processed: those geometry touches, plus, for the center
                       // target or fill, those between geometry along the centre lines
  uint64_t rays = 0;   // rays cast (Embree engine)
  uint64_t hits = 0;   // hits delivered to the filter (Embree engine)
  // Lattice lines the projection engines tried against a primitive (one per line and primitive
  // in each tile): what their work is proportional to, bounded by the lines each primitive
  // really crosses near the tile, never by its bounds.
  uint64_t lines = 0;
  // Generalized winding numbers evaluated (InsideRule::kGeneralized on an open mesh; a closed one
  // needs none): at most a few per run of voxels between crossings, far fewer than voxels.
  uint64_t winding_evaluations = 0;
  // The inside rule the solid pass ran (InsideRule::kAuto resolved to kWinding or kGeneralized;
  // kVote for solid_vote); kWinding when the job has no solid pass.
  InsideRule inside_used = InsideRule::kWinding;
  // With kAuto or kGeneralized: the solid pass's boundary edges (welded by exact position, the
  // edges whose uses in the two directions do not cancel; 0: the meshes are closed).
  uint64_t boundary_edges = 0;
  // What the effective dimensions decided, when the scene has curves or 1D meshes, e.g. "2
  // curves as centre lines (sheets), 1 as tubes"; empty otherwise.
  std::string dimensions;
  double setup_seconds = 0;  // lattice transform, binning, BVH build
  double seconds = 0;        // whole call
};

// Voxelizes `meshes` (already validated, see validate(Mesh)) into `grid` with `options.target`.
// Thread-safe for distinct sinks; runs on its own oneTBB arena of options.threads threads.
// Throws Error: kInvalidArgument (options), kResourceExhausted, kCancelled, kDeadlineExceeded.
// Worst-case memory: BVH (~100 bytes per primitive) + binning (~16 bytes per primitive-tile pair)
// + 2 * threads tiles of tile_size^3 / 8 bytes, plus what the sink keeps. The center target and
// fill add ~12 bytes per primitive-column pair (per axis with the vote, which also keeps 3 more
// tiles per thread) and a list of crossings per tile in flight. InsideRule::kGeneralized adds,
// while it is set up, ~100 bytes per triangle (boundary search), and keeps ~170 bytes per
// triangle for the winding number tree when the meshes have more than 256 boundary edges.
VoxelizeStats voxelize(const std::vector<Mesh>& meshes, const Grid& grid,
                       const VoxelizeOptions& options, VoxelSink& sink);

// Convenience: collects every tile into a VoxelSet.
VoxelSet voxelize(const std::vector<Mesh>& meshes, const Grid& grid, const VoxelizeOptions& options,
                  VoxelizeStats* stats = nullptr);

// A scene (validated, see validate(Scene)): meshes, analytic and user primitives together.
// Analytic and user primitives take every segment target, foam and center (a primitive whose
// closed() is false is skipped by center); cover is for meshes only (kInvalidArgument).
// Effective dimensions: with a surface target, 1D curves and meshes (see Dimension) are
// voxelized with the 1D target of the matching topology (sheets, 26-connected, for a
// 6-separating target; faces, 6-connected, for a 26-separating one) and the two results are
// united tile by tile: one tile stream for the whole scene, each tile delivered once as it
// finishes (streaming and backpressure as for any scene).
VoxelizeStats voxelize(const Scene& scene, const Grid& grid, const VoxelizeOptions& options,
                       VoxelSink& sink);
VoxelSet voxelize(const Scene& scene, const Grid& grid, const VoxelizeOptions& options,
                  VoxelizeStats* stats = nullptr);

Status validate(const VoxelizeOptions& options);
// The rule in effect: kVote when solid_vote is set, else options.inside.
InsideRule inside_rule(const VoxelizeOptions& options);
const char* inside_name(InsideRule rule);  // "winding", "vote", "generalized", "auto"
std::optional<InsideRule> parse_inside(std::string_view name);
const char* engine_name(EngineKind engine);
std::optional<EngineKind> parse_engine(std::string_view name);

}  // namespace topovox
