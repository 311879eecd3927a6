// voxelize(): the public entry points. Validation of the options, and a scene split into the
// passes of one job (its surface part, and its effectively 1D curves and meshes) that
// pipeline/job.cpp runs as one tile stream.
#include "topovox/voxelize.h"

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "geometry/curve_cubics.h"
#include "pipeline/job.h"

namespace topovox {

void CancelToken::check() const {
  if (cancelled_.load(std::memory_order_relaxed))
    throw Error(StatusCode::kCancelled, "the job was cancelled");
  if (deadline_ && std::chrono::steady_clock::now() > *deadline_)
    throw Error(StatusCode::kDeadlineExceeded, "the job's deadline passed");
}

bool CancelToken::stop_requested() const {
  return cancelled_.load(std::memory_order_relaxed) ||
         (deadline_ && std::chrono::steady_clock::now() > *deadline_);
}

const char* engine_name(EngineKind engine) {
  switch (engine) {
    case EngineKind::kAuto:
      return "auto";
    case EngineKind::kEmbree:
      return "embree";
    case EngineKind::kProjection:
      return "projection";
  }
  return "?";
}

std::optional<EngineKind> parse_engine(std::string_view name) {
  for (EngineKind e : {EngineKind::kAuto, EngineKind::kEmbree, EngineKind::kProjection})
    if (name == engine_name(e)) return e;
  return std::nullopt;
}

const char* inside_name(InsideRule rule) {
  switch (rule) {
    case InsideRule::kWinding:
      return "winding";
    case InsideRule::kVote:
      return "vote";
    case InsideRule::kGeneralized:
      return "generalized";
    case InsideRule::kAuto:
      return "auto";
  }
  return "?";
}

std::optional<InsideRule> parse_inside(std::string_view name) {
  for (InsideRule r :
       {InsideRule::kWinding, InsideRule::kVote, InsideRule::kGeneralized, InsideRule::kAuto})
    if (name == inside_name(r)) return r;
  return std::nullopt;
}

InsideRule inside_rule(const VoxelizeOptions& o) {
  return o.solid_vote ? InsideRule::kVote : o.inside;
}

Status validate(const VoxelizeOptions& o) {
  if (o.threads < 0 || o.threads > 1024)
    return {StatusCode::kInvalidArgument,
            "options.threads = " + std::to_string(o.threads) + " is outside [0, 1024]"};
  if (o.tile_size < 8 || o.tile_size > 1024 || o.tile_size % 8 != 0)
    return {StatusCode::kInvalidArgument, "options.tile_size = " + std::to_string(o.tile_size) +
                                              " must be a multiple of 8 in [8, 1024]"};
  // The cover target has its own engine (exact box overlap, no rays): only kAuto selects it.
  if (o.target == Target::kCover && o.engine != EngineKind::kAuto)
    return {StatusCode::kInvalidArgument,
            std::string("options.engine = ") + engine_name(o.engine) +
                ": the cover target is decided by exact box overlap; use engine auto"};
  if (o.target == Target::kCover && o.rays == RayMode::kShort)
    return {StatusCode::kInvalidArgument,
            "options.rays: the cover target casts no rays; short rays do not apply"};
  if (o.target == Target::kCenter && o.engine != EngineKind::kAuto)
    return {StatusCode::kInvalidArgument,
            std::string("options.engine = ") + engine_name(o.engine) +
                ": the center target counts windings with its own engine; use engine auto"};
  if (is_curve_target(o.target) && (o.engine != EngineKind::kAuto || o.rays != RayMode::kLong))
    return {StatusCode::kInvalidArgument,
            std::string("options.engine/rays: the ") + std::string(target_info(o.target).name) +
                " target solves curves against the lattice planes with its own engine; use "
                "engine auto and long rays"};
  if (is_curve_target(o.target) && o.fill)
    return {StatusCode::kInvalidArgument, "options.fill: curves bound no solid"};
  if (o.target == Target::kCenter && o.rays == RayMode::kShort)
    return {StatusCode::kInvalidArgument,
            "options.rays: the center target casts no rays; short rays do not apply"};
  if (o.solid_vote && !o.fill && o.target != Target::kCenter)
    return {StatusCode::kInvalidArgument,
            "options.solid_vote: applies only to the center target or with options.fill"};
  if (o.inside != InsideRule::kWinding && o.inside != InsideRule::kVote &&
      o.inside != InsideRule::kGeneralized && o.inside != InsideRule::kAuto)
    return {StatusCode::kInvalidArgument,
            "options.inside: not one of winding, vote, generalized, auto"};
  if (o.inside != InsideRule::kWinding && !o.fill && o.target != Target::kCenter)
    return {StatusCode::kInvalidArgument,
            std::string("options.inside = ") + inside_name(o.inside) +
                ": applies only to the center target or with options.fill"};
  if (o.solid_vote && (o.inside == InsideRule::kGeneralized || o.inside == InsideRule::kAuto))
    return {StatusCode::kInvalidArgument,
            std::string("options.solid_vote: is inside = vote, which conflicts with inside = ") +
                inside_name(o.inside)};
  if (o.engine == EngineKind::kProjection && o.rays == RayMode::kShort)
    return {StatusCode::kInvalidArgument,
            "options.rays: short rays belong to the embree engine, not projection"};
  return Status::Ok();
}

namespace {

class CollectingSink final : public VoxelSink {
 public:
  explicit CollectingSink(VoxelSet& set) : set_(set) {}
  void consume(TileBricks&& tile) override { set_.append(std::move(tile)); }

 private:
  VoxelSet& set_;
};

// The 1D target of the matching topology for a surface target: sheets (26-connected) for a
// 6-separating target, faces (6-connected) for a 26-separating one.
Target line_target_for(Target surface) {
  return target_info(surface).separation == 26 ? Target::kFaces : Target::kSheets;
}

// "3 curves", "1 mesh".
std::string count_of(size_t n, const std::string& what) {
  return std::to_string(n) + " " + what + (n == 1 ? "" : what.back() == 'h' ? "es" : "s");
}

// A scene as the passes of one job. Effective dimensions: with a 1D target everything is one 1D
// pass (the job refuses what is not 1D); with a surface target the curves thinner than half a
// voxel (or marked 1D) and the meshes marked 1D form a second pass with the 1D target of the
// matching topology.
struct ScenePasses {
  std::vector<std::shared_ptr<const Primitive>> analytic;  // the passes point into these
  std::vector<detail::Pass> passes;
  std::string dimensions;  // VoxelizeStats::dimensions
};

ScenePasses split_scene(const Scene& scene, const Grid& grid, const VoxelizeOptions& options) {
  ScenePasses out;
  detail::ScenePart surface, lines;
  const bool attributes = options.attributes.any();
  surface.sources.materials = lines.sources.materials = &scene.materials;
  for (const Analytic& a : scene.analytic) out.analytic.push_back(make_primitive(a));
  for (size_t i = 0; i < out.analytic.size(); ++i) {
    surface.shapes.push_back(out.analytic[i].get());
    if (!attributes) continue;
    surface.sources.shapes.push_back(geometry_index(scene, GeometryKind::kAnalytic, i));
    surface.sources.shape_materials.push_back(scene.analytic[i].material);
  }
  for (size_t i = 0; i < scene.primitives.size(); ++i) {
    surface.shapes.push_back(scene.primitives[i].get());
    if (!attributes) continue;
    surface.sources.shapes.push_back(geometry_index(scene, GeometryKind::kUserPrimitive, i));
    surface.sources.shape_materials.push_back(
        scene.primitive_materials.empty() ? 0 : scene.primitive_materials[i]);
  }
  const bool line_target = is_curve_target(options.target);
  for (size_t i = 0; i < scene.curves.size(); ++i) {
    const Curves& c = scene.curves[i];
    const bool one_d = line_target || c.dimension == Dimension::kCurve ||
                       (c.dimension == Dimension::kAuto && max_radius(c) < 0.5 * grid.voxel_size);
    detail::ScenePart& part = one_d ? lines : surface;
    (one_d ? part.centre_lines : part.tubes).push_back(&c);
    if (attributes)
      (one_d ? part.sources.centre_lines : part.sources.tubes)
          .push_back(geometry_index(scene, GeometryKind::kCurves, i));
  }
  auto place = [&](const Mesh& m, const Affine* t, uint32_t geometry,
                   std::optional<uint32_t> material) {
    (line_target || m.dimension == Dimension::kCurve ? lines : surface)
        .meshes.push_back({&m, t, geometry, material});
  };
  for (size_t i = 0; i < scene.meshes.size(); ++i)
    place(scene.meshes[i], nullptr, geometry_index(scene, GeometryKind::kMesh, i), std::nullopt);
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const Instance& inst = scene.instances[i];
    place(scene.prototypes[inst.prototype], &inst.transform,
          geometry_index(scene, GeometryKind::kInstance, i), inst.material);
  }
  for (size_t i = 0; i < scene.subdivision.size(); ++i) {
    surface.subdivision.push_back(&scene.subdivision[i]);
    if (attributes)
      surface.sources.subdivision.push_back(geometry_index(scene, GeometryKind::kSubdivision, i));
  }

  const bool has_lines = !lines.centre_lines.empty() || !lines.meshes.empty();
  if (!scene.curves.empty() || !lines.meshes.empty()) {
    const Target lt = line_target ? options.target : line_target_for(options.target);
    if (has_lines)
      out.dimensions = count_of(lines.centre_lines.size(), "curve") + " and " +
                       count_of(lines.meshes.size(), "mesh") + " as 1D (" +
                       std::string(target_info(lt).name) + ")";
    if (!surface.tubes.empty())
      out.dimensions += std::string(out.dimensions.empty() ? "" : ", ") +
                        count_of(surface.tubes.size(), "curve") + " as tubes";
  }
  if (line_target) {
    // With a 1D target everything is 1D (the job refuses the rest with a message).
    lines.shapes = std::move(surface.shapes);
    lines.subdivision = std::move(surface.subdivision);
    lines.sources.shapes = std::move(surface.sources.shapes);
    lines.sources.shape_materials = std::move(surface.sources.shape_materials);
    lines.sources.subdivision = std::move(surface.sources.subdivision);
    out.passes.push_back({std::move(lines), options});
    return out;
  }
  if (!surface.empty() || !has_lines) out.passes.push_back({std::move(surface), options});
  if (has_lines) {
    VoxelizeOptions lo = options;
    lo.target = line_target_for(options.target);
    lo.engine = EngineKind::kAuto;
    lo.rays = RayMode::kLong;
    lo.fill = false;
    lo.solid_vote = false;
    lo.inside = InsideRule::kWinding;
    out.passes.push_back({std::move(lines), lo});
  }
  return out;
}

// Every tile of a voxelize call collected into a VoxelSet.
template <typename Input>
VoxelSet collect(const Input& input, const Grid& grid, const VoxelizeOptions& options,
                 VoxelizeStats* stats) {
  VoxelSet set(grid);
  CollectingSink sink(set);
  const VoxelizeStats s = voxelize(input, grid, options, sink);
  if (stats) *stats = s;
  return set;
}

}  // namespace

VoxelizeStats voxelize(const std::vector<Mesh>& meshes, const Grid& grid,
                       const VoxelizeOptions& options, VoxelSink& sink) {
  detail::Pass pass{{}, options};
  for (size_t i = 0; i < meshes.size(); ++i)
    pass.part.meshes.push_back({&meshes[i], nullptr, uint32_t(i), std::nullopt});
  return detail::run_job({pass}, grid, options, sink);
}

VoxelizeStats voxelize(const Scene& scene, const Grid& grid, const VoxelizeOptions& options,
                       VoxelSink& sink) {
  const ScenePasses split = split_scene(scene, grid, options);
  VoxelizeStats stats = detail::run_job(split.passes, grid, options, sink);
  stats.dimensions = split.dimensions;
  return stats;
}

VoxelSet voxelize(const std::vector<Mesh>& meshes, const Grid& grid, const VoxelizeOptions& options,
                  VoxelizeStats* stats) {
  return collect(meshes, grid, options, stats);
}

VoxelSet voxelize(const Scene& scene, const Grid& grid, const VoxelizeOptions& options,
                  VoxelizeStats* stats) {
  return collect(scene, grid, options, stats);
}

}  // namespace topovox
