// The .png preview's encoder (core/io/src/export_png_encode.cpp): any RGB picture, cut into any
// number of bands, reads back byte for byte with OpenImageIO (libpng).
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "export_png_encode.h"
#include "output_file.h"
#include "support/scratch_dir.h"

namespace topovox {
namespace {

// The encoder's bytes in memory: the test writes many files and needs no fsync per file.
class MemorySink final : public io::detail::FileSink {
 public:
  explicit MemorySink(std::string path) : path_(std::move(path)) {}
  void write_at(const void* data, size_t size, uint64_t offset) override {
    if (bytes_.size() < offset + size) bytes_.resize(offset + size);
    std::memcpy(bytes_.data() + offset, data, size);
  }
  size_t read_at(void* data, size_t size, uint64_t offset) override {
    const size_t n = offset < bytes_.size() ? std::min<size_t>(size, bytes_.size() - offset) : 0;
    std::memcpy(data, bytes_.data() + offset, n);
    return n;
  }
  uint64_t size() const override { return bytes_.size(); }
  const std::string& path() const override { return path_; }
  const std::string& bytes() const { return bytes_; }

 private:
  std::string path_;
  std::string bytes_;
};

std::vector<uint8_t> read_rgb(const std::string& path, int& width, int& height) {
  std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::open(path);
  if (!in) {
    ADD_FAILURE() << "OpenImageIO cannot open " << path << ": " << OIIO::geterror();
    return {};
  }
  const OIIO::ImageSpec& spec = in->spec();
  width = spec.width;
  height = spec.height;
  EXPECT_EQ(spec.nchannels, 3);
  std::vector<uint8_t> pixels(size_t(spec.width) * size_t(spec.height) * 3);
  EXPECT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, pixels.data())) << in->geterror();
  in->close();
  return pixels;
}

TEST(PngEncode, EveryPictureReadsBackExactlyWhateverItsBandsAndLevel) {
  test::ScratchDir dir("png_encode");
  struct Size {
    int width, height;
  };
  // One pixel; one band; a band per few rows (wide rows); many bands of many rows.
  const Size sizes[] = {{1, 1}, {97, 61}, {16384, 4}, {40, 2200}};
  struct Content {
    bool noise;  // incompressible, else long runs
    int level;
  };
  const Content contents[] = {{false, 0}, {false, 2}, {false, 9}, {true, 0}, {true, 2}};
  uint64_t s = 5;
  for (const Size size : sizes)
    for (const auto [noise, level] : contents) {
      SCOPED_TRACE(std::to_string(size.width) + "x" + std::to_string(size.height) +
                   (noise ? " noise" : " flat") + " level " + std::to_string(level));
      std::vector<uint8_t> rgb(size_t(size.width) * size_t(size.height) * 3);
      for (size_t n = 0; n < rgb.size(); ++n) {
        s = s * 6364136223846793005ull + 1442695040888963407ull;
        rgb[n] = noise ? uint8_t(s >> 56) : uint8_t((n / 3 / 500) * 37 + n % 3);
      }
      const std::string path = dir.file("picture.png");
      MemorySink sink(path);
      io::detail::write_rgb_png(
          sink, size.width, size.height,
          [&](int y_begin, int y_end, uint8_t* rows) {
            const size_t row = size_t(size.width) * 3;
            std::memcpy(rows, rgb.data() + size_t(y_begin) * row, size_t(y_end - y_begin) * row);
          },
          level);
      std::ofstream(path, std::ios::binary) << sink.bytes();
      int width = 0, height = 0;
      const std::vector<uint8_t> back = read_rgb(path, width, height);
      EXPECT_EQ(width, size.width);
      EXPECT_EQ(height, size.height);
      EXPECT_TRUE(back == rgb);
    }
}

}  // namespace
}  // namespace topovox
