// Sparse voxel results: 8x8x8 bricks with 64-byte occupancy masks, grouped by the tile that
// produced them. Nothing here is dense in the grid size.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <unordered_map>
#include <vector>

#include "topovox/attributes.h"
#include "topovox/grid.h"

namespace topovox {

inline constexpr int kBrickSize = 8;  // voxels per brick edge (an OpenVDB leaf)

// Brick coordinate: the brick covers voxels [8x, 8x+8) x [8y, 8y+8) x [8z, 8z+8).
struct BrickCoord {
  int32_t x = 0, y = 0, z = 0;
  bool operator==(const BrickCoord& o) const { return x == o.x && y == o.y && z == o.z; }
  // Deterministic brick order: z, then y, then x.
  bool operator<(const BrickCoord& o) const {
    if (z != o.z) return z < o.z;
    if (y != o.y) return y < o.y;
    return x < o.x;
  }
};

// One brick: mask word w holds the voxels with local z == w; bit (x + 8*y) is local voxel (x,y).
struct Brick {
  BrickCoord coord;
  std::array<uint64_t, 8> mask{};

  static int bit(int lx, int ly) { return lx + 8 * ly; }
  bool test(int lx, int ly, int lz) const { return (mask[lz] >> bit(lx, ly)) & 1u; }
  void set(int lx, int ly, int lz) { mask[lz] |= uint64_t{1} << bit(lx, ly); }
  int count() const;
  bool empty() const;
  // How many set voxels precede local voxel (lx,ly,lz) in the brick's order (mask word by word,
  // bit 0 up): its index among the brick's voxels when it is set.
  int rank(int lx, int ly, int lz) const;
};

// A finished tile as the engine hands it to a sink: its bricks sorted by BrickCoord order.
struct TileBricks {
  std::array<int32_t, 3> tile{};  // tile coordinate (units of tile_size voxels)
  std::vector<Brick> bricks;
  TileAttributes attributes;  // empty unless the job asked for attributes (VoxelizeOptions)
};

// A whole result: the grid and the tiles in the engine's deterministic order (tiles by z, y, x).
// A brick coordinate occurs at most once.
class VoxelSet {
 public:
  VoxelSet() = default;
  explicit VoxelSet(const Grid& grid) : grid_(grid) {}

  const Grid& grid() const { return grid_; }
  void set_grid(const Grid& grid) { grid_ = grid; }

  void append(TileBricks&& tile);
  const std::vector<TileBricks>& tiles() const { return tiles_; }

  uint64_t voxel_count() const { return voxels_; }
  uint64_t brick_count() const { return bricks_; }

  // Calls f(i, j, k) for every voxel, tile by tile, bricks in order, voxels z-y-x within a brick.
  void for_each_voxel(const std::function<void(int64_t, int64_t, int64_t)>& f) const;

  // All bricks sorted by BrickCoord (bricks with the same coordinate are merged). Two results are
  // the same voxel set iff their sorted_bricks() are equal, whatever tiling produced them.
  std::vector<Brick> sorted_bricks() const;

 private:
  Grid grid_;
  std::vector<TileBricks> tiles_;
  uint64_t voxels_ = 0;
  uint64_t bricks_ = 0;
};

// Which attributes a set carries: those whose arrays are non-empty in some tile (primitive: the
// geometry and primitive arrays). A set without voxels carries none, whatever was requested.
AttributeSet carried_attributes(const VoxelSet& set);

// Checks that every tile holds one value (three for normal) per set voxel for each attribute the
// set carries, and none for the others: the writers assume it. The message names the first tile
// that does not, and the array.
bool attributes_consistent(const VoxelSet& set, std::string* error = nullptr);

// Finds a voxel's attribute values while walking bricks in any order (TileAttributes: voxel n of
// a tile is the n-th set bit of its bricks in order). Built in one pass over the set: 8 bytes per
// brick, plus one entry per tile. Refers into `set`, which must outlive it and stay unchanged.
// Thread-safe for concurrent lookups.
class AttributeLocator {
 public:
  explicit AttributeLocator(const VoxelSet& set);
  struct Where {
    const TileAttributes* attributes = nullptr;  // the tile's arrays
    uint64_t first = 0;                          // index of the brick's first set voxel in them
  };
  // `brick` must be one of the set's bricks (an address into its tiles).
  Where find(const Brick& brick) const;
  // The index of set voxel (lx,ly,lz) of `brick` in where.attributes.
  uint64_t index(const Where& where, const Brick& brick, int lx, int ly, int lz) const {
    return where.first + uint64_t(brick.rank(lx, ly, lz));
  }

 private:
  struct TileRange {
    const Brick* begin;
    const Brick* end;
    const TileAttributes* attributes;
    size_t first_offset;  // index into offsets_ of the tile's first brick
  };
  std::vector<TileRange> tiles_;  // sorted by begin address
  std::vector<uint64_t> offsets_;
};

// Random-access membership over a VoxelSet or a brick list (hash map of bricks).
class VoxelLookup {
 public:
  explicit VoxelLookup(const VoxelSet& set);
  explicit VoxelLookup(const std::vector<Brick>& bricks);
  bool contains(int64_t i, int64_t j, int64_t k) const;

 private:
  void add(const Brick& b);
  struct KeyHash {
    size_t operator()(uint64_t k) const { return k * 0x9E3779B97F4A7C15ull >> 17; }
  };
  std::unordered_map<uint64_t, std::array<uint64_t, 8>, KeyHash> bricks_;
};

// Builds a voxel set from a list of voxel indices (outside the grid: ignored), e.g. to read a file.
VoxelSet voxel_set_from_indices(const Grid& grid,
                                const std::vector<std::array<int64_t, 3>>& voxels);

bool operator==(const Brick& a, const Brick& b);

}  // namespace topovox
