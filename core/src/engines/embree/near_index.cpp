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
  struct Cells {
    int lo[3], hi[3];
  };
  std::vector<Cells> cells;
  std::vector<uint32_t> bucketed;
  const size_t total = size_t(n_[0]) * size_t(n_[1]) * size_t(n_[2]);
  std::vector<uint32_t> count(total + 1, 0);
  auto each_cell = [&](const Cells& c, auto&& f) {
    for (int z = c.lo[2]; z <= c.hi[2]; ++z)
      for (int y = c.lo[1]; y <= c.hi[1]; ++y)
        for (int x = c.lo[0]; x <= c.hi[0]; ++x)
          f((size_t(z) * size_t(n_[1]) + size_t(y)) * size_t(n_[0]) + size_t(x));
  };
  for (uint32_t q : job_.primitives) {
    if (!g.is_mesh(q)) break;  // a tile's primitives ascend: the meshes come first
    double lo[3], hi[3];
    primitive_bounds(g, q, lo, hi);
    Cells c;
    uint64_t n = 1;
    for (int a = 0; a < 3; ++a) {
      c.lo[a] = cell(lo[a] - slack, a);
      c.hi[a] = cell(hi[a] + slack, a);
      n *= uint64_t(c.hi[a] - c.lo[a] + 1);
    }
    if (n > kBig) {
      big_.push_back(q);
      continue;
    }
    cells.push_back(c);
    bucketed.push_back(q);
    each_cell(c, [&](size_t i) { ++count[i + 1]; });
  }
  for (size_t i = 0; i < total; ++i) count[i + 1] += count[i];
  offsets_ = count;
  items_.resize(offsets_[total]);
  for (size_t k = 0; k < bucketed.size(); ++k)
    each_cell(cells[k], [&](size_t i) { items_[count[i]++] = bucketed[k]; });
}

}  // namespace topovox::detail::embree
