// The texture decoder in the OpenImageIO module libtopovox_image.so (loaded on first use by
// modules.cpp): an encoded image (a file, or bytes in memory such as a glb's embedded texture)
// into linear RGBA floats, its size checked against a bound before a pixel is allocated.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace topovox::io::detail {

// An encoded image: the file `name`, or (data != nullptr) `size` bytes in memory whose format the
// extension of `name` gives ("embedded.png").
struct EncodedImage {
  std::string name;
  const void* data = nullptr;
  size_t size = 0;
};

// Linear RGBA, 4 floats per texel, rows from the image's top row down.
struct DecodedTexels {
  int width = 0, height = 0;
  std::vector<float> rgba;
  // Set with a false return when the header's size is over max_texels (a limit, not bad bytes).
  bool over_budget = false;
};

// Decodes subimage 0, level 0 of `image` into `out`. Integer pixel formats (8 and 16 bit) are
// sRGB-encoded and converted to linear; float and half formats (EXR) are linear as stored; alpha
// is linear. One channel is grey (opaque), two grey and alpha, three RGB (opaque). The header's
// size is checked first: 0 x 0 images, volumes, and more than `max_texels` texels are refused.
// Returns false with the reason in `error` (without the image's name). Never throws.
bool decode_texture(const EncodedImage& image, uint64_t max_texels, DecodedTexels& out,
                    std::string& error);

}  // namespace topovox::io::detail
