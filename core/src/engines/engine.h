// The tile engine interface: one engine per voxelize call marks the voxels of each tile it is
// given, and the factories of the engines.
#pragma once

#include <cstdint>
#include <memory>

#include "pipeline/lattice.h"
#include "pipeline/solid_columns.h"
#include "pipeline/tile_grid.h"
#include "pipeline/tiling.h"
#include "topovox/targets.h"
#include "topovox/voxelize.h"

namespace topovox::detail {

// What an engine counts while it works (reported in VoxelizeStats).
struct TileCounters {
  uint64_t rays = 0;
  uint64_t hits = 0;
  // Lattice lines the projection engines tried against a primitive (pixel centres and in-plane
  // arms; a line per primitive it is tried on): bounded by the lines each primitive crosses.
  uint64_t lines = 0;
  uint64_t evaluations = 0;  // generalized winding numbers evaluated (--inside generalized)
};

// One engine instance per voxelize call; process() is called concurrently for distinct tiles.
// An engine only ORs voxels into `out` (never clears one), so engines that mark the same tile
// give the union of their results whatever order they run in.
class TileEngine {
 public:
  virtual ~TileEngine() = default;
  virtual void process(const TileJob& job, TileGrid& out, TileCounters& counters,
                       const CancelToken* cancel) const = 0;
  // What the engine holds beside the lattice geometry (its BVH), counted against the budget.
  virtual uint64_t bytes() const { return 0; }
};

// Every segment target and foam cast as rays against an Embree BVH (long lattice rays or the
// paper's short ones), on every kind of primitive (engines/embree). The BVH build allocates
// within `memory_budget` and stops when `cancel` (may be null) fires.
std::unique_ptr<TileEngine> make_embree_engine(const LatticeGeometry& g, Target target,
                                               uint64_t foam_seed, RayMode rays,
                                               uint64_t memory_budget, const CancelToken* cancel);
// The paper's single projection for crosshair on triangles
// (engines/projection/crosshair_engine.cpp).
std::unique_ptr<TileEngine> make_crosshair_projection_engine(const LatticeGeometry& g);
// Projection along each line family of any segment target, and foam, on triangles and quads
// (engines/projection/family_engine.cpp).
std::unique_ptr<TileEngine> make_family_projection_engine(const LatticeGeometry& g, Target target,
                                                          uint64_t foam_seed);
// The cover target: exact closed triangle/box overlap for every candidate voxel of each primitive.
std::unique_ptr<TileEngine> make_cover_engine(const LatticeGeometry& g);
// The 1D targets (sheets, faces) on curves and effectively 1D meshes: their crossings with the
// lattice planes.
std::unique_ptr<TileEngine> make_sheet_engine(const LatticeGeometry& g, Target target);
// The center target (voxel centres inside by non-zero winding) for the tile; marks `out`, which
// may already hold a surface target's voxels (--fill: union). `tiles` must outlive the engine.
// With `generalized` (which must outlive it too) the inside is the generalized winding rule.
class GeneralizedSolid;
std::unique_ptr<TileEngine> make_center_engine(const LatticeGeometry& g, const SolidTiles& tiles,
                                               const GeneralizedSolid* generalized = nullptr);

}  // namespace topovox::detail
