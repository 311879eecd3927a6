// Curves: bases as Embree names them, conversion of a segment to a cubic per axis, exact bounds
// (the cubic's extrema), and the validation gate.
#include <algorithm>
#include <cmath>
#include <string>

#include "geometry/curve_cubics.h"
#include "topovox/scene.h"

namespace topovox {

namespace {
constexpr const char* kBasisNames[] = {"linear", "bezier", "bspline", "catmull-rom", "hermite"};
}

std::string_view curve_basis_name(Curves::Basis basis) {
  return kBasisNames[int(basis)];
}

std::optional<Curves::Basis> parse_curve_basis(std::string_view name) {
  for (int i = 0; i < 5; ++i)
    if (name == kBasisNames[i]) return Curves::Basis(i);
  return std::nullopt;
}

int points_per_segment(Curves::Basis basis) {
  return basis == Curves::Basis::kLinear || basis == Curves::Basis::kHermite ? 2 : 4;
}

Status validate(const Curves& c) {
  const std::string who = "curves" + (c.name.empty() ? std::string() : " '" + c.name + "'");
  auto bad = [&](const std::string& what) {
    return Status{StatusCode::kInvalidArgument, who + ": " + what};
  };
  if (c.points.size() % 4 != 0)
    return bad("points has " + std::to_string(c.points.size()) +
               " values, not a multiple of 4 (x, y, z, radius)");
  for (size_t i = 0; i < c.points.size(); ++i) {
    if (!std::isfinite(c.points[i]))
      return bad("points[" + std::to_string(i / 4) + "] is not finite");
    if (i % 4 == 3 && c.points[i] < 0)
      return bad("points[" + std::to_string(i / 4) + "].radius is negative");
  }
  if (c.basis == Curves::Basis::kHermite) {
    if (c.tangents.size() != c.points.size())
      return bad("tangents must have one (x, y, z, radius) per control point (hermite basis)");
    for (size_t i = 0; i < c.tangents.size(); ++i)
      if (!std::isfinite(c.tangents[i]))
        return bad("tangents[" + std::to_string(i / 4) + "] is not finite");
  } else if (!c.tangents.empty()) {
    return bad("tangents are for the hermite basis only");
  }
  if (c.shape == Curves::Shape::kRibbon) {
    if (c.basis == Curves::Basis::kLinear || c.basis == Curves::Basis::kHermite)
      return bad("ribbons take the bezier, bspline or catmull-rom basis");
    if (c.normals.size() != 3 * c.point_count())
      return bad("normals must have one (x, y, z) per control point (ribbons)");
    for (size_t i = 0; i < c.normals.size(); i += 3) {
      const double n2 = double(c.normals[i]) * c.normals[i] +
                        double(c.normals[i + 1]) * c.normals[i + 1] +
                        double(c.normals[i + 2]) * c.normals[i + 2];
      if (!std::isfinite(n2) || !(n2 > 0))
        return bad("normals[" + std::to_string(i / 3) + "] must be finite and not zero");
    }
  } else if (!c.normals.empty()) {
    return bad("normals are for ribbons only");
  }
  if (!c.colors.empty() && c.colors.size() != 4 * c.point_count())
    return bad("colors has " + std::to_string(c.colors.size()) +
               " values; it must be empty or one RGBA per control point (" +
               std::to_string(4 * c.point_count()) + ")");
  for (size_t i = 0; i < c.colors.size(); ++i)
    if (!std::isfinite(c.colors[i]))
      return bad("colors[" + std::to_string(i / 4) + "] is not finite");
  if (c.segments.empty()) return bad("has no segments");
  const uint64_t need = uint64_t(points_per_segment(c.basis));
  for (size_t s = 0; s < c.segments.size(); ++s)
    if (uint64_t(c.segments[s]) + need > c.point_count())
      return bad("segments[" + std::to_string(s) + "] = " + std::to_string(c.segments[s]) +
                 " needs control points up to " + std::to_string(c.segments[s] + need - 1) + " (" +
                 std::to_string(c.point_count()) + " points, " +
                 std::string(curve_basis_name(c.basis)) + " basis)");
  return Status::Ok();
}

Status validate(const SubdivisionMesh& m) {
  const std::string who =
      "subdivision mesh" + (m.name.empty() ? std::string() : " '" + m.name + "'");
  auto bad = [&](const std::string& what) {
    return Status{StatusCode::kInvalidArgument, who + ": " + what};
  };
  if (m.positions.size() % 3 != 0) return bad("positions is not a multiple of 3");
  for (size_t i = 0; i < m.positions.size(); ++i)
    if (!std::isfinite(m.positions[i]))
      return bad("positions[" + std::to_string(i / 3) + "] is not finite");
  if (m.face_sizes.empty()) return bad("has no faces");
  uint64_t total = 0;
  for (size_t f = 0; f < m.face_sizes.size(); ++f) {
    if (m.face_sizes[f] < 3)
      return bad("face_sizes[" + std::to_string(f) + "] = " + std::to_string(m.face_sizes[f]) +
                 " (a face needs 3 or more vertices)");
    total += m.face_sizes[f];
  }
  if (total != m.indices.size())
    return bad("indices has " + std::to_string(m.indices.size()) +
               " entries, face_sizes add up to " + std::to_string(total));
  const uint64_t n = m.vertex_count();
  auto in_range = [&](const std::vector<uint32_t>& v, const char* field) -> Status {
    for (size_t i = 0; i < v.size(); ++i)
      if (v[i] >= n)
        return bad(std::string(field) + "[" + std::to_string(i) + "] = " + std::to_string(v[i]) +
                   " is out of range (" + std::to_string(n) + " vertices)");
    return Status::Ok();
  };
  for (auto [v, field] :
       {std::pair{&m.indices, "indices"}, std::pair{&m.crease_edges, "crease_edges"},
        std::pair{&m.crease_vertices, "crease_vertices"}})
    if (Status st = in_range(*v, field); !st.ok()) return st;
  if (m.crease_edges.size() % 2 != 0) return bad("crease_edges is not a list of pairs");
  if (m.crease_weights.size() != m.crease_edges.size() / 2)
    return bad("crease_weights needs one weight per creased edge");
  if (m.vertex_crease_weights.size() != m.crease_vertices.size())
    return bad("vertex_crease_weights needs one weight per creased vertex");
  for (auto [v, field] : {std::pair{&m.crease_weights, "crease_weights"},
                          std::pair{&m.vertex_crease_weights, "vertex_crease_weights"}})
    for (size_t i = 0; i < v->size(); ++i)
      if (!((*v)[i] >= 0))
        return bad(std::string(field) + "[" + std::to_string(i) + "] must be >= 0");
  if (!(m.level_per_voxel > 0 && m.level_per_voxel <= 16))
    return bad("level_per_voxel must be in (0, 16]");
  return Status::Ok();
}

namespace detail {

void segment_cubic(const Curves& c, size_t segment, double out[3][4]) {
  const size_t i = c.segments[segment];
  auto P = [&](size_t k, int a) { return double(c.points[4 * (i + k) + size_t(a)]); };
  for (int a = 0; a < 3; ++a) {
    double* q = out[a];
    switch (c.basis) {
      case Curves::Basis::kLinear:
        q[0] = P(0, a), q[1] = P(1, a) - P(0, a), q[2] = 0, q[3] = 0;
        break;
      case Curves::Basis::kBezier: {
        const double p0 = P(0, a), p1 = P(1, a), p2 = P(2, a), p3 = P(3, a);
        q[0] = p0;
        q[1] = 3 * (p1 - p0);
        q[2] = 3 * (p0 - 2 * p1 + p2);
        q[3] = -p0 + 3 * p1 - 3 * p2 + p3;
        break;
      }
      case Curves::Basis::kBSpline: {  // uniform cubic B-spline
        const double p0 = P(0, a), p1 = P(1, a), p2 = P(2, a), p3 = P(3, a);
        q[0] = (p0 + 4 * p1 + p2) / 6;
        q[1] = (-p0 + p2) / 2;
        q[2] = (p0 - 2 * p1 + p2) / 2;
        q[3] = (-p0 + 3 * p1 - 3 * p2 + p3) / 6;
        break;
      }
      case Curves::Basis::kCatmullRom: {  // from p1 to p2
        const double p0 = P(0, a), p1 = P(1, a), p2 = P(2, a), p3 = P(3, a);
        q[0] = p1;
        q[1] = 0.5 * (-p0 + p2);
        q[2] = 0.5 * (2 * p0 - 5 * p1 + 4 * p2 - p3);
        q[3] = 0.5 * (-p0 + 3 * p1 - 3 * p2 + p3);
        break;
      }
      case Curves::Basis::kHermite: {
        const double p0 = P(0, a), p1 = P(1, a);
        const double t0 = double(c.tangents[4 * i + size_t(a)]);
        const double t1 = double(c.tangents[4 * (i + 1) + size_t(a)]);
        q[0] = p0;
        q[1] = t0;
        q[2] = -3 * p0 - 2 * t0 + 3 * p1 - t1;
        q[3] = 2 * p0 + t0 - 2 * p1 + t1;
        break;
      }
    }
  }
}

int monotone_pieces(const double q[4], double ends[4]) {
  // Roots of q1 + 2 q2 t + 3 q3 t^2 inside (0, 1).
  int n = 0;
  ends[n++] = 0;
  const double A = 3 * q[3], B = 2 * q[2], C = q[1];
  double r[2];
  int nr = 0;
  if (A == 0) {
    if (B != 0) r[nr++] = -C / B;
  } else {
    const double disc = B * B - 4 * A * C;
    if (disc > 0) {
      const double s = -0.5 * (B + std::copysign(std::sqrt(disc), B));
      r[nr++] = s / A;
      if (s != 0) r[nr++] = C / s;
    }
  }
  if (nr == 2 && r[0] > r[1]) std::swap(r[0], r[1]);
  for (int k = 0; k < nr; ++k)
    if (r[k] > 0 && r[k] < 1) ends[n++] = r[k];
  ends[n++] = 1;
  return n;
}

void cubic_bounds(const double q[4], double& lo, double& hi) {
  double ends[4];
  const int n = monotone_pieces(q, ends);
  lo = 1e300, hi = -1e300;
  for (int k = 0; k < n; ++k) {
    const double v = cubic_at(q, ends[k]);
    lo = std::min(lo, v), hi = std::max(hi, v);
  }
}

}  // namespace detail

Box3d curve_bounds(const Curves& c) {
  Box3d b;
  for (size_t s = 0; s < c.segments.size(); ++s) {
    double q[3][4];
    detail::segment_cubic(c, s, q);
    for (int a = 0; a < 3; ++a) {
      double lo, hi;
      detail::cubic_bounds(q[a], lo, hi);
      b.lo[a] = std::min(b.lo[a], lo);
      b.hi[a] = std::max(b.hi[a], hi);
    }
  }
  return b;
}

}  // namespace topovox
