// Which geometry contains a point under --inside generalized, each geometry on its own: the
// attribute pass's interior rule names the innermost shell by its own generalized winding number.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "attributes/sources.h"
#include "geometry/boundary.h"
#include "topovox/winding.h"

namespace topovox::detail {

// Per mesh geometry of a pass (a mesh, an instance placement): its boundary (welded by exact
// position, geometry/boundary.h) and, when that has more than GeneralizedSolid's limit of edges,
// a winding number tree over its triangles. Closed geometries hold nothing: their generalized
// winding number is their z winding. Built once per job (only with attributes and the generalized
// rule), read by every tile; thread-safe.
class GeometryWindings {
 public:
  // Refuses (Error kResourceExhausted) a tree that would not fit in `budget` before building it.
  GeometryWindings(const PassSources& sources, uint64_t budget, const CancelToken* cancel);
  ~GeometryWindings();

  // Whether geometry `geometry` contains lattice point q: |w| >= 1/2 for its own generalized
  // winding number w, given `z_winding`, its winding counted from the crossings below q along z
  // (what the winding rule alone decides by: a closed geometry, an analytic or user primitive,
  // contains q iff it is non-zero). On an open geometry's surface (the tree undefined) the z
  // winding decides, as the generalized solid does.
  bool contains(uint32_t geometry, const double q[3], int64_t z_winding) const;
  uint64_t bytes() const;

 private:
  struct Open {
    std::vector<BoundaryEdge> boundary;
    std::optional<WindingNumber> field;
  };
  std::vector<int32_t> open_of_;  // per geometry index: into open_, or -1 (closed, or no mesh)
  std::vector<Open> open_;
};

}  // namespace topovox::detail
