// Running commands from tests: a shell command's exit status and output, and the topovox CLI
// under an address-space limit.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace topovox::test {

struct CmdRun {
  int code;
  std::string output;  // stdout and stderr together
};

// Runs `cmd` through the shell; code is the exit status (-1 if it did not exit normally).
inline CmdRun shell(const std::string& cmd) {
  CmdRun r{-1, {}};
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// Runs the CLI with `args`, with a 2 GB address-space limit so that an attempt to allocate
// something absurd shows up as a failure instead of passing unnoticed (not under
// AddressSanitizer, which reserves terabytes of shadow address space).
inline CmdRun topovox(const std::string& args) {
#ifdef TOPOVOX_SANITIZED
  const std::string limit;
#else
  const std::string limit = "ulimit -v 2000000; ";
#endif
  return shell(limit + std::string(TOPOVOX_CLI) + " " + args);
}

}  // namespace topovox::test
