// Line families of each target, and the double-precision line/triangle test used for ties.
#include "exact/lattice_lines.h"

#include "exact/expansion.h"

namespace topovox::detail {

std::vector<LineFamily> line_families(Target target) {
  std::vector<LineFamily> f;
  switch (target) {
    case Target::kCrosshair:
    case Target::kEdges: {
      const bool centred = target == Target::kCrosshair;
      const bool four = target == Target::kEdges;
      f.push_back({0, 1, 2, 0, 0, centred, centred, 1, four});
      f.push_back({1, 0, 2, 0, 0, centred, centred, 1, four});
      f.push_back({2, 0, 1, 0, 0, centred, centred, 1, four});
      break;
    }
    case Target::kTunnelFree18:
    case Target::kTunnelFree26: {
      // Centre to face centres: the crosshair's axis lines.
      f.push_back({0, 1, 2, 0, 0, true, true, 1, false});
      f.push_back({1, 0, 2, 0, 0, true, true, 1, false});
      f.push_back({2, 0, 1, 0, 0, true, true, 1, false});
      // Centre to edge midpoints: face-diagonal lines through centres, which pass through edge
      // midpoints at integer w. (w, a) is the diagonal's plane, b the axis it keeps.
      for (int da : {1, -1}) {
        f.push_back({0, 1, 2, da, 0, false, true, 1, false});  // xy plane
        f.push_back({0, 2, 1, da, 0, false, true, 1, false});  // xz plane
        f.push_back({1, 2, 0, da, 0, false, true, 1, false});  // yz plane
      }
      // Centre to corners: the space diagonals (the diagonals target).
      if (target == Target::kTunnelFree26)
        for (int db : {1, -1})
          for (int da : {1, -1}) f.push_back({2, 0, 1, da, db, false, false, 1, false});
      break;
    }
    case Target::kDiagonals:
    case Target::kSingleDiagonal: {
      const int stride = target == Target::kSingleDiagonal ? 2 : 1;
      for (int db : {1, -1})
        for (int da : {1, -1}) f.push_back({2, 0, 1, da, db, false, false, stride, false});
      break;
    }
    case Target::kFoam:  // short per-voxel segments, not lines (engines/embree)
    case Target::kCenter:
    case Target::kCover:   // decided by box overlap (engines/cover_engine.cpp), not by lines
    case Target::kSheets:  // curves against planes (engines/sheet_engine.cpp)
    case Target::kFaces:
      break;
  }
  return f;
}

Hit line_triangle(const double P[3], const double D[3], const double p0[3], const double p1[3],
                  const double p2[3], double& s, double n[3]) {
  const double e1[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
  const double e2[3] = {p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
  n[0] = e1[1] * e2[2] - e1[2] * e2[1];
  n[1] = e1[2] * e2[0] - e1[0] * e2[2];
  n[2] = e1[0] * e2[1] - e1[1] * e2[0];
  const double nd = n[0] * D[0] + n[1] * D[1] + n[2] * D[2];
  const double nscale = std::fabs(n[0]) + std::fabs(n[1]) + std::fabs(n[2]);
  if (!(std::fabs(nd) > 1e-14 * nscale)) return Hit::kParallel;
  const double q[3] = {p0[0] - P[0], p0[1] - P[1], p0[2] - P[2]};
  s = (n[0] * q[0] + n[1] * q[1] + n[2] * q[2]) / nd;
  const double X[3] = {P[0] + s * D[0], P[1] + s * D[1], P[2] + s * D[2]};
  // Barycentric sign test in the plane of the dominant normal component.
  int drop = 0;
  if (std::fabs(n[1]) > std::fabs(n[drop])) drop = 1;
  if (std::fabs(n[2]) > std::fabs(n[drop])) drop = 2;
  const int u = drop == 0 ? 1 : 0, v = drop == 2 ? 1 : 2;
  const double* pts[3] = {p0, p1, p2};
  double lam[3];
  double area = 0;
  for (int i = 0; i < 3; ++i) {
    const double* A = pts[(i + 1) % 3];
    const double* B = pts[(i + 2) % 3];
    lam[i] = (B[u] - A[u]) * (X[v] - A[v]) - (B[v] - A[v]) * (X[u] - A[u]);
    area += lam[i];
  }
  if (area == 0) return Hit::kParallel;
  const double tol = 1e-9 * std::fabs(area);
  Hit where = Hit::kInside;
  for (int i = 0; i < 3; ++i) {
    const double l = lam[i] * (area > 0 ? 1 : -1);
    if (l < -tol) return Hit::kOutside;
    if (l <= tol) where = Hit::kBoundary;
  }
  return where;
}

}  // namespace topovox::detail

namespace topovox::detail {

namespace {

using exact::Expansion;

// The fast path of the exact predicates below: where every input coordinate is a multiple of 1/16
// below 2^30 in magnitude (a mesh placed on the lattice's own grid: an axis-aligned box at a
// round resolution ties at every voxel), their differences are exact in double, and where those
// are below 2^12 (2^21 for the two-by-two determinants), every product and sum of the
// determinants is a multiple of 2^-12 below 2^39 (2^-8 below 2^43): 51 bits at most, exact in
// double too, so the double determinant has the exact sign. Elsewhere the expansions decide.
// Directions have components in {-1, 0, 1} (the header's contract).
bool on_grid(double x) {
  const double s = x * 16;
  return std::fabs(s) < 0x1p34 && std::floor(s) == s;
}
bool on_grid(const double p[3]) {
  return on_grid(p[0]) && on_grid(p[1]) && on_grid(p[2]);
}
// a - b into d (exact for values on the grid); false if a component reaches `bound`.
bool small_difference(const double a[3], const double b[3], double bound, double d[3]) {
  for (int i = 0; i < 3; ++i) d[i] = a[i] - b[i];
  return std::fabs(d[0]) < bound && std::fabs(d[1]) < bound && std::fabs(d[2]) < bound;
}
constexpr double kDet3Bound = 0x1p12, kDet2Bound = 0x1p21;
double det3(const double a[3], const double b[3], const double c[3]) {
  return a[0] * (b[1] * c[2] - b[2] * c[1]) + a[1] * (b[2] * c[0] - b[0] * c[2]) +
         a[2] * (b[0] * c[1] - b[1] * c[0]);
}
int sign_of(double x) {
  return (x > 0) - (x < 0);
}

void edges(const double p0[3], const double p1[3], const double p2[3], exact::Vec& a,
           exact::Vec& b) {
  for (int i = 0; i < 3; ++i) {
    a[i] = Expansion::difference(p1[i], p0[i]);
    b[i] = Expansion::difference(p2[i], p0[i]);
  }
}

}  // namespace

int crossing_side(const double p0[3], const double p1[3], const double p2[3], const double X[3],
                  const double D[3]) {
  if (double e1[3], e2[3], x[3]; on_grid(p0) && on_grid(p1) && on_grid(p2) && on_grid(X) &&
                                 small_difference(p1, p0, kDet3Bound, e1) &&
                                 small_difference(p2, p0, kDet3Bound, e2) &&
                                 small_difference(X, p0, kDet3Bound, x)) {
    const int nd = sign_of(det3(e1, e2, D));
    if (nd == 0) return 2;
    return -sign_of(det3(e1, e2, x)) * nd;
  }
  exact::Vec a, b, c, d;
  edges(p0, p1, p2, a, b);
  for (int i = 0; i < 3; ++i) {
    c[i] = Expansion::difference(X[i], p0[i]);
    d[i] = Expansion(D[i]);
  }
  const int nd = exact::det3_sign(a, b, d);
  if (nd == 0) return 2;
  // n.(X + t D - p0) = 0 with n = a x b: t = -det[a,b,X-p0] / det[a,b,D].
  return -exact::det3_sign(a, b, c) * nd;
}

PieceRange exact_tie_pieces(int64_t k, const double p0[3], const double p1[3], const double p2[3],
                            const double D[3]) {
  if (double e1[3], e2[3]; on_grid(p0) && on_grid(p1) && on_grid(p2) &&
                           small_difference(p1, p0, kDet3Bound, e1) &&
                           small_difference(p2, p0, kDet3Bound, e2)) {
    const int nd = sign_of(det3(e1, e2, D));
    int s = 0;
    for (int i = 0; i < 3 && s == 0; ++i) {
      const int j = (i + 1) % 3, l = (i + 2) % 3;
      s = sign_of(e1[j] * e2[l] - e1[l] * e2[j]);  // n_i
    }
    if (s == 0 || nd == 0) return {k - 1, k};
    return s * nd > 0 ? PieceRange{k, k} : PieceRange{k - 1, k - 1};
  }
  exact::Vec a, b, d;
  edges(p0, p1, p2, a, b);
  for (int i = 0; i < 3; ++i) d[i] = Expansion(D[i]);
  const int nd = exact::det3_sign(a, b, d);
  int s = 0;
  for (int i = 0; i < 3 && s == 0; ++i) {
    const int j = (i + 1) % 3, l = (i + 2) % 3;
    s = (a[j] * b[l] - a[l] * b[j]).sign();  // n_i
  }
  if (s == 0 || nd == 0) return {k - 1, k};  // degenerate: keep both (conservative)
  return s * nd > 0 ? PieceRange{k, k} : PieceRange{k - 1, k - 1};
}

bool perturbed_line_meets_triangle(const double X[3], const double D[3], const double p0[3],
                                   const double p1[3], const double p2[3]) {
  // Project along D onto the plane of the two other axes: M(p) = (p_a - ka p_w, p_b - kb p_w).
  int w = 0;
  if (std::fabs(D[1]) > std::fabs(D[w])) w = 1;
  if (std::fabs(D[2]) > std::fabs(D[w])) w = 2;
  const int a = w == 0 ? 1 : 0, b = w == 2 ? 1 : 2;
  const double ka = D[a] / D[w], kb = D[b] / D[w];  // exact: components are -1, 0 or 1
  // Shifting the input by d moves the line by -d relative to it; its projection by -M(d), with
  // coefficients of (e, e^2, e^3):
  double du[3] = {0, 0, 0}, dv[3] = {0, 0, 0};
  du[a] += 1, du[w] -= ka;
  dv[b] += 1, dv[w] -= kb;
  if (on_grid(p0) && on_grid(p1) && on_grid(p2) && on_grid(X)) {
    // The projections are on the grid too (|k| <= 1); their differences below kDet2Bound keep
    // the two-by-two determinants exact.
    const double* in[4] = {p0, p1, p2, X};
    double m[4][2];
    bool small = true;
    for (int i = 0; i < 4; ++i) {
      m[i][0] = in[i][a] - ka * in[i][w], m[i][1] = in[i][b] - kb * in[i][w];
      small = small && std::fabs(m[i][0]) < 0x1p20 && std::fabs(m[i][1]) < 0x1p20;
    }
    if (small) {  // every difference of two is below 2^21
      auto orient = [](const double* o, double eu, double ev, const double* q) {
        return sign_of(eu * (q[1] - o[1]) - ev * (q[0] - o[0]));
      };
      const int sigma = orient(m[0], m[1][0] - m[0][0], m[1][1] - m[0][1], m[2]);
      if (sigma == 0) return false;
      for (int i = 0; i < 3; ++i) {
        const double* E0 = m[i];
        const double* E1 = m[(i + 1) % 3];
        const double eu = E1[0] - E0[0], ev = E1[1] - E0[1];
        int sign = orient(E0, eu, ev, m[3]);
        for (int p = 0; p < 3 && sign == 0; ++p) sign = -sign_of(eu * dv[p] - ev * du[p]);
        if (sign == 0 || sign != sigma) return false;
      }
      return true;
    }
  }
  auto project = [&](const double p[3], Expansion q[2]) {
    q[0] = Expansion::difference(p[a], ka * p[w]);
    q[1] = Expansion::difference(p[b], kb * p[w]);
  };
  Expansion A[2], B[2], C[2], Q[2];
  project(p0, A);
  project(p1, B);
  project(p2, C);
  project(X, Q);
  const int sigma = ((B[0] - A[0]) * (C[1] - A[1]) - (B[1] - A[1]) * (C[0] - A[0])).sign();
  if (sigma == 0) return false;  // the line is parallel to the triangle's plane
  const Expansion* pts[3] = {A, B, C};
  for (int i = 0; i < 3; ++i) {
    const Expansion* E0 = pts[i];
    const Expansion* E1 = pts[(i + 1) % 3];
    const Expansion eu = E1[0] - E0[0], ev = E1[1] - E0[1];
    int sign = (eu * (Q[1] - E0[1]) - ev * (Q[0] - E0[0])).sign();
    // On the edge exactly: orient(E0, E1, Q - M(d)) = -(eu dv - ev du) in powers of e.
    for (int p = 0; p < 3 && sign == 0; ++p) sign = -(eu * dv[p] - ev * du[p]).sign();
    if (sign == 0) return false;  // degenerate edge
    if (sign != sigma) return false;
  }
  return true;
}

}  // namespace topovox::detail
