// bricks_in_order (export_formats.h): the canonical brick order of the voxel files, found by
// merging the engine's tiles rather than by sorting a copy of the bricks.
#include <algorithm>
#include <queue>
#include <tuple>

#include "export_formats.h"

namespace topovox::io::detail {

namespace {

bool sorted_within_tiles(const VoxelSet& set) {
  for (const TileBricks& tile : set.tiles())
    for (size_t b = 1; b < tile.bricks.size(); ++b)
      if (!(tile.bricks[b - 1].coord < tile.bricks[b].coord)) return false;
  return true;
}

// The runs of tiles with equal tile z, if they follow each other in increasing brick z without
// overlapping (the engine's z-y-x tile order): [begin, end) tile ranges; empty otherwise.
std::vector<std::pair<size_t, size_t>> tile_layers(const VoxelSet& set) {
  const std::vector<TileBricks>& tiles = set.tiles();
  std::vector<std::pair<size_t, size_t>> layers;
  int64_t previous_top = INT64_MIN;  // the highest brick z of the layers so far
  for (size_t t = 0; t < tiles.size();) {
    size_t end = t;
    int64_t low = INT64_MAX, high = INT64_MIN;
    for (; end < tiles.size() && tiles[end].tile[2] == tiles[t].tile[2]; ++end)
      if (!tiles[end].bricks.empty()) {
        low = std::min<int64_t>(low, tiles[end].bricks.front().coord.z);
        high = std::max<int64_t>(high, tiles[end].bricks.back().coord.z);
      }
    if (low != INT64_MAX) {
      if (low <= previous_top) return {};
      previous_top = high;
    }
    layers.emplace_back(t, end);
    t = end;
  }
  return layers;
}

// Appends the bricks of tiles [begin, end), each sorted, merged into BrickCoord order.
void merge_layer(const std::vector<TileBricks>& tiles, size_t begin, size_t end,
                 std::vector<const Brick*>& out) {
  if (end - begin == 1) {
    for (const Brick& b : tiles[begin].bricks) out.push_back(&b);
    return;
  }
  using Cursor = std::pair<const Brick*, const Brick*>;  // next brick, end of its tile
  const auto later = [](const Cursor& a, const Cursor& b) {
    return b.first->coord < a.first->coord;
  };
  std::priority_queue<Cursor, std::vector<Cursor>, decltype(later)> next(later);
  for (size_t t = begin; t < end; ++t)
    if (!tiles[t].bricks.empty())
      next.emplace(tiles[t].bricks.data(), tiles[t].bricks.data() + tiles[t].bricks.size());
  while (!next.empty()) {
    Cursor c = next.top();
    next.pop();
    out.push_back(c.first);
    if (++c.first != c.second) next.push(c);
  }
}

}  // namespace

std::vector<const Brick*> bricks_in_order(const VoxelSet& set, const std::string& path) {
  std::vector<const Brick*> out;
  out.reserve(set.brick_count());
  const std::vector<std::pair<size_t, size_t>> layers =
      sorted_within_tiles(set) ? tile_layers(set) : std::vector<std::pair<size_t, size_t>>{};
  if (!layers.empty()) {
    for (const auto& [begin, end] : layers) merge_layer(set.tiles(), begin, end, out);
  } else {
    for_each_brick(set, [&](const Brick& b) { out.push_back(&b); });
    std::sort(out.begin(), out.end(),
              [](const Brick* a, const Brick* b) { return a->coord < b->coord; });
  }
  const auto twice = std::adjacent_find(
      out.begin(), out.end(), [](const Brick* a, const Brick* b) { return a->coord == b->coord; });
  if (twice != out.end()) refuse_repeated_brick(path, (*twice)->coord);
  return out;
}

void refuse_repeated_brick(const std::string& path, const BrickCoord& c) {
  throw Error(StatusCode::kInvalidArgument, path + ": the voxel set holds brick " +
                                                std::to_string(c.x) + " " + std::to_string(c.y) +
                                                " " + std::to_string(c.z) + " twice");
}

}  // namespace topovox::io::detail
