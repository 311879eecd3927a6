// Each mesh geometry's own boundary and winding number tree, for the interior rule under the
// generalized solid: the geometry's triangles with their vertices numbered compactly, so that a
// scene of many geometries costs its triangles once, not its vertices once per geometry.
#include "attributes/geometry_windings.h"

#include <algorithm>
#include <cmath>

#include "engines/generalized_solid.h"

namespace topovox::detail {

namespace {

// The mesh triangles of every geometry (quads split as Embree splits them), as vertex indices of
// the lattice geometry: tris[geometry].
std::vector<std::vector<uint32_t>> triangles_by_geometry(const PassSources& src) {
  const LatticeGeometry& g = src.lattice();
  std::vector<std::vector<uint32_t>> out;
  const PrimitiveRange meshes = g.meshes();
  for (uint32_t p = meshes.first; p < meshes.end; ++p) {
    const uint32_t geometry = src.geometry(p);
    if (geometry >= out.size()) out.resize(size_t(geometry) + 1);
    uint32_t tri[2][3];
    const int n = primitive_triangles(g, p, tri);
    for (int t = 0; t < n; ++t) out[geometry].insert(out[geometry].end(), tri[t], tri[t] + 3);
  }
  return out;
}

}  // namespace

GeometryWindings::GeometryWindings(const PassSources& src, uint64_t budget,
                                   const CancelToken* cancel) {
  const LatticeGeometry& g = src.lattice();
  std::vector<std::vector<uint32_t>> tris = triangles_by_geometry(src);
  open_of_.assign(tris.size(), -1);
  for (size_t geometry = 0; geometry < tris.size(); ++geometry) {
    std::vector<uint32_t>& local = tris[geometry];
    if (local.empty()) continue;
    // Compact vertex numbers: vertices[i] is the lattice vertex of local vertex i.
    std::vector<uint32_t> vertices = local;
    std::sort(vertices.begin(), vertices.end());
    vertices.erase(std::unique(vertices.begin(), vertices.end()), vertices.end());
    for (uint32_t& v : local)
      v = uint32_t(std::lower_bound(vertices.begin(), vertices.end(), v) - vertices.begin());
    auto position = [&](uint32_t v) { return g.vertex(vertices[v]); };
    Open o;
    o.boundary = boundary_of(local, vertices.size(), position, cancel);
    if (o.boundary.empty()) continue;
    if (o.boundary.size() > GeneralizedSolid::kBoundaryEvaluationLimit) {
      std::vector<double> xyz;
      xyz.reserve(3 * vertices.size());
      for (uint32_t v : vertices) {
        const auto p = g.vertex(v);
        xyz.insert(xyz.end(), p.begin(), p.end());
      }
      o.field.emplace(std::span<const double>(xyz), std::span<const uint32_t>(local),
                      WindingNumberOptions{}, budget, cancel);
      budget -= std::min(budget, o.field->bytes());
    }
    open_of_[geometry] = int32_t(open_.size());
    open_.push_back(std::move(o));
  }
}

GeometryWindings::~GeometryWindings() = default;

bool GeometryWindings::contains(uint32_t geometry, const double q[3], int64_t z_winding) const {
  const int32_t i = geometry < open_of_.size() ? open_of_[geometry] : -1;
  if (i < 0) return z_winding != 0;
  const Open& o = open_[size_t(i)];
  const GeneralizedSolid::Evaluator eval{&o.boundary, o.field ? &*o.field : nullptr};
  return eval.inside(q, z_winding, 0);
}

uint64_t GeometryWindings::bytes() const {
  uint64_t bytes = open_of_.size() * sizeof(int32_t);
  for (const Open& o : open_)
    bytes += o.boundary.size() * sizeof(BoundaryEdge) + (o.field ? o.field->bytes() : 0);
  return bytes;
}

}  // namespace topovox::detail
