// Marking the voxels that own the pieces of a lattice line a crossing gives.
#pragma once

#include <cstdint>

#include "exact/lattice_lines.h"
#include "exact/ties.h"
#include "pipeline/tile_grid.h"

namespace topovox::detail {

// Marks the voxels owning pieces pr of line (ia, ib) of family f (ia, ib at plane W0).
inline void mark_pieces(TileGrid& out, const LineFamily& f, int64_t ia, int64_t ib, int64_t W0,
                        PieceRange pr) {
  for (int64_t k = pr.first; k <= pr.last; ++k) {
    int64_t v[3];
    v[f.w] = k;
    v[f.a] = f.voxel_a(ia, k, W0);
    v[f.b] = f.voxel_b(ib, k, W0);
    if (!f.four) {
      out.mark(v[0], v[1], v[2]);
      continue;
    }
    for (int oa = -1; oa <= 0; ++oa)
      for (int ob = -1; ob <= 0; ++ob) {
        int64_t u[3] = {v[0], v[1], v[2]};
        u[f.a] += oa;
        u[f.b] += ob;
        out.mark(u[0], u[1], u[2]);
      }
  }
}

}  // namespace topovox::detail
