// Textures for the colour attribute: images decoded once per job (OpenImageIO, in a module loaded
// on first use) into mip-mapped linear RGBA in memory, and sampled filtered by the footprint.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "topovox/attributes.h"
#include "topovox/status.h"

namespace topovox::io {

// Bytes a make_texture of width x height holds: 16 per texel (linear RGBA floats) over the whole
// mip chain, about 4/3 of level 0.
uint64_t texture_bytes(uint64_t width, uint64_t height);

// A mip-mapped texture over linear RGBA texels (4 floats each, rows from the image's top row
// down; width, height >= 1, rgba.size() == 4 * width * height). Each level halves the one
// before (rounding down, at least 1), a texel the box average of the texels it covers (the last
// texel of an odd row or column also takes the odd one), down to 1 x 1.
// sample(u, v, du, dv): v = 0 is the image's top row, as in glTF (importers convert other
// conventions), wrap = repeat on both axes; texel centres at ((i + 0.5) / w, (j + 0.5) / h).
// The level of detail is log2 of the footprint's larger side in level-0 texels,
// max(du * w, dv * h) (0 or a footprint of at most a texel: level 0), clamped to the last level;
// the value is bilinear within the two levels around it and linear between them (trilinear).
// Deterministic and thread-safe.
std::shared_ptr<const Texture> make_texture(int width, int height, std::vector<float> rgba);

// One encoded image in memory (`format`: its file extension without the dot, "png", "jpg"),
// decoded into a texture of at most `budget_bytes` (texture_bytes), for a caller to whom a bad
// image is an error rather than a fallback (the service's inline textures). kInvalidArgument with
// the reason (empty, unreadable, 0 x 0, not 2D, truncated, the image module missing);
// kResourceExhausted when the header's size does not fit the budget (refused before any texel is
// allocated). Messages do not name the image: the caller does. Thread-safe.
Status decode_texture(const void* data, size_t size, const std::string& format,
                      uint64_t budget_bytes, std::shared_ptr<const Texture>* out);

// The textures of one job: each image decoded once, however many materials use it, and all of
// them together held within `budget_bytes` (texture_bytes of each). An image that cannot be read,
// is 0 x 0, is truncated or broken, or does not fit in what is left of the budget (checked from
// its header, before any pixel is allocated) gives nullptr and one warning naming it; the
// material then keeps its base colour. Thread-safe.
class TextureCache {
 public:
  explicit TextureCache(uint64_t budget_bytes = uint64_t{1} << 30) : budget_(budget_bytes) {}

  // The image file at `path`.
  std::shared_ptr<const Texture> file(const std::string& path, std::vector<std::string>& warnings);
  // An encoded image in memory (a glb's embedded texture): `key` names it in messages and in the
  // cache, `format` is its file extension without the dot ("png", "jpg").
  std::shared_ptr<const Texture> encoded(const std::string& key, const void* data, size_t size,
                                         const std::string& format,
                                         std::vector<std::string>& warnings);
  // width x height sRGB RGBA8 texels (r, g, b, a bytes), rows from the top (Assimp's uncompressed
  // embedded textures).
  std::shared_ptr<const Texture> rgba8(const std::string& key, uint32_t width, uint32_t height,
                                       const uint8_t* texels, std::vector<std::string>& warnings);

  uint64_t bytes() const;  // held by the textures decoded so far
  uint64_t budget() const { return budget_; }

 private:
  struct Source;
  std::shared_ptr<const Texture> load(const Source& source, std::vector<std::string>& warnings);

  uint64_t budget_;
  mutable std::mutex mutex_;
  uint64_t bytes_ = 0;
  std::map<std::string, std::shared_ptr<const Texture>> loaded_;  // nullptr: refused once
};

}  // namespace topovox::io
