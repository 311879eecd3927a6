// The template body of for_each_crossing (included by curve.h).
#pragma once

#include <algorithm>
#include <cmath>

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

template <class F>
uint64_t for_each_crossing(const Curve& cv, double nx, double ny, double level_offset,
                           int64_t k_step, int64_t k_min, int64_t k_max, F&& f, double t_lo,
                           double t_hi) {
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
  split[n_split++] = t_lo;
  double roots[2];
  const int nr = d >= 2 ? quadratic_roots_in_unit(na, nb, nc, roots) : 0;
  for (int i = 0; i < nr; ++i)
    if (roots[i] > t_lo && roots[i] < t_hi) split[n_split++] = roots[i];
  split[n_split++] = t_hi;
  const bool exact_lo = t_lo == 0, exact_hi = t_hi == 1;  // the segment's own end points

  auto u_at = [&](double t) {
    const double u = eval(U, d, t);
    return cv.rational ? u / eval(cv.W, d, t) : u;
  };
  // Whether split point i is strictly below level index k (the ends by their exact points).
  auto below = [&](int i, int64_t k, double u) {
    const double level = level_offset + double(k);
    if (i == 0 && exact_lo) return side(nx, ny, cv.p0, level) < 0;
    if (i == n_split - 1 && exact_hi) return side(nx, ny, cv.p1, level) < 0;
    return u < level;
  };

  // Newton stops once a step moves the point by less than ~1e-9 pixel (the error after that step
  // is of the order of its square): `speed` bounds |dp/dt|.
  const double tol_t = 1e-9 / std::max(1.0, cv.speed);
  // A bound of |U''| over [0, 1] for polynomial curves (the error after a Newton step s is at
  // most about m2 s^2 / (2 |g'|)); conics stop on the step size alone.
  const double m2 = cv.rational ? INFINITY : 2 * std::abs(U[2]) + 6 * std::abs(U[3]);
  const double u_end0 = nx * cv.p0.x + ny * cv.p0.y, u_end1 = nx * cv.p1.x + ny * cv.p1.y;
  const double end_slack = 1e-9 * (std::abs(u_end0) + std::abs(u_end1) + 1);
  uint64_t count = 0;
  double u_prev = u_at(t_lo);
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
    // The levels in the order the curve meets them, L_0 .. L_{n-1}, are solved by two streams,
    // one from each end of the piece, meeting in the middle: two independent dependency chains
    // for the processor to overlap. Each keeps the Taylor values of U (and W) at the last point
    // it evaluated, for its next prediction. The last roots of both streams bracket the rest.
    struct Stream {
      bool have_taylor = false;
      double t_taylor = 0, tu0 = 0, tu1 = 0, tu2 = 0, tw0 = 1, tw1 = 0, tw2 = 0;
    };
    Stream streams[2];
    double bound[2] = {ta, tb};  // last root of stream 0 (from ta) and of stream 1 (from tb)
    const int64_t n_levels = (kl - kf) / k_step + 1;
    auto level_of = [&](int64_t i) { return rising ? kf + i * k_step : kl - i * k_step; };
    auto solve = [&](int64_t k, Stream& st) {
      const double level = level_offset + double(k);
      Crossing x{k, 0, {}, rising ? 1 : -1, false};
      const double lo_b = bound[0], hi_b = bound[1];
      // A level through an exact end point is crossed there.
      if (exact_hi && ib == n_split - 1 && std::abs(u_end1 - level) <= end_slack &&
          side(nx, ny, cv.p1, level) == 0) {
        x.t = 1;
        x.p = cv.p1;
        x.at_end = true;
        return x;
      }
      if (exact_lo && ia == 0 && std::abs(u_end0 - level) <= end_slack &&
          side(nx, ny, cv.p0, level) == 0) {
        x.t = 0;
        x.p = cv.p0;
        x.at_end = true;
        return x;
      }
      if (d == 1 && !cv.rational) {
        x.t = std::clamp((level - U[0]) / U[1], ta, tb);
        x.p = point_at(cv, x.t);
        return x;
      }
      // Bracketed Newton on g(t) = U(t) - level W(t) (sign(g) * sgn < 0 before the root),
      // started from a second-order prediction off the stream's Taylor values, and stopped once
      // the error after the step, at most about m2 s^2 / (2 |g'|) for a step s, is below tol_t:
      // about one evaluation per crossing along a smooth piece.
      double lo_t = lo_b, hi_t = hi_b;
      double t = &st == &streams[0] ? lo_b : hi_b;
      double inv_g1 = 0;  // 1 / g' at the Taylor point (0: no prediction)
      if (st.have_taylor) {
        const double g = st.tu0 - level * st.tw0, g1 = st.tu1 - level * st.tw1,
                     g2 = st.tu2 - level * st.tw2;
        inv_g1 = 1 / g1;
        const double dlt = -g * inv_g1;
        const double guess = st.t_taylor + dlt - 0.5 * g2 * dlt * dlt * inv_g1;
        if (guess > lo_t && guess < hi_t)
          t = guess;
        else
          inv_g1 = 0;
      }
      if (inv_g1 != 0 && !cv.rational) {
        // One Newton step from the prediction, accepted when its error bound is under tol_t.
        double v0, v1, v2;
        eval2(U, d, t, v0, v1, v2);
        const double g = v0 - level;
        const double step = -g / v1;
        const double tn = t + step;
        const double err = 0.5 * m2 * step * step / std::abs(v1);
        st.tu0 = v0;
        st.tu1 = v1;
        st.tu2 = v2;
        st.t_taylor = t;
        if (err <= tol_t && tn > lo_t && tn < hi_t && (g * sgn <= 0 ? tn >= t : tn <= t)) {
          x.t = tn;
          x.p = point_at(cv, tn);
          return x;
        }
      }
      for (int iter = 0; iter < 100; ++iter) {
        eval2(U, d, t, st.tu0, st.tu1, st.tu2);
        if (cv.rational) {
          eval2(cv.W, d, t, st.tw0, st.tw1, st.tw2);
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
        if (std::abs(step) <= tol_t || m2 * step * step <= std::abs(g1) * tol_t) break;
      }
      x.t = t;
      x.p = point_at(cv, t);
      return x;
    };
    if (cv.rational || d < 2 || n_levels < 3) {
      // Lines, conics and short runs: the general solver, from both ends.
      int64_t next_front = 0, next_back = n_levels - 1;
      while (next_front <= next_back) {
        const Crossing x0 = solve(level_of(next_front++), streams[0]);
        bound[0] = x0.t;
        Crossing x1{0, 0, {}, 0, false};
        const bool two = next_front <= next_back;
        if (two) {
          x1 = solve(level_of(next_back--), streams[1]);
          bound[1] = x1.t;
        }
        ++count;
        f(x0);
        if (two) {
          ++count;
          f(x1);
        }
      }
      continue;
    }
    // Polynomial curves: the first and last levels (which may pass through an end point) by the
    // general solver; the levels between by a lean loop of fixed degree 3 (quadratics have a zero
    // cubic term): prediction, one Newton step, its error bound; anything unusual (a prediction
    // outside the bracket, an error over tol_t) goes to the general solver.
    const double c0 = U[0], c1 = U[1], c2 = U[2], c3 = d == 3 ? U[3] : 0;
    const double X0 = cv.X[0], X1 = cv.X[1], X2 = cv.X[2], X3 = d == 3 ? cv.X[3] : 0;
    const double Y0 = cv.Y[0], Y1 = cv.Y[1], Y2 = cv.Y[2], Y3 = d == 3 ? cv.Y[3] : 0;
    Stream& st = streams[0];
    {
      const Crossing x = solve(level_of(0), st);
      bound[0] = x.t;
      ++count;
      f(x);
    }
    for (int64_t i = 1; i + 1 < n_levels; ++i) {
      const int64_t k = level_of(i);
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
      const Crossing x = solve(k, st);
      bound[0] = x.t;
      ++count;
      f(x);
    }
    {
      const Crossing x = solve(level_of(n_levels - 1), st);
      ++count;
      f(x);
    }
  }
  return count;
}

}  // namespace topovox::raster2d::detail
