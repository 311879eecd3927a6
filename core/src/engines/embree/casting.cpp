// The Embree engine's rays: long lattice rays through a tile per line family (only the lines
// whose path meets a primitive's bounds), the paper's short per-voxel segments, and foam's seeded
// segments, cast in packets of 16; and the callbacks that pass every crossing to the filter.
#include <embree3/rtcore.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>

#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include "engines/embree/embree_engine.h"
#include "engines/piece_marks.h"
#include "engines/voxels_near.h"

namespace topovox::detail::embree {
namespace {

// A thread's scratch object of type T, reused from tile to tile. A nested use on the same thread
// (a task TBB runs here while this one waits inside Embree) gets a fresh object of its own.
template <class T>
class ScratchLease {
 public:
  ScratchLease() {
    if (busy()) {
      own_ = std::make_unique<T>();
      p_ = own_.get();
    } else {
      busy() = true;
      p_ = &slot();
    }
  }
  ~ScratchLease() {
    if (!own_) busy() = false;
  }
  ScratchLease(const ScratchLease&) = delete;
  ScratchLease& operator=(const ScratchLease&) = delete;
  T& operator*() { return *p_; }
  T* operator->() { return p_; }

 private:
  static T& slot() {
    thread_local T t;
    return t;
  }
  static bool& busy() {
    thread_local bool b = false;
    return b;
  }
  std::unique_ptr<T> own_;
  T* p_ = nullptr;
};

// The w ranges (relative to the tile's first plane) over which the tile's primitives' bounds
// meet the 16 lines of a packet (lane l: line (l & 3, l >> 2) of the packet); a line's range is
// empty (lo > hi) until a primitive covers it.
struct PacketSpans {
  alignas(64) float lo[kPacket];
  alignas(64) float hi[kPacket];
  void clear() {
    std::fill_n(lo, kPacket, std::numeric_limits<float>::infinity());
    std::fill_n(hi, kPacket, -std::numeric_limits<float>::infinity());
  }
  bool empty(int l) const { return lo[l] > hi[l]; }
};

// How far past the bounds' span a ray reaches: the float tracer's error on a hit's t, with room.
constexpr double kSpanSlack = 1.0 / 16;

// The footprint of a tile's primitives on one family's lines (na x nb of them): each line's span,
// and which packets of 4 x 4 lines hold any covered line, so that empty packets cost one test.
// A packet's spans are emptied when it is first covered (a reset clears only the flags), and a
// cover updates a packet's rows of 4 lines at once (with SSE: the lines outside the cover take a
// neutral value). One per thread, reused from tile to tile.
class Footprint {
 public:
  void reset(int64_t na, int64_t nb) {
    pa_ = (na + 3) / 4;
    const size_t packets = size_t(pa_ * ((nb + 3) / 4));
    covered_.assign(packets, 0);
    if (spans_.size() < packets) spans_.resize(packets);
  }
  // Lines a0..a1 x b0..b1 meet bounds spanning [tl, th].
  void cover(int64_t a0, int64_t a1, int64_t b0, int64_t b1, float tl, float th) {
    for (int64_t pb = b0 >> 2; pb <= b1 >> 2; ++pb) {
      const int y0 = int(std::max(b0, pb * 4) - pb * 4),
                y1 = int(std::min(b1, pb * 4 + 3) - pb * 4);
      for (int64_t pa = a0 >> 2; pa <= a1 >> 2; ++pa) {
        const int x0 = int(std::max(a0, pa * 4) - pa * 4),
                  x1 = int(std::min(a1, pa * 4 + 3) - pa * 4);
        const size_t p = size_t(pb * pa_ + pa);
        PacketSpans& spans = spans_[p];
        if (!covered_[p]) {
          covered_[p] = 1;
          spans.clear();
        }
        cover_rows(spans, x0, x1, y0, y1, tl, th);
      }
    }
  }
  // The spans of the packet whose first line is (bx, by) (multiples of 4), or null when the
  // packet holds no covered line (lines past the family's last stay empty).
  const PacketSpans* packet(int64_t bx, int64_t by) const {
    const size_t p = size_t((by >> 2) * pa_ + (bx >> 2));
    return covered_[p] ? &spans_[p] : nullptr;
  }

 private:
  // Lanes x0..x1 of rows y0..y1 of a packet (0..3 each) meet [tl, th].
  static void cover_rows(PacketSpans& spans, int x0, int x1, int y0, int y1, float tl, float th) {
#if defined(__SSE2__)
    constexpr float inf = std::numeric_limits<float>::infinity();
    const __m128 lane = _mm_setr_ps(0, 1, 2, 3);
    const __m128 in = _mm_and_ps(_mm_cmpge_ps(lane, _mm_set1_ps(float(x0))),
                                 _mm_cmple_ps(lane, _mm_set1_ps(float(x1))));
    const __m128 lo =
        _mm_or_ps(_mm_and_ps(in, _mm_set1_ps(tl)), _mm_andnot_ps(in, _mm_set1_ps(inf)));
    const __m128 hi =
        _mm_or_ps(_mm_and_ps(in, _mm_set1_ps(th)), _mm_andnot_ps(in, _mm_set1_ps(-inf)));
    for (int y = y0; y <= y1; ++y) {
      float* l = &spans.lo[4 * y];
      float* h = &spans.hi[4 * y];
      _mm_store_ps(l, _mm_min_ps(_mm_load_ps(l), lo));
      _mm_store_ps(h, _mm_max_ps(_mm_load_ps(h), hi));
    }
#else
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        spans.lo[4 * y + x] = std::min(spans.lo[4 * y + x], tl);
        spans.hi[4 * y + x] = std::max(spans.hi[4 * y + x], th);
      }
#endif
  }

  int64_t pa_ = 0;
  std::vector<PacketSpans> spans_;
  std::vector<uint8_t> covered_;
};

// What lane l shares with every ray of its family: direction D (not normalized), time, mask, id.
void set_shared(RTCRayHit16& rh, int l, const double D[3]) {
  rh.ray.dir_x[l] = float(D[0]);
  rh.ray.dir_y[l] = float(D[1]);
  rh.ray.dir_z[l] = float(D[2]);
  rh.ray.time[l] = 0.0f;
  rh.ray.mask[l] = 0xFFFFFFFFu;
  rh.ray.id[l] = unsigned(l);
  rh.ray.flags[l] = 0;
}

// Lane l's own part: origin O, t in [tnear, length], no hit yet.
void set_span(RTCRayHit16& rh, int l, const double O[3], double length, double tnear) {
  rh.ray.org_x[l] = float(O[0]);
  rh.ray.org_y[l] = float(O[1]);
  rh.ray.org_z[l] = float(O[2]);
  rh.ray.tnear[l] = float(tnear);
  rh.ray.tfar[l] = float(length);
  rh.hit.geomID[l] = RTC_INVALID_GEOMETRY_ID;
}

// Fills lane l of a packet (its shared part set for family f, direction D) with the span
// [ts, ts + length] (in w) of line (ia, ib), and the lane data the filter reads; only hits in
// [ts + skip, ts + length] count (the ray's origin, and so every float hit, stays that of the
// whole span).
void set_lane(RTCRayHit16& rh, HitContext& ctx, int l, const LineFamily& f, const double D[3],
              int64_t ia, int64_t ib, int64_t W0, double ts, double length, double skip = 0) {
  double P[3];
  f.point(ia, ib, W0, P);
  const double O[3] = {P[0] + ts * D[0], P[1] + ts * D[1], P[2] + ts * D[2]};
  set_span(rh, l, O, length, skip);
  ctx.ia[l] = ia;
  ctx.ib[l] = ib;
  ctx.va[l][f.a] = ia;
  ctx.va[l][f.b] = ib;
  ctx.wstart[l] = double(W0) + ts;
}

// Span of t (= w - W0) over which line (ia, ib) of family f is inside the tile's closed box.
bool line_span(const LineFamily& f, const TileJob& job, int64_t ia, int64_t ib, double& t0,
               double& t1) {
  t0 = 0;
  t1 = job.size[f.w];
  auto clip = [&](int axis, int64_t i, int d) {
    const double lo = double(job.origin[axis]), hi = lo + job.size[axis];
    const double p = double(i) + f.offset(axis);
    if (d == 0) return p >= lo && p <= hi;
    // p + d*t in [lo, hi]
    double ta = (lo - p) / d, tb = (hi - p) / d;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    return t0 <= t1;
  };
  return clip(f.a, ia, f.da) && clip(f.b, ib, f.db) && t0 <= t1;
}

LineRange line_range(const LineFamily& f, const TileJob& job, int axis, int d) {
  const int64_t lo = job.origin[axis], size = job.size[axis], sw = job.size[f.w];
  int64_t first, last;
  if (d == 0) {
    first = lo;
    last = f.offset(axis) > 0 ? lo + size - 1 : lo + size;
  } else if (d > 0) {
    first = lo - sw;
    last = lo + size;
  } else {
    first = lo;
    last = lo + size + sw;
  }
  if (f.stride == 2) {
    if (first & 1) ++first;
    if (last & 1) --last;
  }
  return {first, last < first ? 0 : (last - first) / f.stride + 1};
}

// Calls f(voxel) for every voxel of the candidate bricks, checking `cancel` every 64 bricks.
template <typename F>
static void for_each_candidate(const TileBricks& cand, const CancelToken* cancel, F&& f) {
  size_t done = 0;
  for (const Brick& brick : cand.bricks) {
    if (cancel && (++done & 63) == 0) cancel->check();
    for (int lz = 0; lz < 8; ++lz)
      for (int ly = 0; ly < 8; ++ly)
        for (int lx = 0; lx < 8; ++lx) {
          if (!brick.test(lx, ly, lz)) continue;
          const int64_t v[3] = {int64_t(brick.coord.x) * 8 + lx, int64_t(brick.coord.y) * 8 + ly,
                                int64_t(brick.coord.z) * 8 + lz};
          f(v);
        }
  }
}

}  // namespace

void EmbreeEngine::process(const TileJob& job, TileGrid& out, TileCounters& counters,
                           const CancelToken* cancel) const {
  HitContext ctx;
  rtcInitIntersectContext(&ctx.rtc);
  ctx.scene = scene_;
  ctx.engine = this;
  ctx.out = &out;
  ctx.cancel = cancel;
  ScratchLease<NearIndex::Storage> near_storage;
  NearIndex near(g_, job, near_index_slack(), *near_storage);
  ctx.near = &near;
  if (target_ == Target::kFoam) {
    cast_foam(job, ctx, counters, cancel);
  } else if (short_rays_) {
    cast_short(job, ctx, counters, cancel);
  } else {
    ctx.rtc.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    std::optional<TileScene> tile_scene;
    if (tile_scenes_) {
      tile_scene.emplace(*this, job, cancel);
      ctx.scene = tile_scene->scene();
      ctx.tile_scene = &*tile_scene;
    }
    ScratchLease<std::vector<std::array<double, 6>>> bounds;
    bounds->resize(job.primitives.size());
    for (size_t i = 0; i < bounds->size(); ++i)
      primitive_bounds(g_, job.primitives[i], &(*bounds)[i][0], &(*bounds)[i][3]);
    near.use_bounds(bounds->data());
    ScratchLease<TileEdges> mesh;
    gather_edges(job, *mesh);
    for (const LineFamily& f : families_) cast_long(job, f, *bounds, *mesh, ctx, counters, cancel);
  }
  counters.hits += ctx.hits;
  // A search cut short by cancellation (owners_near) leaves the tile incomplete: never deliver it.
  if (cancel) cancel->check();
}

// The double-precision line of a lane: origin O (at the ray's t = 0) and direction D, lattice
// space.
void EmbreeEngine::lane_line(const HitContext& ctx, int lane, double O[3], double D[3]) const {
  if (ctx.foam) {
    for (int i = 0; i < 3; ++i) {
      D[i] = ctx.seg_dir[lane][i];
      O[i] = ctx.seg_start[lane][i] - kFoamExtend * D[i];
    }
    return;
  }
  double P[3];
  ctx.family->point(ctx.ia[lane], ctx.ib[lane], ctx.W0, P);
  ctx.family->direction(D);
  const double ts = ctx.wstart[lane] - double(ctx.W0);
  for (int i = 0; i < 3; ++i) O[i] = P[i] + ts * D[i];
}

void EmbreeEngine::cast_long(const TileJob& job, const LineFamily& f,
                             const std::vector<std::array<double, 6>>& bounds,
                             const TileEdges& mesh, HitContext& ctx, TileCounters& counters,
                             const CancelToken* cancel) const {
  const LineRange ra = line_range(f, job, f.a, f.da), rb = line_range(f, job, f.b, f.db);
  if (ra.count == 0 || rb.count == 0) return;
  const int64_t W0 = job.origin[f.w];
  const double wl_tile = double(W0), wh_tile = double(W0 + job.size[f.w]);
  // Footprint: the lines whose path meets some primitive's bounds inside the tile, each with the
  // w range those bounds cover (a hit of one of the tile's primitives lies in its bounds; a hit
  // of any other primitive lies outside the tile and marks none of its voxels).
  ScratchLease<Footprint> footprint;
  footprint->reset(ra.count, rb.count);
  bool any = false;
  for (const auto& bx : bounds) {
    const double* lo = &bx[0];
    const double* hi = &bx[3];
    const double wl = std::max(double(lo[f.w]) - kBinMargin, wl_tile);
    const double wh = std::min(double(hi[f.w]) + kBinMargin, wh_tile);
    if (wl > wh) continue;
    auto range = [&](int axis, int d, const LineRange& r, int64_t& i0, int64_t& i1) {
      const double l = double(lo[axis]) - kBinMargin, h = double(hi[axis]) + kBinMargin;
      double cl, ch;  // bounds on the line coordinate at W0
      if (d == 0) {
        cl = l - f.offset(axis), ch = h - f.offset(axis);
      } else if (d > 0) {
        cl = l - (wh - wl_tile), ch = h - (wl - wl_tile);
      } else {
        cl = l + (wl - wl_tile), ch = h + (wh - wl_tile);
      }
      // Line numbers (the division only for a stride: x / 1 is x exactly).
      const double l0 = std::ceil(cl) - double(r.first), l1 = std::floor(ch) - double(r.first);
      i0 = std::max<int64_t>(0, int64_t(f.stride == 1 ? l0 : std::ceil(l0 / f.stride)));
      i1 = std::min<int64_t>(r.count - 1, int64_t(f.stride == 1 ? l1 : std::floor(l1 / f.stride)));
      return i0 <= i1;
    };
    int64_t a0, a1, b0, b1;
    if (!range(f.a, f.da, ra, a0, a1) || !range(f.b, f.db, rb, b0, b1)) continue;
    footprint->cover(a0, a1, b0, b1, float(wl - wl_tile), float(wh - wl_tile));
    any = true;
  }
  if (!any) return;
  contacts_on_lines(job, f, ra, rb, mesh, *ctx.near, *ctx.out, cancel);
  ctx.family = &f;
  ctx.W0 = W0;
  ctx.short_rays = false;
  ctx.axis_lane = f.through_centres() && !f.four;
  alignas(64) RTCRayHit16 rh;
  alignas(64) int valid[kPacket];
  double D[3];
  f.direction(D);
  for (int l = 0; l < kPacket; ++l) set_shared(rh, l, D);
  // A family along an axis: every ray starts at w = W0 - kRayMargin, on its line's a and b
  // (set_lane's origin, P + ts * D, is exactly that: D has 0 along a and b), so the w origin is
  // set once and a lane sets only its line's a and b, its t range and its line.
  const bool along_axis = f.da == 0 && f.db == 0;
  float* const org[3] = {rh.ray.org_x, rh.ray.org_y, rh.ray.org_z};
  const double offa = f.offset(f.a), offb = f.offset(f.b);
  if (along_axis)
    for (int l = 0; l < kPacket; ++l) {
      org[f.w][l] = float(double(W0) + -kRayMargin);
      ctx.wstart[l] = double(W0) + -kRayMargin;
    }
  // Along an axis every line's span in the tile is [0, size]: the lanes are filled without a
  // branch (an empty span gives r0 = inf > r1 = -inf: an invalid lane), 16 at a time.
  const double ts_axis = -kRayMargin, te_axis = double(job.size[f.w]) + kRayMargin;
  auto fill_along_axis = [&](const PacketSpans& spans, int64_t bx, int64_t by) {
    int lanes = 0;
    for (int l = 0; l < kPacket; ++l) {
      // The ray: the line's span in the tile (with the tie margins), open only where the
      // tile's primitives can be hit (their bounds, plus a float tracer's error on t).
      const double lo = double(spans.lo[l]) - kSpanSlack, hi = double(spans.hi[l]) + kSpanSlack;
      const double r0 = ts_axis < lo ? lo : ts_axis;  // std::max(ts, lo), std::min(te, hi)
      const double r1 = hi < te_axis ? hi : te_axis;
      rh.ray.tnear[l] = float(r0 - ts_axis);
      rh.ray.tfar[l] = float(r1 - ts_axis);
      rh.hit.geomID[l] = RTC_INVALID_GEOMETRY_ID;
      valid[l] = r0 <= r1 ? -1 : 0;
      lanes += r0 <= r1 ? 1 : 0;
    }
    for (int l = 0; l < kPacket; ++l) {
      const int64_t ia = ra.first + (bx + (l & 3)) * f.stride;
      const int64_t ib = rb.first + (by + (l >> 2)) * f.stride;
      org[f.a][l] = float(double(ia) + offa);
      org[f.b][l] = float(double(ib) + offb);
      ctx.ia[l] = ctx.va[l][f.a] = ia;
      ctx.ib[l] = ctx.va[l][f.b] = ib;
    }
    return lanes;
  };
  // Any other family: each lane clipped to the tile on its own.
  auto fill_lanes = [&](const PacketSpans& spans, int64_t bx, int64_t by) {
    int lanes = 0;
    for (int l = 0; l < kPacket; ++l) {
      valid[l] = 0;
      if (spans.empty(l)) continue;
      const int64_t ia = ra.first + (bx + (l & 3)) * f.stride;
      const int64_t ib = rb.first + (by + (l >> 2)) * f.stride;
      double t0, t1;
      if (!line_span(f, job, ia, ib, t0, t1)) continue;
      const double ts = t0 - kRayMargin, te = t1 + kRayMargin;
      const double r0 = std::max(ts, double(spans.lo[l]) - kSpanSlack);
      const double r1 = std::min(te, double(spans.hi[l]) + kSpanSlack);
      if (r0 > r1) continue;
      set_lane(rh, ctx, l, f, D, ia, ib, W0, ts, r1 - ts, r0 - ts);
      valid[l] = -1;
      ++lanes;
    }
    return lanes;
  };
  for (int64_t by = 0; by < rb.count; by += 4) {
    if (cancel) cancel->check();
    for (int64_t bx = 0; bx < ra.count; bx += 4) {
      const PacketSpans* spans = footprint->packet(bx, by);
      if (!spans) continue;
      const int lanes = along_axis ? fill_along_axis(*spans, bx, by) : fill_lanes(*spans, bx, by);
      if (!lanes) continue;
      counters.rays += uint64_t(lanes);
      rtcIntersect16(valid, ctx.scene, &ctx.rtc, &rh);
      if (ctx.stopped) cancel->check();
    }
  }
}

// The tile's candidate voxels for short rays: those whose box meets a primitive's plane slab
// and bounds (a superset of every voxel the surface passes through).
TileBricks EmbreeEngine::candidates(const TileJob& job) const {
  TileGrid grid;
  grid.reset(job);
  for (uint32_t p : job.primitives) mark_candidates(p, grid);
  return grid.extract();
}

// The paper's literal test: for every candidate voxel (its box meets a primitive's plane slab
// and bounds), each of its own target segments is cast as a short ray.
void EmbreeEngine::cast_short(const TileJob& job, HitContext& ctx, TileCounters& counters,
                              const CancelToken* cancel) const {
  const TileBricks cand = candidates(job);
  ctx.short_rays = true;
  ctx.axis_lane = false;
  alignas(64) RTCRayHit16 rh;
  alignas(64) int valid[kPacket];
  int lanes = 0;
  const LineFamily* lane_family = nullptr;
  auto flush = [&]() {
    if (!lanes) return;
    for (int l = lanes; l < kPacket; ++l) valid[l] = 0;
    ctx.family = lane_family;
    counters.rays += uint64_t(lanes);
    rtcIntersect16(valid, scene_, &ctx.rtc, &rh);
    if (ctx.stopped) cancel->check();
    lanes = 0;
  };
  auto add_ray = [&](const LineFamily& f, int64_t ia, int64_t ib, int64_t W0, int64_t k,
                     const int64_t voxel[3]) {
    if (lane_family != &f) flush();
    lane_family = &f;
    ctx.W0 = W0;
    const int l = lanes++;
    double D[3];
    f.direction(D);
    set_shared(rh, l, D);
    set_lane(rh, ctx, l, f, D, ia, ib, W0, double(k - W0) - kRayMargin, 1 + 2 * kRayMargin);
    ctx.own_piece[l] = k;
    for (int a = 0; a < 3; ++a) ctx.own_voxel[l][a] = voxel[a];
    valid[l] = -1;
    if (lanes == kPacket) flush();
  };
  for_each_candidate(cand, cancel, [&](const int64_t v[3]) {
    for (const LineFamily& f : families_) {
      const int64_t W0 = job.origin[f.w], k = v[f.w];
      if (f.da == 0 && f.db == 0) {
        if (!f.four) {
          add_ray(f, v[f.a], v[f.b], W0, k, v);
        } else {
          for (int oa = 0; oa <= 1; ++oa)
            for (int ob = 0; ob <= 1; ++ob) add_ray(f, v[f.a] + oa, v[f.b] + ob, W0, k, v);
        }
        continue;
      }
      // Diagonal through the voxel in direction (da, db, 1): its corner at w = k.
      const int64_t ak = v[f.a] + (f.da < 0 ? 1 : 0), bk = v[f.b] + (f.db < 0 ? 1 : 0);
      if (f.stride == 2) {
        // single-diagonal: the voxel's one diagonal runs through its all-even corner.
        const int sa = (v[f.a] & 1) ? -1 : 1, sb = (v[f.b] & 1) ? -1 : 1,
                  sw = (v[f.w] & 1) ? -1 : 1;
        if (f.da != sa * sw || f.db != sb * sw) continue;
      }
      add_ray(f, ak - f.da * (k - W0), bk - f.db * (k - W0), W0, k, v);
    }
  });
  flush();
}

void EmbreeEngine::cast_foam(const TileJob& job, HitContext& ctx, TileCounters& counters,
                             const CancelToken* cancel) const {
  const TileBricks cand = candidates(job);
  ctx.foam = true;
  ctx.short_rays = true;
  ctx.axis_lane = false;
  alignas(64) RTCRayHit16 rh;
  alignas(64) int valid[kPacket];
  int lanes = 0;
  auto flush = [&]() {
    if (!lanes) return;
    for (int l = lanes; l < kPacket; ++l) valid[l] = 0;
    counters.rays += uint64_t(lanes);
    rtcIntersect16(valid, scene_, &ctx.rtc, &rh);
    if (ctx.stopped) cancel->check();
    lanes = 0;
  };
  for_each_candidate(cand, cancel, [&](const int64_t v[3]) {
    double c[3];
    foam_.centre(v, c);
    for (int a = 0; a < 3; ++a)
      for (int side = 0; side <= 1; ++side) {
        double f[3], d[3];
        foam_.face(v, a, side, f);
        for (int i = 0; i < 3; ++i) d[i] = f[i] - c[i];
        const int l = lanes++;
        const double o[3] = {c[0] - kFoamExtend * d[0], c[1] - kFoamExtend * d[1],
                             c[2] - kFoamExtend * d[2]};
        set_shared(rh, l, d);
        set_span(rh, l, o, 1 + 2 * kFoamExtend, 0);
        ctx.wstart[l] = 0;  // unused by foam lanes
        for (int i = 0; i < 3; ++i) {
          ctx.seg_start[l][i] = c[i];
          ctx.seg_dir[l][i] = d[i];
          ctx.own_voxel[l][i] = v[i];
        }
        valid[l] = -1;
        if (lanes == kPacket) flush();
      }
  });
  flush();
}

void EmbreeEngine::mark_candidates(uint32_t p, TileGrid& cand) const {
  const PrimitiveKind kind = g_.kind_of(p);
  if (kind == PrimitiveKind::kEmbreeOnly) {  // every voxel of its bounds
    double lo[3], hi[3];
    primitive_bounds(g_, p, lo, hi);
    int64_t l[3], h[3];
    for (int a = 0; a < 3; ++a) {
      l[a] = std::max<int64_t>(cand.origin()[a], int64_t(std::floor(lo[a])));
      h[a] = std::min<int64_t>(cand.origin()[a] + cand.size()[a] - 1, int64_t(std::floor(hi[a])));
    }
    for (int64_t z = l[2]; z <= h[2]; ++z)
      for (int64_t y = l[1]; y <= h[1]; ++y)
        for (int64_t x = l[0]; x <= h[0]; ++x) cand.mark(x, y, z);
    return;
  }
  if (kind == PrimitiveKind::kShape) {
    for_each_voxel_near_shape(g_, g_.shape(p), cand.origin(), cand.size(),
                              [&](int64_t x, int64_t y, int64_t z) { cand.mark(x, y, z); });
    return;
  }
  uint32_t tri[2][3];
  const int ntri = primitive_triangles(g_, p, tri);
  for (int t = 0; t < ntri; ++t)
    for_each_voxel_near_triangle(g_, tri[t], cand.origin(), cand.size(),
                                 [&](int64_t x, int64_t y, int64_t z) { cand.mark(x, y, z); });
}

// Intersects the packet's lanes with one analytic or user primitive, in double on the lane's
// exact line, and passes every crossing inside the ray's span to the filter (which records it
// and rejects it, so the ray stays open for the next).
void shape_intersect(const RTCIntersectFunctionNArguments* args) {
  const auto* engine = static_cast<const EmbreeEngine*>(args->geometryUserPtr);
  auto* ctx = reinterpret_cast<HitContext*>(args->context);
  const LatticeGeometry& g = engine->geometry();
  const LatticeShape& s = g.shapes[args->primID];
  RTCRayN* rays = RTCRayHitN_RayN(args->rayhit, args->N);
  struct Hits final : LineHits {
    const RTCIntersectFunctionNArguments* args;
    HitContext* ctx;
    RTCRay ray;
    int lane;
    double wstart;  // w (foam: segment parameter) at the ray's t = 0
    void hit(double t, const Vec3d& n) override {
      ctx->shape_w[lane] = ctx->foam ? t - kFoamExtend : wstart + t;
      ctx->shape_n[lane] = n;
      RTCRay r = ray;
      r.tfar = float(t);
      RTCHit h{};
      h.Ng_x = float(n.x), h.Ng_y = float(n.y), h.Ng_z = float(n.z);
      h.u = h.v = 0.25f;
      h.primID = args->primID;
      h.geomID = args->geomID;
      h.instID[0] = RTC_INVALID_GEOMETRY_ID;
      int valid = -1;
      RTCFilterFunctionNArguments fa;
      fa.valid = &valid;
      fa.geometryUserPtr = args->geometryUserPtr;
      fa.context = args->context;
      fa.ray = reinterpret_cast<RTCRayN*>(&r);
      fa.hit = reinterpret_cast<RTCHitN*>(&h);
      fa.N = 1;
      rtcFilterIntersection(args, &fa);
    }
  } hits;
  hits.args = args;
  hits.ctx = ctx;
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] == 0) continue;
    const int lane = int(RTCRayN_id(rays, args->N, i));
    double O[3], D[3];
    engine->lane_line(*ctx, lane, O, D);
    RTCRay& r = hits.ray;
    r.org_x = RTCRayN_org_x(rays, args->N, i);
    r.org_y = RTCRayN_org_y(rays, args->N, i);
    r.org_z = RTCRayN_org_z(rays, args->N, i);
    r.tnear = RTCRayN_tnear(rays, args->N, i);
    r.dir_x = RTCRayN_dir_x(rays, args->N, i);
    r.dir_y = RTCRayN_dir_y(rays, args->N, i);
    r.dir_z = RTCRayN_dir_z(rays, args->N, i);
    r.time = RTCRayN_time(rays, args->N, i);
    r.tfar = RTCRayN_tfar(rays, args->N, i);
    r.mask = RTCRayN_mask(rays, args->N, i);
    r.id = RTCRayN_id(rays, args->N, i);
    r.flags = RTCRayN_flags(rays, args->N, i);
    hits.lane = lane;
    hits.wstart = ctx->foam ? 0 : ctx->wstart[lane];
    const Vec3d dir{g.voxel_size * D[0], g.voxel_size * D[1], g.voxel_size * D[2]};
    s.prim->intersect(g.world(O), dir, double(r.tnear), double(r.tfar), hits);
  }
}

namespace {

// Bit l set for each non-zero valid[l] of a packet's n lanes (with SSE: four lanes per compare).
inline uint32_t packet_mask(const int* valid, unsigned n) {
  uint32_t lanes = 0;
  unsigned j = 0;
#if defined(__SSE2__)
  const __m128i zero = _mm_setzero_si128();
  for (; j + 4 <= n; j += 4) {
    const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(valid + j));
    const int none = _mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(v, zero)));
    lanes |= uint32_t(~none & 0xF) << j;
  }
#endif
  for (; j < n; ++j) lanes |= uint32_t(valid[j] != 0) << j;
  return lanes;
}

// One hit of a packet's lane i, passed on to the engine and rejected, so that traversal goes on
// and delivers every hit.
inline void filter_hit(const EmbreeEngine& engine, HitContext& ctx,
                       const RTCFilterFunctionNArguments* args, unsigned i) {
  const unsigned N = args->N;
  args->valid[i] = 0;
  const unsigned lane = RTCRayN_id(args->ray, N, i);
  const unsigned geom = RTCHitN_geomID(args->hit, N, i);
  if (!engine.mesh_geom(geom)) {
    if (geom == engine.shape_geom())
      engine.record_shape(ctx, int(lane));
    else
      engine.record_float(ctx, int(lane), RTCRayN_tfar(args->ray, N, i));
    return;
  }
  const double w = ctx.wstart[lane] + double(RTCRayN_tfar(args->ray, N, i));
  // Near the primitive's boundary (a mesh edge or vertex, or a quad's diagonal) the
  // perturbation decides which primitive the line crosses: settle it exactly.
  const float u = RTCHitN_u(args->hit, N, i), v = RTCHitN_v(args->hit, N, i);
  constexpr float kEdge = 1e-4f;
  const bool boundary = std::min({u, v, 1 - u, 1 - v, std::fabs(1 - u - v)}) < kEdge;
  engine.record(ctx, int(lane), w, geom, RTCHitN_primID(args->hit, N, i), boundary);
}

}  // namespace

void filter_hits(const RTCFilterFunctionNArguments* args) {
  auto* ctx = reinterpret_cast<HitContext*>(args->context);
  const unsigned N = args->N;
  // Cancelled: the hits are accepted unrecorded, so that the rays end and the caster throws.
  if (ctx->poll()) return;
  const EmbreeEngine& engine = *ctx->engine;
  int* const valid = args->valid;
  // The valid lanes as a mask first (branch-free): a packet's hit on one primitive is usually a
  // few of its 16 lanes.
  for (unsigned base = 0; base < N; base += 32) {
    const unsigned n = std::min(32u, N - base);
    uint32_t lanes = packet_mask(valid + base, n);
    for (; lanes != 0; lanes &= lanes - 1)
      filter_hit(engine, *ctx, args, base + unsigned(std::countr_zero(lanes)));
  }
}

}  // namespace topovox::detail::embree

namespace topovox::detail {

std::unique_ptr<TileEngine> make_embree_engine(const LatticeGeometry& g, Target target,
                                               uint64_t foam_seed, RayMode rays,
                                               uint64_t memory_budget, const CancelToken* cancel) {
  return std::make_unique<embree::EmbreeEngine>(g, target, foam_seed, rays, memory_budget, cancel);
}

}  // namespace topovox::detail
