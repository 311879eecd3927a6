// Tests of the rasterize outputs (core/io/src/raster_export.cpp and the image module): PNG, TIFF
// and EXR read back with OpenImageIO hold exactly the result's pixels; colour output paints each
// pixel with its last path's colour; the .txt list reads back.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <numbers>
#include <set>
#include <sstream>

#include "support/scratch_dir.h"
#include "topovox/io/path_io.h"

namespace topovox::io {
namespace {

using raster2d::Pixel;

raster2d::RasterResult sample_result(bool with_index) {
  raster2d::RasterInput in;
  in.width = 67;  // not a multiple of 8: the tiled bitmap's edge
  in.height = 45;
  raster2d::Path a, b;
  raster2d::arc_to(a, {30.3, 20.1}, 15, 11, 0.3, 0, 2 * std::numbers::pi);
  raster2d::close_contour(a);
  a.color = {255, 0, 0, 255};
  raster2d::move_to(b, {0.2, 44.7});
  raster2d::cubic_to(b, {20, -10}, {50, 60}, {66.8, 0.3});
  b.color = {0, 0, 255, 255};
  in.paths = {a, b};
  raster2d::RasterOptions o;
  o.path_index = with_index;
  return raster2d::rasterize(in, o);
}

struct ReadBack {
  int width = 0, height = 0, channels = 0;
  std::vector<float> pixels;
};

ReadBack read_image(const std::string& path) {
  ReadBack r;
  std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::open(path);
  if (!in) {
    ADD_FAILURE() << "OpenImageIO cannot open " << path << ": " << OIIO::geterror();
    return r;
  }
  const OIIO::ImageSpec& spec = in->spec();
  r.width = spec.width;
  r.height = spec.height;
  r.channels = spec.nchannels;
  r.pixels.resize(size_t(r.width) * size_t(r.height) * size_t(r.channels));
  EXPECT_TRUE(in->read_image(0, 0, 0, r.channels, OIIO::TypeDesc::FLOAT, r.pixels.data()));
  in->close();
  return r;
}

TEST(RasterImage, MasksReadBackWithTheSamePixelsInEveryFormat) {
  test::ScratchDir dir("raster_image");
  const raster2d::RasterResult r = sample_result(false);
  ASSERT_GT(r.pixels.size(), 100u);
  std::set<std::pair<int, int>> expect;
  for (const Pixel& p : r.pixels) expect.insert({p.x, p.y});
  for (const char* ext : {".png", ".tif", ".exr"}) {
    const std::string path = dir.file(std::string("m") + ext);
    write_raster(path, r);
    EXPECT_FALSE(std::filesystem::exists(path + ".tmp" + ext));
    const ReadBack img = read_image(path);
    ASSERT_EQ(img.width, 67) << ext;
    ASSERT_EQ(img.height, 45) << ext;
    ASSERT_EQ(img.channels, 1) << ext;
    std::set<std::pair<int, int>> got;
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x) {
        const float v = img.pixels[size_t(y) * 67 + size_t(x)];
        EXPECT_TRUE(v == 0.0f || v == 1.0f) << ext << " value " << v;
        if (v > 0.5f) got.insert({x, y});
      }
    EXPECT_EQ(got, expect) << ext;
  }
}

TEST(RasterImage, ColourOutputPaintsTheLastPathsColour) {
  test::ScratchDir dir("raster_image");
  const raster2d::RasterResult r = sample_result(true);
  RasterWriteOptions o;
  o.color = true;
  o.path_colors = {{255, 0, 0, 255}, {0, 0, 255, 255}};
  const std::string path = dir.file("c.png");
  write_raster(path, r, o);
  const ReadBack img = read_image(path);
  ASSERT_EQ(img.channels, 4);
  size_t red = 0, blue = 0;
  for (size_t i = 0; i < r.pixels.size(); ++i) {
    const Pixel p = r.pixels[i];
    const float* px = &img.pixels[(size_t(p.y) * 67 + size_t(p.x)) * 4];
    const bool is_blue = r.path_of_pixel[i] == 1;
    EXPECT_EQ(px[0], is_blue ? 0.0f : 1.0f);
    EXPECT_EQ(px[2], is_blue ? 1.0f : 0.0f);
    EXPECT_EQ(px[3], 1.0f);
    (is_blue ? blue : red)++;
  }
  EXPECT_GT(red, 0u);
  EXPECT_GT(blue, 0u);
  EXPECT_EQ(img.pixels[3], 0.0f);  // pixel (0, 0) is not set: transparent
}

TEST(RasterImage, TextListReadsBack) {
  test::ScratchDir dir("raster_image");
  const raster2d::RasterResult r = sample_result(false);
  const std::string path = dir.file("p.txt");
  write_raster(path, r);
  std::istringstream in(test::read_text(path));
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "# topovox raster 67 45 (x y)");
  std::vector<Pixel> got;
  int x, y;
  while (in >> x >> y) got.push_back({x, y});
  EXPECT_EQ(got, r.pixels);
}

TEST(RasterImage, UnknownExtensionsAndMissingIndexAreErrors) {
  test::ScratchDir dir("raster_image");
  const raster2d::RasterResult r = sample_result(false);
  try {
    write_raster(dir.file("a.bmpx"), r);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kInvalidArgument);
  }
  RasterWriteOptions o;
  o.color = true;
  try {
    write_raster(dir.file("a.png"), r, o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("path_index"), std::string::npos);
  }
  EXPECT_EQ(dir.entries(), 0u);
}

}  // namespace
}  // namespace topovox::io
