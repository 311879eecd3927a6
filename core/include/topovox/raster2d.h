// 2D rasterization of paths with chosen connectivity (paper section 4): paths of lines, quadratic
// and cubic Beziers and conic (elliptical-arc) segments in, a sparse list of pixels out.
//
// Pixel (x, y) is the closed unit square [x, x+1] x [y, y+1] in pixel space; rows grow downwards
// as in images (row 0 is the top row of a written picture). A 1D target is a fixed set of line
// pieces inside every pixel; a pixel is kept iff the path's centre line crosses one of its pieces.
// Crossings are the exact roots of the curve's polynomial against each lattice line of the target
// (monotone pieces between the roots of the derivative, then a bracketed Newton iteration), not a
// flattening of the curve.
//
// Degenerate contacts follow the perturbation rule of paper section 3.2: the input is taken as
// shifted by d = (e, e^2) for an infinitesimal e > 0.
//  - A curve point exactly on a target line n.p = c (n oriented so its first nonzero component is
//    positive) counts as on the side n.p > c: a segment touching the line from that side or
//    running along it does not cross it; the line is crossed once where a path passes through it
//    at a joint between segments.
//  - A crossing exactly at the shared end of two pieces on one line moves along the line by
//    (L.d) - (n.d)(L.T)/(n.T) (T the curve's tangent there, L the line's direction): the leading
//    term's sign says whether the later or the earlier piece owns it. For straight segments this
//    is decided exactly (expansion arithmetic); for curves a crossing within 1e-8 pixel of a
//    piece end, or a crossing with n.T = 0, marks the owners of both pieces (conservative, section
//    3.2: an extra pixel never breaks connectivity or separation, a missing one would).
//  - Fills sample pixel centres: a centre exactly on the boundary is inside iff the shifted shape
//    covers it, i.e. crossings of the centre's row at x == centre count as right of it, and the
//    row line (y = centre) is classified as above by the rule for target lines.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "topovox/status.h"
#include "topovox/voxelize.h"  // CancelToken

namespace topovox::raster2d {

struct Point {
  double x = 0, y = 0;
};

enum class SegmentKind : uint8_t {
  kLine,       // p[0] -> p[1]
  kQuadratic,  // Bezier p[0], p[1] (control), p[2]
  kCubic,      // Bezier p[0], p[1], p[2] (controls), p[3]
  // Rational quadratic Bezier p[0], p[1], p[2] with middle weight `weight` (> 0): an exact conic.
  // Elliptical arcs are split into conics of at most 90 degrees (append_arc), so affine
  // transforms keep them exact.
  kConic,
};

struct Segment {
  SegmentKind kind = SegmentKind::kLine;
  std::array<Point, 4> p{};
  double weight = 1;  // kConic only
  Point start() const { return p[0]; }
  Point end() const;
};

// A chain of segments, each starting where the previous one ends. Closed contours end where they
// start (append a closing line; close_contour does that).
struct Contour {
  std::vector<Segment> segments;
  bool closed = false;
};

enum class FillRule : uint8_t { kNonZero, kEvenOdd };
enum class LineCap : uint8_t { kButt, kRound, kSquare };

struct Path {
  std::string name;  // for messages (an SVG element's id or tag, a JSON path's index)
  std::vector<Contour> contours;
  // Filled with `fill_rule` (open contours are closed by a straight line, as SVG does).
  bool fill = false;
  FillRule fill_rule = FillRule::kNonZero;
  // Stroked: width in pixels. Under 1 pixel the centre line is rasterized with the 1D target
  // (the connectivity guarantees hold); from 1 pixel up the stroke's outline is filled (pixel
  // centres; the guarantees are those of the fill). Joins are round; caps as `cap`.
  bool stroke = true;
  double stroke_width = 0;
  LineCap cap = LineCap::kButt;
  std::array<uint8_t, 4> color{255, 255, 255, 255};  // RGBA, for colour output
};

// Path building helpers. Each appends to the last contour of `path` (starting one if needed).
void move_to(Path& path, Point p);  // starts a new contour at p
void line_to(Path& path, Point p);
void quad_to(Path& path, Point c, Point p);
void cubic_to(Path& path, Point c1, Point c2, Point p);
// An elliptical arc of centre c, radii rx, ry (> 0), x-axis rotated by `rotation` radians, from
// angle theta0 through dtheta (radians, either sign), as conics of at most 90 degrees each. Starts
// with a line from the current point to the arc's start if they differ (none in a new contour).
// Throws Error(kInvalidArgument) unless theta0 and dtheta are finite and |dtheta| is at most
// kMaxArcTurns full turns (each turn is four conics).
constexpr int kMaxArcTurns = 1024;
void arc_to(Path& path, Point c, double rx, double ry, double rotation, double theta0,
            double dtheta);
// SVG's endpoint arc ("A rx ry rotation large-arc sweep x y", rotation in degrees), with SVG's
// out-of-range handling: zero radii give a line, too-small radii are scaled up.
void svg_arc_to(Path& path, double rx, double ry, double rotation_deg, bool large_arc, bool sweep,
                Point p);
void close_contour(Path& path);  // closes the last contour with a line back to its start

// Applies the affine map (a c e; b d f) (SVG's matrix order): x' = a x + c y + e, y' = b x + d y +
// f. Conics stay exact; stroke widths scale by sqrt(|ad - bc|).
void transform(Path& path, const std::array<double, 6>& m);

enum class Target2D {
  kCrossDiagonal,   // both diagonals: 4-connected, 8-separating
  kCrosshair,       // centre joined to edge midpoints: 8-connected, 4-separating, thin,
                    // 4-tunnel-free (the default)
  kDiamond,         // adjacent edge midpoints joined: 8-connected, 4-separating, thin
  kSquare,          // the pixel boundary: 4-connected, 8-separating; ignores input inside one
                    // pixel; a crossing of a pixel edge marks both pixels
  kSingleDiagonal,  // one diagonal, from the pixel's all-even corner to its all-odd corner
                    // (alternating): 8-connected, 4-separating
  kFoam,            // seeded random inner point joined to seeded random points on the 4 edges
                    // (shared with the neighbour): 8-connected, 4-separating
  kTunnelFree8,     // crosshair plus both diagonals: 8-tunnel-free, 4-connected, 8-separating
  kCenter,          // the pixel centre: every path is filled (by its fill rule)
};

struct Target2DInfo {
  Target2D target;
  std::string_view name;
  std::string_view guarantee;
  int connectivity;  // k of the k-connectivity of a connected curve's pixels (0: fill target)
  int separation;    // k of the k-separation (no k-path of free pixels across the curve)
};
const std::vector<Target2DInfo>& target2d_catalogue();
const Target2DInfo& target2d_info(Target2D target);
std::optional<Target2D> parse_target2d(std::string_view name);

// Limits checked by validate() before anything image-sized is allocated.
constexpr int kMaxRasterSide = 65536;
constexpr uint64_t kDefaultMaxRasterPixels = uint64_t{1} << 28;
// Coordinates lie within this many pixels of the image, and stroke widths are at most this: a
// stroke's outline then stays within 2^25 pixels of the image, where every conversion to a pixel
// or line index is exact.
constexpr double kMaxCoordinateOffset = double(1 << 24);
constexpr double kMaxStrokeWidth = double(1 << 24);
// Conic weights lie in [1 / kMaxConicWeight, kMaxConicWeight] (an elliptical arc of up to 90
// degrees has a weight in [0.7, 1]); beyond, the conic is a polyline or a chord to double
// precision, and its power-basis coefficients lose every digit.
constexpr double kMaxConicWeight = double(1 << 20);

struct RasterInput {
  int width = 0, height = 0;  // the image: pixels [0, width) x [0, height)
  std::vector<Path> paths;
};

struct RasterOptions {
  Target2D target = Target2D::kCrosshair;
  int threads = 0;         // 0: all hardware threads; the result does not depend on it
  uint64_t foam_seed = 1;  // foam-2d's random points are a function of (seed, pixel or edge)
  // Also report for every pixel the index of the last path (in input order) that marked it,
  // as painters paint: RasterResult::path_of_pixel. Costs 4 bytes per image pixel.
  bool path_index = false;
  uint64_t max_image_pixels = kDefaultMaxRasterPixels;  // width * height over this: rejected
  uint64_t max_segments = uint64_t{1} << 26;            // segments over all paths
  // Bytes the call may allocate (estimate_memory's bound, checked before anything image-sized is
  // allocated): over it, rasterize throws Error(kResourceExhausted) naming memory_budget.
  uint64_t memory_budget = uint64_t{8} << 30;
  // Optional. Checked at coarse grain inside every long loop (per batch of crossings, rows,
  // outline pieces or candidate pixels, and per block of rows while listing): the call stops
  // within milliseconds of a cancel or of the token's deadline, whatever it is doing.
  const CancelToken* cancel = nullptr;
};

struct Pixel {
  int32_t x = 0, y = 0;
  friend bool operator==(const Pixel&, const Pixel&) = default;
};

struct RasterStats {
  uint64_t segments = 0;
  uint64_t crossings = 0;   // target crossings found (1D targets) or row crossings (fills)
  double mark_seconds = 0;  // finding crossings and marking the bitmap
  double list_seconds = 0;  // turning the bitmap into the sparse pixel list
  double seconds = 0;       // the whole call
};

struct RasterResult {
  int width = 0, height = 0;
  std::vector<Pixel> pixels;            // sorted by y, then x; each once
  std::vector<uint32_t> path_of_pixel;  // parallel to pixels, with options.path_index
  RasterStats stats;
};

// The gate for untrusted input: image size (fields "width", "height", and their product against
// options.max_image_pixels), every coordinate finite and within kMaxCoordinateOffset of the
// image, conic weights within [1 / kMaxConicWeight, kMaxConicWeight], stroke widths finite and in
// [0, kMaxStrokeWidth], contours chained, and the options. The message names the field:
// "paths[2].contours[0].segments[5].p[1].x: not finite". It does not check the memory budget
// (estimate_memory does). Thread-safe.
Status validate(const RasterInput& input, const RasterOptions& options);

// What rasterize(input, options) may allocate beyond the input itself, in bytes, by part.
struct RasterMemoryEstimate {
  uint64_t image = 0;    // the bitmap (width * height / 8), private bitmaps (at most 64 MiB in
                         // all), and with path_index a rank table (another width * height / 8)
  uint64_t pixels = 0;   // the result: 8 bytes per pixel (+ 4 with path_index) for at most
                         // min(width * height, the pixels each path can reach) pixels
  uint64_t working = 0;  // per worker thread: one band of a fill's crossings, a stroke's outline
                         // pieces, foam candidates; and the list of work items
  uint64_t total() const { return image + pixels + working; }
};

// A worst-case bound on rasterize's allocations for a validated input (call validate first),
// from the image size, the options and each path's bounding box, in O(segments) without
// allocating. The pixel bound of a path: filled and wide-stroked paths reach at most the pixels of
// their bounding box (grown by the stroke's reach); a centre line at most ~24 pixels per pixel of
// its box's clipped width plus height, and never more than its box. rasterize checks it against
// options.memory_budget before anything image-sized is allocated; a server can check it against
// its own per-job budget first. Thread-safe.
RasterMemoryEstimate estimate_memory(const RasterInput& input, const RasterOptions& options);

// Rasterizes `input` (validated here: throws Error(kInvalidArgument) with validate's message).
// Thread-safe; runs on its own oneTBB arena of options.threads threads; deterministic for any
// thread count. Memory: at most estimate_memory(input, options).total(); over
// options.memory_budget it throws Error(kResourceExhausted) naming memory_budget before
// allocating. Throws kCancelled / kDeadlineExceeded from the token.
RasterResult rasterize(const RasterInput& input, const RasterOptions& options);

}  // namespace topovox::raster2d
