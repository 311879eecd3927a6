// Line families of each target, and the double-precision line/triangle test used for ties.
#include "lattice_lines.h"

namespace topovox::detail {

std::vector<LineFamily> line_families(Target target) {
  std::vector<LineFamily> f;
  switch (target) {
    case Target::kCrosshair:
    case Target::kEdges: {
      const bool centred = target == Target::kCrosshair;
      const bool four = target == Target::kEdges;
      f.push_back({0, 1, 2, 0, 0, centred, 1, four});
      f.push_back({1, 0, 2, 0, 0, centred, 1, four});
      f.push_back({2, 0, 1, 0, 0, centred, 1, four});
      break;
    }
    case Target::kDiagonals:
    case Target::kSingleDiagonal: {
      const int stride = target == Target::kSingleDiagonal ? 2 : 1;
      for (int db : {1, -1})
        for (int da : {1, -1}) f.push_back({2, 0, 1, da, db, false, stride, false});
      break;
    }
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
