// The fills and wide strokes of the 2D rasterizer.
#pragma once

#include <cstdint>
#include <functional>
#include <span>

#include "raster2d/marks.h"
#include "raster2d/work_poll.h"
#include "topovox/raster2d.h"

namespace topovox::raster2d::detail {

// Crossings of a fill held at once: past this, a path's rows are filled band by band (each band
// holds at most this many, or one row's, crossings).
constexpr uint64_t kFillBandCrossings = uint64_t{1} << 20;
// Bytes per crossing held by a fill band.
constexpr uint64_t kFillCrossingBytes = 24;

// An upper bound on the crossings of a segment with the rows' centre lines: its pieces monotone
// in y times the rows its control box reaches, or 0 when it reaches none.
uint64_t row_crossing_bound(const Segment& s, int height);

// The edges of a fill: an EdgeVisitor calls its sink with every edge, a segment counted `weight`
// times in the winding number (signed by the direction it crosses a row in). It may be called
// more than once (once per band of rows, and to plan them) and must give the same edges each time.
using EdgeSink = std::function<void(const Segment& edge, int weight)>;
using EdgeVisitor = std::function<void(const EdgeSink&)>;

// Marks the pixels whose centre is inside the edges' closed chains by `rule` (winding number
// non-zero or odd). A centre exactly on the boundary belongs to the side the shape shifted by +e
// in x leaves it on. Returns the crossings found.
uint64_t fill_edges(const EdgeVisitor& edges, FillRule rule, Marks& marks, uint32_t path,
                    WorkPoll& poll);

// fill_edges of the contours (open ones closed by a line), each segment once.
uint64_t fill_contours(std::span<const Contour> contours, FillRule rule, Marks& marks,
                       uint32_t path, WorkPoll& poll);

// Chords per curved segment of a wide stroke (about one per pixel of its control polygon).
constexpr int kMaxStrokeChords = 4096;

// Marks the pixels of the path's wide stroke (stroke_width >= 1): the union of quads between
// offset samples about a pixel apart, round joins, and the path's caps (stroke_outline.cpp).
uint64_t stroke_outline(const Path& path, Marks& marks, uint32_t index, WorkPoll& poll);

}  // namespace topovox::raster2d::detail
