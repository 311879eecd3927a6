// Shared internals of the two engines: lattice-space geometry, triangle binning into tiles, the
// dense per-tile bitmask, and the tie rule of the infinitesimal perturbation (paper section 3.2).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "topovox/voxelize.h"

namespace topovox::detail {

// Every input mesh moved into lattice space (voxel (i,j,k) = [i,i+1]^3). `exact` holds the lattice
// coordinates in double, computed as Grid::lattice_from_world does (so verify sees the same
// geometry): every decision is made on them. `positions` rounds them to float for the BVH, which
// only finds hits; hits near a piece end are settled on `exact`. Quads stay quads for Embree.
struct LatticeGeometry {
  std::vector<double> exact;        // xyz per vertex, lattice space
  std::vector<float> positions;     // the same, rounded to float (Embree's vertex buffer)
  double max_coordinate = 0;        // largest |lattice coordinate| of any vertex
  std::vector<uint32_t> triangles;  // 3 per triangle
  std::vector<uint32_t> quads;      // 4 per quad
  size_t triangle_count() const { return triangles.size() / 3; }
  size_t quad_count() const { return quads.size() / 4; }
  size_t primitive_count() const { return triangle_count() + quad_count(); }
  // Primitive p: triangles first, then quads.
  std::array<double, 3> vertex(uint32_t v) const {
    return {exact[3 * v], exact[3 * v + 1], exact[3 * v + 2]};
  }
};

LatticeGeometry to_lattice(const std::vector<Mesh>& meshes, const Grid& grid);

// Closed lattice bounds of primitive p.
inline void primitive_bounds(const LatticeGeometry& g, uint32_t p, double lo[3], double hi[3]) {
  const bool tri = p < g.triangle_count();
  const uint32_t* idx =
      tri ? &g.triangles[3 * size_t(p)] : &g.quads[4 * (size_t(p) - g.triangle_count())];
  const int n = tri ? 3 : 4;
  for (int a = 0; a < 3; ++a) lo[a] = hi[a] = g.exact[3 * size_t(idx[0]) + a];
  for (int c = 1; c < n; ++c)
    for (int a = 0; a < 3; ++a) {
      const double v = g.exact[3 * size_t(idx[c]) + a];
      lo[a] = v < lo[a] ? v : lo[a];
      hi[a] = v > hi[a] ? v : hi[a];
    }
}

struct TileJob {
  std::array<int32_t, 3> coord{};        // tile index
  std::array<int64_t, 3> origin{};       // first voxel of the tile
  std::array<int32_t, 3> size{};         // voxels of the tile inside the grid (<= tile_size)
  std::span<const uint32_t> primitives;  // primitives whose bounds meet the tile (+ epsilon)
};

// Primitives binned into the tiles their bounds meet, tiles in deterministic z-y-x order.
struct TileBins {
  std::vector<std::array<int32_t, 3>> tiles;
  std::vector<uint64_t> offsets;  // tiles.size() + 1 entries into prims
  std::vector<uint32_t> prims;
  size_t size() const { return tiles.size(); }
  TileJob job(size_t t, const Grid& grid, int tile_size) const;
};

// Margin by which primitive bounds are grown for binning and culling: a primitive that merely
// touches a tile boundary can still own a voxel inside it through the tie rule.
inline constexpr double kBinMargin = 1.0 / 64;

// Bins all primitives into tiles. Checks the binning's memory against `budget` before
// allocating it (Error kResourceExhausted).
TileBins bin_primitives(const LatticeGeometry& g, const Grid& grid, int tile_size, uint64_t budget);

// Dense occupancy of one tile in brick-major layout (brick masks exactly as in Brick).
class TileGrid {
 public:
  void reset(const TileJob& job);
  // Marks voxel (x,y,z) (global indices); ignored outside the tile.
  void mark(int64_t x, int64_t y, int64_t z) {
    const int64_t lx = x - origin_[0], ly = y - origin_[1], lz = z - origin_[2];
    if (uint64_t(lx) >= uint64_t(size_[0]) || uint64_t(ly) >= uint64_t(size_[1]) ||
        uint64_t(lz) >= uint64_t(size_[2]))
      return;
    const size_t brick = (size_t(lz >> 3) * nb_[1] + size_t(ly >> 3)) * nb_[0] + size_t(lx >> 3);
    masks_[brick * 8 + size_t(lz & 7)] |= uint64_t{1} << ((lx & 7) + 8 * (ly & 7));
  }
  // Moves the non-empty bricks out (sorted z-y-x) and leaves the grid empty.
  TileBricks extract();
  const std::array<int64_t, 3>& origin() const { return origin_; }
  const std::array<int32_t, 3>& size() const { return size_; }

 private:
  std::array<int32_t, 3> coord_{};
  std::array<int64_t, 3> origin_{};
  std::array<int32_t, 3> size_{};
  std::array<size_t, 3> nb_{};
  std::vector<uint64_t> masks_;
};

// --- Ties ---------------------------------------------------------------------------------
// The input is shifted by d = (e, e^2, e^3). A hit of a ray o + t*dir on a surface with normal n
// moves by (n.d)/(n.dir): it belongs to the later of two consecutive pieces iff
// s(n) * (n.dir) > 0, where s(n) is the sign of the first nonzero component of n. The engines
// decide ties with the exact predicates of lattice_lines.h.

// floor() of a lattice coordinate as an integer (one roundsd with SSE4.1, see TOPOVOX_ARCH).
inline int64_t fast_floor(double w) {
  return int64_t(std::floor(w));
}

// Distance from a piece end within which a double-precision coordinate is settled by the exact
// predicates instead of by floor(): far above double rounding, far below any real feature.
inline double tie_tolerance(double magnitude) {
  return 1e-11 * (1.0 + std::fabs(magnitude));
}

// Piece indices first..last (inclusive) a hit belongs to; empty when first > last.
struct PieceRange {
  int64_t first, last;
  bool empty() const { return first > last; }
};

inline PieceRange merge(const PieceRange& x, const PieceRange& y) {
  if (x.empty()) return y;
  if (y.empty()) return x;
  return {std::min(x.first, y.first), std::max(x.last, y.last)};
}

// --- Engines ------------------------------------------------------------------------------------

struct TileCounters {
  uint64_t rays = 0;
  uint64_t hits = 0;
};

// One engine instance per voxelize call; process() is called concurrently for distinct tiles.
class TileEngine {
 public:
  virtual ~TileEngine() = default;
  virtual void process(const TileJob& job, TileGrid& out, TileCounters& counters,
                       const CancelToken* cancel) const = 0;
};

std::unique_ptr<TileEngine> make_embree_engine(const LatticeGeometry& g, Target target,
                                               RayMode rays, uint64_t memory_budget);
std::unique_ptr<TileEngine> make_projection_engine(const LatticeGeometry& g);
// The cover target: exact closed triangle/box overlap for every candidate voxel of each primitive.
std::unique_ptr<TileEngine> make_cover_engine(const LatticeGeometry& g);

}  // namespace topovox::detail
