// Which engine voxelizes a pass: a table of what each engine accepts (targets, ray modes, kinds of
// geometry); the first row in order of preference that accepts the pass and the requested
// EngineKind wins.
#pragma once

#include <cstdint>
#include <memory>

#include "engines/engine.h"
#include "pipeline/lattice.h"
#include "topovox/voxelize.h"

namespace topovox::detail {

enum class EngineId {
  kCrosshairProjection,  // the paper's single projection: crosshair on triangles
  kFamilyProjection,     // projection along each line family: segment targets and foam
  kEmbree,               // rays against an Embree BVH: segment targets and foam, any geometry
  kCover,                // exact box overlap
  kSheet,                // the 1D targets on curves and 1D meshes
  kSolidOnly,            // the center target: no surface engine, only the solid pass
};

struct EngineChoice {
  EngineId id;
  EngineKind kind;  // what VoxelizeStats::engine_used reports (kAuto: the target's own engine)
};

// The engine for `part` with `options` (checked: some engine accepts them; kInternal otherwise).
EngineChoice choose_engine(const ScenePart& part, const VoxelizeOptions& options);

// The chosen engine on the part's lattice geometry (null for kSolidOnly); the Embree engine's
// BVH is built within `budget` bytes.
std::unique_ptr<TileEngine> make_engine(EngineId id, const LatticeGeometry& g,
                                        const VoxelizeOptions& options, uint64_t budget,
                                        const CancelToken* cancel);

}  // namespace topovox::detail
