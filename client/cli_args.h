// Strict command-line parsing for the topovox CLI: every value is checked and every error names
// the flag it came from.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "topovox/grid.h"
#include "topovox/io/scene_io.h"
#include "topovox/io/voxel_io.h"
#include "topovox/parse.h"
#include "topovox/voxelize.h"

namespace topovox::cli {

// The TLS flags of every remote command and its --token-file, as given (client/rpc's load_tls and
// load_token read the files).
struct TlsArgs {
  std::string ca, cert, key, server_name;
  std::string token_file;  // the bearer token's file (else TOPOVOX_TOKEN, else none)
  bool any() const { return !ca.empty() || !cert.empty() || !key.empty() || !server_name.empty(); }
};

// Sets `a` (--tls-ca, --tls-cert, --tls-key, --tls-server-name, --token-file) in `out` to
// value(); false if `a` is not one of them.
bool tls_flag(const std::string& a, const std::function<const std::string&()>& value, TlsArgs& out);

struct VoxelizeArgs {
  std::string input;
  std::vector<std::string> outputs;
  GridSpec grid;
  VoxelizeOptions options;
  uint64_t memory_budget_mib = 8192;
  bool quiet = false;
  std::string stats_json;    // write timings and counts as JSON to this file
  io::PngOptions png;        // the .png outputs (--preview-axis, --slice)
  io::OutputOptions output;  // --sync: every output file fsync()ed before its rename
  // Remote runs (client/remote.cpp): the engine runs on a topovox-server.
  std::string server;                // HOST:PORT[,HOST:PORT...] as given; empty: in-process engine
  std::vector<std::string> servers;  // --server split at commas (client/shard.cpp: several)
  int shards = 1;                    // --shards K: regions of the grid (client/shard.cpp)
  bool upload = false;               // always send the scene with UploadScene, however small
  bool memory_budget_set = false;    // --memory-budget given (else the server's own budget)
  TlsArgs tls;                       // --tls-*: TLS to the servers (default plaintext)
  double deadline_seconds = 0;  // the whole run's deadline; 0: none (the server's maximum applies)
  // A server that sends nothing for this long is given up (a sharded run retries elsewhere).
  double stall_seconds = 60;
  // Which of the options a scene file may also give were on the command line (they win).
  bool target_given = false, inside_given = false;
};

struct VerifyArgs {
  std::string input;
  std::string voxels;
  Target target = Target::kCrosshair;
  std::optional<int> thin_axis;     // check at most one voxel per column along this axis
  std::optional<int> connectivity;  // check the result is one k-connected component
  std::optional<int> tunnel_free;   // check the result is k-tunnel-free (k = 6, 18 or 26)
  bool cover = true;
};

// Throws Error(kInvalidArgument) with a message naming the flag.
VoxelizeArgs parse_voxelize(const std::vector<std::string>& args);
VerifyArgs parse_verify(const std::vector<std::string>& args);

// A scene file's "options" under the command line's: each option the file gives is taken unless
// its flag was given (--target; --inside or --solid-vote; --fill only turns fill on, so the
// file's "fill": true holds and a flag adds it). The result is checked as the engine checks it
// (validate(VoxelizeOptions)): Error(kInvalidArgument) "<scene>: options.inside = ...".
void apply_scene_options(VoxelizeArgs& args, const io::SceneFileOptions& file);

// Refuses outputs that cannot be written (a missing or unwritable directory, a directory named as
// the file) before any work: Error(kInvalidArgument) naming the flag and the path.
void check_output_paths(const std::vector<std::string>& outputs, const std::string& stats_json);

// "a, b, c": the outputs as the summary lines list them.
std::string joined(const std::vector<std::string>& items);

// Parsers for one value (topovox/parse.h); the flag names it in errors.
using topovox::parse_double;
using topovox::parse_int;

}  // namespace topovox::cli
