// The Embree engine's hits settled on the exact geometry: a float hit near a piece end or a
// primitive's boundary is decided by the exact predicates under the perturbation, and every place
// where a line passes exactly through a mesh vertex or edge is settled directly.
#include <algorithm>
#include <bit>
#include <cmath>

#include "engines/embree/embree_engine.h"
#include "engines/piece_marks.h"

namespace topovox::detail::embree {
namespace {

// The piece(s) of the crossing of line P + s*D (P on the plane w = W0) with triangle
// (a, b, c), which owns it: floor of its position, decided exactly next to a piece end, and
// an exact tie by the perturbation rule.
PieceRange owner_pieces(const double a[3], const double b[3], const double c[3], const double P[3],
                        const double D[3], int64_t W0) {
  double s, n[3];
  if (line_triangle(P, D, a, b, c, s, n) == Hit::kParallel) return {0, -1};
  int64_t k;
  if (tie_kind(double(W0) + s, k) == TieKind::kNone) return {k, k};
  double X[3];
  for (int i = 0; i < 3; ++i) X[i] = P[i] + double(k - W0) * D[i];
  const int side = crossing_side(a, b, c, X, D);
  if (side == 1) return {k, k};
  if (side == -1) return {k - 1, k - 1};
  if (side == 2) return {0, -1};
  return exact_tie_pieces(k, a, b, c, D);
}

}  // namespace

// A hit on a subdivision surface or a curve tube: Embree's float t is all there is, so a hit
// within near_tie_ of a piece end marks both pieces (conservative: the guarantee holds, one
// voxel may be extra).
void EmbreeEngine::record_float(HitContext& ctx, int lane, float t) const {
  ++ctx.hits;
  if (ctx.foam) {
    const double s = double(t) - kFoamExtend;
    if (s >= -near_tie_ && s <= 1 + near_tie_)
      ctx.out->mark(ctx.own_voxel[lane][0], ctx.own_voxel[lane][1], ctx.own_voxel[lane][2]);
    return;
  }
  const double w = ctx.wstart[lane] + double(t);
  const double r = std::nearbyint(w);
  const PieceRange pr = std::fabs(w - r) <= near_tie_
                            ? PieceRange{int64_t(r) - 1, int64_t(r)}
                            : PieceRange{int64_t(std::floor(w)), int64_t(std::floor(w))};
  if (ctx.short_rays) {
    if (ctx.own_piece[lane] >= pr.first && ctx.own_piece[lane] <= pr.last)
      ctx.out->mark(ctx.own_voxel[lane][0], ctx.own_voxel[lane][1], ctx.own_voxel[lane][2]);
    return;
  }
  mark_pieces(*ctx.out, *ctx.family, ctx.ia[lane], ctx.ib[lane], ctx.W0, pr);
}

// A crossing of an analytic or user primitive, in double (see HitContext::shape_w).
void EmbreeEngine::record_shape(HitContext& ctx, int lane) const {
  ++ctx.hits;
  const double w = ctx.shape_w[lane];
  if (ctx.foam) {
    if (w >= 0 && w <= 1)
      ctx.out->mark(ctx.own_voxel[lane][0], ctx.own_voxel[lane][1], ctx.own_voxel[lane][2]);
    return;
  }
  const LineFamily& f = *ctx.family;
  double D[3];
  f.direction(D);
  const PieceRange pr = shape_piece(w, ctx.shape_n[lane], D);
  if (ctx.short_rays) {
    if (ctx.own_piece[lane] >= pr.first && ctx.own_piece[lane] <= pr.last)
      ctx.out->mark(ctx.own_voxel[lane][0], ctx.own_voxel[lane][1], ctx.own_voxel[lane][2]);
    return;
  }
  mark_pieces(*ctx.out, f, ctx.ia[lane], ctx.ib[lane], ctx.W0, pr);
}

// A mesh hit that record() does not settle inline: foam and short rays, the other line
// families, and hits near a piece end or the primitive's boundary.
void EmbreeEngine::record_settled(HitContext& ctx, int lane, double w, unsigned geom, unsigned prim,
                                  bool boundary) const {
  ++ctx.hits;
  if (ctx.foam) {
    if (foam_segment_hit(ctx, lane, geom, prim))
      ctx.out->mark(ctx.own_voxel[lane][0], ctx.own_voxel[lane][1], ctx.own_voxel[lane][2]);
    return;
  }
  const LineFamily& f = *ctx.family;
  PieceRange pr;
  const int64_t kf = fast_floor(w);
  const double frac = w - double(kf);
  if (!boundary && frac > near_tie_ && frac < 1 - near_tie_) {
    if (ctx.axis_lane) {  // crosshair: the common case, one voxel with a fixed column
      int64_t v[3] = {ctx.va[lane][0], ctx.va[lane][1], ctx.va[lane][2]};
      v[f.w] = kf;
      if (!ctx.short_rays) {
        ctx.out->mark(v[0], v[1], v[2]);
        return;
      }
    }
    pr = {kf, kf};
  } else {
    pr = exact_pieces(ctx, lane, geom, prim, w);
  }
  if (pr.empty()) return;
  if (ctx.short_rays) {
    if (ctx.own_piece[lane] < pr.first || ctx.own_piece[lane] > pr.last) return;
    ctx.out->mark(ctx.own_voxel[lane][0], ctx.own_voxel[lane][1], ctx.own_voxel[lane][2]);
    return;
  }
  mark_pieces(*ctx.out, f, ctx.ia[lane], ctx.ib[lane], ctx.W0, pr);
}

// Settles a hit within near_tie_ of a piece end, or near its primitive's boundary, on the exact
// (double) lattice geometry.
PieceRange EmbreeEngine::exact_pieces(const HitContext& ctx, int lane, unsigned geom, unsigned prim,
                                      double w_float) const {
  const LineFamily& f = *ctx.family;
  double P[3], D[3];
  f.point(ctx.ia[lane], ctx.ib[lane], ctx.W0, P);
  f.direction(D);
  const uint32_t p = mesh_primitive(ctx, geom, prim);
  uint32_t tri[2][3];
  const int ntri = primitive_triangles(g_, p, tri);
  // The float tracer found the hit on this primitive; in double it may fall just outside (onto
  // a neighbour across a shared edge), but its plane still locates the crossing.
  double s = 0;
  Hit where = Hit::kParallel;
  int located = 0;
  for (int t = 0; t < ntri && where != Hit::kInside && where != Hit::kBoundary; ++t) {
    const auto a = g_.vertex(tri[t][0]), b = g_.vertex(tri[t][1]), c = g_.vertex(tri[t][2]);
    double st, nt[3];
    const Hit h = line_triangle(P, D, a.data(), b.data(), c.data(), st, nt);
    if (h == Hit::kParallel || (where != Hit::kParallel && h == Hit::kOutside)) continue;
    where = h, s = st, located = t;
  }
  if (where == Hit::kParallel) {  // no usable plane: keep both candidate pieces
    const int64_t k = int64_t(std::nearbyint(w_float));
    return {k - 1, k};
  }
  const auto a = g_.vertex(tri[located][0]), b = g_.vertex(tri[located][1]),
             c = g_.vertex(tri[located][2]);
  // Strictly inside the located triangle, it is the one owner of the crossing.
  if (where == Hit::kInside) return owner_pieces(a.data(), b.data(), c.data(), P, D, ctx.W0);
  // On (or, in double, just off) its boundary: the perturbed line crosses one of the
  // primitives around the point (or, grazing, none or two). Ask each of the tile's primitives
  // near it exactly, since the float tracer need not have reported the owner.
  const double H[3] = {P[0] + s * D[0], P[1] + s * D[1], P[2] + s * D[2]};
  return owners_near(*ctx.near, P, D, ctx.W0, H, ctx.cancel);
}

// The pieces that the primitives around point H (of the line P + s*D) give the line under the
// perturbation: each primitive the shifted line crosses owns its crossing.
PieceRange EmbreeEngine::owners_near(NearIndex& index, const double P[3], const double D[3],
                                     int64_t W0, const double H[3],
                                     const CancelToken* cancel) const {
  const double sH = ((H[0] - P[0]) * D[0] + (H[1] - P[1]) * D[1] + (H[2] - P[2]) * D[2]) /
                    (D[0] * D[0] + D[1] * D[1] + D[2] * D[2]);
  PieceRange out{0, -1};
  size_t asked = 0;
  bool stopped = false;
  // Every primitive whose bounds are within `slack` of H is a candidate of the index (its
  // slack covers this one's wherever a primitive can be near: |H| <= max_coordinate + slack);
  // merge() is order-free, so the result is that of scanning the whole tile.
  index.for_each_candidate(H, [&](uint32_t q) {
    // Cancelled: the rest is skipped, and the caller throws once it is out of Embree's callbacks.
    if (cancel && (++asked & 255) == 0 && cancel->stop_requested()) stopped = true;
    if (stopped) return;
    double lo[3], hi[3];
    primitive_bounds(g_, q, lo, hi);
    bool near = true;
    for (int i = 0; i < 3; ++i) {
      const double slack = kNearSlack * (1 + std::fabs(H[i]));
      near = near && H[i] >= lo[i] - slack && H[i] <= hi[i] + slack;
    }
    if (!near) return;
    uint32_t qt[2][3];
    const int nq = primitive_triangles(g_, q, qt);
    for (int t = 0; t < nq; ++t) {
      const auto qa = g_.vertex(qt[t][0]), qb = g_.vertex(qt[t][1]), qc = g_.vertex(qt[t][2]);
      if (!perturbed_line_meets_triangle(P, D, qa.data(), qb.data(), qc.data())) continue;
      // Only the crossing at H: another crossing of the same line is its own contact.
      double st, nt[3];
      if (line_triangle(P, D, qa.data(), qb.data(), qc.data(), st, nt) == Hit::kParallel) continue;
      if (std::fabs(st - sH) > 1e-6 * (1 + std::fabs(sH))) continue;
      out = merge(out, owner_pieces(qa.data(), qb.data(), qc.data(), P, D, W0));
    }
  });
  return out;
}

// A line exactly through a mesh vertex or along no more than a point of a mesh edge: the float
// tracer may report none of the triangles there (Embree breaks such ties its own way, and a
// neighbour may be missing: an open boundary, or a face parallel to the ray). Every place where
// one of the tile's lines of family f passes exactly (or within rounding) through a primitive's
// vertex or edge is settled here directly by the perturbed owner test, which is exact and
// idempotent: a candidate that is not a real contact only re-marks the true owners' voxels.
void EmbreeEngine::contacts_on_lines(const TileJob& job, const LineFamily& f, const LineRange& ra,
                                     const LineRange& rb, const TileEdges& mesh, NearIndex& near,
                                     TileGrid& out, const CancelToken* cancel) const {
  const int64_t W0 = job.origin[f.w];
  const double wlo = double(W0) - 1, whi = double(W0 + job.size[f.w]) + 1;
  const double offa = f.offset(f.a), offb = f.offset(f.b);
  const int64_t a_last = ra.first + (ra.count - 1) * f.stride;
  const int64_t b_last = rb.first + (rb.count - 1) * f.stride;
  double D[3];
  f.direction(D);
  // The line's 2D coordinates: the point where the line through p meets the plane w = W0.
  auto project = [&](const std::array<double, 3>& p, double q[2]) {
    const double dw = p[f.w] - double(W0);
    q[0] = p[f.a] - f.da * dw;
    q[1] = p[f.b] - f.db * dw;
  };
  auto settle = [&](int64_t ia, int64_t ib, const double H[3]) {
    if (ia < ra.first || ia > a_last || ib < rb.first || ib > b_last) return;
    if (f.stride == 2 && ((ia | ib) & 1)) return;
    double P[3];
    f.point(ia, ib, W0, P);
    mark_pieces(out, f, ia, ib, W0, owners_near(near, P, D, W0, H, cancel));
  };
  auto near_int = [](double x, int64_t& i) {
    const double r = std::nearbyint(x);
    i = int64_t(r);
    return std::fabs(x - r) <= 1e-9 * (1 + std::fabs(x));
  };
  // Settling is idempotent, so each vertex and edge is looked at once, however many triangles
  // share it (a contact's exact position does not depend on which way its edge is walked).
  for (const std::array<double, 3>& v : mesh.vertices) {
    if (v[f.w] < wlo || v[f.w] > whi) continue;  // its pieces are none of the tile's
    double q[2];
    project(v, q);
    int64_t ia, ib;
    if (near_int(q[0] - offa, ia) && near_int(q[1] - offb, ib)) settle(ia, ib, v.data());
  }
  size_t done = 0;
  for (const std::array<uint32_t, 2>& edge : mesh.edges) {
    if (cancel && (++done & 255) == 0) cancel->check();
    const std::array<double, 3>& v0 = mesh.vertices[edge[0]];
    const std::array<double, 3>& v1 = mesh.vertices[edge[1]];
    if (std::max(v0[f.w], v1[f.w]) < wlo || std::min(v0[f.w], v1[f.w]) > whi) continue;
    double q0[2], q1[2];
    project(v0, q0);
    project(v1, q1);
    const double dx = q1[0] - q0[0], dy = q1[1] - q0[1];
    if (dx == 0 && dy == 0) continue;  // edge along the lines: no single contact point
    // Walk the lattice of lines along the edge's longer projected axis.
    const bool along_a = std::fabs(dx) >= std::fabs(dy);
    const double lo = std::min(along_a ? q0[0] : q0[1], along_a ? q1[0] : q1[1]);
    const double hi = std::max(along_a ? q0[0] : q0[1], along_a ? q1[0] : q1[1]);
    const double off_major = along_a ? offa : offb, off_minor = along_a ? offb : offa;
    // Only the tile's lines: an edge may reach far past the tile (settle() ignores the rest).
    const double major_first = double(along_a ? ra.first : rb.first);
    const double major_last = double(along_a ? a_last : b_last);
    const double fl = std::ceil(lo - off_major - 1e-9 * (1 + std::fabs(lo)));
    const double la = std::floor(hi - off_major + 1e-9 * (1 + std::fabs(hi)));
    if (!(fl <= major_last && la >= major_first)) continue;
    const int64_t first = int64_t(std::max(fl, major_first));
    const int64_t last = int64_t(std::min(la, major_last));
    for (int64_t m = first; m <= last; ++m) {
      const double x = double(m) + off_major;
      const double u = (x - (along_a ? q0[0] : q0[1])) / (along_a ? dx : dy);
      const double y = (along_a ? q0[1] : q0[0]) + u * (along_a ? dy : dx);
      int64_t n;
      if (!near_int(y - off_minor, n)) continue;
      const double H[3] = {v0[0] + u * (v1[0] - v0[0]), v0[1] + u * (v1[1] - v0[1]),
                           v0[2] + u * (v1[2] - v0[2])};
      if (along_a)
        settle(m, n, H);
      else
        settle(n, m, H);
    }
  }
}

void EmbreeEngine::gather_edges(const TileJob& job, TileEdges& out) const {
  out.vertices.clear();
  out.edges.clear();
  size_t triangles = 0;
  for (uint32_t p : job.primitives) {
    if (!g_.is_mesh(p)) break;  // a tile's primitives ascend: the meshes come first
    triangles += g_.kind_of(p) == PrimitiveKind::kTriangle ? 1 : 2;
  }
  // Tables at most half full: 3 vertices and 3 edges per triangle at most.
  const size_t slots = std::bit_ceil(std::max<size_t>(16, 6 * triangles));
  out.vertex_keys.assign(slots, 0);
  out.vertex_positions.resize(slots);
  out.edge_keys.assign(slots, 0);
  const size_t mask = slots - 1;
  auto hash = [mask](uint64_t key) { return size_t((key * 0x9E3779B97F4A7C15ull) >> 32) & mask; };
  auto vertex = [&](uint32_t id) {
    for (size_t i = hash(id);; i = (i + 1) & mask) {
      if (out.vertex_keys[i] == id + 1) return out.vertex_positions[i];
      if (out.vertex_keys[i] == 0) {
        out.vertex_keys[i] = id + 1;
        out.vertex_positions[i] = uint32_t(out.vertices.size());
        out.vertices.push_back(g_.vertex(id));
        return out.vertex_positions[i];
      }
    }
  };
  auto edge = [&](uint32_t a, uint32_t b) {
    if (a > b) std::swap(a, b);
    const uint64_t key = ((uint64_t(a) << 32) | b) + 1;
    for (size_t i = hash(key);; i = (i + 1) & mask) {
      if (out.edge_keys[i] == key) return;
      if (out.edge_keys[i] == 0) {
        out.edge_keys[i] = key;
        out.edges.push_back({a, b});
        return;
      }
    }
  };
  for (uint32_t p : job.primitives) {
    if (!g_.is_mesh(p)) break;
    uint32_t tri[2][3];
    const int nt = primitive_triangles(g_, p, tri);
    for (int t = 0; t < nt; ++t) {
      const uint32_t v[3] = {vertex(tri[t][0]), vertex(tri[t][1]), vertex(tri[t][2])};
      for (int e = 0; e < 3; ++e) edge(v[e], v[(e + 1) % 3]);
    }
  }
}

// --- foam ---------------------------------------------------------------------------------
// Whether the segment of the lane meets the hit primitive, settled on the exact geometry: the
// crossing's parameter along the segment, inclusive at both ends (a hit exactly at the shared
// face point is kept on both sides: conservative).
bool EmbreeEngine::foam_segment_hit(const HitContext& ctx, int lane, unsigned geom,
                                    unsigned prim) const {
  const uint32_t p = mesh_primitive(ctx, geom, prim);
  uint32_t tri[2][3];
  const int ntri = primitive_triangles(g_, p, tri);
  bool parallel_only = true;
  for (int t = 0; t < ntri; ++t) {
    const auto a = g_.vertex(tri[t][0]), b = g_.vertex(tri[t][1]), c = g_.vertex(tri[t][2]);
    double s, n[3];
    const Hit h =
        line_triangle(ctx.seg_start[lane], ctx.seg_dir[lane], a.data(), b.data(), c.data(), s, n);
    if (h == Hit::kParallel) continue;
    parallel_only = false;
    if (ntri == 2 && h == Hit::kOutside) continue;
    if (s >= -1e-9 && s <= 1 + 1e-9) return true;
  }
  return parallel_only;  // a segment in the primitive's plane: keep it (conservative)
}

}  // namespace topovox::detail::embree
