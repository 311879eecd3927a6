// The generalized solid: the winding number tree over a pass's meshes, the closed-cycle test, and
// the tile fill that evaluates w once per run of voxels between crossings.
#include "engines/generalized_solid.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <numeric>

#include "pipeline/saturating.h"

namespace topovox::detail {

namespace {

// The pass's mesh triangles (quads split as Embree splits them) as indices into g.exact.
std::vector<uint32_t> mesh_triangles(const LatticeGeometry& g) {
  std::vector<uint32_t> out;
  const PrimitiveRange meshes = g.meshes();
  out.reserve(3 * (size_t(meshes.size()) + g.quad_count()));
  for (uint32_t p = meshes.first; p < meshes.end; ++p) {
    uint32_t tri[2][3];
    const int n = primitive_triangles(g, p, tri);
    for (int t = 0; t < n; ++t) out.insert(out.end(), tri[t], tri[t] + 3);
  }
  return out;
}

}  // namespace

uint64_t GeneralizedSolid::bytes_for(uint64_t triangles) {
  // The tree, plus while the boundary is found the index list, the welds and the edges (at most
  // 3 per triangle, 16 bytes each), then up to 3 boundary edges per triangle.
  return sat_add(WindingNumber::bytes_for(triangles),
                 sat_mul(triangles, 3 * sizeof(uint32_t) + 3 * sizeof(uint32_t) + 3 * 16 +
                                        3 * sizeof(BoundaryEdge)));
}

uint64_t GeneralizedSolid::bytes() const {
  return boundary_.size() * sizeof(BoundaryEdge) + (field_ ? field_->bytes() : 0);
}

GeneralizedSolid::GeneralizedSolid(const LatticeGeometry& g, uint64_t budget,
                                   const CancelToken* cancel) {
  const uint64_t n = uint64_t(g.triangle_count()) + 2 * uint64_t(g.quad_count());
  if (bytes_for(n) > budget)
    throw Error(StatusCode::kResourceExhausted,
                "memory_budget: the generalized winding number over " + std::to_string(n) +
                    " triangles needs " + mib_text(bytes_for(n)) + ", more than the " +
                    mib_text(budget) + " left of the budget");
  const std::vector<uint32_t> tris = mesh_triangles(g);
  boundary_ = boundary_of(
      tris, g.exact.size() / 3, [&](uint32_t v) { return g.vertex(v); }, cancel);
  if (boundary_.size() > kBoundaryEvaluationLimit)
    field_.emplace(std::span<const double>(g.exact), std::span<const uint32_t>(tris),
                   WindingNumberOptions{}, budget, cancel);
}

namespace {

// The winding of the vertical strip above boundary edge e seen from a centre q that lies in it
// (a z line in the strip's plane, on lattice diagonals of symmetric meshes): the limit from the
// side to which the crossings' perturbation moves the line, (-e, -e^2) in x and y, for the strip's
// jump there is the jump of k that the perturbation decided. Taken numerically a millionth of a
// voxel to that side.
double beside_strip(const BoundaryEdge& e, const double q[3]) {
  const double dx = e.b[0] - e.a[0], dy = e.b[1] - e.a[1];
  // sign of cross((b - a), (-e, -e^2)) = e (b_y - a_y) - e^2 (b_x - a_x)
  const double side = dy != 0 ? (dy > 0 ? 1 : -1) : (dx < 0 ? 1 : -1);
  const double len = std::hypot(dx, dy);
  if (len == 0) return 0;  // a vertical edge: its strip has no area
  const double h = 1e-6 * (1 + 1e-6 * std::max(std::fabs(q[0]), std::fabs(q[1])));
  const double moved[3] = {q[0] - side * h * dy / len, q[1] + side * h * dx / len, q[2]};
  const double up[3] = {moved[0], moved[1], moved[2] + 1};
  return triangle_winding(e.b.data(), e.a.data(), up, moved);
}

}  // namespace

namespace {

// What a tile's line holds: its crossings [begin, end) in the sorted list, and, when all of them
// lie below the tile (`free`: the whole line in the tile is one run), that run's windings.
struct LineCrossings {
  size_t begin = 0, end = 0;
  bool free = true;
  int64_t winding = 0, shape = 0;      // over every crossing: the windings at the tile's top
  int64_t below = 0, below_shape = 0;  // over those below the tile: the windings at its bottom
};

// Sets the voxels [x0, x1) x [y0, y1) x [z0, z1] (tile-local) a brick layer word at a time.
void fill_box(TileGrid& out, const TileJob& job, int64_t x0, int64_t x1, int64_t y0, int64_t y1,
              int64_t z0, int64_t z1) {
  for (int64_t by = y0 & ~int64_t{7}; by < y1; by += 8)
    for (int64_t bx = x0 & ~int64_t{7}; bx < x1; bx += 8) {
      uint64_t bits = 0;
      for (int64_t y = std::max(y0, by); y < std::min(y1, by + 8); ++y)
        for (int64_t x = std::max(x0, bx); x < std::min(x1, bx + 8); ++x)
          bits |= uint64_t{1} << ((x - bx) + 8 * (y - by));
      for (int64_t z = z0; z <= z1; ++z)
        out.or_word(job.origin[0] + bx, job.origin[1] + by, job.origin[2] + z, bits);
    }
}

// The tile's lines decided block by block: a block of lines that are all free with the same
// windings is a box of voxels between the same crossings, w harmonic inside it; it is decided at
// its 8 corner voxels and split in four only where they disagree (the 2D form of deciding a run
// at its ends), down to single lines, which are decided run by run.
class TileRuns {
  // h may differ this much between a line's ends and still count as smooth; a run is decided
  // from it when its interpolated w is this far from 1/2.
  static constexpr double kSmoothExcess = 0.1, kClearMargin = 0.25;

 public:
  TileRuns(const GeneralizedSolid::Evaluator& eval, const TileJob& job,
           const std::vector<Crossing>& crossings, TileGrid& out, const CancelToken* cancel)
      : eval_(eval), job_(job), crossings_(crossings), out_(out), cancel_(cancel) {
    const int64_t NX = job.size[0], NY = job.size[1];
    lines_.resize(size_t(NX * NY));
    for (size_t i = 0; i < crossings.size(); ++i) {
      LineCrossings& l = lines_[crossings[i].line];
      if (l.begin == l.end) l.begin = i;
      l.end = i + 1;
      if (crossings[i].k > 0) l.free = false;
      l.winding += crossings[i].s;
      if (crossings[i].shape) l.shape += crossings[i].s;
      if (crossings[i].k == 0) {
        l.below += crossings[i].s;
        if (crossings[i].shape) l.below_shape += crossings[i].s;
      }
    }
    // The boundary edges whose strips may pass between the tile's lines (bounds + 1 voxel).
    for (const BoundaryEdge& e : *eval.boundary) {
      const double lo_x = std::min(e.a[0], e.b[0]) - double(job.origin[0]) - 1.5;
      const double hi_x = std::max(e.a[0], e.b[0]) - double(job.origin[0]) + 0.5;
      const double lo_y = std::min(e.a[1], e.b[1]) - double(job.origin[1]) - 1.5;
      const double hi_y = std::max(e.a[1], e.b[1]) - double(job.origin[1]) + 0.5;
      if (hi_x >= 0 && lo_x < double(NX) && hi_y >= 0 && lo_y < double(NY))
        walls_.push_back({lo_x, hi_x, lo_y, hi_y});
    }
  }
  uint64_t evaluations() const { return evaluations_; }

  void block(int64_t x0, int64_t x1, int64_t y0, int64_t y1) {
    if (cancel_ && (x1 - x0) * (y1 - y0) >= 64) cancel_->check();
    if (x1 - x0 == 1 && y1 - y0 == 1) return line(x0, y0);
    if (uniform(x0, x1, y0, y1)) return free_block(x0, x1, y0, y1);
    if (!smooth_block(x0, x1, y0, y1)) split(x0, x1, y0, y1);
  }

 private:
  // Lines all free with the same windings: decided at the box's 8 corners.
  void free_block(int64_t x0, int64_t x1, int64_t y0, int64_t y1) {
    const LineCrossings& l = at(x0, y0);
    const int64_t top = job_.size[2] - 1;
    const bool first = inside(x0, y0, 0, l);
    // The other distinct corners (a block one voxel wide or tall has fewer than 8).
    const int64_t xs[2] = {x0, x1 - 1}, ys[2] = {y0, y1 - 1}, zs[2] = {0, top};
    const int nx = x1 - x0 > 1 ? 2 : 1, ny = y1 - y0 > 1 ? 2 : 1, nz = top > 0 ? 2 : 1;
    for (int i = 0; i < nx; ++i)
      for (int j = 0; j < ny; ++j)
        for (int k = 0; k < nz; ++k)
          if ((i | j | k) && inside(xs[i], ys[j], zs[k], l) != first) return split(x0, x1, y0, y1);
    if (first) fill_box(out_, job_, x0, x1, y0, y1, 0, top);
  }

  // A block no boundary strip passes through: h = w - k is harmonic in its prism (it is
  // continuous across the faces). Where h at the box's 8 corners is nearly the same, every run of
  // every line is decided from h interpolated between them, unless its w is near 1/2. False
  // (nothing done) when the block does not qualify.
  bool smooth_block(int64_t x0, int64_t x1, int64_t y0, int64_t y1) {
    for (const Wall& w : walls_)
      if (w.hi_x >= double(x0) && w.lo_x < double(x1) && w.hi_y >= double(y0) &&
          w.lo_y < double(y1))
        return false;
    const int64_t top = job_.size[2] - 1;
    double h[2][2][2];
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) {
        const int64_t x = i ? x1 - 1 : x0, y = j ? y1 - 1 : y0;
        const LineCrossings& l = at(x, y);
        if (!excess(x, y, 0, l.below, l.below_shape, h[i][j][0]) ||
            !excess(x, y, top, l.winding, l.shape, h[i][j][1]))
          return false;
      }
    double lo = h[0][0][0], hi = lo;
    for (const auto& a : h)
      for (const auto& b : a)
        for (double v : b) lo = std::min(lo, v), hi = std::max(hi, v);
    if (hi - lo > kSmoothExcess) return false;
    const double sx = double(std::max<int64_t>(1, x1 - 1 - x0));
    const double sy = double(std::max<int64_t>(1, y1 - 1 - y0));
    const double sz = double(std::max<int64_t>(1, top));
    for (int64_t y = y0; y < y1; ++y)
      for (int64_t x = x0; x < x1; ++x) {
        const double u = double(x - x0) / sx, v = double(y - y0) / sy;
        auto h_at = [&](int64_t z) {
          const double t = double(z) / sz;
          double sum = 0;
          for (int i = 0; i < 2; ++i)
            for (int j = 0; j < 2; ++j)
              for (int k = 0; k < 2; ++k)
                sum += (i ? u : 1 - u) * (j ? v : 1 - v) * (k ? t : 1 - t) * h[i][j][k];
          return sum;
        };
        decide_runs(x, y, h_at);
      }
    return true;
  }

 private:
  const LineCrossings& at(int64_t x, int64_t y) const {
    return lines_[size_t(y * job_.size[0] + x)];
  }
  bool uniform(int64_t x0, int64_t x1, int64_t y0, int64_t y1) const {
    const LineCrossings& first = at(x0, y0);
    for (int64_t y = y0; y < y1; ++y)
      for (int64_t x = x0; x < x1; ++x) {
        const LineCrossings& l = at(x, y);
        if (!l.free || l.winding != first.winding || l.shape != first.shape) return false;
      }
    return true;
  }
  void split(int64_t x0, int64_t x1, int64_t y0, int64_t y1) {
    const int64_t xm = x1 - x0 > 1 ? x0 + (x1 - x0) / 2 : x1;
    const int64_t ym = y1 - y0 > 1 ? y0 + (y1 - y0) / 2 : y1;
    block(x0, xm, y0, ym);
    if (xm < x1) block(xm, x1, y0, ym);
    if (ym < y1) block(x0, xm, ym, y1);
    if (xm < x1 && ym < y1) block(xm, x1, ym, y1);
  }
  bool inside(int64_t x, int64_t y, int64_t z, const LineCrossings& l) {
    ++evaluations_;
    const double q[3] = {double(job_.origin[0] + x) + 0.5, double(job_.origin[1] + y) + 0.5,
                         double(job_.origin[2] + z) + 0.5};
    return eval_.inside(q, l.winding, l.shape);
  }
  // Line (x, y) run by run. h = w - k is continuous along the line (crossing a face, w and the
  // z winding k jump alike), constant on a closed part of the mesh and smooth away from the
  // boundary: h is taken at the line's two ends in the tile, and where it is nearly the same
  // there, runs whose w = k + h (h interpolated) is clearly on one side of 1/2 are decided from
  // it. The others, and every run of a line where h varies, are decided at their ends and
  // bisected where those disagree.
  void line(int64_t x, int64_t y) {
    const LineCrossings& l = at(x, y);
    const int64_t top = job_.size[2] - 1;
    double h_lo = 0, h_hi = 0;
    const bool smooth = !l.free && excess(x, y, 0, l.below, l.below_shape, h_lo) &&
                        excess(x, y, top, l.winding, l.shape, h_hi) &&
                        std::fabs(h_hi - h_lo) <= kSmoothExcess;
    const double span = double(std::max<int64_t>(1, top));
    if (smooth)
      decide_runs(x, y, [&](int64_t z) { return h_lo + (h_hi - h_lo) * double(z) / span; });
    else
      decide_runs(x, y, nullptr);
  }

  // The runs of line (x, y): those clearly decided by w = k + h_at(z) at both ends (when h_at is
  // given), the others at their ends by evaluation, bisected where those disagree.
  void decide_runs(int64_t x, int64_t y, const std::function<double(int64_t)>& h_at) {
    const LineCrossings& l = at(x, y);
    int64_t winding = 0, shape = 0, start = 0;
    auto one = [&](int64_t lo, int64_t hi) {
      if (lo > hi) return;
      if (h_at) {
        bool decided = true, in = false;
        for (int64_t z : {lo, hi}) {
          const double w = double(winding) + h_at(z);
          decided = decided && std::fabs(std::fabs(w) - 0.5) > kClearMargin;
          in = std::fabs(w) >= 0.5;
        }
        if (decided) {
          if (in) fill_box(out_, job_, x, x + 1, y, y + 1, lo, hi);
          return;
        }
      }
      run(x, y, lo, hi, winding, shape);
    };
    for (size_t i = l.begin; i < l.end;) {
      const int32_t k = crossings_[i].k;
      one(start, k - 1);
      for (; i < l.end && crossings_[i].k == k; ++i) {
        winding += crossings_[i].s;
        if (crossings_[i].shape) shape += crossings_[i].s;
      }
      start = k;
    }
    one(start, job_.size[2] - 1);
  }
  // h = w - k at voxel z of line (x, y), in a run of winding k; false where w is not defined.
  bool excess(int64_t x, int64_t y, int64_t z, int64_t winding, int64_t shape, double& h) {
    ++evaluations_;
    const double q[3] = {double(job_.origin[0] + x) + 0.5, double(job_.origin[1] + y) + 0.5,
                         double(job_.origin[2] + z) + 0.5};
    double w = 0;
    if (!eval_.value(q, winding, shape, w)) return false;
    h = w - double(winding);
    return true;
  }
  void run(int64_t x, int64_t y, int64_t lo, int64_t hi, int64_t winding, int64_t shape) {
    if (lo > hi) return;
    const LineCrossings windings{0, 0, true, winding, shape};
    const bool in_lo = inside(x, y, lo, windings);
    const bool in_hi = lo == hi ? in_lo : inside(x, y, hi, windings);
    bisect(x, y, lo, in_lo, hi, in_hi, windings);
  }
  void bisect(int64_t x, int64_t y, int64_t lo, bool in_lo, int64_t hi, bool in_hi,
              const LineCrossings& windings) {
    while (true) {
      if (in_lo == in_hi || hi == lo + 1) {
        if (in_lo == in_hi) {
          if (in_lo) fill_box(out_, job_, x, x + 1, y, y + 1, lo, hi);
        } else {
          fill_box(out_, job_, x, x + 1, y, y + 1, in_lo ? lo : hi, in_lo ? lo : hi);
        }
        return;
      }
      const int64_t mid = lo + (hi - lo) / 2;
      const bool in_mid = inside(x, y, mid, windings);
      bisect(x, y, lo, in_lo, mid, in_mid, windings);
      lo = mid, in_lo = in_mid;
    }
  }

  const GeneralizedSolid::Evaluator& eval_;
  const TileJob& job_;
  const std::vector<Crossing>& crossings_;
  TileGrid& out_;
  const CancelToken* cancel_;
  std::vector<LineCrossings> lines_;
  struct Wall {
    double lo_x, hi_x, lo_y, hi_y;  // a boundary edge's bounds in tile-local line indices
  };
  std::vector<Wall> walls_;
  uint64_t evaluations_ = 0;
};

}  // namespace

bool GeneralizedSolid::Evaluator::value(const double q[3], int64_t winding, int64_t shape_winding,
                                        double& w) const {
  if (!field) {
    const double up[3] = {q[0], q[1], q[2] + 1};
    w = double(winding);
    for (const BoundaryEdge& e : *boundary) {
      bool on_strip = false;
      double strip = triangle_winding(e.b.data(), e.a.data(), up, q, on_strip);
      if (on_strip) strip = beside_strip(e, q);
      w -= e.multiplicity * strip;
    }
    return true;
  }
  const WindingValue v = (*field)(q);
  w = v.value + double(shape_winding);
  return !v.on_surface;
}

bool GeneralizedSolid::Evaluator::inside(const double q[3], int64_t winding,
                                         int64_t shape_winding) const {
  double w = 0;
  if (!value(q, winding, shape_winding, w)) return winding != 0;
  return std::fabs(w) >= 0.5;
}

void GeneralizedSolid::fill(const TileJob& job, std::vector<Crossing>& crossings, TileGrid& out,
                            TileCounters& counters, const CancelToken* cancel) const {
  std::sort(crossings.begin(), crossings.end(), [](const Crossing& p, const Crossing& q) {
    return p.line != q.line ? p.line < q.line : p.k < q.k;
  });
  const Evaluator eval{&boundary_, field_ ? &*field_ : nullptr};
  TileRuns runs(eval, job, crossings, out, cancel);
  runs.block(0, job.size[0], 0, job.size[1]);
  counters.evaluations += runs.evaluations();
}

}  // namespace topovox::detail
