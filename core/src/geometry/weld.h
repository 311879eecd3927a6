// Vertices welded by exact position, shared by the mesh report (float positions) and the
// generalized solid (lattice positions): a triangle soup welds to its indexed mesh.
#pragma once

#include <tbb/parallel_sort.h>

#include <cstdint>
#include <tuple>
#include <vector>

namespace topovox::detail {

// weld[v] for the `n` vertices: the lowest index among the listed vertices at v's exact position
// (`position(v)` returns something with == and <); a vertex not in `listed` gets `unlisted`.
// The sort is a total order (position, then index), so the result does not depend on threads.
// *distinct (optional): the number of distinct positions among the listed vertices.
template <class Position>
std::vector<uint32_t> weld_by_position(std::vector<uint32_t> listed, size_t n, Position position,
                                       uint32_t unlisted, uint64_t* distinct = nullptr) {
  tbb::parallel_sort(listed.begin(), listed.end(), [&](uint32_t a, uint32_t b) {
    return std::make_tuple(position(a), a) < std::make_tuple(position(b), b);
  });
  std::vector<uint32_t> weld(n, unlisted);
  uint64_t runs = 0;
  for (size_t i = 0; i < listed.size(); ++i) {
    const bool same = i > 0 && position(listed[i]) == position(listed[i - 1]);
    weld[listed[i]] = same ? weld[listed[i - 1]] : listed[i];
    runs += same ? 0 : 1;
  }
  if (distinct) *distinct = runs;
  return weld;
}

}  // namespace topovox::detail
