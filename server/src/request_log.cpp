// The request log's lines (see request_log.h).
#include "request_log.h"

#include <cstdio>

#include "topovox/wire/client_text.h"
#include "topovox/wire/grpc_status.h"

namespace topovox::service {

void Logger::line(const std::string& text) {
  if (!enabled_) return;
  std::lock_guard lock(mutex_);
  std::fprintf(stderr, "topovox-server: %s\n", text.c_str());
  std::fflush(stderr);
}

std::string quoted(const std::string& s) {
  return wire::log_quoted(s);
}

std::string request_line(const char* rpc, uint64_t id, const std::string& fields,
                         std::chrono::steady_clock::time_point arrived,
                         const grpc::Status& status) {
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(
      std::chrono::steady_clock::now() - arrived);
  return std::string("rpc=") + rpc + " id=" + std::to_string(id) + " " + fields +
         " ms=" + std::to_string(int64_t(ms.count())) +
         " status=" + wire::grpc_code_name(status.error_code()) +
         (status.ok()
              ? ""
              : " msg=" + wire::log_quoted(status.error_message(), wire::kMaxStatusMessage));
}

}  // namespace topovox::service
