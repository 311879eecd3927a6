// The service's decoder of inline textures: io's decoding (OpenImageIO, within what the job's
// budget leaves), where a client's bad image is an error naming the field, not a fallback.
#include "texture_decoder.h"

#include <string>
#include <string_view>

#include "topovox/io/texture_io.h"

namespace topovox::service {

namespace {

class ImageTextureDecoder final : public wire::TextureDecoder {
 public:
  // Each inline texture is decoded once, on its own (the gate counts its bytes in the scene).
  Status decode(std::string_view data, std::string_view format, uint64_t max_bytes,
                std::shared_ptr<const Texture>* out) const override {
    return io::decode_texture(data.data(), data.size(), std::string(format), max_bytes, out);
  }
};

}  // namespace

const wire::TextureDecoder& texture_decoder() {
  static const ImageTextureDecoder decoder;
  return decoder;
}

}  // namespace topovox::service
