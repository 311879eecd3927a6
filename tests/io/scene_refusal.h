// The scene tests' check of a refused scene: parse_scene fails with kInvalidArgument and a
// message that holds every expected piece (the file, the geometry, the field).
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "topovox/io/scene_io.h"

namespace topovox::test {

// Expects parse_scene(text) (named "s.json", base ".") to fail with kInvalidArgument, the
// message holding every piece of `parts`.
inline void expect_refused(const std::string& text, const std::vector<std::string>& parts) {
  try {
    io::parse_scene(text, ".", "s.json");
    ADD_FAILURE() << "accepted: " << text;
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kInvalidArgument) << e.what();
    for (const std::string& p : parts)
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos)
          << text << "\n  -> " << e.what() << " lacks " << p;
  }
}

}  // namespace topovox::test
