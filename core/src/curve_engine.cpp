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

#include "curve_internal.h"
#include "engine_internal.h"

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

class CurveEngine final : public TileEngine {
 public:
  CurveEngine(const LatticeGeometry& g, Target target) : g_(g), faces_(target == Target::kFaces) {}

  void process(const TileJob& job, TileGrid& out, TileCounters& counters,
               const CancelToken* cancel) const override {
    size_t n = 0;
    for (uint32_t p : job.primitives) {
      if (!g_.is_curve(p)) continue;
      if (cancel && (++n & 1023) == 0) cancel->check();
      const LatticeCurve& c = g_.curve(p);
      for (int axis = 0; axis < 3; ++axis) segment(c, axis, job, out, counters);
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

std::unique_ptr<TileEngine> make_curve_engine(const LatticeGeometry& g, Target target) {
  return std::make_unique<CurveEngine>(g, target);
}

}  // namespace topovox::detail
