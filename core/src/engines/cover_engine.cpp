// The `cover` target: a voxel is kept iff its closed box meets a primitive (quads as Embree's two
// triangles). Each triangle visits only the voxels its plane slab can reach and decides every one
// with the separating axis theorem, in double where the error bound allows and exactly otherwise.
#include <algorithm>
#include <cmath>
#include <limits>

#include "engines/engine.h"
#include "exact/expansion.h"

namespace topovox::detail {
namespace {

constexpr double kEpsilon =
    std::numeric_limits<double>::epsilon();  // 2^-52, twice the unit roundoff
// Absolute floor of every error bound: results that underflow to subnormals carry an absolute error
// of at most 2^-1075 per operation, which no relative bound covers.
constexpr double kUnderflowSlack = 64 * std::numeric_limits<double>::denorm_min();
// Relative margin of the candidate ranges: far above double rounding; a wider range only costs
// candidates that the exact test then rejects.
constexpr double kRangeSlack = 1e-9;

// floor(x) clamped to [lo, hi] before the conversion, so that far-away vertices (or an infinite
// margin) cannot overflow int64.
inline int64_t clamped_floor(double x, int64_t lo, int64_t hi) {
  if (!(x > double(lo))) return lo;  // also catches NaN
  if (x >= double(hi)) return hi;
  return std::min(hi, std::max(lo, int64_t(std::floor(x))));
}

// First voxel index whose closed interval [i, i+1] reaches x from above: ceil(x) - 1, clamped.
inline int64_t clamped_first(double x, int64_t lo, int64_t hi) {
  if (!(x > double(lo))) return lo;
  if (x > double(hi)) return hi;  // ceil(x) - 1 < hi for every x <= hi
  return std::min(hi, std::max(lo, int64_t(std::ceil(x)) - 1));
}

// One candidate axis of the separating axis test. `axis` is its double value; the triangle's
// projections onto it, relative to the reference corner R, span [tri_lo, tri_hi]; the unit box's
// projection spans [box_lo, box_hi]. `error` bounds, for every candidate voxel of the triangle in
// the tile, the difference between a computed gap and the exact one.
struct Axis {
  double axis[3];
  double tri_lo, tri_hi;
  double box_lo, box_hi;
  double error;
  int kind;  // 0..8: edge (kind / 3) x unit vector (kind % 3); 9: the triangle's normal
};

// The candidate voxels of one triangle in a tile: [first, last] per axis.
struct CandidateBox {
  int64_t first[3], last[3];
};

// The separating axes of one triangle relative to the reference corner R (the first candidate
// corner), with the bounds the candidate rows need: the normal n and its error, the sum of the
// edges' 1-norms, and `reach`, a bound on |P_i - C|_1 and |C - R|_1 + 3 for every candidate
// corner C.
struct TriangleAxes {
  double R[3];
  double n[3];
  double normal_error;
  double edge_sum;
  double reach;
  Axis axes[10];
  int count = 0;
};

class CoverEngine final : public TileEngine {
 public:
  explicit CoverEngine(const LatticeGeometry& g) : g_(g) {}

  void process(const TileJob& job, TileGrid& out, TileCounters& /*counters*/,
               const CancelToken* cancel) const override {
    size_t n = 0;
    for (uint32_t p : job.primitives) {
      if (cancel && (++n & 255) == 0) cancel->check();
      uint32_t tri[2][3];  // a quad as Embree splits it
      const int count = primitive_triangles(g_, p, tri);
      for (int t = 0; t < count; ++t) triangle(tri[t][0], tri[t][1], tri[t][2], job, out);
    }
  }

 private:
  void triangle(uint32_t i0, uint32_t i1, uint32_t i2, const TileJob& job, TileGrid& out) const {
    const std::array<double, 3> P[3] = {g_.vertex(i0), g_.vertex(i1), g_.vertex(i2)};
    CandidateBox box;
    if (!candidate_box(P, job, box)) return;
    const TriangleAxes axes = separating_axes(P, box);
    mark_slab(P, box, axes, out);
  }

  // Voxel ranges of the closed bounding box, clipped to the tile: exact, so the three box axes
  // of the separating axis test hold for every candidate. False when empty.
  static bool candidate_box(const std::array<double, 3>* P, const TileJob& job, CandidateBox& box) {
    for (int a = 0; a < 3; ++a) {
      const double lo = std::min({P[0][a], P[1][a], P[2][a]});
      const double hi = std::max({P[0][a], P[1][a], P[2][a]});
      const int64_t t0 = job.origin[a], t1 = job.origin[a] + job.size[a] - 1;
      box.first[a] = clamped_first(lo, t0, t1 + 1);
      box.last[a] = clamped_floor(hi, t0 - 1, t1);
      if (box.first[a] > box.last[a] || lo > double(t1 + 1) || hi < double(t0)) return false;
    }
    return true;
  }

  // The triangle's nine edge axes and its normal, each with its projections and error bound.
  static TriangleAxes separating_axes(const std::array<double, 3>* P, const CandidateBox& box) {
    TriangleAxes t;
    // Reference corner and the triangle relative to it. Candidate corners are R + D with small
    // integer D, so a projection of P_i - (R + D) is the precomputed projection of P_i - R minus
    // axis . D.
    for (int a = 0; a < 3; ++a) t.R[a] = double(box.first[a]);
    double q[3][3];
    double qmax = 0;
    for (int i = 0; i < 3; ++i) {
      double s = 0;
      for (int a = 0; a < 3; ++a) {
        q[i][a] = P[i][a] - t.R[a];
        s += std::fabs(q[i][a]);
      }
      qmax = std::max(qmax, s);
    }
    // Bound on |P_i - C|_1 and |C - R|_1 + 3 for every candidate corner C.
    t.reach = (qmax + double(box.last[0] - box.first[0]) + double(box.last[1] - box.first[1]) +
               double(box.last[2] - box.first[2]) + 6) *
              (1 + 4 * kEpsilon);

    double e[3][3];  // e[k] = P[k+1] - P[k], rounded
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) e[k][a] = P[(k + 1) % 3][a] - P[k][a];
    t.n[0] = e[0][1] * e[2][2] - e[0][2] * e[2][1];
    t.n[1] = e[0][2] * e[2][0] - e[0][0] * e[2][2];
    t.n[2] = e[0][0] * e[2][1] - e[0][1] * e[2][0];
    auto inf_norm = [](const double* x) {
      return std::max({std::fabs(x[0]), std::fabs(x[1]), std::fabs(x[2])});
    };
    // Each rounded edge component is within kEpsilon/2 of its exact value; the normal's
    // components, products of two of them, within 4 kEpsilon |e0| |e2| (over-estimated by 2).
    t.normal_error = 8 * kEpsilon * inf_norm(e[0]) * inf_norm(e[2]) + kUnderflowSlack;
    t.edge_sum = 0;
    for (int k = 0; k < 3; ++k)
      t.edge_sum += std::fabs(e[k][0]) + std::fabs(e[k][1]) + std::fabs(e[k][2]);

    auto add_axis = [&](const double A[3], double axis_error, int kind) {
      Axis& x = t.axes[t.count];
      double norm1 = 0;
      x.tri_lo = x.box_lo = 0;
      x.tri_hi = x.box_hi = 0;
      for (int a = 0; a < 3; ++a) {
        x.axis[a] = A[a];
        norm1 += std::fabs(A[a]);
        (A[a] < 0 ? x.box_lo : x.box_hi) += A[a];
      }
      double p[3];
      for (int i = 0; i < 3; ++i) p[i] = A[0] * q[i][0] + A[1] * q[i][1] + A[2] * q[i][2];
      x.tri_lo = std::min({p[0], p[1], p[2]});
      x.tri_hi = std::max({p[0], p[1], p[2]});
      // Axis error times the reach, plus a dozen roundings of terms bounded by |A|_1 * reach
      // (q, the two dot products, the differences), doubled for safety.
      x.error = 2 * (axis_error + 16 * kEpsilon * norm1) * t.reach + kUnderflowSlack;
      x.kind = kind;
      ++t.count;
    };
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c) {
        // e_k x unit_c: two components of e_k, exact copies of rounded values.
        double A[3] = {0, 0, 0};
        const int c1 = (c + 1) % 3, c2 = (c + 2) % 3;
        A[c1] = e[k][c2];
        A[c2] = -e[k][c1];
        if (A[c1] == 0 && A[c2] == 0) continue;  // exactly zero: such an axis never separates
        add_axis(A, kEpsilon * inf_norm(A), 3 * k + c);
      }
    add_axis(t.n, t.normal_error, 9);
    return t;
  }

  // Rows along the normal's dominant axis w: within one (u, v) column only the voxels whose w
  // interval meets the plane slab can meet the triangle; each is decided by overlaps().
  static void mark_slab(const std::array<double, 3>* P, const CandidateBox& box,
                        const TriangleAxes& t, TileGrid& out) {
    const double* n = t.n;
    const int64_t* first = box.first;
    const int64_t* last = box.last;
    int w = 0;
    if (std::fabs(n[1]) > std::fabs(n[w])) w = 1;
    if (std::fabs(n[2]) > std::fabs(n[w])) w = 2;
    const int u = w == 0 ? 1 : 0, v = w == 2 ? 1 : 2;
    const double gu = n[w] != 0 ? -n[u] / n[w] : 0, gv = n[w] != 0 ? -n[v] / n[w] : 0;
    // Triangle points lie within normal_error * |x - P0|_1 of the computed plane through P0.
    double slab_margin = 4 * t.normal_error * t.edge_sum / std::fabs(n[w]) +
                         kRangeSlack * (1 + std::fabs(P[0][w]) + t.reach);
    const bool use_slab = n[w] != 0 && std::isfinite(slab_margin) && std::isfinite(gu) &&
                          std::isfinite(gv) && std::fabs(gu) <= 2 && std::fabs(gv) <= 2;
    if (!use_slab) slab_margin = 0;

    for (int64_t b = first[v]; b <= last[v]; ++b) {
      // The projected triangle's extent along u within the closed strip v in [b, b + 1].
      const double s0 = double(b), s1 = double(b + 1);
      double ulo = std::numeric_limits<double>::infinity(), uhi = -ulo;
      for (int i = 0; i < 3; ++i) {
        const auto& A = P[i];
        const auto& B = P[(i + 1) % 3];
        if (A[v] >= s0 && A[v] <= s1) {
          ulo = std::min(ulo, A[u]);
          uhi = std::max(uhi, A[u]);
        }
        for (double s : {s0, s1}) {
          if (A[v] == B[v] || s < std::min(A[v], B[v]) || s > std::max(A[v], B[v])) continue;
          const double at = A[u] + (B[u] - A[u]) * ((s - A[v]) / (B[v] - A[v]));
          ulo = std::min(ulo, at);
          uhi = std::max(uhi, at);
        }
      }
      if (ulo > uhi) continue;
      const double um = kRangeSlack * (1 + std::fabs(ulo) + std::fabs(uhi));
      const int64_t a0 = clamped_first(ulo - um, first[u], last[u] + 1);
      const int64_t a1 = clamped_floor(uhi + um, first[u] - 1, last[u]);
      for (int64_t a = a0; a <= a1; ++a) {
        int64_t c0 = first[w], c1 = last[w];
        if (use_slab) {
          const double base = P[0][w] + gu * (double(a) - P[0][u]) + gv * (double(b) - P[0][v]);
          const double wlo = base + std::min(gu, 0.0) + std::min(gv, 0.0) - slab_margin;
          const double whi = base + std::max(gu, 0.0) + std::max(gv, 0.0) + slab_margin;
          c0 = clamped_first(wlo, first[w], last[w] + 1);
          c1 = clamped_floor(whi, first[w] - 1, last[w]);
        }
        for (int64_t c = c0; c <= c1; ++c) {
          int64_t x[3];
          x[u] = a, x[v] = b, x[w] = c;
          if (overlaps(t.axes, t.count, P, t.R, x)) out.mark(x[0], x[1], x[2]);
        }
      }
    }
  }

  // The separating axis test of the closed triangle P against the closed voxel x (its box axes
  // already hold): the double filter decides an axis when its gap is beyond the error bound, the
  // expansion arithmetic decides the rest.
  static bool overlaps(const Axis* axes, int count, const std::array<double, 3>* P,
                       const double R[3], const int64_t x[3]) {
    const double D[3] = {double(x[0]) - R[0], double(x[1]) - R[1], double(x[2]) - R[2]};
    unsigned close = 0;
    for (int i = 0; i < count; ++i) {
      const Axis& A = axes[i];
      const double shift = A.axis[0] * D[0] + A.axis[1] * D[1] + A.axis[2] * D[2];
      const double above = (A.tri_lo - shift) - A.box_hi;  // > 0: triangle beyond the box
      const double below = A.box_lo - (A.tri_hi - shift);  // > 0: triangle short of the box
      if (above > A.error || below > A.error) return false;
      if (above >= -A.error || below >= -A.error) close |= 1u << i;
    }
    for (int i = 0; close != 0; ++i, close >>= 1)
      if ((close & 1) && exactly_separates(axes[i].kind, P, x)) return false;
    return true;
  }

  // Whether axis `kind` strictly separates the triangle from the voxel's closed box, decided on
  // the exact values. Exact as long as no product of coordinate differences underflows.
  static bool exactly_separates(int kind, const std::array<double, 3>* P, const int64_t x[3]) {
    using exact::Expansion;
    Expansion qd[3][3];  // P_i - corner, exactly
    for (int i = 0; i < 3; ++i)
      for (int a = 0; a < 3; ++a) qd[i][a] = Expansion::difference(P[i][a], double(x[a]));
    auto edge = [&](int k, int a) { return Expansion::difference(P[(k + 1) % 3][a], P[k][a]); };
    Expansion A[3];
    if (kind < 9) {
      const int k = kind / 3, c = kind % 3, c1 = (c + 1) % 3, c2 = (c + 2) % 3;
      A[c1] = edge(k, c2);
      A[c2] = Expansion() - edge(k, c1);
    } else {
      const Expansion e0[3] = {edge(0, 0), edge(0, 1), edge(0, 2)};
      const Expansion e2[3] = {edge(2, 0), edge(2, 1), edge(2, 2)};
      for (int a = 0; a < 3; ++a) {
        const int a1 = (a + 1) % 3, a2 = (a + 2) % 3;
        A[a] = e0[a1] * e2[a2] - e0[a2] * e2[a1];
      }
    }
    // The box [0,1]^3 relative to the corner projects onto [sum of negative A_a, sum of positive].
    Expansion box_lo, box_hi;
    for (int a = 0; a < 3; ++a) {
      const int s = A[a].sign();
      if (s > 0) box_hi = box_hi + A[a];
      if (s < 0) box_lo = box_lo + A[a];
    }
    bool all_above = true, all_below = true;
    const int vertices = kind == 9 ? 1 : 3;  // every vertex projects alike onto the normal
    for (int i = 0; i < vertices && (all_above || all_below); ++i) {
      const Expansion p = A[0] * qd[i][0] + A[1] * qd[i][1] + A[2] * qd[i][2];
      if (all_above && (p - box_hi).sign() <= 0) all_above = false;
      if (all_below && (p - box_lo).sign() >= 0) all_below = false;
    }
    return all_above || all_below;
  }

  const LatticeGeometry& g_;
};

}  // namespace

std::unique_ptr<TileEngine> make_cover_engine(const LatticeGeometry& g) {
  return std::make_unique<CoverEngine>(g);
}

}  // namespace topovox::detail
