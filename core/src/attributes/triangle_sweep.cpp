// The brick-major nearest-triangle sweep of the attribute pass: the tile's triangles binned into
// the bricks they can reach, then per group of set voxels of a brick (four, or eight on AVX2
// machines) their float bounds against each triangle that reaches them, and the exact closest point
// (double) where the bounds do not decide.
#include "attributes/triangle_sweep.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstring>
#include <tuple>
#include <type_traits>
#if defined(__SSE2__)
#include <immintrin.h>
#endif

#if TOPOVOX_SWEEP_EIGHT
// The eight-lane helpers pass and return 32-byte vectors by value, whose ABI GCC warns differs
// without AVX: they are all file-local and always inlined into sweep_eight (x86-64-v3), never
// called out of line. (GCC reports it at the end of the file: no push/pop around them.)
#pragma GCC diagnostic ignored "-Wpsabi"
#endif

namespace topovox::detail {

namespace {

std::atomic<bool> eight_lanes_allowed{true};

template <int W>
using FloatsOf = typename Lanes<W>::Float;
template <int W>
using Int32sOf = typename Lanes<W>::Int32;

template <int W>
[[gnu::always_inline]] inline FloatsOf<W> select_lanes(Int32sOf<W> mask, FloatsOf<W> a,
                                                       FloatsOf<W> b) {
  return std::bit_cast<FloatsOf<W>>((mask & std::bit_cast<Int32sOf<W>>(a)) |
                                    (~mask & std::bit_cast<Int32sOf<W>>(b)));
}
// maxps and minps: the second operand where either is NaN or both equal. Eight lanes (GCC only)
// by the same comparison, which GCC compiles to them.
template <int W>
[[gnu::always_inline]] inline FloatsOf<W> max_lanes(FloatsOf<W> a, FloatsOf<W> b) {
#if defined(__SSE2__)
  if constexpr (W == 4) return FloatsOf<W>(_mm_max_ps(a, b));
#endif
#if TOPOVOX_SWEEP_EIGHT
  if constexpr (W == 8) return a > b ? a : b;
#endif
  return select_lanes<W>(a > b, a, b);
}
template <int W>
[[gnu::always_inline]] inline FloatsOf<W> min_lanes(FloatsOf<W> a, FloatsOf<W> b) {
#if defined(__SSE2__)
  if constexpr (W == 4) return FloatsOf<W>(_mm_min_ps(a, b));
#endif
#if TOPOVOX_SWEEP_EIGHT
  if constexpr (W == 8) return a < b ? a : b;
#endif
  return select_lanes<W>(a < b, a, b);
}

// Beyond any bound: the upper bound of a triangle that decides nothing by its bounds, the lower
// bound of one that does not reach the voxel.
constexpr float kFarAway = 1e18f;
// Per triangle its slopes (plane, three edges, each x, y, z), then the most its greatest edge value
// may be for its upper bound to be the plane's: -2 * kFloatMargin (the margins off each side), or
// far below any value for a triangle that may not decide a voxel by its bounds.
constexpr int kInsideSlope = 12;
constexpr int kSlopes = 13;
// A voxel is decided by the bounds alone when one triangle's upper bound (a squared distance) is
// below this (well inside the radius, so the voxel is in its reach) and every other's lower bound
// exceeds it by kDecisiveGap (far beyond the double closest point's rounding at any lattice
// coordinate). For a smaller radius r: (r - 5e-4)^2, if less.
constexpr float kDecisiveReach = 0.9f;
constexpr float kDecisiveGap = 1e-6f;

// Squared distance from p to the triangle (a, a + ab, a + ac) and the barycentric weights of its
// closest point, by the Voronoi region of p (vertex, edge or face: `face` says which).
double closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& ab, const Vec3& ac,
                           std::array<double, 3>& w, bool& face) {
  face = false;
  const Vec3 ap{p[0] - a[0], p[1] - a[1], p[2] - a[2]};
  const double d1 = dot3(ab, ap), d2 = dot3(ac, ap);
  const Vec3 bp{ap[0] - ab[0], ap[1] - ab[1], ap[2] - ab[2]};
  const double d3 = dot3(ab, bp), d4 = dot3(ac, bp);
  const Vec3 cp{ap[0] - ac[0], ap[1] - ac[1], ap[2] - ac[2]};
  const double d5 = dot3(ab, cp), d6 = dot3(ac, cp);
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
    face = true;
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

template <int W = 4>
[[gnu::always_inline]] inline FloatsOf<W> broadcast(float v) {
  if constexpr (W == 4)
    return FloatsOf<W>{v, v, v, v};
  else
    return FloatsOf<W>{v, v, v, v, v, v, v, v};
}
// A frame value stored in all four lanes (slopes_, offsets_) in all W. Eight lanes from lane 0 as
// s - 0 (exactly s, for every float), the form GCC loads with one broadcast (the vector's own
// elements it gathers lane by lane).
template <int W>
[[gnu::always_inline]] inline FloatsOf<W> widen(const FloatLanes& v) {
  if constexpr (W == 4) {
    return v;
  } else {
    float s;
    std::memcpy(&s, &v, sizeof s);
    return s - FloatsOf<W>{};
  }
}
// A single float in all eight lanes (the pairs' own offsets, read by the eight-lane bounds).
template <int W>
[[gnu::always_inline]] inline FloatsOf<W> widen(const float& v) {
  static_assert(W == 8);
  float s;
  std::memcpy(&s, &v, sizeof s);
  return s - FloatsOf<W>{};
}

// The float frame of triangle t over local voxel centres l of a brick (each value in all four
// lanes): the plane's distance n.l + its value at the brick's first corner; each edge's likewise.
// Its slopes (kSlopes vectors: plane, then the three edges, each x, y, z; then whether it may
// decide a voxel by its bounds) are the same for every brick, and only its offsets (the four values
// at the corner) are the brick's. A triangle with a degenerate plane or edge never decides a voxel
// by its bounds alone (its "inside" threshold is far below any edge value: its upper bound is
// always far away).
void put_slopes(const TriangleCandidate& t, FloatLanes* slopes) {
  bool frame_complete = true;
  for (int f = 0; f < 4; ++f) {
    const Vec3& w = f == 0 ? t.unit_normal : t.edge_normal[f - 1];
    frame_complete = frame_complete && dot3(w, w) > 0.5;
    for (int a = 0; a < 3; ++a) slopes[3 * f + a] = broadcast(float(w[size_t(a)]));
  }
  slopes[kInsideSlope] = broadcast(frame_complete ? -2 * kFloatMargin : -kFarAway);
}

// A candidate index in all W lanes (s | 0: the form GCC loads with one broadcast).
template <int W>
[[gnu::always_inline]] inline Int32sOf<W> broadcast_index(const uint32_t& v) {
  return int32_t(v) | Int32sOf<W>{};
}

// Bit l set where lane l of the mask is.
inline unsigned lane_bits(Int32Lanes mask) {
#if defined(__SSE2__)
  return unsigned(_mm_movemask_ps(std::bit_cast<__m128>(mask)));
#else
  return unsigned(mask[0] & 1) | unsigned(mask[1] & 2) | unsigned(mask[2] & 4) |
         unsigned(mask[3] & 8);
#endif
}
template <int W>
[[gnu::always_inline]] inline unsigned lane_bits(Int32sOf<W> mask) {
  if constexpr (W == 4)
    return lane_bits(mask);
  else
    return lane_bits(Int32Lanes(__builtin_shufflevector(mask, mask, 0, 1, 2, 3))) |
           lane_bits(Int32Lanes(__builtin_shufflevector(mask, mask, 4, 5, 6, 7))) << 4;
}

// One triangle's bounds on the squared distance from W local voxel centres (x, y, z): `lower`
// always, and `upper` where the centre's projection is inside the triangle by more than the
// margins (the distance is then the plane's), else far away. The same expressions at either width
// (lane by lane the same bounds, up to the contraction of x86-64-v3's FMA).
template <int W>
struct Bounds {
  FloatsOf<W> lower, upper;
};
template <int W, typename Offset>
[[gnu::always_inline]] inline Bounds<W> distance_bounds(const FloatLanes* slopes,
                                                        const Offset* offsets, FloatsOf<W> x,
                                                        FloatsOf<W> y, FloatsOf<W> z) {
  using F = FloatsOf<W>;
  const F zero = broadcast<W>(0);
  const F far = broadcast<W>(kFarAway);
  const auto linear = [&](int f) __attribute__((always_inline)) {
    return widen<W>(slopes[3 * f]) * x + widen<W>(slopes[3 * f + 1]) * y +
           widen<W>(slopes[3 * f + 2]) * z + widen<W>(offsets[f]);
  };
  const F plane = linear(0);
  const F plane_abs = max_lanes<W>(plane, -plane);
  const F plane_out = max_lanes<W>(plane_abs - kFloatMargin, zero);
  const F edge_max = max_lanes<W>(max_lanes<W>(linear(1), linear(2)), linear(3));
  const F edge_out = max_lanes<W>(edge_max, zero);
  const F plane_in = plane_abs + kFloatMargin;
  const Int32sOf<W> inside = edge_max <= widen<W>(slopes[kInsideSlope]);
  return {plane_out * plane_out + edge_out * edge_out,
          select_lanes<W>(inside, plane_in * plane_in, far)};
}

}  // namespace

void allow_eight_lane_sweep(bool allowed) {
  eight_lanes_allowed.store(allowed, std::memory_order_relaxed);
}

bool eight_lane_sweep_available() {
#if TOPOVOX_SWEEP_EIGHT
  return __builtin_cpu_supports("x86-64-v3");
#else
  return false;
#endif
}

// The nearest triangle of the voxel at local (x, y, z) of the brick with corner `corner` among
// the brick's `count` triangles `list` by their exact closest points, tested in the order of
// their lower bounds (lower_, lane `lane` of groups of `width`) and only where that bound can still
// win (when `culled`, only the group's `reaching` triangles: any other is beyond the radius); or
// only candidate `decided`'s (an index into triangles), when the bounds have singled it out.
NearestTriangle TriangleSweep::nearest(const std::vector<TriangleCandidate>& triangles,
                                       const uint32_t* list, uint32_t count,
                                       const int64_t corner[3], int x, int y, int z,
                                       uint32_t decided, float least_lower, int lane, int width,
                                       bool culled, uint64_t reaching,
                                       std::array<double, 3>& weights) const {
  NearestTriangle found;
  found.d2 = radius_ * radius_;
  const int64_t v[3] = {corner[0] + x, corner[1] + y, corner[2] + z};
  const Vec3 c{double(v[0]) + 0.5, double(v[1]) + 0.5, double(v[2]) + 0.5};
  auto consider_candidate = [&](uint32_t ti) {
    const std::array<int64_t, 6>& r = reach_[ti];
    if (v[0] < r[0] || v[1] < r[1] || v[2] < r[2] || v[0] > r[3] || v[1] > r[4] || v[2] > r[5])
      return;
    const TriangleCandidate& t = triangles[ti];
    std::array<double, 3> w;
    bool face;
    const double d2 = closest_on_triangle(c, t.a, t.ab, t.ac, w, face);
    if (!(d2 <= radius_ * radius_)) return;
    if (found.candidate != kNoIndex &&
        !(std::tie(d2, t.geometry, t.primitive, ti) <
          std::tie(found.d2, found.geometry, found.primitive, found.candidate)))
      return;
    // In the face region of a triangle with a plane the closest point is the projection.
    const bool plane = t.unit_normal[0] != 0 || t.unit_normal[1] != 0 || t.unit_normal[2] != 0;
    found = {d2, t.geometry, t.primitive, ti, face && plane};
    weights = w;
  };
  auto consider = [&](uint32_t k) { consider_candidate(list[k]); };
  if (decided != kNoIndex) {
    consider_candidate(decided);
    return found;
  }
  // The least lower bound first: usually the winner, and then its distance rejects the others.
  // Only the triangles `reaching` the voxel's group (all when not culled) have lower bounds; run
  // asks only for voxels whose least lower bound is within the radius, so some triangle reaches.
  auto bound = [&](uint32_t k) { return lower_[size_t(k) * size_t(width) + size_t(lane)]; };
  if (culled) {
    uint32_t first = uint32_t(std::countr_zero(reaching));
    for (uint64_t m = reaching; m; m &= m - 1)
      if (bound(uint32_t(std::countr_zero(m))) == least_lower) {
        first = uint32_t(std::countr_zero(m));
        break;
      }
    consider(first);
    for (uint64_t m = reaching & ~(uint64_t{1} << first); m; m &= m - 1) {
      const uint32_t k = uint32_t(std::countr_zero(m));
      if (double(bound(k)) <= found.d2 + kNearSlack) consider(k);
    }
    return found;
  }
  uint32_t first = 0;
  while (first + 1 < count && bound(first) != least_lower) ++first;
  consider(first);
  for (uint32_t k = 0; k < count; ++k)
    if (k != first && double(bound(k)) <= found.d2 + kNearSlack) consider(k);
  return found;
}

void TriangleSweep::reach_masks(const PairFrame* frames, uint32_t count) {
  // Per axis the triangles' reach bytes side by side (zero past count), transposed: bit c of
  // triangle k's byte is bit k of reach_at_[a][c].
  alignas(16) std::array<std::array<uint8_t, 64>, 3> bytes;
  const uint32_t padded = (count + 15) & ~15u;
  for (size_t a = 0; a < 3; ++a) {
    for (uint32_t k = 0; k < count; ++k) bytes[a][k] = frames[k].reach[a];
    for (uint32_t k = count; k < padded; ++k) bytes[a][k] = 0;
    reach_at_[a].fill(0);
#if defined(__SSE2__)
    for (uint32_t from = 0; from < padded; from += 16) {
      __m128i v = _mm_load_si128(reinterpret_cast<const __m128i*>(&bytes[a][from]));
      for (size_t c = kBrickSize; c-- > 0; v = _mm_add_epi8(v, v))  // bit c to the top bit
        reach_at_[a][c] |= uint64_t(unsigned(_mm_movemask_epi8(v))) << from;
    }
#else
    for (uint32_t k = 0; k < count; ++k)
      for (size_t c = 0; c < kBrickSize; ++c)
        reach_at_[a][c] |= uint64_t(bytes[a][k] >> c & 1) << k;
#endif
  }
}

uint32_t TriangleSweep::brick_voxels(const Brick& brick, bool culled, uint32_t group) {
  // group is 4 or 8: masks and shifts instead of divisions.
  const uint32_t last_lane = group - 1, shift = group == 8 ? 3 : 2;
  uint32_t n = 0;
  if (!culled) {
    for (int z = 0; z < kBrickSize; ++z)
      for (uint64_t word = brick.mask[size_t(z)]; word; word &= word - 1, ++n)
        local_[n] = uint16_t(z << 6 | __builtin_ctzll(word));
  } else {
    // The per-axis masks copied (the stores below could otherwise alias them).
    const std::array<std::array<uint64_t, kBrickSize>, 3> at = reach_at_;
    uint64_t reaching = 0;  // the group's so far
    for (int z = 0; z < kBrickSize; ++z) {
      const uint64_t at_z = at[2][size_t(z)];
      for (uint64_t word = brick.mask[size_t(z)]; word; word &= word - 1, ++n) {
        const int bit = __builtin_ctzll(word);
        local_[n] = uint16_t(z << 6 | bit);
        reaching |= at[0][size_t(bit & 7)] & at[1][size_t(bit >> 3)] & at_z;
        if ((n & last_lane) == last_lane) group_reaching_[n >> shift] = reaching, reaching = 0;
      }
    }
    if ((n & last_lane) != 0) group_reaching_[n >> shift] = reaching;
  }
  for (uint32_t pad = n; pad & last_lane; ++pad) local_[pad] = local_[n - 1];
  return n;
}

// Inlined into sweep: its bounds stay in registers.
template <int W>
[[gnu::always_inline]] inline TriangleSweep::GroupBounds<W> TriangleSweep::group_bounds(
    const uint32_t* list, const PairFrame* frames, uint32_t count, bool culled, uint32_t first) {
  using F = FloatsOf<W>;
  using I = Int32sOf<W>;
  // The W centres from their local codes (the same floats as float(c) + 0.5f).
  using Uint16x4 = uint16_t __attribute__((vector_size(8)));
  using Uint16x8 = uint16_t __attribute__((vector_size(16)));
  using Uint16Lanes = std::conditional_t<W == 4, Uint16x4, Uint16x8>;
  Uint16Lanes codes;
  std::memcpy(&codes, &local_[first], sizeof codes);
  const I local = __builtin_convertvector(codes, I);
  const F half = broadcast<W>(0.5f);
  const F x = __builtin_convertvector(local & 7, F) + half;
  const F y = __builtin_convertvector((local >> 3) & 7, F) + half;
  const F z = __builtin_convertvector(local >> 6, F) + half;
  const F far = broadcast<W>(kFarAway);
  const uint64_t reaching = culled ? group_reaching_[first / W] : ~uint64_t{0};
  GroupBounds<W> q{far, far, far, I{}, reaching};
  // The brick's triangle k.
  const auto add = [&](uint32_t k) __attribute__((always_inline)) {
    // Four lanes read the offsets broadcast into offsets_, eight the pairs' floats.
    const FloatLanes* slopes = &slopes_[size_t(list[k]) * kSlopes];
    Bounds<W> b;
    if constexpr (W == 4)
      b = distance_bounds<W>(slopes, &offsets_[4 * k], x, y, z);
    else
      b = distance_bounds<W>(slopes, frames[k].offsets.data(), x, y, z);
    std::memcpy(&lower_[size_t(k) * W], &b.lower, sizeof b.lower);
    const I better = b.upper < q.upper;
    q.upper = select_lanes<W>(better, b.upper, q.upper);
    q.upper_at = (better & broadcast_index<W>(list[k])) | (~better & q.upper_at);
    q.lower2 = min_lanes<W>(q.lower2, max_lanes<W>(q.lower1, b.lower));
    q.lower1 = min_lanes<W>(q.lower1, b.lower);
  };
  if (culled) {
    for (uint64_t m = q.reaching; m; m &= m - 1) {
      const uint32_t k = uint32_t(std::countr_zero(m));
      add(k);
    }
  } else {
    for (uint32_t k = 0; k < count; ++k) add(k);
  }
  return q;
}

template <int W>
[[gnu::always_inline]] inline void TriangleSweep::sweep(
    const TileBricks& bricks, const std::vector<TriangleCandidate>& triangles,
    const SweepOutput& out) {
  constexpr unsigned kAllLanes = (1u << W) - 1;
  uint32_t slot = 0;
  std::array<double, 3> unused;
  auto put = [&](uint32_t at, const NearestTriangle& n) {
    out.candidate[at] = n.candidate;
    if (out.d2) out.d2[at] = n.d2;
    if (out.projected) out.projected[at] = n.projected;
  };
  const FloatsOf<W> reach = broadcast<W>(decisive_);
  for (size_t bi = 0; bi < bricks.bricks.size(); ++bi) {
    const Brick& brick = bricks.bricks[bi];
    const uint32_t* list = brick_triangles_.data() + brick_begin_[bi];
    const uint32_t count = brick_begin_[bi + 1] - brick_begin_[bi];
    if (count == 0) {
      for (const uint32_t end = slot + uint32_t(brick.count()); slot < end; ++slot)
        put(slot, NearestTriangle{});
      continue;
    }
    const int64_t corner[3] = {int64_t(brick.coord.x) * kBrickSize,
                               int64_t(brick.coord.y) * kBrickSize,
                               int64_t(brick.coord.z) * kBrickSize};
    lower_.resize(size_t(count) * W);
    const PairFrame* frames = brick_frames_.data() + brick_begin_[bi];
    if constexpr (W == 4) {
      offsets_.resize(size_t(count) * 4);
      for (uint32_t k = 0; k < count; ++k)
        for (size_t f = 0; f < 4; ++f) offsets_[4 * k + f] = broadcast(frames[k].offsets[f]);
    }
    // A voxel the bounds decide for candidate ti: no closest point (its weights, if asked for,
    // are its projection's, which the caller computes).
    auto decide = [&](uint32_t at, uint32_t ti) {
      out.candidate[at] = ti;
      if (out.projected) out.projected[at] = 1;
    };
    // With at most 64 triangles, each voxel's are those whose reach holds it: any other is more
    // than the radius away along some axis, and its bounds could neither decide the voxel nor
    // name a nearest triangle.
    const bool culled = count > 4 && count <= 64;
    if (culled) reach_masks(frames, count);
    const uint32_t voxels = brick_voxels(brick, culled, W);
    for (uint32_t first = 0; first < voxels; first += W) {
      const GroupBounds<W> q = group_bounds<W>(list, frames, count, culled, first);
      // Decided by the bounds: one triangle's distance is below every other's lower bound (so
      // that one is the triangle of the least upper bound).
      const unsigned decided_lanes =
          lane_bits<W>((q.upper <= reach) & (q.lower2 > q.upper + kDecisiveGap));
      const uint32_t lanes = std::min<uint32_t>(W, voxels - first);
      // A group without distances: every lane as if decided (one vector store for a whole group,
      // the brick's last lane by lane), then the undecided ones overwritten (usually none).
      const unsigned group_lanes = lanes == W ? kAllLanes : (1u << lanes) - 1;
      unsigned undecided = group_lanes;
      if (!out.d2) {
        if (lanes == W) {
          std::memcpy(&out.candidate[slot], &q.upper_at, sizeof q.upper_at);
          if (out.projected) std::memset(&out.projected[slot], 1, W);
        } else {
          for (uint32_t l = 0; l < lanes; ++l) decide(slot + l, uint32_t(q.upper_at[l]));
        }
        undecided = ~decided_lanes & group_lanes;
        if (undecided == 0) {
          slot += lanes;
          continue;
        }
      }
      for (uint32_t l = 0; l < lanes; ++l, ++slot) {
        if (!(undecided >> l & 1)) continue;
        uint32_t decided = kNoIndex;
        if (decided_lanes >> l & 1) {
          decided = uint32_t(q.upper_at[l]);
          if (!out.d2) {
            decide(slot, decided);
            continue;
          }
        } else if (double(q.lower1[l]) > none_beyond_) {
          put(slot, NearestTriangle{});
          continue;
        }
        const uint16_t v = local_[first + l];
        put(slot, nearest(triangles, list, count, corner, v & 7, (v >> 3) & 7, v >> 6, decided,
                          q.lower1[l], int(l), W, culled, q.reaching,
                          out.weights ? out.weights[slot] : unused));
      }
    }
  }
}

#if TOPOVOX_SWEEP_EIGHT
TOPOVOX_SWEEP_EIGHT_TARGET void TriangleSweep::sweep_eight(
    const TileBricks& bricks, const std::vector<TriangleCandidate>& triangles,
    const SweepOutput& out) {
  sweep<8>(bricks, triangles, out);
}
#endif

void TriangleSweep::run(const TileJob& tile, const TileBricks& bricks,
                        const std::vector<TriangleCandidate>& triangles, const SweepOutput& out,
                        double radius) {
  radius_ = radius;
  none_beyond_ = radius * radius + kNearSlack;  // once, the same at either width
  decisive_ = std::min(kDecisiveReach, float((radius - 5e-4) * (radius - 5e-4)));
  bin(tile, bricks, triangles);
  slopes_.resize(triangles.size() * kSlopes);
  for (size_t ti = 0; ti < triangles.size(); ++ti)
    put_slopes(triangles[ti], &slopes_[ti * kSlopes]);
#if TOPOVOX_SWEEP_EIGHT
  // Eight voxels a group where the CPU has x86-64-v3 (AVX2, FMA): about as many triangles reach
  // eight neighbouring voxels as four, so about half the bound evaluations.
  if (eight_lanes_allowed.load(std::memory_order_relaxed) && __builtin_cpu_supports("x86-64-v3")) {
    sweep_eight(bricks, triangles, out);
    return;
  }
#endif
  sweep<4>(bricks, triangles, out);
}

}  // namespace topovox::detail
