// topovox-server: the gRPC voxelization service. Flags (or TOPOVOX_SERVER_* environment
// variables) set the address, threads and every limit; SIGTERM/SIGINT drain and exit 0; SIGHUP
// re-reads the token file.
#include <signal.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "tls.h"
#include "topovox/parse.h"
#include "topovox/service/server.h"
#include "topovox/status.h"
#include "topovox/version.h"

namespace {

using topovox::Error;
using topovox::parse_double;
using topovox::parse_int;
using topovox::StatusCode;
using topovox::service::ServerConfig;
using topovox::service::TlsFiles;

// The command line: the server's configuration, and what main() does with it before listening.
struct Settings {
  ServerConfig config;
  TlsFiles tls;           // read and checked into config before the server starts
  bool insecure = false;  // plaintext on a non-loopback address allowed
};

constexpr const char* kUsage = R"(topovox-server: the topovox gRPC voxelization service

usage: topovox-server [flags] | --help | --version

Each flag can also come from the environment: --max-jobs N is TOPOVOX_SERVER_MAX_JOBS=N
(a flag wins over the environment).

  --listen HOST:PORT        address (default 127.0.0.1:50051; port 0: any free port, printed)
  --port N                  shorthand for --listen 0.0.0.0:N
  --threads N               engine threads per job (default 0: all cores)
  --max-jobs N              Voxelize jobs running at once (default 2)
  --max-queued N            jobs waiting for a slot, beyond that RESOURCE_EXHAUSTED (default 16)
  --queue-wait-ms N         longest wait for a slot (default 2000)
  --max-triangles N         primitives per scene: triangles + quads (instanced copies included),
                            analytic primitives, curve segments, subdivision faces; also the
                            limit of control points (default 67108864)
  --max-grid-dim N          voxels per grid axis (default 16384)
  --max-raster-pixels N     Rasterize: width * height per image (default 268435456)
  --max-raster-segments N   Rasterize: path segments per request (default 67108864)
  --max-bricks N            output bricks per job (default 67108864)
  --memory-budget-mib N     engine memory per job (default 4096)
  --max-job-seconds S       job time limit when the client sets no earlier deadline (default 600)
  --max-stall-seconds S     a stream whose client reads nothing, or an upload that sends nothing,
                            for S seconds is ended with RESOURCE_EXHAUSTED (default 20)
  --max-scene-mib N         UploadScene size (default 1024)
  --max-message-mib N       largest received message (default 64)
  --cache-mib N             scene cache, LRU (default 2048)
  --chunk-kib N             default BrickChunk payload (default 256)
  --drain-seconds S         SIGTERM grace for in-flight jobs (default 30)
  --max-connection-age-seconds S
                            close each connection after S seconds (its calls get
                            --drain-seconds to finish), so clients of a headless Service
                            reconnect and see new replicas (default 0: never)
  --tls-cert FILE           TLS: the server's certificate chain (PEM); with --tls-key
  --tls-key FILE            TLS: its private key (PEM, unencrypted)
  --tls-client-ca FILE      mutual TLS: clients must present a certificate signed by this CA
  --insecure                allow plaintext on a non-loopback address (refused otherwise:
                            plaintext is for 127.0.0.0/8, ::1, localhost and unix: sockets)
                            (environment: TOPOVOX_SERVER_INSECURE=1)
  --token-file FILE         bearer tokens: every Voxelizer call must carry one whose SHA-256
                            is on a line of FILE ("HASH NAME [max_jobs=N] [max_upload_mib=N]",
                            see README "Service"); re-read on SIGHUP (default: none, no
                            authentication)
  --shared-scenes           with --token-file: a scene uploaded with one token may be used by
                            the others (default: each token sees its own uploads only)
  --no-reflection           no gRPC server reflection (health stays)
  --quiet                   no per-request log lines
)";

[[noreturn]] void usage_error(const std::string& message) {
  throw Error(StatusCode::kInvalidArgument, message);
}

double to_seconds(const std::string& flag, const std::string& text) {
  const double v = parse_double(flag, text);
  if (v < 0 || v > 1e7) usage_error(flag + ": " + text + " is not a number of seconds in [0, 1e7]");
  return v;
}

// A switch's value in the environment (TOPOVOX_SERVER_INSECURE=1) or as --flag=VALUE.
bool parse_switch(const std::string& flag, const std::string& value) {
  if (value != "0" && value != "1" && value != "true" && value != "false")
    usage_error(flag + ": '" + value + "' is not 1, 0, true or false");
  return value == "1" || value == "true";
}

// The connection flags (TLS, --insecure's environment form, connection age); false if `name` is
// not one of them.
bool apply_connection(Settings& s, const std::string& name, const std::string& value) {
  const std::string flag = "--" + name;
  if (name == "tls-cert") {
    s.tls.cert = value;
  } else if (name == "tls-key") {
    s.tls.key = value;
  } else if (name == "tls-client-ca") {
    s.tls.client_ca = value;
  } else if (name == "insecure") {
    s.insecure = parse_switch(flag, value);
  } else if (name == "token-file") {
    // An empty value would silently mean "no authentication".
    if (value.empty()) usage_error(flag + ": needs a file (omit the flag to serve without tokens)");
    s.config.token_file = value;
  } else if (name == "shared-scenes") {
    s.config.shared_scenes = parse_switch(flag, value);
  } else if (name == "no-reflection") {
    s.config.reflection = !parse_switch(flag, value);
  } else if (name == "max-connection-age-seconds") {
    s.config.max_connection_age_seconds = to_seconds(flag, value);
  } else {
    return false;
  }
  return true;
}

// Applies one flag; false if `name` is not a known flag.
bool apply(Settings& s, const std::string& name, const std::string& value) {
  if (apply_connection(s, name, value)) return true;
  ServerConfig& c = s.config;
  const std::string flag = "--" + name;
  constexpr int64_t kBig = int64_t{1} << 40;
  if (name == "listen") {
    c.listen = value;
  } else if (name == "port") {
    c.listen = "0.0.0.0:" + std::to_string(parse_int(flag, value, 0, 65535));
  } else if (name == "threads") {
    c.engine_threads = int(parse_int(flag, value, 0, 1024));
  } else if (name == "max-jobs") {
    c.max_jobs = int(parse_int(flag, value, 1, 4096));
  } else if (name == "max-queued") {
    c.max_queued = int(parse_int(flag, value, 0, 1 << 20));
  } else if (name == "queue-wait-ms") {
    c.queue_wait_seconds = double(parse_int(flag, value, 0, 3600000)) / 1e3;
  } else if (name == "max-triangles") {
    c.max_triangles = uint64_t(parse_int(flag, value, 1, kBig));
  } else if (name == "max-raster-pixels") {
    c.max_raster_pixels = uint64_t(parse_int(flag, value, 1, int64_t{1} << 32));
  } else if (name == "max-raster-segments") {
    c.max_raster_segments = uint64_t(parse_int(flag, value, 1, kBig));
  } else if (name == "max-grid-dim") {
    c.max_grid_dim = parse_int(flag, value, 1, int64_t{1} << 20);
  } else if (name == "max-bricks") {
    c.max_bricks = uint64_t(parse_int(flag, value, 1, kBig));
  } else if (name == "memory-budget-mib") {
    c.memory_budget = uint64_t(parse_int(flag, value, 1, 1 << 24)) << 20;
  } else if (name == "max-job-seconds") {
    c.max_job_seconds = to_seconds(flag, value);
  } else if (name == "max-stall-seconds") {
    c.max_stall_seconds = to_seconds(flag, value);
    if (!(c.max_stall_seconds > 0)) usage_error(flag + ": must be > 0 seconds");
  } else if (name == "max-scene-mib") {
    c.max_scene_bytes = uint64_t(parse_int(flag, value, 1, 1 << 16)) << 20;
  } else if (name == "max-message-mib") {
    c.max_message_bytes = uint64_t(parse_int(flag, value, 1, 2047)) << 20;
  } else if (name == "cache-mib") {
    c.cache_bytes = uint64_t(parse_int(flag, value, 0, 1 << 24)) << 20;
  } else if (name == "chunk-kib") {
    c.default_chunk_bytes = uint32_t(parse_int(flag, value, 1, 4096)) << 10;
  } else if (name == "drain-seconds") {
    c.drain_seconds = to_seconds(flag, value);
  } else {
    return false;
  }
  return true;
}

const std::vector<std::string>& flag_names() {
  static const std::vector<std::string> names = {"listen",
                                                 "port",
                                                 "threads",
                                                 "max-jobs",
                                                 "max-queued",
                                                 "queue-wait-ms",
                                                 "max-triangles",
                                                 "max-grid-dim",
                                                 "max-bricks",
                                                 "memory-budget-mib",
                                                 "max-job-seconds",
                                                 "max-stall-seconds",
                                                 "max-scene-mib",
                                                 "max-message-mib",
                                                 "cache-mib",
                                                 "chunk-kib",
                                                 "drain-seconds",
                                                 "max-raster-pixels",
                                                 "max-raster-segments",
                                                 "max-connection-age-seconds",
                                                 "tls-cert",
                                                 "tls-key",
                                                 "tls-client-ca",
                                                 "insecure",
                                                 "token-file",
                                                 "shared-scenes",
                                                 "no-reflection"};
  return names;
}

Settings parse(const std::vector<std::string>& args) {
  Settings settings;
  ServerConfig& c = settings.config;
  for (const std::string& name : flag_names()) {
    std::string env = "TOPOVOX_SERVER_";
    for (char ch : name)
      env += ch == '-' ? '_' : char(std::toupper(static_cast<unsigned char>(ch)));
    if (const char* v = std::getenv(env.c_str())) {
      try {
        apply(settings, name, v);
      } catch (const Error& e) {
        usage_error(env + " (" + e.what() + ")");
      }
    }
  }
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--quiet") {
      c.log = false;
      continue;
    }
    if (a == "--insecure" || a == "--shared-scenes" || a == "--no-reflection") {
      apply(settings, a.substr(2), "1");
      continue;
    }
    if (a.rfind("--", 0) != 0) usage_error("unexpected argument '" + a + "'");
    std::string name = a.substr(2), value;
    if (const size_t eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
    } else {
      if (i + 1 >= args.size()) usage_error(a + ": needs a value");
      value = args[++i];
    }
    if (!apply(settings, name, value)) usage_error("unknown flag '" + a + "' (see --help)");
  }
  if (c.default_chunk_bytes > c.max_chunk_bytes) c.max_chunk_bytes = c.default_chunk_bytes;
  return settings;
}

// The start-up line's word on authentication ("" without tokens: the line is as before).
std::string auth_mode(const ServerConfig& config, size_t tokens) {
  if (config.token_file.empty()) return "";
  return std::string(", bearer tokens (") + std::to_string(tokens) + " accepted" +
         (config.shared_scenes ? ", shared scenes" : "") + ")";
}

// Reads the TLS files and applies the loopback rule; returns how the server will speak, for the
// start-up line ("plaintext", "TLS", "TLS (mutual)").
std::string secure(Settings& s) {
  topovox::service::load_tls_files(s.tls, s.config);
  if (s.config.tls_cert_pem.empty() && !s.insecure &&
      !topovox::service::is_loopback_listen(s.config.listen))
    usage_error("--listen " + s.config.listen +
                ": plaintext on a non-loopback address is refused; give --tls-cert and "
                "--tls-key (TLS), or --insecure to serve plaintext anyway (e.g. behind a mesh "
                "that encrypts)");
  if (s.config.tls_cert_pem.empty()) return "plaintext";
  return s.config.tls_client_ca_pem.empty() ? "TLS" : "TLS (mutual)";
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  for (const std::string& a : args)
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--version") {
      std::printf("topovox-server %s\n", topovox::kVersion);
      return 0;
    }
  try {
    Settings settings = parse(args);
    const std::string mode = secure(settings);
    const ServerConfig& config = settings.config;
    // Signals are taken by sigwait below: block them before any thread exists.
    sigset_t signals;
    sigemptyset(&signals);
    sigaddset(&signals, SIGTERM);
    sigaddset(&signals, SIGINT);
    sigaddset(&signals, SIGHUP);
    pthread_sigmask(SIG_BLOCK, &signals, nullptr);

    topovox::service::Server server(config);
    const std::string host = config.listen.substr(0, config.listen.rfind(':'));
    // "listening on HOST:PORT" ends the line: scripts take the address from there.
    std::printf("topovox-server: %s%s, listening on %s:%d\n", mode.c_str(),
                auth_mode(config, server.stats().accepted_tokens).c_str(), host.c_str(),
                server.port());
    std::fflush(stdout);
    int sig = 0;
    while (sigwait(&signals, &sig) == 0 && sig == SIGHUP) {
      const auto [ok, message] = server.reload_tokens();
      std::fprintf(stderr, "topovox-server: SIGHUP: %s%s\n",
                   ok ? "" : "refused: ", message.c_str());
      std::fflush(stderr);
    }
    std::fprintf(stderr, "topovox-server: %s: draining (grace %.0f s)\n",
                 sig == SIGTERM ? "SIGTERM" : "SIGINT", config.drain_seconds);
    const bool clean = server.drain();
    std::fprintf(stderr, "topovox-server: %s\n",
                 clean ? "drained, exiting" : "grace period over, remaining jobs cancelled");
    return 0;
  } catch (const Error& e) {
    std::fprintf(stderr, "topovox-server: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "topovox-server: internal error: %s\n", e.what());
    return 4;
  }
}
