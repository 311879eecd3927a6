// The template body of for_each_crossing (included by segment_crossings.h), in named steps: the
// curve projected on the family's normal and cut into pieces monotone in u = n.p, the levels each
// piece crosses, and their roots (a bracketed Newton solver, and a lean loop for polynomial runs).
#pragma once

#include <algorithm>
#include <cmath>

#include "raster2d/marks.h"  // floor_i

namespace topovox::raster2d::detail {

// The roots of a t^2 + b t + c strictly inside (0, 1), ascending, into out; returns how many.
// Near-degenerate leading coefficients fall back to the linear root.
int quadratic_roots_in_unit(double a, double b, double c, double out[2]);

// The value and first two derivatives of a polynomial at t (Horner).
inline void eval2(const double (&c)[4], int degree, double t, double& v, double& d1, double& d2) {
  v = c[degree];
  d1 = 0;
  d2 = 0;
  for (int i = degree - 1; i >= 0; --i) {
    d2 = d2 * t + d1;
    d1 = d1 * t + v;
    v = v * t + c[i];
  }
  d2 *= 2;
}

inline int64_t floor_to_multiple(int64_t k, int64_t step) {
  const int64_t q = k >= 0 ? k / step : -((-k + step - 1) / step);
  return q * step;
}

// The curve seen along the family's normal n: u(t) = U(t) / W(t) on [t_lo, t_hi], cut at the
// roots of (U'W - UW') (a quadratic in every case: the cubic terms cancel for conics) into pieces
// monotone in u, split[0] = t_lo < ... < split[n_split - 1] = t_hi.
struct NormalProjection {
  double nx, ny;
  int degree;
  double U[4]{};
  double split[4];
  int n_split = 0;
  bool exact_lo, exact_hi;  // the range ends are the segment's own end points
};

inline NormalProjection project_on_normal(const Curve& cv, double nx, double ny, double t_lo,
                                          double t_hi) {
  NormalProjection pr;
  pr.nx = nx;
  pr.ny = ny;
  pr.degree = cv.degree;
  const int d = cv.degree;
  for (int i = 0; i <= d; ++i) pr.U[i] = nx * cv.X[i] + ny * cv.Y[i];
  double na, nb, nc;
  if (!cv.rational) {
    nc = pr.U[1];
    nb = 2 * pr.U[2];
    na = 3 * pr.U[3];
  } else {
    const double* W = cv.W;
    nc = pr.U[1] * W[0] - pr.U[0] * W[1];
    nb = 2 * (pr.U[2] * W[0] - pr.U[0] * W[2]);
    na = pr.U[2] * W[1] - pr.U[1] * W[2];
  }
  pr.split[pr.n_split++] = t_lo;
  double roots[2];
  const int nr = d >= 2 ? quadratic_roots_in_unit(na, nb, nc, roots) : 0;
  for (int i = 0; i < nr; ++i)
    if (roots[i] > t_lo && roots[i] < t_hi) pr.split[pr.n_split++] = roots[i];
  pr.split[pr.n_split++] = t_hi;
  pr.exact_lo = t_lo == 0;
  pr.exact_hi = t_hi == 1;
  return pr;
}

// The solver's constants for one curve and family: Newton stops once a step moves the point by
// less than ~1e-9 pixel (the error after that step is of the order of its square; `speed` bounds
// |dp/dt|); m2 bounds |U''| over [0, 1] for polynomial curves (the error after a Newton step s is
// at most about m2 s^2 / (2 |g'|)), conics stop on the step size alone; a level within end_slack
// of an end point's u is tested against that exact point.
struct RootTolerances {
  double tol_t, m2, u_end0, u_end1, end_slack;
};

inline RootTolerances root_tolerances(const Curve& cv, const NormalProjection& pr) {
  RootTolerances tol;
  tol.tol_t = 1e-9 / std::max(1.0, cv.speed);
  tol.m2 = cv.rational ? INFINITY : 2 * std::abs(pr.U[2]) + 6 * std::abs(pr.U[3]);
  tol.u_end0 = pr.nx * cv.p0.x + pr.ny * cv.p0.y;
  tol.u_end1 = pr.nx * cv.p1.x + pr.ny * cv.p1.y;
  tol.end_slack = 1e-9 * (std::abs(tol.u_end0) + std::abs(tol.u_end1) + 1);
  return tol;
}

inline double u_at(const Curve& cv, const NormalProjection& pr, double t) {
  const double u = eval(pr.U, pr.degree, t);
  return cv.rational ? u / eval(cv.W, pr.degree, t) : u;
}

// Whether split point i, where u(t) = u, is strictly below level index k (the range ends by the
// segment's exact end points).
inline bool split_below(const Curve& cv, const NormalProjection& pr, double level_offset, int i,
                        int64_t k, double u) {
  const double level = level_offset + double(k);
  if (i == 0 && pr.exact_lo) return side(pr.nx, pr.ny, cv.p0, level) < 0;
  if (i == pr.n_split - 1 && pr.exact_hi) return side(pr.nx, pr.ny, cv.p1, level) < 0;
  return u < level;
}

// One monotone piece [ta, tb] (split points ia, ia + 1) and the levels it crosses, kf..kl in
// steps of k_step; level_of(i) is the i-th in the order the curve meets them.
struct MonotonePiece {
  int ia, ib;
  double ta, tb;
  bool rising;
  int64_t kf, kl, k_step, n_levels;
  int64_t level_of(int64_t i) const { return rising ? kf + i * k_step : kl - i * k_step; }
};

// The levels piece `ia` (u from ua to ub) crosses within [k_min, k_max]: lo strictly below them,
// hi not below them (split_below is monotone in k, and the double estimate is within one level
// of the exact answer). False when it crosses none.
inline bool crossed_levels(const Curve& cv, const NormalProjection& pr, double level_offset,
                           int64_t k_step, int64_t k_min, int64_t k_max, int ia, double ua,
                           double ub, MonotonePiece& piece) {
  piece.ia = ia;
  piece.ib = ia + 1;
  piece.ta = pr.split[ia];
  piece.tb = pr.split[ia + 1];
  piece.rising = ub > ua;
  piece.k_step = k_step;
  const int lo_i = piece.rising ? piece.ia : piece.ib, hi_i = piece.rising ? piece.ib : piece.ia;
  const double lo = std::min(ua, ub), hi = std::max(ua, ub);
  // Validated input keeps u within 2^27 of the image; a non-finite u would never end the search.
  if (!std::isfinite(lo) || !std::isfinite(hi)) return false;
  int64_t kf = floor_i(lo - level_offset) - 1;
  while (!split_below(cv, pr, level_offset, lo_i, kf, lo)) ++kf;
  int64_t kl = floor_i(hi - level_offset) + 2;
  while (split_below(cv, pr, level_offset, hi_i, kl, hi)) --kl;
  kf = std::max(kf, k_min);
  kl = std::min(kl, k_max);
  kf = -floor_to_multiple(-kf, k_step);  // round up
  kl = floor_to_multiple(kl, k_step);
  piece.kf = kf;
  piece.kl = kl;
  if (kf > kl) return false;
  piece.n_levels = (kl - kf) / k_step + 1;
  return true;
}

// The Taylor values of U (and W) at the last point a stream of roots evaluated, for its next
// prediction.
struct RootStream {
  bool have_taylor = false;
  double t_taylor = 0, tu0 = 0, tu1 = 0, tu2 = 0, tw0 = 1, tw1 = 0, tw2 = 0;
};

// A level through an exact end point of the segment is crossed there.
inline bool crossing_at_end(const Curve& cv, const NormalProjection& pr, const RootTolerances& tol,
                            const MonotonePiece& piece, double level, Crossing& x) {
  if (pr.exact_hi && piece.ib == pr.n_split - 1 && std::abs(tol.u_end1 - level) <= tol.end_slack &&
      side(pr.nx, pr.ny, cv.p1, level) == 0) {
    x.t = 1;
    x.p = cv.p1;
    x.at_end = true;
    return true;
  }
  if (pr.exact_lo && piece.ia == 0 && std::abs(tol.u_end0 - level) <= tol.end_slack &&
      side(pr.nx, pr.ny, cv.p0, level) == 0) {
    x.t = 0;
    x.p = cv.p0;
    x.at_end = true;
    return true;
  }
  return false;
}

// One Newton step from the stream's second-order prediction (polynomial curves), accepted when
// its error bound is under tol_t; otherwise t is where the general iteration starts. Updates the
// stream's Taylor values at the point it evaluated.
inline bool predicted_root(const Curve& cv, const NormalProjection& pr, const RootTolerances& tol,
                           double sgn, double level, double lo_t, double hi_t, double& t,
                           RootStream& st, Crossing& x) {
  if (!st.have_taylor) return false;
  const double g = st.tu0 - level * st.tw0, g1 = st.tu1 - level * st.tw1,
               g2 = st.tu2 - level * st.tw2;
  const double inv_g1 = 1 / g1;
  const double dlt = -g * inv_g1;
  const double guess = st.t_taylor + dlt - 0.5 * g2 * dlt * dlt * inv_g1;
  if (!(guess > lo_t && guess < hi_t)) return false;
  t = guess;
  if (cv.rational || inv_g1 == 0) return false;
  double v0, v1, v2;
  eval2(pr.U, pr.degree, t, v0, v1, v2);
  const double gv = v0 - level;
  const double step = -gv / v1;
  const double tn = t + step;
  const double err = 0.5 * tol.m2 * step * step / std::abs(v1);
  st.tu0 = v0;
  st.tu1 = v1;
  st.tu2 = v2;
  st.t_taylor = t;
  if (err <= tol.tol_t && tn > lo_t && tn < hi_t && (gv * sgn <= 0 ? tn >= t : tn <= t)) {
    x.t = tn;
    x.p = point_at(cv, tn);
    return true;
  }
  return false;
}

// Bracketed Newton on g(t) = U(t) - level W(t) from t within (lo_t, hi_t) (sign(g) * sgn < 0
// before the root), stopped once the step, or its error bound, is under tol_t.
inline double bracketed_newton(const Curve& cv, const NormalProjection& pr,
                               const RootTolerances& tol, double sgn, double level, double lo_t,
                               double hi_t, double t, RootStream& st) {
  for (int iter = 0; iter < 100; ++iter) {
    eval2(pr.U, pr.degree, t, st.tu0, st.tu1, st.tu2);
    if (cv.rational) {
      eval2(cv.W, pr.degree, t, st.tw0, st.tw1, st.tw2);
    } else {
      st.tw0 = 1;
      st.tw1 = st.tw2 = 0;
    }
    st.t_taylor = t;
    st.have_taylor = true;
    const double g = st.tu0 - level * st.tw0, g1 = st.tu1 - level * st.tw1;
    if (g * sgn < 0)
      lo_t = t;
    else if (g * sgn > 0)
      hi_t = t;
    else
      break;
    const double step = -g / g1;
    const double tn = t + step;
    if (!(tn > lo_t && tn < hi_t)) {
      t = 0.5 * (lo_t + hi_t);
      if (hi_t - lo_t <= 1e-16) break;
      continue;
    }
    t = tn;
    if (std::abs(step) <= tol.tol_t || tol.m2 * step * step <= std::abs(g1) * tol.tol_t) break;
  }
  return t;
}

// The crossing of level k on the piece, between the last roots of the two streams (bound[0] from
// ta, bound[1] from tb); `from_low` says which end the stream starts from: an exact end point,
// the closed form for lines, a predicted Newton step, or the bracketed iteration, in that order.
inline Crossing solve_level(const Curve& cv, const NormalProjection& pr, const RootTolerances& tol,
                            const MonotonePiece& piece, double level_offset, int64_t k,
                            const double (&bound)[2], bool from_low, RootStream& st) {
  const double level = level_offset + double(k);
  Crossing x{k, 0, {}, piece.rising ? 1 : -1, false};
  if (crossing_at_end(cv, pr, tol, piece, level, x)) return x;
  if (pr.degree == 1 && !cv.rational) {
    x.t = std::clamp((level - pr.U[0]) / pr.U[1], piece.ta, piece.tb);
    x.p = point_at(cv, x.t);
    return x;
  }
  const double sgn = piece.rising ? 1.0 : -1.0;
  const double lo_t = bound[0], hi_t = bound[1];
  double t = from_low ? lo_t : hi_t;
  if (predicted_root(cv, pr, tol, sgn, level, lo_t, hi_t, t, st, x)) return x;
  x.t = bracketed_newton(cv, pr, tol, sgn, level, lo_t, hi_t, t, st);
  x.p = point_at(cv, x.t);
  return x;
}

// Lines, conics and short runs: the levels solved by two streams, one from each end of the piece,
// meeting in the middle (two independent dependency chains for the processor to overlap); the
// last roots of both streams bracket the rest.
template <class F>
uint64_t solve_from_both_ends(const Curve& cv, const NormalProjection& pr,
                              const RootTolerances& tol, const MonotonePiece& piece,
                              double level_offset, F& f) {
  RootStream streams[2];
  double bound[2] = {piece.ta, piece.tb};
  uint64_t count = 0;
  int64_t next_front = 0, next_back = piece.n_levels - 1;
  while (next_front <= next_back) {
    const Crossing x0 = solve_level(cv, pr, tol, piece, level_offset, piece.level_of(next_front++),
                                    bound, true, streams[0]);
    bound[0] = x0.t;
    Crossing x1{0, 0, {}, 0, false};
    const bool two = next_front <= next_back;
    if (two) {
      x1 = solve_level(cv, pr, tol, piece, level_offset, piece.level_of(next_back--), bound, false,
                       streams[1]);
      bound[1] = x1.t;
    }
    ++count;
    f(x0);
    if (two) {
      ++count;
      f(x1);
    }
  }
  return count;
}

// Polynomial curves: the first and last levels (which may pass through an end point) by the
// general solver; the levels between by a lean loop of fixed degree 3 (quadratics have a zero
// cubic term): prediction, one Newton step, its error bound; anything unusual (a prediction
// outside the bracket, an error over tol_t) goes to the general solver.
template <class F>
uint64_t solve_polynomial_run(const Curve& cv, const NormalProjection& pr,
                              const RootTolerances& tol, const MonotonePiece& piece,
                              double level_offset, F& f) {
  const int d = pr.degree;
  const double c0 = pr.U[0], c1 = pr.U[1], c2 = pr.U[2], c3 = d == 3 ? pr.U[3] : 0;
  const double X0 = cv.X[0], X1 = cv.X[1], X2 = cv.X[2], X3 = d == 3 ? cv.X[3] : 0;
  const double Y0 = cv.Y[0], Y1 = cv.Y[1], Y2 = cv.Y[2], Y3 = d == 3 ? cv.Y[3] : 0;
  const double tol_t = tol.tol_t;
  const double tb = piece.tb;
  const bool rising = piece.rising;
  RootStream st;
  double bound[2] = {piece.ta, piece.tb};
  uint64_t count = 0;
  {
    const Crossing x =
        solve_level(cv, pr, tol, piece, level_offset, piece.level_of(0), bound, true, st);
    bound[0] = x.t;
    ++count;
    f(x);
  }
  for (int64_t i = 1; i + 1 < piece.n_levels; ++i) {
    const int64_t k = piece.level_of(i);
    const double level = level_offset + double(k);
    const double lo_t = bound[0], hi_t = tb;
    if (st.have_taylor) {
      const double g = st.tu0 - level, g1 = st.tu1, g2 = st.tu2;
      const double dlt = -g / g1;
      const double t = st.t_taylor + dlt - 0.5 * g2 * dlt * dlt / g1;
      if (t > lo_t && t < hi_t) {
        const double v0 = ((c3 * t + c2) * t + c1) * t + c0;
        const double v1 = (3 * c3 * t + 2 * c2) * t + c1;
        const double v2 = 6 * c3 * t + 2 * c2;
        const double step = -(v0 - level) / v1;
        const double tn = t + step;
        st.t_taylor = t;
        st.tu0 = v0;
        st.tu1 = v1;
        st.tu2 = v2;
        // Newton's error after the step is g''(xi) e^2 / (2 g'), e (the error before it) about
        // the step: bounded with e <= 2 |step| and g'' within 6 |c3| 2 |step| of v2.
        const double e = 2 * std::abs(step);
        const double err = 0.5 * (std::abs(v2) + 6 * std::abs(c3) * e) * e * e;
        if (err <= tol_t * std::abs(v1) && tn > lo_t && tn < hi_t) {
          Crossing x{k,
                     tn,
                     {((X3 * tn + X2) * tn + X1) * tn + X0, ((Y3 * tn + Y2) * tn + Y1) * tn + Y0},
                     rising ? 1 : -1,
                     false};
          bound[0] = tn;
          ++count;
          f(x);
          continue;
        }
      }
    }
    const Crossing x = solve_level(cv, pr, tol, piece, level_offset, k, bound, true, st);
    bound[0] = x.t;
    ++count;
    f(x);
  }
  {
    const Crossing x = solve_level(cv, pr, tol, piece, level_offset,
                                   piece.level_of(piece.n_levels - 1), bound, true, st);
    ++count;
    f(x);
  }
  return count;
}

template <class F>
uint64_t for_each_crossing(const Curve& cv, double nx, double ny, double level_offset,
                           int64_t k_step, int64_t k_min, int64_t k_max, F&& f, double t_lo,
                           double t_hi) {
  const NormalProjection pr = project_on_normal(cv, nx, ny, t_lo, t_hi);
  const RootTolerances tol = root_tolerances(cv, pr);
  uint64_t count = 0;
  double u_prev = u_at(cv, pr, t_lo);
  for (int ia = 0; ia + 1 < pr.n_split; ++ia) {
    const double ua = u_prev, ub = u_at(cv, pr, pr.split[ia + 1]);
    u_prev = ub;
    if (ua == ub) continue;  // constant piece (a line along the family): no crossing
    MonotonePiece piece;
    if (!crossed_levels(cv, pr, level_offset, k_step, k_min, k_max, ia, ua, ub, piece)) continue;
    if (cv.rational || pr.degree < 2 || piece.n_levels < 3)
      count += solve_from_both_ends(cv, pr, tol, piece, level_offset, f);
    else
      count += solve_polynomial_run(cv, pr, tol, piece, level_offset, f);
  }
  return count;
}

}  // namespace topovox::raster2d::detail
