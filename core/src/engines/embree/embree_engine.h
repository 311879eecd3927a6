// The Embree engine: each target's segments are cast as rays along lattice lines (long rays
// through a tile, or the paper's short per-voxel segments), collecting every hit in an
// intersection filter and marking the voxels that own the hit piece. The engine's work is split
// three ways: building the Embree scene (scene_build.cpp), settling each hit on the exact geometry
// (tie_settlement.cpp), and casting the rays of a tile (casting.cpp).
#pragma once

#include <embree3/rtcore.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "engines/embree/near_index.h"
#include "engines/engine.h"
#include "exact/foam_points.h"
#include "exact/lattice_lines.h"
#include "exact/ties.h"

namespace topovox::detail::embree {

inline constexpr int kPacket = 16;
inline constexpr double kRayMargin = 0.25;  // rays start/end this far outside their span (ties)
// Foam rays reach this far past both ends of their segment; the filter decides.
inline constexpr double kFoamExtend = 1e-3;

// Float hits this close to a piece end are settled on the exact (double) geometry. It grows with
// the coordinates: the BVH's float vertices are off by up to half an ulp of their magnitude.
inline double near_tie_window(double max_coordinate) {
  return std::max(1e-3, 8.0 * std::ldexp(max_coordinate + 1.0, -24));
}

class EmbreeEngine;

class TileScene;

// Per-packet state the intersection filter reads, behind the Embree context.
struct HitContext {
  RTCIntersectContext rtc;
  const EmbreeEngine* engine = nullptr;
  const LineFamily* family = nullptr;
  TileGrid* out = nullptr;
  NearIndex* near = nullptr;  // the tile's primitives, bucketed for the tie settlement's queries
  RTCScene scene = nullptr;   // what the rays are cast into
  const TileScene* tile_scene = nullptr;  // when that is the tile's own BVH: its primitive ids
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
  // Cancellation inside a packet: the callbacks cannot throw through Embree, so they poll the
  // token every few hundred hits, stop working once it fires (accepting hits, so that the rays
  // end), and the caster throws after the packet.
  const CancelToken* cancel = nullptr;
  bool stopped = false;
  uint64_t next_poll = 0;  // `hits` grows by a packet's lanes at a time: a threshold, not a mask
  bool poll() {
    if (cancel && !stopped && hits >= next_poll) {
      next_poll = hits + 256;
      stopped = cancel->stop_requested();
    }
    return stopped;
  }
};

// The first error Embree reported on the device (tiles build BVHs concurrently).
struct DeviceErrors {
  mutable std::mutex mutex;
  std::string first;
  std::string message() const {
    const std::lock_guard<std::mutex> lock(mutex);
    return first;
  }
};

// The distinct vertices (lattice space, double) and edges of a tile's mesh primitives (a quad's two
// triangles), each once however many of the tile's triangles share it: gathered once per tile for
// the contact search of every line family. One per thread, reused from tile to tile.
struct TileEdges {
  std::vector<std::array<double, 3>> vertices;
  std::vector<std::array<uint32_t, 2>> edges;  // positions in `vertices`
  // Open-addressing tables of the gather (0: an empty slot): vertex id + 1 with its position,
  // and an edge's two positions (smaller first) + 1 as one key.
  std::vector<uint32_t> vertex_keys, vertex_positions;
  std::vector<uint64_t> edge_keys;
};

// What the BVH build may still allocate (Embree's memory monitor draws on it).
struct DeviceBudget {
  std::atomic<int64_t> remaining{0};
};

// The lines of a family that can cross a tile along one axis.
struct LineRange {
  int64_t first = 0;  // first line coordinate
  int64_t count = 0;  // number of lines (spaced by stride)
};

// The Embree callbacks (casting.cpp, scene_build.cpp).
void filter_hits(const RTCFilterFunctionNArguments* args);
void shape_bounds(const RTCBoundsFunctionArguments* args);
void shape_intersect(const RTCIntersectFunctionNArguments* args);

// A tile's own BVH of its triangles and quads (scene_build.cpp); Embree's primitive ids in it
// are positions in the tile's primitive list.
class TileScene {
 public:
  // Builds the BVH of the job's meshes, stopping when `cancel` (may be null) fires (its error).
  TileScene(const EmbreeEngine& engine, const TileJob& job, const CancelToken* cancel);
  ~TileScene();
  TileScene(const TileScene&) = delete;
  TileScene& operator=(const TileScene&) = delete;
  RTCScene scene() const { return scene_; }
  // The mesh primitive of a hit on the tile's geometry `slot` (0: triangles, 1: quads).
  uint32_t primitive(int slot, unsigned prim) const { return prims_[first_[slot] + prim]; }

 private:
  RTCScene scene_ = nullptr;
  const uint32_t* prims_ = nullptr;
  size_t first_[2] = {0, 0};

  [[noreturn]] void fail(const EmbreeEngine& engine, const CancelToken* cancel);
};

class EmbreeEngine final : public TileEngine {
 public:
  // Builds the BVH of every primitive of `g` within `budget` bytes (kResourceExhausted, through
  // Embree's memory monitor), stopping when `cancel` (may be null) fires (its error, through
  // Embree's build progress monitor).
  EmbreeEngine(const LatticeGeometry& g, Target target, uint64_t foam_seed, RayMode rays,
               uint64_t budget, const CancelToken* cancel);
  ~EmbreeEngine() override;

  void process(const TileJob& job, TileGrid& out, TileCounters& counters,
               const CancelToken* cancel) const override;
  uint64_t bytes() const override;

  const LatticeGeometry& geometry() const { return g_; }
  bool float_geom(unsigned id) const { return id < float_geoms_.size() && float_geoms_[id]; }
  // Triangles and quads are attached first: their geometry ids are those below mesh_geoms_.
  bool mesh_geom(unsigned id) const { return id < mesh_geoms_; }
  unsigned shape_geom() const { return shape_geom_; }
  unsigned triangle_geom() const { return tri_geom_; }
  unsigned quad_geom() const { return quad_geom_; }
  RTCDevice device() const { return device_; }
  RTCBuffer vertices() const { return vertices_; }
  // A tile's BVH could not be built: kResourceExhausted (the budget) or kInternal.
  [[noreturn]] void fail_tile() const;

  // --- hits, as the filter delivers them (tie_settlement.cpp) ------------------------------------

  // A hit on a subdivision surface or a curve tube: Embree's float t is all there is, so a hit
  // within near_tie_ of a piece end marks both pieces (conservative: the guarantee holds, one
  // voxel may be extra).
  void record_float(HitContext& ctx, int lane, float t) const;

  // A crossing of an analytic or user primitive, in double (see HitContext::shape_w).
  void record_shape(HitContext& ctx, int lane) const;

  // Called by the filter for every mesh hit at lattice coordinate w along the family's axis.
  // The common case inline: a long ray along an axis through voxel centres (crosshair), the hit
  // well inside its primitive and its piece, marks the one voxel of its piece.
  void record(HitContext& ctx, int lane, double w, unsigned geom, unsigned prim,
              bool boundary) const {
    if (ctx.axis_lane && !boundary) {
      const int64_t kf = fast_floor(w);
      const double frac = w - double(kf);
      if (frac > near_tie_ && frac < 1 - near_tie_) {
        ++ctx.hits;
        int64_t v[3] = {ctx.va[lane][0], ctx.va[lane][1], ctx.va[lane][2]};
        v[ctx.family->w] = kf;
        ctx.out->mark(v[0], v[1], v[2]);
        return;
      }
    }
    record_settled(ctx, lane, w, geom, prim, boundary);
  }
  // Every other mesh hit (tie_settlement.cpp).
  void record_settled(HitContext& ctx, int lane, double w, unsigned geom, unsigned prim,
                      bool boundary) const;

  // The double-precision line of a lane: origin O (at the ray's t = 0) and direction D, lattice
  // space.
  void lane_line(const HitContext& ctx, int lane, double O[3], double D[3]) const;

 private:
  // --- the scene (scene_build.cpp) ------------------------------------------------------------

  void new_device(uint64_t budget, const CancelToken* cancel);
  // Triangles or quads: one Embree geometry sharing the lattice's float vertices.
  void add_mesh(RTCGeometryType type, const std::vector<uint32_t>& indices, int per_primitive,
                RTCFormat format);
  // Analytic and user primitives as one Embree user geometry.
  void add_shapes();
  // A subdivision surface or a curve tube as native Embree geometry (lattice space, float).
  void add_embree_only(const LatticeEmbreeOnly& e);
  RTCGeometry new_subdivision(const LatticeEmbreeOnly& e);
  RTCGeometry new_tube(const LatticeEmbreeOnly& e);
  // A new buffer of `count` items of `stride` bytes holding `data` (nothing when count is 0).
  void fill_buffer(RTCGeometry geom, RTCBufferType type, unsigned slot, RTCFormat format,
                   size_t stride, size_t count, const void* data);
  [[noreturn]] void fail_build();

  // The mesh primitive of an Embree hit (geometry and primitive ids).
  uint32_t mesh_primitive(const HitContext& ctx, unsigned geom, unsigned prim) const;

  // --- settling hits (tie_settlement.cpp) -------------------------------------------------------

  // Settles a hit within near_tie_ of a piece end, or near its primitive's boundary, on the exact
  // (double) lattice geometry.
  PieceRange exact_pieces(const HitContext& ctx, int lane, unsigned geom, unsigned prim,
                          double w_float) const;

  // The pieces that the primitives around point H (of the line P + s*D) give the line under the
  // perturbation: each primitive the shifted line crosses owns its crossing.
  // Polls `cancel` (may be null) every few hundred candidates: once it fires, returns what it has.
  PieceRange owners_near(NearIndex& near, const double P[3], const double D[3], int64_t W0,
                         const double H[3], const CancelToken* cancel) const;
  // owners_near's test: a primitive is near H within kNearSlack * (1 + |H|) per axis; NearIndex
  // grows bounds by twice that at the largest coordinate, so it covers the test everywhere.
  static constexpr double kNearSlack = 1e-7;
  double near_index_slack() const { return 2 * kNearSlack * (1 + g_.max_coordinate); }

  // A line exactly through a mesh vertex or along no more than a point of a mesh edge: the float
  // tracer may report none of the triangles there (Embree breaks such ties its own way, and a
  // neighbour may be missing: an open boundary, or a face parallel to the ray). Every place where
  // one of the tile's lines of family f passes exactly (or within rounding) through a primitive's
  // vertex or edge is settled here directly by the perturbed owner test, which is exact and
  // idempotent: a candidate that is not a real contact only re-marks the true owners' voxels.
  // Checks `cancel` (may be null) every few hundred primitives.
  void contacts_on_lines(const TileJob& job, const LineFamily& f, const LineRange& ra,
                         const LineRange& rb, const TileEdges& mesh, NearIndex& near, TileGrid& out,
                         const CancelToken* cancel) const;
  // The distinct vertices and edges of the job's mesh primitives.
  void gather_edges(const TileJob& job, TileEdges& out) const;

  // Whether the segment of the lane meets the hit primitive, settled on the exact geometry: the
  // crossing's parameter along the segment, inclusive at both ends (a hit exactly at the shared
  // face point is kept on both sides: conservative).
  bool foam_segment_hit(const HitContext& ctx, int lane, unsigned geom, unsigned prim) const;

  // --- casting (casting.cpp) --------------------------------------------------------------------

  void cast_long(const TileJob& job, const LineFamily& f,
                 const std::vector<std::array<double, 6>>& bounds, const TileEdges& mesh,
                 HitContext& ctx, TileCounters& counters, const CancelToken* cancel) const;

  // The tile's candidate voxels for short rays: those whose box meets a primitive's plane slab
  // and bounds (a superset of every voxel the surface passes through).
  TileBricks candidates(const TileJob& job) const;
  void mark_candidates(uint32_t p, TileGrid& cand) const;

  // The paper's literal test: for every candidate voxel (its box meets a primitive's plane slab
  // and bounds), each of its own target segments is cast as a short ray.
  void cast_short(const TileJob& job, HitContext& ctx, TileCounters& counters,
                  const CancelToken* cancel) const;

  // Foam: each candidate voxel's six seeded segments as short rays.
  void cast_foam(const TileJob& job, HitContext& ctx, TileCounters& counters,
                 const CancelToken* cancel) const;

  const LatticeGeometry& g_;
  const double near_tie_ = near_tie_window(g_.max_coordinate);
  std::vector<LineFamily> families_;
  bool short_rays_;
  Target target_;
  FoamPoints foam_;
  // Mesh-only passes cast with long rays get one BVH per tile (TileScene) instead of one for the
  // whole scene: a tile's rays start their traversal at its own root, and the builds run in
  // parallel with the tiles.
  bool tile_scenes_;
  DeviceBudget budget_;
  int64_t budget_start_ = 0;
  const CancelToken* build_cancel_ = nullptr;
  DeviceErrors error_;
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
  unsigned tri_geom_ = RTC_INVALID_GEOMETRY_ID;
  unsigned quad_geom_ = RTC_INVALID_GEOMETRY_ID;
  RTCBuffer vertices_ = nullptr;  // the lattice's float vertices, shared by every mesh geometry
  unsigned mesh_geoms_ = 0;       // geometry ids 0 .. mesh_geoms_ - 1 are the triangles and quads
  unsigned shape_geom_ = RTC_INVALID_GEOMETRY_ID;
  std::vector<bool> float_geoms_;  // by geometry id: subdivision surfaces and curve tubes
};

}  // namespace topovox::detail::embree
