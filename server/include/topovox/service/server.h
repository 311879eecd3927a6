// The topovox.v1.Voxelizer gRPC service (callback API) and a server that hosts it with health
// and reflection. Reactors never block: every job runs on its own worker thread, which admits it
// (bounded concurrency with a bounded wait), validates it, runs the engine and streams the tiles
// one write at a time, so a slow reader pauses the engine.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "topovox/v1/voxelizer.grpc.pb.h"

namespace grpc {
class Server;
}

namespace topovox::service {

// Every limit of the server; each has a flag and an environment variable (see server/main.cpp).
struct ServerConfig {
  std::string listen = "127.0.0.1:50051";  // host:port; port 0 picks a free one
  int engine_threads = 0;                  // per job; 0: all cores
  int max_jobs = 2;                        // Voxelize jobs running at once
  int max_queued = 16;                     // jobs waiting for a slot; more -> RESOURCE_EXHAUSTED
  double queue_wait_seconds = 2.0;         // longest wait for a slot -> RESOURCE_EXHAUSTED
  uint64_t max_triangles = uint64_t{1} << 26;        // primitives (and control points) per scene
  int64_t max_grid_dim = 16384;                      // voxels per grid axis
  uint64_t max_raster_pixels = uint64_t{1} << 28;    // Rasterize: width * height
  uint64_t max_raster_segments = uint64_t{1} << 26;  // Rasterize: segments over all paths
  uint64_t max_bricks = uint64_t{1} << 26;           // output bricks per job
  uint64_t memory_budget = uint64_t{4} << 30;        // bytes per job (engine estimate)
  double max_job_seconds = 600;  // applied when the client sets no earlier deadline
  // A stream whose client reads nothing (or an upload that sends nothing) for this long is ended
  // with RESOURCE_EXHAUSTED, freeing its job slot and buffers.
  double max_stall_seconds = 20;
  uint64_t max_scene_bytes = uint64_t{1} << 30;     // UploadScene total
  uint64_t max_message_bytes = uint64_t{64} << 20;  // one received message
  uint64_t cache_bytes = uint64_t{2} << 30;         // scene cache (LRU)
  uint32_t default_chunk_bytes = 256 << 10;         // BrickChunk payload
  uint32_t max_chunk_bytes = 4 << 20;
  double drain_seconds = 30;  // SIGTERM: grace for in-flight jobs
  // Connections are closed (GOAWAY, then drain_seconds of grace for their calls) after this long,
  // so that clients of a headless Service reconnect and see new replicas; 0: never.
  double max_connection_age_seconds = 0;
  // TLS, as PEM text (server/src/tls.h reads and checks the files): an empty certificate means
  // plaintext. With a client CA, clients must present a certificate it signed (mutual TLS).
  std::string tls_cert_pem, tls_key_pem, tls_client_ca_pem;
  // Bearer tokens (server/src/tokens.h): the file of accepted token hashes; empty: every call is
  // served without authentication. Read when the server starts (a malformed file throws
  // Error(kInvalidArgument) naming the file and the line) and again by reload_tokens().
  std::string token_file;
  // With tokens, a scene uploaded with one token is invisible to the others (NOT_FOUND, as an
  // unknown id) unless this is set.
  bool shared_scenes = false;
  bool reflection = true;  // grpc.reflection.v1alpha.ServerReflection (health is always on)
  bool log = true;         // one structured line per request on stderr
};

// The server's own accounting of jobs, for operators and tests.
struct JobRecord {
  uint64_t id = 0;
  std::string status;  // "OK", "CANCELLED", ... ("" while running)
  bool running = false;
  std::chrono::steady_clock::time_point started;         // admitted (slot taken)
  std::chrono::steady_clock::time_point stop_asked;      // cancel / deadline seen (else epoch)
  std::chrono::steady_clock::time_point engine_stopped;  // engine returned or threw
  uint64_t chunks = 0;
  uint64_t bytes_written = 0;        // chunk payload handed to gRPC
  uint64_t peak_buffered_bytes = 0;  // most bytes the stream held at once (server side)
};

struct ServiceStats {
  int running_jobs = 0;
  int queued_jobs = 0;
  uint64_t started_jobs = 0;
  uint64_t refused_jobs = 0;  // RESOURCE_EXHAUSTED at admission
  uint64_t cached_scenes = 0;
  uint64_t cached_bytes = 0;
  uint64_t upload_bytes = 0;  // received by uploads in progress (bounded by cache_bytes)
  // Authentication: calls refused by the token gate (before any work: such a call starts no job
  // and receives no upload bytes), calls a known token may not make, and calls refused for a
  // token's own limit (max_jobs, max_upload_mib).
  uint64_t unauthenticated_calls = 0;
  uint64_t permission_denied_calls = 0;
  uint64_t token_limited_calls = 0;
  uint64_t token_reloads = 0, token_reloads_refused = 0;
  uint64_t accepted_tokens = 0;   // in the token file as last (re)loaded
  std::vector<JobRecord> recent;  // the last 256 jobs, oldest first
};

class VoxelizerService;

// A gRPC server hosting the Voxelizer service, grpc.health.v1 and reflection.
class Server {
 public:
  explicit Server(const ServerConfig& config);
  ~Server();  // shuts down at once: running jobs are cancelled
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  int port() const { return port_; }
  ServiceStats stats() const;
  // SIGHUP: re-reads config.token_file. A good file replaces the accepted tokens at once (calls
  // in progress go on); a bad one is refused and the old set stays. Returns whether the new file
  // was taken and the line to log.
  std::pair<bool, std::string> reload_tokens();
  // SIGTERM behaviour: health NOT_SERVING, new calls UNAVAILABLE, waits up to drain_seconds for
  // in-flight jobs, then stops the server. Returns whether every job finished in time.
  bool drain();
  void wait();  // until the server has shut down

 private:
  ServerConfig config_;
  std::unique_ptr<VoxelizerService> service_;
  std::unique_ptr<grpc::Server> server_;
  int port_ = 0;
};

}  // namespace topovox::service
