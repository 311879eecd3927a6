// Points of a 2D path segment by de Casteljau (and the rational form for conics), for the
// rasterizer's tests: an evaluation written apart from the library's power-basis curves.
#pragma once

#include "topovox/raster2d.h"

namespace topovox::test {

inline raster2d::Point lerp(raster2d::Point a, raster2d::Point b, double t) {
  return {a.x + (b.x - a.x) * t, a.y + (b.y - a.y) * t};
}

inline raster2d::Point segment_point(const raster2d::Segment& s, double t) {
  using raster2d::SegmentKind;
  switch (s.kind) {
    case SegmentKind::kLine:
      return lerp(s.p[0], s.p[1], t);
    case SegmentKind::kQuadratic:
      return lerp(lerp(s.p[0], s.p[1], t), lerp(s.p[1], s.p[2], t), t);
    case SegmentKind::kCubic: {
      const raster2d::Point a = lerp(s.p[0], s.p[1], t), b = lerp(s.p[1], s.p[2], t),
                            c = lerp(s.p[2], s.p[3], t);
      return lerp(lerp(a, b, t), lerp(b, c, t), t);
    }
    case SegmentKind::kConic: {
      const double w0 = (1 - t) * (1 - t), w1 = 2 * s.weight * t * (1 - t), w2 = t * t;
      const double w = w0 + w1 + w2;
      return {(w0 * s.p[0].x + w1 * s.p[1].x + w2 * s.p[2].x) / w,
              (w0 * s.p[0].y + w1 * s.p[1].y + w2 * s.p[2].y) / w};
    }
  }
  return s.p[0];
}

}  // namespace topovox::test
