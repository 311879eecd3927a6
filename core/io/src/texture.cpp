// make_texture and TextureCache (texture_io.h): the mip chain and its level of detail (the
// trilinear lookup itself is core's sample_mip_levels), and the per-job cache that decodes each
// image once within the texture budget.
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <system_error>

#include "texture_decode.h"
#include "topovox/io/texture_io.h"
#include "topovox/status.h"

namespace topovox::io {

namespace {

struct Level {
  int width = 0, height = 0;
  std::vector<float> rgba;  // 4 per texel, rows top down
  const float* texel(int x, int y) const {
    return &rgba[4 * (size_t(y) * size_t(width) + size_t(x))];
  }
};

// The source texels that output texel i of a halved axis of n texels averages: 2i and 2i + 1,
// and 2i + 2 for the last output texel of an odd axis (so that no texel is dropped); all of them
// for n == 1.
struct Span {
  int first, count;
};
Span halved_span(int i, int n, int out_n) {
  if (n == 1) return {0, 1};
  const int count = (i == out_n - 1 && n % 2 == 1) ? 3 : 2;
  return {2 * i, count};
}

Level halve(const Level& in) {
  Level out;
  out.width = std::max(1, in.width / 2);
  out.height = std::max(1, in.height / 2);
  out.rgba.resize(4 * size_t(out.width) * size_t(out.height));
  for (int y = 0; y < out.height; ++y) {
    const Span sy = halved_span(y, in.height, out.height);
    for (int x = 0; x < out.width; ++x) {
      const Span sx = halved_span(x, in.width, out.width);
      std::array<double, 4> sum{};
      for (int j = sy.first; j < sy.first + sy.count; ++j)
        for (int i = sx.first; i < sx.first + sx.count; ++i)
          for (int c = 0; c < 4; ++c) sum[size_t(c)] += in.texel(i, j)[c];
      float* o = &out.rgba[4 * (size_t(y) * size_t(out.width) + size_t(x))];
      for (int c = 0; c < 4; ++c) o[c] = float(sum[size_t(c)] / (sx.count * sy.count));
    }
  }
  return out;
}

class MipTexture final : public Texture {
 public:
  MipTexture(int width, int height, std::vector<float> rgba) {
    levels_.push_back({width, height, std::move(rgba)});
    while (levels_.back().width > 1 || levels_.back().height > 1)
      levels_.push_back(halve(levels_.back()));
    for (const Level& l : levels_) {
      bytes_ += sizeof(float) * l.rgba.size();
      views_.push_back({l.rgba.data(), l.width, l.height});
    }
  }
  MipTexture(const MipTexture&) = delete;  // views_ point into levels_
  MipTexture& operator=(const MipTexture&) = delete;

  std::array<float, 4> sample(float u, float v, float du, float dv) const override {
    return sample_filtered(u, v, filter(du, dv));
  }

  // The mip level of a footprint: log2 of its larger extent in level-0 texels, clamped to the
  // chain (0 for a footprint under one texel).
  Filter filter(float du, float dv) const override {
    const Level& base = levels_.front();
    const double footprint =
        std::max(std::fabs(double(du)) * base.width, std::fabs(double(dv)) * base.height);
    const double last = double(levels_.size() - 1);
    // NaN footprints compare false: level 0.
    return {du, dv, footprint > 1 ? std::min(std::log2(footprint), last) : 0.0};
  }

  // Bilinear in the two levels around f.level, blended linearly by its fraction: core's lookup
  // of the levels, which the attribute pass also makes itself.
  std::array<float, 4> sample_filtered(float u, float v, const Filter& f) const override {
    return sample_mip_levels(views_, u, v, f.level);
  }

  std::span<const MipLevel> mip_levels() const override { return views_; }

  uint64_t bytes() const override { return bytes_; }

 private:
  std::vector<Level> levels_;
  std::vector<MipLevel> views_;  // of levels_
  uint64_t bytes_ = 0;
};

// Enough room for a texture of `texels` level-0 texels, mip chain included (texture_bytes is
// at most 16 * 4/3 * texels plus a few texels per level for the rounding).
uint64_t texels_within(uint64_t bytes) {
  return bytes / 22;
}

}  // namespace

uint64_t texture_bytes(uint64_t width, uint64_t height) {
  uint64_t total = 0;
  for (;;) {
    total += 16 * width * height;
    if (width <= 1 && height <= 1) return total;
    width = std::max<uint64_t>(1, width / 2);
    height = std::max<uint64_t>(1, height / 2);
  }
}

std::shared_ptr<const Texture> make_texture(int width, int height, std::vector<float> rgba) {
  if (width < 1 || height < 1 || rgba.size() != 4 * size_t(width) * size_t(height))
    throw Error(StatusCode::kInvalidArgument, "make_texture: " + std::to_string(rgba.size()) +
                                                  " floats for a " + std::to_string(width) + " x " +
                                                  std::to_string(height) + " RGBA texture");
  return std::make_shared<MipTexture>(width, height, std::move(rgba));
}

struct TextureCache::Source {
  std::string key;
  detail::EncodedImage encoded;  // or, with raw set, width x height RGBA8 texels
  const uint8_t* raw = nullptr;
  uint32_t width = 0, height = 0;
};

std::shared_ptr<const Texture> TextureCache::file(const std::string& path,
                                                  std::vector<std::string>& warnings) {
  return load({path, {path, nullptr, 0}, nullptr, 0, 0}, warnings);
}

std::shared_ptr<const Texture> TextureCache::encoded(const std::string& key, const void* data,
                                                     size_t size, const std::string& format,
                                                     std::vector<std::string>& warnings) {
  return load({key, {"embedded." + format, data, size}, nullptr, 0, 0}, warnings);
}

std::shared_ptr<const Texture> TextureCache::rgba8(const std::string& key, uint32_t width,
                                                   uint32_t height, const uint8_t* texels,
                                                   std::vector<std::string>& warnings) {
  return load({key, {}, texels, width, height}, warnings);
}

uint64_t TextureCache::bytes() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return bytes_;
}

namespace {

// Raw sRGB RGBA8 texels into linear RGBA floats (the size already checked against the budget).
bool decode_rgba8(const uint8_t* texels, uint32_t width, uint32_t height,
                  detail::DecodedTexels& out, std::string& error) {
  if (width == 0 || height == 0) {
    error =
        "the image has no pixels (" + std::to_string(width) + " x " + std::to_string(height) + ")";
    return false;
  }
  std::array<float, 256> lut{};
  for (int k = 0; k < 256; ++k) lut[size_t(k)] = srgb_to_linear(float(k) / 255.0f);
  out.width = int(width);
  out.height = int(height);
  out.rgba.resize(4 * size_t(width) * size_t(height));
  for (size_t i = 0; i < out.rgba.size(); ++i)
    out.rgba[i] = i % 4 == 3 ? float(texels[i]) / 255.0f : lut[texels[i]];
  return true;
}

// Why a decode failed, as a Status: the size over what is left of the budget is a limit
// (kResourceExhausted), anything else bad bytes (kInvalidArgument).
Status failed(bool over_budget, const std::string& why) {
  return {over_budget ? StatusCode::kResourceExhausted : StatusCode::kInvalidArgument, why};
}

Status decode_raw(const uint8_t* raw, uint32_t width, uint32_t height, uint64_t budget_bytes,
                  std::shared_ptr<const Texture>* out) {
  if (uint64_t(width) * height > texels_within(budget_bytes))
    return failed(true, "its " + std::to_string(width) + " x " + std::to_string(height) +
                            " texels exceed the texture memory budget");
  detail::DecodedTexels texels;
  std::string error;
  if (!decode_rgba8(raw, width, height, texels, error)) return failed(false, error);
  *out = make_texture(texels.width, texels.height, std::move(texels.rgba));
  return {};
}

// An image file (`path`, when encoded.data is null) or encoded bytes in memory.
Status decode_image(const std::string& path, const detail::EncodedImage& encoded,
                    uint64_t budget_bytes, std::shared_ptr<const Texture>* out) {
  std::error_code ec;
  if (!encoded.data && !std::filesystem::is_regular_file(path, ec))
    return failed(false, "no such file");
  detail::DecodedTexels texels;
  std::string error;
  if (!detail::decode_texture(encoded, texels_within(budget_bytes), texels, error))
    return failed(texels.over_budget, error);
  *out = make_texture(texels.width, texels.height, std::move(texels.rgba));
  return {};
}

}  // namespace

std::shared_ptr<const Texture> TextureCache::load(const Source& source,
                                                  std::vector<std::string>& warnings) {
  // Held while decoding: a second request for the same image waits for the first, so that each
  // image is decoded once.
  std::lock_guard<std::mutex> lock(mutex_);
  if (auto it = loaded_.find(source.key); it != loaded_.end()) return it->second;
  std::shared_ptr<const Texture> texture;
  const Status status = source.raw ? decode_raw(source.raw, source.width, source.height,
                                                budget_ - std::min(budget_, bytes_), &texture)
                                   : decode_image(source.key, source.encoded,
                                                  budget_ - std::min(budget_, bytes_), &texture);
  if (!status.ok()) {
    warnings.push_back("texture " + source.key + ": " + status.message() +
                       "; the material's base colour is used");
    loaded_[source.key] = nullptr;
    return nullptr;
  }
  bytes_ += texture->bytes();
  loaded_[source.key] = texture;
  return texture;
}

Status decode_texture(const void* data, size_t size, const std::string& format,
                      uint64_t budget_bytes, std::shared_ptr<const Texture>* out) {
  if (!data || size == 0) return failed(false, "the image is empty (0 bytes)");
  return decode_image("", {"embedded." + format, data, size}, budget_bytes, out);
}

}  // namespace topovox::io
