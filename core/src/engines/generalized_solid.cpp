// The generalized solid: the winding number tree over a pass's meshes, the closed-cycle test, and
// the tile fill that evaluates w once per run of voxels between crossings.
#include "engines/generalized_solid.h"

#include <algorithm>
#include <array>
#include <cmath>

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

bool zero_area(const LatticeGeometry& g, const uint32_t* t) {
  const auto& a = g.vertex(t[0]);
  const auto& b = g.vertex(t[1]);
  const auto& c = g.vertex(t[2]);
  const double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  return e1[1] * e2[2] - e1[2] * e2[1] == 0 && e1[2] * e2[0] - e1[0] * e2[2] == 0 &&
         e1[0] * e2[1] - e1[1] * e2[0] == 0;
}

// The boundary of the triangles of non-zero area as a 1-chain: vertices welded by exact lattice
// position (a triangle soup welds to its indexed mesh), each undirected edge with the number of
// its uses in one direction less those in the other. Empty iff the triangles form a closed
// 2-cycle: the generalized winding number is then the degree, an integer equal to the z winding
// off the surface (self-intersections, nested and overlapping shells included).
std::vector<BoundaryEdge> boundary_of(const LatticeGeometry& g, const std::vector<uint32_t>& tris,
                                      const CancelToken* cancel) {
  const size_t nv = g.exact.size() / 3;
  std::vector<uint32_t> by_position(nv);
  for (uint32_t v = 0; v < nv; ++v) by_position[v] = v;
  std::sort(by_position.begin(), by_position.end(), [&](uint32_t x, uint32_t y) {
    return g.vertex(x) != g.vertex(y) ? g.vertex(x) < g.vertex(y) : x < y;
  });
  // weld[v]: the first vertex (in position order) at v's position.
  std::vector<uint32_t> weld(nv);
  for (size_t i = 0; i < nv; ++i)
    weld[by_position[i]] = i > 0 && g.vertex(by_position[i]) == g.vertex(by_position[i - 1])
                               ? weld[by_position[i - 1]]
                               : by_position[i];
  by_position = {};
  struct Edge {
    uint64_t key;  // lower vertex, then higher vertex
    int32_t sign;  // +1 from lower to higher
  };
  std::vector<Edge> edges;
  edges.reserve(tris.size());
  for (size_t t = 0; t < tris.size(); t += 3) {
    if (cancel && (t & 0xFFFF) == 0) cancel->check();
    if (zero_area(g, &tris[t])) continue;
    for (size_t e = 0; e < 3; ++e) {
      const uint32_t u = weld[tris[t + e]], v = weld[tris[t + (e + 1) % 3]];
      if (u == v) continue;
      edges.push_back({uint64_t(std::min(u, v)) << 32 | std::max(u, v), u < v ? 1 : -1});
    }
  }
  std::sort(edges.begin(), edges.end(), [](const Edge& x, const Edge& y) { return x.key < y.key; });
  std::vector<BoundaryEdge> out;
  for (size_t i = 0; i < edges.size();) {
    int32_t sum = 0;
    const uint64_t key = edges[i].key;
    for (; i < edges.size() && edges[i].key == key; ++i) sum += edges[i].sign;
    if (sum != 0)
      out.push_back({g.vertex(uint32_t(key >> 32)), g.vertex(uint32_t(key & 0xFFFFFFFFu)), sum});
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
  boundary_ = boundary_of(g, tris, cancel);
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

// One line of the tile: its centres' x, y and the windings of its runs.
struct LineRuns {
  const std::vector<BoundaryEdge>& boundary;
  const WindingNumber* field;  // null: w from the boundary
  double x, y, z0;             // lattice coordinates of the line's first centre
  TileGrid& out;
  int64_t X, Y, Z0;
  uint64_t evaluations = 0;

  bool inside(int64_t z, int64_t winding, int64_t shape_winding) {
    const double q[3] = {x, y, z0 + double(z)};
    ++evaluations;
    if (!field) {
      const double up[3] = {x, y, q[2] + 1};
      double w = double(winding);
      for (const BoundaryEdge& e : boundary) {
        bool on_strip = false;
        double strip = triangle_winding(e.b.data(), e.a.data(), up, q, on_strip);
        if (on_strip) strip = beside_strip(e, q);
        w -= e.multiplicity * strip;
      }
      return std::fabs(w) >= 0.5;
    }
    const WindingValue v = (*field)(q);
    if (v.on_surface) return winding != 0;
    return std::fabs(v.value + double(shape_winding)) >= 0.5;
  }
  void mark(int64_t from, int64_t to) {  // [from, to]
    for (int64_t z = from; z <= to; ++z) out.mark(X, Y, Z0 + z);
  }
  // Run [lo, hi] whose end decisions are known: bisected only where they disagree.
  void bisect(int64_t lo, bool in_lo, int64_t hi, bool in_hi, int64_t winding, int64_t shape) {
    while (true) {
      if (in_lo == in_hi) {
        if (in_lo) mark(lo, hi);
        return;
      }
      if (hi == lo + 1) {
        if (in_lo) mark(lo, lo);
        if (in_hi) mark(hi, hi);
        return;
      }
      const int64_t mid = lo + (hi - lo) / 2;
      const bool in_mid = inside(mid, winding, shape);
      bisect(lo, in_lo, mid, in_mid, winding, shape);
      lo = mid, in_lo = in_mid;
    }
  }
  void run(int64_t lo, int64_t hi, int64_t winding, int64_t shape) {
    if (lo > hi) return;
    const bool in_lo = inside(lo, winding, shape);
    const bool in_hi = lo == hi ? in_lo : inside(hi, winding, shape);
    bisect(lo, in_lo, hi, in_hi, winding, shape);
  }
};

}  // namespace

void GeneralizedSolid::fill(const TileJob& job, std::vector<Crossing>& crossings, TileGrid& out,
                            TileCounters& counters, const CancelToken* cancel) const {
  std::sort(crossings.begin(), crossings.end(), [](const Crossing& p, const Crossing& q) {
    return p.line != q.line ? p.line < q.line : p.k < q.k;
  });
  const int64_t NX = job.size[0], NY = job.size[1], NZ = job.size[2];
  size_t i = 0;
  for (int64_t line = 0; line < NX * NY; ++line) {
    if (cancel && (line & 63) == 0) cancel->check();
    const int64_t X = job.origin[0] + line % NX, Y = job.origin[1] + line / NX;
    LineRuns runs{boundary_,
                  field_ ? &*field_ : nullptr,
                  double(X) + 0.5,
                  double(Y) + 0.5,
                  double(job.origin[2]) + 0.5,
                  out,
                  X,
                  Y,
                  job.origin[2]};
    int64_t winding = 0, shape = 0, start = 0;
    while (i < crossings.size() && crossings[i].line == uint32_t(line)) {
      const int32_t k = crossings[i].k;
      runs.run(start, k - 1, winding, shape);
      for (; i < crossings.size() && crossings[i].line == uint32_t(line) && crossings[i].k == k;
           ++i) {
        winding += crossings[i].s;
        if (crossings[i].shape) shape += crossings[i].s;
      }
      start = k;
    }
    runs.run(start, NZ - 1, winding, shape);
    counters.evaluations += runs.evaluations;
  }
}

}  // namespace topovox::detail
