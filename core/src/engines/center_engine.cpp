// The center target: a voxel is kept iff its centre is inside the geometry by the non-zero winding
// rule, counted along the lattice lines through voxel centres from below the scene, with every
// decision exact under the paper's perturbation d = (e, e^2, e^3).
#include <tbb/enumerable_thread_specific.h>

#include <algorithm>
#include <cmath>

#include "engines/engine.h"
#include "engines/generalized_solid.h"
#include "exact/expansion.h"
#include "exact/lattice_lines.h"

namespace topovox::detail {

namespace {

using exact::Expansion;

// Exact sign of the normal's component along w of triangle (p0, p1, p2).
int normal_sign(const double p0[3], const double p1[3], const double p2[3], int w) {
  const int u = (w + 1) % 3, v = (w + 2) % 3;
  const Expansion e1u = Expansion::difference(p1[u], p0[u]);
  const Expansion e1v = Expansion::difference(p1[v], p0[v]);
  const Expansion e2u = Expansion::difference(p2[u], p0[u]);
  const Expansion e2v = Expansion::difference(p2[v], p0[v]);
  return (e1u * e2v - e1v * e2u).sign();
}

class CenterEngine final : public TileEngine {
 public:
  CenterEngine(const LatticeGeometry& g, const SolidTiles& tiles,
               const GeneralizedSolid* generalized)
      : g_(g), tiles_(tiles), generalized_(generalized) {}

  void process(const TileJob& job, TileGrid& out, TileCounters& counters,
               const CancelToken* cancel) const override {
    if (cancel) cancel->check();
    if (!tiles_.vote()) {
      axis_pass(2, job, out, counters, cancel);
      return;
    }
    // Vote: a voxel is inside iff at least two of the three axis windings are non-zero.
    std::array<TileGrid, 3>& per_axis = local_.local();
    for (int w = 0; w < 3; ++w) {
      per_axis[size_t(w)].reset(job);
      axis_pass(w, job, per_axis[size_t(w)], counters, cancel);
    }
    out.or_majority(per_axis[0], per_axis[1], per_axis[2]);
  }

 private:
  // Marks the voxels of the tile whose winding along w is non-zero.
  void axis_pass(int w, const TileJob& job, TileGrid& out, TileCounters& counters,
                 const CancelToken* cancel) const {
    const ColumnBins& bins = tiles_.axis(w);
    const int a = bins.a, b = bins.b;
    const int64_t column = bins.find(job.coord[size_t(a)], job.coord[size_t(b)]);
    if (column < 0) return;
    const int64_t W0 = job.origin[size_t(w)], NW = job.size[size_t(w)];
    // A primitive whose lowest point is above the tile's last centre changes nothing in it.
    const double top = double(W0 + NW) - 0.5 + kBinMargin;
    std::vector<Crossing> crossings;
    size_t count = 0;
    for (uint64_t i = bins.offsets[size_t(column)]; i < bins.offsets[size_t(column) + 1]; ++i) {
      if (cancel && (++count & 1023) == 0) cancel->check();
      const uint32_t p = bins.prims[i];
      double lo[3], hi[3];
      primitive_bounds(g_, p, lo, hi);
      if (lo[w] > top) continue;
      if (g_.kind_of(p) == PrimitiveKind::kShape) {
        if (g_.shape(p).prim->closed()) shape(g_.shape(p), w, a, b, job, crossings);
        continue;
      }
      // Quads as Embree splits them: (v0, v1, v3) and (v2, v3, v1), sharing the edge v1-v3.
      uint32_t tri[2][3];
      const int ntri = primitive_triangles(g_, p, tri);
      for (int t = 0; t < ntri; ++t)
        triangle(g_.vertex(tri[t][0]), g_.vertex(tri[t][1]), g_.vertex(tri[t][2]), w, a, b, job,
                 crossings);
    }
    counters.hits += crossings.size();
    if (generalized_ && !generalized_->closed())
      generalized_->fill(job, crossings, out, counters, cancel);
    else if (w == 2)
      fill_layers(job, crossings, out);
    else
      fill_lines(w, a, b, job, crossings, out);
  }

  // Marks, line by line, the voxels from each crossing up to the next where the winding is
  // non-zero.
  static void fill_lines(int w, int a, int b, const TileJob& job, std::vector<Crossing>& crossings,
                         TileGrid& out) {
    std::sort(crossings.begin(), crossings.end(), [](const Crossing& x, const Crossing& y) {
      return x.line != y.line ? x.line < y.line : x.k < y.k;
    });
    const int64_t W0 = job.origin[size_t(w)], NW = job.size[size_t(w)];
    const int64_t A0 = job.origin[size_t(a)], NA = job.size[size_t(a)];
    const int64_t B0 = job.origin[size_t(b)];
    for (size_t i = 0; i < crossings.size();) {
      const uint32_t line = crossings[i].line;
      int64_t c[3];
      c[a] = A0 + int64_t(line % uint64_t(NA));
      c[b] = B0 + int64_t(line / uint64_t(NA));
      int64_t winding = 0;
      while (i < crossings.size() && crossings[i].line == line) {
        const int32_t k = crossings[i].k;
        while (i < crossings.size() && crossings[i].line == line && crossings[i].k == k)
          winding += crossings[i++].s;
        const int64_t end = i < crossings.size() && crossings[i].line == line ? crossings[i].k : NW;
        if (winding == 0) continue;
        for (int64_t z = k; z < end; ++z) {
          c[w] = W0 + z;
          out.mark(c[0], c[1], c[2]);
        }
      }
    }
  }

  // Lines along z: the 64 lines of each 8x8 brick column are swept together, layer by layer,
  // so that each layer of a brick is one 64-bit word (bit x + 8y, as in Brick) written once.
  static void fill_layers(const TileJob& job, std::vector<Crossing>& crossings, TileGrid& out) {
    const int64_t NX = job.size[0], NZ = job.size[2];  // crossings have 0 <= k < NZ
    const int64_t nbx = (NX + 7) / 8;
    auto column = [&](const Crossing& c) {
      const int64_t x = int64_t(c.line % uint64_t(NX)), y = int64_t(c.line / uint64_t(NX));
      return (y >> 3) * nbx + (x >> 3);
    };
    std::sort(crossings.begin(), crossings.end(), [&](const Crossing& p, const Crossing& q) {
      const int64_t cp = column(p), cq = column(q);
      return cp != cq ? cp < cq : p.k < q.k;
    });
    int32_t winding[64];
    for (size_t i = 0; i < crossings.size();) {
      const int64_t col = column(crossings[i]);
      std::fill(winding, winding + 64, 0);
      uint64_t inside = 0;
      int64_t z = crossings[i].k;
      while (z < NZ) {
        for (; i < crossings.size() && column(crossings[i]) == col && crossings[i].k == z; ++i) {
          const int64_t x = int64_t(crossings[i].line % uint64_t(NX));
          const int64_t y = int64_t(crossings[i].line / uint64_t(NX));
          const int bit = int((x & 7) + 8 * (y & 7));
          winding[bit] += crossings[i].s;
          inside = winding[bit] != 0 ? inside | uint64_t{1} << bit : inside & ~(uint64_t{1} << bit);
        }
        const bool more = i < crossings.size() && column(crossings[i]) == col;
        const int64_t next = more ? crossings[i].k : NZ;
        if (inside)
          for (; z < next; ++z)
            out.or_word(job.origin[0] + (col % nbx) * 8, job.origin[1] + (col / nbx) * 8,
                        job.origin[2] + z, inside);
        z = next;
        if (!more) break;
      }
    }
  }

  // Crossings of an analytic or user primitive with the tile's lines along w: a crossing of a
  // surface whose normal points to -w enters the solid (+1).
  void shape(const LatticeShape& sh, int w, int a, int b, const TileJob& job,
             std::vector<Crossing>& out) const {
    const int64_t A0 = job.origin[size_t(a)], NA = job.size[size_t(a)];
    const int64_t B0 = job.origin[size_t(b)], NB = job.size[size_t(b)];
    const int64_t W0 = job.origin[size_t(w)], NW = job.size[size_t(w)];
    const int64_t ia0 = std::max<int64_t>(A0, int64_t(std::ceil(sh.lo[a] - 0.5)));
    const int64_t ia1 = std::min<int64_t>(A0 + NA - 1, int64_t(std::floor(sh.hi[a] - 0.5)));
    const int64_t ib0 = std::max<int64_t>(B0, int64_t(std::ceil(sh.lo[b] - 0.5)));
    const int64_t ib1 = std::min<int64_t>(B0 + NB - 1, int64_t(std::floor(sh.hi[b] - 0.5)));
    Vec3d dir{0, 0, 0};
    dir[w] = g_.voxel_size;
    struct Hits final : LineHits {
      std::vector<Crossing>* out;
      uint32_t line;
      int w;
      int64_t W0, NW;
      void hit(double t, const Vec3d& n) override {
        // The first voxel whose centre lies above the crossing.
        const int64_t k = int64_t(std::floor(t - 0.5)) + 1;
        const int16_t s = n[w] < 0 ? 1 : -1;
        if (k <= W0)
          out->push_back({line, 0, s, 1});
        else if (k < W0 + NW)
          out->push_back({line, int32_t(k - W0), s, 1});
      }
    } hits;
    hits.out = &out, hits.w = w, hits.W0 = W0, hits.NW = NW;
    for (int64_t ib = ib0; ib <= ib1; ++ib)
      for (int64_t ia = ia0; ia <= ia1; ++ia) {
        double X[3];
        X[a] = double(ia) + 0.5, X[b] = double(ib) + 0.5, X[w] = 0;
        hits.line = uint32_t((ib - B0) * NA + (ia - A0));
        sh.prim->intersect(g_.world(X), dir, sh.lo[w] - 1, double(W0 + NW), hits);
      }
  }

  // Whether the line X + t D along w meets triangle V: its point (X[a], X[b]) against the
  // projection onto (a, b) of orientation sigma (certain when `clear`), a double filter first,
  // the exact perturbed test where the filter cannot decide.
  static bool line_meets(const double* const V[3], int a, int b, const double X[3],
                         const double D[3], double sigma, bool clear) {
    const double qa = X[a], qb = X[b];
    int verdict = clear ? 1 : 0;  // 1 inside, -1 outside, 0 undecided
    for (int i = 0; i < 3 && verdict != 0; ++i) {
      const double* E0 = V[i];
      const double* E1 = V[(i + 1) % 3];
      const double da = E1[a] - E0[a], db = E1[b] - E0[b];
      const double ra = qa - E0[a], rb = qb - E0[b];
      const double l = sigma * (da * rb - db * ra);
      const double tol = 1e-13 * (std::fabs(da * rb) + std::fabs(db * ra)) + 1e-300;
      if (l < -tol)
        verdict = -1;
      else if (l <= tol)
        verdict = 0;
      if (verdict == -1) return false;
    }
    return verdict == 1 || perturbed_line_meets_triangle(X, D, V[0], V[1], V[2]);
  }

  // Crossings of triangle (p0, p1, p2) with the tile's lines along w.
  void triangle(const std::array<double, 3>& P0, const std::array<double, 3>& P1,
                const std::array<double, 3>& P2, int w, int a, int b, const TileJob& job,
                std::vector<Crossing>& out) const {
    const int64_t A0 = job.origin[size_t(a)], NA = job.size[size_t(a)];
    const int64_t B0 = job.origin[size_t(b)], NB = job.size[size_t(b)];
    const int64_t W0 = job.origin[size_t(w)], NW = job.size[size_t(w)];
    const double* V[3] = {P0.data(), P1.data(), P2.data()};
    double lo_a = V[0][a], hi_a = V[0][a], lo_b = V[0][b], hi_b = V[0][b];
    double mag = 1;
    for (int i = 0; i < 3; ++i) {
      lo_a = std::min(lo_a, V[i][a]), hi_a = std::max(hi_a, V[i][a]);
      lo_b = std::min(lo_b, V[i][b]), hi_b = std::max(hi_b, V[i][b]);
      for (int ax = 0; ax < 3; ++ax) mag = std::max(mag, std::fabs(V[i][ax]));
    }
    // Lines (ia + 0.5, ib + 0.5) within the projected bounds, padded: the exact test decides.
    const double pad = 1e-9 * mag;
    const int64_t ia0 = std::max<int64_t>(A0, int64_t(std::ceil(lo_a - 0.5 - pad)));
    const int64_t ia1 = std::min<int64_t>(A0 + NA - 1, int64_t(std::floor(hi_a - 0.5 + pad)));
    const int64_t ib0 = std::max<int64_t>(B0, int64_t(std::ceil(lo_b - 0.5 - pad)));
    const int64_t ib1 = std::min<int64_t>(B0 + NB - 1, int64_t(std::floor(hi_b - 0.5 + pad)));
    if (ia0 > ia1 || ib0 > ib1) return;

    const double e1[3] = {V[1][0] - V[0][0], V[1][1] - V[0][1], V[1][2] - V[0][2]};
    const double e2[3] = {V[2][0] - V[0][0], V[2][1] - V[0][1], V[2][2] - V[0][2]};
    const double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                         e1[0] * e2[1] - e1[1] * e2[0]};
    // Orientation of the projection onto (a, b) (a < b): n_w, except -n_y for w = y.
    const double flip = w == 1 ? -1 : 1;
    const double orient = flip * n[w];
    const double orient_tol =
        1e-13 * (std::fabs(e1[a] * e2[b]) + std::fabs(e1[b] * e2[a])) + 1e-300;
    const bool clear_orient = std::fabs(orient) > orient_tol;
    const double sigma = orient > 0 ? 1 : -1;
    double D[3] = {0, 0, 0};
    D[w] = 1;
    int normal = 0;  // exact sign of n_w, once needed
    auto normal_w = [&] {
      if (normal == 0)
        normal = clear_orient ? (n[w] > 0 ? 1 : -1) : normal_sign(V[0], V[1], V[2], w);
      return normal;
    };
    // Depth along w of the plane at a line, with an error bound.
    const double slope_a = -n[a] / n[w], slope_b = -n[b] / n[w];
    const bool depth_ok = std::isfinite(slope_a) && std::isfinite(slope_b);
    const double depth_tol =
        1e-9 * (1 + mag) * (1 + (depth_ok ? std::fabs(slope_a) + std::fabs(slope_b) : 0));

    for (int64_t ib = ib0; ib <= ib1; ++ib)
      for (int64_t ia = ia0; ia <= ia1; ++ia) {
        const double qa = double(ia) + 0.5, qb = double(ib) + 0.5;
        double X[3];
        X[a] = qa, X[b] = qb, X[w] = 0;
        if (!line_meets(V, a, b, X, D, sigma, clear_orient)) continue;
        // Entering a solid along +w crosses a face whose normal points to -w: +1.
        const auto s = int16_t(-normal_w());  // +1 or -1
        // The first voxel k whose centre k + 0.5 lies above the crossing.
        int64_t lo_k = W0, hi_k = W0 + NW;  // the answer is searched in [lo_k, hi_k]
        if (depth_ok) {
          const double depth = V[0][w] + slope_a * (qa - V[0][a]) + slope_b * (qb - V[0][b]);
          const double m_lo = std::floor(depth - 0.5 - depth_tol);
          const double m_hi = std::floor(depth - 0.5 + depth_tol);
          if (m_hi + 1 <= double(W0)) {
            out.push_back({uint32_t((ib - B0) * NA + (ia - A0)), 0, s});
            continue;
          }
          if (m_lo + 1 >= double(W0 + NW)) continue;
          lo_k = std::max<int64_t>(W0, int64_t(m_lo) + 1);
          hi_k = std::min<int64_t>(W0 + NW, int64_t(m_hi) + 1);
        }
        // Whether the crossing lies above centre m: exact, ties by the perturbation.
        auto above = [&](int64_t m) {
          X[w] = double(m) + 0.5;
          const int side = crossing_side(V[0], V[1], V[2], X, D);
          if (side == 1) return true;
          if (side == -1 || side == 2) return false;
          return exact_tie_pieces(m, V[0], V[1], V[2], D).first == m;
        };
        while (lo_k < hi_k) {
          const int64_t mid = lo_k + (hi_k - lo_k) / 2;
          if (above(mid))
            lo_k = mid + 1;
          else
            hi_k = mid;
        }
        if (lo_k >= W0 + NW) continue;
        out.push_back({uint32_t((ib - B0) * NA + (ia - A0)), int32_t(lo_k - W0), s});
      }
  }

  const LatticeGeometry& g_;
  const SolidTiles& tiles_;
  const GeneralizedSolid* generalized_;  // null: the winding rule (or the vote)
  mutable tbb::enumerable_thread_specific<std::array<TileGrid, 3>> local_;
};

}  // namespace

std::unique_ptr<TileEngine> make_center_engine(const LatticeGeometry& g, const SolidTiles& tiles,
                                               const GeneralizedSolid* generalized) {
  return std::make_unique<CenterEngine>(g, tiles, generalized);
}

}  // namespace topovox::detail
