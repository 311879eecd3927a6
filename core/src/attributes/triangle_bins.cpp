// The attribute sweep's triangles and their binning: each tile triangle's candidate record (bounds,
// plane and edge frame), its in-plane duals, and TriangleSweep::bin, which sorts the triangles into
// the bricks of their reach with each pair's plane and edge values at the brick's corner.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include "attributes/triangle_sweep.h"

namespace topovox::detail {

namespace {

// Two doubles (GCC and Clang vector extension: an SSE2 register on x86-64); four of them, the
// plane and the three edges of a triangle, as two of these (lanes 0, 1 and 2, 3).
using Double2 = double __attribute__((vector_size(16)));
using Int64x2 = int64_t __attribute__((vector_size(16)));

// A triangle's plane and edge functions side by side (lane 0 the plane, lanes 1 to 3 the edges):
// per axis their weights and the weights' magnitudes; `shift` (a's coordinates in lane 0, else 0)
// and `constant` (0 in lane 0, else the edge offsets) so that the value at a point o is
// sum_axes weight * (o - shift) - constant: in lane 0 n . (o - a), in lane e + 1
// edge_normal[e] . o - edge_offset[e], each rounded as the scalar expression would be.
struct TriangleFrame {
  Double2 weight[3][2], magnitude[3][2], shift[3][2];
  Double2 constant[2];
};

[[gnu::always_inline]] inline TriangleFrame triangle_frame(const TriangleCandidate& t) {
  TriangleFrame f;
  for (size_t a = 0; a < 3; ++a) {
    f.weight[a][0] = Double2{t.unit_normal[a], t.edge_normal[0][a]};
    f.weight[a][1] = Double2{t.edge_normal[1][a], t.edge_normal[2][a]};
    for (size_t h = 0; h < 2; ++h)
      f.magnitude[a][h] = Double2{std::fabs(f.weight[a][h][0]), std::fabs(f.weight[a][h][1])};
    f.shift[a][0] = Double2{t.a[a], 0}, f.shift[a][1] = Double2{0, 0};
  }
  f.constant[0] = Double2{0, t.edge_offset[0]};
  f.constant[1] = Double2{t.edge_offset[1], t.edge_offset[2]};
  return f;
}

// The plane and edge functions at the point o (lanes as in TriangleFrame): the same sums in the
// same order as n . (o - a) and edge_normal . o - edge_offset (x + y + z left to right), so
// bit-identical to them on the baseline target (bin's x86-64-v3 version fuses multiply-adds: a
// rounding far inside the bounds' margins, which is all these values feed).
[[gnu::always_inline]] inline void frame_at(const TriangleFrame& f, const double o[3],
                                            Double2 at[2]) {
  for (size_t h = 0; h < 2; ++h)
    at[h] = f.weight[0][h] * (o[0] - f.shift[0][h]) + f.weight[1][h] * (o[1] - f.shift[1][h]) +
            f.weight[2][h] * (o[2] - f.shift[2][h]) - f.constant[h];
}

// Whether no voxel centre of a box can be within the radius of the triangle by its lower bounds,
// given the plane and edge functions `at` at a point o and the box's middle minus o (`mid`) and
// half extents (`half`): the plane distance or an in-plane edge distance exceeds the radius over
// the whole box (each is linear: its range over the box is the value at the middle plus or minus
// the half extents through the weights' magnitudes). The value at the middle is at + weight . mid,
// its rounding (at any lattice coordinate) far below the margin (1e-6), so a box skipped here holds
// no voxel the exact closest point would accept.
[[gnu::always_inline]] inline bool out_of_reach(const TriangleFrame& f, const Double2 at[2],
                                                const double mid[3], const double half[3],
                                                double radius) {
  const double kReach = radius + 1e-6;
  Int64x2 out{0, 0};
  for (size_t h = 0; h < 2; ++h) {
    Double2 value =
        at[h] + f.weight[0][h] * mid[0] + f.weight[1][h] * mid[1] + f.weight[2][h] * mid[2];
    const Double2 spread =
        f.magnitude[0][h] * half[0] + f.magnitude[1][h] * half[1] + f.magnitude[2][h] * half[2];
    // The plane's distance either side: lane 0's sign bit cleared.
    if (h == 0)
      value = std::bit_cast<Double2>(std::bit_cast<Int64x2>(value) & Int64x2{INT64_MAX, -1});
    out |= value - spread > kReach;
  }
#if defined(__SSE2__)
  return _mm_movemask_pd(std::bit_cast<__m128d>(out)) != 0;
#else
  return (out[0] | out[1]) != 0;
#endif
}

// The float offsets from the frame at a brick's corner (double, then rounded): the margin is taken
// off the edges' here and off the plane's magnitude per voxel.
[[gnu::always_inline]] inline std::array<float, 4> corner_offsets(const Double2 at[2]) {
  return {float(at[0][0]), float(at[0][1]) - kFloatMargin, float(at[1][0]) - kFloatMargin,
          float(at[1][1]) - kFloatMargin};
}

}  // namespace

TriangleCandidate triangle_candidate(const Vec3& A, const Vec3& B, const Vec3& C) {
  TriangleCandidate c{};
  c.a = A;
  for (size_t a = 0; a < 3; ++a) {
    c.ab[a] = B[a] - A[a], c.ac[a] = C[a] - A[a];
    c.lo[a] = std::min({A[a], B[a], C[a]}), c.hi[a] = std::max({A[a], B[a], C[a]});
  }
  const Vec3 n3{c.ab[1] * c.ac[2] - c.ab[2] * c.ac[1], c.ab[2] * c.ac[0] - c.ab[0] * c.ac[2],
                c.ab[0] * c.ac[1] - c.ab[1] * c.ac[0]};
  const double len = std::sqrt(dot3(n3, n3));
  // A near-degenerate plane is no reliable lower bound: skip that rejection.
  const double scale = dot3(c.ab, c.ab) + dot3(c.ac, c.ac);
  if (len > 1e-6 * scale) {
    c.unit_normal = {n3[0] / len, n3[1] / len, n3[2] / len};
    const Vec3* corner[3] = {&A, &B, &C};
    for (size_t e = 0; e < 3; ++e) {
      const Vec3& P = *corner[e];
      const Vec3& Q = *corner[(e + 1) % 3];
      const Vec3 d{Q[0] - P[0], Q[1] - P[1], Q[2] - P[2]};
      const Vec3& u = c.unit_normal;
      Vec3 m{d[1] * u[2] - d[2] * u[1], d[2] * u[0] - d[0] * u[2], d[0] * u[1] - d[1] * u[0]};
      const double ml = std::sqrt(dot3(m, m));
      if (!(ml > 0)) continue;  // left 0: no bound from this edge
      for (double& x : m) x /= ml;
      c.edge_normal[e] = m;
      c.edge_offset[e] = dot3(m, P);
    }
  }
  return c;
}

PlaneDual plane_dual(const TriangleCandidate& t) {
  PlaneDual d{};
  // triangle_candidate gives a unit normal (never 0 in every component) exactly to the triangles
  // with a plane.
  if (t.unit_normal[0] == 0 && t.unit_normal[1] == 0 && t.unit_normal[2] == 0) return d;
  const double bb = dot3(t.ab, t.ab), bc = dot3(t.ab, t.ac), cc = dot3(t.ac, t.ac);
  const double gram = bb * cc - bc * bc;
  for (size_t a = 0; a < 3; ++a) {
    d.weights[0][a] = (cc * t.ab[a] - bc * t.ac[a]) / gram;
    d.weights[1][a] = (bb * t.ac[a] - bc * t.ab[a]) / gram;
  }
  return d;
}

// Each triangle into the bricks of its reach (its bounds grown by the radius) that hold set voxels
// and are not out of reach of its plane and edges; per brick its triangles in candidate order.
TOPOVOX_SWEEP_CLONES void TriangleSweep::bin(const TileJob& tile, const TileBricks& bricks,
                                             const std::vector<TriangleCandidate>& triangles) {
  int64_t nb[3], b0[3];
  for (size_t a = 0; a < 3; ++a) nb[a] = (tile.size[a] + 7) / 8, b0[a] = tile.origin[a] / 8;
  brick_of_cell_.assign(size_t(nb[0] * nb[1] * nb[2]), -1);
  auto cell = [&](int64_t x, int64_t y, int64_t z) { return size_t((z * nb[1] + y) * nb[0] + x); };
  for (size_t i = 0; i < bricks.bricks.size(); ++i) {
    const Brick& b = bricks.bricks[i];
    brick_of_cell_[cell(b.coord.x - b0[0], b.coord.y - b0[1], b.coord.z - b0[2])] = int32_t(i);
  }
  pairs_.clear();
  reach_.resize(triangles.size());
  for (uint32_t ti = 0; ti < triangles.size(); ++ti) {
    const TriangleCandidate& t = triangles[ti];
    int64_t lo[3], hi[3];  // tile voxel indices
    bool none = false;
    for (size_t a = 0; a < 3; ++a) {
      const int64_t first = int64_t(std::ceil(t.lo[a] - radius_ - 0.5));
      const int64_t last = int64_t(std::floor(t.hi[a] + radius_ - 0.5));
      reach_[ti][a] = first, reach_[ti][a + 3] = last;
      lo[a] = std::max<int64_t>(0, first - tile.origin[a]);
      hi[a] = std::min<int64_t>(tile.size[a] - 1, last - tile.origin[a]);
      none = none || hi[a] < lo[a];
    }
    if (none) continue;
    const TriangleFrame frame = triangle_frame(t);
    // Per axis and brick (b tile-relative, tiles start at bricks): the box of the reach within the
    // brick, as its middle and half extents relative to the brick's first corner (voxel centres at
    // local c + 0.5), and that corner.
    // With it the reach's local range in the brick as bits of a byte (the reach meets the brick:
    // its range clamped to [0, 7] is not empty).
    auto box = [&](size_t a, int64_t b, double& mid, double& half, double& corner, uint8_t& reach) {
      const double from = double(std::max(lo[a], 8 * b) - 8 * b) + 0.5;
      const double to = double(std::min(hi[a], 8 * b + 7) - 8 * b) + 0.5;
      mid = 0.5 * (from + to), half = 0.5 * (to - from);
      const int64_t c = 8 * (b0[a] + b);
      corner = double(c);
      const int64_t reach_from = std::max<int64_t>(0, reach_[ti][a] - c);
      const int64_t reach_to = std::min<int64_t>(kBrickSize - 1, reach_[ti][a + 3] - c);
      reach = uint8_t((0xffu << reach_from) & (0xffu >> (kBrickSize - 1 - reach_to)));
    };
    int64_t b[3];
    double mid[3], half[3], corner[3];
    PairFrame pair;
    for (b[2] = lo[2] >> 3; b[2] <= hi[2] >> 3; ++b[2]) {
      box(2, b[2], mid[2], half[2], corner[2], pair.reach[2]);
      for (b[1] = lo[1] >> 3; b[1] <= hi[1] >> 3; ++b[1]) {
        box(1, b[1], mid[1], half[1], corner[1], pair.reach[1]);
        for (b[0] = lo[0] >> 3; b[0] <= hi[0] >> 3; ++b[0]) {
          const int32_t bi = brick_of_cell_[cell(b[0], b[1], b[2])];
          if (bi < 0) continue;
          box(0, b[0], mid[0], half[0], corner[0], pair.reach[0]);
          Double2 at[2];
          frame_at(frame, corner, at);
          if (out_of_reach(frame, at, mid, half, radius_)) continue;
          pair.offsets = corner_offsets(at);
          pairs_.push_back({uint32_t(bi), ti, pair});
        }
      }
    }
  }
  // Counting sort by brick, candidate order kept within a brick; the offsets go with the pairs.
  brick_begin_.assign(bricks.bricks.size() + 1, 0);
  for (const Pair& pair : pairs_) ++brick_begin_[size_t(pair.brick) + 1];
  for (size_t i = 1; i < brick_begin_.size(); ++i) brick_begin_[i] += brick_begin_[i - 1];
  brick_triangles_.resize(pairs_.size());
  brick_frames_.resize(pairs_.size());
  brick_next_.assign(brick_begin_.begin(), brick_begin_.end() - 1);
  for (const Pair& pair : pairs_) {
    const uint32_t at = brick_next_[size_t(pair.brick)]++;
    brick_triangles_[at] = pair.triangle;
    brick_frames_[at] = pair.frame;
  }
}

}  // namespace topovox::detail
