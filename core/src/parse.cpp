// Strict numbers from text (topovox/parse.h).
#include "topovox/parse.h"

#include <charconv>
#include <cmath>

#include "topovox/status.h"

namespace topovox {

int64_t parse_int(const std::string& what, const std::string& text, int64_t lo, int64_t hi) {
  int64_t v = 0;
  const char* end = text.data() + text.size();
  auto [p, ec] = std::from_chars(text.data(), end, v);
  if (ec != std::errc() || p != end)
    throw Error(StatusCode::kInvalidArgument, what + ": '" + text + "' is not an integer");
  if (v < lo || v > hi)
    throw Error(StatusCode::kInvalidArgument, what + ": " + text + " is outside [" +
                                                  std::to_string(lo) + ", " + std::to_string(hi) +
                                                  "]");
  return v;
}

double parse_double(const std::string& what, const std::string& text) {
  double v = 0;
  const char* end = text.data() + text.size();
  auto [p, ec] = std::from_chars(text.data(), end, v);
  if (ec != std::errc() || p != end)
    throw Error(StatusCode::kInvalidArgument, what + ": '" + text + "' is not a number");
  if (!std::isfinite(v))
    throw Error(StatusCode::kInvalidArgument, what + ": " + text + " is not finite");
  return v;
}

}  // namespace topovox
