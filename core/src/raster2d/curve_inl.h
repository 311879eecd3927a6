// The template body of for_each_crossing (included by curve.h).
#pragma once

#include <algorithm>
#include <cmath>

namespace topovox::raster2d::detail {

// The roots of a t^2 + b t + c strictly inside (0, 1), ascending, into out; returns how many.
// Near-degenerate leading coefficients fall back to the linear root.
int quadratic_roots_in_unit(double a, double b, double c, double out[2]);

inline int64_t floor_to_multiple(int64_t k, int64_t step) {
  const int64_t q = k >= 0 ? k / step : -((-k + step - 1) / step);
  return q * step;
}

template <class F>
uint64_t for_each_crossing(const Curve& cv, double nx, double ny, double level_offset,
                           int64_t k_step, int64_t k_min, int64_t k_max, F&& f) {
  const int d = cv.degree;
  double U[4]{};
  for (int i = 0; i <= d; ++i) U[i] = nx * cv.X[i] + ny * cv.Y[i];

  // Pieces monotone in u = n.p: split at the roots of (U'W - UW') (a quadratic in every case:
  // the cubic terms cancel for conics).
  double na, nb, nc;
  if (!cv.rational) {
    nc = U[1];
    nb = 2 * U[2];
    na = 3 * U[3];
  } else {
    const double* W = cv.W;
    nc = U[1] * W[0] - U[0] * W[1];
    nb = 2 * (U[2] * W[0] - U[0] * W[2]);
    na = U[2] * W[1] - U[1] * W[2];
  }
  double split[4];
  int n_split = 0;
  split[n_split++] = 0;
  double roots[2];
  const int nr = d >= 2 ? quadratic_roots_in_unit(na, nb, nc, roots) : 0;
  for (int i = 0; i < nr; ++i) split[n_split++] = roots[i];
  split[n_split++] = 1;

  auto u_at = [&](double t) {
    const double u = eval(U, d, t);
    return cv.rational ? u / eval(cv.W, d, t) : u;
  };
  // Whether split point i is strictly below level index k (the ends by their exact points).
  auto below = [&](int i, int64_t k, double u) {
    const double level = level_offset + double(k);
    if (i == 0) return side(nx, ny, cv.p0, level) < 0;
    if (i == n_split - 1) return side(nx, ny, cv.p1, level) < 0;
    return u < level;
  };

  uint64_t count = 0;
  double u_prev = u_at(0);
  for (int piece = 0; piece + 1 < n_split; ++piece) {
    const int ia = piece, ib = piece + 1;
    const double ta = split[ia], tb = split[ib];
    const double ua = u_prev, ub = u_at(tb);
    u_prev = ub;
    if (ua == ub) continue;  // constant piece (a line along the family): no crossing
    const bool rising = ub > ua;
    const int lo_i = rising ? ia : ib, hi_i = rising ? ib : ia;
    const double lo = std::min(ua, ub), hi = std::max(ua, ub);
    // Levels crossed: lo below them, hi not below them.
    // Levels crossed: lo strictly below them, hi not below them (below() is monotone in k, and the
    // double estimate is within one level of the exact answer).
    int64_t kf = int64_t(std::floor(lo - level_offset)) - 1;
    while (!below(lo_i, kf, lo)) ++kf;
    int64_t kl = int64_t(std::floor(hi - level_offset)) + 2;
    while (below(hi_i, kl, hi)) --kl;
    kf = std::max(kf, k_min);
    kl = std::min(kl, k_max);
    kf = -floor_to_multiple(-kf, k_step);  // round up
    kl = floor_to_multiple(kl, k_step);
    if (kf > kl) continue;

    const double sgn = rising ? 1.0 : -1.0;
    double a = ta;
    const int64_t n_levels = (kl - kf) / k_step + 1;
    for (int64_t n = 0; n < n_levels; ++n) {
      const int64_t k = rising ? kf + n * k_step : kl - n * k_step;
      const double level = level_offset + double(k);
      Crossing x{k, 0, {}, rising ? 1 : -1, false};
      // A level through an exact end point is crossed there.
      if (ib == n_split - 1 && side(nx, ny, cv.p1, level) == 0) {
        x.t = 1;
        x.p = cv.p1;
        x.at_end = true;
      } else if (ia == 0 && side(nx, ny, cv.p0, level) == 0) {
        x.t = 0;
        x.p = cv.p0;
        x.at_end = true;
      } else if (d == 1 && !cv.rational) {
        x.t = std::clamp((level - U[0]) / U[1], ta, tb);
        x.p = point_at(cv, x.t);
      } else {
        // Bracketed Newton on g(t) = U(t) - level W(t), sign(g) * sgn < 0 before the root.
        double lo_t = a, hi_t = tb, t = a;
        for (int iter = 0; iter < 100; ++iter) {
          double g, dg;
          if (cv.rational) {
            g = eval(U, d, t) - level * eval(cv.W, d, t);
            dg = eval_derivative(U, d, t) - level * eval_derivative(cv.W, d, t);
          } else {
            g = eval(U, d, t) - level;
            dg = eval_derivative(U, d, t);
          }
          if (g * sgn < 0)
            lo_t = t;
          else if (g * sgn > 0)
            hi_t = t;
          else
            break;
          double tn = t - g / dg;
          if (!(tn > lo_t && tn < hi_t)) tn = 0.5 * (lo_t + hi_t);
          if (std::abs(tn - t) <= 1e-16 || hi_t - lo_t <= 1e-16) {
            t = tn;
            break;
          }
          t = tn;
        }
        x.t = t;
        x.p = point_at(cv, t);
      }
      a = x.t;
      ++count;
      f(x);
    }
  }
  return count;
}

}  // namespace topovox::raster2d::detail
