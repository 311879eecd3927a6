// The paper's single 2D projection algorithm for the crosshair target on triangles
// (section 5.2.2): each triangle is rasterized along its dominant normal axis. Pixel centres it
// covers give the voxel at the triangle's depth (the crosshair arm along that axis); at pixels
// it only partly covers, the two in-plane arms are tested from the triangle's extent on the
// pixel's bisectors. Ties follow the same perturbation rule as the Embree engine.
#include <algorithm>
#include <cmath>

#include "engines/engine.h"
#include "exact/lattice_lines.h"

namespace topovox::detail {
namespace {

constexpr double kEps = 1e-9;  // relative tolerance for "on the triangle's boundary"

struct Extent {
  double lo, hi;  // grown by `slack` on both sides
  bool ok;
  double slack;
};

// Extent along axis `s` of the triangle's intersection with the line t = tc (2D coordinates
// (s, t) of the three projected vertices).
inline Extent line_extent(const double s[3], const double t[3], double tc) {
  Extent e{1e300, -1e300, false, 0};
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    const double ti = t[i] - tc, tj = t[j] - tc;
    if (ti * tj > 0) continue;
    if (ti == tj) {  // edge lies on the line
      e.lo = std::min({e.lo, s[i], s[j]});
      e.hi = std::max({e.hi, s[i], s[j]});
    } else {
      const double x = s[i] + (s[j] - s[i]) * (ti / (ti - tj));
      e.lo = std::min(e.lo, x);
      e.hi = std::max(e.hi, x);
    }
    e.ok = true;
  }
  if (e.ok) {
    e.slack = kEps * (1 + std::max(std::fabs(e.lo), std::fabs(e.hi)));
    e.lo -= e.slack;
    e.hi += e.slack;
  }
  return e;
}

bool edge_on(const double* coord, double value) {
  for (int i = 0; i < 3; ++i)
    if (coord[i] == value && coord[(i + 1) % 3] == value) return true;
  return false;
}

bool near_end(double x, const Extent& e) {
  return x - e.lo <= 2 * e.slack || e.hi - x <= 2 * e.slack;
}

// One triangle rasterized along its dominant normal axis w into one tile: (u, v) are the pixel
// axes of the projection.
class CrosshairTriangle {
 public:
  CrosshairTriangle(const LatticeGeometry& g, uint32_t p, const TileJob& job, TileGrid& tile_grid,
                    uint64_t& lines_visited)
      : out(tile_grid), lines(lines_visited) {
    const uint32_t* t = g.triangle(p);
    P0 = g.vertex(t[0]), P1 = g.vertex(t[1]), P2 = g.vertex(t[2]);
    const double e1[3] = {P1[0] - P0[0], P1[1] - P0[1], P1[2] - P0[2]};
    const double e2[3] = {P2[0] - P0[0], P2[1] - P0[1], P2[2] - P0[2]};
    n[0] = e1[1] * e2[2] - e1[2] * e2[1];
    n[1] = e1[2] * e2[0] - e1[0] * e2[2];
    n[2] = e1[0] * e2[1] - e1[1] * e2[0];
    w = 0;
    if (std::fabs(n[1]) > std::fabs(n[w])) w = 1;
    if (std::fabs(n[2]) > std::fabs(n[w])) w = 2;
    if (n[w] == 0) return;
    u = w == 0 ? 1 : 0, v = w == 2 ? 1 : 2;
    us[0] = P0[u], us[1] = P1[u], us[2] = P2[u];
    vs[0] = P0[v], vs[1] = P1[v], vs[2] = P2[v];
    d = n[0] * P0[0] + n[1] * P0[1] + n[2] * P0[2];
    gu = -n[u] / n[w], gv = -n[v] / n[w];
    dir_u[u] = dir_v[v] = dir_w[w] = 1;
    U0 = job.origin[u], U1 = U0 + job.size[u];
    V0 = job.origin[v], V1 = V0 + job.size[v];
    W0 = job.origin[w], W1 = W0 + job.size[w];
  }
  // Zero area: met by no target under the perturbation.
  bool degenerate() const { return n[w] == 0; }

  // Rows: pixel centres (the arm along w) and the u-arms at the row's end pixels. Checks `cancel`
  // (may be null) every 16 rows: one big triangle can cross every line of a tile.
  void rows(const CancelToken* cancel) const {
    int64_t b0, b1;
    centre_range(vs, V0, V1, b0, b1);
    for (int64_t b = b0; b <= b1; ++b) {
      if (cancel && ((b - b0) & 15) == 15) cancel->check();
      const double vc = double(b) + 0.5;
      const Extent e = line_extent(us, vs, vc);
      if (!e.ok) continue;
      const double w_row = (d - n[v] * vc) / n[w];
      const bool edge_on_row = edge_on(vs, vc);
      double lo = std::max(double(U0), e.lo - 0.5), hi = std::min(double(U1 - 1), e.hi - 0.5);
      depth_window(w_row, gu, lo, hi);
      if (lo <= hi) {
        const int64_t a0 = int64_t(std::ceil(lo)), a1 = int64_t(std::floor(hi));
        if (a1 >= a0) lines += uint64_t(a1 - a0 + 1);  // each pixel's arm along w
        for (int64_t a = a0; a <= a1; ++a) covered_pixel(a, b, e, w_row, edge_on_row);
      }
      end_pixel_arms(u, e, U0, U1, w_row, gu, edge_on_row, dir_u, b);
    }
  }

  // Columns: the v-arms at the column's end pixels.
  void columns() const {
    int64_t a0, a1;
    centre_range(us, U0, U1, a0, a1);
    for (int64_t a = a0; a <= a1; ++a) {
      const double uc = double(a) + 0.5;
      const Extent e = line_extent(vs, us, uc);
      if (!e.ok) continue;
      end_pixel_arms(v, e, V0, V1, (d - n[u] * uc) / n[w], gv, edge_on(us, uc), dir_v, a);
    }
  }

 private:
  // Narrows pixel indices [lo, hi] of a row (centres at i + 1/2, depth w_at0 + g * (i + 1/2))
  // to those whose depth is within two voxels of the tile's range along w: a pixel further out
  // marks nothing in the tile, even through its in-plane arms (|g| <= 1 along the dominant
  // axis). Without it every tile of a column would visit every pixel of the column.
  void depth_window(double w_at0, double g, double& lo, double& hi) const {
    const double wl = double(W0) - 2, wh = double(W1) + 2;
    if (g == 0) {
      if (w_at0 < wl || w_at0 > wh) lo = 1, hi = 0;
      return;
    }
    double a = (wl - w_at0) / g - 0.5, b = (wh - w_at0) / g - 0.5;
    if (a > b) std::swap(a, b);
    const double slack = kEps * (1 + std::fabs(a) + std::fabs(b));
    lo = std::max(lo, a - slack - 1);
    hi = std::min(hi, b + slack + 1);
  }

  // The pixels [first, last] of the tile's range [lo, hi) whose centre i + 1/2 may lie within the
  // vertices' coordinates c (padded by a relative kEps).
  static void centre_range(const double c[3], int64_t lo, int64_t hi, int64_t& first,
                           int64_t& last) {
    const double cmin = std::min({c[0], c[1], c[2]}), cmax = std::max({c[0], c[1], c[2]});
    first = std::max<int64_t>(lo, int64_t(std::ceil(cmin - 0.5 - kEps * (1 + std::fabs(cmin)))));
    last =
        std::min<int64_t>(hi - 1, int64_t(std::floor(cmax - 0.5 + kEps * (1 + std::fabs(cmax)))));
  }

  // The in-plane arms along `along` at the end pixels of a row or column (index `cross`) whose
  // centre the triangle's extent `e` does not cover (a covered centre's w-arm decided it), for
  // pixels within a pixel of the tile's range [lo, hi).
  void end_pixel_arms(int along, const Extent& e, int64_t lo, int64_t hi, double w_at0, double g,
                      bool edge_on_line, const double* dir, int64_t cross) const {
    const int64_t ends[2] = {int64_t(std::floor(e.lo)), int64_t(std::floor(e.hi))};
    for (int i = 0; i < 2; ++i) {
      const int64_t a = ends[i];
      if (i == 1 && a == ends[0]) break;
      const double centre = double(a) + 0.5;
      if (centre >= e.lo && centre <= e.hi) continue;
      if (a < lo - 1 || a > hi) continue;
      const double sl = std::max(e.lo, double(a)), sr = std::min(e.hi, double(a + 1));
      if (sl > sr) continue;
      arms(along, w_at0, g, sl, sr, e, edge_on_line, dir, cross);
    }
  }

  void mark(int64_t iu, int64_t iv, int64_t iw) const {
    int64_t x[3];
    x[u] = iu, x[v] = iv, x[w] = iw;
    out.mark(x[0], x[1], x[2]);
  }

  // Pixel (a, b) whose centre the triangle covers on row b (extent e): the arm along w at the
  // triangle's depth, and where the centre's hit is not generic, the pixel's in-plane arms.
  void covered_pixel(int64_t a, int64_t b, const Extent& e, double w_row, bool edge_on_row) const {
    const double vc = double(b) + 0.5;
    const double uc = double(a) + 0.5;
    const double wd = w_row + gu * uc;
    const int64_t kf = fast_floor(wd);
    const double frac = wd - double(kf);
    const double tol = tie_tolerance(wd);
    const bool boundary = edge_on_row || near_end(uc, e);
    if (!boundary && frac > tol && frac < 1 - tol) {  // the common case
      mark(a, b, kf);
      return;
    }
    double P[3];
    P[u] = uc, P[v] = vc, P[w] = 0;
    const PieceRange pr = resolve((d - n[u] * uc - n[v] * vc) / n[w], P, dir_w, boundary);
    for (int64_t k = pr.first; k <= pr.last; ++k) mark(a, b, k);
    // Thinness lets covered pixels skip their in-plane arms only when the centre's hit is
    // generic. At a tie or on the boundary the perturbation may put the centre's hit
    // elsewhere (or nowhere) while an in-plane arm of this pixel is still met.
    arms(u, w_row, gu, std::max(e.lo, double(a)), std::min(e.hi, double(a + 1)), e, edge_on_row,
         dir_u, b);
    const Extent ce = line_extent(vs, us, uc);
    if (ce.ok)
      arms(v, (d - n[u] * uc) / n[w], gv, std::max(ce.lo, double(b)),
           std::min(ce.hi, double(b + 1)), ce, edge_on(us, uc), dir_v, a);
  }

  // The pieces a crossing of the arm line P + s*dir at coordinate `at` (along dir) gives.
  // `boundary`: the crossing is on the triangle's edge or vertex, where the perturbation decides
  // whether this triangle is crossed at all; if a neighbour is crossed instead, the
  // neighbour's own pass marks it. An exact tie at a piece end follows the perturbation rule.
  PieceRange resolve(double at, const double P[3], const double* dir, bool boundary) const {
    if (boundary && !perturbed_line_meets_triangle(P, dir, P0.data(), P1.data(), P2.data()))
      return {0, -1};
    int64_t k;
    if (tie_kind(at, k) == TieKind::kNone) return {k, k};
    // Next to piece end k: decide the side exactly, and an exact tie by the perturbation.
    double X[3];
    for (int i = 0; i < 3; ++i) X[i] = P[i] + double(k) * dir[i];
    const int side = crossing_side(P0.data(), P1.data(), P2.data(), X, dir);
    if (side == 1) return {k, k};
    if (side == -1) return {k - 1, k - 1};
    if (side == 2) return {0, -1};  // parallel: no crossing
    if (!boundary && !perturbed_line_meets_triangle(X, dir, P0.data(), P1.data(), P2.data()))
      return {0, -1};
    return exact_tie_pieces(k, P0.data(), P1.data(), P2.data(), dir);
  }

  // In-plane arms on one row (along = u) or column (along = v) of the projection, at cross
  // pixel index `cross`, over [sl, sr] of the triangle's extent `e` on that line clipped to one
  // pixel. Depth is linear with slope g along the arm. `edge_on_line`: a triangle edge lies on
  // the line, so every crossing on it is on the boundary.
  void arms(int along, double w_at0, double g, double sl, double sr, const Extent& e,
            bool edge_on_line, const double* dir, int64_t cross) const {
    if (n[along] == 0) return;  // the arms lie parallel to the plane: no hit, as perturbed
    const int other = along == u ? v : u;
    const double wl = w_at0 + g * sl, wr = w_at0 + g * sr;
    const double wmin = std::min(wl, wr), wmax = std::max(wl, wr);
    const double slack = kEps * (1 + std::fabs(wmax));
    // Only arms in the tile's layers (c is the voxel index along w): the rest mark nothing here.
    const double first = std::max(std::ceil(wmin - 0.5 - slack), double(W0));
    const double last = std::min(std::floor(wmax - 0.5 + slack), double(W1 - 1));
    if (!(first <= last)) return;
    const int64_t c0 = int64_t(first), c1 = int64_t(last);
    lines += uint64_t(c1 - c0 + 1);
    for (int64_t c = c0; c <= c1; ++c) {
      double P[3];
      P[along] = 0, P[other] = double(cross) + 0.5, P[w] = double(c) + 0.5;
      // Where the arm line meets the plane, from the plane equation (exact on lattice input).
      const double at = (d - n[other] * P[other] - n[w] * P[w]) / n[along];
      const double ss = kEps * (1 + std::fabs(at));
      if (at < sl - ss || at > sr + ss) continue;
      const PieceRange pr = resolve(at, P, dir, edge_on_line || near_end(at, e));
      for (int64_t k = pr.first; k <= pr.last; ++k) {
        if (along == u)
          mark(k, cross, c);
        else
          mark(cross, k, c);
      }
    }
  }

  TileGrid& out;
  uint64_t& lines;  // TileCounters::lines
  std::array<double, 3> P0, P1, P2;
  double n[3];
  int w, u = 0, v = 0;
  double us[3] = {}, vs[3] = {};  // the vertices' pixel coordinates
  double d = 0;                   // the plane n . x = d
  double gu = 0, gv = 0;          // depth slopes along u and v
  double dir_u[3] = {0, 0, 0}, dir_v[3] = {0, 0, 0}, dir_w[3] = {0, 0, 0};
  // The tile's voxel ranges [U0, U1), [V0, V1), [W0, W1).
  int64_t U0 = 0, U1 = 0, V0 = 0, V1 = 0, W0 = 0, W1 = 0;
};

class CrosshairProjectionEngine final : public TileEngine {
 public:
  explicit CrosshairProjectionEngine(const LatticeGeometry& g) : g_(g) {}

  void process(const TileJob& job, TileGrid& out, TileCounters& counters,
               const CancelToken* cancel) const override {
    size_t n = 0;
    for (uint32_t p : job.primitives) {
      if (cancel && (++n & 1023) == 0) cancel->check();
      const CrosshairTriangle t(g_, p, job, out, counters.lines);
      if (t.degenerate()) continue;
      t.rows(cancel);
      t.columns();
    }
  }

 private:
  const LatticeGeometry& g_;
};

}  // namespace

std::unique_ptr<TileEngine> make_crosshair_projection_engine(const LatticeGeometry& g) {
  return std::make_unique<CrosshairProjectionEngine>(g);
}

}  // namespace topovox::detail
