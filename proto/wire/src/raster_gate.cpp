// The Rasterize request gate: packed paths checked field by field into raster2d input.
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "field_errors.h"
#include "segment_kinds.h"
#include "topovox/wire/client_text.h"
#include "topovox/wire/raster.h"

namespace topovox::wire {

namespace {

// The counts, enum values and numbers of a packed path (everything its contours are built from).
Status check_path(const v1::Path2D& p, const std::string& where) {
  if (p.contour_segments_size() == 0) return invalid(where + ".contour_segments: has no contours");
  if (p.contour_closed_size() != 0 && p.contour_closed_size() != p.contour_segments_size())
    return invalid(where + ".contour_closed: has " + std::to_string(p.contour_closed_size()) +
                   " values for " + std::to_string(p.contour_segments_size()) +
                   " contours (give one per contour or none)");
  uint64_t segments = 0;
  for (int c = 0; c < p.contour_segments_size(); ++c) {
    if (p.contour_segments(c) == 0)
      return invalid(where + ".contour_segments[" + std::to_string(c) + "] = 0 (a contour needs " +
                     "at least one segment)");
    segments += p.contour_segments(c);
  }
  if (segments != uint64_t(p.kinds_size()))
    return invalid(where + ".kinds: has " + std::to_string(p.kinds_size()) +
                   " values, contour_segments add up to " + std::to_string(segments));
  uint64_t points = uint64_t(p.contour_segments_size()), conics = 0;
  for (int k = 0; k < p.kinds_size(); ++k) {
    const SegmentKindRow* kind = segment_kind(p.kinds(k));
    if (!kind)
      return invalid(where + ".kinds[" + std::to_string(k) + "] = " + std::to_string(p.kinds(k)) +
                     " is not a known segment kind");
    points += uint64_t(kind->points);
    if (p.kinds(k) == v1::SEGMENT_KIND_CONIC) ++conics;
  }
  if (uint64_t(p.points_size()) != 2 * points)
    return invalid(where + ".points: has " + std::to_string(p.points_size()) + " values, the " +
                   "contours and segment kinds need " + std::to_string(2 * points) +
                   " (x, y per point)");
  if (uint64_t(p.conic_weights_size()) != conics)
    return invalid(where + ".conic_weights: has " + std::to_string(p.conic_weights_size()) +
                   " values for " + std::to_string(conics) + " conic segments");
  for (int k = 0; k < p.points_size(); ++k)
    if (!std::isfinite(p.points(k)))
      return invalid(where + ".points[" + std::to_string(k) + "] is not finite");
  for (int k = 0; k < p.conic_weights_size(); ++k)
    if (!std::isfinite(p.conic_weights(k)) || !(p.conic_weights(k) > 0))
      return invalid(where + ".conic_weights[" + std::to_string(k) +
                     "] = " + std::to_string(p.conic_weights(k)) + " must be finite and > 0");
  if (p.fill_rule() != v1::FILL_RULE_NONZERO && p.fill_rule() != v1::FILL_RULE_EVENODD)
    return invalid(where + ".fill_rule = " + std::to_string(p.fill_rule()) +
                   " is not a known fill rule");
  if (p.cap() < v1::LINE_CAP_BUTT || p.cap() > v1::LINE_CAP_SQUARE)
    return invalid(where + ".cap = " + std::to_string(p.cap()) + " is not a known line cap");
  if (!std::isfinite(p.stroke_width()) || p.stroke_width() < 0)
    return invalid(where + ".stroke_width = " + std::to_string(p.stroke_width()) +
                   " must be finite and >= 0");
  return Status::Ok();
}

// The contours of a path that passed check_path: each starts at its first point, and every
// segment at the previous one's end.
std::vector<raster2d::Contour> contours_from_proto(const v1::Path2D& p) {
  int at = 0, kind = 0, weight = 0;
  auto next = [&] {
    const raster2d::Point q{p.points(at), p.points(at + 1)};
    at += 2;
    return q;
  };
  std::vector<raster2d::Contour> contours(size_t(p.contour_segments_size()));
  for (int c = 0; c < p.contour_segments_size(); ++c) {
    raster2d::Contour& contour = contours[size_t(c)];
    contour.closed = p.contour_closed_size() != 0 && p.contour_closed(c);
    raster2d::Point current = next();
    contour.segments.resize(p.contour_segments(c));
    for (raster2d::Segment& seg : contour.segments) {
      const SegmentKindRow& k = *segment_kind(p.kinds(kind++));
      seg.kind = k.core;
      seg.p[0] = current;
      for (int i = 1; i <= k.points; ++i) seg.p[size_t(i)] = next();
      if (k.core == raster2d::SegmentKind::kConic) seg.weight = p.conic_weights(weight++);
      current = seg.end();
    }
  }
  return contours;
}

Status path_from_proto(const v1::Path2D& p, const std::string& where, raster2d::Path* out) {
  if (Status s = check_path(p, where); !s.ok()) return s;
  raster2d::Path path;
  path.name = p.name().empty() ? where : printable(p.name());  // for messages: escaped and cut
  path.fill = p.fill();
  path.fill_rule = p.fill_rule() == v1::FILL_RULE_EVENODD ? raster2d::FillRule::kEvenOdd
                                                          : raster2d::FillRule::kNonZero;
  path.stroke = p.has_stroke() ? p.stroke() : true;
  path.stroke_width = p.stroke_width();
  path.cap = raster2d::LineCap(int(p.cap()));
  path.contours = contours_from_proto(p);
  *out = std::move(path);
  return Status::Ok();
}

}  // namespace

Status raster_from_proto(const v1::RasterizeRequest& request, const RasterLimits& limits,
                         RasterJob* out) {
  // Sizes first: nothing image-sized (nor any path) is touched before these pass.
  const int64_t w = request.width(), h = request.height();
  for (auto [v, name] : {std::pair{w, "width"}, std::pair{h, "height"}})
    if (v < 1 || v > raster2d::kMaxRasterSide)
      return invalid(std::string(name) + " = " + std::to_string(v) + " must be in [1, " +
                     std::to_string(raster2d::kMaxRasterSide) + "]");
  if (uint64_t(w) * uint64_t(h) > limits.max_pixels)
    return {StatusCode::kResourceExhausted,
            "width * height = " + std::to_string(w) + " * " + std::to_string(h) + " = " +
                std::to_string(uint64_t(w) * uint64_t(h)) +
                " pixels exceed the server's limit of " + std::to_string(limits.max_pixels) +
                " (--max-raster-pixels)"};
  if (request.paths_size() == 0) return invalid("paths: no paths to rasterize");
  uint64_t segments = 0;
  for (const v1::Path2D& p : request.paths()) segments += uint64_t(p.kinds_size());
  if (segments > limits.max_segments)
    return {StatusCode::kResourceExhausted,
            "paths: " + std::to_string(segments) + " segments exceed the server's limit of " +
                std::to_string(limits.max_segments) + " (--max-raster-segments)"};
  RasterJob job;
  const std::string target = request.target().empty() ? "crosshair-2d" : request.target();
  const auto t = raster2d::parse_target2d(target);
  if (!t) {
    std::string names;
    for (const raster2d::Target2DInfo& i : raster2d::target2d_catalogue())
      names += (names.empty() ? "" : ", ") + std::string(i.name);
    return invalid("target: unknown 2D target " + echoed(target) + " (one of " + names + ")");
  }
  job.options.target = *t;
  job.options.threads = limits.threads;
  job.options.max_image_pixels = limits.max_pixels;
  job.options.max_segments = limits.max_segments;
  job.options.memory_budget = limits.memory_budget;
  job.options.path_index = request.options().path_index();
  if (request.options().has_seed()) job.options.foam_seed = request.options().seed();
  job.max_chunk_bytes = request.options().max_chunk_bytes();
  job.input.width = int(w);
  job.input.height = int(h);
  job.input.paths.resize(size_t(request.paths_size()));
  for (int i = 0; i < request.paths_size(); ++i)
    if (Status s = path_from_proto(request.paths(i), field("paths", size_t(i)),
                                   &job.input.paths[size_t(i)]);
        !s.ok())
      return s;
  if (Status s = raster2d::validate(job.input, job.options); !s.ok()) return s;
  *out = std::move(job);
  return Status::Ok();
}

}  // namespace topovox::wire
