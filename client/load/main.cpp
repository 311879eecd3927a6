// topovox-load: a load generator for topovox-server (closed and open loop, scenario mixes,
// streaming metrics, ghz-like JSON report). See `topovox-load --help`.
#include <sys/resource.h>

#include <cstdio>
#include <ctime>
#include <string>
#include <vector>

#include "options.h"
#include "report.h"
#include "runner.h"
#include "scenario.h"
#include "topovox/status.h"

namespace topovox::load {
namespace {

double cpu_seconds() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
         double(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) / 1e6;
}

int run(const std::vector<std::string>& args) {
  const Options o = parse_options(args);
  const Scenario sc = load_scenario(o);
  Runner runner(o, sc);
  runner.upload();
  if (o.warmup > 0) runner.phase(false, 0, o.warmup);
  const double cpu0 = cpu_seconds();
  RunFacts facts;
  char date[64];
  const std::time_t t = std::time(nullptr);
  std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  facts.date = date;
  runner.phase(true, o.total, o.duration);
  facts.cpu_seconds = cpu_seconds() - cpu0;
  facts.elapsed = runner.elapsed();
  facts.reuploads = runner.reuploads();
  const nlohmann::json r = make_report(o, sc, runner.stats(), facts);
  if (o.json)
    std::printf("%s\n", r.dump(2).c_str());
  else
    print_human(r);
  return 0;
}

}  // namespace
}  // namespace topovox::load

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (!args.empty() && (args[0] == "--help" || args[0] == "-h")) {
    std::fputs(topovox::load::kUsage, stdout);
    return 0;
  }
  try {
    return topovox::load::run(args);
  } catch (const topovox::Error& e) {
    std::fprintf(stderr, "topovox-load: error: %s\n", e.what());
    return e.code() == topovox::StatusCode::kInvalidArgument ? 2 : 4;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "topovox-load: internal error: %s\n", e.what());
    return 4;
  }
}
