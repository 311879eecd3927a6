// The sources of a pass's lattice primitives and the attribute values at a point of one: the
// mesh's material, its texture looked up at the interpolated uv, vertex colours, the normal.
#include "attributes/sources.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#ifdef __SSE4_1__
#include <smmintrin.h>
#endif

namespace topovox::detail {

namespace {

double determinant(const Affine& t) {
  const auto& m = t.m;
  return m[0] * (m[5] * m[10] - m[6] * m[9]) - m[1] * (m[4] * m[10] - m[6] * m[8]) +
         m[2] * (m[4] * m[9] - m[5] * m[8]);
}

using V3 = std::array<double, 3>;

V3 sub(const V3& a, const V3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
double dot(const V3& a, const V3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
V3 cross(const V3& a, const V3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

// The unit vector along n (0 when n is 0), scaled by `sign`.
std::array<float, 3> unit(const double n[3], double sign) {
  const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  if (!(len > 0)) return {0, 0, 0};
  return {float(sign * n[0] / len), float(sign * n[1] / len), float(sign * n[2] / len)};
}

// The gradient in the triangle's plane of a value that is d1, d2 more at e1, e2 than at the
// first vertex (per lattice unit); 0 for a degenerate triangle.
V3 plane_gradient(const V3& e1, const V3& e2, double d1, double d2) {
  const double a = dot(e1, e1), b = dot(e1, e2), c = dot(e2, e2);
  const double det = a * c - b * b;
  if (!(det > 0)) return {0, 0, 0};
  const double s = (d1 * c - d2 * b) / det, t = (d2 * a - d1 * b) / det;
  return {s * e1[0] + t * e2[0], s * e1[1] + t * e2[1], s * e1[2] + t * e2[2]};
}

const Material& default_material() {
  static const Material m;
  return m;
}

}  // namespace

PassSources::PassSources(const ScenePart& part, const LatticeGeometry& g, const AttributeSet& set)
    : g_(g), set_(set), materials_(part.sources.materials) {
  triangle_first_.push_back(0), quad_first_.push_back(0), vertex_first_.push_back(0);
  for (const MeshPlacement& m : part.meshes) {
    const double det = m.transform ? determinant(*m.transform) : 1.0;
    placements_.push_back({m.mesh, m.geometry, m.material, det < 0 ? -1.0 : 1.0});
    triangle_first_.push_back(triangle_first_.back() + uint32_t(m.mesh->triangle_count()));
    quad_first_.push_back(quad_first_.back() + uint32_t(m.mesh->quad_count()));
    vertex_first_.push_back(vertex_first_.back() + uint32_t(m.mesh->vertex_count()));
  }
  const PartSources& s = part.sources;
  auto source = [](const std::vector<uint32_t>& v, size_t i, uint32_t fallback) {
    return i < v.size() ? v[i] : fallback;
  };
  for (size_t i = 0; i < part.shapes.size(); ++i) {
    shape_geometry_.push_back(source(s.shapes, i, uint32_t(i)));
    shape_material_.push_back(source(s.shape_materials, i, 0));
  }
  uint32_t segments = 0;
  for (size_t i = 0; i < part.centre_lines.size(); ++i) {
    curves_.push_back(part.centre_lines[i]);
    curve_first_.push_back(segments);
    curve_geometry_.push_back(source(s.centre_lines, i, uint32_t(i)));
    segments += uint32_t(part.centre_lines[i]->segments.size());
  }
  curve_first_.push_back(segments);
  // Embree-only geometry in to_lattice's order: the subdivision surfaces, then the tubes.
  for (size_t i = 0; i < part.subdivision.size(); ++i) {
    embree_geometry_.push_back(source(s.subdivision, i, uint32_t(i)));
    embree_material_.push_back(part.subdivision[i]->material);
  }
  for (size_t i = 0; i < part.tubes.size(); ++i) {
    embree_geometry_.push_back(source(s.tubes, i, uint32_t(i)));
    embree_material_.push_back(part.tubes[i]->material);
  }
}

size_t PassSources::placement_of(const std::vector<uint32_t>& first, uint32_t i) const {
  return size_t(std::upper_bound(first.begin(), first.end(), i) - first.begin()) - 1;
}

uint32_t PassSources::mesh_primitive(uint32_t p, size_t& placement) const {
  if (g_.kind_of(p) == PrimitiveKind::kTriangle) {
    placement = placement_of(triangle_first_, p);
    return p - triangle_first_[placement];
  }
  const uint32_t q = p - g_.range(PrimitiveKind::kQuad).first;
  placement = placement_of(quad_first_, q);
  return uint32_t(placements_[placement].mesh->triangle_count()) + (q - quad_first_[placement]);
}

uint32_t PassSources::geometry(uint32_t p) const {
  switch (g_.kind_of(p)) {
    case PrimitiveKind::kTriangle:
    case PrimitiveKind::kQuad: {
      size_t placement;
      mesh_primitive(p, placement);
      return placements_[placement].geometry;
    }
    case PrimitiveKind::kShape:
      return shape_geometry_[p - g_.range(PrimitiveKind::kShape).first];
    case PrimitiveKind::kCurve: {
      const uint32_t seg = p - g_.range(PrimitiveKind::kCurve).first;
      return curve_geometry_[placement_of(curve_first_, seg)];
    }
    case PrimitiveKind::kEmbreeOnly:
      return embree_geometry_[p - g_.range(PrimitiveKind::kEmbreeOnly).first];
  }
  return kNoIndex;
}

uint32_t PassSources::primitive(uint32_t p) const {
  switch (g_.kind_of(p)) {
    case PrimitiveKind::kTriangle:
    case PrimitiveKind::kQuad: {
      size_t placement;
      return mesh_primitive(p, placement);
    }
    case PrimitiveKind::kCurve: {
      const uint32_t seg = p - g_.range(PrimitiveKind::kCurve).first;
      return seg - curve_first_[placement_of(curve_first_, seg)];
    }
    case PrimitiveKind::kShape:
    case PrimitiveKind::kEmbreeOnly:
      break;
  }
  return 0;
}

const Material& PassSources::material(uint32_t index) const {
  if (!materials_ || index >= materials_->size()) return default_material();
  return (*materials_)[index];
}

uint32_t PassSources::default_color() const {
  return pack_rgba8(material(0).base_color);
}

VoxelAttributes PassSources::with_material(uint32_t geometry, uint32_t primitive,
                                           uint32_t material_index,
                                           const std::array<float, 4>& tint) const {
  VoxelAttributes out;
  if (set_.color) {
    const Material& mat = material(material_index);
    std::array<float, 4> c;
    for (size_t k = 0; k < 4; ++k) c[k] = mat.base_color[k] * tint[k];
    out.color = pack_rgba8(c);
  }
  out.material = material_index;
  out.geometry = geometry;
  out.primitive = primitive;
  return out;
}

MipLookup::MipLookup(std::span<const Texture::MipLevel> levels, double level) {
  const double last = double(levels.size() - 1);
  level = level > 0 ? std::min(level, last) : 0.0;  // NaN compares false: level 0
  const size_t first = size_t(level);
  t = float(level - double(first));
  lo = levels[first];
  if (t > 0 && first + 1 < levels.size()) hi = levels[first + 1];
  average = levels.back().rgba;
  auto fits = [](const View& l) {
    return l.width > 0 && l.height > 0 &&
           uint64_t(l.width) * uint64_t(l.height) <= uint64_t(INT32_MAX);
  };
  indexable = lo.rgba && fits(lo) && (!hi.rgba || fits(hi));
}

namespace {

[[gnu::always_inline]] inline RgbaLanes load_rgba(const float* texel) {
  RgbaLanes out;
  std::memcpy(&out, texel, sizeof out);
  return out;
}

// Bilinear in one level at the coordinates' fractions fu, fv in [0, 1] (float, the four channels
// at once): the texel grid's position is in [-0.5, size - 0.5], so its floor is in [-1, size - 1]
// and the repeat wrap is one compare at each end. Inlined into the per-voxel colour (as
// MipLookup::at): its values stay in registers (returned through memory they stall on the store
// forwarding).
[[gnu::always_inline]] inline RgbaLanes bilinear(const MipLookup::View& l, float fu, float fv) {
  const float x = fu * float(l.width) - 0.5f, y = fv * float(l.height) - 0.5f;
  const float fx = std::floor(x), fy = std::floor(y);
  const float ax = x - fx, ay = y - fy;
  const int x0 = fx < 0 ? l.width - 1 : int(fx), y0 = fy < 0 ? l.height - 1 : int(fy);
  const int x1 = x0 + 1 == l.width ? 0 : x0 + 1, y1 = y0 + 1 == l.height ? 0 : y0 + 1;
  auto texel = [&l](int tx, int ty) {
    return load_rgba(l.rgba + 4 * (size_t(ty) * size_t(l.width) + size_t(tx)));
  };
  const RgbaLanes p00 = texel(x0, y0), p10 = texel(x1, y0);
  const RgbaLanes p01 = texel(x0, y1), p11 = texel(x1, y1);
  const RgbaLanes top = p00 + ax * (p10 - p00);
  const RgbaLanes bottom = p01 + ax * (p11 - p01);
  return top + ay * (bottom - top);
}

[[gnu::always_inline]] inline Int32Lanes select(Int32Lanes mask, Int32Lanes a, Int32Lanes b) {
  return (mask & a) | (~mask & b);
}

// std::floor of every lane (exact, as the scalar floor).
[[gnu::always_inline]] inline RgbaLanes floor4(RgbaLanes x) {
#ifdef __SSE4_1__
  return _mm_floor_ps(x);
#else
  return RgbaLanes{std::floor(x[0]), std::floor(x[1]), std::floor(x[2]), std::floor(x[3])};
#endif
}

// bilinear for four coordinate pairs (lanes): the same float operations lane by lane, the texel
// positions, weights and wrapped indices four wide (indices in 32 bits: the level's texels number
// at most INT32_MAX, MipLookup::indexable), the loads and blends per lane.
[[gnu::always_inline]] inline void bilinear4(const MipLookup::View& l, RgbaLanes fu, RgbaLanes fv,
                                             RgbaLanes (&out)[4]) {
  const RgbaLanes x = fu * float(l.width) - 0.5f, y = fv * float(l.height) - 0.5f;
  const RgbaLanes fx = floor4(x), fy = floor4(y);
  const RgbaLanes ax = x - fx, ay = y - fy;
  const RgbaLanes zero{0, 0, 0, 0};
  const Int32Lanes w = Int32Lanes{} + l.width, h = Int32Lanes{} + l.height;
  // fx, fy are integers in [-1, size - 1]: their conversions are exact.
  const Int32Lanes ix = __builtin_convertvector(fx, Int32Lanes);
  const Int32Lanes iy = __builtin_convertvector(fy, Int32Lanes);
  // Mostly no lane wraps (each cell's four texels are the first, the next, the first's below and
  // its next): one index per lane, the other three texels at fixed offsets from it.
  const Int32Lanes none{};
  if (all_lanes((ix >= none) & (ix < w - 1) & (iy >= none) & (iy < h - 1))) [[likely]] {
    const Int32Lanes i00 = iy * w + ix;
    const size_t below = 4 * size_t(l.width);
    for (int k = 0; k < 4; ++k) {
      const float* p = l.rgba + 4 * size_t(i00[k]);
      const RgbaLanes p00 = load_rgba(p), p10 = load_rgba(p + 4);
      const RgbaLanes p01 = load_rgba(p + below), p11 = load_rgba(p + below + 4);
      const RgbaLanes top = p00 + ax[k] * (p10 - p00);
      const RgbaLanes bottom = p01 + ax[k] * (p11 - p01);
      out[k] = top + ay[k] * (bottom - top);
    }
    return;
  }
  const Int32Lanes x0 = select(fx < zero, w - 1, ix);
  const Int32Lanes y0 = select(fy < zero, h - 1, iy);
  const Int32Lanes x1 = select(x0 + 1 == w, Int32Lanes{}, x0 + 1);
  const Int32Lanes y1 = select(y0 + 1 == h, Int32Lanes{}, y0 + 1);
  const Int32Lanes r0 = y0 * w, r1 = y1 * w;
  const Int32Lanes i00 = r0 + x0, i10 = r0 + x1, i01 = r1 + x0, i11 = r1 + x1;
  for (int k = 0; k < 4; ++k) {
    auto texel = [&l](int32_t i) { return load_rgba(l.rgba + 4 * size_t(i)); };
    const RgbaLanes p00 = texel(i00[k]), p10 = texel(i10[k]);
    const RgbaLanes p01 = texel(i01[k]), p11 = texel(i11[k]);
    const RgbaLanes top = p00 + ax[k] * (p10 - p00);
    const RgbaLanes bottom = p01 + ax[k] * (p11 - p01);
    out[k] = top + ay[k] * (bottom - top);
  }
}

}  // namespace

[[gnu::always_inline]] inline void MipLookup::at4(RgbaLanes u, RgbaLanes v,
                                                  RgbaLanes (&out)[4]) const {
  const RgbaLanes fu = u - floor4(u), fv = v - floor4(v);
  bilinear4(lo, fu, fv, out);
  if (hi.rgba) {
    RgbaLanes upper[4];
    bilinear4(hi, fu, fv, upper);
    for (size_t k = 0; k < 4; ++k) out[k] += t * (upper[k] - out[k]);
  }
}

[[gnu::always_inline]] inline RgbaLanes MipLookup::at(float u, float v) const {
  if (!std::isfinite(u) || !std::isfinite(v)) return load_rgba(average);
  // Exact in float but for a tiny negative coordinate, whose fraction rounds up to 1 (the wrap
  // then lands on the right texels).
  const float fu = u - std::floor(u), fv = v - std::floor(v);
  RgbaLanes c = bilinear(lo, fu, fv);
  if (hi.rgba) c += t * (bilinear(hi, fu, fv) - c);
  return c;
}

[[gnu::always_inline]] inline std::array<float, 2> TriangleColour::uv(
    const std::array<double, 3>& w) const {
  return {float(uv_first[0] + w[1] * uv_along[0][0] + w[2] * uv_along[1][0]),
          float(uv_first[1] + w[1] * uv_along[0][1] + w[2] * uv_along[1][1])};
}

// The common case (a texture that shows its levels, no vertex colours) is one straight line with
// the colour in registers; everything else goes out of line, where a call (the texture's virtual
// lookup) would otherwise keep the colour in memory.
[[gnu::always_inline]] inline RgbaLanes TriangleColour::shown_levels(float u, float v) const {
  return load_rgba(base_color.data()) * lookup.at(u, v);
}

uint32_t TriangleColour::evaluate(const std::array<double, 3>& w) const {
  static const SrgbBytes& srgb = srgb_bytes();  // not a guarded call per voxel
  if (shown) [[likely]] {
    const auto [u, v] = uv(w);
    return srgb.rgba8(shown_levels(u, v));
  }
  return srgb.rgba8(general(w));
}

namespace {

// Whether every lookup of level l at a uv within [lo, hi] (per coordinate) reads texels of one
// finite value, bit for bit: then each such lookup gives the same (p + a (p - p) is p, or +0 for a
// channel -0, whatever the weight a; non-finite texels are left to the per-voxel lookup). The
// texels checked reach two past the cells of the box's corners on every side: the caller makes
// sure the uvs it looks up are within a quarter of a texel of the box (set_projection). A box of
// more than 4096 texels, or beyond 1000 in uv, is not checked (not flat).
bool one_texel_over(const MipLookup::View& l, const double lo[2], const double hi[2]) {
  constexpr double kLargestCoordinate = 1000, kMostTexels = 4096;
  for (size_t c = 0; c < 2; ++c)
    if (!(std::fabs(lo[c]) <= kLargestCoordinate && std::fabs(hi[c]) <= kLargestCoordinate))
      return false;
  const double x0 = std::floor(lo[0] * l.width - 0.5) - 2,
               x1 = std::floor(hi[0] * l.width - 0.5) + 3;
  const double y0 = std::floor(lo[1] * l.height - 0.5) - 2,
               y1 = std::floor(hi[1] * l.height - 0.5) + 3;
  if ((x1 - x0 + 1) * (y1 - y0 + 1) > kMostTexels) return false;
  auto wrap = [](double i, int n) { return size_t(((int64_t(i) % n) + n) % n); };
  auto texel = [&](double x, double y) {
    return l.rgba + 4 * (wrap(y, l.height) * size_t(l.width) + wrap(x, l.width));
  };
  const float* first = texel(x0, y0);
  for (size_t k = 0; k < 4; ++k)
    if (!std::isfinite(first[k])) return false;
  for (double y = y0; y <= y1; ++y)
    for (double x = x0; x <= x1; ++x)
      if (std::memcmp(texel(x, y), first, 4 * sizeof(float)) != 0) return false;
  return true;
}

}  // namespace

void TriangleColour::set_projection(const std::array<double, 3>& a,
                                    const std::array<double, 3> (&dual)[2], double reach) {
  for (size_t k = 0; k < 2; ++k) {
    for (size_t x = 0; x < 3; ++x) weight_frame[k][x] = dual[k][x];
    weight_frame[k][3] = -dot(dual[k], a);
  }
  for (size_t c = 0; c < 2; ++c) {
    std::array<double, 3> slope;
    for (size_t x = 0; x < 3; ++x)
      slope[x] = uv_along[0][c] * dual[0][x] + uv_along[1][c] * dual[1][x];
    for (size_t x = 0; x < 3; ++x) uv_frame[c][x] = slope[x];
    uv_frame[c][3] = uv_first[c] - dot(slope, a);
    for (size_t x = 0; x < 4; ++x) uv_pairs[x][c] = uv_frame[c][x];
  }
  // A triangle whose every lookup reads one texel per level has one colour: its uvs (at the
  // projection of a centre in its face region, or at a closest point's weights) are in the hull
  // of its vertices' uvs, but for the rounding of the frames and of the lookup's float steps
  // (below a quarter of a texel, or not taken; one_texel_over pads by two).
  if (!shown) return;
  double lo[2], hi[2], rounding = 0;
  for (size_t c = 0; c < 2; ++c) {
    const double v[3] = {uv_first[c], uv_first[c] + uv_along[0][c], uv_first[c] + uv_along[1][c]};
    lo[c] = std::min({v[0], v[1], v[2]}), hi[c] = std::max({v[0], v[1], v[2]});
    double terms = std::fabs(uv_frame[c][3]);
    for (size_t x = 0; x < 3; ++x) terms += std::fabs(uv_frame[c][x]) * (std::fabs(a[x]) + reach);
    rounding = std::max(rounding, 1e-15 * terms);  // 4 roundings of at most 2^-53 each, and more
    // The lookup's float steps: the uv to float, its fraction, its texel position (each at most
    // 2^-24 relative).
    rounding =
        std::max(rounding, std::ldexp(std::max(std::fabs(lo[c]), std::fabs(hi[c])) + 1, -21));
  }
  const MipLookup& m = lookup;
  // In texels, far inside one_texel_over's padding of two.
  auto texels = [](const MipLookup::View& l) { return double(std::max(l.width, l.height)); };
  if (!(rounding * texels(m.lo) < 0.25) || (m.hi.rgba && !(rounding * texels(m.hi) < 0.25))) return;
  if (!one_texel_over(m.lo, lo, hi) || (m.hi.rgba && !one_texel_over(m.hi, lo, hi))) return;
  constant = evaluate({1, 0, 0});  // at the first vertex: the one texel of each level, blended
  flat = true, shown = false;
}

namespace {

[[gnu::always_inline]] inline double affine(const double (&f)[4], const std::array<double, 3>& c) {
  return f[3] + f[0] * c[0] + f[1] * c[1] + f[2] * c[2];
}

}  // namespace

// affine(uv_frame[k], c) for k = 0, 1 at once, in one SSE register of doubles: (origin + x c0) +
// y c1, then + z c2; then each to float.
[[gnu::always_inline]] inline std::array<float, 2> TriangleColour::projected_uv(
    const std::array<double, 3>& c) const {
  using Pair = double __attribute__((vector_size(16)));
  auto pair = [this](size_t x) {
    Pair p;
    std::memcpy(&p, uv_pairs[x], sizeof p);
    return p;
  };
  const Pair uv = pair(3) + pair(0) * c[0] + pair(1) * c[1] + pair(2) * c[2];
  return {float(uv[0]), float(uv[1])};
}

uint32_t TriangleColour::shown_projection(const std::array<double, 3>& c, LastRgba8& last) const {
  const auto [u, v] = projected_uv(c);
  return last(shown_levels(u, v));
}

void TriangleColour::shown_projection4(const std::array<double, 3> (&c)[4], LastRgba8& last,
                                       uint32_t* out) const {
  // Each centre's uv as shown_projection computes it.
  RgbaLanes u, v;
  for (size_t k = 0; k < 4; ++k) {
    const std::array<float, 2> uv = projected_uv(c[k]);
    u[k] = uv[0], v[k] = uv[1];
  }
  // A non-finite coordinate (MipLookup::at's average) is left to the per-voxel lookup.
  const RgbaLanes largest = RgbaLanes{} + std::numeric_limits<float>::max();
  auto magnitude = [](RgbaLanes x) {
    return std::bit_cast<RgbaLanes>(std::bit_cast<Int32Lanes>(x) & 0x7FFFFFFF);
  };
  const Int32Lanes finite = (magnitude(u) <= largest) & (magnitude(v) <= largest);
  if (!all_lanes(finite)) [[unlikely]] {
    for (size_t k = 0; k < 4; ++k) out[k] = shown_projection(c[k], last);
    return;
  }
  RgbaLanes looked_up[4];
  lookup.at4(u, v, looked_up);
  const RgbaLanes base = load_rgba(base_color.data());
  for (size_t k = 0; k < 4; ++k) out[k] = last(base * looked_up[k]);
}

uint32_t TriangleColour::evaluate_projection(const std::array<double, 3>& c) const {
  const double wb = affine(weight_frame[0], c), wc = affine(weight_frame[1], c);
  return evaluate({1 - wb - wc, wb, wc});
}

[[gnu::noinline]] RgbaLanes TriangleColour::general(const std::array<double, 3>& w) const {
  RgbaLanes c = load_rgba(base_color.data());
  if (texture) {
    const auto [u, v] = uv(w);
    c *=
        lookup.lo.rgba ? lookup.at(u, v) : load_rgba(texture->sample_filtered(u, v, filter).data());
  }
  if (vertex_colours) {
    std::array<double, 4> vc{0, 0, 0, 0};
    for (size_t k = 0; k < 3; ++k)
      for (size_t j = 0; j < 4; ++j) vc[j] += w[k] * colours[k][j];
    c *= RgbaLanes{float(vc[0]), float(vc[1]), float(vc[2]), float(vc[3])};
  }
  return c;
}

VoxelAttributes PassSources::at_mesh_point(const MeshPoint& m) const {
  TriangleColour colour;
  VoxelAttributes out = at_mesh_triangle(m.p, m.triangle, set_.color ? &colour : nullptr);
  if (set_.color) out.color = colour.at(m.weights);
  return out;
}

VoxelAttributes PassSources::at_mesh_triangle(uint32_t p, int triangle, TriangleColour* colour,
                                              const V3* edges) const {
  size_t pl;
  const uint32_t local = mesh_primitive(p, pl);
  const Placement& place = placements_[pl];
  const Mesh& mesh = *place.mesh;
  uint32_t tri[2][3];
  primitive_triangles(g_, p, tri);
  const uint32_t* t = tri[triangle];
  V3 e1, e2;
  if (edges) {
    e1 = edges[0], e2 = edges[1];
  } else {
    const V3 A = g_.vertex(t[0]), B = g_.vertex(t[1]), C = g_.vertex(t[2]);
    e1 = sub(B, A), e2 = sub(C, A);
  }
  const uint32_t base = vertex_first_[pl];
  const uint32_t mv[3] = {t[0] - base, t[1] - base, t[2] - base};

  const uint32_t material_index = place.material                ? *place.material
                                  : mesh.face_materials.empty() ? mesh.material
                                                                : mesh.face_materials[local];
  VoxelAttributes out;
  out.material = material_index;
  out.geometry = place.geometry;
  out.primitive = local;
  if (colour) {
    const Material& mat = material(material_index);
    *colour = TriangleColour{};
    colour->base_color = mat.base_color;
    if (mat.base_color_texture && !mesh.uvs.empty()) {
      colour->texture = mat.base_color_texture.get();
      const auto& M = mat.uv_transform;
      double uvs[3][2];  // the vertices' uvs, transformed below
      for (size_t k = 0; k < 3; ++k)
        for (size_t c = 0; c < 2; ++c) uvs[k][c] = mesh.uvs[2 * size_t(mv[k]) + c];
      double transformed[3][2];
      for (size_t k = 0; k < 3; ++k) {
        transformed[k][0] = M[0] * uvs[k][0] + M[1] * uvs[k][1] + M[2];
        transformed[k][1] = M[3] * uvs[k][0] + M[4] * uvs[k][1] + M[5];
      }
      for (size_t c = 0; c < 2; ++c) {
        colour->uv_first[c] = transformed[0][c];
        colour->uv_along[0][c] = transformed[1][c] - transformed[0][c];
        colour->uv_along[1][c] = transformed[2][c] - transformed[0][c];
      }
      // The voxel's footprint: one lattice unit through the uv gradient (transformed).
      auto delta = [&](size_t c, size_t k) { return uvs[k][c] - uvs[0][c]; };
      const V3 gu = plane_gradient(e1, e2, delta(0, 1), delta(0, 2));
      const V3 gv = plane_gradient(e1, e2, delta(1, 1), delta(1, 2));
      V3 gu2, gv2;
      for (size_t a = 0; a < 3; ++a) gu2[a] = M[0] * gu[a] + M[1] * gv[a];
      for (size_t a = 0; a < 3; ++a) gv2[a] = M[3] * gu[a] + M[4] * gv[a];
      colour->filter =
          colour->texture->filter(float(std::sqrt(dot(gu2, gu2))), float(std::sqrt(dot(gv2, gv2))));
      if (const auto levels = colour->texture->mip_levels(); !levels.empty())
        colour->lookup = MipLookup(levels, colour->filter.level);
    }
    if (!mesh.colors.empty()) {
      colour->vertex_colours = true;
      for (size_t k = 0; k < 3; ++k)
        for (size_t c = 0; c < 4; ++c) colour->colours[k][c] = mesh.colors[4 * size_t(mv[k]) + c];
    }
    if (colour->uniform()) colour->constant = colour->evaluate({1, 0, 0});
    colour->shown = colour->texture && colour->lookup.lo.rgba && !colour->vertex_colours;
  }
  if (set_.normal) {
    const V3 n = cross(e1, e2);
    out.normal = unit(n.data(), place.orientation);
  }
  return out;
}

VoxelAttributes PassSources::at_shape(uint32_t p, const double normal[3]) const {
  const bool shape = g_.kind_of(p) == PrimitiveKind::kShape;
  const uint32_t i = p - g_.range(g_.kind_of(p)).first;
  VoxelAttributes out =
      with_material(shape ? shape_geometry_[i] : embree_geometry_[i], 0,
                    shape ? shape_material_[i] : embree_material_[i], {1, 1, 1, 1});
  out.normal = unit(normal, 1.0);
  return out;
}

VoxelAttributes PassSources::at_curve(uint32_t p, double t) const {
  const uint32_t seg = p - g_.range(PrimitiveKind::kCurve).first;
  const size_t ci = placement_of(curve_first_, seg);
  const Curves& c = *curves_[ci];
  const uint32_t local = seg - curve_first_[ci];
  std::array<float, 4> tint{1, 1, 1, 1};
  if (set_.color && !c.colors.empty()) {
    const size_t first = c.segments[local];
    const size_t last = first + size_t(points_per_segment(c.basis)) - 1;
    for (size_t k = 0; k < 4; ++k)
      tint[k] = float((1 - t) * c.colors[4 * first + k] + t * c.colors[4 * last + k]);
  }
  return with_material(curve_geometry_[ci], local, c.material, tint);
}

}  // namespace topovox::detail

namespace topovox {

std::array<float, 4> sample_mip_levels(std::span<const Texture::MipLevel> levels, float u, float v,
                                       double level) {
  const detail::RgbaLanes c = detail::MipLookup(levels, level).at(u, v);
  return {c[0], c[1], c[2], c[3]};
}

}  // namespace topovox
