// The fills and wide strokes of the 2D rasterizer.
#pragma once

#include <cstdint>
#include <vector>

#include "raster2d/marks.h"
#include "topovox/raster2d.h"

namespace topovox::raster2d::detail {

// Marks the pixels whose centre is inside the contours (open ones closed by a line) by `rule`.
// A centre exactly on the boundary belongs to the side the shape shifted by +e in x leaves it on.
// Returns the crossings found.
uint64_t fill_contours(const std::vector<Contour>& contours, FillRule rule, Marks& marks,
                       uint32_t path);

// Marks the pixels of the path's wide stroke (stroke_width >= 1): the outline approximated by
// quads between offset samples about a pixel apart, round joins, and the path's caps.
uint64_t stroke_outline(const Path& path, Marks& marks, uint32_t index);

}  // namespace topovox::raster2d::detail
