// The server's request log: one key=value line per request on stderr, written whole under a lock
// so that lines of concurrent requests never interleave.
#pragma once

#include <grpcpp/support/status.h>

#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace topovox::service {

class Logger {
 public:
  explicit Logger(bool enabled) : enabled_(enabled) {}
  void line(const std::string& text);

 private:
  bool enabled_;
  std::mutex mutex_;
};

// A client's string (or a message that may contain one) as a log field value: in double quotes,
// escaped and truncated (wire::log_quoted), so that no request can forge or flood a line.
std::string quoted(const std::string& s);

// "rpc=RPC id=ID FIELDS ms=MS status=CODE" and " msg=..." for a failure: the line of a request
// that arrived at `arrived` and ended with `status`.
std::string request_line(const char* rpc, uint64_t id, const std::string& fields,
                         std::chrono::steady_clock::time_point arrived, const grpc::Status& status);

}  // namespace topovox::service
