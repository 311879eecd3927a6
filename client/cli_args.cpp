// Strict argument parsing for `topovox voxelize` and `topovox verify`.
#include "cli_args.h"

#include <algorithm>
#include <cctype>
#include <cstdint>

#include "load_input.h"
#include "topovox/io/output.h"

namespace topovox::cli {

namespace {

[[noreturn]] void usage_error(const std::string& message) {
  throw Error(StatusCode::kInvalidArgument, message);
}

// Cursor over the arguments that fetches a flag's values.
class ArgCursor {
 public:
  explicit ArgCursor(const std::vector<std::string>& args) : args_(args) {}
  bool done() const { return i_ >= args_.size(); }
  const std::string& next() { return args_[i_++]; }
  const std::string& value(const std::string& flag) {
    if (done()) usage_error(flag + ": needs a value");
    return next();
  }

 private:
  const std::vector<std::string>& args_;
  size_t i_ = 0;
};

}  // namespace

bool tls_flag(const std::string& a, const std::function<const std::string&()>& value,
              TlsArgs& out) {
  if (a == "--tls-ca")
    out.ca = value();
  else if (a == "--tls-cert")
    out.cert = value();
  else if (a == "--tls-key")
    out.key = value();
  else if (a == "--tls-server-name")
    out.server_name = value();
  else if (a == "--token-file")
    out.token_file = value();
  else
    return false;
  return true;
}

std::string joined(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& item : items) out += (out.empty() ? "" : ", ") + item;
  return out;
}

void check_output_paths(const std::vector<std::string>& outputs, const std::string& stats_json) {
  for (const std::string& out : outputs)
    if (Status s = io::check_output_path(out); !s.ok()) usage_error("-o " + s.message());
  if (!stats_json.empty())
    if (Status s = io::check_output_path(stats_json); !s.ok())
      usage_error("--stats-json " + s.message());
}

namespace {

// What `voxelize` collects for an explicit grid before it checks the flags together.
struct ExplicitGrid {
  std::array<int64_t, 3> dims{};
  Vec3d origin;
  bool has_origin = false, has_dims = false;
};

// The grid flags (--resolution, --voxel-size, --origin, --dims, --padding); false if `a` is not
// one of them.
bool grid_flag(const std::string& a, ArgCursor& c, VoxelizeArgs& out, ExplicitGrid& g) {
  if (a == "--resolution" || a == "-r") {
    out.grid.resolution = parse_int(a, c.value(a), 1, kMaxGridDim);
  } else if (a == "--voxel-size") {
    const double s = parse_double(a, c.value(a));
    if (!(s > 0)) usage_error(a + ": must be > 0");
    out.grid.voxel_size = s;
  } else if (a == "--origin") {
    for (int i = 0; i < 3; ++i) g.origin[i] = parse_double(a, c.value(a));
    g.has_origin = true;
  } else if (a == "--dims") {
    for (int i = 0; i < 3; ++i) g.dims[size_t(i)] = parse_int(a, c.value(a), 1, kMaxGridDim);
    g.has_dims = true;
  } else if (a == "--padding") {
    out.grid.padding = parse_int(a, c.value(a), 0, 1024);
  } else {
    return false;
  }
  return true;
}

// The engine's options (target, engine, rays, threads, seed, tile, memory budget, fill, vote).
bool option_flag(const std::string& a, ArgCursor& c, VoxelizeArgs& out) {
  if (a == "--target" || a == "-t") {
    const std::string name = c.value(a);
    const auto t = parse_target(name);
    if (!t) usage_error(a + ": unknown target '" + name + "' (see `topovox targets`)");
    out.options.target = *t;
    out.target_given = true;
  } else if (a == "--engine") {
    const std::string name = c.value(a);
    const auto e = parse_engine(name);
    if (!e) usage_error(a + ": '" + name + "' is not one of auto, embree, projection");
    out.options.engine = *e;
  } else if (a == "--rays") {
    const std::string v = c.value(a);
    if (v != "long" && v != "short") usage_error(a + ": '" + v + "' is not long or short");
    out.options.rays = v == "long" ? RayMode::kLong : RayMode::kShort;
  } else if (a == "--threads" || a == "-j") {
    out.options.threads = int(parse_int(a, c.value(a), 0, 1024));
  } else if (a == "--seed") {
    out.options.foam_seed = uint64_t(parse_int(a, c.value(a), 0, INT64_MAX));
  } else if (a == "--tile") {
    out.options.tile_size = int(parse_int(a, c.value(a), 8, 1024));
  } else if (a == "--memory-budget") {
    out.memory_budget_mib = uint64_t(parse_int(a, c.value(a), 1, int64_t(1) << 30));
    out.memory_budget_set = true;
  } else if (a == "--attributes") {
    std::string why;
    const std::optional<AttributeSet> set = parse_attributes(c.value(a), &why);
    if (!set) usage_error(a + ": " + why);
    out.options.attributes = *set;
  } else if (a == "--fill") {
    out.options.fill = true;
  } else if (a == "--solid-vote") {
    out.options.solid_vote = true;  // the same as --inside vote
    out.inside_given = true;
  } else if (a == "--inside") {
    const std::string& name = c.value(a);
    const std::optional<InsideRule> rule = parse_inside(name);
    if (!rule) usage_error(a + " " + name + ": must be winding, vote, generalized or auto");
    out.options.inside = *rule;
    out.inside_given = true;
  } else {
    return false;
  }
  return true;
}

// The service flags (--server, --shards, --upload, --deadline, --stall-seconds, --tls-*).
bool remote_flag(const std::string& a, ArgCursor& c, VoxelizeArgs& out) {
  const auto value = [&]() -> const std::string& { return c.value(a); };
  if (tls_flag(a, value, out.tls)) return true;
  if (a == "--server") {
    out.server = c.value(a);
    out.servers.clear();
    for (size_t b = 0;;) {
      const size_t e = std::min(out.server.find(',', b), out.server.size());
      const std::string one = out.server.substr(b, e - b);
      if (one.find(':') == std::string::npos)
        usage_error(a + ": '" + one + "' is not HOST:PORT (give HOST:PORT[,HOST:PORT...])");
      out.servers.push_back(one);
      if (e == out.server.size()) break;
      b = e + 1;
    }
  } else if (a == "--shards") {
    out.shards = int(parse_int(a, c.value(a), 1, 4096));
  } else if (a == "--upload") {
    out.upload = true;
  } else if (a == "--deadline") {
    out.deadline_seconds = parse_double(a, c.value(a));
    if (!(out.deadline_seconds > 0)) usage_error(a + ": must be > 0 seconds");
  } else if (a == "--stall-seconds") {
    out.stall_seconds = parse_double(a, c.value(a));
    if (!(out.stall_seconds > 0) || out.stall_seconds > 1e7)
      usage_error(a + ": must be in (0, 1e7] seconds");
  } else {
    return false;
  }
  return true;
}

bool is_binvox(const std::string& path) {
  std::string lower = path;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char ch) { return char(std::tolower(ch)); });
  return lower.ends_with(".binvox");
}

// The flags' combinations, and the defaults that depend on them.
void check_voxelize(VoxelizeArgs& out, const ExplicitGrid& g) {
  if (out.input.empty()) usage_error("voxelize: an input mesh file is required");
  if (out.outputs.empty()) usage_error("voxelize: -o OUTPUT is required");
  if (g.has_origin != g.has_dims)
    usage_error("--origin and --dims go together (with --voxel-size) for an explicit grid");
  if (g.has_origin) {
    if (!out.grid.voxel_size) usage_error("--origin/--dims: an explicit grid needs --voxel-size");
    if (out.grid.resolution) usage_error("--resolution: not with an explicit --origin/--dims grid");
    out.grid.origin = g.origin;
    out.grid.dims = g.dims;
  }
  for (const std::string& o : out.outputs)
    if (out.options.attributes.any() && is_binvox(o))
      usage_error("--attributes: -o " + o +
                  ": binvox has no attributes (write .vdb, .vox, .ply or .ijk)");
  if (out.png.slice >= 0 && out.png.slice_axis < 0)
    usage_error("--slice: only with --preview-axis x|y|z");
  if (out.tls.any() && out.server.empty())
    usage_error("--tls-ca/--tls-cert/--tls-key/--tls-server-name: only with --server");
  if (!out.tls.token_file.empty() && out.server.empty())
    usage_error("--token-file: only with --server (the token is the server's)");
  if (out.shards > 1 && out.server.empty())
    usage_error("--shards: only with --server (the regions go to the servers)");
  if (out.grid.resolution && out.grid.voxel_size)
    usage_error("--resolution and --voxel-size: give one of them");
  if (!out.grid.resolution && !out.grid.voxel_size) out.grid.resolution = 256;
  // A scene file may give the target, fill and inside rule itself: the combination is checked
  // once its options are applied (apply_scene_options).
  const bool scene_may_add = is_scene_path(out.input);
  if (out.options.solid_vote && !out.options.fill && out.options.target != Target::kCenter &&
      !scene_may_add)
    usage_error("--solid-vote: only with --target center or --fill");
  if (out.options.inside != InsideRule::kWinding && !out.options.fill &&
      out.options.target != Target::kCenter && !scene_may_add)
    usage_error("--inside: only with --target center or --fill");
  if (out.options.solid_vote &&
      (out.options.inside == InsideRule::kGeneralized || out.options.inside == InsideRule::kAuto))
    usage_error(std::string("--solid-vote: is --inside vote, which conflicts with --inside ") +
                inside_name(out.options.inside));
  out.options.memory_budget = out.memory_budget_mib << 20;
}

}  // namespace

void apply_scene_options(VoxelizeArgs& args, const io::SceneFileOptions& file) {
  if (!file.any()) return;
  if (file.target && !args.target_given) args.options.target = *file.target;
  if (file.fill && !args.options.fill) args.options.fill = *file.fill;
  if (file.inside && !args.inside_given) args.options.inside = *file.inside;
  if (Status s = validate(args.options); !s.ok())
    throw Error(StatusCode::kInvalidArgument,
                args.input + ": " + s.message() + " (the scene's options with the command line's)");
}

VoxelizeArgs parse_voxelize(const std::vector<std::string>& args) {
  VoxelizeArgs out;
  ArgCursor c(args);
  ExplicitGrid grid;
  while (!c.done()) {
    const std::string a = c.next();
    if (grid_flag(a, c, out, grid) || option_flag(a, c, out) || remote_flag(a, c, out)) continue;
    if (a == "-o" || a == "--output") {
      out.outputs.push_back(c.value(a));
    } else if (a == "--quiet" || a == "-q") {
      out.quiet = true;
    } else if (a == "--stats-json") {
      out.stats_json = c.value(a);
    } else if (a == "--sync") {
      out.output.sync = true;
    } else if (a == "--preview-axis") {
      const std::string axis = c.value(a);
      if (axis != "x" && axis != "y" && axis != "z")
        usage_error(a + ": '" + axis + "' is not x, y or z");
      out.png.slice_axis = axis[0] - 'x';
    } else if (a == "--slice") {
      out.png.slice = parse_int(a, c.value(a), 0, kMaxGridDim - 1);
    } else if (!a.empty() && a[0] == '-') {
      usage_error("unknown option '" + a + "' (see `topovox --help`)");
    } else if (out.input.empty()) {
      out.input = a;
    } else {
      usage_error("unexpected argument '" + a + "': give one input file");
    }
  }
  check_voxelize(out, grid);
  return out;
}

VerifyArgs parse_verify(const std::vector<std::string>& args) {
  VerifyArgs out;
  ArgCursor c(args);
  std::vector<std::string> positional;
  while (!c.done()) {
    const std::string a = c.next();
    if (a == "--target" || a == "-t") {
      const std::string name = c.value(a);
      const auto t = parse_target(name);
      if (!t) usage_error(a + ": unknown target '" + name + "' (see `topovox targets`)");
      out.target = *t;
    } else if (a == "--thin") {
      out.thin_axis = int(parse_int(a, c.value(a), 0, 2));
    } else if (a == "--connectivity") {
      const int64_t k = parse_int(a, c.value(a), 6, 26);
      if (k != 6 && k != 18 && k != 26) usage_error(a + ": must be 6, 18 or 26");
      out.connectivity = int(k);
    } else if (a == "--tunnel-free") {
      const int64_t k = parse_int(a, c.value(a), 6, 26);
      if (k != 6 && k != 18 && k != 26) usage_error(a + ": must be 6, 18 or 26");
      out.tunnel_free = int(k);
    } else if (a == "--no-cover") {
      out.cover = false;
    } else if (!a.empty() && a[0] == '-') {
      usage_error("unknown option '" + a + "' (see `topovox --help`)");
    } else {
      positional.push_back(a);
    }
  }
  if (positional.size() != 2) usage_error("verify: give INPUT_MESH and VOXELS (.ijk or .binvox)");
  out.input = positional[0];
  out.voxels = positional[1];
  return out;
}

}  // namespace topovox::cli
