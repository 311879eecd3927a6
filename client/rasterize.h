// topovox rasterize: 2D paths (SVG or JSON) to pixels with a chosen connectivity target.
#pragma once

#include <string>
#include <vector>

namespace topovox::cli {

// Runs `topovox rasterize ARGS...`; returns the exit status. Throws Error like the other commands.
int run_rasterize(const std::vector<std::string>& args);

}  // namespace topovox::cli
