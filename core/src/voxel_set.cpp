// Sparse voxel sets: brick bookkeeping, ordered iteration, hashing for lookups.
#include "topovox/voxel_set.h"

#include <algorithm>
#include <bit>
#include <map>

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
