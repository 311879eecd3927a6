// The tiles a primitive meets: triangles clipped to rows and columns of tiles, curves split into
// short pieces, analytic and user primitives asked through may_meet on an octree of tiles.
#include "pipeline/primitive_tiles.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "geometry/curve_cubics.h"

namespace topovox::detail {

namespace {

// A convex polygon in lattice space. Clipping a polygon of n vertices by a half-space gives at
// most 2n (n + 1 while it stays convex, which rounding may spoil): a triangle clipped by the six
// planes of a box fits.
struct Polygon {
  static constexpr int kCapacity = 3 << 6;
  int n = 0;
  double v[kCapacity][3];
};

// The part of `in` where side * (x[axis] - c) >= 0 (Sutherland-Hodgman). A crossing point gets
// x[axis] = c exactly; its other coordinates are within a few ulps of the exact crossing.
void clip_half(const Polygon& in, int axis, double c, double side, Polygon& out) {
  out.n = 0;
  auto push = [&](const double p[3]) {
    for (int i = 0; i < 3; ++i) out.v[out.n][i] = p[i];
    ++out.n;
  };
  for (int i = 0; i < in.n; ++i) {
    const double* a = in.v[i];
    const double* b = in.v[(i + 1) % in.n];
    const double da = side * (a[axis] - c), db = side * (b[axis] - c);
    if (da >= 0) push(a);
    if ((da >= 0) == (db >= 0)) continue;
    const double t = da / (da - db);  // in [0, 1]: da and db have opposite signs
    double p[3];
    for (int k = 0; k < 3; ++k) p[k] = a[k] + t * (b[k] - a[k]);
    p[axis] = c;
    push(p);
  }
}

void clip_slab(const Polygon& in, int axis, double lo, double hi, Polygon& out) {
  Polygon half;
  clip_half(in, axis, lo, 1, half);
  clip_half(half, axis, hi, -1, out);
}

void polygon_range(const Polygon& p, int axis, double& lo, double& hi) {
  lo = p.v[0][axis], hi = lo;
  for (int i = 1; i < p.n; ++i) lo = std::min(lo, p.v[i][axis]), hi = std::max(hi, p.v[i][axis]);
}

// Tiles [first, last] of tile lattice axis `axis` that coordinates [lo, hi] (already grown)
// meet, within [min_tile, max_tile]; false when none.
bool tile_span(double lo, double hi, const TileLattice& tl, int32_t min_tile, int32_t max_tile,
               int32_t& first, int32_t& last) {
  const double t = tl.tile_size;
  const double f = std::floor(lo / t), l = std::floor(hi / t);
  if (l < double(min_tile) || f > double(max_tile)) return false;
  first = int32_t(std::max(f, double(min_tile)));
  last = int32_t(std::min(l, double(max_tile)));
  return true;
}

// Triangles and quads (a quad as its two triangles): for each row of tiles along y the polygons
// clipped to the row, for each column of the row clipped again along x, and the column's tiles
// along z from the clipped polygons' z range. A convex polygon clipped to a column is connected,
// so every tile of that range really meets it: the tiles visited are the tiles the primitive
// meets, grown by the slack (the margin plus far more than the clipping's rounding).
void mesh_tiles(const LatticeGeometry& g, uint32_t p, const TileLattice& tl, const TileBox& box,
                TileVisitor visit) {
  uint32_t tri[2][3];
  const int count = primitive_triangles(g, p, tri);
  Polygon poly[2];
  double magnitude =
      double(tl.tile_size) * double(std::max({tl.tiles[0], tl.tiles[1], tl.tiles[2]}));
  for (int t = 0; t < count; ++t) {
    poly[t].n = 3;
    for (int c = 0; c < 3; ++c)
      for (int a = 0; a < 3; ++a) {
        poly[t].v[c][a] = g.exact[3 * size_t(tri[t][c]) + size_t(a)];
        magnitude = std::max(magnitude, std::fabs(poly[t].v[c][a]));
      }
  }
  const double slack = kBinMargin + 1e-12 * (1 + magnitude);
  const double size = tl.tile_size;
  for (int32_t ty = box.lo[1]; ty <= box.hi[1]; ++ty) {
    Polygon row[2];
    double xlo = HUGE_VAL, xhi = -HUGE_VAL;
    for (int t = 0; t < count; ++t) {
      clip_slab(poly[t], 1, double(ty) * size - slack, double(ty + 1) * size + slack, row[t]);
      if (row[t].n == 0) continue;
      double l, h;
      polygon_range(row[t], 0, l, h);
      xlo = std::min(xlo, l), xhi = std::max(xhi, h);
    }
    int32_t tx0, tx1;
    if (xlo > xhi || !tile_span(xlo - slack, xhi + slack, tl, box.lo[0], box.hi[0], tx0, tx1))
      continue;
    for (int32_t tx = tx0; tx <= tx1; ++tx) {
      // Each polygon's tiles along z in this column; a quad's two ranges are merged.
      int32_t first[2], last[2];
      int ranges = 0;
      for (int t = 0; t < count; ++t) {
        if (row[t].n == 0) continue;
        Polygon column;
        clip_slab(row[t], 0, double(tx) * size - slack, double(tx + 1) * size + slack, column);
        if (column.n == 0) continue;
        double l, h;
        polygon_range(column, 2, l, h);
        if (tile_span(l - slack, h + slack, tl, box.lo[2], box.hi[2], first[ranges], last[ranges]))
          ++ranges;
      }
      if (ranges == 2 && first[1] <= last[0] + 1 && first[0] <= last[1] + 1) {
        first[0] = std::min(first[0], first[1]), last[0] = std::max(last[0], last[1]);
        ranges = 1;
      }
      if (ranges == 2 && first[1] < first[0])
        std::swap(first[0], first[1]), std::swap(last[0], last[1]);
      for (int r = 0; r < ranges; ++r)
        for (int32_t tz = first[r]; tz <= last[r]; ++tz) visit(tx, ty, tz);
    }
  }
}

// The cubic q restricted to [t0, t0 + h], as a cubic in s in [0, 1].
void sub_cubic(const double q[4], double t0, double h, double out[4]) {
  out[0] = cubic_at(q, t0);
  out[1] = h * (q[1] + t0 * (2 * q[2] + 3 * q[3] * t0));
  out[2] = h * h * (q[2] + 3 * q[3] * t0);
  out[3] = h * h * h * q[3];
}

// A curve's centre line: bisected until each piece's bounds span a few tiles, the tiles of the
// pieces' bounds, each once.
void curve_tiles(const LatticeCurve& c, const TileLattice& tl, const TileBox& box,
                 TileVisitor visit) {
  std::vector<std::array<int32_t, 3>> tiles;
  auto piece = [&](auto&& self, double t0, double h, int depth) -> void {
    double lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      double q[4];
      sub_cubic(c.q[a], t0, h, q);
      cubic_bounds(q, lo[a], hi[a]);
      const double scale =
          std::fabs(c.q[a][0]) + std::fabs(c.q[a][1]) + std::fabs(c.q[a][2]) + std::fabs(c.q[a][3]);
      const double pad = 1e-9 * (1 + scale);
      lo[a] -= pad, hi[a] += pad;
    }
    TileBox b = tile_box(lo, hi, tl);
    if (b.empty) return;
    // At most 2^18 pieces: far more than a curve across the largest grid needs.
    if (b.count() > 8 && depth < 18) {
      self(self, t0, 0.5 * h, depth + 1);
      self(self, t0 + 0.5 * h, 0.5 * h, depth + 1);
      return;
    }
    for (int a = 0; a < 3; ++a) b.lo[size_t(a)] = std::max(b.lo[size_t(a)], box.lo[size_t(a)]);
    for (int a = 0; a < 3; ++a) b.hi[size_t(a)] = std::min(b.hi[size_t(a)], box.hi[size_t(a)]);
    for (int32_t z = b.lo[2]; z <= b.hi[2]; ++z)
      for (int32_t y = b.lo[1]; y <= b.hi[1]; ++y)
        for (int32_t x = b.lo[0]; x <= b.hi[0]; ++x) tiles.push_back({x, y, z});
  };
  piece(piece, 0.0, 1.0, 0);
  std::sort(tiles.begin(), tiles.end());
  tiles.erase(std::unique(tiles.begin(), tiles.end()), tiles.end());
  for (const auto& t : tiles) visit(t[0], t[1], t[2]);
}

// An analytic or user primitive: an octree over its tile box, a node kept while may_meet
// accepts the node's box (grown by the margin), its tiles those of the nodes left at one tile.
void shape_tiles(const LatticeGeometry& g, const LatticeShape& s, const TileLattice& tl,
                 const TileBox& box, TileVisitor visit) {
  const double size = tl.tile_size;
  auto node = [&](auto&& self, const TileBox& b) -> void {
    double lo[3], hi[3];
    for (size_t a = 0; a < 3; ++a) {
      lo[a] = std::max(s.lo[a], double(b.lo[a]) * size - kBinMargin);
      hi[a] = std::min(s.hi[a], double(b.hi[a] + 1) * size + kBinMargin);
    }
    if (!s.prim->may_meet(g.world_box(lo, hi))) return;
    if (b.count() == 1) {
      visit(b.lo[0], b.lo[1], b.lo[2]);
      return;
    }
    size_t axis = 0;
    for (size_t a = 1; a < 3; ++a)
      if (b.hi[a] - b.lo[a] > b.hi[axis] - b.lo[axis]) axis = a;
    TileBox first = b, second = b;
    first.hi[axis] = b.lo[axis] + (b.hi[axis] - b.lo[axis]) / 2;
    second.lo[axis] = first.hi[axis] + 1;
    self(self, first);
    self(self, second);
  };
  node(node, box);
}

// The triangle's area inside the grid's tiles (clipped to their box), projected along its
// dominant normal axis, in tiles: the projection is covered by the columns of tiles it meets, each
// of area one, and the triangle meets a tile in each. Rounded down.
uint64_t triangle_tile_lower_bound(const LatticeGeometry& g, const uint32_t tri[3],
                                   const TileLattice& tl) {
  Polygon poly, half;
  poly.n = 3;
  for (int c = 0; c < 3; ++c)
    for (int a = 0; a < 3; ++a) poly.v[c][a] = g.exact[3 * size_t(tri[c]) + size_t(a)];
  const double size = tl.tile_size;
  for (int a = 0; a < 3; ++a) {
    clip_half(poly, a, 0, 1, half);
    clip_half(half, a, double(tl.tiles[size_t(a)]) * size, -1, poly);
    if (poly.n < 3) return 0;
  }
  double n[3] = {0, 0, 0};  // twice the area vector, in tiles squared
  for (int i = 0; i < poly.n; ++i) {
    const double* p = poly.v[i];
    const double* q = poly.v[(i + 1) % poly.n];
    n[0] += (p[1] * q[2] - p[2] * q[1]) / (size * size);
    n[1] += (p[2] * q[0] - p[0] * q[2]) / (size * size);
    n[2] += (p[0] * q[1] - p[1] * q[0]) / (size * size);
  }
  const double projected = 0.5 * std::max({std::fabs(n[0]), std::fabs(n[1]), std::fabs(n[2])});
  // Far below the rounding of the sums above, which hold terms of up to the grid's extent.
  const double lower = projected * (1 - 1e-6) - 1;
  return lower >= 1 ? uint64_t(std::min(lower, 1e18)) : 0;
}

void every_tile(const TileBox& b, TileVisitor visit) {
  for (int32_t z = b.lo[2]; z <= b.hi[2]; ++z)
    for (int32_t y = b.lo[1]; y <= b.hi[1]; ++y)
      for (int32_t x = b.lo[0]; x <= b.hi[0]; ++x) visit(x, y, z);
}

}  // namespace

TileLattice TileLattice::of(const Grid& grid, int tile_size) {
  TileLattice tl;
  for (size_t a = 0; a < 3; ++a) tl.tiles[a] = (grid.dims[a] + tile_size - 1) / tile_size;
  tl.tile_size = tile_size;
  return tl;
}

TileBox tile_box(const double lo[3], const double hi[3], const TileLattice& tl) {
  TileBox b;
  b.empty = false;
  for (size_t a = 0; a < 3; ++a) {
    const double l = std::floor((lo[a] - kBinMargin) / tl.tile_size);
    const double h = std::floor((hi[a] + kBinMargin) / tl.tile_size);
    const double last = double(tl.tiles[a] - 1);
    if (!(h >= 0 && l <= last)) {  // outside the grid (or NaN)
      b.empty = true;
      return b;
    }
    b.lo[a] = int32_t(std::max(l, 0.0));
    b.hi[a] = int32_t(std::min(h, last));
  }
  return b;
}

void for_each_primitive_tile(const LatticeGeometry& g, uint32_t p, const TileLattice& tl,
                             TileVisitor visit) {
  double lo[3], hi[3];
  primitive_bounds(g, p, lo, hi);
  const TileBox box = tile_box(lo, hi, tl);
  if (box.empty) return;
  if (box.count() == 1) {
    visit(box.lo[0], box.lo[1], box.lo[2]);
    return;
  }
  switch (g.kind_of(p)) {
    case PrimitiveKind::kTriangle:
    case PrimitiveKind::kQuad:
      return mesh_tiles(g, p, tl, box, visit);
    case PrimitiveKind::kCurve:
      return curve_tiles(g.curve(p), tl, box, visit);
    case PrimitiveKind::kShape:
      // A few tiles are cheaper to take than to ask about.
      if (box.count() <= 8) return every_tile(box, visit);
      return shape_tiles(g, g.shape(p), tl, box, visit);
    case PrimitiveKind::kEmbreeOnly:
      break;
  }
  every_tile(box, visit);
}

uint64_t primitive_tile_lower_bound(const LatticeGeometry& g, uint32_t p, const TileLattice& tl) {
  const PrimitiveKind kind = g.kind_of(p);
  if (kind == PrimitiveKind::kEmbreeOnly) {
    double lo[3], hi[3];
    primitive_bounds(g, p, lo, hi);
    return tile_box(lo, hi, tl).count();
  }
  if (kind != PrimitiveKind::kTriangle && kind != PrimitiveKind::kQuad) return 0;
  uint32_t tri[2][3];
  const int count = primitive_triangles(g, p, tri);
  uint64_t bound = 0;
  for (int t = 0; t < count; ++t) bound = std::max(bound, triangle_tile_lower_bound(g, tri[t], tl));
  return bound;
}

}  // namespace topovox::detail
