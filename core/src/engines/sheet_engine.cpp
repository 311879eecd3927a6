// The 1D targets on curves (paper section 3.1): a curve's centre line against the sheets (the
// mid-planes x = i + 1/2, y = j + 1/2, z = k + 1/2) or the faces (the integer planes). Each
// segment is a cubic per axis; on each piece where it is monotone, the planes it passes are
// visited in order and each crossing is solved to full double precision (Newton's method kept
// inside a bracket), never by flattening the curve. The perturbation shifts the curve by +e along
// every axis: a value exactly on a plane counts as past it, so a curve that only touches a plane
// does not cross it, and a point exactly on a lattice line or corner of a face lies on all the
// faces around it (the faces target marks all 4 or 8 voxels there, as the target says).
#include <algorithm>
#include <cmath>
#include <limits>

#include "engines/engine.h"
#include "geometry/curve_cubics.h"

namespace topovox::detail {
namespace {

// The t in [lo, hi] where the monotone cubic q equals p, given f(lo) and f(hi) of opposite signs.
double solve(const double q[4], double p, double lo, double hi) {
  double flo = cubic_at(q, lo) - p;
  double t = lo + (hi - lo) * 0.5;
  for (int it = 0; it < 100; ++it) {
    const double f = cubic_at(q, t) - p;
    if (f == 0) return t;
    if ((f < 0) == (flo < 0))
      lo = t, flo = f;
    else
      hi = t;
    const double d = (3 * q[3] * t + 2 * q[2]) * t + q[1];
    double next = d != 0 ? t - f / d : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (next == t || hi - lo <= 4 * std::numeric_limits<double>::epsilon() * (1 + std::fabs(t)))
      return next;
    t = next;
  }
  return t;
}

class SheetEngine final : public TileEngine {
 public:
  SheetEngine(const LatticeGeometry& g, Target target) : g_(g), faces_(target == Target::kFaces) {}

  void process(const TileJob& job, TileGrid& out, TileCounters& counters,
               const CancelToken* cancel) const override {
    size_t n = 0;
    for (uint32_t p : job.primitives) {
      if (cancel && (++n & 1023) == 0) cancel->check();
      if (g_.is_mesh(p)) {
        uint32_t tri[2][3];
        const int nt = primitive_triangles(g_, p, tri);
        for (int t = 0; t < nt; ++t)
          for (int axis = 0; axis < 3; ++axis) triangle(tri[t], axis, job, out);
      } else if (g_.kind_of(p) == PrimitiveKind::kCurve) {
        for (int axis = 0; axis < 3; ++axis) segment(g_.curve(p), axis, job, out, counters);
      }
    }
  }

 private:
  void segment(const LatticeCurve& c, int axis, const TileJob& job, TileGrid& out,
               TileCounters& counters) const {
    const double* q = c.q[axis];
    const double off = faces_ ? 0.0 : 0.5;
    // Planes whose crossings can mark voxels of this tile along `axis`.
    const double tile_lo = double(job.origin[axis]) - 1,
                 tile_hi = double(job.origin[axis] + job.size[axis]) + 1;
    double ends[4];
    const int n = monotone_pieces(q, ends);
    for (int k = 0; k + 1 < n; ++k) {
      const double t0 = ends[k], t1 = ends[k + 1];
      const double v0 = cubic_at(q, t0), v1 = cubic_at(q, t1);
      if (v0 == v1) continue;
      const double lo = std::max(std::min(v0, v1), tile_lo - off),
                   hi = std::min(std::max(v0, v1), tile_hi);
      if (lo > hi) continue;
      // Planes p = m + off with min < p <= max: f = value - p changes sign (zero counts as past).
      const int64_t m0 = int64_t(std::floor(lo - off)) + 1, m1 = int64_t(std::floor(hi - off));
      for (int64_t m = m0; m <= m1; ++m) {
        const double p = double(m) + off;
        if (!(p > std::min(v0, v1) && p <= std::max(v0, v1))) continue;
        const double t = solve(q, p, t0, t1);
        ++counters.hits;
        mark(c, axis, m, t, out);
      }
    }
  }

  // Effectively 1D triangles (a thin strip or tube): the triangle's section by each plane is a
  // segment, and the voxels are those whose sheet (or face) square the closed segment meets.
  void triangle(const uint32_t tri[3], int axis, const TileJob& job, TileGrid& out) const {
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    const auto P0 = g_.vertex(tri[0]), P1 = g_.vertex(tri[1]), P2 = g_.vertex(tri[2]);
    const std::array<double, 3>* P[3] = {&P0, &P1, &P2};
    const double off = faces_ ? 0.0 : 0.5;
    const double lo = std::min({P0[axis], P1[axis], P2[axis]});
    const double hi = std::max({P0[axis], P1[axis], P2[axis]});
    const double tile_lo = double(job.origin[axis]) - 1;
    const double tile_hi = double(job.origin[axis] + job.size[axis]) + 1;
    const int64_t m0 = int64_t(std::ceil(std::max(lo, tile_lo) - off));
    const int64_t m1 = int64_t(std::floor(std::min(hi, tile_hi) - off));
    for (int64_t m = m0; m <= m1; ++m) {
      const double p = double(m) + off;
      // The section: where the edges cross the plane. The perturbation lifts the triangle by +e
      // along the axis, so a vertex exactly on the plane is above it: 0 or 2 crossing edges.
      double su[2], sv[2];
      int ns = 0;
      for (int e = 0; e < 3 && ns < 2; ++e) {
        const auto& A = *P[e];
        const auto& B = *P[(e + 1) % 3];
        const double da = A[axis] - p, db = B[axis] - p;
        if ((da >= 0) == (db >= 0)) continue;
        const double t = da / (da - db);
        su[ns] = A[u] + t * (B[u] - A[u]), sv[ns] = A[v] + t * (B[v] - A[v]), ++ns;
      }
      if (ns == 0) continue;
      if (ns == 1) su[1] = su[0], sv[1] = sv[0];
      cells(axis, m, su, sv, out);
    }
  }

  // Marks the voxels whose square on plane m of `axis` the closed segment (su, sv) meets.
  void cells(int axis, int64_t m, const double su[2], const double sv[2], TileGrid& out) const {
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    const double ulo = std::min(su[0], su[1]), uhi = std::max(su[0], su[1]);
    // Columns j whose closed strip [j, j + 1] meets [ulo, uhi].
    const int64_t j0 = int64_t(std::ceil(ulo)) - 1, j1 = int64_t(std::floor(uhi));
    for (int64_t j = j0; j <= j1; ++j) {
      // The segment clipped to the strip, as a v range.
      const double a = std::max(ulo, double(j)), b = std::min(uhi, double(j + 1));
      if (a > b) continue;
      double va, vb;
      if (su[1] == su[0]) {
        va = std::min(sv[0], sv[1]), vb = std::max(sv[0], sv[1]);
      } else {
        const double ta = (a - su[0]) / (su[1] - su[0]), tb = (b - su[0]) / (su[1] - su[0]);
        va = sv[0] + ta * (sv[1] - sv[0]), vb = sv[0] + tb * (sv[1] - sv[0]);
        if (va > vb) std::swap(va, vb);
      }
      const int64_t k0 = int64_t(std::ceil(va)) - 1, k1 = int64_t(std::floor(vb));
      for (int64_t k = k0; k <= k1; ++k) {
        if (double(k + 1) < va || double(k) > vb) continue;
        int64_t x[3];
        x[u] = j, x[v] = k;
        x[axis] = m;
        if (!faces_) {
          out.mark(x[0], x[1], x[2]);
          continue;
        }
        out.mark(x[0], x[1], x[2]);
        x[axis] = m - 1;
        out.mark(x[0], x[1], x[2]);
      }
    }
  }

  void mark(const LatticeCurve& c, int axis, int64_t m, double t, TileGrid& out) const {
    int64_t lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      if (a == axis) {
        lo[a] = faces_ ? m - 1 : m;
        hi[a] = m;
        continue;
      }
      const double v = cubic_at(c.q[a], t);
      const double f = std::floor(v);
      lo[a] = hi[a] = int64_t(f);
      // faces: a point on a lattice line of the plane lies on the faces on both sides of it.
      if (faces_ && v - f <= 1e-12 * (1 + std::fabs(v))) lo[a] = int64_t(f) - 1;
      if (faces_ && f + 1 - v <= 1e-12 * (1 + std::fabs(v)))
        hi[a] = int64_t(f) + 1, lo[a] = int64_t(f);
    }
    for (int64_t z = lo[2]; z <= hi[2]; ++z)
      for (int64_t y = lo[1]; y <= hi[1]; ++y)
        for (int64_t x = lo[0]; x <= hi[0]; ++x) out.mark(x, y, z);
  }

  const LatticeGeometry& g_;
  bool faces_;
};

}  // namespace

std::unique_ptr<TileEngine> make_sheet_engine(const LatticeGeometry& g, Target target) {
  return std::make_unique<SheetEngine>(g, target);
}

}  // namespace topovox::detail
