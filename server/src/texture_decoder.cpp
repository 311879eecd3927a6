#include "texture_decoder.h"

#include <string>
#include <string_view>
#include <vector>

#include "topovox/io/texture_io.h"

namespace topovox::service {

namespace {

constexpr std::string_view kKey = "inline texture";

// io's warning ("texture KEY: WHY; the material's base colour is used") as a refusal: WHY (a
// client's bad image is an error here, not a fallback).
std::string refusal(const std::vector<std::string>& warnings) {
  if (warnings.empty()) return "the image cannot be decoded";
  std::string why = warnings.front();
  const std::string prefix = "texture " + std::string(kKey) + ": ";
  if (why.starts_with(prefix)) why.erase(0, prefix.size());
  const std::string_view fallback = "; the material's base colour is used";
  if (why.ends_with(fallback)) why.erase(why.size() - fallback.size());
  return why;
}

class ImageTextureDecoder final : public wire::TextureDecoder {
 public:
  Status decode(std::string_view data, std::string_view format, uint64_t max_bytes,
                std::shared_ptr<const Texture>* out) const override {
    // A cache per texture: each inline texture is decoded once, within what the budget leaves.
    io::TextureCache cache(max_bytes);
    std::vector<std::string> warnings;
    std::shared_ptr<const Texture> texture =
        cache.encoded(std::string(kKey), data.data(), data.size(), std::string(format), warnings);
    if (!texture) return {StatusCode::kInvalidArgument, refusal(warnings)};
    *out = std::move(texture);
    return {};
  }
};

}  // namespace

const wire::TextureDecoder& texture_decoder() {
  static const ImageTextureDecoder decoder;
  return decoder;
}

}  // namespace topovox::service
