// Content hashes of serialized scenes: the scene ids of UploadScene and of requests by id.
#pragma once

#include <string>
#include <string_view>

namespace topovox::wire {

// "sha256:" + 64 lowercase hex digits of `bytes`.
std::string content_hash(std::string_view bytes);

}  // namespace topovox::wire
