// Error reporting of the topovox library: a status code and a message that names the offending
// field. Core code throws topovox::Error; each boundary (CLI, server) translates it once.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>

namespace topovox {

enum class StatusCode {
  kOk = 0,
  kInvalidArgument,    // malformed or out-of-range input; the message names the field
  kNotFound,           // a named resource (file, scene id) does not exist
  kResourceExhausted,  // the request is over a limit (memory budget, output size)
  kCancelled,          // the caller's cancel token fired
  kDeadlineExceeded,   // the cancel token's deadline passed
  kInternal,           // a bug or a failure of an underlying library
};

const char* status_code_name(StatusCode code);

// A size for messages: `bytes` in MiB, rounded up ("241 MiB").
std::string mib_text(uint64_t bytes);

// The result of a validation gate. Cheap to copy; ok() when code == kOk.
class Status {
 public:
  Status() = default;
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}
  static Status Ok() { return {}; }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

// Thrown by long calls (voxelize, import, export). what() is the message.
class Error : public std::runtime_error {
 public:
  Error(StatusCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  explicit Error(const Status& status) : Error(status.code(), status.message()) {}
  StatusCode code() const { return code_; }
  Status status() const { return {code_, what()}; }

 private:
  StatusCode code_;
};

// Throws Error(status) unless status.ok().
inline void throw_if_error(const Status& status) {
  if (!status.ok()) throw Error(status);
}

}  // namespace topovox
