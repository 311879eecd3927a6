// The server's decoder of inline textures (scene.materials[i].base_color_texture): io's texture
// decoding (OpenImageIO, the size checked from the header against what the job's budget leaves).
#pragma once

#include "topovox/wire/scene.h"

namespace topovox::service {

// One for the whole server (stateless; thread-safe).
const wire::TextureDecoder& texture_decoder();

}  // namespace topovox::service
