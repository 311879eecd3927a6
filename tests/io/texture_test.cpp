// Tests of the texture decoder and sampler (core/io/src/texture.cpp, texture_decode.cpp): texel
// centres give the decoded texel, coarse footprints the box average, sRGB 8-bit and linear float
// decoding, repeat wrapping, one decode per job, and the refusal (a warning, no allocation) of
// missing, 0x0, truncated and huge images.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "support/scratch_dir.h"
#include "topovox/io/texture_io.h"

namespace topovox {
namespace {

using io::TextureCache;
using test::ScratchDir;
using test::write_text;

// A W x H RGBA8 image whose texel (x, y) has r = 16x + 1, g = 16y + 2, b = 40 + x + y, a = 255 -
// 8x.
std::vector<uint8_t> pattern(int w, int h) {
  std::vector<uint8_t> p;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      p.insert(p.end(), {uint8_t(16 * x + 1), uint8_t(16 * y + 2), uint8_t(40 + x + y),
                         uint8_t(255 - 8 * x)});
  return p;
}

// Written with OpenImageIO (the file's format from its extension).
void write_image(const std::string& path, int w, int h, int channels, OIIO::TypeDesc type,
                 const void* pixels) {
  auto out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out) << OIIO::geterror();
  OIIO::ImageSpec spec(w, h, channels, type);
  spec.attribute("oiio:UnassociatedAlpha", 1);  // the bytes as given, not un-premultiplied
  ASSERT_TRUE(out->open(path, spec));
  ASSERT_TRUE(out->write_image(type, pixels));
  ASSERT_TRUE(out->close());
}

std::array<float, 4> linear_of(const uint8_t* rgba) {
  return {srgb_to_linear(rgba[0] / 255.0f), srgb_to_linear(rgba[1] / 255.0f),
          srgb_to_linear(rgba[2] / 255.0f), rgba[3] / 255.0f};
}

void expect_near4(const std::array<float, 4>& got, const std::array<float, 4>& want,
                  const std::string& where) {
  for (size_t c = 0; c < 4; ++c) EXPECT_NEAR(got[c], want[c], 2e-5) << where << " channel " << c;
}

TEST(Texture, TexelCentresGiveTheDecodedSrgbTexelAndFootprintsTheBoxAverage) {
  ScratchDir dir("texture");
  const int w = 8, h = 4;
  const std::vector<uint8_t> px = pattern(w, h);
  write_image(dir.file("p.png"), w, h, 4, OIIO::TypeDesc::UINT8, px.data());
  TextureCache cache;
  std::vector<std::string> warnings;
  const auto tex = cache.file(dir.file("p.png"), warnings);
  ASSERT_TRUE(tex) << (warnings.empty() ? "" : warnings[0]);
  EXPECT_TRUE(warnings.empty());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float u = (float(x) + 0.5f) / float(w),
                  v = (float(y) + 0.5f) / float(h);  // v = 0: the top row
      const std::string where = "texel " + std::to_string(x) + "," + std::to_string(y);
      expect_near4(tex->sample(u, v, 0, 0), linear_of(&px[size_t(4 * (y * w + x))]), where);
      // Repeat wrapping: a whole period away is the same texel.
      expect_near4(tex->sample(u + 3, v - 2, 0, 0), linear_of(&px[size_t(4 * (y * w + x))]),
                   where + " wrapped");
    }
  // Level 1 (4 x 2): a footprint of two level-0 texels; the centre of its texel (i, j) is the
  // average of level-0 texels 2i..2i+1 x 2j..2j+1, in linear values.
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 4; ++i) {
      std::array<float, 4> want{};
      for (int y = 2 * j; y < 2 * j + 2; ++y)
        for (int x = 2 * i; x < 2 * i + 2; ++x) {
          const auto l = linear_of(&px[size_t(4 * (y * w + x))]);
          for (size_t c = 0; c < 4; ++c) want[c] += l[c] / 4;
        }
      expect_near4(tex->sample((float(i) + 0.5f) / 4, (float(j) + 0.5f) / 2, 2.0f / float(w), 0),
                   want, "level 1 texel " + std::to_string(i) + "," + std::to_string(j));
    }
  // A footprint of the whole image or more: the average of every texel, anywhere.
  std::array<float, 4> all{};
  for (size_t t = 0; t < size_t(w * h); ++t) {
    const auto l = linear_of(&px[4 * t]);
    for (size_t c = 0; c < 4; ++c) all[c] += l[c] / float(w * h);
  }
  expect_near4(tex->sample(0.3f, 0.9f, 1.0f, 1.0f), all, "coarsest level");
  expect_near4(tex->sample(0.7f, 0.1f, 50.0f, 3.0f), all, "beyond the coarsest level");
  EXPECT_EQ(cache.bytes(), io::texture_bytes(w, h));
  EXPECT_EQ(tex->bytes(), io::texture_bytes(w, h));
}

TEST(Texture, FloatImagesAreLinearAndOddSizesAverageEveryTexel) {
  ScratchDir dir("texture");
  const int w = 3, h = 1;
  const std::vector<float> px = {0.1f, 2.5f, 0.25f, 1.0f, 0.7f,  0.0f,
                                 0.5f, 0.5f, 0.4f,  1.0f, 0.75f, 0.25f};
  write_image(dir.file("f.exr"), w, h, 4, OIIO::TypeDesc::FLOAT, px.data());
  TextureCache cache;
  std::vector<std::string> warnings;
  const auto tex = cache.file(dir.file("f.exr"), warnings);
  ASSERT_TRUE(tex) << (warnings.empty() ? "" : warnings[0]);
  for (int x = 0; x < w; ++x)
    expect_near4(
        tex->sample((float(x) + 0.5f) / float(w), 0.5f, 0, 0),
        {px[size_t(4 * x)], px[size_t(4 * x + 1)], px[size_t(4 * x + 2)], px[size_t(4 * x + 3)]},
        "texel " + std::to_string(x));
  // 3 -> 1: the one texel of level 1 averages all three (none dropped).
  std::array<float, 4> mean{};
  for (size_t t = 0; t < 3; ++t)
    for (size_t c = 0; c < 4; ++c) mean[c] += px[4 * t + c] / 3;
  expect_near4(tex->sample(0.2f, 0.5f, 1.0f, 0), mean, "the mean");
}

// The attribute pass chooses a triangle's mip level once (filter) and looks up many points with
// it (sample_filtered, or sample_mip_levels on the shown levels): bit for bit what sample gives,
// at wrapped, negative, huge and non-finite coordinates, on an odd-sized chain, for footprints
// within and between levels.
TEST(Texture, APreparedFilterSamplesBitForBitWhatSampleGives) {
  const int w = 5, h = 3;
  std::vector<float> texels;
  for (int t = 0; t < w * h; ++t)
    texels.insert(texels.end(),
                  {0.01f * float(t), 1.0f - 0.03f * float(t), 0.5f, 0.2f * float(t % 4)});
  const auto tex = io::make_texture(w, h, texels);
  uint32_t state = 12345;
  auto next = [&state] {
    state = state * 1664525u + 1013904223u;
    return float(state >> 8) / float(1 << 24);
  };
  const float specials[] = {0.0f, 1.0f, -1.0f, 0.999999f, -0.0000001f, 1e9f, -3.5f, NAN, INFINITY};
  const float footprints[] = {0.0f, 0.1f, 0.2f, 0.37f, 0.6f, 1.0f, 7.0f, NAN};
  for (int i = 0; i < 400; ++i) {
    const float u = i < 81 ? specials[i % 9] : 8 * next() - 4;
    const float v = i < 81 ? specials[i / 9] : 8 * next() - 4;
    const float du = footprints[i % 8], dv = footprints[(i / 8) % 8] * 0.5f;
    const std::array<float, 4> direct = tex->sample(u, v, du, dv);
    const Texture::Filter filter = tex->filter(du, dv);
    const std::array<float, 4> prepared = tex->sample_filtered(u, v, filter);
    // What the attribute pass computes from the shown levels (no virtual call).
    const std::array<float, 4> levels = sample_mip_levels(tex->mip_levels(), u, v, filter.level);
    for (size_t c = 0; c < 4; ++c) {
      uint32_t a, b, l;
      std::memcpy(&a, &direct[c], 4), std::memcpy(&b, &prepared[c], 4);
      std::memcpy(&l, &levels[c], 4);
      EXPECT_EQ(a, b) << "u " << u << " v " << v << " du " << du << " dv " << dv << " channel "
                      << c;
      EXPECT_EQ(a, l) << "u " << u << " v " << v << " du " << du << " dv " << dv << " channel "
                      << c;
    }
  }
}

// Repeat wrapping at the seams: a lookup on the image's edge blends the last texel of the row
// (column) with the first, as the texels wrap around.
TEST(Texture, LookupsOnTheSeamBlendTheLastAndFirstTexels) {
  const int w = 4, h = 2;
  std::vector<float> texels;
  for (int t = 0; t < w * h; ++t) texels.insert(texels.end(), {float(t), 0, 0, 1});
  const auto tex = io::make_texture(w, h, texels);
  // u = 0 at row 0's centre (v = 1/4): half texel 3, half texel 0.
  EXPECT_FLOAT_EQ(tex->sample(0.0f, 0.25f, 0, 0)[0], 0.5f * (3 + 0));
  // v = 0 at column 1's centre (u = 3/8): half row 1 (texel 5), half row 0 (texel 1).
  EXPECT_FLOAT_EQ(tex->sample(0.375f, 0.0f, 0, 0)[0], 0.5f * (5 + 1));
  // The corner: the four corner texels 0, 3, 4, 7 equally.
  EXPECT_FLOAT_EQ(tex->sample(1.0f, -2.0f, 0, 0)[0], 0.25f * (0 + 3 + 4 + 7));
}

TEST(Texture, EachImageIsDecodedOncePerCache) {
  ScratchDir dir("texture");
  const std::vector<uint8_t> px = pattern(4, 4);
  write_image(dir.file("p.png"), 4, 4, 4, OIIO::TypeDesc::UINT8, px.data());
  TextureCache cache;
  std::vector<std::string> warnings;
  const auto a = cache.file(dir.file("p.png"), warnings);
  const auto b = cache.file(dir.file("p.png"), warnings);
  ASSERT_TRUE(a);
  EXPECT_EQ(a.get(), b.get());
  EXPECT_EQ(cache.bytes(), io::texture_bytes(4, 4));
}

// An 18-byte TGA header (uncompressed true colour, 24 bit, top-left origin) and `body` bytes.
std::string tga(uint16_t w, uint16_t h, const std::string& body) {
  std::string s(18, '\0');
  s[2] = 2;
  s[12] = char(w & 0xFF), s[13] = char(w >> 8);
  s[14] = char(h & 0xFF), s[15] = char(h >> 8);
  s[16] = 24;
  s[17] = 0x20;
  return s + body;
}

// The refusals: a warning that names the file, no texture, nothing held.
void expect_refused(const std::string& path, const std::string& why, uint64_t budget) {
  TextureCache cache(budget);
  std::vector<std::string> warnings;
  EXPECT_FALSE(cache.file(path, warnings)) << path;
  ASSERT_EQ(warnings.size(), 1u) << path;
  EXPECT_NE(warnings[0].find(path), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find(why), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("base colour"), std::string::npos) << warnings[0];
  EXPECT_EQ(cache.bytes(), 0u);
  // Asked again: the same refusal is remembered, not decoded nor warned twice.
  EXPECT_FALSE(cache.file(path, warnings));
  EXPECT_EQ(warnings.size(), 1u);
}

TEST(Texture, MissingBrokenTruncatedAndEmptyImagesAreWarningsNotErrors) {
  ScratchDir dir("texture");
  expect_refused(dir.file("nowhere.png"), "no such file", uint64_t{1} << 30);
  expect_refused(write_text(dir.file("junk.png"), "this is not a PNG"), "cannot",
                 uint64_t{1} << 30);
  expect_refused(write_text(dir.file("empty.tga"), tga(0, 0, "")),
                 "the image has no pixels (0 x 0)", uint64_t{1} << 30);
  // A valid PNG cut in half.
  const std::vector<uint8_t> px = pattern(64, 64);
  write_image(dir.file("whole.png"), 64, 64, 4, OIIO::TypeDesc::UINT8, px.data());
  const std::string whole = test::read_text(dir.file("whole.png"));
  expect_refused(write_text(dir.file("cut.png"), whole.substr(0, whole.size() / 2)), "cannot",
                 uint64_t{1} << 30);
  // A TGA with a few pixels of the 4 x 4 it claims.
  expect_refused(write_text(dir.file("short.tga"), tga(4, 4, std::string(9, '\x7f'))), "cannot",
                 uint64_t{1} << 30);
}

TEST(Texture, AHugeHeaderIsRefusedBeforeAnyPixelIsAllocated) {
  ScratchDir dir("texture");
  // 65535 x 65535 x 24 bit claimed (12 GiB of bytes, 64 GiB as RGBA floats), 30 bytes present:
  // refused from the header against the budget, so nothing image-sized was ever allocated (the
  // process would not survive 64 GiB).
  const std::string huge =
      write_text(dir.file("huge.tga"), tga(65535, 65535, std::string(30, 'x')));
  expect_refused(huge, "65535 x 65535 texels exceed the texture memory budget", uint64_t{1} << 30);
  // The budget is the whole cache's: a 64 x 64 image does not fit in 64 KiB (texture_bytes is
  // about 87 KiB), but fits in 1 MiB.
  const std::vector<uint8_t> px = pattern(64, 64);
  write_image(dir.file("p.png"), 64, 64, 4, OIIO::TypeDesc::UINT8, px.data());
  expect_refused(dir.file("p.png"), "exceed the texture memory budget", 64 << 10);
  TextureCache roomy(1 << 20);
  std::vector<std::string> warnings;
  EXPECT_TRUE(roomy.file(dir.file("p.png"), warnings));
  EXPECT_LE(roomy.bytes(), roomy.budget());
}

// The service's path (io::decode_texture): a bad image is a Status, the limit kResourceExhausted
// and bad bytes kInvalidArgument, with the reason and without the cache's fallback wording.
TEST(Texture, DecodeTextureRefusesWithALimitOrABadBytesStatus) {
  ScratchDir dir("texture");
  const std::vector<uint8_t> px = pattern(64, 64);
  write_image(dir.file("p.png"), 64, 64, 4, OIIO::TypeDesc::UINT8, px.data());
  const std::string png = test::read_text(dir.file("p.png"));
  std::shared_ptr<const Texture> texture;
  Status s = io::decode_texture(png.data(), png.size(), "png", 1 << 20, &texture);
  ASSERT_TRUE(s.ok()) << s.message();
  ASSERT_TRUE(texture);
  // The same texels as the cache decodes from the file.
  TextureCache cache(1 << 20);
  std::vector<std::string> warnings;
  const auto from_file = cache.file(dir.file("p.png"), warnings);
  ASSERT_TRUE(from_file);
  for (float u : {0.1f, 0.37f, 0.9f})
    expect_near4(texture->sample(u, 1 - u, 0, 0), from_file->sample(u, 1 - u, 0, 0), "decoded");

  const auto refused = [&](const std::string& bytes, const std::string& format, uint64_t budget,
                           StatusCode code, const std::string& why) {
    std::shared_ptr<const Texture> none;
    const Status r = io::decode_texture(bytes.data(), bytes.size(), format, budget, &none);
    EXPECT_EQ(r.code(), code) << why << ": " << r.message();
    EXPECT_NE(r.message().find(why), std::string::npos) << r.message();
    EXPECT_EQ(r.message().find("base colour"), std::string::npos) << r.message();
    EXPECT_FALSE(none);
  };
  refused(png, "png", 64 << 10, StatusCode::kResourceExhausted, "exceed the texture memory budget");
  refused(tga(65535, 65535, std::string(30, 'x')), "tga", uint64_t{1} << 30,
          StatusCode::kResourceExhausted, "65535 x 65535 texels exceed");
  refused(png.substr(0, png.size() / 2), "png", 1 << 20, StatusCode::kInvalidArgument, "cannot");
  refused("", "png", 1 << 20, StatusCode::kInvalidArgument, "empty");
  refused("not an image at all", "png", 1 << 20, StatusCode::kInvalidArgument, "cannot");
}

TEST(Texture, RawRgba8TexelsAreSrgbWithLinearAlpha) {
  const std::vector<uint8_t> px = pattern(2, 2);
  TextureCache cache;
  std::vector<std::string> warnings;
  const auto tex = cache.rgba8("raw", 2, 2, px.data(), warnings);
  ASSERT_TRUE(tex);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 2; ++x)
      expect_near4(tex->sample((float(x) + 0.5f) / 2, (float(y) + 0.5f) / 2, 0, 0),
                   linear_of(&px[size_t(4 * (2 * y + x))]), "raw texel");
}

}  // namespace
}  // namespace topovox
