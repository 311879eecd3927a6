// Building paths (lines, Beziers, arcs as exact conics), affine transforms, the 2D target
// catalogue and the validation gate for untrusted input.
#include <charconv>
#include <cmath>
#include <numbers>
#include <string>

#include "topovox/raster2d.h"

namespace topovox::raster2d {

Point Segment::end() const {
  switch (kind) {
    case SegmentKind::kLine:
      return p[1];
    case SegmentKind::kQuadratic:
    case SegmentKind::kConic:
      return p[2];
    case SegmentKind::kCubic:
      return p[3];
  }
  return p[1];
}

namespace {

Contour& current(Path& path) {
  if (path.contours.empty()) path.contours.emplace_back();
  return path.contours.back();
}

// The current point of the last contour (its start pending in `pending_start` when it has no
// segment yet).
struct Cursor {
  bool valid = false;
  Point p;
};

Cursor cursor(const Path& path) {
  if (path.contours.empty() || path.contours.back().segments.empty()) return {};
  return {true, path.contours.back().segments.back().end()};
}

// Start points of contours that have no segment yet: kept as a zero-length line, removed when
// the first real segment is appended.
void append(Path& path, Segment s) {
  Contour& c = current(path);
  if (c.segments.size() == 1 && c.segments[0].kind == SegmentKind::kLine &&
      c.segments[0].p[0].x == c.segments[0].p[1].x &&
      c.segments[0].p[0].y == c.segments[0].p[1].y && c.segments[0].weight == 0) {
    s.p[0] = c.segments[0].p[0];
    c.segments.clear();
  } else if (!c.segments.empty()) {
    s.p[0] = c.segments.back().end();
  }
  c.segments.push_back(s);
}

}  // namespace

void move_to(Path& path, Point p) {
  Contour& last = current(path);
  if (!last.segments.empty()) path.contours.emplace_back();
  // A marker segment (weight 0) holding the start point until the first real segment.
  Segment marker;
  marker.kind = SegmentKind::kLine;
  marker.p[0] = marker.p[1] = p;
  marker.weight = 0;
  path.contours.back().segments.push_back(marker);
}

void line_to(Path& path, Point p) {
  Segment s;
  s.kind = SegmentKind::kLine;
  s.p[1] = p;
  append(path, s);
}

void quad_to(Path& path, Point c, Point p) {
  Segment s;
  s.kind = SegmentKind::kQuadratic;
  s.p[1] = c;
  s.p[2] = p;
  append(path, s);
}

void cubic_to(Path& path, Point c1, Point c2, Point p) {
  Segment s;
  s.kind = SegmentKind::kCubic;
  s.p[1] = c1;
  s.p[2] = c2;
  s.p[3] = p;
  append(path, s);
}

namespace {

void arc_pieces(Path& path, Point c, double rx, double ry, double rotation, double theta0,
                double dtheta, const Point* exact_end) {
  const double cr = std::cos(rotation), sr = std::sin(rotation);
  auto map = [&](double u, double v) {
    return Point{c.x + cr * rx * u - sr * ry * v, c.y + sr * rx * u + cr * ry * v};
  };
  const Point start = map(std::cos(theta0), std::sin(theta0));
  const Cursor at = cursor(path);
  bool pending_marker = !path.contours.empty() && path.contours.back().segments.size() == 1 &&
                        path.contours.back().segments[0].weight == 0;
  if (!at.valid && !pending_marker) {
    move_to(path, start);
  } else {
    const Point from = at.valid ? at.p : path.contours.back().segments[0].p[0];
    const double gap = std::hypot(from.x - start.x, from.y - start.y);
    if (gap > 1e-9 * std::max(1.0, std::max(rx, ry))) line_to(path, start);
  }
  // Quarter turns, at most 4 * kMaxArcTurns from arc_to; from svg_arc_to a non-finite sweep
  // (from non-finite radii or points, which validate refuses) gives one piece.
  const double quarters = std::abs(dtheta) / (0.5 * std::numbers::pi);
  const int pieces =
      quarters <= 4.0 * kMaxArcTurns ? std::max(1, int(std::ceil(quarters - 1e-12))) : 1;
  const double step = dtheta / pieces;
  for (int i = 0; i < pieces; ++i) {
    const double a = theta0 + step * i, b = theta0 + step * (i + 1), m = 0.5 * (a + b);
    const double w = std::cos(0.5 * step);
    Segment s;
    s.kind = SegmentKind::kConic;
    s.weight = w;
    s.p[1] = map(std::cos(m) / w, std::sin(m) / w);
    s.p[2] = (i + 1 == pieces && exact_end) ? *exact_end : map(std::cos(b), std::sin(b));
    append(path, s);
  }
}

}  // namespace

void arc_to(Path& path, Point c, double rx, double ry, double rotation, double theta0,
            double dtheta) {
  // The conic count comes from dtheta: an unbounded sweep would be an unbounded allocation (and
  // an overflowing count).
  if (!std::isfinite(theta0) || !std::isfinite(dtheta) ||
      std::abs(dtheta) > kMaxArcTurns * 2 * std::numbers::pi)
    throw Error(StatusCode::kInvalidArgument,
                "arc_to: theta0 and dtheta must be finite and |dtheta| at most " +
                    std::to_string(kMaxArcTurns) + " turns");
  arc_pieces(path, c, rx, ry, rotation, theta0, dtheta, nullptr);
}

void svg_arc_to(Path& path, double rx, double ry, double rotation_deg, bool large_arc, bool sweep,
                Point p) {
  const Cursor at = cursor(path);
  Point from;
  if (at.valid)
    from = at.p;
  else if (!path.contours.empty() && !path.contours.back().segments.empty())
    from = path.contours.back().segments[0].p[0];
  rx = std::abs(rx);
  ry = std::abs(ry);
  if ((from.x == p.x && from.y == p.y)) return;  // SVG: an arc to the current point is omitted
  if (rx == 0 || ry == 0) {
    line_to(path, p);
    return;
  }
  const double phi = rotation_deg * std::numbers::pi / 180, cp = std::cos(phi), sp = std::sin(phi);
  const double hx = 0.5 * (from.x - p.x), hy = 0.5 * (from.y - p.y);
  const double x1 = cp * hx + sp * hy, y1 = -sp * hx + cp * hy;
  const double lambda = (x1 * x1) / (rx * rx) + (y1 * y1) / (ry * ry);
  if (lambda > 1) {
    rx *= std::sqrt(lambda);
    ry *= std::sqrt(lambda);
  }
  const double num = rx * rx * ry * ry - rx * rx * y1 * y1 - ry * ry * x1 * x1;
  const double den = rx * rx * y1 * y1 + ry * ry * x1 * x1;
  double coef = den > 0 ? std::sqrt(std::max(0.0, num / den)) : 0;
  if (large_arc == sweep) coef = -coef;
  const double cx1 = coef * rx * y1 / ry, cy1 = -coef * ry * x1 / rx;
  const Point centre{cp * cx1 - sp * cy1 + 0.5 * (from.x + p.x),
                     sp * cx1 + cp * cy1 + 0.5 * (from.y + p.y)};
  auto angle = [](double ux, double uy, double vx, double vy) {
    return std::atan2(ux * vy - uy * vx, ux * vx + uy * vy);
  };
  const double ux = (x1 - cx1) / rx, uy = (y1 - cy1) / ry;
  const double vx = (-x1 - cx1) / rx, vy = (-y1 - cy1) / ry;
  const double theta0 = angle(1, 0, ux, uy);
  double dtheta = angle(ux, uy, vx, vy);
  if (!sweep && dtheta > 0) dtheta -= 2 * std::numbers::pi;
  if (sweep && dtheta < 0) dtheta += 2 * std::numbers::pi;
  arc_pieces(path, centre, rx, ry, phi, theta0, dtheta, &p);
}

void close_contour(Path& path) {
  if (path.contours.empty()) return;
  Contour& c = path.contours.back();
  if (c.segments.empty()) return;
  const Point start = c.segments[0].p[0], end = c.segments.back().end();
  if (c.segments.size() == 1 && c.segments[0].weight == 0) {
    c.segments.clear();  // a lone move: nothing to close
    return;
  }
  if (start.x != end.x || start.y != end.y) line_to(path, start);
  c.closed = true;
}

void transform(Path& path, const std::array<double, 6>& m) {
  for (Contour& c : path.contours)
    for (Segment& s : c.segments)
      for (Point& q : s.p) q = {m[0] * q.x + m[2] * q.y + m[4], m[1] * q.x + m[3] * q.y + m[5]};
  path.stroke_width *= std::sqrt(std::abs(m[0] * m[3] - m[1] * m[2]));
}

const std::vector<Target2DInfo>& target2d_catalogue() {
  static const std::vector<Target2DInfo> catalogue = {
      {Target2D::kCrossDiagonal, "cross-diagonal", "4-connected, 8-separating", 4, 8},
      {Target2D::kCrosshair, "crosshair-2d", "8-connected, 4-separating, thin, 4-tunnel-free", 8,
       4},
      {Target2D::kDiamond, "diamond", "8-connected, 4-separating, thin", 8, 4},
      {Target2D::kSquare, "square", "4-connected, 8-separating, ignores input inside one pixel", 4,
       8},
      {Target2D::kSingleDiagonal, "single-diagonal-2d", "8-connected, 4-separating", 8, 4},
      {Target2D::kFoam, "foam-2d", "8-connected, 4-separating (seeded random)", 8, 4},
      {Target2D::kTunnelFree8, "tunnel-free-8", "8-tunnel-free, 4-connected, 8-separating", 4, 8},
      {Target2D::kCenter, "center", "fill: pixel centres inside (non-zero or even-odd)", 0, 0},
  };
  return catalogue;
}

const Target2DInfo& target2d_info(Target2D target) {
  for (const Target2DInfo& t : target2d_catalogue())
    if (t.target == target) return t;
  return target2d_catalogue()[1];
}

std::optional<Target2D> parse_target2d(std::string_view name) {
  for (const Target2DInfo& t : target2d_catalogue())
    if (t.name == name) return t.target;
  if (name == "crosshair") return Target2D::kCrosshair;
  return std::nullopt;
}

namespace {

Status invalid(const std::string& field, const std::string& what) {
  return {StatusCode::kInvalidArgument, field + ": " + what};
}

// A double for a message, in its shortest round-trip form ("1e+300", "16777216").
std::string number(double v) {
  char buf[32];
  return std::string(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
}

}  // namespace

Status validate(const RasterInput& input, const RasterOptions& options) {
  if (input.width < 1 || input.width > kMaxRasterSide)
    return invalid("width", std::to_string(input.width) + " is outside [1, " +
                                std::to_string(kMaxRasterSide) + "]");
  if (input.height < 1 || input.height > kMaxRasterSide)
    return invalid("height", std::to_string(input.height) + " is outside [1, " +
                                 std::to_string(kMaxRasterSide) + "]");
  const uint64_t pixels = uint64_t(input.width) * uint64_t(input.height);
  if (pixels > options.max_image_pixels)
    return {StatusCode::kResourceExhausted, "width * height: " + std::to_string(pixels) +
                                                " pixels is over the limit of " +
                                                std::to_string(options.max_image_pixels)};
  if (options.threads < 0 || options.threads > 4096)
    return invalid("threads", std::to_string(options.threads) + " is outside [0, 4096]");
  const double limit = kMaxCoordinateOffset + std::max(input.width, input.height);
  uint64_t segments = 0;
  // Field names are built only for the message of a failure: validation is on every call's path.
  auto pf = [](size_t pi) { return "paths[" + std::to_string(pi) + "]"; };
  auto cf = [&](size_t pi, size_t ci) { return pf(pi) + ".contours[" + std::to_string(ci) + "]"; };
  auto sf = [&](size_t pi, size_t ci, size_t si) {
    return cf(pi, ci) + ".segments[" + std::to_string(si) + "]";
  };
  for (size_t pi = 0; pi < input.paths.size(); ++pi) {
    const Path& path = input.paths[pi];
    if (!std::isfinite(path.stroke_width) || path.stroke_width < 0)
      return invalid(pf(pi) + ".stroke_width", "must be finite and >= 0");
    if (path.stroke_width > kMaxStrokeWidth)
      return invalid(pf(pi) + ".stroke_width",
                     number(path.stroke_width) + " is over " + number(kMaxStrokeWidth) + " pixels");
    for (size_t ci = 0; ci < path.contours.size(); ++ci) {
      const Contour& c = path.contours[ci];
      segments += c.segments.size();
      if (segments > options.max_segments)
        return {StatusCode::kResourceExhausted,
                "paths: more than " + std::to_string(options.max_segments) + " segments"};
      for (size_t si = 0; si < c.segments.size(); ++si) {
        const Segment& s = c.segments[si];
        if (int(s.kind) > int(SegmentKind::kConic))
          return invalid(sf(pi, ci, si) + ".kind", "unknown kind");
        const int n = s.kind == SegmentKind::kLine ? 2 : s.kind == SegmentKind::kCubic ? 4 : 3;
        for (int k = 0; k < n; ++k) {
          const Point q = s.p[size_t(k)];
          if (std::isfinite(q.x) && std::isfinite(q.y) && std::abs(q.x) <= limit &&
              std::abs(q.y) <= limit)
            continue;
          const std::string qf = sf(pi, ci, si) + ".p[" + std::to_string(k) + "]";
          if (!std::isfinite(q.x)) return invalid(qf + ".x", "not finite");
          if (!std::isfinite(q.y)) return invalid(qf + ".y", "not finite");
          return invalid(qf, "coordinates beyond 2^24 pixels of the image");
        }
        if (s.kind == SegmentKind::kConic &&
            !(s.weight >= 1 / kMaxConicWeight && s.weight <= kMaxConicWeight))
          return invalid(sf(pi, ci, si) + ".weight", number(s.weight) + " is outside [1/" +
                                                         number(kMaxConicWeight) + ", " +
                                                         number(kMaxConicWeight) + "]");
        if (si > 0) {
          const Point a = c.segments[si - 1].end(), b = s.p[0];
          if (a.x != b.x || a.y != b.y)
            return invalid(sf(pi, ci, si) + ".p[0]",
                           "does not start where the previous segment ends");
        }
      }
    }
  }
  return Status::Ok();
}

}  // namespace topovox::raster2d
