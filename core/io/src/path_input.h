// What the SVG and JSON path readers share: the 2x3 matrix and colour types, the error and
// warning conventions (every error names where it was found; warnings are counted by kind).
#pragma once

#include <algorithm>
#include <array>
#include <cctype>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "topovox/io/path_io.h"

namespace topovox::io::path_input {

using Matrix = std::array<double, 6>;  // SVG order (a b c d e f)
using Color = std::array<uint8_t, 4>;

constexpr Matrix kIdentity{1, 0, 0, 1, 0, 0};

inline Matrix multiply(const Matrix& m, const Matrix& n) {  // m * n: n applied first
  return {m[0] * n[0] + m[2] * n[1],        m[1] * n[0] + m[3] * n[1],
          m[0] * n[2] + m[2] * n[3],        m[1] * n[2] + m[3] * n[3],
          m[0] * n[4] + m[2] * n[5] + m[4], m[1] * n[4] + m[3] * n[5] + m[5]};
}

// The viewBox (min_x, min_y, w, h) scaled uniformly to fit a width x height image, centred
// (SVG's default preserveAspectRatio, xMidYMid meet).
inline Matrix fit_view_box(double min_x, double min_y, double w, double h, int width, int height) {
  const double s = std::min(width / w, height / h);
  return {s, 0, 0, s, -min_x * s + 0.5 * (width - w * s), -min_y * s + 0.5 * (height - h * s)};
}

// The fill rule and line cap names SVG and the JSON format share.
inline std::optional<raster2d::FillRule> fill_rule_named(std::string_view name) {
  if (name == "nonzero") return raster2d::FillRule::kNonZero;
  if (name == "evenodd") return raster2d::FillRule::kEvenOdd;
  return std::nullopt;
}
inline std::optional<raster2d::LineCap> line_cap_named(std::string_view name) {
  if (name == "butt") return raster2d::LineCap::kButt;
  if (name == "round") return raster2d::LineCap::kRound;
  if (name == "square") return raster2d::LineCap::kSquare;
  return std::nullopt;
}

[[noreturn]] inline void fail(const std::string& where, const std::string& what) {
  throw Error(StatusCode::kInvalidArgument, where + ": " + what);
}

// Unsupported features met, one line per kind with the number of times.
class Warnings {
 public:
  void add(const std::string& what) { ++counts_[what]; }
  std::vector<std::string> lines() const {
    std::vector<std::string> out;
    for (const auto& [what, n] : counts_)
      out.push_back(what + (n > 1 ? " (" + std::to_string(n) + " times)" : ""));
    return out;
  }

 private:
  std::map<std::string, int> counts_;
};

inline std::string trim(std::string_view s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return std::string(s.substr(a, b - a));
}

// Drops a trailing lone start marker (from a final Z or M): a contour with nothing drawn.
inline void drop_trailing_start_marker(raster2d::Path& path) {
  if (path.contours.empty()) return;
  auto& segs = path.contours.back().segments;
  if (segs.size() == 1 && segs[0].weight == 0) path.contours.pop_back();
}

}  // namespace topovox::io::path_input
