// Rasterize messages on the client's side: paths packed into a request, and the response stream
// read back into a RasterResult.
#include <algorithm>
#include <string>

#include "field_errors.h"
#include "segment_kinds.h"
#include "topovox/wire/raster.h"

namespace topovox::wire {

v1::RasterizeRequest raster_to_proto(const raster2d::RasterInput& input) {
  v1::RasterizeRequest r;
  r.set_width(input.width);
  r.set_height(input.height);
  for (const raster2d::Path& path : input.paths) {
    v1::Path2D* p = r.add_paths();
    p->set_name(path.name);
    for (const raster2d::Contour& c : path.contours) {
      p->add_contour_segments(uint32_t(c.segments.size()));
      p->add_contour_closed(c.closed);
      if (c.segments.empty()) continue;
      p->add_points(c.segments[0].p[0].x);
      p->add_points(c.segments[0].p[0].y);
      for (const raster2d::Segment& s : c.segments) {
        const SegmentKindRow& kind = segment_kind(s.kind);
        p->add_kinds(kind.wire);
        if (s.kind == raster2d::SegmentKind::kConic) p->add_conic_weights(s.weight);
        for (int k = 1; k <= kind.points; ++k) {
          p->add_points(s.p[size_t(k)].x);
          p->add_points(s.p[size_t(k)].y);
        }
      }
    }
    p->set_fill(path.fill);
    p->set_fill_rule(path.fill_rule == raster2d::FillRule::kEvenOdd ? v1::FILL_RULE_EVENODD
                                                                    : v1::FILL_RULE_NONZERO);
    p->set_stroke(path.stroke);
    p->set_stroke_width(path.stroke_width);
    p->set_cap(v1::LineCap2D(int(path.cap)));
  }
  return r;
}

size_t pixels_per_chunk(size_t max_chunk_bytes, bool path_index) {
  return std::max<size_t>(1, max_chunk_bytes / (path_index ? 15 : 10));
}

RasterizeStreamReader::RasterizeStreamReader(const v1::RasterizeRequest& request)
    : path_index_(request.options().path_index()), paths_(size_t(request.paths_size())) {
  result_.width = request.width();
  result_.height = request.height();
}

Status RasterizeStreamReader::fail(const std::string& what) {
  if (error_.ok()) error_ = invalid(what);
  return error_;
}

Status RasterizeStreamReader::add(const v1::RasterizeResponse& message) {
  if (!error_.ok()) return error_;
  if (got_summary_) return fail("a message after the summary");
  if (message.has_header()) {
    if (got_header_) return fail("a second header");
    got_header_ = true;
    header_ = message.header();
    if (header_.width() != result_.width || header_.height() != result_.height)
      return fail("a header whose size differs from the request's");
    if (header_.path_index() != path_index_)
      return fail("a header whose path_index differs from the request's");
    return Status::Ok();
  }
  if (!got_header_) return fail("a message before the header");
  if (message.has_chunk()) return add_chunk(message.chunk());
  if (message.has_summary()) {
    got_summary_ = true;
    summary_ = message.summary();
    result_.stats.segments = summary_.segments();
    result_.stats.crossings = summary_.crossings();
    result_.stats.seconds = summary_.engine_seconds();
    if (summary_.pixels() != result_.pixels.size())
      return fail("a summary whose pixel count differs from the pixels sent");
  }
  return Status::Ok();
}

Status RasterizeStreamReader::add_chunk(const v1::PixelChunk& c) {
  ++chunks_;
  const size_t n = size_t(c.xy_size()) / 2;
  largest_chunk_pixels_ = std::max(largest_chunk_pixels_, n);
  if (c.xy_size() % 2 != 0) return fail("a chunk with an odd number of xy values");
  if (size_t(c.path_index_size()) != (path_index_ ? n : 0))
    return fail("a chunk whose path_index count differs from its pixels");
  for (size_t i = 0; i < n; ++i) {
    const raster2d::Pixel px{c.xy(int(2 * i)), c.xy(int(2 * i + 1))};
    if (px.x < 0 || px.y < 0 || px.x >= result_.width || px.y >= result_.height)
      return fail("a pixel outside the image");
    result_.pixels.push_back(px);
  }
  for (uint32_t p : c.path_index()) {
    if (p >= paths_) return fail("a path index out of range");
    result_.path_of_pixel.push_back(p);
  }
  return Status::Ok();
}

Status RasterizeStreamReader::finish() {
  if (!error_.ok()) return error_;
  if (!got_summary_) return fail("the stream ended without a summary");
  return Status::Ok();
}

}  // namespace topovox::wire
