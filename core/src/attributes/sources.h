// Where a pass's lattice primitives came from (scene geometry, the mesh's own primitive, its
// material) and the attribute values at a point of one of them: what the attribute pass reports.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "attributes/srgb_bytes.h"
#include "pipeline/lattice.h"
#include "topovox/attributes.h"

namespace topovox::detail {

// One voxel's attributes before they are packed into TileAttributes.
struct VoxelAttributes {
  uint32_t color = 0;
  uint32_t material = 0;
  std::array<float, 3> normal{0, 0, 0};
  uint32_t geometry = kNoIndex;
  uint32_t primitive = kNoIndex;
};

// A point on a mesh triangle: lattice primitive p, which of its triangles (a quad has two), and
// the barycentric weights of the triangle's vertices (as primitive_triangles lists them).
struct MeshPoint {
  uint32_t p = 0;
  int triangle = 0;
  std::array<double, 3> weights{1, 0, 0};
};

// A texture's mip levels prepared for many lookups at one level of detail (a triangle's): the
// two levels around it and the blend between them. at(u, v) is sample_mip_levels bit for bit
// (float arithmetic, the four channels at once).
struct MipLookup {
  using View = Texture::MipLevel;
  View lo, hi;  // hi.rgba null: no blend (an integral level, or the last)
  float t = 0;
  const float* average = nullptr;  // the last level's texel: for non-finite coordinates
  MipLookup() = default;
  MipLookup(std::span<const Texture::MipLevel> levels, double level);
  RgbaLanes at(float u, float v) const;
  // at for four coordinate pairs at once (lanes of u and v), bit for bit: the texel positions,
  // weights and indices four wide, the loads and blends per lookup. Only for levels whose texel
  // indices fit in 32 bits (`indexable`) and finite coordinates.
  void at4(RgbaLanes u, RgbaLanes v, RgbaLanes (&out)[4]) const;
  bool indexable = false;
};

// The colour of one mesh triangle as a function of the barycentric weights, with what is the same
// at every point of the triangle (material, texture footprint, vertex values) looked up once.
struct TriangleColour {
  std::array<float, 4> base_color{1, 1, 1, 1};
  const Texture* texture = nullptr;  // null: no lookup (no texture or no uvs)
  // The transformed uv (uv_transform applied) at the first vertex and its change per unit weight
  // of the second and of the third: uv = uv_first + w1 uv_along[0] + w2 uv_along[1].
  double uv_first[2] = {};
  double uv_along[2][2] = {};
  Texture::Filter filter;  // the footprint of one voxel edge in the transformed uv, prepared
  // The texture's own mip levels at the filter's level (lookup.lo.rgba null: the texture shows
  // none, and evaluate calls sample_filtered).
  MipLookup lookup;
  bool vertex_colours = false;
  float colours[3][4] = {};
  // The same at every point (no texture lookup and no vertex colours, or `flat`): `constant` is
  // the colour.
  bool uniform() const { return flat || (!texture && !vertex_colours); }
  // Shown mip levels of which every lookup this triangle can make reads one texel per level
  // (set_projection decides it): the colour is the same at every point, bit for bit.
  bool flat = false;
  uint32_t constant = 0;
  uint32_t at(const std::array<double, 3>& weights) const {
    return uniform() ? constant : evaluate(weights);
  }
  uint32_t evaluate(const std::array<double, 3>& weights) const;  // uniform or not

  // Where the closest point of a lattice point c is its projection onto the triangle's plane (a,
  // plane duals as TriangleCandidate's), its weights and so its transformed uv are affine in c:
  // set_projection folds the uv transform into those frames, at_projection is `at` there. Every
  // centre it is asked for is within `reach` of a (for the rounding of its uv).
  void set_projection(const std::array<double, 3>& a, const std::array<double, 3> (&dual)[2],
                      double reach);
  // (packed through `last`).
  uint32_t at_projection(const std::array<double, 3>& c, LastRgba8& last) const {
    if (shown) [[likely]]
      return shown_projection(c, last);
    return uniform() ? constant : evaluate_projection(c);
  }
  // at_projection of four centres in a row (out[k] the colour at c[k], packed through `last` in
  // that order), bit for bit: in the common case four at a time (shown_projection4).
  void at_projection4(const std::array<double, 3> (&c)[4], LastRgba8& last, uint32_t* out) const {
    if (batched()) [[likely]]
      return shown_projection4(c, last, out);
    for (size_t k = 0; k < 4; ++k) out[k] = at_projection(c[k], last);
  }
  // Whether at_projection4 is more than four at_projection (else a caller takes them one by one).
  bool batched() const { return shown && lookup.indexable; }
  // The common case, decided once (at_mesh_triangle sets it last): a texture that shows its mip
  // levels (lookup.lo.rgba set) and no vertex colours.
  bool shown = false;

 private:
  uint32_t shown_projection(const std::array<double, 3>& c, LastRgba8& last) const;
  void shown_projection4(const std::array<double, 3> (&c)[4], LastRgba8& last, uint32_t* out) const;
  uint32_t evaluate_projection(const std::array<double, 3>& c) const;  // not shown
  RgbaLanes shown_levels(float u, float v) const;  // the common case at transformed uv, linear
  // Per weight (of b, then c) and per transformed uv coordinate: the slopes along x, y, z and the
  // value at the lattice origin.
  double weight_frame[2][4] = {};
  double uv_frame[2][4] = {};
  // The same per term (x, y, z slope, origin) with u and v side by side: both coordinates in one
  // SSE register, the same operations in the same order as scalars.
  alignas(16) double uv_pairs[4][2] = {};
  std::array<float, 2> projected_uv(const std::array<double, 3>& c) const;  // transformed
  std::array<float, 2> uv(const std::array<double, 3>& weights) const;      // transformed
  RgbaLanes general(const std::array<double, 3>& weights) const;            // any case, linear
};

// The sources of one pass's lattice geometry: built once per job (only when attributes are
// asked for), read by every tile. Only the attributes of `set` are computed (the others are 0).
class PassSources {
 public:
  PassSources(const ScenePart& part, const LatticeGeometry& g, const AttributeSet& set);
  const LatticeGeometry& lattice() const { return g_; }

  // The scene geometry index and the primitive (the mesh's own index: triangles, then quads;
  // the segment within its curves; 0 for the others) of lattice primitive p.
  uint32_t geometry(uint32_t p) const;
  uint32_t primitive(uint32_t p) const;

  // Every attribute at a point of a mesh triangle (normal geometric, unit, world space).
  VoxelAttributes at_mesh_point(const MeshPoint& m) const;
  // The same split in two (colour requested): what is the same over triangle `triangle` of
  // lattice primitive p (its colour field unset) and its colour as a function of the weights.
  // `edges`, if given, are the triangle's lattice edges B - A and C - A as the caller has them
  // (the same differences of the same vertices: the same bits), saving the vertex loads.
  VoxelAttributes at_mesh_triangle(uint32_t p, int triangle, TriangleColour* colour,
                                   const std::array<double, 3>* edges = nullptr) const;
  // A shape (analytic or user primitive) or Embree-only geometry: the material's colour and
  // label; the normal as given (world space, any length; 0 for none).
  VoxelAttributes at_shape(uint32_t p, const double normal[3]) const;
  // A centre-line curve at segment parameter t: the material's colour times the curve's colour
  // interpolated between the segment's first and last control points; no normal.
  VoxelAttributes at_curve(uint32_t p, double t) const;
  // The default material's colour (a voxel no geometry names).
  uint32_t default_color() const;

 private:
  struct Placement {
    const Mesh* mesh;
    uint32_t geometry;
    std::optional<uint32_t> material;
    double orientation;  // sign of the transform's determinant (mirrors flip the winding)
  };
  // Index of the placement holding the i-th triangle (quad) of the lattice geometry.
  size_t placement_of(const std::vector<uint32_t>& first, uint32_t i) const;
  uint32_t mesh_primitive(uint32_t p, size_t& placement) const;
  const Material& material(uint32_t index) const;
  VoxelAttributes with_material(uint32_t geometry, uint32_t primitive, uint32_t material,
                                const std::array<float, 4>& tint) const;

  const LatticeGeometry& g_;
  AttributeSet set_;
  const std::vector<Material>* materials_;
  std::vector<Placement> placements_;
  // Prefix counts per placement (size + 1): first triangle, first quad, first vertex.
  std::vector<uint32_t> triangle_first_, quad_first_, vertex_first_;
  // Shapes, curves (per Curves: first segment) and Embree-only geometry, by local index.
  std::vector<uint32_t> shape_geometry_, shape_material_;
  std::vector<const Curves*> curves_;
  std::vector<uint32_t> curve_first_, curve_geometry_;
  std::vector<uint32_t> embree_geometry_, embree_material_;
};

}  // namespace topovox::detail
