// The Embree engine: each target's segments are cast as rays along lattice lines (long rays
// through a tile, or the paper's short per-voxel segments), collecting every hit in an
// intersection filter and marking the voxels that own the hit piece.
#include <embree3/rtcore.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <limits>
#include <mutex>
#include <string>

#include "engines/engine.h"
#include "engines/piece_marks.h"
#include "engines/voxels_near.h"
#include "exact/foam_points.h"
#include "exact/lattice_lines.h"

namespace topovox::detail {
namespace {

constexpr int kPacket = 16;
constexpr double kRayMargin = 0.25;  // rays start/end this far outside their span (ties at ends)
// Float hits this close to a piece end are settled on the exact (double) geometry. It grows with
// the coordinates: the BVH's float vertices are off by up to half an ulp of their magnitude.
double near_tie_window(double max_coordinate) {
  return std::max(1e-3, 8.0 * std::ldexp(max_coordinate + 1.0, -24));
}

class EmbreeEngine;

// Per-packet state the intersection filter reads, behind the Embree context.
struct HitContext {
  RTCIntersectContext rtc;
  const EmbreeEngine* engine = nullptr;
  const LineFamily* family = nullptr;
  TileGrid* out = nullptr;
  std::span<const uint32_t> prims;  // the tile's primitives (owners of ties on mesh edges)
  int64_t W0 = 0;
  int64_t ia[kPacket], ib[kPacket];
  double wstart[kPacket];         // w coordinate of each ray's origin
  int64_t own_piece[kPacket];     // short rays: only this piece counts
  int64_t own_voxel[kPacket][3];  // short rays: only this voxel is marked
  bool short_rays = false;
  bool foam = false;  // lanes are foam segments: seg_start + s * seg_dir, s in [0, 1]
  double seg_start[kPacket][3], seg_dir[kPacket][3];
  bool axis_lane = false;  // family along an axis through centres: va holds the column
  int64_t va[kPacket][3];
  // The crossing being passed to the filter by the user-geometry callback, in double: lattice w
  // along the lane's line (foam: the parameter along its segment) and the surface normal.
  double shape_w[kPacket];
  Vec3d shape_n[kPacket];
  uint64_t hits = 0;
};

struct DeviceBudget {
  std::atomic<int64_t> remaining{0};
};

bool memory_monitor(void* user, ssize_t bytes, bool /*post*/) {
  auto* b = static_cast<DeviceBudget*>(user);
  const int64_t left = b->remaining.fetch_sub(int64_t(bytes)) - int64_t(bytes);
  if (bytes > 0 && left < 0) {
    b->remaining.fetch_add(int64_t(bytes));
    return false;
  }
  return true;
}

void error_callback(void* user, RTCError code, const char* message) {
  auto* last = static_cast<std::string*>(user);
  if (last->empty()) *last = "Embree error " + std::to_string(int(code)) + ": " + message;
}

// Lane l of a packet: origin O, direction D (not normalized), t in [0, length].
void set_ray(RTCRayHit16& rh, int l, const double O[3], const double D[3], double length) {
  rh.ray.org_x[l] = float(O[0]);
  rh.ray.org_y[l] = float(O[1]);
  rh.ray.org_z[l] = float(O[2]);
  rh.ray.dir_x[l] = float(D[0]);
  rh.ray.dir_y[l] = float(D[1]);
  rh.ray.dir_z[l] = float(D[2]);
  rh.ray.tnear[l] = 0.0f;
  rh.ray.tfar[l] = float(length);
  rh.ray.time[l] = 0.0f;
  rh.ray.mask[l] = 0xFFFFFFFFu;
  rh.ray.id[l] = unsigned(l);
  rh.ray.flags[l] = 0;
  rh.hit.geomID[l] = RTC_INVALID_GEOMETRY_ID;
}

// Fills lane l of a packet with the span [ts, ts + length] (in w) of line (ia, ib) of family f,
// and the lane data the filter reads.
void set_lane(RTCRayHit16& rh, HitContext& ctx, int l, const LineFamily& f, int64_t ia, int64_t ib,
              int64_t W0, double ts, double length) {
  double P[3], D[3];
  f.point(ia, ib, W0, P);
  f.direction(D);
  const double O[3] = {P[0] + ts * D[0], P[1] + ts * D[1], P[2] + ts * D[2]};
  set_ray(rh, l, O, D, length);
  ctx.ia[l] = ia;
  ctx.ib[l] = ib;
  ctx.va[l][f.a] = ia;
  ctx.va[l][f.b] = ib;
  ctx.wstart[l] = double(W0) + ts;
}

void filter_hits(const RTCFilterFunctionNArguments* args);
void shape_bounds(const RTCBoundsFunctionArguments* args);
void shape_intersect(const RTCIntersectFunctionNArguments* args);
constexpr double kFoamExtend = 1e-3;  // foam rays reach this far past both ends; the filter decides

class EmbreeEngine final : public TileEngine {
 public:
  EmbreeEngine(const LatticeGeometry& g, Target target, uint64_t foam_seed, RayMode rays,
               uint64_t budget)
      : g_(g),
        families_(line_families(target)),
        short_rays_(rays == RayMode::kShort),
        target_(target),
        foam_(foam_seed) {
    budget_.remaining = int64_t(std::min<uint64_t>(budget, uint64_t(1) << 62));
    device_ = rtcNewDevice("verbose=0");
    if (!device_) throw Error(StatusCode::kInternal, "Embree: could not create a device");
    rtcSetDeviceErrorFunction(device_, error_callback, &error_);
    rtcSetDeviceMemoryMonitorFunction(device_, memory_monitor, &budget_);
    scene_ = rtcNewScene(device_);
    rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_MEDIUM);
    const size_t nv = g.positions.size() / 3;
    auto add = [&](RTCGeometryType type, const std::vector<uint32_t>& idx, int per,
                   RTCFormat format) {
      if (idx.empty()) return;
      RTCGeometry geom = rtcNewGeometry(device_, type);
      auto* v = static_cast<float*>(
          rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, nv));
      auto* i = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
          geom, RTC_BUFFER_TYPE_INDEX, 0, format, size_t(per) * 4, idx.size() / size_t(per)));
      if (!v || !i) {
        rtcReleaseGeometry(geom);
        fail_build();
      }
      std::memcpy(v, g.positions.data(), g.positions.size() * sizeof(float));
      std::memcpy(i, idx.data(), idx.size() * sizeof(uint32_t));
      rtcSetGeometryIntersectFilterFunction(geom, filter_hits);
      rtcCommitGeometry(geom);
      const unsigned id = rtcAttachGeometry(scene_, geom);
      rtcReleaseGeometry(geom);
      if (type == RTC_GEOMETRY_TYPE_TRIANGLE) tri_geom_ = id;
    };
    add(RTC_GEOMETRY_TYPE_TRIANGLE, g.triangles, 3, RTC_FORMAT_UINT3);
    add(RTC_GEOMETRY_TYPE_QUAD, g.quads, 4, RTC_FORMAT_UINT4);
    for (const LatticeEmbreeOnly& e : g.embree_only) add_embree_only(e);
    if (!g.shapes.empty()) {
      // Analytic and user primitives as Embree user geometry: the callback intersects each one
      // in closed form (double precision) and passes every crossing through the filter.
      RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_USER);
      rtcSetGeometryUserPrimitiveCount(geom, unsigned(g.shapes.size()));
      rtcSetGeometryUserData(geom, this);
      rtcSetGeometryBoundsFunction(geom, shape_bounds, this);
      rtcSetGeometryIntersectFunction(geom, shape_intersect);
      rtcSetGeometryIntersectFilterFunction(geom, filter_hits);
      rtcCommitGeometry(geom);
      shape_geom_ = rtcAttachGeometry(scene_, geom);
      rtcReleaseGeometry(geom);
    }
    rtcCommitScene(scene_);
    if (rtcGetDeviceError(device_) != RTC_ERROR_NONE || !error_.empty()) fail_build();
  }

  ~EmbreeEngine() override {
    if (scene_) rtcReleaseScene(scene_);
    if (device_) rtcReleaseDevice(device_);
  }

  void process(const TileJob& job, TileGrid& out, TileCounters& counters,
               const CancelToken* cancel) const override {
    HitContext ctx;
    rtcInitIntersectContext(&ctx.rtc);
    ctx.engine = this;
    ctx.out = &out;
    ctx.prims = job.primitives;
    if (target_ == Target::kFoam) {
      cast_foam(job, ctx, counters, cancel);
    } else if (short_rays_) {
      cast_short(job, ctx, counters, cancel);
    } else {
      ctx.rtc.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
      std::vector<std::array<double, 6>> bounds(job.primitives.size());
      for (size_t i = 0; i < bounds.size(); ++i)
        primitive_bounds(g_, job.primitives[i], &bounds[i][0], &bounds[i][3]);
      for (const LineFamily& f : families_) cast_long(job, f, bounds, ctx, counters, cancel);
    }
    counters.hits += ctx.hits;
  }

  const LatticeGeometry& geometry() const { return g_; }
  bool float_geom(unsigned id) const { return id < float_geoms_.size() && float_geoms_[id]; }

  // A hit on a subdivision surface or a curve tube: Embree's float t is all there is, so a hit
  // within near_tie_ of a piece end marks both pieces (conservative: the guarantee holds, one
  // voxel may be extra).
  void record_float(HitContext& ctx, int lane, float t) const {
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
  unsigned shape_geom() const { return shape_geom_; }

  // The double-precision line of a lane: origin O (at the ray's t = 0) and direction D, lattice
  // space.
  void lane_line(const HitContext& ctx, int lane, double O[3], double D[3]) const {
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

  // A crossing of an analytic or user primitive, in double (see HitContext::shape_w).
  void record_shape(HitContext& ctx, int lane) const {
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

  // Called by the filter for every hit at lattice coordinate w along the family's axis.
  void record(HitContext& ctx, int lane, double w, unsigned geom, unsigned prim,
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

 private:
  // A subdivision surface or a curve tube as native Embree geometry (lattice space, float).
  void add_embree_only(const LatticeEmbreeOnly& e) {
    RTCGeometry geom = nullptr;
    auto buffer = [&](RTCBufferType type, unsigned slot, RTCFormat format, size_t stride,
                      size_t count, const void* data) {
      if (count == 0) return;
      void* p = rtcSetNewGeometryBuffer(geom, type, slot, format, stride, count);
      if (!p) {
        rtcReleaseGeometry(geom);
        fail_build();
      }
      std::memcpy(p, data, stride * count);
    };
    if (e.subdivision) {
      const SubdivisionMesh& m = *e.subdivision;
      geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_SUBDIVISION);
      buffer(RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, e.points.size() / 3,
             e.points.data());
      buffer(RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT, 4, m.indices.size(), m.indices.data());
      buffer(RTC_BUFFER_TYPE_FACE, 0, RTC_FORMAT_UINT, 4, m.face_sizes.size(), m.face_sizes.data());
      // The tessellation level of each face edge: level_per_voxel per voxel of its length.
      std::vector<float> level(m.indices.size());
      size_t base = 0;
      for (uint32_t n : m.face_sizes) {
        for (uint32_t k = 0; k < n; ++k) {
          const uint32_t a = m.indices[base + k], b = m.indices[base + (k + 1) % n];
          double len = 0;
          for (int c = 0; c < 3; ++c) {
            const double d = double(e.points[3 * a + size_t(c)]) - e.points[3 * b + size_t(c)];
            len += d * d;
          }
          level[base + k] = float(std::clamp(std::sqrt(len) * m.level_per_voxel, 1.0, 256.0));
        }
        base += n;
      }
      buffer(RTC_BUFFER_TYPE_LEVEL, 0, RTC_FORMAT_FLOAT, 4, level.size(), level.data());
      buffer(RTC_BUFFER_TYPE_EDGE_CREASE_INDEX, 0, RTC_FORMAT_UINT2, 8, m.crease_edges.size() / 2,
             m.crease_edges.data());
      buffer(RTC_BUFFER_TYPE_EDGE_CREASE_WEIGHT, 0, RTC_FORMAT_FLOAT, 4, m.crease_weights.size(),
             m.crease_weights.data());
      buffer(RTC_BUFFER_TYPE_VERTEX_CREASE_INDEX, 0, RTC_FORMAT_UINT, 4, m.crease_vertices.size(),
             m.crease_vertices.data());
      buffer(RTC_BUFFER_TYPE_VERTEX_CREASE_WEIGHT, 0, RTC_FORMAT_FLOAT, 4,
             m.vertex_crease_weights.size(), m.vertex_crease_weights.data());
      const RTCSubdivisionMode modes[] = {
          RTC_SUBDIVISION_MODE_NO_BOUNDARY, RTC_SUBDIVISION_MODE_SMOOTH_BOUNDARY,
          RTC_SUBDIVISION_MODE_PIN_CORNERS, RTC_SUBDIVISION_MODE_PIN_BOUNDARY,
          RTC_SUBDIVISION_MODE_PIN_ALL};
      rtcSetGeometrySubdivisionMode(geom, 0, modes[int(m.boundary)]);
    } else {
      const Curves& c = *e.curves;
      const RTCGeometryType round[] = {
          RTC_GEOMETRY_TYPE_ROUND_LINEAR_CURVE, RTC_GEOMETRY_TYPE_ROUND_BEZIER_CURVE,
          RTC_GEOMETRY_TYPE_ROUND_BSPLINE_CURVE, RTC_GEOMETRY_TYPE_ROUND_CATMULL_ROM_CURVE,
          RTC_GEOMETRY_TYPE_ROUND_HERMITE_CURVE};
      // Ribbons (validated: Bezier, B-spline or Catmull-Rom).
      const RTCGeometryType ribbon[] = {RTC_GEOMETRY_TYPE_ROUND_LINEAR_CURVE,
                                        RTC_GEOMETRY_TYPE_NORMAL_ORIENTED_BEZIER_CURVE,
                                        RTC_GEOMETRY_TYPE_NORMAL_ORIENTED_BSPLINE_CURVE,
                                        RTC_GEOMETRY_TYPE_NORMAL_ORIENTED_CATMULL_ROM_CURVE,
                                        RTC_GEOMETRY_TYPE_NORMAL_ORIENTED_HERMITE_CURVE};
      const bool flat = c.shape == Curves::Shape::kRibbon;
      geom = rtcNewGeometry(device_, flat ? ribbon[int(c.basis)] : round[int(c.basis)]);
      if (flat)  // a direction: the lattice transform scales it uniformly, so it stays valid
        buffer(RTC_BUFFER_TYPE_NORMAL, 0, RTC_FORMAT_FLOAT3, 12, c.normals.size() / 3,
               c.normals.data());
      buffer(RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, 16, e.points.size() / 4,
             e.points.data());
      buffer(RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT, 4, c.segments.size(), c.segments.data());
      buffer(RTC_BUFFER_TYPE_TANGENT, 0, RTC_FORMAT_FLOAT4, 16, e.tangents.size() / 4,
             e.tangents.data());
    }
    rtcSetGeometryIntersectFilterFunction(geom, filter_hits);
    rtcCommitGeometry(geom);
    const unsigned id = rtcAttachGeometry(scene_, geom);
    rtcReleaseGeometry(geom);
    if (float_geoms_.size() <= id) float_geoms_.resize(id + 1, false);
    float_geoms_[id] = true;
  }

  [[noreturn]] void fail_build() {
    const bool oom =
        budget_.remaining.load() < 0 || rtcGetDeviceError(device_) == RTC_ERROR_OUT_OF_MEMORY;
    const std::string msg = error_.empty() ? std::string("Embree could not build the BVH") : error_;
    if (scene_) rtcReleaseScene(scene_);
    rtcReleaseDevice(device_);
    scene_ = nullptr;
    device_ = nullptr;
    if (oom || msg.find("out of memory") != std::string::npos)
      throw Error(StatusCode::kResourceExhausted,
                  "memory_budget: the BVH does not fit (" + msg + ")");
    throw Error(StatusCode::kInternal, msg);
  }

  // The triangles of primitive p (a quad is split as Embree splits it: (v0,v1,v3), (v2,v3,v1)).
  int primitive_triangles(uint32_t p, uint32_t tri[2][3]) const {
    return detail::primitive_triangles(g_, p, tri);
  }

  // Settles a hit within near_tie_ of a piece end, or near its primitive's boundary, on the exact
  // (double) lattice geometry.
  PieceRange exact_pieces(const HitContext& ctx, int lane, unsigned geom, unsigned prim,
                          double w_float) const {
    const LineFamily& f = *ctx.family;
    double P[3], D[3];
    f.point(ctx.ia[lane], ctx.ib[lane], ctx.W0, P);
    f.direction(D);
    const uint32_t p = geom == tri_geom_ ? prim : uint32_t(g_.triangle_count()) + prim;
    uint32_t tri[2][3];
    const int ntri = primitive_triangles(p, tri);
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
    return owners_near(ctx.prims, P, D, ctx.W0, H);
  }

  // The pieces that the primitives around point H (of the line P + s*D) give the line under the
  // perturbation: each primitive the shifted line crosses owns its crossing.
  PieceRange owners_near(std::span<const uint32_t> prims, const double P[3], const double D[3],
                         int64_t W0, const double H[3]) const {
    const double sH = ((H[0] - P[0]) * D[0] + (H[1] - P[1]) * D[1] + (H[2] - P[2]) * D[2]) /
                      (D[0] * D[0] + D[1] * D[1] + D[2] * D[2]);
    PieceRange out{0, -1};
    for (uint32_t q : prims) {
      if (!g_.is_mesh(q)) break;  // shapes and curves come after the meshes' primitives
      double lo[3], hi[3];
      primitive_bounds(g_, q, lo, hi);
      bool near = true;
      for (int i = 0; i < 3; ++i) {
        const double slack = 1e-7 * (1 + std::fabs(H[i]));
        near = near && H[i] >= lo[i] - slack && H[i] <= hi[i] + slack;
      }
      if (!near) continue;
      uint32_t qt[2][3];
      const int nq = primitive_triangles(q, qt);
      for (int t = 0; t < nq; ++t) {
        const auto qa = g_.vertex(qt[t][0]), qb = g_.vertex(qt[t][1]), qc = g_.vertex(qt[t][2]);
        if (!perturbed_line_meets_triangle(P, D, qa.data(), qb.data(), qc.data())) continue;
        // Only the crossing at H: another crossing of the same line is its own contact.
        double st, nt[3];
        if (line_triangle(P, D, qa.data(), qb.data(), qc.data(), st, nt) == Hit::kParallel)
          continue;
        if (std::fabs(st - sH) > 1e-6 * (1 + std::fabs(sH))) continue;
        out = merge(out, owner_pieces(qa.data(), qb.data(), qc.data(), P, D, W0));
      }
    }
    return out;
  }

  struct LineRange {
    int64_t first = 0;  // first line coordinate
    int64_t count = 0;  // number of lines (spaced by stride)
  };

  // A line exactly through a mesh vertex or along no more than a point of a mesh edge: the float
  // tracer may report none of the triangles there (Embree breaks such ties its own way, and a
  // neighbour may be missing: an open boundary, or a face parallel to the ray). Every place where
  // one of the tile's lines of family f passes exactly (or within rounding) through a primitive's
  // vertex or edge is settled here directly by the perturbed owner test, which is exact and
  // idempotent: a candidate that is not a real contact only re-marks the true owners' voxels.
  void contacts_on_lines(const TileJob& job, const LineFamily& f, const LineRange& ra,
                         const LineRange& rb, TileGrid& out) const {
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
      mark_pieces(out, f, ia, ib, W0, owners_near(job.primitives, P, D, W0, H));
    };
    auto near_int = [](double x, int64_t& i) {
      const double r = std::nearbyint(x);
      i = int64_t(r);
      return std::fabs(x - r) <= 1e-9 * (1 + std::fabs(x));
    };
    for (uint32_t p : job.primitives) {
      if (!g_.is_mesh(p)) break;  // shapes and curves come after the meshes' primitives
      uint32_t tri[2][3];
      const int nt = primitive_triangles(p, tri);
      for (int t = 0; t < nt; ++t)
        for (int e = 0; e < 3; ++e) {
          const auto v0 = g_.vertex(tri[t][e]), v1 = g_.vertex(tri[t][(e + 1) % 3]);
          if (std::max(v0[f.w], v1[f.w]) < wlo || std::min(v0[f.w], v1[f.w]) > whi) continue;
          double q0[2], q1[2];
          project(v0, q0);
          project(v1, q1);
          int64_t ia, ib;
          if (near_int(q0[0] - offa, ia) && near_int(q0[1] - offb, ib)) settle(ia, ib, v0.data());
          const double dx = q1[0] - q0[0], dy = q1[1] - q0[1];
          if (dx == 0 && dy == 0) continue;  // edge along the lines: no single contact point
          // Walk the lattice of lines along the edge's longer projected axis.
          const bool along_a = std::fabs(dx) >= std::fabs(dy);
          const double lo = std::min(along_a ? q0[0] : q0[1], along_a ? q1[0] : q1[1]);
          const double hi = std::max(along_a ? q0[0] : q0[1], along_a ? q1[0] : q1[1]);
          const double off_major = along_a ? offa : offb, off_minor = along_a ? offb : offa;
          const int64_t first = int64_t(std::ceil(lo - off_major - 1e-9 * (1 + std::fabs(lo))));
          const int64_t last = int64_t(std::floor(hi - off_major + 1e-9 * (1 + std::fabs(hi))));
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
  }

  // The piece(s) of the crossing of line P + s*D (P on the plane w = W0) with triangle
  // (a, b, c), which owns it: floor of its position, decided exactly next to a piece end, and
  // an exact tie by the perturbation rule.
  static PieceRange owner_pieces(const double a[3], const double b[3], const double c[3],
                                 const double P[3], const double D[3], int64_t W0) {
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

  // Span of t (= w - W0) over which line (ia, ib) of family f is inside the tile's closed box.
  static bool line_span(const LineFamily& f, const TileJob& job, int64_t ia, int64_t ib, double& t0,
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

  static LineRange line_range(const LineFamily& f, const TileJob& job, int axis, int d) {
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

  void cast_long(const TileJob& job, const LineFamily& f,
                 const std::vector<std::array<double, 6>>& bounds, HitContext& ctx,
                 TileCounters& counters, const CancelToken* cancel) const {
    const LineRange ra = line_range(f, job, f.a, f.da), rb = line_range(f, job, f.b, f.db);
    if (ra.count == 0 || rb.count == 0) return;
    const int64_t W0 = job.origin[f.w];
    const double wl_tile = double(W0), wh_tile = double(W0 + job.size[f.w]);
    // Footprint: the lines whose path meets some primitive's bounds inside the tile.
    std::vector<uint8_t> active(size_t(ra.count * rb.count), 0);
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
        i0 = std::max<int64_t>(0, int64_t(std::ceil((std::ceil(cl) - double(r.first)) / f.stride)));
        i1 = std::min<int64_t>(r.count - 1,
                               int64_t(std::floor((std::floor(ch) - double(r.first)) / f.stride)));
        return i0 <= i1;
      };
      int64_t a0, a1, b0, b1;
      if (!range(f.a, f.da, ra, a0, a1) || !range(f.b, f.db, rb, b0, b1)) continue;
      for (int64_t ib = b0; ib <= b1; ++ib)
        std::memset(&active[size_t(ib * ra.count + a0)], 1, size_t(a1 - a0 + 1));
      any = true;
    }
    if (!any) return;
    contacts_on_lines(job, f, ra, rb, *ctx.out);
    ctx.family = &f;
    ctx.W0 = W0;
    ctx.short_rays = false;
    ctx.axis_lane = f.through_centres() && !f.four;
    alignas(64) RTCRayHit16 rh;
    alignas(64) int valid[kPacket];
    for (int64_t by = 0; by < rb.count; by += 4) {
      if (cancel) cancel->check();
      for (int64_t bx = 0; bx < ra.count; bx += 4) {
        int lanes = 0;
        for (int l = 0; l < kPacket; ++l) {
          const int64_t x = bx + (l & 3), y = by + (l >> 2);
          valid[l] = 0;
          if (x >= ra.count || y >= rb.count || !active[size_t(y * ra.count + x)]) continue;
          const int64_t ia = ra.first + x * f.stride, ib = rb.first + y * f.stride;
          double t0 = 0, t1 = job.size[f.w];
          if ((f.da | f.db) != 0 && !line_span(f, job, ia, ib, t0, t1)) continue;
          set_lane(rh, ctx, l, f, ia, ib, W0, t0 - kRayMargin, t1 - t0 + 2 * kRayMargin);
          valid[l] = -1;
          ++lanes;
        }
        if (!lanes) continue;
        counters.rays += uint64_t(lanes);
        rtcIntersect16(valid, scene_, &ctx.rtc, &rh);
      }
    }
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

  // The tile's candidate voxels for short rays: those whose box meets a primitive's plane slab
  // and bounds (a superset of every voxel the surface passes through).
  TileBricks candidates(const TileJob& job) const {
    TileGrid grid;
    grid.reset(job);
    for (uint32_t p : job.primitives) mark_candidates(p, grid);
    return grid.extract();
  }

  // The paper's literal test: for every candidate voxel (its box meets a primitive's plane slab
  // and bounds), each of its own target segments is cast as a short ray.
  void cast_short(const TileJob& job, HitContext& ctx, TileCounters& counters,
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
      lanes = 0;
    };
    auto add_ray = [&](const LineFamily& f, int64_t ia, int64_t ib, int64_t W0, int64_t k,
                       const int64_t voxel[3]) {
      if (lane_family != &f) flush();
      lane_family = &f;
      ctx.W0 = W0;
      const int l = lanes++;
      set_lane(rh, ctx, l, f, ia, ib, W0, double(k - W0) - kRayMargin, 1 + 2 * kRayMargin);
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

  // --- foam ---------------------------------------------------------------------------------
  // Whether the segment of the lane meets the hit primitive, settled on the exact geometry: the
  // crossing's parameter along the segment, inclusive at both ends (a hit exactly at the shared
  // face point is kept on both sides: conservative).
  bool foam_segment_hit(const HitContext& ctx, int lane, unsigned geom, unsigned prim) const {
    const uint32_t p = geom == tri_geom_ ? prim : uint32_t(g_.triangle_count()) + prim;
    uint32_t tri[2][3];
    const int ntri = primitive_triangles(p, tri);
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

  void cast_foam(const TileJob& job, HitContext& ctx, TileCounters& counters,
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
          set_ray(rh, l, o, d, 1 + 2 * kFoamExtend);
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

  void mark_candidates(uint32_t p, TileGrid& cand) const {
    if (g_.is_embree_only(p)) {  // every voxel of its bounds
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
    if (g_.is_shape(p)) {
      for_each_voxel_near_shape(g_, g_.shape(p), cand.origin(), cand.size(),
                                [&](int64_t x, int64_t y, int64_t z) { cand.mark(x, y, z); });
      return;
    }
    uint32_t tri[2][3];
    const int ntri = primitive_triangles(p, tri);
    for (int t = 0; t < ntri; ++t)
      for_each_voxel_near_triangle(g_, tri[t], cand.origin(), cand.size(),
                                   [&](int64_t x, int64_t y, int64_t z) { cand.mark(x, y, z); });
  }

  const LatticeGeometry& g_;
  const double near_tie_ = near_tie_window(g_.max_coordinate);
  std::vector<LineFamily> families_;
  bool short_rays_;
  Target target_;
  FoamPoints foam_;
  DeviceBudget budget_;
  std::string error_;
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
  unsigned tri_geom_ = RTC_INVALID_GEOMETRY_ID;
  unsigned shape_geom_ = RTC_INVALID_GEOMETRY_ID;
  std::vector<bool> float_geoms_;  // by geometry id: subdivision surfaces and curve tubes
};

void shape_bounds(const RTCBoundsFunctionArguments* args) {
  const auto* engine = static_cast<const EmbreeEngine*>(args->geometryUserPtr);
  const LatticeShape& s = engine->geometry().shapes[args->primID];
  // Float bounds that contain the double ones.
  auto down = [](double v) { return std::nextafter(float(v), -std::numeric_limits<float>::max()); };
  auto up = [](double v) { return std::nextafter(float(v), std::numeric_limits<float>::max()); };
  args->bounds_o->lower_x = down(s.lo[0]);
  args->bounds_o->lower_y = down(s.lo[1]);
  args->bounds_o->lower_z = down(s.lo[2]);
  args->bounds_o->upper_x = up(s.hi[0]);
  args->bounds_o->upper_y = up(s.hi[1]);
  args->bounds_o->upper_z = up(s.hi[2]);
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

void filter_hits(const RTCFilterFunctionNArguments* args) {
  auto* ctx = reinterpret_cast<HitContext*>(args->context);
  const unsigned N = args->N;
  for (unsigned i = 0; i < N; ++i) {
    if (args->valid[i] == 0) continue;
    args->valid[i] = 0;  // reject, so that traversal goes on and delivers every hit
    const unsigned lane = RTCRayN_id(args->ray, N, i);
    const unsigned geom = RTCHitN_geomID(args->hit, N, i);
    if (geom == ctx->engine->shape_geom()) {
      ctx->engine->record_shape(*ctx, int(lane));
      continue;
    }
    if (ctx->engine->float_geom(geom)) {
      ctx->engine->record_float(*ctx, int(lane), RTCRayN_tfar(args->ray, N, i));
      continue;
    }
    const double w = ctx->wstart[lane] + double(RTCRayN_tfar(args->ray, N, i));
    // Near the primitive's boundary (a mesh edge or vertex, or a quad's diagonal) the
    // perturbation decides which primitive the line crosses: settle it exactly.
    const float u = RTCHitN_u(args->hit, N, i), v = RTCHitN_v(args->hit, N, i);
    constexpr float kEdge = 1e-4f;
    const bool boundary = std::min({u, v, 1 - u, 1 - v, std::fabs(1 - u - v)}) < kEdge;
    ctx->engine->record(*ctx, int(lane), w, RTCHitN_geomID(args->hit, N, i),
                        RTCHitN_primID(args->hit, N, i), boundary);
  }
}

}  // namespace

std::unique_ptr<TileEngine> make_embree_engine(const LatticeGeometry& g, Target target,
                                               uint64_t foam_seed, RayMode rays,
                                               uint64_t memory_budget) {
  return std::make_unique<EmbreeEngine>(g, target, foam_seed, rays, memory_budget);
}

}  // namespace topovox::detail
