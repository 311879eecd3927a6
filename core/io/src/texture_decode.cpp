// The module half of decode_texture (texture_decode.h) on OpenImageIO's ImageInput, built into the
// module libtopovox_image.so. ImageInput rather than OIIO's TextureSystem: the TextureSystem keeps
// a process-wide tile cache with its own memory limit and reads tiles lazily from files while
// sampling, so neither the job's memory budget (checked here from the header before any pixel
// exists) nor "decoded once per job" would hold, and it cannot read a glb's embedded bytes in
// this OIIO version. The mip chain and the filtered lookup are ours (texture.cpp).
#include "texture_decode.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <exception>
#include <memory>

#include "topovox/attributes.h"

namespace topovox::io::detail {

namespace {

bool is_integer_format(OIIO::TypeDesc::BASETYPE t) {
  return t != OIIO::TypeDesc::FLOAT && t != OIIO::TypeDesc::HALF && t != OIIO::TypeDesc::DOUBLE;
}

// The decoded channels (0..channels-1 of each RGBA texel) into linear RGBA.
void to_linear_rgba(int channels, bool srgb, bool eight_bit, std::vector<float>& rgba) {
  std::array<float, 256> lut{};
  for (int k = 0; k < 256; ++k) lut[size_t(k)] = srgb_to_linear(float(k) / 255.0f);
  const auto linear = [&](float v) {
    if (!srgb) return v;
    if (eight_bit) return lut[size_t(std::clamp(std::lround(v * 255.0f), 0l, 255l))];
    return srgb_to_linear(std::clamp(v, 0.0f, 1.0f));
  };
  for (size_t t = 0; t < rgba.size(); t += 4) {
    float* p = &rgba[t];
    if (channels <= 2) {  // grey (and alpha)
      const float a = channels == 2 ? p[1] : 1.0f;
      p[0] = p[1] = p[2] = linear(p[0]);
      p[3] = a;
    } else {
      for (int c = 0; c < 3; ++c) p[c] = linear(p[c]);
      if (channels == 3) p[3] = 1.0f;
    }
  }
}

bool decode(const EncodedImage& image, uint64_t max_texels, DecodedTexels& out,
            std::string& error) {
  std::unique_ptr<OIIO::Filesystem::IOMemReader> memory;
  if (image.data)
    memory =
        std::make_unique<OIIO::Filesystem::IOMemReader>(const_cast<void*>(image.data), image.size);
  // Straight (unassociated) alpha as the file stores it: glTF's colours are not premultiplied,
  // and OIIO would otherwise premultiply PNG, TGA and TIFF colours in their 8 bits.
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  if (memory) {  // OIIO's documented way to hand a reader its bytes: the proxy in the config
    void* proxy = memory.get();
    config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy);
  }
  auto in = OIIO::ImageInput::open(image.name, &config, memory.get());
  if (!in) {
    error = "cannot read the image: " + OIIO::geterror();
    return false;
  }
  const OIIO::ImageSpec& spec = in->spec();
  if (spec.width <= 0 || spec.height <= 0) {
    error = "the image has no pixels (" + std::to_string(spec.width) + " x " +
            std::to_string(spec.height) + ")";
    return false;
  }
  if (spec.depth > 1 || spec.nchannels <= 0) {
    error = "not a 2D image (depth " + std::to_string(spec.depth) + ", " +
            std::to_string(spec.nchannels) + " channels)";
    return false;
  }
  const uint64_t texels = uint64_t(spec.width) * uint64_t(spec.height);
  if (texels > max_texels) {
    error = "its " + std::to_string(spec.width) + " x " + std::to_string(spec.height) +
            " texels exceed the texture memory budget (room for " + std::to_string(max_texels) +
            " texels)";
    out.over_budget = true;
    return false;
  }
  const int channels = std::min(spec.nchannels, 4);
  out.width = spec.width;
  out.height = spec.height;
  out.rgba.assign(4 * size_t(texels), 0.0f);
  // Straight into the RGBA texels: channel c of each pixel lands in slot c of its texel.
  if (!in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, out.rgba.data(),
                      4 * sizeof(float))) {
    error = "cannot decode the image: " + in->geterror();
    out = {};
    return false;
  }
  const auto base = OIIO::TypeDesc::BASETYPE(spec.format.basetype);
  to_linear_rgba(channels, is_integer_format(base),
                 base == OIIO::TypeDesc::UINT8 || base == OIIO::TypeDesc::INT8, out.rgba);
  return true;
}

bool decode_safely(const EncodedImage& image, uint64_t max_texels, DecodedTexels& out,
                   std::string& error) {
  try {
    return decode(image, max_texels, out, error);
  } catch (const std::exception& e) {  // bad_alloc, or anything OIIO's plugins throw
    error = std::string("cannot decode the image: ") + e.what();
    out = {};
    return false;
  }
}

}  // namespace
}  // namespace topovox::io::detail

// The module's entry point: decode_texture (modules.cpp looks it up by this name).
extern "C" __attribute__((visibility("default"))) bool topovox_texture_decode(
    const topovox::io::detail::EncodedImage& image, uint64_t max_texels,
    topovox::io::detail::DecodedTexels& out, std::string& error) {
  return topovox::io::detail::decode_safely(image, max_texels, out, error);
}
