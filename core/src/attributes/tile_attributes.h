// The attribute pass: for every set voxel of a finished tile, the geometry that gives its
// attributes (the rule is in topovox/attributes.h), computed only when attributes are asked for.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "attributes/geometry_windings.h"
#include "attributes/sources.h"
#include "attributes/triangle_sweep.h"
#include "pipeline/solid_columns.h"
#include "pipeline/tiling.h"
#include "topovox/attributes.h"
#include "topovox/targets.h"
#include "topovox/voxel_set.h"

namespace topovox::detail {

// A pass as the attribute pass sees it: its sources and where its primitives near a tile are
// found (its surface bins, or for the center target alone its solid columns along z).
struct AttributePassInput {
  const PassSources* sources = nullptr;
  const TileBins* bins = nullptr;     // null or empty: use the solid columns
  const SolidTiles* solid = nullptr;  // the pass's solid pass (center, fill), if any
  // Under the generalized rule: which geometry contains a point by its own generalized winding
  // number (null: by its z winding, the winding rule's test).
  const GeometryWindings* windings = nullptr;
};

// A voxel that no surface is near, and where its attributes go.
struct InteriorVoxel {
  int64_t x, y, z;
  size_t slot;
};

// The innermost containing shell's attributes for each voxel of `voxels` (all of one tile;
// topovox/attributes.h states the rule), written to out[slot]; voxels no shell contains are left
// as they are. The crossings of each line are computed once for all its voxels. `windings`
// (null: the winding rule) decides containment under the generalized rule.
void interior_attributes(const PassSources& sources, const SolidTiles& solid,
                         const GeometryWindings* windings, const TileJob& tile,
                         std::span<InteriorVoxel> voxels, std::vector<VoxelAttributes>& out);

struct PrimitiveBoxes;

// How near a voxel centre its geometry must be to give it attributes (the rule's radius,
// kNearRadius) may be searched with a smaller radius where that finds the same: when every pass
// is a surface pass (no solid, no interior voxels) of meshes only (triangles and quads: one
// distance, exact) with a segment or box target, every set voxel has its geometry within that
// target's reach of the centre (crosshair: its arms, at most 1/2 from it; the others: the voxel's
// box, at most sqrt(3)/2), so nothing farther can be the nearest. The radius returned adds 1e-3
// for the rounding of the closest points; kNearRadius where the argument does not apply.
double surface_search_radius(const std::vector<Target>& pass_targets, bool meshes_only,
                             bool any_solid);
// Test-only: where surface_search_radius would give less than kNearRadius, give `radius` instead
// (0: no override), to make the pass search again with the rule's radius. Not for concurrent use
// with running jobs.
void override_surface_search_radius(double radius);

class AttributePass {
 public:
  AttributePass(std::vector<AttributePassInput> passes, const AttributeSet& set,
                double radius = kNearRadius);
  ~AttributePass();
  // What it holds beside its inputs: every pass's primitive boxes (24 bytes per entry of its
  // surface bins, or without bins per primitive).
  uint64_t bytes() const;
  // The attributes of the set voxels of `bricks` (tile `tile`, clipped to the region if any).
  void compute(const TileJob& tile, const TileBricks& bricks, TileAttributes& out) const;

 private:
  std::vector<AttributePassInput> passes_;
  std::vector<std::unique_ptr<const PrimitiveBoxes>> boxes_;  // per pass
  AttributeSet set_;
  double radius_;  // of the search for the nearest triangle (surface_search_radius)
};

}  // namespace topovox::detail
