// Analytic primitives: closed-form line crossings (quadrics and the torus's quartic) in the
// primitive's local frame, every crossing reported; conservative box tests from lower bounds of
// the distance to the surface; their validation gate.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "topovox/scene.h"

namespace topovox {

bool detail_quadric(const Primitive& p, double Q[9], double t[3]);

namespace {

constexpr const char* kKindNames[] = {"sphere", "ellipsoid", "box",   "cylinder",
                                      "cone",   "capsule",   "torus", "disc"};
constexpr int kKinds = int(sizeof kKindNames / sizeof kKindNames[0]);
static_assert(kKinds == int(Analytic::Kind::kDisc) + 1, "a name for every analytic kind");

double dot(const Vec3d& a, const Vec3d& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
double norm(const Vec3d& a) {
  return std::sqrt(dot(a, a));
}

// The 3x3 inverse of the transform's linear part, or false when it is (nearly) singular.
bool invert(const Affine& a, double inv[9], double& det) {
  const double* m = a.m.data();
  const double c00 = m[5] * m[10] - m[6] * m[9], c01 = m[6] * m[8] - m[4] * m[10],
               c02 = m[4] * m[9] - m[5] * m[8];
  det = m[0] * c00 + m[1] * c01 + m[2] * c02;
  double scale = 0;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) scale = std::max(scale, std::fabs(m[4 * r + c]));
  if (!std::isfinite(det) || std::fabs(det) <= 1e-12 * scale * scale * scale) return false;
  const double id = 1 / det;
  inv[0] = c00 * id;
  inv[1] = (m[2] * m[9] - m[1] * m[10]) * id;
  inv[2] = (m[1] * m[6] - m[2] * m[5]) * id;
  inv[3] = c01 * id;
  inv[4] = (m[0] * m[10] - m[2] * m[8]) * id;
  inv[5] = (m[2] * m[4] - m[0] * m[6]) * id;
  inv[6] = c02 * id;
  inv[7] = (m[1] * m[8] - m[0] * m[9]) * id;
  inv[8] = (m[0] * m[5] - m[1] * m[4]) * id;
  return true;
}

// Real roots in [lo, hi] of c[0] + c[1] t + ... + c[n] t^n (n <= 4), ascending, each simple
// root once; a root of even multiplicity (a tangent) is not reported. The polynomial is
// monotone between consecutive roots of its derivative, so each sign change there brackets
// exactly one root, found by bisection to full precision.
int poly_roots(const double* c, int n, double lo, double hi, double* out) {
  while (n > 0 && c[n] == 0) --n;
  if (n == 0) return 0;
  if (n == 1) {
    const double t = -c[0] / c[1];
    if (t >= lo && t <= hi) {
      out[0] = t;
      return 1;
    }
    return 0;
  }
  auto eval = [&](double t) {
    double v = c[n];
    for (int i = n - 1; i >= 0; --i) v = v * t + c[i];
    return v;
  };
  double dc[4];
  for (int i = 1; i <= n; ++i) dc[i - 1] = double(i) * c[i];
  double crit[4];
  const int nc = poly_roots(dc, n - 1, lo, hi, crit);
  double ends[6];
  int ne = 0;
  ends[ne++] = lo;
  for (int i = 0; i < nc; ++i) ends[ne++] = crit[i];
  ends[ne++] = hi;
  int count = 0;
  for (int i = 0; i + 1 < ne; ++i) {
    double a = ends[i], b = ends[i + 1];
    double fa = eval(a);
    const double fb = eval(b);
    if (i == 0 && fa == 0) {  // a root exactly at lo
      out[count++] = a;
      continue;
    }
    if (i + 2 == ne && fb == 0) {  // ... or at hi
      out[count++] = b;
      continue;
    }
    if (fa == 0 || fb == 0) continue;  // zero at a critical point: a tangent (double root)
    if ((fa < 0) == (fb < 0)) continue;
    for (int it = 0; it < 200 && b - a > 0; ++it) {
      const double mid = 0.5 * (a + b);
      if (mid <= a || mid >= b) break;
      const double fm = eval(mid);
      if (fm == 0) {
        a = b = mid;
        break;
      }
      if ((fm < 0) == (fa < 0))
        a = mid, fa = fm;
      else
        b = mid;
    }
    out[count++] = 0.5 * (a + b);
  }
  return count;
}

// Roots of a t^2 + b t + c in [lo, hi]; none when the discriminant is not positive (a tangent).
int quadratic_roots(double a, double b, double c, double lo, double hi, double out[2]) {
  if (a == 0) {
    if (b == 0) return 0;
    const double t = -c / b;
    if (t < lo || t > hi) return 0;
    out[0] = t;
    return 1;
  }
  const double disc = b * b - 4 * a * c;
  if (!(disc > 0)) return 0;
  const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
  double r[2] = {q / a, c / q};
  if (r[0] > r[1]) std::swap(r[0], r[1]);
  int n = 0;
  for (double t : r)
    if (t >= lo && t <= hi) out[n++] = t;
  return n;
}

class AnalyticPrimitive final : public Primitive {
 public:
  explicit AnalyticPrimitive(const Analytic& s) : s_(s) {
    double det;
    invert(s.transform, inv_, det);
    // The inverse's largest stretch (spectral norm): power iteration on inv^T inv, from a start
    // with a component along every axis; the Frobenius norm caps it.
    double frob = 0;
    for (double v : inv_) frob += v * v;
    frob = std::sqrt(frob);
    Vec3d x{1, 0.7548776662, 0.5698402910};
    double lambda = 0;
    for (int it = 0; it < 64; ++it) {
      const Vec3d y = to_local_linear(x);
      const Vec3d z = to_world_normal(y);  // inv^T y
      const double nz = norm(z);
      if (!(nz > 0)) break;
      lambda = nz / norm(x);
      x = {z.x / nz, z.y / nz, z.z / nz};
    }
    inv_norm_ = std::min(frob, std::sqrt(lambda) * (1 + 1e-6));
    // Bounds: the local box of the shape through the transform (its eight corners).
    const Vec3d h = local_half_extents();
    for (int i = 0; i < 8; ++i) {
      const Vec3d p{(i & 1) ? h.x : -h.x, (i & 2) ? h.y : -h.y, (i & 4) ? h.z : -h.z};
      bounds_.extend(s.transform.apply(p));
    }
  }

  Box3d bounds() const override { return bounds_; }
  bool closed() const override { return s_.kind != Analytic::Kind::kDisc; }
  const Analytic& spec() const { return s_; }
  const double* inverse() const { return inv_; }

  void intersect(const Vec3d& o, const Vec3d& d, double tmin, double tmax,
                 LineHits& hits) const override {
    LocalLine l{to_local(o), to_local_linear(d), 0, 0, 0};
    // Re-centre the line at its point closest to the local origin: the polynomials are then
    // well conditioned whatever the distance of o.
    const double dd = dot(l.d, l.d);
    if (!(dd > 0)) return;
    l.t0 = -dot(l.o, l.d) / dd;
    l.o = {l.o.x + l.t0 * l.d.x, l.o.y + l.t0 * l.d.y, l.o.z + l.t0 * l.d.z};
    l.lo = tmin - l.t0, l.hi = tmax - l.t0;
    switch (s_.kind) {
      case Analytic::Kind::kSphere:
      case Analytic::Kind::kEllipsoid:
        return quadric(l, hits);
      case Analytic::Kind::kBox:
        return box(l, hits);
      case Analytic::Kind::kCylinder:
      case Analytic::Kind::kCapsule:
        return cylinder_or_capsule(l, hits);
      case Analytic::Kind::kCone:
        return cone(l, hits);
      case Analytic::Kind::kDisc:
        return disc(l, hits);
      case Analytic::Kind::kTorus:
        return torus(l, hits);
    }
  }

  bool may_meet(const Box3d& box) const override {
    if (box.hi.x < bounds_.lo.x || box.lo.x > bounds_.hi.x || box.hi.y < bounds_.lo.y ||
        box.lo.y > bounds_.hi.y || box.hi.z < bounds_.lo.z || box.lo.z > bounds_.hi.z)
      return false;
    const Vec3d c{0.5 * (box.lo.x + box.hi.x), 0.5 * (box.lo.y + box.hi.y),
                  0.5 * (box.lo.z + box.hi.z)};
    const Vec3d e{0.5 * (box.hi.x - box.lo.x), 0.5 * (box.hi.y - box.lo.y),
                  0.5 * (box.hi.z - box.lo.z)};
    // Every point of the box is within |e| of c in world units, so within inv_norm_ * |e| in
    // local units (the Frobenius norm bounds the inverse's stretch).
    const double reach = inv_norm_ * norm(e) * (1 + 1e-9) + 1e-12 * (1 + norm(c));
    return distance_lower_bound(to_local(c)) <= reach;
  }

 private:
  // A line in the local frame, re-centred at its point closest to the local origin: parameter
  // s = t - t0, over [lo, hi].
  struct LocalLine {
    Vec3d o, d;
    double lo, hi, t0;
    Vec3d at(double s) const { return {o.x + s * d.x, o.y + s * d.y, o.z + s * d.z}; }
  };
  void report(const LocalLine& l, LineHits& hits, double s, const Vec3d& local_normal) const {
    hits.hit(s + l.t0, to_world_normal(local_normal));
  }

  // Spheres and ellipsoids: a quadratic in the line parameter.
  void quadric(const LocalLine& l, LineHits& hits) const {
    double r[4];  // the roots
    const Vec3d k =
        s_.kind == Analytic::Kind::kSphere ? Vec3d{s_.a, s_.a, s_.a} : Vec3d{s_.a, s_.b, s_.c};
    const Vec3d os{l.o.x / k.x, l.o.y / k.y, l.o.z / k.z},
        ds{l.d.x / k.x, l.d.y / k.y, l.d.z / k.z};
    const int n = quadratic_roots(dot(ds, ds), 2 * dot(os, ds), dot(os, os) - 1, l.lo, l.hi, r);
    for (int i = 0; i < n; ++i) {
      const Vec3d p = l.at(r[i]);
      report(l, hits, r[i], {p.x / (k.x * k.x), p.y / (k.y * k.y), p.z / (k.z * k.z)});
    }
  }

  // Boxes: the slab intersection, entering and leaving crossings.
  void box(const LocalLine& l, LineHits& hits) const {
    const double h[3] = {s_.a, s_.b, s_.c};
    double enter = -1e300, leave = 1e300;
    int ea = -1, la = -1;
    for (int i = 0; i < 3; ++i) {
      if (l.d[i] == 0) {
        if (!(std::fabs(l.o[i]) < h[i])) return;
        continue;
      }
      double t1 = (-h[i] - l.o[i]) / l.d[i], t2 = (h[i] - l.o[i]) / l.d[i];
      if (t1 > t2) std::swap(t1, t2);
      if (t1 > enter) enter = t1, ea = i;
      if (t2 < leave) leave = t2, la = i;
    }
    if (!(enter < leave) || ea < 0) return;
    Vec3d n1{}, n2{};
    n1[ea] = l.d[ea] > 0 ? -1 : 1;
    n2[la] = l.d[la] > 0 ? 1 : -1;
    if (enter >= l.lo && enter <= l.hi) report(l, hits, enter, n1);
    if (leave >= l.lo && leave <= l.hi) report(l, hits, leave, n2);
  }

  // Cylinders (the side and the two caps) and capsules (the side and the two half spheres).
  void cylinder_or_capsule(const LocalLine& l, LineHits& hits) const {
    double r[4];  // the roots
    const double a = s_.a, b = s_.b;
    const int n =
        quadratic_roots(l.d.x * l.d.x + l.d.y * l.d.y, 2 * (l.o.x * l.d.x + l.o.y * l.d.y),
                        l.o.x * l.o.x + l.o.y * l.o.y - a * a, l.lo, l.hi, r);
    for (int i = 0; i < n; ++i) {
      const Vec3d p = l.at(r[i]);
      if (std::fabs(p.z) <= b) report(l, hits, r[i], {p.x, p.y, 0});
    }
    if (s_.kind == Analytic::Kind::kCylinder) {
      if (l.d.z == 0) return;
      for (double zc : {-b, b}) {
        const double s = (zc - l.o.z) / l.d.z;
        const Vec3d p = l.at(s);
        if (s >= l.lo && s <= l.hi && p.x * p.x + p.y * p.y < a * a) report(l, hits, s, {0, 0, zc});
      }
      return;
    }
    for (double zc : {-b, b}) {  // the caps' half spheres
      const Vec3d oc{l.o.x, l.o.y, l.o.z - zc};
      const int m =
          quadratic_roots(dot(l.d, l.d), 2 * dot(oc, l.d), dot(oc, oc) - a * a, l.lo, l.hi, r);
      for (int i = 0; i < m; ++i) {
        const Vec3d p = l.at(r[i]);
        if ((zc > 0 && p.z > b) || (zc < 0 && p.z < -b))
          report(l, hits, r[i], {p.x, p.y, p.z - zc});
      }
    }
  }

  // Cones: the side, x^2 + y^2 = k^2 (b - z)^2 for z in [-b, b], and the base.
  void cone(const LocalLine& l, LineHits& hits) const {
    double r[4];  // the roots
    const double a = s_.a, b = s_.b, k = a / (2 * b);
    // x^2 + y^2 = k^2 (b - z)^2 for z in [-b, b].
    const double wz = b - l.o.z;
    const int n = quadratic_roots(l.d.x * l.d.x + l.d.y * l.d.y - k * k * l.d.z * l.d.z,
                                  2 * (l.o.x * l.d.x + l.o.y * l.d.y + k * k * wz * l.d.z),
                                  l.o.x * l.o.x + l.o.y * l.o.y - k * k * wz * wz, l.lo, l.hi, r);
    for (int i = 0; i < n; ++i) {
      const Vec3d p = l.at(r[i]);
      if (p.z >= -b && p.z <= b) report(l, hits, r[i], {p.x, p.y, k * k * (b - p.z)});
    }
    if (l.d.z != 0) {
      const double s = (-b - l.o.z) / l.d.z;
      const Vec3d p = l.at(s);
      if (s >= l.lo && s <= l.hi && p.x * p.x + p.y * p.y < a * a) report(l, hits, s, {0, 0, -1});
    }
  }

  // Discs: the crossing of the plane z = 0 inside the radius.
  void disc(const LocalLine& l, LineHits& hits) const {
    if (l.d.z == 0) return;  // a line in the disc's plane: no crossing, as perturbed
    const double s = -l.o.z / l.d.z;
    const Vec3d p = l.at(s);
    if (s >= l.lo && s <= l.hi && p.x * p.x + p.y * p.y < s_.a * s_.a)
      report(l, hits, s, {0, 0, 1});
  }

  // Tori: the quartic (|p|^2 + a^2 - b^2)^2 = 4 a^2 (x^2 + y^2), solved near the torus only.
  void torus(const LocalLine& l, LineHits& hits) const {
    double r[4];  // the roots
    // (|p|^2 + a^2 - b^2)^2 = 4 a^2 (x^2 + y^2)
    const double a2 = s_.a * s_.a;
    const double G = dot(l.d, l.d), H = 2 * dot(l.o, l.d), I = dot(l.o, l.o) + a2 - s_.b * s_.b;
    const double c[5] = {I * I - 4 * a2 * (l.o.x * l.o.x + l.o.y * l.o.y),
                         2 * H * I - 8 * a2 * (l.o.x * l.d.x + l.o.y * l.d.y),
                         H * H + 2 * G * I - 4 * a2 * (l.d.x * l.d.x + l.d.y * l.d.y), 2 * G * H,
                         G * G};
    // Only where the line is near the torus (its bounding sphere) can roots lie.
    const double R = s_.a + s_.b;
    const double reach = std::sqrt(std::max(0.0, (R * R - dot(l.o, l.o)) / G));
    const double l2 = std::max(l.lo, -reach * 1.0001), h2 = std::min(l.hi, reach * 1.0001);
    if (l2 > h2) return;
    const int n = poly_roots(c, 4, l2, h2, r);
    for (int i = 0; i < n; ++i) {
      const Vec3d p = l.at(r[i]);
      const double q = std::sqrt(p.x * p.x + p.y * p.y);
      const double f = q > 0 ? 1 - s_.a / q : 0;
      report(l, hits, r[i], {p.x * f, p.y * f, p.z});
    }
  }

  Vec3d local_half_extents() const {
    switch (s_.kind) {
      case Analytic::Kind::kSphere:
        return {s_.a, s_.a, s_.a};
      case Analytic::Kind::kEllipsoid:
      case Analytic::Kind::kBox:
        return {s_.a, s_.b, s_.c};
      case Analytic::Kind::kCylinder:
      case Analytic::Kind::kCone:
        return {s_.a, s_.a, s_.b};
      case Analytic::Kind::kCapsule:
        return {s_.a, s_.a, s_.b + s_.a};
      case Analytic::Kind::kTorus:
        return {s_.a + s_.b, s_.a + s_.b, s_.b};
      case Analytic::Kind::kDisc:
        return {s_.a, s_.a, 0};
    }
    return {};
  }

  // A lower bound of the local distance from p to the surface (exact for most kinds).
  double distance_lower_bound(const Vec3d& p) const {
    const double a = s_.a, b = s_.b;
    auto cylinder = [&](double r, double h) {
      const double dx = std::hypot(p.x, p.y) - r, dz = std::fabs(p.z) - h;
      return std::fabs(std::min(std::max(dx, dz), 0.0) +
                       std::hypot(std::max(dx, 0.0), std::max(dz, 0.0)));
    };
    switch (s_.kind) {
      case Analytic::Kind::kSphere:
        return std::fabs(norm(p) - a);
      case Analytic::Kind::kEllipsoid: {  // between the spheres of its smallest and largest axis
        const double lo = std::min({s_.a, s_.b, s_.c}), hi = std::max({s_.a, s_.b, s_.c});
        const double r = norm(p);
        return std::max({0.0, r - hi, lo - r});
      }
      case Analytic::Kind::kBox: {
        const double q[3] = {std::fabs(p.x) - s_.a, std::fabs(p.y) - s_.b, std::fabs(p.z) - s_.c};
        const double out =
            std::sqrt(std::pow(std::max(q[0], 0.0), 2) + std::pow(std::max(q[1], 0.0), 2) +
                      std::pow(std::max(q[2], 0.0), 2));
        return std::fabs(out + std::min(std::max({q[0], q[1], q[2]}), 0.0));
      }
      case Analytic::Kind::kCylinder:
        return cylinder(a, b);
      case Analytic::Kind::kCone: {  // inside its cylinder nothing is claimed
        const double dx = std::hypot(p.x, p.y) - a, dz = std::fabs(p.z) - b;
        return std::hypot(std::max(dx, 0.0), std::max(dz, 0.0));
      }
      case Analytic::Kind::kCapsule: {
        const double z = std::clamp(p.z, -b, b);
        return std::fabs(std::sqrt(p.x * p.x + p.y * p.y + (p.z - z) * (p.z - z)) - a);
      }
      case Analytic::Kind::kTorus:
        return std::fabs(std::hypot(std::hypot(p.x, p.y) - a, p.z) - b);
      case Analytic::Kind::kDisc:
        return std::hypot(std::max(std::hypot(p.x, p.y) - a, 0.0), p.z);
    }
    return 0;
  }

  Vec3d to_local(const Vec3d& w) const {
    const Vec3d q{w.x - s_.transform.m[3], w.y - s_.transform.m[7], w.z - s_.transform.m[11]};
    return to_local_linear(q);
  }
  Vec3d to_local_linear(const Vec3d& v) const {
    return {inv_[0] * v.x + inv_[1] * v.y + inv_[2] * v.z,
            inv_[3] * v.x + inv_[4] * v.y + inv_[5] * v.z,
            inv_[6] * v.x + inv_[7] * v.y + inv_[8] * v.z};
  }
  // Normals transform by the inverse transpose.
  Vec3d to_world_normal(const Vec3d& n) const {
    return {inv_[0] * n.x + inv_[3] * n.y + inv_[6] * n.z,
            inv_[1] * n.x + inv_[4] * n.y + inv_[7] * n.z,
            inv_[2] * n.x + inv_[5] * n.y + inv_[8] * n.z};
  }

  Analytic s_;
  double inv_[9];
  double inv_norm_;
  Box3d bounds_;
};

}  // namespace

namespace detail {

// The world quadric (w - t)^T Q (w - t) = 1 of an analytic sphere or ellipsoid (false for other
// primitives): Q = inv^T diag(1/a^2, 1/b^2, 1/c^2) inv, inv the transform's inverse.
bool analytic_quadric(const Primitive& p, double Q[9], double t[3]) {
  return detail_quadric(p, Q, t);
}

}  // namespace detail

bool detail_quadric(const Primitive& p, double Q[9], double t[3]) {
  const auto* a = dynamic_cast<const AnalyticPrimitive*>(&p);
  if (!a) return false;
  const Analytic& s = a->spec();
  if (s.kind != Analytic::Kind::kSphere && s.kind != Analytic::Kind::kEllipsoid) return false;
  const double k[3] = {s.a, s.kind == Analytic::Kind::kSphere ? s.a : s.b,
                       s.kind == Analytic::Kind::kSphere ? s.a : s.c};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      double v = 0;
      for (int i = 0; i < 3; ++i)
        v += a->inverse()[3 * i + r] * a->inverse()[3 * i + c] / (k[i] * k[i]);
      Q[3 * r + c] = v;
    }
  t[0] = s.transform.m[3], t[1] = s.transform.m[7], t[2] = s.transform.m[11];
  return true;
}

std::string_view analytic_kind_name(Analytic::Kind kind) {
  return kKindNames[int(kind)];
}

std::optional<Analytic::Kind> parse_analytic_kind(std::string_view name) {
  for (int i = 0; i < kKinds; ++i)
    if (name == kKindNames[i]) return Analytic::Kind(i);
  return std::nullopt;
}

namespace {

// The sizes an analytic primitive's parameters and transform may have: the intersection squares
// lengths (the torus: fourth powers), so far past these a sphere of radius 1e160 or 1e-160 came out
// empty (inf or 0 in double) and was reported as a success. Within them a scene scaled by a power
// of two gives the same voxels (tests/core/analytic_test.cpp).
constexpr double kMinAnalyticSize = 1e-100, kMaxAnalyticSize = 1e100;
// The torus's quartic raises its radii to the fourth power.
constexpr double kMinTorusSize = 1e-60, kMaxTorusSize = 1e60;

std::string format_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

}  // namespace

Status validate(const Analytic& s) {
  const std::string who = "analytic " + std::string(analytic_kind_name(s.kind)) +
                          (s.name.empty() ? std::string() : " '" + s.name + "'");
  auto bad = [&](const std::string& what) {
    return Status{StatusCode::kInvalidArgument, who + ": " + what};
  };
  const bool uses_b = s.kind != Analytic::Kind::kSphere && s.kind != Analytic::Kind::kDisc;
  const bool uses_c = s.kind == Analytic::Kind::kEllipsoid || s.kind == Analytic::Kind::kBox;
  const std::pair<const char*, double> params[] = {{"a", s.a}, {"b", s.b}, {"c", s.c}};
  for (int i = 0; i < 3; ++i) {
    if (i == 1 && !uses_b) break;
    if (i == 2 && !uses_c) break;
    if (!std::isfinite(params[i].second) || !(params[i].second > 0))
      return bad(std::string(params[i].first) + " = " + std::to_string(params[i].second) +
                 " must be finite and positive");
    const bool quartic = s.kind == Analytic::Kind::kTorus;
    const double lo = quartic ? kMinTorusSize : kMinAnalyticSize,
                 hi = quartic ? kMaxTorusSize : kMaxAnalyticSize;
    if (!(params[i].second >= lo && params[i].second <= hi))
      return bad(std::string(params[i].first) + " = " + format_number(params[i].second) +
                 " is outside [" + format_number(lo) + ", " + format_number(hi) +
                 "] (the intersection raises it to the power " + (quartic ? "4" : "2") +
                 "; scale the scene)");
  }
  if (s.kind == Analytic::Kind::kTorus && !(s.b < s.a))
    return bad("b (tube radius) must be less than a (ring radius)");
  for (size_t i = 0; i < s.transform.m.size(); ++i) {
    if (!std::isfinite(s.transform.m[i]))
      return bad("transform[" + std::to_string(i) + "] is not finite");
    if (std::fabs(s.transform.m[i]) > kMaxAnalyticSize)
      return bad("transform[" + std::to_string(i) + "] = " + format_number(s.transform.m[i]) +
                 " is beyond 1e100 in magnitude (scale the scene)");
  }
  double inv[9], det;
  if (!invert(s.transform, inv, det)) return bad("transform is not invertible");
  return Status::Ok();
}

std::shared_ptr<const Primitive> make_primitive(const Analytic& analytic) {
  return std::make_shared<AnalyticPrimitive>(analytic);
}

}  // namespace topovox
