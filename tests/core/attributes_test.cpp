// The attribute pass: colour against a direct texture lookup at a brute-force nearest point,
// material labels of nested and overlapping solids, identical attributes whatever the threads,
// tile size, engine or region, the one-bit result unchanged, instances' overrides, bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "attributes/tile_attributes.h"
#include "attributes/triangle_sweep.h"
#include "support/test_meshes.h"
#include "support/voxelize_helpers.h"
#include "topovox/io/texture_io.h"
#include "topovox/voxelize.h"

namespace topovox {
namespace {

using Voxel = std::array<int64_t, 3>;
using V3 = std::array<double, 3>;

struct Value {
  uint32_t color = 0, material = 0;
  std::array<float, 3> normal{};
  uint32_t geometry = 0, primitive = 0;
  bool operator==(const Value&) const = default;
};
using Attributes = std::map<Voxel, Value>;

const AttributeSet kAll{.color = true, .material = true, .normal = true, .primitive = true};

// Collects every set voxel with its attributes (voxel n of a tile: its n-th set bit).
class AttributeSink final : public VoxelSink {
 public:
  explicit AttributeSink(const AttributeSet& set) : set_(set) {}
  void consume(TileBricks&& tile) override {
    size_t n = 0;
    for (const Brick& b : tile.bricks)
      for (int z = 0; z < 8; ++z)
        for (int bit = 0; bit < 64; ++bit)
          if (b.mask[size_t(z)] >> bit & 1) {
            const Voxel v{int64_t(b.coord.x) * 8 + (bit & 7), int64_t(b.coord.y) * 8 + (bit >> 3),
                          int64_t(b.coord.z) * 8 + z};
            Value value;
            if (set_.color) value.color = tile.attributes.color.at(n);
            if (set_.material) value.material = tile.attributes.material.at(n);
            if (set_.normal)
              for (size_t k = 0; k < 3; ++k) value.normal[k] = tile.attributes.normal.at(3 * n + k);
            if (set_.primitive) {
              value.geometry = tile.attributes.geometry.at(n);
              value.primitive = tile.attributes.primitive.at(n);
            }
            result.emplace(v, value);
            ++n;
          }
    // Exactly one entry per set voxel, nothing for what was not asked for.
    EXPECT_EQ(tile.attributes.color.size(), set_.color ? n : 0);
    EXPECT_EQ(tile.attributes.material.size(), set_.material ? n : 0);
    EXPECT_EQ(tile.attributes.normal.size(), set_.normal ? 3 * n : 0);
    EXPECT_EQ(tile.attributes.primitive.size(), set_.primitive ? n : 0);
  }
  Attributes result;

 private:
  AttributeSet set_;
};

Attributes attributes_with(const Scene& scene, const Grid& grid, VoxelizeOptions options,
                           const AttributeSet& set = kAll) {
  options.attributes = set;
  if (options.threads == 0) options.threads = 2;
  AttributeSink sink(set);
  voxelize(scene, grid, options, sink);
  return sink.result;
}

Attributes attributes_of(const Scene& scene, const Grid& grid, const test::RunOptions& run,
                         const AttributeSet& set = kAll) {
  return attributes_with(scene, grid, test::voxelize_options(run), set);
}

// A smooth texture (linear in u and v) and a checkerboard, procedural.
class GradientTexture final : public Texture {
 public:
  std::array<float, 4> sample(float u, float v, float, float) const override {
    const auto wrap = [](float t) { return t - std::floor(t); };
    return {wrap(u), 0.25f + 0.5f * wrap(v), 0.5f, 1};
  }
};

// A sphere mesh with spherical uvs and vertex colours from the position.
Mesh textured_sphere(double r, Vec3d c) {
  Mesh m = test::make_sphere(r, c, 24, 12);
  m.name = "sphere";
  for (size_t v = 0; v < m.vertex_count(); ++v) {
    const Vec3d p = m.vertex(v);
    const double dx = p.x - c.x, dy = p.y - c.y, dz = p.z - c.z;
    m.uvs.push_back(float(0.5 + std::atan2(dy, dx) / (2 * M_PI)));
    m.uvs.push_back(float(0.5 + std::asin(std::clamp(dz / r, -1.0, 1.0)) / M_PI));
    m.colors.insert(m.colors.end(),
                    {float(0.5 + 0.5 * dx / r), 1.0f, float(0.5 + 0.5 * dz / r), 1.0f});
  }
  return m;
}

V3 vertex(const Mesh& m, uint32_t i) {
  return {m.positions[3 * i], m.positions[3 * i + 1], m.positions[3 * i + 2]};
}
V3 minus(const V3& a, const V3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
double dot(const V3& a, const V3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
V3 cross(const V3& a, const V3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

// The nearest point of triangle (a, b, c) to p by a different construction than the engine's:
// the projection onto the plane if it falls inside, else the nearest of the three edges.
double nearest_on_triangle(const V3& p, const V3& a, const V3& b, const V3& c, V3& weights) {
  const V3 n = cross(minus(b, a), minus(c, a));
  const double nn = dot(n, n);
  const double s = dot(minus(p, a), n) / nn;
  const V3 q{p[0] - s * n[0], p[1] - s * n[1], p[2] - s * n[2]};
  const double wa = dot(cross(minus(b, q), minus(c, q)), n) / nn;
  const double wb = dot(cross(minus(c, q), minus(a, q)), n) / nn;
  const double wc = 1 - wa - wb;
  if (wa >= 0 && wb >= 0 && wc >= 0) {
    weights = {wa, wb, wc};
    return s * s * nn;
  }
  double best = 1e300;
  const V3 corners[3] = {a, b, c};
  for (int e = 0; e < 3; ++e) {
    const V3& x = corners[e];
    const V3& y = corners[(e + 1) % 3];
    const V3 d = minus(y, x);
    const double t = std::clamp(dot(minus(p, x), d) / dot(d, d), 0.0, 1.0);
    const V3 r = minus(p, {x[0] + t * d[0], x[1] + t * d[1], x[2] + t * d[2]});
    if (dot(r, r) < best) {
      best = dot(r, r);
      weights = {0, 0, 0};
      weights[size_t(e)] = 1 - t;
      weights[size_t((e + 1) % 3)] = t;
    }
  }
  return best;
}

// The nearest triangle of every mesh of the scene to c, with the second-nearest distance (to tell
// near ties).
struct BruteForceNearest {
  double d2 = 1e300, second_d2 = 1e300;
  uint32_t geometry = 0, triangle = 0;
  V3 weights{};
};
BruteForceNearest brute_force_nearest(const Scene& scene, const V3& c) {
  BruteForceNearest out;
  for (uint32_t g = 0; g < scene.meshes.size(); ++g) {
    const Mesh& m = scene.meshes[g];
    for (uint32_t t = 0; t < m.triangle_count(); ++t) {
      V3 w;
      const double d2 =
          nearest_on_triangle(c, vertex(m, m.triangles[3 * t]), vertex(m, m.triangles[3 * t + 1]),
                              vertex(m, m.triangles[3 * t + 2]), w);
      if (d2 < out.d2)
        out.second_d2 = out.d2, out.d2 = d2, out.geometry = g, out.triangle = t, out.weights = w;
      else
        out.second_d2 = std::min(out.second_d2, d2);
    }
  }
  return out;
}

// Channels within one step of each other.
bool close_rgba8(uint32_t a, uint32_t b) {
  for (int k = 0; k < 4; ++k)
    if (std::abs(int(a >> (8 * k) & 0xFF) - int(b >> (8 * k) & 0xFF)) > 1) return false;
  return true;
}

// pack_rgba8 rounds through a table; it must give the IEC 61966-2-1 curve's byte (and alpha's
// rounded byte) computed directly for every input: here every 251st float of [0, 1], the floats
// around each byte's threshold, and the specials.
uint32_t direct_srgb_byte(float linear) {
  const float c = std::clamp(linear, 0.0f, 1.0f);
  const float s = c <= 0.0031308f ? c * 12.92f : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
  if (!(s > 0)) return 0;
  return uint32_t(std::lround(std::min(s, 1.0f) * 255.0f));
}

TEST(Attributes, PackRgba8GivesTheDirectSrgbFormulasBytes) {
  auto check = [](float c) {
    const uint32_t packed = pack_rgba8({c, c, c, 0.5f});
    ASSERT_EQ(packed & 0xFF, direct_srgb_byte(c)) << std::hexfloat << c;
    ASSERT_EQ(packed >> 8 & 0xFF, direct_srgb_byte(c));
    ASSERT_EQ(packed >> 16 & 0xFF, direct_srgb_byte(c));
    // Alpha is linear: rounded to the nearest byte, halves up.
    const uint32_t alpha = c > 0 ? uint32_t(std::lround(std::min(c, 1.0f) * 255.0f)) : 0;
    ASSERT_EQ(pack_rgba8({0, 0, 0, c}) >> 24, alpha) << std::hexfloat << c;
  };
  const float one = 1.0f;
  uint32_t last;
  std::memcpy(&last, &one, sizeof last);
  for (uint32_t bits = 0; bits <= last + 64; bits += 251) {
    float c;
    std::memcpy(&c, &bits, sizeof c);
    check(c);
  }
  for (int k = 0; k < 256; ++k) {
    // The linear value where byte k + 1/2 lies, and its float neighbours.
    float c = srgb_to_linear((float(k) + 0.5f) / 255.0f);
    for (int i = 0; i < 8; ++i) c = std::nextafter(c, 0.0f);
    for (int i = 0; i < 16; ++i, c = std::nextafter(c, 2.0f)) check(c);
  }
  for (float c : {-0.0f, -1e-30f, -1.0f, std::nanf(""), -std::nanf(""), INFINITY, -INFINITY, 1.5f,
                  1e30f, 1e-45f})
    check(c);
}

// The footprint of one lattice unit in texture space over triangle (a, b, c) with texture
// coordinates ta, tb, tc (one coordinate): the length of that coordinate's gradient in the plane,
// g = (d1 (e2 x n) + d2 (n x e1)) / |n|^2 (a construction unlike the engine's normal equations).
double footprint(const V3& a, const V3& b, const V3& c, double ta, double tb, double tc) {
  const V3 e1 = minus(b, a), e2 = minus(c, a), n = cross(e1, e2);
  const V3 p = cross(e2, n), q = cross(n, e1);
  const double nn = dot(n, n), d1 = tb - ta, d2 = tc - ta;
  const V3 g{(d1 * p[0] + d2 * q[0]) / nn, (d1 * p[1] + d2 * q[1]) / nn,
             (d1 * p[2] + d2 * q[2]) / nn};
  return std::sqrt(dot(g, g));
}

// Every voxel of the textured sphere (material 1 = mat) with one nearest triangle has the
// material's texture looked up directly at the interpolated, transformed uv with the footprint of
// one voxel edge, times the base and vertex colours, within one step per channel; its normal the
// triangle's geometric normal. Without vertex colours too (the pass's common case, the one a
// textured model usually takes).
void expect_colours_are_direct_lookups(const Material& mat, bool vertex_colours) {
  Scene scene;
  scene.meshes.push_back(textured_sphere(9.3, {12.2, 11.7, 12.4}));
  if (!vertex_colours) scene.meshes[0].colors.clear();
  scene.materials = {Material{}, mat};
  scene.meshes[0].material = 1;
  ASSERT_TRUE(validate(scene).ok());
  const Grid grid = test::unit_grid(25);
  const Attributes result = attributes_of(scene, grid, {.target = Target::kCrosshair});
  ASSERT_GT(result.size(), 500u);
  const Mesh& m = scene.meshes[0];
  const auto& M = mat.uv_transform;
  size_t checked = 0;
  for (const auto& [voxel, value] : result) {
    const V3 c{double(voxel[0]) + 0.5, double(voxel[1]) + 0.5, double(voxel[2]) + 0.5};
    const BruteForceNearest nearest = brute_force_nearest(scene, c);
    const double best = nearest.d2, second = nearest.second_d2;
    const size_t best_t = nearest.triangle;
    const V3& w = nearest.weights;
    ASSERT_LE(best, 0.75 + 1e-9);        // a set surface voxel has geometry within sqrt(3)/2
    if (second - best < 1e-7) continue;  // a near tie between triangles: either is right
    EXPECT_EQ(value.geometry, 0u);
    ASSERT_EQ(value.primitive, best_t) << voxel[0] << " " << voxel[1] << " " << voxel[2];
    EXPECT_EQ(value.material, 1u);
    // The texture at the interpolated uv (transformed), times the base and vertex colours.
    const uint32_t* tri = &m.triangles[3 * best_t];
    double uv[2] = {0, 0}, vc[4] = {0, 0, 0, 0}, tu[3], tv[3];
    for (int k = 0; k < 3; ++k) {
      for (int j = 0; j < 2; ++j) uv[j] += w[size_t(k)] * m.uvs[2 * tri[k] + size_t(j)];
      for (int j = 0; j < 4; ++j)
        vc[j] += w[size_t(k)] * (vertex_colours ? m.colors[4 * tri[k] + size_t(j)] : 1.0);
      const double u0 = m.uvs[2 * tri[k]], v0 = m.uvs[2 * tri[k] + 1];
      tu[k] = M[0] * u0 + M[1] * v0, tv[k] = M[3] * u0 + M[4] * v0;
    }
    const V3 A = vertex(m, tri[0]), B = vertex(m, tri[1]), C = vertex(m, tri[2]);
    const std::array<float, 4> texel = mat.base_color_texture->sample(
        float(M[0] * uv[0] + M[1] * uv[1] + M[2]), float(M[3] * uv[0] + M[4] * uv[1] + M[5]),
        float(footprint(A, B, C, tu[0], tu[1], tu[2])),
        float(footprint(A, B, C, tv[0], tv[1], tv[2])));
    std::array<float, 4> expected;
    for (size_t j = 0; j < 4; ++j) expected[j] = float(mat.base_color[j] * texel[j] * vc[j]);
    EXPECT_TRUE(close_rgba8(value.color, pack_rgba8(expected)))
        << std::hex << value.color << " vs " << pack_rgba8(expected);
    // The geometric normal of that triangle, unit, from its winding (outward).
    V3 n = cross(minus(B, A), minus(C, A));
    const double len = std::sqrt(dot(n, n));
    for (size_t k = 0; k < 3; ++k) EXPECT_NEAR(value.normal[k], n[k] / len, 1e-5);
    ++checked;
  }
  EXPECT_GT(checked, result.size() * 9 / 10);
}

TEST(Attributes, ColourIsTheTextureAtTheBruteForceNearestPoint) {
  Material mat;
  mat.name = "gradient";
  mat.base_color = {0.9f, 0.8f, 1.0f, 1.0f};
  mat.base_color_texture = std::make_shared<GradientTexture>();
  mat.uv_transform = {0.5f, 0, 0.25f, 0, 1, 0};
  for (bool vertex_colours : {true, false}) expect_colours_are_direct_lookups(mat, vertex_colours);
}

// An odd-sized texture of unrelated texels (io's mip chain, which the pass looks up itself).
std::shared_ptr<const Texture> noise_texture(int w, int h) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::vector<float> texels(4 * size_t(w) * size_t(h));
  for (float& t : texels) t = unit(rng);
  return io::make_texture(w, h, std::move(texels));
}

// The same with a mip-mapped texture: the uv scale puts the footprint between levels 1 and 2 in
// u and about level 0 in v, and the lookups wrap around.
TEST(Attributes, MipMappedColourIsTheTexturesFilteredLookupAtTheBruteForceNearestPoint) {
  Material mat;
  mat.name = "noise";
  mat.base_color = {1.0f, 0.7f, 0.9f, 0.8f};
  mat.base_color_texture = noise_texture(37, 23);
  mat.uv_transform = {3.7f, 0.2f, 0.25f, -0.1f, 1.3f, -0.1f};
  for (bool vertex_colours : {true, false}) expect_colours_are_direct_lookups(mat, vertex_colours);
}

// Blocks of one colour: neighbouring voxels repeat a
// linear colour exactly, whose packed bytes the pass then reuses, and change it at the borders;
// every voxel still has the lookup at its own nearest point.
TEST(Attributes, FlatTextureBlocksGiveEveryVoxelItsOwnLookup) {
  constexpr int kSize = 16;
  std::vector<float> texels(4 * kSize * kSize);
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      const int block = x / 4 + 4 * (y / 4);
      // Red and green tell only two blocks apart, blue and alpha all sixteen.
      const int level[4] = {block % 2, 1 - block % 2, block, 15 - block};
      for (size_t k = 0; k < 4; ++k)
        texels[4 * size_t(y * kSize + x) + k] = float(level[k]) / 15.0f;
    }
  Material mat;
  mat.name = "blocks";
  mat.base_color_texture = io::make_texture(kSize, kSize, std::move(texels));
  expect_colours_are_direct_lookups(mat, false);
}

// A texture that hides its mip levels: the pass then calls its sample_filtered per voxel.
class VirtualOnly final : public Texture {
 public:
  explicit VirtualOnly(std::shared_ptr<const Texture> t) : t_(std::move(t)) {}
  std::array<float, 4> sample(float u, float v, float du, float dv) const override {
    return t_->sample(u, v, du, dv);
  }
  Filter filter(float du, float dv) const override { return t_->filter(du, dv); }
  std::array<float, 4> sample_filtered(float u, float v, const Filter& f) const override {
    return t_->sample_filtered(u, v, f);
  }

 private:
  std::shared_ptr<const Texture> t_;
};

// The pass looks a texture's shown mip levels up itself (no virtual call per voxel): bit for bit
// the colours the texture's own sample_filtered gives, at several uv scales (levels 0 to 3 and
// fractions between).
TEST(Attributes, ColoursFromShownMipLevelsEqualTheTexturesOwnLookup) {
  Scene scene;
  scene.meshes.push_back(textured_sphere(9.3, {12.2, 11.7, 12.4}));
  scene.meshes[0].material = 1;
  // Inside it, one without vertex colours (the pass's common case).
  scene.meshes.push_back(textured_sphere(5.7, {12.5, 12.1, 11.9}));
  scene.meshes[1].colors.clear();
  scene.meshes[1].material = 1;
  for (float scale : {0.3f, 1.0f, 2.9f, 7.0f, 19.0f}) {
    Material mat;
    mat.base_color = {0.9f, 1.0f, 0.6f, 1.0f};
    mat.base_color_texture = noise_texture(41, 30);
    mat.uv_transform = {scale, 0, 0.1f, 0, 0.7f * scale, 0.3f};
    scene.materials = {Material{}, mat};
    const Attributes shown =
        attributes_of(scene, test::unit_grid(25), {.target = Target::kCrosshair});
    scene.materials[1].base_color_texture = std::make_shared<VirtualOnly>(mat.base_color_texture);
    const Attributes hidden =
        attributes_of(scene, test::unit_grid(25), {.target = Target::kCrosshair});
    ASSERT_GT(shown.size(), 500u);
    EXPECT_TRUE(shown == hidden) << "uv scale " << scale;
  }
}

// Strips of every width from 1 to 9 voxels along x, each two triangles, on a tilted plane: the
// voxels of one triangle come in runs of every length, broken by the next triangle (of the same
// textured material, of another, or untextured), by voxels whose closest point is on the mesh's
// border (not their centre's projection) and by the tile's bricks. The pass colours runs four
// voxels at a time: bit for bit the texture's own lookup one voxel at a time, for one mip level
// and for blends of two, whatever the tile size.
TEST(Attributes, RunsOfOneTriangleEqualTheTexturesOwnLookup) {
  Mesh m;
  m.name = "strips";
  std::vector<double> xs{1.3};
  for (int w = 1; xs.back() < 28; w = w % 9 + 1) xs.push_back(xs.back() + w + 0.07 * w);
  const double ys[] = {1.4, 9.7, 17.2, 27.6};
  auto z = [](double x, double y) { return 9.3 + 0.11 * x + 0.23 * y; };
  for (const double y : ys)
    for (const double x : xs) {
      m.positions.insert(m.positions.end(), {float(x), float(y), float(z(x, y))});
      m.uvs.push_back(float(0.031 * x + 0.004 * y));
      m.uvs.push_back(float(0.027 * y - 0.003 * x));
    }
  const uint32_t row = uint32_t(xs.size());
  for (uint32_t j = 0; j + 1 < std::size(ys); ++j)
    for (uint32_t i = 0; i + 1 < row; ++i) {
      const uint32_t a = j * row + i, b = a + 1, c = a + row, d = c + 1;
      m.triangles.insert(m.triangles.end(), {a, b, d, a, d, c});
      // Mostly the first textured material, some strips the second, some untextured.
      const uint32_t material = i % 5 == 3 ? 2 : i % 7 == 5 ? 0 : 1;
      m.face_materials.insert(m.face_materials.end(), {material, material});
    }
  Scene scene;
  scene.meshes.push_back(m);
  const std::shared_ptr<const Texture> texture = noise_texture(37, 29);
  for (float scale : {0.5f, 1.0f, 2.3f, 6.1f}) {
    Material first, second;
    first.base_color = {0.9f, 1.0f, 0.6f, 1.0f};
    first.base_color_texture = texture;
    first.uv_transform = {scale, 0, 0.1f, 0, 0.8f * scale, -0.3f};
    second.base_color_texture = texture;
    second.uv_transform = {0, 1.7f * scale, 0.4f, -1.3f * scale, 0, 0.2f};
    for (int tile : {8, 32}) {
      scene.materials = {Material{}, first, second};
      const test::RunOptions run{.target = Target::kCrosshair, .tile = tile};
      const Attributes shown = attributes_of(scene, test::unit_grid(32), run);
      for (size_t k : {1, 2})
        scene.materials[k].base_color_texture = std::make_shared<VirtualOnly>(texture);
      const Attributes hidden = attributes_of(scene, test::unit_grid(32), run);
      ASSERT_GT(shown.size(), 700u);
      EXPECT_TRUE(shown == hidden) << "uv scale " << scale << ", tile " << tile;
    }
  }
}

// A size x size texture in square blocks of `block` texels (shifted: some straddle the wrap), each
// block one value with one lane of some blocks -0, infinity, NaN or 0, on a sphere (radius r in a
// grid of n): at every uv scale the colours through the texture's shown mip levels equal, bit for
// bit, those through its own lookup (the levels hidden).
void expect_blocks_give_the_textures_own_lookup(int size, int block, double r, int n,
                                                std::initializer_list<float> scales,
                                                std::array<float, 2> offset) {
  std::vector<float> texels(4 * size_t(size) * size_t(size));
  const float special[] = {-0.0f, std::numeric_limits<float>::infinity(),
                           std::numeric_limits<float>::quiet_NaN(), 0.0f};
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const int b = ((x + 5) % size) / block + 5 * (((y + 7) % size) / block);
      for (size_t k = 0; k < 4; ++k)
        texels[4 * size_t(y * size + x) + k] = float((b * int(k + 2)) % 11) / 10;
      if (b % 5 == 1)  // -0, infinity, NaN or 0 in one lane
        texels[4 * size_t(y * size + x) + size_t(b % 3)] = special[(b / 5) % 4];
    }
  Scene scene;
  const double c = 0.5 * n;
  scene.meshes.push_back(textured_sphere(r, {c - 0.3, c - 0.8, c - 0.1}));
  scene.meshes[0].colors.clear();
  scene.meshes[0].material = 1;
  const std::shared_ptr<const Texture> texture = io::make_texture(size, size, std::move(texels));
  for (float scale : scales) {
    Material mat;
    mat.base_color_texture = texture;
    mat.uv_transform = {scale, 0, offset[0], 0, 0.8f * scale, offset[1]};
    scene.materials = {Material{}, mat};
    const Attributes shown =
        attributes_of(scene, test::unit_grid(n), {.target = Target::kCrosshair});
    scene.materials[1].base_color_texture = std::make_shared<VirtualOnly>(texture);
    const Attributes hidden =
        attributes_of(scene, test::unit_grid(n), {.target = Target::kCrosshair});
    ASSERT_GT(shown.size(), 500u);
    EXPECT_TRUE(shown == hidden) << "uv scale " << scale;
  }
}

// Blocks of equal texels smaller than a triangle's uvs: bit for bit the texture's own lookup, also
// where the cells wrap at the edges, at the borders of the blocks and where the texels hold -0,
// infinity or NaN.
TEST(Attributes, BlockyTexturesGiveTheTexturesOwnLookup) {
  expect_blocks_give_the_textures_own_lookup(24, 5, 9.3, 25, {0.3f, 1.0f, 2.9f, 7.0f},
                                             {0.1f, 0.3f});
}

// A triangle whose every lookup reads one texel value per mip level takes that colour once for all
// its voxels: bit for bit the texture's own lookup at each voxel, also for triangles near a block's
// border (the texels checked reach past the cells the triangle's uvs fall in), across the wrap,
// and where the flat texels hold -0, infinity or NaN.
TEST(Attributes, TrianglesOnOneTexelEqualTheTexturesOwnLookup) {
  expect_blocks_give_the_textures_own_lookup(64, 13, 13.3, 33, {0.6f, 1.0f, 1.7f, 3.1f},
                                             {-0.45f, 0.6f});
}

// Boxes as separate meshes of the scene, each with its own material label (index + 1).
Scene boxes(const std::vector<std::pair<Vec3d, Vec3d>>& extents) {
  Scene scene;
  scene.materials.resize(extents.size() + 1);
  for (size_t i = 0; i < extents.size(); ++i) {
    scene.meshes.push_back(test::make_box(extents[i].first, extents[i].second));
    scene.meshes.back().material = uint32_t(i + 1);
    scene.materials[i + 1].base_color = {float(i + 1) / 4, 0.5f, 0.25f, 1};
  }
  return scene;
}

// Distance from c to the surface of box [lo, hi].
double box_surface_distance(const V3& c, const Vec3d& lo, const Vec3d& hi) {
  double out2 = 0, in = 1e300;
  bool inside = true;
  for (int a = 0; a < 3; ++a) {
    const double e = std::max({0.0, lo[a] - c[size_t(a)], c[size_t(a)] - hi[a]});
    out2 += e * e;
    inside = inside && e == 0;
    in = std::min({in, c[size_t(a)] - lo[a], hi[a] - c[size_t(a)]});
  }
  return inside ? in : std::sqrt(out2);
}

// The documented rule for solids, for boxes: among the boxes containing the centre, the one whose
// bottom face (the first crossing below along -z) is highest; ties by the lower geometry.
void expect_solid_labels(const Scene& scene, const std::vector<std::pair<Vec3d, Vec3d>>& extents,
                         int64_t n, Target target = Target::kCrosshair) {
  for (int tile : {8, 32}) {
    const Attributes result =
        attributes_of(scene, test::unit_grid(n),
                      {.target = target, .tile = tile, .fill = target != Target::kCenter});
    size_t interior = 0;
    for (const auto& [voxel, value] : result) {
      const V3 c{double(voxel[0]) + 0.5, double(voxel[1]) + 0.5, double(voxel[2]) + 0.5};
      bool near_surface = false;
      int named = -1;
      for (size_t i = 0; i < extents.size(); ++i) {
        const auto& [lo, hi] = extents[i];
        near_surface = near_surface || box_surface_distance(c, lo, hi) <= 1.0;
        const bool inside =
            c[0] > lo.x && c[0] < hi.x && c[1] > lo.y && c[1] < hi.y && c[2] > lo.z && c[2] < hi.z;
        if (inside && (named < 0 || lo.z > extents[size_t(named)].first.z)) named = int(i);
      }
      if (near_surface) continue;
      ASSERT_GE(named, 0);
      EXPECT_EQ(value.material, uint32_t(named + 1))
          << voxel[0] << " " << voxel[1] << " " << voxel[2] << " tile " << tile;
      EXPECT_EQ(value.geometry, uint32_t(named));
      EXPECT_EQ(value.normal, (std::array<float, 3>{0, 0, 0}));
      EXPECT_EQ(value.color, pack_rgba8(scene.materials[size_t(named + 1)].base_color));
      ++interior;
    }
    EXPECT_GT(interior, 100u);
  }
}

TEST(Attributes, NestedSolidsWithFillTakeTheInnermostShellsLabel) {
  const std::vector<std::pair<Vec3d, Vec3d>> extents = {{{2.2, 2.3, 2.1}, {29.6, 29.7, 29.4}},
                                                        {{9.1, 9.3, 8.8}, {21.7, 20.6, 22.3}}};
  expect_solid_labels(boxes(extents), extents, 32);
}

TEST(Attributes, TheCenterTargetAloneLabelsNestedSolids) {
  const std::vector<std::pair<Vec3d, Vec3d>> extents = {{{2.2, 2.3, 2.1}, {29.6, 29.7, 29.4}},
                                                        {{9.1, 9.3, 8.8}, {21.7, 20.6, 22.3}}};
  expect_solid_labels(boxes(extents), extents, 32, Target::kCenter);
}

// Every voxel of `result` takes the brute-force nearest triangle of the scene (all triangles, no
// culling) when one is within reach (no near tie), and the interior rule (normal 0) when none is.
// Counts of the voxels checked either way.
std::pair<size_t, size_t> expect_brute_force_nearest(const Scene& scene, const Attributes& result,
                                                     const V3& grid_origin = {0, 0, 0}) {
  size_t near = 0, beyond = 0;
  for (const auto& [voxel, value] : result) {
    const V3 c{grid_origin[0] + double(voxel[0]) + 0.5, grid_origin[1] + double(voxel[1]) + 0.5,
               grid_origin[2] + double(voxel[2]) + 0.5};
    const BruteForceNearest nearest = brute_force_nearest(scene, c);
    const double best = nearest.d2, second = nearest.second_d2;
    const uint32_t best_g = nearest.geometry, best_t = nearest.triangle;
    if (best < 1 - 1e-7 && second - best > 1e-7) {
      EXPECT_EQ(value.geometry, best_g) << voxel[0] << " " << voxel[1] << " " << voxel[2];
      EXPECT_EQ(value.primitive, best_t) << voxel[0] << " " << voxel[1] << " " << voxel[2];
      ++near;
    } else if (best > 1 + 1e-7) {
      EXPECT_EQ(value.normal, (std::array<float, 3>{0, 0, 0}))
          << voxel[0] << " " << voxel[1] << " " << voxel[2];
      ++beyond;
    }
  }
  return {near, beyond};
}

// The pass skips a triangle's bricks and layers its bounds put out of reach, and gathers its
// candidates in any order: the brute-force nearest triangle still. Filled solids put voxel centres
// at every distance from the surface, also just inside and just beyond the radius; coarse,
// randomly placed meshes give long triangles at every slant, a box has faces on tile sides.
TEST(Attributes, EveryVoxelTakesTheBruteForceNearestTriangleWithinReach) {
  std::mt19937 random(1313);
  std::uniform_real_distribution<double> unit(0, 1);
  for (int round = 0; round < 2; ++round) {
    Scene scene;
    scene.meshes.push_back(test::make_sphere(
        6 + 4 * unit(random), {11 + 2 * unit(random), 12 + 2 * unit(random), 11 + 2 * unit(random)},
        10, 6));
    scene.meshes.push_back(test::make_torus(7 + unit(random), 1.5 + unit(random),
                                            {11.5 + unit(random), 12 + unit(random), 12.3}, 9, 5));
    scene.meshes.push_back(
        test::make_octahedron(4 + 3 * unit(random), {4 + unit(random), 5 + unit(random), 19.5}));
    // Faces on the tiles' sides (tile 8), where the binning decides by rounding.
    scene.meshes.push_back(test::make_box({16, 8, 8}, {24, 16, 16.0 + round}));
    for (int tile : {8, 16}) {
      const auto [near, beyond] = expect_brute_force_nearest(
          scene, attributes_of(scene, test::unit_grid(25),
                               {.target = Target::kCrosshair, .tile = tile, .fill = true},
                               {.normal = true, .primitive = true}));
      EXPECT_GT(near, 1000u);
      EXPECT_GT(beyond, 100u);
    }
  }
}

// A surface target's set voxels have their nearest geometry within the target's reach (crosshair:
// 1/2; the other segment and box targets: sqrt(3)/2), and for meshes alone the pass searches only
// that far: the same as the rule's radius of 1. Stacks of tilted planes 0.37 apart put triangles at
// every distance up to the radius of most voxels, a fine and a coarse sphere and a box add curved
// and axis-aligned surfaces; each voxel takes the brute-force nearest triangle of all (radius 1).
TEST(Attributes, SurfaceTargetsSearchTheirReachAndFindTheBruteForceNearestTriangle) {
  Scene scene;
  for (int k = 0; k < 4; ++k)
    scene.meshes.push_back(
        test::make_plane({10.3 + 0.37 * k, 11.1, 10.7}, {1, 0.31, 0.17 + 0.05 * k}, 6.5));
  scene.meshes.push_back(test::make_sphere(4.6, {17.2, 16.9, 17.4}, 30, 15));
  scene.meshes.push_back(test::make_sphere(3.3, {6.4, 17.5, 16.1}, 7, 4));
  scene.meshes.push_back(test::make_box({15, 4, 4}, {20, 9, 8.5}));
  EXPECT_EQ(detail::surface_search_radius({Target::kCrosshair}, true, false), 0.501);
  EXPECT_NEAR(detail::surface_search_radius({Target::kCrosshair, Target::kCover}, true, false),
              0.867, 1e-3);
  EXPECT_EQ(detail::surface_search_radius({Target::kCrosshair}, false, false), 1.0);
  EXPECT_EQ(detail::surface_search_radius({Target::kCrosshair}, true, true), 1.0);
  EXPECT_EQ(detail::surface_search_radius({Target::kCenter}, true, false), 1.0);
  const EngineKind automatic = EngineKind::kAuto, embree = EngineKind::kEmbree;
  for (const auto& [target, engine] :
       {std::pair{Target::kCrosshair, automatic}, std::pair{Target::kCrosshair, embree},
        std::pair{Target::kDiagonals, automatic}, std::pair{Target::kSingleDiagonal, automatic},
        std::pair{Target::kTunnelFree18, automatic}, std::pair{Target::kTunnelFree26, automatic},
        std::pair{Target::kEdges, automatic}, std::pair{Target::kCover, automatic},
        std::pair{Target::kFoam, embree}}) {
    const test::RunOptions run{.target = target, .engine = engine, .tile = 8};
    const auto [near, beyond] = expect_brute_force_nearest(
        scene, attributes_of(scene, test::unit_grid(24), run, {.normal = true, .primitive = true}));
    EXPECT_GT(near, 600u) << int(run.target);
    EXPECT_EQ(beyond, 0u) << int(run.target);  // a surface target: every voxel has a surface near
  }
  // A radius too small for its voxels (forced): the tiles with voxels it leaves without a triangle
  // are searched again with the rule's radius, so the result is radius 1's still.
  struct Forced {
    Forced() { detail::override_surface_search_radius(0.3); }
    ~Forced() { detail::override_surface_search_radius(0); }
  };
  const Forced forced;
  const auto [near, beyond] = expect_brute_force_nearest(
      scene, attributes_of(scene, test::unit_grid(24), {.target = Target::kCrosshair, .tile = 8},
                           {.normal = true, .primitive = true}));
  EXPECT_GT(near, 600u);
  EXPECT_EQ(beyond, 0u);
}

// A sheet of non-planar quads over [x0, x0 + n step] x [y0, y0 + n step], heights alternating
// between z and z + fold.
Mesh folded_quad_sheet(double x0, double y0, double z, double step, double fold, int n) {
  Mesh m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      m.positions.insert(m.positions.end(), {float(x0 + step * i), float(y0 + step * j),
                                             float(z + fold * double((i + j) % 2))});
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const uint32_t a = uint32_t(j * (n + 1) + i);
      m.quads.insert(m.quads.end(), {a, a + 1, a + uint32_t(n) + 2, a + uint32_t(n) + 1});
    }
  return m;
}

// The sweep decides most voxels by float bounds alone (one triangle's projection inside it, every
// other's lower bound beyond its distance); with colour it also takes their weights from that
// projection. Both name the same triangle everywhere, and it is the brute-force
// nearest where that is unambiguous: on a fine mesh (many triangles to a brick), with zero-area
// triangles beside it, with non-planar quads (two triangles of one primitive), and far from the
// lattice's origin (lattice coordinates near 65000, where float rounding is coarsest).
TEST(Attributes, BoundDecidedVoxelsTakeTheExactNearestTriangle) {
  Scene scene;
  scene.meshes.push_back(test::make_sphere(7.3, {12.2, 12.4, 11.9}, 56, 28));
  Mesh zero_area = test::make_triangle({3.2, 20.1, 20.3}, {3.2, 20.1, 20.3}, {6.7, 21.4, 20.9});
  const Mesh collinear = test::make_triangle({3.1, 3.3, 20.2}, {5.1, 4.3, 21.2}, {7.1, 5.3, 22.2});
  zero_area = test::merge(
      {zero_area, collinear, test::make_triangle({20, 3, 3}, {23, 4, 3.5}, {21, 6, 4})});
  scene.meshes.push_back(zero_area);
  Scene with_quads = scene;
  with_quads.meshes.push_back(folded_quad_sheet(1.3, 1.1, 22.4, 2.1, 0.7, 11));
  ASSERT_TRUE(validate(scene).ok());
  ASSERT_TRUE(validate(with_quads).ok());
  const AttributeSet no_colour{.material = true, .normal = true, .primitive = true};
  // The same scene at lattice coordinates near 65000 in x and 30000 in y (a region of a long grid).
  const V3 far_origin{-65000, -30000, 0};
  Grid far_grid = test::unit_grid(65030, 30030, 26);
  far_grid.origin = {far_origin[0], far_origin[1], far_origin[2]};
  for (bool far : {false, true})
    for (int tile : {8, 16}) {
      const Grid grid = far ? far_grid : test::unit_grid(26);
      VoxelizeOptions options =
          test::voxelize_options({.target = Target::kCrosshair, .tile = tile, .fill = true});
      if (far) options.region = VoxelRegion{{65000, 30000, 0}, {65026, 30026, 26}};
      for (const Scene* s : {&scene, &with_quads}) {
        const Attributes decided = attributes_with(*s, grid, options, no_colour);
        const Attributes exact = attributes_with(*s, grid, options, kAll);
        ASSERT_EQ(decided.size(), exact.size());
        ASSERT_GT(decided.size(), 2000u);
        for (const auto& [voxel, value] : decided) {
          const Value& e = exact.at(voxel);
          ASSERT_EQ(value.geometry, e.geometry) << voxel[0] << " " << voxel[1] << " " << voxel[2];
          ASSERT_EQ(value.primitive, e.primitive) << voxel[0] << " " << voxel[1] << " " << voxel[2];
          ASSERT_EQ(value.normal, e.normal) << voxel[0] << " " << voxel[1] << " " << voxel[2];
          ASSERT_EQ(value.material, e.material);
        }
        if (s == &scene && tile == 8) {  // the brute force knows triangles only
          const auto [near, beyond] =
              expect_brute_force_nearest(*s, decided, far ? far_origin : V3{0, 0, 0});
          EXPECT_GT(near, 500u);
          EXPECT_GT(beyond, 100u);
        }
      }
    }
}

// The sweep evaluates four voxels at once against only the brick's triangles whose reach (bounds
// grown by the radius) holds one of them, unless the brick has at most 4 or more than 64
// triangles (then against all). A box (two triangles to a face) and spheres from coarse to fine
// put every count of triangles in a brick; each voxel takes the brute-force nearest triangle, and
// bound-decided voxels (no colour) the same triangle as exact closest points (colour asked for).
TEST(Attributes, CulledAndUnculledBricksTakeTheBruteForceNearestTriangle) {
  const AttributeSet no_colour{.normal = true, .primitive = true};
  const int segments[][2] = {{0, 0}, {12, 6}, {24, 12}, {64, 32}};
  for (const auto& [around, along] : segments) {
    Scene scene;
    scene.meshes.push_back(around == 0 ? test::make_box({2.3, 2.6, 2.2}, {18.6, 18.3, 18.7})
                                       : test::make_sphere(6.6, {10.3, 10.6, 10.2}, around, along));
    ASSERT_TRUE(validate(scene).ok());
    const Grid grid = test::unit_grid(21);
    const VoxelizeOptions options =
        test::voxelize_options({.target = Target::kCrosshair, .tile = 8, .fill = true});
    const Attributes decided = attributes_with(scene, grid, options, no_colour);
    const Attributes exact = attributes_with(scene, grid, options, kAll);
    ASSERT_EQ(decided.size(), exact.size());
    for (const auto& [voxel, value] : decided)
      ASSERT_EQ(value.primitive, exact.at(voxel).primitive)
          << voxel[0] << " " << voxel[1] << " " << voxel[2] << " segments " << around;
    const auto [near, beyond] = expect_brute_force_nearest(scene, decided);
    EXPECT_GT(near, 500u) << around;
    EXPECT_GT(beyond, 100u) << around;
  }
}

// The sweep groups eight voxels where the CPU has AVX2 (x86-64-v3), else four; the test-only switch
// forces four. Both widths give every voxel the same values (so the same triangle, weights and
// colour), the brute-force nearest triangle where unambiguous: culled and unculled bricks (box,
// coarse to fine spheres), zero-area triangles and non-planar quads, tiles of 8 and 16, with and
// without colour (bound-decided voxels, exact closest points). On a machine without AVX2 both runs
// take the four-voxel path.
TEST(Attributes, EightAndFourVoxelGroupsGiveTheSameNearestTriangles) {
  if (!detail::eight_lane_sweep_available())
    GTEST_SKIP() << "no eight-voxel path in this build or on this CPU: both runs would be four";
  struct FourLanes {
    FourLanes() { detail::allow_eight_lane_sweep(false); }
    ~FourLanes() { detail::allow_eight_lane_sweep(true); }
  };
  std::vector<Scene> scenes;
  const int segments[][2] = {{0, 0}, {12, 6}, {24, 12}, {64, 32}};
  for (const auto& [around, along] : segments) {
    Scene scene;
    scene.meshes.push_back(around == 0 ? test::make_box({2.3, 2.6, 2.2}, {18.6, 18.3, 18.7})
                                       : test::make_sphere(6.6, {10.3, 10.6, 10.2}, around, along));
    scenes.push_back(scene);
  }
  Scene mixed;
  mixed.meshes.push_back(test::make_sphere(7.3, {12.2, 12.4, 11.9}, 56, 28));
  mixed.meshes.push_back(
      test::merge({test::make_triangle({3.2, 20.1, 20.3}, {3.2, 20.1, 20.3}, {6.7, 21.4, 20.9}),
                   test::make_triangle({3.1, 3.3, 20.2}, {5.1, 4.3, 21.2}, {7.1, 5.3, 22.2})}));
  mixed.meshes.push_back(folded_quad_sheet(1.3, 1.1, 22.4, 2.1, 0.7, 11));
  scenes.push_back(mixed);
  const AttributeSet no_colour{.material = true, .normal = true, .primitive = true};
  for (size_t i = 0; i < scenes.size(); ++i) {
    const Scene& scene = scenes[i];
    ASSERT_TRUE(validate(scene).ok());
    // Filled (the rule's radius) and surface only (the crosshair's smaller search radius).
    for (const auto& [tile, fill] : {std::pair{8, true}, std::pair{16, true}, std::pair{8, false}})
      for (const AttributeSet* set : {&no_colour, &kAll}) {
        const VoxelizeOptions options =
            test::voxelize_options({.target = Target::kCrosshair, .tile = tile, .fill = fill});
        const Grid grid = test::unit_grid(26);
        const Attributes eight = attributes_with(scene, grid, options, *set);
        Attributes four;
        {
          const FourLanes forced;
          four = attributes_with(scene, grid, options, *set);
        }
        ASSERT_EQ(eight.size(), four.size());
        ASSERT_GT(eight.size(), fill ? 1000u : 300u);
        for (const auto& [voxel, value] : eight)
          ASSERT_EQ(value, four.at(voxel)) << voxel[0] << " " << voxel[1] << " " << voxel[2]
                                           << " scene " << i << " tile " << tile;
        if (i + 1 < scenes.size()) {  // the brute force knows triangles only
          const auto [near, beyond] = expect_brute_force_nearest(scene, eight);
          EXPECT_GT(near, fill ? 500u : 250u) << i;
          if (fill) {
            EXPECT_GT(beyond, 100u) << i;
          }
        }
      }
  }
}

// A tiny triangle centred on c facing point q (its nearest point from q is c).
Mesh tiny_triangle_facing(const V3& c, const V3& q) {
  V3 n = minus(q, c);
  const V3 u0 = std::fabs(n[0]) < 0.9 ? V3{1, 0, 0} : V3{0, 1, 0};
  V3 u = cross(n, u0), v = cross(n, u);
  const double lu = std::sqrt(dot(u, u)), lv = std::sqrt(dot(v, v));
  auto at = [&](double a, double b) {
    return Vec3d{c[0] + 0.02 * (a * u[0] / lu + b * v[0] / lv),
                 c[1] + 0.02 * (a * u[1] / lu + b * v[1] / lv),
                 c[2] + 0.02 * (a * u[2] / lu + b * v[2] / lv)};
  };
  return test::make_triangle(at(1, 0), at(-0.5, 0.87), at(-0.5, -0.87));
}

// The pass reads a neighbouring tile's bin only when the tile has set voxels in its outermost
// layer across every side between them. Tiny triangles just across a tile corner or edge, beyond
// the binning's margin (1/64) and so in no other tile's bin, are the nearest triangles of corner
// and edge voxels of a big filled box.
TEST(Attributes, TrianglesJustAcrossATileCornerOrEdgeAreFound) {
  Scene scene;
  scene.meshes.push_back(test::make_box({1.3, 1.2, 1.4}, {30.6, 30.7, 30.5}));
  // The point and the voxel it is nearest: across corners of the tiles (8: both; 16: the second)
  // and across their edges (along z, along x).
  const std::pair<V3, Voxel> cases[] = {{{7.94, 7.94, 7.94}, {8, 8, 8}},
                                        {{16.06, 16.06, 16.06}, {15, 15, 15}},
                                        {{7.85, 7.85, 12.5}, {8, 8, 12}},
                                        {{15.85, 15.85, 20.5}, {16, 16, 20}},
                                        {{20.5, 16.15, 15.85}, {20, 15, 16}}};
  for (const auto& [c, voxel] : cases) {
    const V3 q{double(voxel[0]) + 0.5, double(voxel[1]) + 0.5, double(voxel[2]) + 0.5};
    scene.meshes.push_back(tiny_triangle_facing(c, q));
  }
  ASSERT_TRUE(validate(scene).ok());
  for (int tile : {8, 16}) {
    const Attributes result = attributes_of(
        scene, test::unit_grid(32), {.target = Target::kCrosshair, .tile = tile, .fill = true},
        {.normal = true, .primitive = true});
    for (size_t i = 0; i < std::size(cases); ++i) {
      ASSERT_TRUE(result.count(cases[i].second)) << i;
      EXPECT_EQ(result.at(cases[i].second).geometry, uint32_t(i + 1)) << i << " tile " << tile;
    }
    const auto [near, beyond] = expect_brute_force_nearest(scene, result);
    EXPECT_GT(near, 1000u);
    EXPECT_GT(beyond, 1000u);
  }
}

TEST(Attributes, CurvesTakeTheirIndexAndInterpolatedColours) {
  Scene scene;
  scene.meshes.push_back(test::make_box({2.5, 12.5, 2.5}, {8.5, 18.5, 8.5}));
  Curves c;
  c.basis = Curves::Basis::kLinear;
  c.points = {2.25f, 5.5f, 5.5f, 0.1f, 20.25f, 5.5f, 5.5f, 0.1f};
  c.segments = {0};
  c.colors = {1, 0, 0, 1, 0, 0, 1, 1};
  scene.curves.push_back(c);
  ASSERT_TRUE(validate(scene).ok());
  const Attributes result = attributes_of(scene, test::unit_grid(24), test::RunOptions{});
  size_t on_curve = 0;
  for (const auto& [v, value] : result) {
    if (value.geometry == 0) continue;  // the box
    EXPECT_EQ(value.geometry, 1u);      // after the one mesh, in the scene's geometry order
    EXPECT_EQ(value.primitive, 0u);
    EXPECT_EQ(value.normal, (std::array<float, 3>{0, 0, 0}));
    // The colour interpolated at the nearest point of the line (t from x), within sampling.
    const double t = std::clamp((double(v[0]) + 0.5 - 2.25) / 18.0, 0.0, 1.0);
    const std::array<float, 4> got = unpack_rgba8(value.color);
    EXPECT_NEAR(got[0], 1 - t, 0.03) << v[0];
    EXPECT_NEAR(got[2], t, 0.03) << v[0];
    ++on_curve;
  }
  EXPECT_GE(on_curve, 18u);
}

TEST(Attributes, OverlappingSolidsTakeTheNearestContainingShellBelow) {
  const std::vector<std::pair<Vec3d, Vec3d>> extents = {{{2.2, 2.3, 2.1}, {18.6, 18.7, 20.4}},
                                                        {{9.1, 9.3, 8.8}, {29.7, 28.6, 29.3}}};
  expect_solid_labels(boxes(extents), extents, 32);
}

// A scene with a textured mesh, a box with per-face materials and a torus, on 40^3.
Scene mixed_scene() {
  Scene scene;
  scene.meshes.push_back(textured_sphere(8.3, {12.2, 11.7, 12.4}));
  Mesh box = test::make_box({22.5, 4.25, 6.5}, {35.5, 18.5, 30.25});
  for (size_t f = 0; f < box.triangle_count(); ++f) box.face_materials.push_back(uint32_t(f % 3));
  scene.meshes.push_back(box);
  scene.meshes.push_back(test::make_torus(9, 3, {18.3, 28.1, 20.2}, 32, 16));
  scene.meshes.back().material = 2;
  scene.materials.resize(3);
  scene.materials[1].base_color_texture = std::make_shared<GradientTexture>();
  scene.materials[2].base_color = {0.2f, 0.4f, 0.8f, 1};
  scene.meshes[0].material = 1;
  return scene;
}

TEST(Attributes, IdenticalAcrossThreadsTileSizesAndEngines) {
  const Scene scene = mixed_scene();
  ASSERT_TRUE(validate(scene).ok());
  const Grid grid = test::unit_grid(40);
  for (bool fill : {false, true}) {
    const Attributes reference = attributes_of(
        scene, grid, {.engine = EngineKind::kEmbree, .threads = 1, .tile = 128, .fill = fill});
    ASSERT_GT(reference.size(), 1000u);
    for (EngineKind engine : {EngineKind::kEmbree, EngineKind::kProjection})
      for (int threads : {1, 2})
        for (int tile : {8, 32, 128}) {
          const Attributes a = attributes_of(
              scene, grid, {.engine = engine, .threads = threads, .tile = tile, .fill = fill});
          EXPECT_TRUE(a == reference) << engine_name(engine) << " threads " << threads << " tile "
                                      << tile << " fill " << fill;
        }
  }
}

// Texture colours from shown mip levels (io's textures, which the pass looks up itself), with and
// without vertex colours, on a mesh fine enough that bricks hold several triangles and coarse
// enough that most voxels are decided by the sweep's bounds (weights from the plane projection)
// while some are not (the exact closest point): the same for any thread count, tile size and
// engine.
TEST(Attributes, TextureColoursAreIdenticalAcrossThreadsTileSizesAndEngines) {
  Scene scene;
  scene.meshes.push_back(textured_sphere(13.1, {17.2, 16.7, 17.4}));
  scene.meshes.push_back(textured_sphere(7.7, {17.5, 17.1, 16.9}));
  scene.meshes[1].colors.clear();
  Material mat;
  mat.base_color_texture = noise_texture(37, 23);
  mat.uv_transform = {2.3f, 0.1f, 0.2f, -0.1f, 1.7f, 0.1f};
  scene.materials = {Material{}, mat};
  scene.meshes[0].material = scene.meshes[1].material = 1;
  ASSERT_TRUE(validate(scene).ok());
  const Grid grid = test::unit_grid(35);
  const Attributes reference =
      attributes_of(scene, grid, {.engine = EngineKind::kEmbree, .threads = 1, .tile = 128});
  ASSERT_GT(reference.size(), 2000u);
  for (EngineKind engine : {EngineKind::kEmbree, EngineKind::kProjection})
    for (int threads : {1, 2})
      for (int tile : {8, 16, 128}) {
        const Attributes a =
            attributes_of(scene, grid, {.engine = engine, .threads = threads, .tile = tile});
        EXPECT_TRUE(a == reference)
            << engine_name(engine) << " threads " << threads << " tile " << tile;
      }
}

// Without colour the pass takes a triangle's value once for all its voxels (a fast path): every
// subset must give exactly the values the full set gives, with shapes mixed in or not.
TEST(Attributes, EverySubsetHasTheFullSetsValues) {
  Scene scene = mixed_scene();
  Analytic sphere;
  sphere.a = 4.6;
  sphere.transform = Affine::translation({30.2, 30.4, 10.1});
  sphere.material = 2;
  scene.analytic.push_back(sphere);
  ASSERT_TRUE(validate(scene).ok());
  const Grid grid = test::unit_grid(40);
  const AttributeSet subsets[] = {{.material = true}, {.normal = true, .primitive = true}};
  for (bool fill : {false, true})
    for (bool with_shapes : {false, true}) {
      Scene s = scene;
      if (!with_shapes) s.analytic.clear();
      const test::RunOptions run{.fill = fill};
      const Attributes full = attributes_of(s, grid, run);
      ASSERT_GT(full.size(), 1000u);
      for (const AttributeSet& set : subsets) {
        const Attributes part = attributes_of(s, grid, run, set);
        ASSERT_EQ(part.size(), full.size());
        for (const auto& [voxel, value] : part) {
          const Value& f = full.at(voxel);
          const std::string where = attributes_name(set) + " fill " + std::to_string(fill) +
                                    " shapes " + std::to_string(with_shapes);
          if (set.material) {
            ASSERT_EQ(value.material, f.material) << where;
          }
          if (set.normal) {
            ASSERT_EQ(value.normal, f.normal) << where;
          }
          if (set.primitive) {
            ASSERT_EQ(value.geometry, f.geometry) << where;
            ASSERT_EQ(value.primitive, f.primitive) << where;
          }
        }
      }
    }
}

TEST(Attributes, ARegionIsTheWholeResultRestricted) {
  const Scene scene = mixed_scene();
  const Grid grid = test::unit_grid(40);
  const VoxelizeOptions whole = test::voxelize_options({.tile = 16, .fill = true});
  const Attributes all = attributes_with(scene, grid, whole);
  VoxelizeOptions part = whole;
  part.region = VoxelRegion{{5, 9, 11}, {30, 27, 33}};
  const Attributes some = attributes_with(scene, grid, part);
  Attributes expected;
  for (const auto& [v, value] : all)
    if (v[0] >= 5 && v[0] < 30 && v[1] >= 9 && v[1] < 27 && v[2] >= 11 && v[2] < 33)
      expected.emplace(v, value);
  ASSERT_GT(expected.size(), 100u);
  EXPECT_TRUE(some == expected);
}

// Without attributes the tiles carry none; with them the bits are the same.
class BitsSink final : public VoxelSink {
 public:
  void consume(TileBricks&& tile) override {
    if (tile.attributes.bytes() > 0) ++with_attributes;
    for (const Brick& b : tile.bricks) bricks.push_back(b);
  }
  std::vector<Brick> bricks;
  size_t with_attributes = 0;
};

TEST(Attributes, TheOneBitResultIsUnchangedByAttributes) {
  const Scene scene = mixed_scene();
  const Grid grid = test::unit_grid(40);
  for (Target target : {Target::kCrosshair, Target::kCover, Target::kCenter, Target::kTunnelFree26})
    for (bool fill : {false, true}) {
      if (fill && target == Target::kCenter) continue;
      VoxelizeOptions o =
          test::voxelize_options({.target = target, .threads = 2, .tile = 16, .fill = fill});
      BitsSink plain, attributed;
      voxelize(scene, grid, o, plain);
      o.attributes = kAll;
      voxelize(scene, grid, o, attributed);
      EXPECT_EQ(plain.with_attributes, 0u);
      EXPECT_GT(attributed.with_attributes, 0u);
      ASSERT_EQ(plain.bricks.size(), attributed.bricks.size()) << target_info(target).name;
      for (size_t i = 0; i < plain.bricks.size(); ++i) {
        EXPECT_EQ(plain.bricks[i].coord.x, attributed.bricks[i].coord.x);
        EXPECT_EQ(plain.bricks[i].coord.y, attributed.bricks[i].coord.y);
        EXPECT_EQ(plain.bricks[i].coord.z, attributed.bricks[i].coord.z);
        EXPECT_EQ(plain.bricks[i].mask, attributed.bricks[i].mask);
      }
    }
}

TEST(Attributes, InstancesTakeTheirMaterialOverrideAndOutwardNormals) {
  Scene scene;
  Mesh box = test::make_box({-4, -4, -4}, {4, 4, 4});
  for (size_t f = 0; f < box.triangle_count(); ++f) box.face_materials.push_back(1 + f % 2);
  scene.prototypes.push_back(box);
  scene.materials.resize(4);
  Instance plain{0, Affine::translation({10.3, 10.2, 10.1}), std::nullopt};
  // Mirrored along x: the winding flips, the normal still points out of the box.
  Instance mirrored{0, Affine::scaling({-1, 1, 1}).then(Affine::translation({26.2, 10.4, 10.3})),
                    3};
  scene.instances = {plain, mirrored};
  ASSERT_TRUE(validate(scene).ok());
  const Attributes result = attributes_of(scene, test::unit_grid(36), {.tile = 16});
  const Vec3d centres[2] = {{10.3, 10.2, 10.1}, {26.2, 10.4, 10.3}};
  size_t seen[2] = {0, 0};
  for (const auto& [v, value] : result) {
    ASSERT_LT(value.geometry, 2u);
    const Vec3d& ctr = centres[value.geometry];
    const V3 d{double(v[0]) + 0.5 - ctr.x, double(v[1]) + 0.5 - ctr.y, double(v[2]) + 0.5 - ctr.z};
    if (value.geometry == 1)
      EXPECT_EQ(value.material, 3u);
    else
      EXPECT_EQ(value.material, 1 + value.primitive % 2);
    EXPECT_LT(value.primitive, 12u);
    // An axis-aligned unit normal pointing away from the box's centre.
    const double along = value.normal[0] * d[0] + value.normal[1] * d[1] + value.normal[2] * d[2];
    EXPECT_GT(along, 2.0) << v[0] << " " << v[1] << " " << v[2];
    ++seen[value.geometry];
  }
  EXPECT_GT(seen[0], 100u);
  EXPECT_GT(seen[1], 100u);
}

TEST(Attributes, AnalyticPrimitivesTakeTheirMaterialAndRadialNormals) {
  Scene scene;
  Analytic sphere;
  sphere.a = 7.2;
  sphere.transform = Affine::translation({12.3, 12.1, 11.8});
  sphere.material = 1;
  scene.analytic.push_back(sphere);
  scene.materials.resize(2);
  scene.materials[1].base_color = {0.3f, 0.6f, 0.9f, 1};
  const Attributes result = attributes_of(scene, test::unit_grid(25), test::RunOptions{});
  ASSERT_GT(result.size(), 200u);
  for (const auto& [v, value] : result) {
    EXPECT_EQ(value.geometry, 0u);
    EXPECT_EQ(value.material, 1u);
    EXPECT_EQ(value.color, pack_rgba8(scene.materials[1].base_color));
    const V3 d{double(v[0]) + 0.5 - 12.3, double(v[1]) + 0.5 - 12.1, double(v[2]) + 0.5 - 11.8};
    const double len = std::sqrt(dot(d, d));
    const double along =
        (value.normal[0] * d[0] + value.normal[1] * d[1] + value.normal[2] * d[2]) / len;
    EXPECT_GT(along, 0.9);
  }
}

// The smallest budget the one-bit job fits in: there the attributes' bytes must not fit.
TEST(Attributes, AttributeBytesCountAgainstTheMemoryBudget) {
  Scene scene;
  scene.meshes.push_back(textured_sphere(9.3, {12.2, 11.7, 12.4}));
  const Grid grid = test::unit_grid(25);
  VoxelizeOptions o = test::voxelize_options({.threads = 1, .tile = 8});
  auto fits = [&](uint64_t budget, const AttributeSet& set) {
    o.memory_budget = budget;
    try {
      attributes_with(scene, grid, o, set);
      return true;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), StatusCode::kResourceExhausted);
      EXPECT_NE(std::string(e.what()).find("memory_budget"), std::string::npos) << e.what();
      return false;
    }
  };
  uint64_t lo = 0, hi = uint64_t{1} << 30;  // lo does not fit, hi does
  while (hi - lo > 1) {
    const uint64_t mid = lo + (hi - lo) / 2;
    (fits(mid, {}) ? hi : lo) = mid;
  }
  EXPECT_FALSE(fits(hi, {.material = true}));
  EXPECT_TRUE(fits(hi, {}));
}

// The message of a refused scene.
std::string refusal(const Scene& scene) {
  const Status s = validate(scene);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  return s.message();
}

TEST(Attributes, BadAttributeInputIsRefusedNamingTheField) {
  Scene base;
  base.meshes.push_back(test::make_box({1, 1, 1}, {5, 5, 5}));
  base.meshes[0].name = "cube";
  const size_t verts = base.meshes[0].vertex_count();
  {
    Scene s = base;
    s.meshes[0].uvs.assign(2 * verts, 0.5f);
    s.meshes[0].uvs[7] = std::nanf("");
    const std::string m = refusal(s);
    EXPECT_NE(m.find("cube"), std::string::npos) << m;
    EXPECT_NE(m.find("uvs[7]"), std::string::npos) << m;
    EXPECT_NE(m.find("vertex 3"), std::string::npos) << m;
  }
  {
    Scene s = base;
    s.meshes[0].colors.assign(3 * verts, 1.0f);
    EXPECT_NE(refusal(s).find("colors"), std::string::npos);
  }
  {
    Scene s = base;
    s.meshes[0].face_materials = {0, 0};
    EXPECT_NE(refusal(s).find("face_materials"), std::string::npos);
  }
  {
    Scene s = base;
    s.materials.resize(2);
    s.meshes[0].face_materials.assign(12, 1);
    s.meshes[0].face_materials[5] = 2;
    const std::string m = refusal(s);
    EXPECT_NE(m.find("scene.meshes[0]"), std::string::npos) << m;
    EXPECT_NE(m.find("face_materials[5] = 2"), std::string::npos) << m;
  }
  {
    Scene s = base;  // no materials: only index 0 is valid
    s.meshes[0].material = 1;
    EXPECT_NE(refusal(s).find("scene.meshes[0] ('cube').material = 1"), std::string::npos);
  }
  {
    Scene s = base;
    s.prototypes.push_back(base.meshes[0]);
    s.instances.push_back({0, Affine{}, 4});
    EXPECT_NE(refusal(s).find("scene.instances[0].material = 4"), std::string::npos);
  }
  {
    Scene s = base;
    s.materials.resize(1);
    s.materials[0].base_color[2] = std::nanf("");
    EXPECT_NE(refusal(s).find("scene.materials[0].base_color[2]"), std::string::npos);
  }
  {
    Scene s = base;
    Analytic a;
    s.analytic.push_back(a);
    s.primitives.push_back(make_primitive(a));
    s.primitive_materials = {0, 0};
    EXPECT_NE(refusal(s).find("primitive_materials"), std::string::npos);
    s.primitive_materials = {0};
    s.analytic[0].material = 9;
    EXPECT_NE(refusal(s).find("scene.analytic[0].material = 9"), std::string::npos);
  }
  {
    Scene s = base;
    Curves c;
    c.basis = Curves::Basis::kLinear;
    c.points = {1, 1, 1, 0.1f, 2, 2, 2, 0.1f};
    c.segments = {0};
    c.colors = {1, 1, 1};
    s.curves.push_back(c);
    EXPECT_NE(refusal(s).find("colors"), std::string::npos);
  }
}

}  // namespace
}  // namespace topovox
