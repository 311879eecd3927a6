// Sparse voxel sets: brick bookkeeping, ordered iteration, hashing for lookups.
#include "topovox/voxel_set.h"

#include <algorithm>
#include <bit>
#include <functional>
#include <map>
#include <string>

namespace topovox {

int Brick::count() const {
  int n = 0;
  for (uint64_t w : mask) n += std::popcount(w);
  return n;
}

bool Brick::empty() const {
  for (uint64_t w : mask)
    if (w) return false;
  return true;
}

int Brick::rank(int lx, int ly, int lz) const {
  int n = 0;
  for (int w = 0; w < lz; ++w) n += std::popcount(mask[size_t(w)]);
  const int b = bit(lx, ly);
  return n + std::popcount(b ? mask[size_t(lz)] & (~uint64_t{0} >> (64 - b)) : 0);
}

bool operator==(const Brick& a, const Brick& b) {
  return a.coord == b.coord && a.mask == b.mask;
}

void VoxelSet::append(TileBricks&& tile) {
  for (const Brick& b : tile.bricks) voxels_ += uint64_t(b.count());
  bricks_ += tile.bricks.size();
  tiles_.push_back(std::move(tile));
}

void VoxelSet::for_each_voxel(const std::function<void(int64_t, int64_t, int64_t)>& f) const {
  for (const TileBricks& tile : tiles_) {
    for (const Brick& b : tile.bricks) {
      const int64_t bx = int64_t(b.coord.x) * kBrickSize, by = int64_t(b.coord.y) * kBrickSize,
                    bz = int64_t(b.coord.z) * kBrickSize;
      for (int lz = 0; lz < kBrickSize; ++lz) {
        uint64_t w = b.mask[lz];
        while (w) {
          const int bit = std::countr_zero(w);
          w &= w - 1;
          f(bx + (bit & 7), by + (bit >> 3), bz + lz);
        }
      }
    }
  }
}

std::vector<Brick> VoxelSet::sorted_bricks() const {
  std::vector<Brick> all;
  all.reserve(bricks_);
  for (const TileBricks& tile : tiles_)
    all.insert(all.end(), tile.bricks.begin(), tile.bricks.end());
  std::sort(all.begin(), all.end(),
            [](const Brick& a, const Brick& b) { return a.coord < b.coord; });
  std::vector<Brick> merged;
  merged.reserve(all.size());
  for (const Brick& b : all) {
    if (!merged.empty() && merged.back().coord == b.coord) {
      for (int w = 0; w < 8; ++w) merged.back().mask[w] |= b.mask[w];
    } else {
      merged.push_back(b);
    }
  }
  return merged;
}

namespace {

// The attribute arrays of a tile with their names and values per voxel, in one table so that the
// checks below name each the same way.
struct AttributeArray {
  const char* name;
  size_t size;
  size_t per_voxel;
};
std::array<AttributeArray, 5> arrays_of(const TileAttributes& a) {
  return {{{"color", a.color.size(), 1},
           {"material", a.material.size(), 1},
           {"normal", a.normal.size(), 3},
           {"geometry", a.geometry.size(), 1},
           {"primitive", a.primitive.size(), 1}}};
}

}  // namespace

AttributeSet carried_attributes(const VoxelSet& set) {
  AttributeSet s;
  for (const TileBricks& tile : set.tiles()) {
    const TileAttributes& a = tile.attributes;
    s.color = s.color || !a.color.empty();
    s.material = s.material || !a.material.empty();
    s.normal = s.normal || !a.normal.empty();
    s.primitive = s.primitive || !a.geometry.empty() || !a.primitive.empty();
  }
  return s;
}

bool attributes_consistent(const VoxelSet& set, std::string* error) {
  const AttributeSet carried = carried_attributes(set);
  const bool wanted[5] = {carried.color, carried.material, carried.normal, carried.primitive,
                          carried.primitive};
  for (size_t t = 0; t < set.tiles().size(); ++t) {
    const TileBricks& tile = set.tiles()[t];
    uint64_t voxels = 0;
    for (const Brick& b : tile.bricks) voxels += uint64_t(b.count());
    const auto arrays = arrays_of(tile.attributes);
    for (size_t i = 0; i < arrays.size(); ++i) {
      const uint64_t expected = wanted[i] ? voxels * arrays[i].per_voxel : 0;
      if (arrays[i].size == expected) continue;
      if (error)
        *error = "tile " + std::to_string(t) + " has " + std::to_string(arrays[i].size) + " " +
                 arrays[i].name + " values for " + std::to_string(voxels) + " voxels (expected " +
                 std::to_string(expected) + ")";
      return false;
    }
  }
  return true;
}

AttributeLocator::AttributeLocator(const VoxelSet& set) {
  offsets_.reserve(set.brick_count());
  for (const TileBricks& tile : set.tiles()) {
    if (tile.bricks.empty()) continue;
    tiles_.push_back({tile.bricks.data(), tile.bricks.data() + tile.bricks.size(), &tile.attributes,
                      offsets_.size()});
    uint64_t first = 0;
    for (const Brick& b : tile.bricks) {
      offsets_.push_back(first);
      first += uint64_t(b.count());
    }
  }
  std::sort(tiles_.begin(), tiles_.end(), [](const TileRange& a, const TileRange& b) {
    return std::less<const Brick*>()(a.begin, b.begin);
  });
}

AttributeLocator::Where AttributeLocator::find(const Brick& brick) const {
  // The last tile that starts at or before the brick holds it.
  auto it = std::upper_bound(
      tiles_.begin(), tiles_.end(), &brick,
      [](const Brick* p, const TileRange& t) { return std::less<const Brick*>()(p, t.begin); });
  const TileRange& tile = *(it - 1);
  return {tile.attributes, offsets_[tile.first_offset + size_t(&brick - tile.begin)]};
}

namespace {
// 21 bits per axis: brick coordinates are < 2^17 for grids of up to 2^20 voxels.
uint64_t brick_key(int64_t bx, int64_t by, int64_t bz) {
  return (uint64_t(bz) & 0x1FFFFF) << 42 | (uint64_t(by) & 0x1FFFFF) << 21 |
         (uint64_t(bx) & 0x1FFFFF);
}
int64_t floor_div8(int64_t v) {
  return v >= 0 ? v / 8 : -((-v + 7) / 8);
}
}  // namespace

VoxelLookup::VoxelLookup(const VoxelSet& set) {
  bricks_.reserve(set.brick_count());
  for (const TileBricks& tile : set.tiles())
    for (const Brick& b : tile.bricks) add(b);
}

VoxelLookup::VoxelLookup(const std::vector<Brick>& bricks) {
  bricks_.reserve(bricks.size());
  for (const Brick& b : bricks) add(b);
}

void VoxelLookup::add(const Brick& b) {
  auto& m = bricks_[brick_key(b.coord.x, b.coord.y, b.coord.z)];
  for (int w = 0; w < 8; ++w) m[w] |= b.mask[w];
}

bool VoxelLookup::contains(int64_t i, int64_t j, int64_t k) const {
  const int64_t bx = floor_div8(i), by = floor_div8(j), bz = floor_div8(k);
  auto it = bricks_.find(brick_key(bx, by, bz));
  if (it == bricks_.end()) return false;
  const int lx = int(i - bx * 8), ly = int(j - by * 8), lz = int(k - bz * 8);
  return (it->second[lz] >> Brick::bit(lx, ly)) & 1u;
}

VoxelSet voxel_set_from_indices(const Grid& grid,
                                const std::vector<std::array<int64_t, 3>>& voxels) {
  std::map<BrickCoord, Brick> bricks;
  for (const auto& v : voxels) {
    bool inside = true;
    for (int a = 0; a < 3; ++a) inside = inside && v[a] >= 0 && v[a] < grid.dims[a];
    if (!inside) continue;
    const BrickCoord c{int32_t(v[0] >> 3), int32_t(v[1] >> 3), int32_t(v[2] >> 3)};
    Brick& b = bricks[c];
    b.coord = c;
    b.set(int(v[0] & 7), int(v[1] & 7), int(v[2] & 7));
  }
  TileBricks tile;
  tile.bricks.reserve(bricks.size());
  for (auto& [c, b] : bricks) tile.bricks.push_back(b);
  VoxelSet set(grid);
  if (!tile.bricks.empty()) set.append(std::move(tile));
  return set;
}

}  // namespace topovox
