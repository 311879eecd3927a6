// Properties of the .png preview's pictures (core/io/src/export_png_render.cpp), pixel by pixel:
// the three-quarter view shows at each pixel's sample point the nearest exposed voxel face, as a
// brute-force ray through every voxel of small random sets finds it, whichever way it is cast
// (column-top tables or brick walk, which agree to the bit), and the slice picture shows the voxel
// under each pixel centre.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "export_formats.h"
#include "export_png_render.h"
#include "io/attributed_set.h"

namespace topovox {
namespace {

using io::detail::PreviewCamera;
using io::detail::PreviewPixels;
using test::Voxel;

constexpr double kUnclear = 1e-6;  // lattice units: a sample this near an edge or a tie is unclear

// A unique colour per voxel (alpha 255), so that a pixel's colour names its voxel.
uint32_t id_colour(const Voxel& v) {
  return 0xFF000000u | uint32_t((v[0] + 100) & 0xFF) | uint32_t((v[1] + 100) & 0xFF) << 8 |
         uint32_t((v[2] + 100) & 0xFF) << 16;
}

// `voxels` (coordinates in [0, 256)) as a set in tiles of `tile`, moved by `shift` bricks
// (negative coordinates), with the id colour when `colour`.
VoxelSet make_set(const std::set<Voxel>& voxels, int64_t tile, bool colour,
                  const std::array<int32_t, 3>& shift) {
  Grid g;
  g.dims = {256, 256, 256};
  const std::array<int64_t, 3> by = {8 * shift[0], 8 * shift[1], 8 * shift[2]};
  const auto values = test::with_color([&](const Voxel& v) {
    return id_colour({v[0] + by[0], v[1] + by[1], v[2] + by[2]});
  });
  const VoxelSet placed =
      colour ? test::attributed_set(g, voxels, test::attributes("color"), tile, values)
             : test::attributed_set(g, voxels, AttributeSet{}, tile);
  VoxelSet moved(g);
  for (TileBricks t : placed.tiles()) {
    for (Brick& b : t.bricks)
      b.coord = {b.coord.x + shift[0], b.coord.y + shift[1], b.coord.z + shift[2]};
    moved.append(std::move(t));
  }
  return moved;
}

std::set<Voxel> moved_voxels(const std::set<Voxel>& voxels, const std::array<int32_t, 3>& shift) {
  std::set<Voxel> out;
  for (const Voxel& v : voxels)
    out.insert({v[0] + 8 * shift[0], v[1] + 8 * shift[1], v[2] + 8 * shift[2]});
  return out;
}

// Random voxels in the box [lo, lo + extent)^3: `count` of them, plus a solid block when dense.
std::set<Voxel> random_voxels(uint32_t seed, int64_t lo, int64_t extent, int count, bool dense) {
  std::set<Voxel> out;
  uint64_t s = seed * 0x9E3779B97F4A7C15ull + 7;
  const auto next = [&] {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return lo + int64_t((s >> 33) % uint64_t(extent));
  };
  for (int n = 0; n < count; ++n) out.insert({next(), next(), next()});
  if (dense)
    for (const Voxel& v : test::box_voxels({lo + 2, lo + 1, lo + 3}, {lo + 9, lo + 7, lo + 8}))
      out.insert(v);
  return out;
}

// What a pixel shows by brute force: every exposed face of every voxel is met by the line of
// sight through the sample point, solved in lattice coordinates independently of the renderer's
// parallelograms. clear is false when the sample lies within kUnclear of a face's edge or the two
// nearest faces are within kUnclear in depth: there rounding decides.
struct Expected {
  bool clear = true;
  uint8_t face = 0;
  double depth = -INFINITY;
  Voxel voxel{};
};

struct Face {
  Voxel voxel;
  uint8_t kind;  // 1 +x, 2 +y, 3 +z
};

// The faces the camera can see: +x, +y, +z faces whose neighbour in that direction is empty.
std::vector<Face> exposed_faces(const std::set<Voxel>& voxels) {
  std::vector<Face> out;
  for (const Voxel& v : voxels)
    for (uint8_t kind = 1; kind <= 3; ++kind) {
      Voxel next = v;
      ++next[size_t(kind - 1)];
      if (!voxels.count(next)) out.push_back({v, kind});
    }
  return out;
}

Expected brute_force(const std::vector<Face>& faces, const PreviewCamera& c, double sx, double sy) {
  // The line of sight: a = y - x and b = 2z - x - y are fixed along it, x + y + z is the depth.
  const double a = (sx - c.origin_x) / (c.scale * PreviewCamera::kInvSqrt2);
  const double b = (c.origin_y - sy) / (c.scale * PreviewCamera::kInvSqrt6);
  Expected best;
  double second = -INFINITY;  // depth of the nearest other face the sample is in or near
  for (const auto& [v, face] : faces) {
    const double i = double(v[0]), j = double(v[1]), k = double(v[2]);
    double x, y, z;
    if (face == 1) {
      x = i + 1;
      y = a + x;
      z = (b + x + y) / 2;
    } else if (face == 2) {
      y = j + 1;
      x = y - a;
      z = (b + x + y) / 2;
    } else {
      z = k + 1;
      y = (2 * z - b + a) / 2;
      x = (2 * z - b - a) / 2;
    }
    const double p[3] = {x, y, z}, lo[3] = {i, j, k};
    double margin = INFINITY;  // how far inside the face's square (negative: outside)
    for (int axis = 0; axis < 3; ++axis) {
      if (axis == face - 1) continue;
      margin = std::min({margin, p[axis] - lo[axis], lo[axis] + 1 - p[axis]});
    }
    if (margin < -kUnclear) continue;
    const double depth = x + y + z;
    const bool inside = margin > kUnclear;
    if (!inside || depth <= best.depth) {
      second = std::max(second, depth);
      if (!inside && depth > best.depth - kUnclear) best.clear = false;
      continue;
    }
    second = std::max(second, best.depth);
    best.face = face;
    best.depth = depth;
    best.voxel = v;
  }
  if (best.face && best.depth - second <= kUnclear) best.clear = false;
  return best;
}

struct Case {
  uint32_t seed;
  int count;
  bool dense;
  int size;  // image width; the height is 3/4 of it
  std::array<int32_t, 3> shift;
};

constexpr io::detail::PreviewCasting kCastings[] = {io::detail::PreviewCasting::kColumnTops,
                                                    io::detail::PreviewCasting::kBrickWalk};

std::string casting_name(io::detail::PreviewCasting casting) {
  return casting == io::detail::PreviewCasting::kColumnTops ? "column tops" : "brick walk";
}

// Renders `local` moved by `shift` bricks with `casting` into a width x (3/4 width) picture and
// checks every clear pixel against the brute force, that at most 1% of the pixels are unclear and
// that more than `min_drawn` (default 1% of them) show a voxel.
void expect_view_matches_brute_force(const std::set<Voxel>& local,
                                     const std::array<int32_t, 3>& shift, int width, bool colour,
                                     io::detail::PreviewCasting casting, int min_drawn = -1) {
  SCOPED_TRACE(casting_name(casting) + (colour ? ", colour" : ""));
  const std::set<Voxel> voxels = moved_voxels(local, shift);
  const std::vector<Face> faces = exposed_faces(voxels);
  const int height = width * 3 / 4;
  const PreviewPixels pixels =
      io::detail::render_preview(make_set(local, 8, colour, shift), width, height, casting);
  ASSERT_EQ(pixels.face.size(), size_t(width) * size_t(height));
  ASSERT_EQ(pixels.color.empty(), !colour);
  int unclear = 0, drawn = 0, mismatches = 0;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      double sx, sy;
      pixels.camera.sample(x, y, sx, sy);
      const Expected e = brute_force(faces, pixels.camera, sx, sy);
      const size_t p = size_t(y) * size_t(width) + size_t(x);
      if (!e.clear) {
        ++unclear;
        continue;
      }
      drawn += e.face != 0;
      const bool same = pixels.face[p] == e.face &&
                        (e.face == 0 || std::abs(pixels.depth[p] - e.depth) < 1e-6) &&
                        (!colour || e.face == 0 || pixels.color[p] == id_colour(e.voxel));
      if (!same && ++mismatches <= 5)
        ADD_FAILURE() << "pixel " << x << "," << y << ": face " << int(pixels.face[p]) << " depth "
                      << pixels.depth[p] << ", expected face " << int(e.face) << " depth "
                      << e.depth << " of voxel " << e.voxel[0] << "," << e.voxel[1] << ","
                      << e.voxel[2];
    }
  EXPECT_EQ(mismatches, 0);
  EXPECT_GT(drawn, min_drawn >= 0 ? min_drawn : width * height / 100);
  EXPECT_LE(unclear * 100, width * height) << unclear << " unclear pixels";
}

void expect_view_matches_brute_force(const Case& c, bool colour) {
  SCOPED_TRACE("seed " + std::to_string(c.seed));
  for (const io::detail::PreviewCasting casting : kCastings)
    expect_view_matches_brute_force(random_voxels(c.seed, 3, 20, c.count, c.dense), c.shift, c.size,
                                    colour, casting);
}

const Case kCases[] = {
    {1, 40, false, 64, {0, 0, 0}},     // sparse, voxels of about a pixel (jittered samples)
    {2, 300, true, 64, {-3, -1, -2}},  // dense, negative coordinates
    {3, 12, false, 160, {-1, 2, -5}},  // sparse, several pixels per voxel (pixel centres)
    {4, 200, true, 160, {0, -4, 0}},   // dense, pixel centres
    {5, 120, true, 40, {-2, -2, -2}},  // voxels under a pixel
};

TEST(PngPreview, EachPixelShowsTheNearestExposedFaceAsABruteForceRayFindsIt) {
  for (const Case& c : kCases) expect_view_matches_brute_force(c, false);
}

TEST(PngPreview, EachPixelShowsTheColourOfTheVoxelWhoseFaceItShows) {
  for (const Case& c : kCases) expect_view_matches_brute_force(c, true);
}

// Walls across each axis, several bricks apart and holed at random, behind one another: a line of
// sight crosses many bricks, of several brick columns, before and after the voxel it sees; the
// holes let farther walls show through. Then a hollow box spanning bricks (its far inner walls
// hidden) and voxels scattered so far apart that each is much smaller than a pixel.
TEST(PngPreview, NearerVoxelsHideFartherOnesAcrossBricksAlongEveryAxis) {
  for (int axis = 0; axis < 3; ++axis) {
    SCOPED_TRACE("walls across " + std::string(1, "xyz"[axis]));
    std::set<Voxel> walls;
    uint64_t s = 77 + uint64_t(axis);
    for (const int64_t at : {3, 13, 22, 31})
      for (int64_t u = 1; u < 17; ++u)
        for (int64_t v = 1; v < 17; ++v) {
          s = s * 6364136223846793005ull + 1442695040888963407ull;
          if ((s >> 61) == 0) continue;  // a hole in one of 8
          Voxel w;
          w[size_t(axis)] = at;
          w[size_t((axis + 1) % 3)] = u;
          w[size_t((axis + 2) % 3)] = v;
          walls.insert(w);
        }
    for (const auto casting : kCastings) {
      expect_view_matches_brute_force(walls, {-1, 0, -2}, 48, true, casting);
      expect_view_matches_brute_force(walls, {0, 0, 0}, 20, false, casting);
    }
  }
  std::set<Voxel> box;
  for (const Voxel& v : test::box_voxels({2, 3, 1}, {22, 19, 25}))
    if (v[0] == 2 || v[0] == 21 || v[1] == 3 || v[1] == 18 || v[2] == 1 || v[2] == 24)
      box.insert(v);
  const std::set<Voxel> scattered = random_voxels(21, 0, 250, 400, false);
  for (const auto casting : kCastings) {
    expect_view_matches_brute_force(box, {1, -1, 0}, 56, true, casting);
    expect_view_matches_brute_force(scattered, {0, 0, 0}, 100, true, casting, 20);
  }
}

// The two ways of casting see the same voxel at every pixel, to the bit, on sets with voxels from
// several pixels wide to far under a pixel (the brute force checks each against the geometry).
TEST(PngPreview, ColumnTopsAndBrickWalkShowTheSamePicture) {
  const struct {
    uint32_t seed;
    int64_t extent;
    int count;
    int width;
  } cases[] = {{31, 40, 3000, 300}, {32, 120, 20000, 200}, {33, 250, 4000, 60}, {34, 16, 300, 500}};
  for (const auto& c : cases) {
    SCOPED_TRACE("seed " + std::to_string(c.seed));
    const VoxelSet set =
        make_set(random_voxels(c.seed, 0, c.extent, c.count, true), 16, true, {-1, 2, 0});
    const PreviewPixels tops = io::detail::render_preview(set, c.width, c.width * 2 / 3,
                                                          io::detail::PreviewCasting::kColumnTops);
    const PreviewPixels walk = io::detail::render_preview(set, c.width, c.width * 2 / 3,
                                                          io::detail::PreviewCasting::kBrickWalk);
    const PreviewPixels chosen = io::detail::render_preview(set, c.width, c.width * 2 / 3);
    EXPECT_TRUE(tops.face == walk.face);
    EXPECT_TRUE(tops.depth == walk.depth);
    EXPECT_TRUE(tops.color == walk.color);
    EXPECT_TRUE(tops.face == chosen.face);
    EXPECT_TRUE(tops.depth == chosen.depth);
    EXPECT_GT(std::count(tops.face.begin(), tops.face.end(), 0), 0);
    EXPECT_LT(std::count(tops.face.begin(), tops.face.end(), 0), ptrdiff_t(tops.face.size()));
  }
}

TEST(PngPreview, ViewIsTheSameForAnyTilingAndThreadCount) {
  const std::set<Voxel> voxels = random_voxels(9, 0, 40, 900, true);
  const PreviewPixels a =
      io::detail::render_preview(make_set(voxels, 8, true, {-2, 0, -1}), 120, 90);
  const PreviewPixels b =
      io::detail::render_preview(make_set(voxels, 32, true, {-2, 0, -1}), 120, 90);
  const PreviewPixels c = [&] {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    return io::detail::render_preview(make_set(voxels, 16, true, {-2, 0, -1}), 120, 90);
  }();
  for (const PreviewPixels* other : {&b, &c}) {
    EXPECT_TRUE(a.face == other->face);
    EXPECT_TRUE(a.depth == other->depth);
    EXPECT_TRUE(a.color == other->color);
    EXPECT_EQ(io::detail::shade_preview(a), io::detail::shade_preview(*other));
  }
}

TEST(PngPreview, EmptySetIsAllBackground) {
  Grid g;
  g.dims = {4, 4, 4};
  const PreviewPixels pixels = io::detail::render_preview(VoxelSet(g), 30, 20);
  for (uint8_t f : pixels.face) EXPECT_EQ(f, 0);
  const auto rgb = io::detail::shade_preview(pixels);
  ASSERT_EQ(rgb.size(), size_t(30 * 20 * 3));
  for (size_t p = 0; p < 30 * 20; ++p)
    EXPECT_EQ((std::array<uint8_t, 3>{rgb[3 * p], rgb[3 * p + 1], rgb[3 * p + 2]}),
              (std::array<uint8_t, 3>{238, 240, 243}));
}

// The slice picture against a direct lookup: every pixel whose centre is clearly inside a cell of
// the layer shows that voxel (its colour, else its material's colour, else the base colour; empty
// voxels white), the background outside the grid; on random grids, every axis, chosen and middle
// layers, with and without attributes.
TEST(PngPreview, SlicePixelsShowTheVoxelUnderTheirCentre) {
  const std::array<int64_t, 3> dims_of[] = {{13, 7, 22}, {30, 30, 5}, {9, 17, 12}};
  const char* attribute_lists[] = {"", "color", "material", "color,material"};
  uint32_t seed = 11;
  for (const auto& dims : dims_of)
    for (const char* list : attribute_lists)
      for (int axis = 0; axis < 3; ++axis)
        for (const int64_t layer : {int64_t{-1}, int64_t{0}, dims[size_t(axis)] - 1}) {
          SCOPED_TRACE(std::string(list) + " axis " + std::to_string(axis) + " layer " +
                       std::to_string(layer));
          Grid g;
          g.dims = dims;
          std::set<Voxel> voxels;
          uint64_t s = ++seed;
          for (int64_t i = 0; i < dims[0]; ++i)
            for (int64_t j = 0; j < dims[1]; ++j)
              for (int64_t k = 0; k < dims[2]; ++k) {
                s = s * 6364136223846793005ull + 1442695040888963407ull;
                if ((s >> 60) < 7) voxels.insert({i, j, k});
              }
          const AttributeSet which = *list ? test::attributes(list) : AttributeSet{};
          const VoxelSet set = test::attributed_set(g, voxels, which, 8);
          io::PngOptions options{97, 61};
          options.slice_axis = axis;
          options.slice = layer;
          const auto rgb = io::detail::render_slice(set, options, "slice.png");
          ASSERT_EQ(rgb.size(), size_t(97 * 61 * 3));
          const int u_axis = axis == 0 ? 1 : axis == 1 ? 2 : 0;
          const int v_axis = axis == 0 ? 2 : axis == 1 ? 0 : 1;
          const double du = double(dims[size_t(u_axis)]), dv = double(dims[size_t(v_axis)]);
          const double cell = std::min(97 / du, 61 / dv);
          const double left = (97 - cell * du) / 2, top = (61 - cell * dv) / 2;
          const int64_t at = layer < 0 ? dims[size_t(axis)] / 2 : layer;
          int checked = 0;
          for (int y = 0; y < 61; ++y)
            for (int x = 0; x < 97; ++x) {
              const double fu = (x + 0.5 - left) / cell, fv = (y + 0.5 - top) / cell;
              if (std::abs(fu - std::round(fu)) < 1e-6 || std::abs(fv - std::round(fv)) < 1e-6)
                continue;  // on a cell boundary
              const uint8_t* px = &rgb[(size_t(y) * 97 + size_t(x)) * 3];
              const std::array<uint8_t, 3> got = {px[0], px[1], px[2]};
              std::array<uint8_t, 3> want{238, 240, 243};
              if (fu > 0 && fu < du && fv > 0 && fv < dv) {
                Voxel v;
                v[size_t(axis)] = at;
                v[size_t(u_axis)] = int64_t(fu);
                v[size_t(v_axis)] = int64_t(dv) - 1 - int64_t(fv);
                uint32_t c = 0xFFFFFFFFu;
                if (voxels.count(v))
                  c = which.color      ? test::values_at(v).color
                      : which.material ? io::detail::label_color(test::values_at(v).material)
                                       : 0xFF549EEDu;
                want = {uint8_t(c), uint8_t(c >> 8), uint8_t(c >> 16)};
              }
              ++checked;
              ASSERT_EQ(got, want) << x << "," << y;
            }
          EXPECT_GT(checked, 97 * 61 / 2);
        }
}

}  // namespace
}  // namespace topovox
