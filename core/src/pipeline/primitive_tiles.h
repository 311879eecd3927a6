// The tiles a primitive meets: what the binning puts it in. A big triangle goes only into the
// tiles the triangle itself crosses, not every tile of its bounds, so one primitive across a huge
// grid costs what it really meets.
#pragma once

#include <array>
#include <cstdint>
#include <type_traits>

#include "pipeline/lattice.h"
#include "topovox/grid.h"

namespace topovox::detail {

// Margin by which primitives are grown for binning and culling: a primitive that merely touches
// a tile boundary can still own a voxel inside it through the tie rule.
inline constexpr double kBinMargin = 1.0 / 64;

// The grid in tiles of tile_size voxels per edge (at most 2^17 per axis: the product fits).
struct TileLattice {
  std::array<int64_t, 3> tiles{};
  int tile_size = 0;

  static TileLattice of(const Grid& grid, int tile_size);
  uint64_t total() const { return uint64_t(tiles[0]) * uint64_t(tiles[1]) * uint64_t(tiles[2]); }
  uint64_t index(int32_t x, int32_t y, int32_t z) const {
    return (uint64_t(z) * uint64_t(tiles[1]) + uint64_t(y)) * uint64_t(tiles[0]) + uint64_t(x);
  }
};

// A box of tiles lo..hi (inclusive) on each axis; empty when the primitive misses the grid.
struct TileBox {
  std::array<int32_t, 3> lo{}, hi{};
  bool empty = true;
  uint64_t count() const {
    return empty ? 0
                 : uint64_t(hi[0] - lo[0] + 1) * uint64_t(hi[1] - lo[1] + 1) *
                       uint64_t(hi[2] - lo[2] + 1);
  }
};

// The tiles that lattice box [lo, hi] (grown by kBinMargin) meets, clipped to the grid.
TileBox tile_box(const double lo[3], const double hi[3], const TileLattice& tl);

// A callable taking (x, y, z) tile coordinates, passed without allocating.
class TileVisitor {
 public:
  // `f` must outlive the visitor (a visitor is passed down a call, never kept).
  template <typename F>
  TileVisitor(F&& f)  // NOLINT: implicit, like a function reference
      : object_(const_cast<void*>(static_cast<const void*>(&f))),
        call_([](void* o, int32_t x, int32_t y, int32_t z) {
          (*static_cast<std::remove_reference_t<F>*>(o))(x, y, z);
        }) {}
  void operator()(int32_t x, int32_t y, int32_t z) const { call_(object_, x, y, z); }

 private:
  void* object_;
  void (*call_)(void*, int32_t, int32_t, int32_t);
};

// Calls visit(x, y, z) once for every tile of the grid that primitive p, grown by kBinMargin, may
// meet: triangles and quads the tiles the polygon itself crosses (conservatively rounded),
// curves the tiles of the bounds of short pieces of the cubic, analytic and user primitives the
// tiles Primitive::may_meet accepts (an octree over their bounds), Embree-only geometry every
// tile of its bounds. Thread-safe; the work is proportional to the tiles visited.
void for_each_primitive_tile(const LatticeGeometry& g, uint32_t p, const TileLattice& tl,
                             TileVisitor visit);

// A lower bound on the number of tiles for_each_primitive_tile visits, computed in constant time
// (0 where none is cheap): the binning refuses a job that surely cannot fit before it counts.
uint64_t primitive_tile_lower_bound(const LatticeGeometry& g, uint32_t p, const TileLattice& tl);

}  // namespace topovox::detail
