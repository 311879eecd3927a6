// Names of status codes, for messages and logs.
#include "topovox/status.h"

namespace topovox {

const char* status_code_name(StatusCode code) {
  switch (code) {
    case StatusCode::kOk:
      return "OK";
    case StatusCode::kInvalidArgument:
      return "INVALID_ARGUMENT";
    case StatusCode::kNotFound:
      return "NOT_FOUND";
    case StatusCode::kResourceExhausted:
      return "RESOURCE_EXHAUSTED";
    case StatusCode::kCancelled:
      return "CANCELLED";
    case StatusCode::kDeadlineExceeded:
      return "DEADLINE_EXCEEDED";
    case StatusCode::kInternal:
      return "INTERNAL";
  }
  return "UNKNOWN";
}

std::string mib_text(uint64_t bytes) {
  return std::to_string((bytes >> 20) + ((bytes & ((uint64_t{1} << 20) - 1)) != 0)) + " MiB";
}

}  // namespace topovox
