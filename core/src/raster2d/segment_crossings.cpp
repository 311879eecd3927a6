// Path segments as polynomials, their points and tangents, and the exact side test.
#include "raster2d/segment_crossings.h"

#include "exact/expansion.h"

namespace topovox::raster2d::detail {

Curve make_curve(const Segment& s) {
  Curve c;
  c.p0 = s.p[0];
  c.p1 = s.end();
  const Point* p = s.p.data();
  auto set = [&](double(&X)[4], double(&Y)[4], auto coord) {
    switch (s.kind) {
      case SegmentKind::kLine:
        X[0] = coord(p[0]);
        X[1] = coord(p[1]) - coord(p[0]);
        break;
      case SegmentKind::kQuadratic:
        X[0] = coord(p[0]);
        X[1] = 2 * (coord(p[1]) - coord(p[0]));
        X[2] = coord(p[0]) - 2 * coord(p[1]) + coord(p[2]);
        break;
      case SegmentKind::kCubic:
        X[0] = coord(p[0]);
        X[1] = 3 * (coord(p[1]) - coord(p[0]));
        X[2] = 3 * (coord(p[0]) - 2 * coord(p[1]) + coord(p[2]));
        X[3] = coord(p[3]) - 3 * coord(p[2]) + 3 * coord(p[1]) - coord(p[0]);
        break;
      case SegmentKind::kConic: {
        const double w = s.weight;
        X[0] = coord(p[0]);
        X[1] = 2 * (w * coord(p[1]) - coord(p[0]));
        X[2] = coord(p[0]) - 2 * w * coord(p[1]) + coord(p[2]);
        break;
      }
    }
    (void)Y;
  };
  set(c.X, c.Y, [](const Point& q) { return q.x; });
  set(c.Y, c.X, [](const Point& q) { return q.y; });
  switch (s.kind) {
    case SegmentKind::kLine:
      c.degree = 1;
      c.straight = true;
      break;
    case SegmentKind::kQuadratic:
      c.degree = 2;
      break;
    case SegmentKind::kCubic:
      c.degree = 3;
      break;
    case SegmentKind::kConic:
      c.degree = 2;
      c.rational = s.weight != 1;
      if (c.rational) {
        c.W[0] = 1;
        c.W[1] = 2 * (s.weight - 1);
        c.W[2] = 2 - 2 * s.weight;
      }
      break;
  }
  // |dp/dt| of a Bezier is at most degree * its longest control leg; conics with weights below
  // 2 stay within a small multiple of that.
  const int legs = s.kind == SegmentKind::kLine ? 1 : s.kind == SegmentKind::kCubic ? 3 : 2;
  double leg = 0;
  for (int k = 0; k < legs; ++k)
    leg = std::max(leg, std::hypot(p[k + 1].x - p[k].x, p[k + 1].y - p[k].y));
  c.speed = legs * leg * (s.kind == SegmentKind::kConic ? 2 * std::max(1.0, s.weight) : 1.0);
  return c;
}

Point tangent_at(const Curve& c, double t) {
  const int d = c.degree;
  double tx = eval_derivative(c.X, d, t), ty = eval_derivative(c.Y, d, t);
  if (c.rational) {
    const double w = eval(c.W, d, t), dw = eval_derivative(c.W, d, t);
    tx = tx * w - eval(c.X, d, t) * dw;
    ty = ty * w - eval(c.Y, d, t) * dw;
  }
  if (tx == 0 && ty == 0) {
    // A cusp or coincident control points: the direction of motion nearby.
    const double h = 1e-6;
    const Point a = point_at(c, std::max(0.0, t - h)), b = point_at(c, std::min(1.0, t + h));
    tx = b.x - a.x;
    ty = b.y - a.y;
    if (tx == 0 && ty == 0) {
      tx = c.p1.x - c.p0.x;
      ty = c.p1.y - c.p0.y;
    }
  }
  return {tx, ty};
}

int side(double nx, double ny, Point p, double level) {
  const double r = nx * p.x + ny * p.y - level;
  const double bound = 4e-16 * (std::abs(nx * p.x) + std::abs(ny * p.y) + std::abs(level));
  if (r > bound) return 1;
  if (r < -bound) return -1;
  using topovox::detail::exact::Expansion;
  const Expansion e = Expansion(p.x) * nx + Expansion(p.y) * ny - Expansion(level);
  return e.sign();
}

int quadratic_roots_in_unit(double a, double b, double c, double out[2]) {
  int n = 0;
  auto push = [&](double t) {
    if (t > 0 && t < 1) out[n++] = t;
  };
  const double scale = std::max({std::abs(a), std::abs(b), std::abs(c)});
  if (scale == 0) return 0;
  if (std::abs(a) <= 1e-14 * scale) {
    if (b != 0) push(-c / b);
    return n;
  }
  const double disc = b * b - 4 * a * c;
  if (disc < 0) return 0;
  if (disc == 0) {
    push(-b / (2 * a));
    return n;
  }
  // The numerically stable pair: q = -(b + sign(b) sqrt(disc)) / 2, roots q / a and c / q.
  const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
  double r0 = q / a, r1 = q != 0 ? c / q : -b / a - r0;
  if (r0 > r1) std::swap(r0, r1);
  push(r0);
  if (r1 != r0) push(r1);
  return n;
}

}  // namespace topovox::raster2d::detail
