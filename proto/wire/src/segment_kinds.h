// The 2D segment kinds of the wire and of raster2d, with the points each takes after its start
// point: one table for the Rasterize gate and for packing paths.
#pragma once

#include "topovox/raster2d.h"
#include "topovox/v1/voxelizer.pb.h"

namespace topovox::wire {

struct SegmentKindRow {
  v1::SegmentKind2D wire;
  raster2d::SegmentKind core;
  int points;  // after the start point (the previous segment's end)
};

inline constexpr SegmentKindRow kSegmentKinds[] = {
    {v1::SEGMENT_KIND_LINE, raster2d::SegmentKind::kLine, 1},
    {v1::SEGMENT_KIND_QUADRATIC, raster2d::SegmentKind::kQuadratic, 2},
    {v1::SEGMENT_KIND_CUBIC, raster2d::SegmentKind::kCubic, 3},
    {v1::SEGMENT_KIND_CONIC, raster2d::SegmentKind::kConic, 2},  // plus its weight
};

// The row of a wire kind; nullptr for a value outside the enum (untrusted input).
inline const SegmentKindRow* segment_kind(v1::SegmentKind2D kind) {
  for (const SegmentKindRow& r : kSegmentKinds)
    if (r.wire == kind) return &r;
  return nullptr;
}

inline const SegmentKindRow& segment_kind(raster2d::SegmentKind kind) {
  for (const SegmentKindRow& r : kSegmentKinds)
    if (r.core == kind) return r;
  return kSegmentKinds[0];
}

}  // namespace topovox::wire
