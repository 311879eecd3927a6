// The stats file of stats_json.h: nlohmann's escaping and numbers, on one line.
#include "stats_json.h"

#include "topovox/io/output.h"

namespace topovox::cli {

void write_stats_json(const std::string& path, const StatsJson& stats) {
  // dump() has no one-line form with spaces; the items are joined here so that the file stays
  // one line of "key": value pairs, as readers of these files grep them.
  std::string line = "{";
  for (const auto& [key, value] : stats.items())
    line += (line.size() > 1 ? ", " : "") + StatsJson(key).dump() + ": " + value.dump();
  line += "}\n";
  try {
    io::write_file(path, line);
  } catch (const Error& e) {
    throw Error(e.code(), std::string("--stats-json ") + e.what());
  }
}

}  // namespace topovox::cli
