// The --stats-json file of the CLI's runs (local, remote, sharded, rasterize): counts and timings
// as one JSON object on one line, keys in the order given.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "topovox/io/output.h"
#include "topovox/voxelize.h"

namespace topovox::cli {

// Keys keep the order they were added in.
using StatsJson = nlohmann::ordered_json;

// Writes `stats` to `path` as {"key": value, ...} and a newline (strings escaped, numbers in
// their shortest exact form), as every output is written (topovox/io/output.h). Throws Error
// "--stats-json PATH: ..." with io::write_file's code.
void write_stats_json(const std::string& path, const StatsJson& stats,
                      const io::OutputOptions& output = {});

// The inside rule's keys, only for a run with a solid pass (center target or --fill; other runs
// keep their keys): "inside", the rule that ran (auto resolved), and with --inside auto or
// generalized "boundary_edges", the open edges the rule found (0: closed).
void add_inside_stats(StatsJson& json, const VoxelizeOptions& asked, InsideRule used,
                      uint64_t boundary_edges);
// What --inside auto chose, the line the CLI prints on stderr, e.g. "inside: auto -> generalized
// (mesh open: 12 boundary edges)"; empty unless `asked` is auto.
std::string inside_choice(const VoxelizeOptions& asked, InsideRule used, uint64_t boundary_edges);

}  // namespace topovox::cli
