// topovox-load's usage text and strict flag parsing.
#include "options.h"

#include <algorithm>

#include "topovox/status.h"

namespace topovox::load {

const char* const kUsage = R"(topovox-load: load generator for topovox-server

usage: topovox-load --server HOST:PORT[,HOST:PORT...] [options]

  --server LIST          servers; several are spread with gRPC round_robin (one name that
                         resolves to several addresses, e.g. a headless Service, works too)
  --connections N        gRPC channels (TCP connections per server) to spread calls over (1)
  --concurrency C        closed loop: C calls in flight; open loop: at most C in flight (10)
  --total N              measured calls (closed or open loop)
  --duration S           measured seconds (default 10 when --total is not given)
  --rps R                open loop: calls start at R per second; latency counts from the
                         intended start, so queueing in the client is not hidden
  --warmup S             seconds of calls before measuring (not reported; default 0)
  --timeout S            each call's deadline (default 30)
  --scenario FILE        JSON scenario (below); else one kind from --mesh/--resolution/--target
  --mesh FILE|triangle   the mesh of the default scenario (default: a single triangle)
  --resolution N         default scenario's resolution (16)
  --target NAME          default scenario's target (crosshair)
  --seed N               random choices (1)
  --json                 print the report as JSON (ghz-like field names; durations in ns)
  --quiet                no live progress line
  --tls-ca FILE          TLS: verify the servers' certificates against this CA (PEM)
  --tls-cert FILE --tls-key FILE   mutual TLS: the client's certificate and key (PEM)
  --tls-server-name N    TLS: check the certificates for name N (needed with several IPv4
                         servers in one round_robin channel, whose authority is the list)
  --token-file FILE      the bearer token (the file holds the token) sent with every call;
                         default: the environment's TOPOVOX_TOKEN, else none

scenario file:
  {"meshes": [{"name": "bunny", "path": "bunny00.off"}, {"name": "tri", "builtin": "triangle"}],
   "requests": [{"name": "small", "mesh": "tri", "resolution": 16, "target": "crosshair",
                 "weight": 8, "region": [0, 0, 0, 8, 8, 8], "chunk_bytes": 0}, ...],
   "invalid_fraction": 0.1, "cancel_fraction": 0.05, "slow_reader_fraction": 0.05,
   "slow_reader_ms": 2}
  Meshes are uploaded once to every server and requested by id. Invalid requests ask for
  resolution 0 (INVALID_ARGUMENT); cancelled ones are cancelled after 0-2 received messages;
  slow readers sleep slow_reader_ms before each read.
)";

void usage_error(const std::string& m) {
  throw Error(StatusCode::kInvalidArgument, m);
}

Options parse_options(const std::vector<std::string>& args) {
  Options o;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) usage_error(a + ": needs a value");
      return args[++i];
    };
    auto positive = [&](double v) {
      if (!(v > 0)) usage_error(a + ": must be > 0");
      return v;
    };
    if (cli::tls_flag(a, value, o.tls)) continue;
    if (a == "--server") {
      const std::string list = value();
      o.servers.clear();
      for (size_t b = 0;;) {
        const size_t e = std::min(list.find(',', b), list.size());
        const std::string one = list.substr(b, e - b);
        if (one.find(':') == std::string::npos)
          usage_error(a + ": '" + one + "' is not HOST:PORT (give HOST:PORT[,HOST:PORT...])");
        o.servers.push_back(one);
        if (e == list.size()) break;
        b = e + 1;
      }
    } else if (a == "--connections") {
      o.connections = int(cli::parse_int(a, value(), 1, 1024));
    } else if (a == "--concurrency" || a == "-c") {
      o.concurrency = int(cli::parse_int(a, value(), 1, 10000));
    } else if (a == "--total" || a == "-n") {
      o.total = cli::parse_int(a, value(), 1, int64_t{1} << 40);
    } else if (a == "--duration") {
      o.duration = positive(cli::parse_double(a, value()));
    } else if (a == "--rps") {
      o.rps = positive(cli::parse_double(a, value()));
    } else if (a == "--warmup") {
      o.warmup = cli::parse_double(a, value());
      if (o.warmup < 0) usage_error(a + ": must be >= 0");
    } else if (a == "--timeout") {
      o.timeout = positive(cli::parse_double(a, value()));
    } else if (a == "--scenario") {
      o.scenario = value();
    } else if (a == "--mesh") {
      o.mesh = value();
    } else if (a == "--resolution") {
      o.resolution = cli::parse_int(a, value(), 1, 16384);
    } else if (a == "--target") {
      o.target = value();
    } else if (a == "--seed") {
      o.seed = uint64_t(cli::parse_int(a, value(), 0, INT64_MAX));
    } else if (a == "--json") {
      o.json = true;
    } else if (a == "--quiet" || a == "-q") {
      o.quiet = true;
    } else {
      usage_error("unexpected argument '" + a + "' (see topovox-load --help)");
    }
  }
  if (o.servers.empty()) usage_error("--server HOST:PORT is required");
  if (o.total > 0 && o.duration > 0) usage_error("--total and --duration: give one of them");
  if (o.total == 0 && o.duration == 0) o.duration = 10;
  return o;
}

}  // namespace topovox::load
