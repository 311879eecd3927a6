// The nearest mesh triangle of every set voxel of a tile (the surface rule of topovox/attributes.h
// for meshes): brick by brick, float lower bounds for four voxels at once against each of the
// brick's triangles that reach them, then the exact closest point in double only where those
// bounds cannot decide.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "pipeline/tiling.h"
#include "topovox/voxel_set.h"

// The sweep's hot loops are also compiled for x86-64-v3 (AVX2, FMA) where GCC builds for x86-64:
// bin (triangle_bins.cpp) as a function version chosen at load time, the bricks' voxels in groups
// of eight (sweep_eight, 32-byte vectors) chosen per run where the CPU has it; elsewhere, and in
// Clang builds, groups of four on the baseline target. Only bounds are computed there: their
// rounding, contracted or not, is far inside the margins (kFloatMargin, out-of-reach's 1e-6), and
// the exact closest point (nearest(), never inlined into them) stays on the baseline target, so
// the result is the same bits on every machine and at either width. The project compiles with
// -ffp-contract=off (CMakeLists.txt); these bound loops alone take multiply-adds back.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define TOPOVOX_SWEEP_CLONES \
  __attribute__((target_clones("arch=x86-64-v3", "default"), optimize("fp-contract=fast")))
#define TOPOVOX_SWEEP_EIGHT_TARGET \
  __attribute__((target("arch=x86-64-v3"), optimize("fp-contract=fast")))
#define TOPOVOX_SWEEP_EIGHT 1
#else
#define TOPOVOX_SWEEP_CLONES
#define TOPOVOX_SWEEP_EIGHT_TARGET
#define TOPOVOX_SWEEP_EIGHT 0
#endif

namespace topovox::detail {

// The search radius around a voxel centre (lattice units): a set surface voxel always has
// geometry within sqrt(3)/2 of its centre.
constexpr double kNearRadius = 1.0;
// Rejections compare lower bounds against the best distance plus this, so that rounding never
// rejects a primitive that would win: the result does not depend on the order of the candidates.
constexpr double kNearSlack = 1e-9;

using Vec3 = std::array<double, 3>;
inline double dot3(const Vec3& a, const Vec3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
// The float bounds lose this much (lattice units) off every plane and edge distance: far more
// than their rounding (brick-local coordinates below 16, constants rounded from double where
// they matter, i.e. below the radius plus the brick's extent), so a float bound never exceeds the
// exact distance the double closest point gives.
constexpr float kFloatMargin = 1e-3f;
// Floats and int32s, one per voxel of a group of W (GCC and Clang vector extension): four in an
// SSE register, eight in an AVX one (only in code compiled for x86-64-v3).
template <int W>
struct Lanes;
template <>
struct Lanes<4> {
  using Float = float __attribute__((vector_size(16)));
  using Int32 = int32_t __attribute__((vector_size(16)));
};
template <>
struct Lanes<8> {
  using Float = float __attribute__((vector_size(32)));
  using Int32 = int32_t __attribute__((vector_size(32)));
};
using FloatLanes = Lanes<4>::Float;
using Int32Lanes = Lanes<4>::Int32;

// Test-only: whether the sweep may take its eight-voxel path where the CPU has AVX2 (the default);
// false forces the four-voxel path every machine has. Not for concurrent use with running sweeps.
void allow_eight_lane_sweep(bool allowed);
// Whether this build and CPU have the eight-voxel path at all.
bool eight_lane_sweep_available();

// One triangle of a mesh candidate, ready for the distance tests.
struct TriangleCandidate {
  Vec3 a, ab, ac;
  Vec3 unit_normal;  // 0 for a degenerate triangle (no plane or edge rejection)
  // Per edge (a-b, b-c, c-a) its unit outward normal in the plane and offset: a point is at least
  // max(0, edge_normal . p - edge_offset) from the triangle within the plane.
  Vec3 edge_normal[3];
  double edge_offset[3];
  double lo[3], hi[3];
  uint32_t geometry, primitive;
  uint32_t p;
  uint16_t pass;
  uint8_t sub;
};

// The candidate for the triangle a, b, c (lattice space) with its bounds and rejection frame;
// the caller fills in where it came from.
TriangleCandidate triangle_candidate(const Vec3& a, const Vec3& b, const Vec3& c);

// The in-plane dual of t's ab, ac: the weights of b and c at the plane projection of p are
// weights[0] . (p - a) and weights[1] . (p - a) (0 for a degenerate triangle, one without
// unit_normal): a voxel whose projection the bounds put inside the triangle has them as its
// closest point's weights. Computed on demand (only the colour reads it).
struct PlaneDual {
  Vec3 weights[2];
};
PlaneDual plane_dual(const TriangleCandidate& t);

// The nearest triangle candidate of one voxel: ordered by squared distance, then geometry, then
// primitive, then candidate index (the two triangles of a quad share their primitive: the first
// wins a tie, whatever order they are met in).
struct NearestTriangle {
  double d2 = kNearRadius * kNearRadius;
  uint32_t geometry = kNoIndex, primitive = kNoIndex;
  uint32_t candidate = kNoIndex;
  bool projected = false;  // its closest point is the projection onto its plane (the face region)
};

// Where the sweep writes, per slot (the voxel's index in the tile's voxel order, see
// TileAttributes): each array holds one entry per set voxel of the tile.
struct SweepOutput {
  uint32_t* candidate;                       // the nearest triangle's index, or kNoIndex: none
  double* d2 = nullptr;                      // if not null: its exact squared distance
  std::array<double, 3>* weights = nullptr;  // if not null: its closest point's weights
  // With weights: 1 where the nearest triangle's closest point is the centre's projection onto its
  // plane (the face region of a triangle with a plane; always so where the bounds decided the
  // voxel, and then the sweep writes no weights): its weights are plane_dual(t) . (centre - a),
  // affine in the centre, for the caller to compute, whatever decided the voxel (so the colour does
  // not depend on which other triangles the tile gathered); else 0.
  uint8_t* projected = nullptr;
};

// The nearest triangle of every set voxel of `bricks` (tile `tile`) among `triangles`. Without
// distances asked for, most voxels are decided by float bounds alone (no closest point; their
// weights, if asked for, are the plane projection's: see SweepOutput::projected). Keeps its buffers
// from call to call: one per thread.
class TriangleSweep {
 public:
  // `radius` (at most kNearRadius): how far from a centre a triangle may be to give it attributes
  // (surface_search_radius in tile_attributes.h says when less than kNearRadius gives the same).
  void run(const TileJob& tile, const TileBricks& bricks,
           const std::vector<TriangleCandidate>& triangles, const SweepOutput& out,
           double radius = kNearRadius);

 private:
  [[gnu::noinline]] NearestTriangle nearest(const std::vector<TriangleCandidate>& triangles,
                                            const uint32_t* list, uint32_t count,
                                            const int64_t corner[3], int x, int y, int z,
                                            uint32_t decided, float least_lower, int lane,
                                            int width, bool culled, uint64_t reaching,
                                            std::array<double, 3>& weights) const;
  void bin(const TileJob& tile, const TileBricks& bricks,
           const std::vector<TriangleCandidate>& triangles);
  struct PairFrame;
  // Voxels first .. first + W - 1 of the brick (brick_voxels) against the brick's `count`
  // triangles `list` with their `frames` (only those reaching them if `culled`): per voxel (lane)
  // the least upper bound and its triangle (its candidate index, list's entry), and the two least
  // lower bounds; each triangle's lower bounds into lower_ (W floats per triangle).
  template <int W>
  struct GroupBounds {
    typename Lanes<W>::Float upper, lower1, lower2;
    typename Lanes<W>::Int32 upper_at;
    uint64_t reaching;  // the triangles that reach any of the W (when culled)
  };
  template <int W>
  GroupBounds<W> group_bounds(const uint32_t* list, const PairFrame* frames, uint32_t count,
                              bool culled, uint32_t first);
  // The bricks' voxels in groups of W (after bin and the slopes).
  template <int W>
  void sweep(const TileBricks& bricks, const std::vector<TriangleCandidate>& triangles,
             const SweepOutput& out);
  // sweep<8>, compiled for x86-64-v3 (only in GCC builds for x86-64).
  TOPOVOX_SWEEP_EIGHT_TARGET void sweep_eight(const TileBricks& bricks,
                                              const std::vector<TriangleCandidate>& triangles,
                                              const SweepOutput& out);
  // reach_at_ for a brick's `count` (at most 64) triangles (their frames).
  void reach_masks(const PairFrame* frames, uint32_t count);
  // The brick's set voxels into local_, padded to a multiple of `group` (4 or 8), and if `culled`
  // per group the triangles reaching any of its voxels into group_reaching_; returns how many.
  uint32_t brick_voxels(const Brick& brick, bool culled, uint32_t group);

  double radius_ = kNearRadius;                                  // this run's
  float decisive_ = 0.9f;                                        // kDecisiveReach for it
  double none_beyond_ = kNearRadius * kNearRadius + kNearSlack;  // a lower bound beyond: none
  std::vector<int32_t> brick_of_cell_;  // dense brick coordinate -> index into the tile's bricks
  // Per (brick, triangle) pair within reach the float offsets of the triangle's plane and edges at
  // the brick's first corner (see slopes_), computed with the reach test, and per axis the
  // brick-local coordinates its reach holds (bit c: c); sorted with the pairs into brick_frames_.
  struct PairFrame {
    std::array<float, 4> offsets;
    std::array<uint8_t, 4> reach;
  };
  struct Pair {
    uint32_t brick, triangle;
    PairFrame frame;
  };
  std::vector<Pair> pairs_;
  std::vector<PairFrame> brick_frames_;
  std::vector<uint32_t> brick_begin_;  // per brick: its first triangle in brick_triangles_
  std::vector<uint32_t> brick_next_;   // the counting sort's cursor per brick
  std::vector<uint32_t> brick_triangles_;
  // Per triangle its voxel range (global voxel indices): the voxels whose centre is within the
  // radius of its bounds, the only ones it may give attributes to.
  std::vector<std::array<int64_t, 6>> reach_;
  // The float frames of the distance bounds (every value in all four lanes): per triangle of the
  // tile its slopes (the plane, then the three edges, each x, y, z; then the greatest edge value at
  // which its upper bound is the plane's: far below any for a degenerate plane or edge), per
  // triangle of a brick its offsets (the plane and the edges at the brick's first corner; four
  // lanes only, eight broadcast them from brick_frames_).
  std::vector<FloatLanes> slopes_;
  std::vector<FloatLanes> offsets_;
  // Per triangle of the brick its lower bounds on the squared distance to the centres of the
  // group's W voxels (W floats each).
  std::vector<float> lower_;
  // The brick's set voxels in slot order, padded to a multiple of the group (four or eight) with
  // repeats of the last: local coordinates (z << 6 | y << 3 | x); per group of them (culled bricks)
  // the triangles reaching any.
  static constexpr size_t kPaddedVoxels = kBrickSize * kBrickSize * kBrickSize + 8;
  std::array<uint16_t, kPaddedVoxels> local_;
  std::array<uint64_t, kPaddedVoxels / 4> group_reaching_;
  // Per axis and brick-local coordinate c, bit k: whether the reach of the brick's triangle k
  // holds c.
  std::array<std::array<uint64_t, kBrickSize>, 3> reach_at_;
};

}  // namespace topovox::detail
