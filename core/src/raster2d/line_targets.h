// The 1D targets of the 2D rasterizer on the centre line of one path segment.
#pragma once

#include <cstdint>

#include "raster2d/marks.h"
#include "raster2d/segment_crossings.h"
#include "raster2d/work_poll.h"
#include "topovox/raster2d.h"

namespace topovox::raster2d::detail {

// Marks the pixels whose target piece the segment `c` crosses (target: any 1D target, foam-2d
// with `foam_seed`), with path index `path`. Returns the crossings found.
uint64_t rasterize_centre_line(const Curve& c, Target2D target, uint64_t foam_seed, Marks& marks,
                               uint32_t path, WorkPoll& poll);

}  // namespace topovox::raster2d::detail
