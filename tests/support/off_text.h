// A mesh as the text of an OFF file, for tests that hand the CLI a mesh they built.
#pragma once

#include <string>

#include "topovox/geometry.h"

namespace topovox::test {

// Positions with 6 decimals (std::to_string), triangles as "3 a b c" faces.
inline std::string off_text(const Mesh& m) {
  std::string s = "OFF\n" + std::to_string(m.vertex_count()) + " " +
                  std::to_string(m.triangle_count()) + " 0\n";
  for (size_t v = 0; v < m.vertex_count(); ++v)
    s += std::to_string(m.positions[3 * v]) + " " + std::to_string(m.positions[3 * v + 1]) + " " +
         std::to_string(m.positions[3 * v + 2]) + "\n";
  for (size_t t = 0; t < m.triangle_count(); ++t)
    s += "3 " + std::to_string(m.triangles[3 * t]) + " " + std::to_string(m.triangles[3 * t + 1]) +
         " " + std::to_string(m.triangles[3 * t + 2]) + "\n";
  return s;
}

}  // namespace topovox::test
