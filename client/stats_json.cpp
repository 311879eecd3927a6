// The stats file of stats_json.h: nlohmann's escaping and numbers, on one line.
#include "stats_json.h"

#include "topovox/io/output.h"

namespace topovox::cli {

void write_stats_json(const std::string& path, const StatsJson& stats,
                      const io::OutputOptions& output) {
  // dump() has no one-line form with spaces; the items are joined here so that the file stays
  // one line of "key": value pairs, as readers of these files grep them.
  std::string line = "{";
  for (const auto& [key, value] : stats.items())
    line += (line.size() > 1 ? ", " : "") + StatsJson(key).dump() + ": " + value.dump();
  line += "}\n";
  try {
    io::write_file(path, line, output);
  } catch (const Error& e) {
    throw Error(e.code(), std::string("--stats-json ") + e.what());
  }
}

namespace {

bool has_solid_pass(const VoxelizeOptions& o) {
  return o.fill || o.target == Target::kCenter;
}

bool looks_at_boundary(const VoxelizeOptions& o) {
  return o.inside == InsideRule::kAuto || o.inside == InsideRule::kGeneralized;
}

}  // namespace

void add_inside_stats(StatsJson& json, const VoxelizeOptions& asked, InsideRule used,
                      uint64_t boundary_edges) {
  if (!has_solid_pass(asked)) return;
  json["inside"] = inside_name(used);
  if (looks_at_boundary(asked)) json["boundary_edges"] = boundary_edges;
}

std::string inside_choice(const VoxelizeOptions& asked, InsideRule used, uint64_t boundary_edges) {
  if (asked.inside != InsideRule::kAuto || !has_solid_pass(asked)) return "";
  const std::string why = boundary_edges == 0
                              ? "meshes closed"
                              : "mesh open: " + std::to_string(boundary_edges) + " boundary edges";
  return std::string("inside: auto -> ") + inside_name(used) + " (" + why + ")";
}

}  // namespace topovox::cli
