// The gates' shared phrasing of a rejected field: kInvalidArgument with the field's proto path.
#pragma once

#include <cstddef>
#include <string>

#include "topovox/status.h"

namespace topovox::wire {

inline Status invalid(const std::string& message) {
  return {StatusCode::kInvalidArgument, message};
}

// "base[i]": the proto path of a repeated field's element.
inline std::string field(const char* base, size_t i) {
  return std::string(base) + "[" + std::to_string(i) + "]";
}

}  // namespace topovox::wire
