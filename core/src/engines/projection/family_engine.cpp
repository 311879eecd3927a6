// The projection engine for every segment target and for foam, on triangles and quads (a quad
// is its two triangles, split as Embree splits it).
//
// Segment targets: a target's segments lie on families of parallel lattice lines
// (lattice_lines.h). Each triangle is projected along each family's direction onto the plane
// w = 0, where the family's lines are the integer points (x, y) (even points only for
// single-diagonal). The lines inside the projected triangle are exactly the lines that cross
// it; the crossing's depth w along the line names the piece and so the voxel. It is the paper's
// single-projection idea (section 5.2.2) applied to every family instead of one, with no ray
// tracing at all. Decisions are exact: a line within rounding of the projected triangle's
// boundary is settled by the perturbed containment test, and a depth within rounding of a piece
// end by the exact side test and the perturbation's tie rule, as in the other engines. Every
// "clearly inside / clearly outside / clearly inside a piece" call has an error bound far above
// double rounding (see the tolerances below), so the result equals the exact oracle's.
//
// Foam: every voxel near a triangle's plane (for_each_voxel_near_triangle) tests its six seeded
// segments against the triangle directly (the same points as the Embree engine's short rays).
#include <algorithm>
#include <cmath>
#include <limits>

#include "engines/engine.h"
#include "engines/piece_marks.h"
#include "engines/voxels_near.h"
#include "exact/expansion.h"
#include "exact/foam_points.h"
#include "exact/lattice_lines.h"

namespace topovox::detail {
namespace {

using exact::Expansion;

struct Triangle {
  std::array<double, 3> p[3];
  double n[3];   // (p1 - p0) x (p2 - p0)
  double n1;     // |n|_1
  double scale;  // |p1 - p0|_1 * |p2 - p0|_1: bounds the rounding error of n
};

Triangle make_triangle(const LatticeGeometry& g, const uint32_t v[3]) {
  Triangle t;
  for (int i = 0; i < 3; ++i) t.p[i] = g.vertex(v[i]);
  double e1[3], e2[3];
  for (int i = 0; i < 3; ++i) e1[i] = t.p[1][i] - t.p[0][i], e2[i] = t.p[2][i] - t.p[0][i];
  t.n[0] = e1[1] * e2[2] - e1[2] * e2[1];
  t.n[1] = e1[2] * e2[0] - e1[0] * e2[2];
  t.n[2] = e1[0] * e2[1] - e1[1] * e2[0];
  t.n1 = std::fabs(t.n[0]) + std::fabs(t.n[1]) + std::fabs(t.n[2]);
  t.scale = (std::fabs(e1[0]) + std::fabs(e1[1]) + std::fabs(e1[2])) *
            (std::fabs(e2[0]) + std::fabs(e2[1]) + std::fabs(e2[2]));
  return t;
}

constexpr double kInf = std::numeric_limits<double>::infinity();

// Values of x with lo <= c0 + c1 * x <= hi, intersected into [xl, xh].
inline void clip_linear(double c0, double c1, double lo, double hi, double& xl, double& xh) {
  if (c1 == 0) {
    if (c0 < lo || c0 > hi) xl = kInf, xh = -kInf;
    return;
  }
  double a = (lo - c0) / c1, b = (hi - c0) / c1;
  if (c1 < 0) std::swap(a, b);
  xl = std::max(xl, a);
  xh = std::min(xh, b);
}

// A triangle projected along a line family (FamilyEngine::project): vertices in line
// coordinates, the edge functions E_i(x, y) = A_i (x - qx_i) + B_i (y - qy_i) (> 0 inside) with
// their tolerances, and the crossing depth w = (row_const + n_b (p0_b - offb - y) - n_a x) * inv
// with its error bound errw (depth_ok: small enough for the double fast path) and piece-end
// tolerance wtol.
struct Projection {
  double offa, offb;
  double qx[3], qy[3];
  double ymin, ymax, ext;
  double A[3], B[3], tol[3], invA[3];
  double inv, errw, wtol, row_const;
  bool depth_ok;
};

// The rows of a projection that can mark voxels of a tile, and the tile's bounds to clip them to
// (clip: the triangle reaches past the tile).
struct RowWindow {
  int64_t W0, W1, A0, A1, B0, B1;
  bool clip;
  double xl_tile, xh_tile;
  int64_t y0, y1;
};

class FamilyEngine final : public TileEngine {
 public:
  FamilyEngine(const LatticeGeometry& g, Target target, uint64_t foam_seed)
      : g_(g),
        families_(line_families(target)),
        foam_(target == Target::kFoam),
        points_(foam_seed) {}

  void process(const TileJob& job, TileGrid& out, TileCounters& /*counters*/,
               const CancelToken* cancel) const override {
    size_t n = 0;
    for (uint32_t p : job.primitives) {
      if (cancel && (++n & 255) == 0) cancel->check();
      if (g_.kind_of(p) == PrimitiveKind::kShape) {
        shape(g_.shape(p), job, out, cancel);
        continue;
      }
      uint32_t tri[2][3];
      const int count = primitive_triangles(g_, p, tri);
      for (int t = 0; t < count; ++t) {
        const Triangle T = make_triangle(g_, tri[t]);
        if (foam_) {
          foam(T, tri[t], job, out);
          continue;
        }
        for (const LineFamily& f : families_) raster(T, f, job, out);
      }
    }
  }

 private:
  // --- segment targets ---------------------------------------------------------------------------

  void raster(const Triangle& T, const LineFamily& f, const TileJob& job, TileGrid& out) const {
    Projection p;
    if (!project(T, f, p)) return;
    RowWindow win;
    if (!tile_window(T, f, job, p, win)) return;
    for (int64_t y = win.y0; y <= win.y1; y += f.stride) raster_row(T, f, p, win, y, out);
  }

  // The triangle projected along f onto the plane w = 0, in line coordinates: its edges as
  // inside tests with tolerances, and the crossing depth along each line. False when the
  // family's lines are parallel to the triangle (they never meet it).
  bool project(const Triangle& T, const LineFamily& f, Projection& p) const {
    const double maxc = g_.max_coordinate;
    const int w = f.w, a = f.a, b = f.b;
    p.offa = f.offset(a), p.offb = f.offset(b);
    // Projected vertices in line coordinates: line (x, y) passes through (x + offa, y + offb) at
    // w = 0.
    for (int i = 0; i < 3; ++i) {
      p.qx[i] = T.p[i][a] - f.da * T.p[i][w] - p.offa;
      p.qy[i] = T.p[i][b] - f.db * T.p[i][w] - p.offb;
    }
    const double* qx = p.qx;
    const double* qy = p.qy;
    const double xmin = std::min({qx[0], qx[1], qx[2]}), xmax = std::max({qx[0], qx[1], qx[2]});
    p.ymin = std::min({qy[0], qy[1], qy[2]}), p.ymax = std::max({qy[0], qy[1], qy[2]});
    p.ext = (xmax - xmin) + (p.ymax - p.ymin) + 2;
    // q is within about 2 ulp of (1 + maxc) of its exact value; every tolerance below is a
    // hundred times the error bound it covers.
    const double qerr = 1e-13 * (1 + maxc);

    // Orientation of the projection (the sign of n.D): exact when the double is not clearly
    // nonzero. Zero: the family's lines are parallel to the triangle and never meet it.
    const double area = (qx[1] - qx[0]) * (qy[2] - qy[0]) - (qy[1] - qy[0]) * (qx[2] - qx[0]);
    int sigma = area > 0 ? 1 : -1;
    if (std::fabs(area) <= qerr * (p.ext + 1) * (p.ext + 1)) {
      sigma = exact_orientation(T, f);
      if (sigma == 0) return false;
    }
    for (int i = 0; i < 3; ++i) {
      const int j = (i + 1) % 3;
      p.A[i] = -sigma * (qy[j] - qy[i]);
      p.B[i] = sigma * (qx[j] - qx[i]);
      p.tol[i] = qerr * (std::fabs(p.A[i]) + std::fabs(p.B[i]) + p.ext);
      p.invA[i] = p.A[i] != 0 ? 1 / p.A[i] : 0;
    }

    // Depth along line (x, y): w = (n . (p0 - X)) / (n . D), X = (x + offa, y + offb, 0).
    const double* n = T.n;
    const double nD = n[w] + f.da * n[a] + f.db * n[b];
    p.inv = nD != 0 ? 1 / nD : 0;
    p.errw = nD != 0 ? 1e-13 * (T.n1 + T.scale) * (2 + maxc + p.ext) / std::fabs(nD) : kInf;
    p.depth_ok = p.errw < 0.25;
    p.wtol = std::max(1e-11 * (1 + maxc), p.errw);
    const double* p0 = T.p[0].data();
    p.row_const = n[a] * (p0[a] - p.offa) + n[w] * p0[w];
    return true;
  }

  // The part of the projection that can mark voxels of this tile (a superset, by two voxels):
  // the rows to visit and, when the triangle reaches past the tile, the clip of each row. False
  // when the triangle's w range misses the tile.
  bool tile_window(const Triangle& T, const LineFamily& f, const TileJob& job, const Projection& p,
                   RowWindow& win) const {
    const int w = f.w, a = f.a, b = f.b;
    win.W0 = job.origin[w], win.W1 = win.W0 + job.size[w];
    win.A0 = job.origin[a], win.A1 = win.A0 + job.size[a];
    win.B0 = job.origin[b], win.B1 = win.B0 + job.size[b];
    const double pwmin = std::min({T.p[0][w], T.p[1][w], T.p[2][w]});
    const double pwmax = std::max({T.p[0][w], T.p[1][w], T.p[2][w]});
    const double wl = std::max(pwmin, double(win.W0) - 2);
    const double wh = std::min(pwmax, double(win.W1) + 2);
    if (wl > wh) return false;
    win.clip = false;
    for (int i = 0; i < 3; ++i) {
      const double lo = std::min({T.p[0][i], T.p[1][i], T.p[2][i]});
      const double hi = std::max({T.p[0][i], T.p[1][i], T.p[2][i]});
      win.clip = win.clip || lo < double(job.origin[i]) - 1 ||
                 hi > double(job.origin[i] + job.size[i]) + 1;
    }
    auto range = [](double lo, double hi, double off, int d, double wlo, double whi, double& rl,
                    double& rh) {  // line coordinates whose crossing at w in [wlo, whi] is in range
      rl = lo - off - std::max(d * wlo, d * whi);
      rh = hi - off - std::min(d * wlo, d * whi);
    };
    win.xl_tile = -kInf, win.xh_tile = kInf;
    double yl = p.ymin, yh = p.ymax;
    if (win.clip) {
      double r0, r1;
      range(double(win.A0) - 2, double(win.A1) + 2, p.offa, f.da, wl, wh, win.xl_tile, win.xh_tile);
      range(double(win.B0) - 2, double(win.B1) + 2, p.offb, f.db, wl, wh, r0, r1);
      yl = std::max(yl, r0);
      yh = std::min(yh, r1);
    }
    const double slack = 1e-9 * (1 + g_.max_coordinate + p.ext);
    win.y0 = int64_t(std::ceil(yl - slack)), win.y1 = int64_t(std::floor(yh + slack));
    if (f.stride == 2 && (win.y0 & 1)) ++win.y0;
    return true;
  }

  // The lines of row y inside the projection: each marks the piece its crossing lies in, decided
  // in double when the line is clearly inside and the depth clearly inside a piece, else by
  // resolve().
  void raster_row(const Triangle& T, const LineFamily& f, const Projection& p, const RowWindow& win,
                  int64_t y, TileGrid& out) const {
    const int a = f.a, b = f.b;
    const double* n = T.n;
    const double* p0 = T.p[0].data();
    const double* A = p.A;
    const double* B = p.B;
    const double* tol = p.tol;
    const double yd = double(y);
    // Edge i: E_i(x) = A_i (x - qx_i) + B_i (y - qy_i) > 0 inside. `lo..hi`: where E_i >= -tol
    // for all i (lines to visit); `clo..chi`: where E_i > tol for all i (clearly inside).
    double lo = win.xl_tile, hi = win.xh_tile, clo = -kInf, chi = kInf;
    bool row_boundary = false;
    for (int i = 0; i < 3; ++i) {
      const double s = B[i] * (yd - p.qy[i]);
      if (A[i] == 0) {
        if (s < -tol[i]) return;
        row_boundary = row_boundary || s <= tol[i];
        continue;
      }
      // (The inverse is off by an ulp; e below is far larger.)
      const double xi = p.qx[i] - (s + tol[i]) * p.invA[i];
      const double xc = p.qx[i] + (tol[i] - s) * p.invA[i];
      const double e = 1e-12 * (1 + std::fabs(xi) + std::fabs(xc));
      if (A[i] > 0) {
        lo = std::max(lo, xi - e);
        clo = std::max(clo, xc + e);
      } else {
        hi = std::min(hi, xi + e);
        chi = std::min(chi, xc - e);
      }
    }
    const double cr = p.row_const + n[b] * (p0[b] - p.offb - yd);  // w = (cr - n_a x) / nD
    if (win.clip && p.depth_ok) {
      const double c0 = cr * p.inv, c1 = -n[a] * p.inv;
      clip_linear(c0, c1, double(win.W0) - 2, double(win.W1) + 2, lo, hi);
      clip_linear(p.offa + f.da * c0, 1 + f.da * c1, double(win.A0) - 2, double(win.A1) + 2, lo,
                  hi);
      clip_linear(yd + p.offb + f.db * c0, f.db * c1, double(win.B0) - 2, double(win.B1) + 2, lo,
                  hi);
    }
    if (!(lo <= hi) || !std::isfinite(lo) || !std::isfinite(hi)) return;
    int64_t x0 = int64_t(std::ceil(lo)), x1 = int64_t(std::floor(hi));
    if (f.stride == 2 && (x0 & 1)) ++x0;
    for (int64_t x = x0; x <= x1; x += f.stride) {
      const double xd = double(x);
      bool boundary = row_boundary || xd < clo || xd > chi;
      if (boundary) {
        bool outside = false, inside = true;
        for (int i = 0; i < 3; ++i) {
          const double E = A[i] * (xd - p.qx[i]) + B[i] * (yd - p.qy[i]);
          outside = outside || E < -tol[i];
          inside = inside && E > tol[i];
        }
        if (outside) continue;
        boundary = !inside;
      }
      const double wd = (cr - n[a] * xd) * p.inv;
      if (!boundary && p.depth_ok) {
        const double fl = std::floor(wd), frac = wd - fl;
        if (frac > p.wtol && frac < 1 - p.wtol) {  // the common case
          mark_pieces(out, f, x, y, 0, {int64_t(fl), int64_t(fl)});
          continue;
        }
      }
      mark_pieces(out, f, x, y, 0, resolve(T, f, x, y, wd, p.errw, p.wtol, boundary));
    }
  }

  // The exact sign of the projected triangle's orientation in line coordinates.
  static int exact_orientation(const Triangle& T, const LineFamily& f) {
    Expansion q[3][2];
    for (int i = 0; i < 3; ++i) {
      q[i][0] = Expansion::difference(T.p[i][f.a], f.da * T.p[i][f.w]);
      q[i][1] = Expansion::difference(T.p[i][f.b], f.db * T.p[i][f.w]);
    }
    return ((q[1][0] - q[0][0]) * (q[2][1] - q[0][1]) - (q[1][1] - q[0][1]) * (q[2][0] - q[0][0]))
        .sign();
  }

  // The pieces of line (x, y) owned by the triangle when the fast path cannot decide: the line
  // is near the boundary (perturbed containment decides whether it crosses at all), the depth is
  // near a piece end (exact side test, then the tie rule), or the depth is ill-conditioned
  // (exact search over the piece ends).
  PieceRange resolve(const Triangle& T, const LineFamily& f, int64_t x, int64_t y, double wd,
                     double errw, double wtol, bool boundary) const {
    const double *p0 = T.p[0].data(), *p1 = T.p[1].data(), *p2 = T.p[2].data();
    double X[3], D[3];
    f.point(x, y, 0, X);
    f.direction(D);
    if (boundary && !perturbed_line_meets_triangle(X, D, p0, p1, p2)) return {0, -1};
    auto at = [&](int64_t k, double Xk[3]) {
      for (int i = 0; i < 3; ++i) Xk[i] = X[i] + double(k) * D[i];
    };
    auto tie = [&](int64_t k, const double Xk[3]) -> PieceRange {
      if (!boundary && !perturbed_line_meets_triangle(Xk, D, p0, p1, p2)) return {0, -1};
      return exact_tie_pieces(k, p0, p1, p2, D);
    };
    double Xk[3];
    if (errw < 0.25) {
      const double r = std::nearbyint(wd);
      if (std::fabs(wd - r) > wtol) {
        const int64_t k = int64_t(std::floor(wd));
        return {k, k};
      }
      const int64_t k = int64_t(r);
      at(k, Xk);
      const int side = crossing_side(p0, p1, p2, Xk, D);
      if (side == 1) return {k, k};
      if (side == -1) return {k - 1, k - 1};
      if (side == 2) return {0, -1};
      return tie(k, Xk);
    }
    // The crossing's depth lies within the triangle's extent along w: bisect on the exact side
    // of the piece ends (the side is +1 before the crossing and -1 after it).
    const int w = f.w;
    int64_t lo = int64_t(std::floor(std::min({p0[w], p1[w], p2[w]}))) - 1;
    int64_t hi = int64_t(std::ceil(std::max({p0[w], p1[w], p2[w]}))) + 1;
    while (hi - lo > 1) {  // side(lo) >= 0 > side(hi)
      const int64_t mid = lo + (hi - lo) / 2;
      at(mid, Xk);
      const int side = crossing_side(p0, p1, p2, Xk, D);
      if (side == 2) return {0, -1};
      if (side >= 0)
        lo = mid;
      else
        hi = mid;
    }
    at(lo, Xk);
    const int side = crossing_side(p0, p1, p2, Xk, D);
    if (side == 2) return {0, -1};
    if (side == 0) return tie(lo, Xk);
    return {lo, lo};
  }

  // --- foam ---------------------------------------------------------------------------------

  void foam(const Triangle& T, const uint32_t tri[3], const TileJob& job, TileGrid& out) const {
    const double* n = T.n;
    const double d = n[0] * T.p[0][0] + n[1] * T.p[0][1] + n[2] * T.p[0][2];
    // Plane side of a point, with a tolerance far above its rounding (segments are at most two
    // voxels long, so a sign change anywhere near the plane is passed on to the full test).
    const double tol = 1e-9 * (T.n1 + T.scale) * (1 + g_.max_coordinate);
    auto side = [&](const double q[3]) {
      const double s = n[0] * q[0] + n[1] * q[1] + n[2] * q[2] - d;
      return s > tol ? 1 : s < -tol ? -1 : 0;
    };
    for_each_voxel_near_triangle(g_, tri, job.origin, job.size,
                                 [&](int64_t x, int64_t y, int64_t z) {
                                   if (out.test(x, y, z)) return;
                                   const int64_t v[3] = {x, y, z};
                                   double c[3];
                                   points_.centre(v, c);
                                   const int sc = side(c);
                                   for (int a = 0; a < 3; ++a)
                                     for (int s = 0; s <= 1; ++s) {
                                       double q[3];
                                       points_.face(v, a, s, q);
                                       if (sc != 0 && side(q) == sc) continue;
                                       if (segment_meets(T, c, q)) {
                                         out.mark(x, y, z);
                                         return;
                                       }
                                     }
                                 });
  }

  // Whether segment [c, q] meets the triangle, inclusive at both ends and on the triangle's
  // boundary within rounding (conservative: a contact exactly at the shared face point keeps both
  // voxels); a segment in the triangle's plane is kept when it meets the triangle's bounds.
  static bool segment_meets(const Triangle& T, const double c[3], const double q[3]) {
    const double dir[3] = {q[0] - c[0], q[1] - c[1], q[2] - c[2]};
    double s, nn[3];
    const Hit h = line_triangle(c, dir, T.p[0].data(), T.p[1].data(), T.p[2].data(), s, nn);
    if (h == Hit::kParallel) {
      for (int i = 0; i < 3; ++i) {
        const double lo = std::min({T.p[0][i], T.p[1][i], T.p[2][i]});
        const double hi = std::max({T.p[0][i], T.p[1][i], T.p[2][i]});
        if (std::max(c[i], q[i]) < lo || std::min(c[i], q[i]) > hi) return false;
      }
      const double dist =
          nn[0] * (c[0] - T.p[0][0]) + nn[1] * (c[1] - T.p[0][1]) + nn[2] * (c[2] - T.p[0][2]);
      return std::fabs(dist) <= 1e-9 * (T.n1 + T.scale);
    }
    return h != Hit::kOutside && s >= -1e-9 && s <= 1 + 1e-9;
  }

  // --- analytic and user primitives ------------------------------------------------------------

  void shape(const LatticeShape& s, const TileJob& job, TileGrid& out,
             const CancelToken* cancel) const {
    double lo[3], hi[3];  // the tile, grown by a voxel
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::max(s.lo[a], double(job.origin[a]) - 1);
      hi[a] = std::min(s.hi[a], double(job.origin[a] + job.size[a]) + 1);
      if (lo[a] > hi[a]) return;
    }
    if (!s.prim->may_meet(g_.world_box(lo, hi))) return;
    if (foam_) {
      shape_foam(s, job, out, cancel);
      return;
    }
    for (const LineFamily& f : families_) {
      if (s.quadric)
        quadric_lines(s, f, job, out, cancel);
      else
        shape_lines(s, f, job, out, cancel);
    }
  }

  // Spheres and ellipsoids: on line (x, y) the crossing solves A t^2 + B t + C = 0 with A fixed
  // per family and B, C polynomials in x; per row the lines with a positive discriminant form
  // one interval, found in closed form, so only lines that cross are visited.
  void quadric_lines(const LatticeShape& s, const LineFamily& f, const TileJob& job, TileGrid& out,
                     const CancelToken* cancel) const {
    const int a = f.a, b = f.b;
    double wl, wh, D[3];
    if (!w_range(s, f, job, wl, wh)) return;
    f.direction(D);
    const double* Q = s.Q;
    auto qf = [&](const double u[3], const double v[3]) {  // u^T Q v
      double r = 0;
      for (int i = 0; i < 3; ++i)
        r += u[i] * (Q[3 * i] * v[0] + Q[3 * i + 1] * v[1] + Q[3 * i + 2] * v[2]);
      return r;
    };
    double ea[3] = {0, 0, 0};
    ea[a] = 1;
    const double A = qf(D, D);
    if (!(A > 0)) return;
    const double B1 = 2 * qf(D, ea), C2 = qf(ea, ea);
    double xl, xh, yl, yh;
    if (!line_range(s, f, job, a, f.da, wl, wh, xl, xh) ||
        !line_range(s, f, job, b, f.db, wl, wh, yl, yh))
      return;
    int64_t y0 = int64_t(std::ceil(yl));
    const int64_t y1 = int64_t(std::floor(yh));
    if (f.stride == 2) y0 += y0 & 1;
    for (int64_t y = y0; y <= y1; y += f.stride) {
      if (cancel && (y & 63) == 0) cancel->check();
      double X0[3];
      f.point(0, y, 0, X0);
      const double q0[3] = {X0[0] - s.c[0], X0[1] - s.c[1], X0[2] - s.c[2]};
      // B(x) = B0 + B1 x, C(x) = C0 + C1 x + C2 x^2; disc = B^2 - 4 A C.
      const double B0 = 2 * qf(D, q0), C0 = qf(q0, q0) - 1, C1 = 2 * qf(ea, q0);
      const double al = B1 * B1 - 4 * A * C2, be = 2 * B0 * B1 - 4 * A * C1,
                   ga = B0 * B0 - 4 * A * C0;
      double lo = xl, hi = xh;
      if (al < 0) {
        const double d2 = be * be - 4 * al * ga;
        if (!(d2 > 0)) continue;
        const double sq = std::sqrt(d2);
        double r1 = (-be + sq) / (2 * al), r2 = (-be - sq) / (2 * al);
        if (r1 > r2) std::swap(r1, r2);
        lo = std::max(lo, r1 - 1), hi = std::min(hi, r2 + 1);  // a line of slack each side
      }
      if (!(lo <= hi)) continue;
      int64_t x0 = int64_t(std::ceil(lo));
      const int64_t x1 = int64_t(std::floor(hi));
      if (f.stride == 2) x0 += x0 & 1;
      for (int64_t x = x0; x <= x1; x += f.stride) {
        const double xd = double(x);
        const double Bx = B0 + B1 * xd, Cx = C0 + (C1 + C2 * xd) * xd;
        const double disc = Bx * Bx - 4 * A * Cx;
        if (!(disc > 0)) continue;  // a tangent line crosses nothing
        const double sq = std::sqrt(disc);
        const double qq = -0.5 * (Bx + std::copysign(sq, Bx));
        const double roots[2] = {qq / A, Cx / qq};
        for (double t : roots) {
          if (t < wl || t > wh) continue;
          double L[3];
          f.point(x, y, 0, L);
          const double p[3] = {L[0] + t * D[0] - s.c[0], L[1] + t * D[1] - s.c[1],
                               L[2] + t * D[2] - s.c[2]};
          const Vec3d nrm{Q[0] * p[0] + Q[1] * p[1] + Q[2] * p[2],
                          Q[3] * p[0] + Q[4] * p[1] + Q[5] * p[2],
                          Q[6] * p[0] + Q[7] * p[1] + Q[8] * p[2]};
          mark_pieces(out, f, x, y, 0, shape_piece(t, nrm, D));
        }
      }
    }
  }

  // The w range [wl, wh] where the shape's crossings can mark voxels of the tile (a voxel of
  // slack).
  static bool w_range(const LatticeShape& s, const LineFamily& f, const TileJob& job, double& wl,
                      double& wh) {
    wl = std::max(s.lo[f.w], double(job.origin[f.w]) - 1);
    wh = std::min(s.hi[f.w], double(job.origin[f.w] + job.size[f.w]) + 1);
    return wl <= wh;
  }

  // Line coordinates [l, h] along `axis` (a or b of f) whose line meets the shape's and the tile's
  // range on that axis (grown by a voxel) for some w in [wl, wh]: x + offset + d * w in range.
  static bool line_range(const LatticeShape& s, const LineFamily& f, const TileJob& job, int axis,
                         int d, double wl, double wh, double& l, double& h) {
    const double lo = std::max(s.lo[axis], double(job.origin[axis]) - 1);
    const double hi = std::min(s.hi[axis], double(job.origin[axis] + job.size[axis]) + 1);
    l = lo - f.offset(axis) - std::max(d * wl, d * wh);
    h = hi - f.offset(axis) - std::min(d * wl, d * wh);
    return l <= h;
  }

  // Every line of family f that can cross the shape inside the tile, intersected in closed form;
  // every crossing marks its piece, a crossing within rounding of a piece end by the tie rule on
  // the surface's normal.
  void shape_lines(const LatticeShape& s, const LineFamily& f, const TileJob& job, TileGrid& out,
                   const CancelToken* cancel) const {
    const int a = f.a, b = f.b;
    double wl, wh, D[3];
    if (!w_range(s, f, job, wl, wh)) return;
    f.direction(D);
    double xl, xh, yl, yh;
    if (!line_range(s, f, job, a, f.da, wl, wh, xl, xh) ||
        !line_range(s, f, job, b, f.db, wl, wh, yl, yh))
      return;
    int64_t x0 = int64_t(std::ceil(xl)), y0 = int64_t(std::ceil(yl));
    const int64_t x1 = int64_t(std::floor(xh)), y1 = int64_t(std::floor(yh));
    if (f.stride == 2) x0 += x0 & 1, y0 += y0 & 1;
    const Vec3d dir{g_.voxel_size * D[0], g_.voxel_size * D[1], g_.voxel_size * D[2]};
    struct Hits final : LineHits {
      const LineFamily* f;
      const double* D;
      TileGrid* out;
      int64_t x, y;
      void hit(double t, const Vec3d& n) override {
        mark_pieces(*out, *f, x, y, 0, shape_piece(t, n, D));
      }
    } hits;
    hits.f = &f, hits.D = D, hits.out = &out;
    // A quadtree over the tile's lines: a block of lines is skipped when the surface surely
    // misses the (sheared) box it sweeps over the tile's w range, and split until it is small;
    // only the lines that pass near the surface are intersected. (Splitting w as well costs more
    // than it saves: the boxes' reach grows the shell of kept blocks past their size.)
    auto block_box = [&](int64_t xb, int64_t xe, int64_t yb, int64_t ye) {
      double lo[3], hi[3];
      lo[f.w] = wl - 1, hi[f.w] = wh + 1;
      lo[a] = double(xb) + f.offset(a) + std::min(f.da * wl, f.da * wh) - 1;
      hi[a] = double(xe) + f.offset(a) + std::max(f.da * wl, f.da * wh) + 1;
      lo[b] = double(yb) + f.offset(b) + std::min(f.db * wl, f.db * wh) - 1;
      hi[b] = double(ye) + f.offset(b) + std::max(f.db * wl, f.db * wh) + 1;
      return g_.world_box(lo, hi);
    };
    const int64_t st = f.stride;
    auto visit = [&](auto&& self, int64_t xb, int64_t xe, int64_t yb, int64_t ye) -> void {
      if (!s.prim->may_meet(block_box(xb, xe, yb, ye))) return;
      if (xe - xb <= 3 * st && ye - yb <= 3 * st) {
        for (int64_t y = yb; y <= ye; y += st)
          for (int64_t x = xb; x <= xe; x += st) {
            double X[3];
            f.point(x, y, 0, X);
            hits.x = x, hits.y = y;
            s.prim->intersect(g_.world(X), dir, wl, wh, hits);
          }
        return;
      }
      // Split the longer side at a line of the family's stride.
      if (xe - xb >= ye - yb) {
        const int64_t xm = xb + ((xe - xb) / (2 * st)) * st;
        self(self, xb, xm, yb, ye);
        self(self, xm + st, xe, yb, ye);
      } else {
        const int64_t ym = yb + ((ye - yb) / (2 * st)) * st;
        self(self, xb, xe, yb, ym);
        self(self, xb, xe, ym + st, ye);
      }
    };
    if (cancel) cancel->check();
    if (x0 <= x1 && y0 <= y1) visit(visit, x0, x1 - (x1 - x0) % st, y0, y1 - (y1 - y0) % st);
  }

  // Foam on a shape: the candidate voxels are those the surface may meet; each tests its six
  // seeded segments.
  void shape_foam(const LatticeShape& s, const TileJob& job, TileGrid& out,
                  const CancelToken* cancel) const {
    if (cancel) cancel->check();
    for_each_voxel_near_shape(g_, s, job.origin, job.size, [&](int64_t x, int64_t y, int64_t z) {
      if (out.test(x, y, z)) return;
      const int64_t v[3] = {x, y, z};
      if (foam_segments_meet(g_, points_, *s.prim, v)) out.mark(x, y, z);
    });
  }

  const LatticeGeometry& g_;
  std::vector<LineFamily> families_;
  bool foam_;
  FoamPoints points_;
};

}  // namespace

std::unique_ptr<TileEngine> make_family_projection_engine(const LatticeGeometry& g, Target target,
                                                          uint64_t foam_seed) {
  return std::make_unique<FamilyEngine>(g, target, foam_seed);
}

}  // namespace topovox::detail
