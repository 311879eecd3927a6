// The --stats-json file of the CLI's runs (local, remote, sharded, rasterize): counts and timings
// as one JSON object on one line, keys in the order given.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace topovox::cli {

// Keys keep the order they were added in.
using StatsJson = nlohmann::ordered_json;

// Writes `stats` to `path` as {"key": value, ...} and a newline (strings escaped, numbers in
// their shortest exact form), as every output is written (topovox/io/output.h). Throws Error
// "--stats-json PATH: ..." with io::write_file's code.
void write_stats_json(const std::string& path, const StatsJson& stats);

}  // namespace topovox::cli
