// The attribute pass over one tile: candidate primitives gathered once per tile and binned into
// its bricks, then per set voxel the nearest point of the geometry (cheap box and plane
// rejections before the exact closest point on a triangle), the interior rule for the rest.
#include "attributes/tile_attributes.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <tuple>

#include "attributes/gather.h"

namespace topovox::detail {

namespace {

using V3 = std::array<double, 3>;

// The search radius around a voxel centre (lattice units): a set surface voxel always has
// geometry within sqrt(3)/2 of its centre.
constexpr double kRadius = 1.0;
// Rejections compare lower bounds against the best distance plus this, so that rounding never
// rejects a primitive that would win: the result does not depend on the order of the candidates.
constexpr double kSlack = 1e-9;

double dot(const V3& a, const V3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

// One triangle of a mesh candidate, ready for the distance tests.
struct TriangleCandidate {
  V3 a, ab, ac;
  V3 unit_normal;  // 0 for a degenerate triangle (no plane or edge rejection)
  // Per edge (a-b, b-c, c-a) its unit outward normal in the plane and offset: a point is at least
  // max(0, edge_normal . p - edge_offset) from the triangle within the plane.
  V3 edge_normal[3];
  double edge_offset[3];
  double lo[3], hi[3];
  uint32_t geometry, primitive;
  uint32_t p;
  uint16_t pass;
  uint8_t sub;
};

// Any other candidate: an analytic or user primitive, a curve segment, Embree-only geometry.
struct OtherCandidate {
  PrimitiveKind kind;
  double lo[3], hi[3];
  uint32_t geometry, primitive, p;
  uint16_t pass;
  size_t samples_begin = 0, samples_end = 0;  // curves: sampled centre-line points (t, xyz)
};

// The best source found so far for one voxel: ordered by squared distance, then geometry, then
// primitive.
struct Best {
  double d2 = kRadius * kRadius;
  uint32_t geometry = kNoIndex, primitive = kNoIndex;
  bool found = false;
  // What gives the attributes.
  const TriangleCandidate* triangle = nullptr;
  const OtherCandidate* other = nullptr;
  double normal[3] = {0, 0, 0};
  double t = 0;

  bool improves(double d2_new, uint32_t g, uint32_t p) const {
    if (!(d2_new <= kRadius * kRadius)) return false;
    if (!found) return true;
    return std::tie(d2_new, g, p) < std::tie(d2, geometry, primitive);
  }
  double limit() const { return d2 + kSlack; }
};

// Squared distance from p to the triangle (a, a + ab, a + ac) and the barycentric weights of its
// closest point, by the Voronoi region of p (vertex, edge or face).
[[gnu::always_inline]] inline double closest_on_triangle(const V3& p, const V3& a, const V3& ab,
                                                         const V3& ac, std::array<double, 3>& w) {
  const V3 ap{p[0] - a[0], p[1] - a[1], p[2] - a[2]};
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  const V3 bp{ap[0] - ab[0], ap[1] - ab[1], ap[2] - ab[2]};
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  const V3 cp{ap[0] - ac[0], ap[1] - ac[1], ap[2] - ac[2]};
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  const double vc = d1 * d4 - d3 * d2, vb = d5 * d2 - d1 * d6, va = d3 * d6 - d5 * d4;
  if (d1 <= 0 && d2 <= 0) {
    w = {1, 0, 0};
  } else if (d3 >= 0 && d4 <= d3) {
    w = {0, 1, 0};
  } else if (d6 >= 0 && d5 <= d6) {
    w = {0, 0, 1};
  } else if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    w = {1 - v, v, 0};
  } else if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double v = d2 / (d2 - d6);
    w = {1 - v, 0, v};
  } else if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) {
    const double v = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    w = {0, 1 - v, v};
  } else {
    const double sum = va + vb + vc;
    const double v = vb / sum, u = vc / sum;
    w = std::isfinite(v) && std::isfinite(u) ? std::array<double, 3>{1 - v - u, v, u}
                                             : std::array<double, 3>{1, 0, 0};
  }
  double d = 0;
  for (size_t k = 0; k < 3; ++k) {
    const double q = a[k] + w[1] * ab[k] + w[2] * ac[k];
    d += (p[k] - q) * (p[k] - q);
  }
  return d;
}

double box_distance2(const V3& c, const double lo[3], const double hi[3]) {
  double d = 0;
  for (size_t k = 0; k < 3; ++k) {
    const double e = std::max({0.0, lo[k] - c[k], c[k] - hi[k]});
    d += e * e;
  }
  return d;
}

// The nearest triangle candidate of one voxel so far (compact: the sweep keeps one per voxel).
struct NearestTriangle {
  double d2 = kRadius * kRadius;
  uint32_t geometry = kNoIndex, primitive = kNoIndex;
  uint32_t candidate = kNoIndex;
};

// The lower bounds of try_triangle along one row of voxel centres (x varies, y and z fixed): the
// plane distance and the three in-plane edge distances are each linear in x, value = at + slope x.
struct RowBounds {
  double at[4], slope[4];  // the plane, then the edges

  RowBounds(const TriangleCandidate& t, double y, double z) {
    const V3& n = t.unit_normal;
    at[0] = n[1] * (y - t.a[1]) + n[2] * (z - t.a[2]) - n[0] * t.a[0], slope[0] = n[0];
    for (size_t e = 0; e < 3; ++e) {
      const V3& m = t.edge_normal[e];
      at[e + 1] = m[1] * y + m[2] * z - t.edge_offset[e], slope[e + 1] = m[0];
    }
  }
  // The squared lower bound on the distance from centre (x, y, z) to the triangle. Rounded
  // differently from a direct evaluation by far less than kSlack, so a comparison against
  // best + kSlack still only rejects a triangle that cannot win.
  double lower_bound(double x) const {
    const double plane = at[0] + slope[0] * x;
    double outside = 0;
    for (size_t e = 1; e < 4; ++e) outside = std::max(outside, at[e] + slope[e] * x);
    return plane * plane + outside * outside;
  }
};

// `weights` (null: not wanted) takes the closest point's barycentric weights with each improvement.
void try_triangle(const TriangleCandidate& t, uint32_t index, const V3& c, double lower_bound,
                  NearestTriangle& best, std::array<double, 3>* weights) {
  if (lower_bound > best.d2 + kSlack) return;
  std::array<double, 3> w;
  const double d2 = closest_on_triangle(c, t.a, t.ab, t.ac, w);
  if (!(d2 <= kRadius * kRadius)) return;
  if (best.candidate != kNoIndex &&
      !(std::tie(d2, t.geometry, t.primitive) < std::tie(best.d2, best.geometry, best.primitive)))
    return;
  best = {d2, t.geometry, t.primitive, index};
  if (weights) *weights = w;
}

// The full record of a voxel's nearest triangle.
void take_triangle(const NearestTriangle& n, const std::vector<TriangleCandidate>& triangles,
                   Best& best) {
  if (n.candidate == kNoIndex) return;
  const TriangleCandidate& t = triangles[n.candidate];
  best.d2 = n.d2, best.geometry = n.geometry, best.primitive = n.primitive, best.found = true;
  best.triangle = &t;
}

// Analytic and user primitives: the nearest crossing of the three axis lines through the centre
// within the radius (distance |t| along the line).
void try_shape(const OtherCandidate& o, const LatticeGeometry& g, double voxel_size, const V3& c,
               Best& best) {
  if (box_distance2(c, o.lo, o.hi) > best.limit()) return;
  struct Nearest final : LineHits {
    double t2 = 1e300;
    Vec3d n;
    void hit(double t, const Vec3d& normal) override {
      if (t * t < t2) t2 = t * t, n = normal;
    }
  };
  const double centre[3] = {c[0], c[1], c[2]};
  const Vec3d o_world = g.world(centre);
  for (int axis = 0; axis < 3; ++axis) {
    Vec3d d{0, 0, 0};
    d[axis] = voxel_size;
    Nearest hits;
    g.shape(o.p).prim->intersect(o_world, d, -kRadius, kRadius, hits);
    if (!best.improves(hits.t2, o.geometry, o.primitive)) continue;
    best.d2 = hits.t2, best.geometry = o.geometry, best.primitive = o.primitive;
    best.found = true, best.triangle = nullptr, best.other = &o;
    best.normal[0] = hits.n.x, best.normal[1] = hits.n.y, best.normal[2] = hits.n.z;
  }
}

// Curves: the nearest of the centre line's samples (at most 1/8 voxel apart).
void try_curve(const OtherCandidate& o, const std::vector<std::array<double, 4>>& samples,
               const V3& c, Best& best) {
  if (box_distance2(c, o.lo, o.hi) > best.limit()) return;
  for (size_t i = o.samples_begin; i < o.samples_end; ++i) {
    const auto& s = samples[i];
    const double d2 = (s[1] - c[0]) * (s[1] - c[0]) + (s[2] - c[1]) * (s[2] - c[1]) +
                      (s[3] - c[2]) * (s[3] - c[2]);
    if (!best.improves(d2, o.geometry, o.primitive)) continue;
    best.d2 = d2, best.geometry = o.geometry, best.primitive = o.primitive, best.found = true;
    best.triangle = nullptr, best.other = &o, best.t = s[0];
    best.normal[0] = best.normal[1] = best.normal[2] = 0;
  }
}

void sample_curve(const LatticeCurve& lc, std::vector<std::array<double, 4>>& out) {
  double speed = 0;  // a bound on |dq/dt|
  for (int a = 0; a < 3; ++a)
    speed += std::fabs(lc.q[a][1]) + 2 * std::fabs(lc.q[a][2]) + 3 * std::fabs(lc.q[a][3]);
  const int n = std::clamp(int(std::ceil(8 * speed)), 1, 1 << 16);
  for (int i = 0; i <= n; ++i) {
    const double t = double(i) / n;
    std::array<double, 4> s{t, 0, 0, 0};
    for (size_t a = 0; a < 3; ++a)
      s[a + 1] = lc.q[a][0] + t * (lc.q[a][1] + t * (lc.q[a][2] + t * lc.q[a][3]));
    out.push_back(s);
  }
}

// Where each set voxel of the tile is in the tile's voxel order: per brick (a dense map over the
// tile's bricks) its first voxel, per layer of a brick the set voxels before it.
struct VoxelSlots {
  std::array<int64_t, 3> nb{}, b0{};
  std::vector<int32_t> brick;        // dense brick -> index into the tile's bricks, or -1
  std::vector<uint32_t> layer_base;  // 8 per brick: voxels before the brick's layer z

  void build(const TileJob& tile, const TileBricks& bricks) {
    for (size_t a = 0; a < 3; ++a) {
      nb[a] = (tile.size[a] + 7) / 8;
      b0[a] = tile.origin[a] / kBrickSize;
    }
    brick.assign(size_t(nb[0] * nb[1] * nb[2]), -1);
    layer_base.resize(8 * bricks.bricks.size());
    uint32_t n = 0;
    for (size_t i = 0; i < bricks.bricks.size(); ++i) {
      const Brick& b = bricks.bricks[i];
      brick[dense(b.coord.x - b0[0], b.coord.y - b0[1], b.coord.z - b0[2])] = int32_t(i);
      for (size_t z = 0; z < 8; ++z) {
        layer_base[8 * i + z] = n;
        n += uint32_t(__builtin_popcountll(b.mask[z]));
      }
    }
  }
  size_t dense(int64_t x, int64_t y, int64_t z) const {
    return size_t((z * nb[1] + y) * nb[0] + x);
  }
};

// The bits of an 8-voxel row from x0 to x1 (0..7), 0 when x0 > x1.
uint64_t row_bits(int64_t x0, int64_t x1) {
  if (x0 > x1) return 0;
  return ((uint64_t{2} << x1) - 1) & ~((uint64_t{1} << x0) - 1);
}

// Where the sweep puts each voxel's nearest triangle (by voxel slot) and, with colour, the weights
// of its closest point (null without).
struct SweepResults {
  NearestTriangle* best;
  std::array<double, 3>* weights;
};

// Whether no voxel centre in the box [lo, hi] can be within the radius of triangle t by its lower
// bounds: the plane distance or an in-plane edge distance exceeds it over the whole box (each is
// linear: its range over the box is the value at the middle plus or minus the half extents through
// the weights). The margin (1e-6) covers the rounding of this and of RowBounds many times over
// for any lattice coordinate, so a box skipped here holds no voxel try_triangle would not reject.
bool out_of_reach(const TriangleCandidate& t, const double lo[3], const double hi[3]) {
  constexpr double kReach = kRadius + 1e-6;
  double mid[3], half[3];
  for (size_t a = 0; a < 3; ++a) mid[a] = 0.5 * (lo[a] + hi[a]), half[a] = 0.5 * (hi[a] - lo[a]);
  auto spread = [&](const V3& w) {
    return std::fabs(w[0]) * half[0] + std::fabs(w[1]) * half[1] + std::fabs(w[2]) * half[2];
  };
  const V3& n = t.unit_normal;
  const double plane =
      n[0] * (mid[0] - t.a[0]) + n[1] * (mid[1] - t.a[1]) + n[2] * (mid[2] - t.a[2]);
  if (std::fabs(plane) - spread(n) > kReach) return true;
  for (size_t e = 0; e < 3; ++e) {
    const V3& m = t.edge_normal[e];
    if (dot(m, {mid[0], mid[1], mid[2]}) - t.edge_offset[e] - spread(m) > kReach) return true;
  }
  return false;
}

// One triangle against the set voxels of one brick within [lo, hi] (tile voxel indices), row by
// row, the mask tested before any arithmetic. No clipping of a row by the plane: rows are short,
// and the per-voxel bound (four multiply-adds) costs less than the branches a clip takes.
void sweep_brick(const TileJob& tile, const TileBricks& bricks, const VoxelSlots& slots,
                 const TriangleCandidate& t, uint32_t ti, int32_t bi, const int64_t b[3],
                 const int64_t lo[3], const int64_t hi[3], const SweepResults& out) {
  const Brick& brick = bricks.bricks[size_t(bi)];
  int64_t first[3], last[3];
  for (size_t a = 0; a < 3; ++a)
    first[a] = std::max(lo[a], 8 * b[a]) - 8 * b[a],
    last[a] = std::min(hi[a], 8 * b[a] + 7) - 8 * b[a];
  double box_lo[3], box_hi[3];
  for (size_t a = 0; a < 3; ++a)
    box_lo[a] = double(tile.origin[a] + 8 * b[a] + first[a]) + 0.5,
    box_hi[a] = double(tile.origin[a] + 8 * b[a] + last[a]) + 0.5;
  if (out_of_reach(t, box_lo, box_hi)) return;
  const uint64_t x_bits = row_bits(first[0], last[0]);
  for (int64_t z = first[2]; z <= last[2]; ++z) {
    const uint64_t layer = brick.mask[size_t(z)];
    if (!layer) continue;
    const double cz = double(tile.origin[2] + 8 * b[2] + z) + 0.5;
    box_lo[2] = box_hi[2] = cz;
    if (out_of_reach(t, box_lo, box_hi)) continue;
    const uint32_t layer_base = slots.layer_base[8 * size_t(bi) + size_t(z)];
    for (int64_t y = first[1]; y <= last[1]; ++y) {
      const int shift = int(8 * y);
      const uint64_t in_row = (layer >> shift) & 0xFF;
      uint64_t row = in_row & x_bits;
      if (!row) continue;
      const double cy = double(tile.origin[1] + 8 * b[1] + y) + 0.5;
      const RowBounds row_bounds(t, cy, cz);
      const uint32_t base =
          layer_base + uint32_t(__builtin_popcountll(layer & ((uint64_t{1} << shift) - 1)));
      for (; row; row &= row - 1) {
        const int x = __builtin_ctzll(row);
        const uint32_t slot =
            base + uint32_t(__builtin_popcountll(in_row & ((uint64_t{1} << x) - 1)));
        const double cx = double(tile.origin[0] + 8 * b[0] + x) + 0.5;
        try_triangle(t, ti, {cx, cy, cz}, row_bounds.lower_bound(cx), out.best[slot],
                     out.weights ? &out.weights[slot] : nullptr);
      }
    }
  }
}

// The best source of every set voxel whose centre comes within the radius of a triangle's
// bounds: triangle by triangle over the set voxels of its grown bounds, brick by brick, so that
// each voxel meets only the triangles near it.
void sweep_triangles(const TileJob& tile, const TileBricks& bricks, const VoxelSlots& slots,
                     const std::vector<TriangleCandidate>& triangles, const SweepResults& out) {
  for (uint32_t ti = 0; ti < triangles.size(); ++ti) {
    const TriangleCandidate& t = triangles[ti];
    int64_t lo[3], hi[3];
    bool none = false;
    for (size_t a = 0; a < 3; ++a) {
      lo[a] = std::max<int64_t>(0, int64_t(std::ceil(t.lo[a] - kRadius - 0.5)) - tile.origin[a]);
      hi[a] = std::min<int64_t>(tile.size[a] - 1,
                                int64_t(std::floor(t.hi[a] + kRadius - 0.5)) - tile.origin[a]);
      none = none || hi[a] < lo[a];
    }
    if (none) continue;
    int64_t b[3];
    for (b[2] = lo[2] >> 3; b[2] <= hi[2] >> 3; ++b[2])
      for (b[1] = lo[1] >> 3; b[1] <= hi[1] >> 3; ++b[1])
        for (b[0] = lo[0] >> 3; b[0] <= hi[0] >> 3; ++b[0]) {
          const int32_t bi = slots.brick[slots.dense(b[0], b[1], b[2])];
          if (bi >= 0) sweep_brick(tile, bricks, slots, t, ti, bi, b, lo, hi, out);
        }
  }
}

// What one thread reuses from tile to tile.
struct Scratch {
  std::vector<uint32_t> ids;
  SeenPrimitives seen;
  std::vector<TriangleCandidate> triangles;
  std::vector<OtherCandidate> others;
  std::vector<std::array<double, 4>> samples;
  VoxelSlots slots;
  std::vector<NearestTriangle> best;
  std::vector<std::array<double, 3>> weights;  // with colour: the closest point's, per voxel
  // A triangle gives every voxel the same attributes but the colour: computed once per triangle
  // (when it first wins a voxel), with what its colour needs.
  std::vector<VoxelAttributes> triangle_values;
  std::vector<TriangleColour> triangle_colours;
  std::vector<uint8_t> triangle_known;
  std::vector<VoxelAttributes> values;
  std::vector<InteriorVoxel> interior;
};

void add_candidates(const AttributePassInput& in, uint16_t pass, const std::vector<uint32_t>& ids,
                    Scratch& s) {
  const PassSources& src = *in.sources;
  const LatticeGeometry& g = src.lattice();
  for (uint32_t p : ids) {
    const uint32_t geometry = src.geometry(p), primitive = src.primitive(p);
    if (g.is_mesh(p)) {
      uint32_t tri[2][3];
      const int n = primitive_triangles(g, p, tri);
      for (int k = 0; k < n; ++k) {
        TriangleCandidate c{};
        const V3 A = g.vertex(tri[k][0]), B = g.vertex(tri[k][1]), C = g.vertex(tri[k][2]);
        c.a = A;
        for (size_t a = 0; a < 3; ++a) {
          c.ab[a] = B[a] - A[a], c.ac[a] = C[a] - A[a];
          c.lo[a] = std::min({A[a], B[a], C[a]}), c.hi[a] = std::max({A[a], B[a], C[a]});
        }
        const V3 n3{c.ab[1] * c.ac[2] - c.ab[2] * c.ac[1], c.ab[2] * c.ac[0] - c.ab[0] * c.ac[2],
                    c.ab[0] * c.ac[1] - c.ab[1] * c.ac[0]};
        const double len = std::sqrt(dot(n3, n3));
        // A near-degenerate plane is no reliable lower bound: skip that rejection.
        const double scale = dot(c.ab, c.ab) + dot(c.ac, c.ac);
        if (len > 1e-6 * scale) {
          c.unit_normal = {n3[0] / len, n3[1] / len, n3[2] / len};
          const V3* corner[3] = {&A, &B, &C};
          for (size_t e = 0; e < 3; ++e) {
            const V3& P = *corner[e];
            const V3& Q = *corner[(e + 1) % 3];
            const V3 d{Q[0] - P[0], Q[1] - P[1], Q[2] - P[2]};
            const V3& u = c.unit_normal;
            V3 m{d[1] * u[2] - d[2] * u[1], d[2] * u[0] - d[0] * u[2], d[0] * u[1] - d[1] * u[0]};
            const double ml = std::sqrt(dot(m, m));
            if (!(ml > 0)) continue;  // left 0: no bound from this edge
            for (double& x : m) x /= ml;
            c.edge_normal[e] = m;
            c.edge_offset[e] = dot(m, P);
          }
        }
        c.geometry = geometry, c.primitive = primitive, c.p = p, c.pass = pass;
        c.sub = uint8_t(k);
        s.triangles.push_back(c);
      }
      continue;
    }
    OtherCandidate o{};
    o.kind = g.kind_of(p);
    primitive_bounds(g, p, o.lo, o.hi);
    o.geometry = geometry, o.primitive = primitive, o.p = p, o.pass = pass;
    if (o.kind == PrimitiveKind::kCurve) {
      o.samples_begin = s.samples.size();
      sample_curve(g.curve(p), s.samples);
      o.samples_end = s.samples.size();
    }
    s.others.push_back(o);
  }
}

// The attributes a voxel's best source gives when that is not a triangle.
VoxelAttributes attributes_of(const Best& best, const std::vector<AttributePassInput>& passes) {
  const OtherCandidate& o = *best.other;
  const PassSources& src = *passes[o.pass].sources;
  if (o.kind == PrimitiveKind::kCurve) return src.at_curve(o.p, best.t);
  return src.at_shape(o.p, best.normal);
}

// A voxel no surface is near and no shell contains: the first Embree-only geometry (subdivision
// surface, tube) whose bounds contain its centre, else none.
void bounds_fallback(const Scratch& s, const std::vector<AttributePassInput>& passes, const V3& c,
                     VoxelAttributes& out) {
  const OtherCandidate* first = nullptr;
  for (const OtherCandidate& o : s.others)
    if (o.kind == PrimitiveKind::kEmbreeOnly && box_distance2(c, o.lo, o.hi) == 0 &&
        (!first || o.geometry < first->geometry))
      first = &o;
  if (!first) return;
  const double none[3] = {0, 0, 0};
  out = passes[first->pass].sources->at_shape(first->p, none);
}

// The packed arrays of the requested attributes, sized for n voxels.
void size_arrays(const AttributeSet& set, size_t n, TileAttributes& out) {
  if (set.color) out.color.resize(n);
  if (set.material) out.material.resize(n);
  if (set.normal) out.normal.resize(3 * n);
  if (set.primitive) out.geometry.resize(n), out.primitive.resize(n);
}

// Voxel i's requested attributes into the sized arrays (its colour given apart).
void store(const AttributeSet& set, size_t i, const VoxelAttributes& v, uint32_t color,
           TileAttributes& out) {
  if (set.color) out.color[i] = color;
  if (set.material) out.material[i] = v.material;
  if (set.normal)
    for (size_t k = 0; k < 3; ++k) out.normal[3 * i + k] = v.normal[k];
  if (set.primitive) out.geometry[i] = v.geometry, out.primitive[i] = v.primitive;
}

void pack(const std::vector<VoxelAttributes>& values, const AttributeSet& set,
          TileAttributes& out) {
  const size_t n = values.size();
  size_arrays(set, n, out);
  for (size_t i = 0; i < n; ++i) {
    store(set, i, values[i], values[i].color, out);
  }
}

// Every voxel's values from its nearest triangle (each voxel has one), written to the packed
// arrays as pack does: what compute's general path gives, without the per-voxel record.
template <typename TriangleValue>
void pack_nearest_triangles(const std::vector<NearestTriangle>& best, const AttributeSet& set,
                            TriangleValue& triangle_value,
                            const std::vector<TriangleColour>& colours,
                            const std::vector<std::array<double, 3>>& weights,
                            TileAttributes& out) {
  const size_t n = best.size();
  size_arrays(set, n, out);
  for (size_t i = 0; i < n; ++i) {
    const uint32_t ti = best[i].candidate;
    const VoxelAttributes& v = triangle_value(ti);  // first: it prepares colours[ti]
    store(set, i, v, set.color ? colours[ti].at(weights[i]) : 0, out);
  }
}

}  // namespace

AttributePass::AttributePass(std::vector<AttributePassInput> passes, const AttributeSet& set)
    : passes_(std::move(passes)), set_(set) {}

void AttributePass::compute(const TileJob& tile, const TileBricks& bricks,
                            TileAttributes& out) const {
  if (bricks.bricks.empty()) return;
  thread_local Scratch s;
  s.triangles.clear(), s.others.clear(), s.samples.clear(), s.values.clear();
  s.interior.clear();
  const std::array<bool, 27> needed = neighbours_in_reach(tile, bricks);
  for (size_t i = 0; i < passes_.size(); ++i) {
    gather(passes_[i], tile, needed, kRadius, s.seen, s.ids);
    add_candidates(passes_[i], uint16_t(i), s.ids, s);
  }
  s.slots.build(tile, bricks);
  size_t count = 0;
  for (const Brick& b : bricks.bricks) count += size_t(b.count());
  s.best.assign(count, NearestTriangle{});
  if (set_.color) s.weights.resize(count);
  sweep_triangles(tile, bricks, s.slots, s.triangles,
                  {s.best.data(), set_.color ? s.weights.data() : nullptr});
  s.triangle_values.resize(s.triangles.size()), s.triangle_known.assign(s.triangles.size(), 0);
  if (set_.color) s.triangle_colours.resize(s.triangles.size());
  // A triangle's values, the same at every point of it but the colour, computed when first used.
  auto triangle_value = [&](uint32_t ti) -> const VoxelAttributes& {
    if (!s.triangle_known[ti]) {
      const TriangleCandidate& t = s.triangles[ti];
      s.triangle_values[ti] = passes_[t.pass].sources->at_mesh_triangle(
          t.p, t.sub, set_.color ? &s.triangle_colours[ti] : nullptr);
      s.triangle_known[ti] = 1;
    }
    return s.triangle_values[ti];
  };
  // The values of the nearest triangle of voxel n (its colour at the closest point's weights).
  auto triangle_at = [&](uint32_t ti, size_t n) {
    VoxelAttributes value = triangle_value(ti);
    if (set_.color) value.color = s.triangle_colours[ti].at(s.weights[n]);
    return value;
  };
  // With no other kind of candidate, a voxel a triangle is near takes its values directly; when
  // that is every voxel (a surface target), straight into the packed arrays.
  const bool triangles_only = s.others.empty();
  if (triangles_only && std::all_of(s.best.begin(), s.best.end(), [](const NearestTriangle& b) {
        return b.candidate != kNoIndex;
      })) {
    pack_nearest_triangles(s.best, set_, triangle_value, s.triangle_colours, s.weights, out);
    return;
  }
  const uint32_t default_color = passes_.front().sources->default_color();
  const LatticeGeometry& g0 = passes_.front().sources->lattice();
  size_t n = 0;
  for (const Brick& b : bricks.bricks) {
    const int64_t base[3] = {int64_t(b.coord.x) * kBrickSize, int64_t(b.coord.y) * kBrickSize,
                             int64_t(b.coord.z) * kBrickSize};
    for (int z = 0; z < kBrickSize; ++z)
      for (uint64_t word = b.mask[size_t(z)]; word; word &= word - 1, ++n) {
        const uint32_t nearest = s.best[n].candidate;
        const int bit = __builtin_ctzll(word);
        const int64_t v[3] = {base[0] + (bit & 7), base[1] + (bit >> 3), base[2] + z};
        const V3 c{double(v[0]) + 0.5, double(v[1]) + 0.5, double(v[2]) + 0.5};
        if (triangles_only && nearest != kNoIndex) {
          s.values.push_back(triangle_at(nearest, n));
          continue;
        }
        Best best;
        take_triangle(s.best[n], s.triangles, best);
        for (const OtherCandidate& o : s.others) {
          if (o.kind == PrimitiveKind::kShape)
            try_shape(o, passes_[o.pass].sources->lattice(), g0.voxel_size, c, best);
          else if (o.kind == PrimitiveKind::kCurve)
            try_curve(o, s.samples, c, best);
        }
        VoxelAttributes value;
        value.color = default_color;
        if (best.triangle) {
          value = triangle_at(nearest, n);
        } else if (best.found) {
          value = attributes_of(best, passes_);
        } else {
          bounds_fallback(s, passes_, c, value);
          s.interior.push_back({v[0], v[1], v[2], s.values.size()});
        }
        s.values.push_back(value);
      }
  }
  // Voxels no surface is near: the innermost shell that contains them (the pass with a solid).
  if (!s.interior.empty())
    for (const AttributePassInput& p : passes_)
      if (p.solid)
        interior_attributes(*p.sources, *p.solid, p.windings, tile, s.interior, s.values);
  pack(s.values, set_, out);
}

}  // namespace topovox::detail
