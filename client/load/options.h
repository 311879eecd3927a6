// topovox-load's command line: the servers, the load shape (closed or open loop) and the default
// scenario's knobs.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "../cli_args.h"

namespace topovox::load {

extern const char* const kUsage;

struct Options {
  std::vector<std::string> servers;
  int connections = 1, concurrency = 10;
  int64_t total = 0;
  double duration = 0, rps = 0, warmup = 0, timeout = 30;
  std::string scenario, mesh = "triangle", target = "crosshair";
  int64_t resolution = 16;
  uint64_t seed = 1;
  bool json = false, quiet = false;
  cli::TlsArgs tls;  // --tls-*: TLS to every server (default plaintext)
};

// Throws Error(kInvalidArgument) naming the flag.
Options parse_options(const std::vector<std::string>& args);

// Throws Error(kInvalidArgument) with `message`.
[[noreturn]] void usage_error(const std::string& message);

}  // namespace topovox::load
