// The tile's mesh primitives bucketed by bounds for point queries (near_index.h).
#include "engines/embree/near_index.h"

#include <algorithm>
#include <cmath>

namespace topovox::detail::embree {

int NearIndex::cell(double x, int a) const {
  // Clamped at both ends: a point or bound beyond the tile falls in its border cell, so a
  // primitive grown to contain a point always shares the point's cell (the map is monotone).
  const double c = std::floor((x - origin_[a]) / kCell);
  return int(std::clamp(c, 0.0, double(n_[a] - 1)));
}

void NearIndex::build() {
  built_ = true;
  const LatticeGeometry& g = g_;
  const TileJob& job = job_;
  const double slack = slack_;
  for (int a = 0; a < 3; ++a) {
    origin_[a] = double(job.origin[size_t(a)]);
    n_[a] = std::max(1, (job.size[size_t(a)] + kCell - 1) / kCell);
  }
  // Cell ranges: lo x, y, z, then hi x, y, z.
  std::vector<std::array<int, 6>>& cells = s_.cells;
  std::vector<uint32_t>& bucketed = s_.bucketed;
  cells.clear();
  bucketed.clear();
  s_.big.clear();
  const size_t total = size_t(n_[0]) * size_t(n_[1]) * size_t(n_[2]);
  // Counted one slot up, so that the prefix sum leaves each cell's first item in its own slot.
  std::vector<uint32_t>& count = s_.offsets;
  count.assign(total + 2, 0);
  auto each_cell = [&](const std::array<int, 6>& c, auto&& f) {
    for (int z = c[2]; z <= c[5]; ++z)
      for (int y = c[1]; y <= c[4]; ++y)
        for (int x = c[0]; x <= c[3]; ++x)
          f((size_t(z) * size_t(n_[1]) + size_t(y)) * size_t(n_[0]) + size_t(x));
  };
  for (size_t k = 0; k < job_.primitives.size(); ++k) {
    const uint32_t q = job_.primitives[k];
    if (!g.is_mesh(q)) break;  // a tile's primitives ascend: the meshes come first
    double computed[6];
    if (!bounds_) primitive_bounds(g, q, &computed[0], &computed[3]);
    const double* lo = bounds_ ? &bounds_[k][0] : &computed[0];
    const double* hi = bounds_ ? &bounds_[k][3] : &computed[3];
    std::array<int, 6> c;
    uint64_t n = 1;
    for (int a = 0; a < 3; ++a) {
      c[size_t(a)] = cell(lo[a] - slack, a);
      c[size_t(a) + 3] = cell(hi[a] + slack, a);
      n *= uint64_t(c[size_t(a) + 3] - c[size_t(a)] + 1);
    }
    if (n > kBig) {
      s_.big.push_back(q);
      continue;
    }
    cells.push_back(c);
    bucketed.push_back(q);
    each_cell(c, [&](size_t i) { ++count[i + 2]; });
  }
  for (size_t i = 0; i < total; ++i) count[i + 2] += count[i + 1];
  s_.items.resize(count[total + 1]);
  // Filling moves each cell's slot i + 1 from its first item to its end: offsets as find reads.
  for (size_t k = 0; k < bucketed.size(); ++k)
    each_cell(cells[k], [&](size_t i) { s_.items[count[i + 1]++] = bucketed[k]; });
}

}  // namespace topovox::detail::embree
