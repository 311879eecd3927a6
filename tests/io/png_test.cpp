// Tests of the .png writer (core/io/src/export_png.cpp), read back with OpenImageIO.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <set>
#include <string>

#include "io/attributed_set.h"
#include "support/scratch_dir.h"
#include "topovox/io/voxel_io.h"

namespace topovox {
namespace {

namespace fs = std::filesystem;
using Voxel = std::array<int64_t, 3>;

struct Image {
  int width = 0, height = 0, channels = 0;
  std::vector<uint8_t> pixels;
  std::array<uint8_t, 3> at(int x, int y) const {
    const size_t p = (size_t(y) * size_t(width) + size_t(x)) * size_t(channels);
    return {pixels[p], pixels[p + 1], pixels[p + 2]};
  }
};

class PngTest : public ::testing::Test {
 protected:
  std::string file(const std::string& name) const { return dir_.file(name); }

  Image render(const std::string& name, const VoxelSet& set, io::PngOptions options = {}) {
    const std::string path = file(name);
    io::write_voxels(path, set, options);
    EXPECT_FALSE(fs::exists(path + ".tmp.png"));
    Image image;
    std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::open(path);
    if (!in) {
      ADD_FAILURE() << "OpenImageIO cannot open " << path << ": " << OIIO::geterror();
      return image;
    }
    const OIIO::ImageSpec& spec = in->spec();
    EXPECT_EQ(std::string(in->format_name()), "png");
    image.width = spec.width;
    image.height = spec.height;
    image.channels = spec.nchannels;
    image.pixels.resize(size_t(spec.width) * size_t(spec.height) * size_t(spec.nchannels));
    EXPECT_TRUE(
        in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UINT8, image.pixels.data()));
    in->close();
    return image;
  }

 private:
  test::ScratchDir dir_{"io_png"};
};

VoxelSet sphere_shell(int n) {
  Grid g;
  g.dims = {n, n, n};
  std::vector<Voxel> voxels;
  const double c = 0.5 * n, r = 0.4 * n;
  for (int64_t i = 0; i < n; ++i)
    for (int64_t j = 0; j < n; ++j)
      for (int64_t k = 0; k < n; ++k) {
        const double d = std::hypot(double(i) + 0.5 - c, double(j) + 0.5 - c, double(k) + 0.5 - c);
        if (d <= r && d > r - 2) voxels.push_back({i, j, k});
      }
  return voxel_set_from_indices(g, voxels);
}

TEST_F(PngTest, ReadsBackWithOpenImageIO) {
  const Image image = render("sphere.png", sphere_shell(48), {320, 240});
  ASSERT_EQ(image.width, 320);
  ASSERT_EQ(image.height, 240);
  ASSERT_EQ(image.channels, 3);
  const std::array<uint8_t, 3> background = image.at(0, 0);
  EXPECT_EQ(image.at(319, 239), background);
  int drawn = 0, x0 = 320, x1 = -1, y0 = 240, y1 = -1;
  for (int y = 0; y < 240; ++y)
    for (int x = 0; x < 320; ++x)
      if (image.at(x, y) != background) {
        ++drawn;
        x0 = std::min(x0, x);
        x1 = std::max(x1, x);
        y0 = std::min(y0, y);
        y1 = std::max(y1, y);
      }
  EXPECT_GT(drawn, 320 * 240 / 5);
  // Fitted with a margin: nothing touches the border, and the sphere fills most of the height.
  EXPECT_GT(x0, 0);
  EXPECT_GT(y0, 0);
  EXPECT_LT(x1, 319);
  EXPECT_LT(y1, 239);
  EXPECT_GT(y1 - y0, 240 * 3 / 4);
}

TEST_F(PngTest, ShadesTheThreeVisibleFacesDifferently) {
  Grid g;
  g.dims = {4, 4, 4};
  const Image image = render("cube.png", voxel_set_from_indices(g, {{1, 2, 3}}), {200, 200});
  ASSERT_EQ(image.width, 200);
  // One voxel fills the image as a hexagon: the +z face on top, +x lower left, +y lower right.
  const std::array<uint8_t, 3> background = image.at(0, 0);
  const std::array<uint8_t, 3> top = image.at(100, 60), left = image.at(65, 120),
                               right = image.at(135, 120);
  EXPECT_NE(top, background);
  EXPECT_NE(left, background);
  EXPECT_NE(right, background);
  EXPECT_NE(top, left);
  EXPECT_NE(top, right);
  EXPECT_NE(left, right);
  EXPECT_GT(int(top[0]) + top[1] + top[2], int(left[0]) + left[1] + left[2]);
  EXPECT_GT(int(top[0]) + top[1] + top[2], int(right[0]) + right[1] + right[2]);
}

TEST_F(PngTest, HiddenFacesNeverShowThrough) {
  // A solid block and its one-voxel shell look the same from outside: faces inside the solid are
  // not exposed, and the shell's inner faces lie behind its near walls in the z-buffer. Checked
  // with voxels of many pixels (sampled at pixel centres) and of less than two (jittered samples).
  Grid g;
  g.dims = {20, 20, 20};
  std::vector<Voxel> solid, shell;
  for (int64_t i = 2; i < 18; ++i)
    for (int64_t j = 2; j < 18; ++j)
      for (int64_t k = 2; k < 18; ++k) {
        solid.push_back({i, j, k});
        if (i == 2 || i == 17 || j == 2 || j == 17 || k == 2 || k == 17) shell.push_back({i, j, k});
      }
  // Without its near walls (one corner voxel kept, so the bounds and the fit are the same) the
  // inside shows and the picture differs.
  std::vector<Voxel> open = {{17, 17, 17}};
  for (const Voxel& v : shell)
    if (v[0] != 17 && v[1] != 17 && v[2] != 17) open.push_back(v);
  for (const int size : {256, 40}) {
    SCOPED_TRACE(size);
    const Image a = render("solid.png", voxel_set_from_indices(g, solid), {size, size});
    const Image b = render("shell.png", voxel_set_from_indices(g, shell), {size, size});
    ASSERT_EQ(a.pixels.size(), b.pixels.size());
    EXPECT_TRUE(a.pixels == b.pixels);
    const Image c = render("open.png", voxel_set_from_indices(g, open), {size, size});
    EXPECT_FALSE(a.pixels == c.pixels);
    // The solid has no holes: the pixel at the centre of its silhouette is drawn.
    EXPECT_NE(a.at(size / 2, size / 2), a.at(0, 0));
  }
}

TEST_F(PngTest, RejectsImpossibleSizes) {
  Grid g;
  g.dims = {4, 4, 4};
  const std::string path = file("bad.png");
  EXPECT_THROW(io::write_voxels(path, voxel_set_from_indices(g, {{0, 0, 0}}), {0, 100}), Error);
  EXPECT_THROW(io::write_voxels(path, voxel_set_from_indices(g, {{0, 0, 0}}), {100, 100000}),
               Error);
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".tmp.png"));
}

// Colour: each pixel of a voxel face is that voxel's colour lit (only its brightness changes), and
// the picture does not depend on how the set is tiled.
TEST_F(PngTest, ShadesEachFaceInItsVoxelsColour) {
  Grid g;
  g.dims = {16, 16, 16};
  const std::set<Voxel> cube = test::box_voxels({0, 0, 0}, {16, 16, 16});
  const auto values = test::with_color(  // red for i < 8, blue beyond
      [](const Voxel& v) { return v[0] < 8 ? 0xFF0000FFu : 0xFFFF0000u; });
  const AttributeSet color = test::attributes("color");
  const Image image =
      render("colour16.png", test::attributed_set(g, cube, color, 16, values), {160, 120});
  const std::array<uint8_t, 3> background = image.at(0, 0);
  int red = 0, blue = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const auto p = image.at(x, y);
      if (p == background) continue;
      const bool is_red = p[0] > 0 && p[1] == 0 && p[2] == 0;
      const bool is_blue = p[0] == 0 && p[1] == 0 && p[2] > 0;
      EXPECT_TRUE(is_red || is_blue)
          << x << "," << y << ": " << int(p[0]) << " " << int(p[1]) << " " << int(p[2]);
      red += is_red;
      blue += is_blue;
    }
  EXPECT_GT(red, 100);
  EXPECT_GT(blue, 100);
  const Image tiled =
      render("colour8.png", test::attributed_set(g, cube, color, 8, values), {160, 120});
  EXPECT_EQ(tiled.pixels, image.pixels);
}

// A slice across z of a 20 x 10 grid drawn at 10 pixels per voxel: pixel (x, y) shows voxel
// (x / 10, 9 - y / 10, slice), in its exact colour; empty voxels white.
TEST_F(PngTest, SliceShowsEachVoxelOfTheLayerInItsColour) {
  Grid g;
  g.dims = {20, 10, 6};
  std::set<Voxel> voxels;
  for (int64_t i = 0; i < 20; ++i)
    for (int64_t j = 0; j < 10; ++j)
      for (int64_t k = 0; k < 6; ++k)
        if ((i * 3 + j * 5 + k) % 4 != 0) voxels.insert({i, j, k});
  const VoxelSet set = test::attributed_set(g, voxels, test::attributes("color"), 8);
  io::PngOptions options{200, 100};
  options.slice_axis = 2;
  options.slice = 4;
  const Image image = render("slice.png", set, options);
  for (int y = 5; y < 100; y += 10)
    for (int x = 5; x < 200; x += 10) {
      const Voxel v = {x / 10, 9 - y / 10, 4};
      const auto p = image.at(x, y);
      if (!voxels.count(v)) {
        EXPECT_EQ(p, (std::array<uint8_t, 3>{255, 255, 255})) << x << "," << y;
        continue;
      }
      const uint32_t c = test::values_at(v).color;
      EXPECT_EQ(p, (std::array<uint8_t, 3>{uint8_t(c), uint8_t(c >> 8), uint8_t(c >> 16)}))
          << x << "," << y;
    }
}

// Labels: a slice through a solid of two materials (a core of material 1 in a shell of 2) shows
// one colour per material, a different one for each.
TEST_F(PngTest, SliceColoursVoxelsByMaterialWithoutColour) {
  Grid g;
  g.dims = {16, 16, 16};
  const std::set<Voxel> voxels = test::box_voxels({2, 2, 2}, {14, 14, 14});
  const auto inner = [](const Voxel& v) {
    return v[0] >= 5 && v[0] < 11 && v[1] >= 5 && v[1] < 11 && v[2] >= 5 && v[2] < 11;
  };
  const auto values = [&](const Voxel& v) {
    test::VoxelValues x = test::values_at(v);
    x.material = inner(v) ? 1 : 2;
    return x;
  };
  const AttributeSet material = test::attributes("material");
  io::PngOptions options{160, 160};
  options.slice_axis = 0;  // across x: right is y, up is z
  options.slice = 8;
  const Image image =
      render("labels.png", test::attributed_set(g, voxels, material, 16, values), options);
  std::map<uint32_t, std::set<std::array<uint8_t, 3>>> colours;  // by material
  for (int y = 5; y < 160; y += 10)
    for (int x = 5; x < 160; x += 10) {
      const Voxel v = {8, x / 10, 15 - y / 10};
      if (voxels.count(v)) colours[values(v).material].insert(image.at(x, y));
    }
  ASSERT_EQ(colours.size(), 2u);
  EXPECT_EQ(colours[1].size(), 1u);
  EXPECT_EQ(colours[2].size(), 1u);
  EXPECT_NE(*colours[1].begin(), *colours[2].begin());
}

TEST_F(PngTest, SliceOutsideTheGridIsRefusedNamingIt) {
  Grid g;
  g.dims = {4, 5, 6};
  io::PngOptions options{32, 32};
  options.slice_axis = 1;
  options.slice = 5;
  const std::string path = file("outside.png");
  try {
    io::write_voxels(path, voxel_set_from_indices(g, {{1, 1, 1}}), options);
    ADD_FAILURE() << "written";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kInvalidArgument);
    EXPECT_NE(
        std::string(e.what()).find(path + ": png slice 5 is outside the grid (0..4 across y)"),
        std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace topovox
