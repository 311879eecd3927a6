// Bearer-token authentication of the server's calls: the --token-file of accepted token hashes
// (with a name and per-token limits each), the one gate every Voxelizer call passes first, the
// per-token usage that the limits count, and the SIGHUP reload that replaces the set atomically.
#pragma once

#include <grpcpp/grpcpp.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace topovox::service {

// Adds `add` to `counter` unless the sum would pass `limit`; whether it was added (lock-free: the
// counters of uploads and jobs in progress, service-wide and per token).
template <class T>
bool add_within(std::atomic<T>& counter, T add, T limit) {
  T now = counter.load();
  do {
    if (now > limit || add > limit - now) return false;
  } while (!counter.compare_exchange_weak(now, now + add));
  return true;
}

// What one token may use at once; a limit not given in the file is unbounded.
struct TokenLimits {
  int max_jobs = 0;  // Voxelize + Rasterize calls in progress (queued or running); 0: no limit
  // Bytes the token holds on the server: its uploads in progress plus its scenes in the cache.
  // UINT64_MAX: no limit; 0: the token may not upload (PERMISSION_DENIED).
  uint64_t max_upload_bytes = UINT64_MAX;
};

// What a token's calls hold now. Shared by its calls and kept across reloads (by name), so a
// reload neither forgets running jobs nor resets a limit.
struct TokenUsage {
  std::atomic<int> jobs{0};
  std::atomic<uint64_t> uploading{0};  // bytes received by the token's uploads in progress
};

struct Token {
  std::array<unsigned char, 32> hash{};  // SHA-256 of the token
  std::string name;                      // unique in the file; logged, never the token
  TokenLimits limits;
  std::shared_ptr<TokenUsage> usage;
};

// Parses a token file: per line `HASH NAME [max_jobs=N] [max_upload_mib=N]` (HASH: 64 hex digits,
// the SHA-256 of the token; NAME: 1-64 of [A-Za-z0-9._-]), `#` to the end of a line a comment,
// blank lines ignored. Throws Error(kInvalidArgument) "--token-file PATH: line N: why" (an
// unreadable file, a bad hash, name or limit, a repeated hash or name).
std::vector<Token> read_token_file(const std::string& path);

// Who a call is, as the gate decided: without a token file everyone is the same open caller.
struct Caller {
  std::string name;  // the token's name; empty: no authentication on this server
  TokenLimits limits;
  std::shared_ptr<TokenUsage> usage;  // null: no authentication

  // " token=NAME" for the request log (empty without authentication).
  std::string log_field() const;
  // Takes one of the token's max_jobs; false when they are all taken. release_job() gives it back.
  bool claim_job() const;
  void release_job() const;
};

// The outcome of a reload, for the log line.
struct TokenReload {
  bool ok = false;
  std::string message;  // "token file F: N tokens" or why the new file was refused
};

// The accepted tokens. Thread-safe: check() may run on any reactor while reload() swaps the set
// (a call sees the old set or the new one whole).
class TokenGate {
 public:
  // `path` empty: no authentication (check() admits every call). Else reads it (throws as
  // read_token_file).
  explicit TokenGate(const std::string& path);

  bool enabled() const { return !path_.empty(); }
  size_t size() const;
  // The gate: OK and *caller for a known token in `authorization: Bearer TOKEN`, else
  // UNAUTHENTICATED (one message for a missing token, one for every other refusal, which says
  // nothing of why). The hash is compared with every accepted one in constant time.
  grpc::Status check(const grpc::CallbackServerContext& context, Caller* caller) const;
  // Re-reads the file: a good one replaces the set (running calls keep their Caller), a bad one
  // is refused and the old set stays.
  TokenReload reload();

 private:
  std::string path_;
  mutable std::mutex mutex_;
  std::shared_ptr<const std::vector<Token>> tokens_;
};

}  // namespace topovox::service
