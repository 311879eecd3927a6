// The engine table: what each engine accepts, in order of preference.
#include "pipeline/engine_choice.h"

#include <string>

namespace topovox::detail {

namespace {

// Sets of targets a row accepts (bits).
enum TargetSet : unsigned {
  kCrosshairOnly = 1u << 0,
  kSegmentTargets = 1u << 1,  // every target cast along lattice lines (crosshair included)
  kFoamTarget = 1u << 2,
  kCoverTarget = 1u << 3,
  kCenterTarget = 1u << 4,
  kLineTargets = 1u << 5,  // the 1D targets: sheets, faces
  kSegmentsAndFoam = kSegmentTargets | kFoamTarget,
};

unsigned target_set(Target t) {
  switch (t) {
    case Target::kCrosshair:
      return kCrosshairOnly | kSegmentTargets;
    case Target::kFoam:
      return kFoamTarget;
    case Target::kCover:
      return kCoverTarget;
    case Target::kCenter:
      return kCenterTarget;
    case Target::kSheets:
    case Target::kFaces:
      return kLineTargets;
    case Target::kDiagonals:
    case Target::kEdges:
    case Target::kSingleDiagonal:
    case Target::kTunnelFree18:
    case Target::kTunnelFree26:
      break;
  }
  return kSegmentTargets;
}

struct EngineRow {
  EngineId id;
  EngineKind kind;
  unsigned targets;  // TargetSet bits
  bool short_rays;   // casts the paper's short per-voxel rays (RayMode::kShort)
  bool quads;
  bool shapes;       // analytic and user primitives
  bool embree_only;  // subdivision surfaces and curve tubes
};

// In order of preference: auto takes the first row that accepts the pass; projection for every
// segment target and foam (no ray tracing) unless the pass needs what only Embree does (short
// rays, subdivision surfaces, tubes).
using enum EngineId;
using Kind = EngineKind;
// clang-format off
constexpr EngineRow kEngineTable[] = {
  // engine              reports            targets            short  quads  shapes Embree-only
  {kCrosshairProjection, Kind::kProjection, kCrosshairOnly,    false, false, false, false},
  {kFamilyProjection,    Kind::kProjection, kSegmentsAndFoam,  false, true,  true,  false},
  {kEmbree,              Kind::kEmbree,     kSegmentsAndFoam,  true,  true,  true,  true},
  {kCover,               Kind::kAuto,       kCoverTarget,      false, true,  false, false},
  {kSolidOnly,           Kind::kAuto,       kCenterTarget,     false, true,  true,  false},
  {kSheet,               Kind::kAuto,       kLineTargets,      false, true,  false, false},
};
// clang-format on

bool accepts(const EngineRow& row, const ScenePart& part, const VoxelizeOptions& options) {
  return (row.targets & target_set(options.target)) != 0 &&
         (options.rays == RayMode::kLong || row.short_rays) && (row.quads || !part.has_quads()) &&
         (row.shapes || part.shapes.empty()) && (row.embree_only || !part.has_embree_only()) &&
         (options.engine == EngineKind::kAuto || options.engine == row.kind);
}

}  // namespace

EngineChoice choose_engine(const ScenePart& part, const VoxelizeOptions& options) {
  for (const EngineRow& row : kEngineTable)
    if (accepts(row, part, options)) return {row.id, row.kind};
  throw Error(StatusCode::kInternal, std::string("no engine takes the target ") +
                                         std::string(target_info(options.target).name) +
                                         " with this geometry and these options");
}

std::unique_ptr<TileEngine> make_engine(EngineId id, const LatticeGeometry& g,
                                        const VoxelizeOptions& options, uint64_t budget,
                                        const CancelToken* cancel) {
  switch (id) {
    case EngineId::kCrosshairProjection:
      return make_crosshair_projection_engine(g);
    case EngineId::kFamilyProjection:
      return make_family_projection_engine(g, options.target, options.foam_seed);
    case EngineId::kEmbree:
      return make_embree_engine(g, options.target, options.foam_seed, options.rays, budget, cancel);
    case EngineId::kCover:
      return make_cover_engine(g);
    case EngineId::kSheet:
      return make_sheet_engine(g, options.target);
    case EngineId::kSolidOnly:
      break;
  }
  return nullptr;
}

}  // namespace topovox::detail
