// The boundary of a set of triangles as a 1-chain, vertices welded by exact position: what makes a
// mesh open for the generalized solid (the pass's meshes) and for the attribute pass's interior
// rule (each geometry on its own).
#pragma once

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <numeric>
#include <span>
#include <vector>

#include "geometry/weld.h"
#include "topovox/voxelize.h"

namespace topovox::detail {

// A boundary edge (a -> b, `multiplicity` times, in lattice space): where the directed edges of
// the triangles, welded by exact position, do not cancel.
struct BoundaryEdge {
  std::array<double, 3> a, b;
  int32_t multiplicity;
};

// The boundary of the triangles `tris` (3 vertex ids in [0, n) each) of non-zero area, vertex v
// at `position(v)` (a std::array<double, 3>): vertices welded by exact position (a triangle soup
// welds to its indexed mesh), each undirected edge with the number of its uses in one direction
// less those in the other. Empty iff the triangles form a closed 2-cycle: the generalized winding
// number is then the degree, an integer equal to the z winding off the surface
// (self-intersections, nested and overlapping shells included). Edges in the order of their
// welded vertex ids, the same for any thread count. Memory: about 8 n + 16 bytes per triangle
// edge while it runs.
template <class Position>
std::vector<BoundaryEdge> boundary_of(std::span<const uint32_t> tris, size_t n, Position position,
                                      const CancelToken* cancel) {
  std::vector<uint32_t> all(n);
  std::iota(all.begin(), all.end(), 0u);
  // weld[v]: the lowest vertex at v's position.
  const std::vector<uint32_t> weld = weld_by_position(std::move(all), n, position, 0u);
  auto zero_area = [&](const uint32_t* t) {
    const auto a = position(t[0]), b = position(t[1]), c = position(t[2]);
    const double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    return e1[1] * e2[2] - e1[2] * e2[1] == 0 && e1[2] * e2[0] - e1[0] * e2[2] == 0 &&
           e1[0] * e2[1] - e1[1] * e2[0] == 0;
  };
  struct Edge {
    uint64_t key;  // lower vertex, then higher vertex
    int32_t sign;  // +1 from lower to higher; 0 for an edge of a zero-area triangle or a welded one
  };
  // Three slots per triangle, filled in parallel; the sum over a key does not depend on the
  // order of its edges, so neither does the result.
  std::vector<Edge> edges(tris.size());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, tris.size() / 3, 16384), [&](const auto& r) {
    if (cancel) cancel->check();
    for (size_t t = 3 * r.begin(); t < 3 * r.end(); t += 3) {
      const bool dropped = zero_area(&tris[t]);
      for (size_t e = 0; e < 3; ++e) {
        const uint32_t u = weld[tris[t + e]], v = weld[tris[t + (e + 1) % 3]];
        const int32_t sign = dropped || u == v ? 0 : u < v ? 1 : -1;
        edges[t + e] = {uint64_t(std::min(u, v)) << 32 | std::max(u, v), sign};
      }
    }
  });
  tbb::parallel_sort(edges.begin(), edges.end(),
                     [](const Edge& x, const Edge& y) { return x.key < y.key; });
  std::vector<BoundaryEdge> out;
  for (size_t i = 0; i < edges.size();) {
    int32_t sum = 0;
    const uint64_t key = edges[i].key;
    for (; i < edges.size() && edges[i].key == key; ++i) sum += edges[i].sign;
    if (sum != 0)
      out.push_back({position(uint32_t(key >> 32)), position(uint32_t(key & 0xFFFFFFFFu)), sum});
  }
  return out;
}

}  // namespace topovox::detail
