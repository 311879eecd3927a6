// The job gate: a VoxelizeRequest's grid, target and options to core types, and the inverse for
// clients; grids and regions as messages.
#include "topovox/wire/job.h"

#include <array>
#include <optional>
#include <string>

#include "enum_tables.h"
#include "field_errors.h"
#include "topovox/targets.h"
#include "topovox/wire/chunks.h"
#include "topovox/wire/client_text.h"

namespace topovox::wire {

namespace {

Status target_from_proto(const std::string& name, Target* out) {
  const std::string target_name = name.empty() ? "crosshair" : name;
  const std::optional<Target> target = parse_target(target_name);
  if (!target) {
    std::string names;
    for (const TargetInfo& t : target_catalogue())
      names += (names.empty() ? "" : ", ") + std::string(t.name);
    return invalid("target: unknown target " + echoed(target_name) + " (one of " + names + ")");
  }
  *out = *target;
  return Status::Ok();
}

// The grid as the request's spec decides it for `bounds`, within the server's --max-grid-dim.
Status grid_from_request(const v1::GridRequest& g, const Box3d& bounds, const RequestLimits& limits,
                         Grid* out) {
  GridSpec spec;
  switch (g.size_case()) {
    case v1::GridRequest::kResolution:
      spec.resolution = g.resolution();
      break;
    case v1::GridRequest::kVoxelSize:
      spec.voxel_size = g.voxel_size();
      break;
    default:
      return invalid("grid: resolution or voxel_size is required");
  }
  if (g.has_padding()) spec.padding = g.padding();
  if (g.dims_size() != 0 && g.dims_size() != 3)
    return invalid("grid.dims: has " + std::to_string(g.dims_size()) + " values, not 3");
  if (g.has_origin() != (g.dims_size() == 3))
    return invalid("grid: an explicit grid needs origin, dims and voxel_size together");
  if (g.has_origin()) {
    spec.origin = Vec3d{g.origin().x(), g.origin().y(), g.origin().z()};
    spec.dims = std::array<int64_t, 3>{g.dims(0), g.dims(1), g.dims(2)};
  }
  if (Status s = validate(spec); !s.ok()) return s;
  if (spec.resolution && *spec.resolution + 2 * spec.padding > limits.max_grid_dim)
    return {StatusCode::kResourceExhausted,
            "grid.resolution = " + std::to_string(*spec.resolution) + " (+ 2 * padding " +
                std::to_string(spec.padding) + ") exceeds the server's --max-grid-dim " +
                std::to_string(limits.max_grid_dim)};
  Grid grid;
  try {
    grid = make_grid(spec, bounds);  // decides in double; nothing allocated
  } catch (const Error& e) {
    return e.status();
  }
  for (size_t a = 0; a < 3; ++a)
    if (grid.dims[a] > limits.max_grid_dim)
      return {StatusCode::kResourceExhausted,
              std::string("grid: dims.") + "xyz"[a] + " = " + std::to_string(grid.dims[a]) +
                  " exceeds the server's --max-grid-dim " + std::to_string(limits.max_grid_dim)};
  *out = grid;
  return Status::Ok();
}

Status region_from_proto(const v1::VoxelBox& r, const Grid& grid, VoxelRegion* out) {
  VoxelRegion region;
  region.lo = {r.lo_x(), r.lo_y(), r.lo_z()};
  region.hi = {r.hi_x(), r.hi_y(), r.hi_z()};
  for (size_t a = 0; a < 3; ++a) {
    const std::string axis(1, "xyz"[a]);
    if (region.lo[a] < 0 || region.hi[a] > grid.dims[a] || region.lo[a] >= region.hi[a])
      return invalid("grid.region: lo_" + axis + " = " + std::to_string(region.lo[a]) + ", hi_" +
                     axis + " = " + std::to_string(region.hi[a]) +
                     " must satisfy 0 <= lo < hi <= dims." + axis + " = " +
                     std::to_string(grid.dims[a]));
  }
  *out = region;
  return Status::Ok();
}

// The engine options, the server's threads and the budgets (the client may ask for less).
Status options_from_proto(const v1::VoxelizeOptions& po, const RequestLimits& limits,
                          VoxelizeOptions* o) {
  const std::optional<EngineKind> engine = to_core(kEngines, po.engine());
  if (!engine)
    return invalid("options.engine = " + std::to_string(int(po.engine())) +
                   " is not a known engine");
  o->engine = *engine;
  const std::optional<RayMode> rays = to_core(kRayModes, po.rays());
  if (!rays)
    return invalid("options.rays = " + std::to_string(int(po.rays())) + " is not a known mode");
  o->rays = *rays;
  if (Status s = attributes_from_proto(po.attributes(), "options.attributes", &o->attributes);
      !s.ok())
    return s;
  o->fill = po.fill();
  o->solid_vote = po.solid_vote();
  const std::optional<InsideRule> inside = to_core(kInsideRules, po.inside());
  if (!inside)
    return invalid("options.inside = " + std::to_string(int(po.inside())) +
                   " is not a known inside rule");
  o->inside = *inside;
  if (po.has_seed()) o->foam_seed = po.seed();
  o->tile_size = po.tile_size() == 0 ? 128 : po.tile_size();
  o->threads = limits.engine_threads;
  o->memory_budget = limits.memory_budget;
  if (po.memory_budget_mib() != 0) {
    if (po.memory_budget_mib() > (limits.memory_budget >> 20))
      return {StatusCode::kResourceExhausted,
              "options.memory_budget_mib = " + std::to_string(po.memory_budget_mib()) +
                  " exceeds the server's per-job budget of " +
                  std::to_string(limits.memory_budget >> 20) + " MiB"};
    o->memory_budget = po.memory_budget_mib() << 20;
  }
  o->max_bricks = limits.max_bricks;
  if (po.max_bricks() != 0) {
    if (po.max_bricks() > limits.max_bricks)
      return {StatusCode::kResourceExhausted,
              "options.max_bricks = " + std::to_string(po.max_bricks()) +
                  " exceeds the server's limit of " + std::to_string(limits.max_bricks)};
    o->max_bricks = po.max_bricks();
  }
  return validate(*o);
}

}  // namespace

v1::Grid grid_to_proto(const Grid& grid) {
  v1::Grid g;
  g.mutable_origin()->set_x(grid.origin.x);
  g.mutable_origin()->set_y(grid.origin.y);
  g.mutable_origin()->set_z(grid.origin.z);
  g.set_voxel_size(grid.voxel_size);
  for (int64_t d : grid.dims) g.add_dims(d);
  return g;
}

Status grid_from_proto(const v1::Grid& message, Grid* out) {
  if (message.dims_size() != 3)
    return invalid("header.grid.dims: has " + std::to_string(message.dims_size()) +
                   " values, not 3");
  Grid g;
  g.origin = {message.origin().x(), message.origin().y(), message.origin().z()};
  g.voxel_size = message.voxel_size();
  for (size_t a = 0; a < 3; ++a) g.dims[a] = message.dims(int(a));
  if (Status s = validate(g); !s.ok()) return s;
  *out = g;
  return Status::Ok();
}

v1::Inside inside_to_proto(InsideRule rule) {
  return to_wire(kInsideRules, rule);
}

std::optional<InsideRule> inside_from_proto(v1::Inside rule) {
  return to_core(kInsideRules, rule);
}

v1::VoxelBox region_to_proto(const VoxelRegion& r) {
  v1::VoxelBox b;
  b.set_lo_x(r.lo[0]);
  b.set_lo_y(r.lo[1]);
  b.set_lo_z(r.lo[2]);
  b.set_hi_x(r.hi[0]);
  b.set_hi_y(r.hi[1]);
  b.set_hi_z(r.hi[2]);
  return b;
}

Status job_from_proto(const v1::VoxelizeRequest& request, const Box3d& bounds,
                      const RequestLimits& limits, JobSpec* out) {
  JobSpec job;
  if (Status s = target_from_proto(request.target(), &job.options.target); !s.ok()) return s;
  const v1::GridRequest& g = request.grid();
  if (Status s = grid_from_request(g, bounds, limits, &job.grid); !s.ok()) return s;
  job.region.hi = job.grid.dims;
  if (g.has_region()) {
    if (Status s = region_from_proto(g.region(), job.grid, &job.region); !s.ok()) return s;
    job.options.region = job.region;
  }
  if (Status s = options_from_proto(request.options(), limits, &job.options); !s.ok()) return s;
  job.max_chunk_bytes = request.options().max_chunk_bytes();
  *out = std::move(job);
  return Status::Ok();
}

v1::VoxelizeRequest request_to_proto(const GridSpec& grid, const VoxelizeOptions& options,
                                     const RequestAsks& asks) {
  v1::VoxelizeRequest request;
  v1::GridRequest* g = request.mutable_grid();
  if (grid.resolution) g->set_resolution(*grid.resolution);
  if (grid.voxel_size) g->set_voxel_size(*grid.voxel_size);
  if (grid.origin) {
    g->mutable_origin()->set_x(grid.origin->x);
    g->mutable_origin()->set_y(grid.origin->y);
    g->mutable_origin()->set_z(grid.origin->z);
  }
  if (grid.dims)
    for (int64_t d : *grid.dims) g->add_dims(d);
  g->set_padding(grid.padding);
  if (options.region) *g->mutable_region() = region_to_proto(*options.region);
  request.set_target(std::string(target_info(options.target).name));
  v1::VoxelizeOptions* po = request.mutable_options();
  po->set_engine(to_wire(kEngines, options.engine));
  po->set_rays(to_wire(kRayModes, options.rays));
  po->set_fill(options.fill);
  po->set_solid_vote(options.solid_vote);
  po->set_inside(to_wire(kInsideRules, options.inside));
  po->set_seed(options.foam_seed);
  po->set_tile_size(options.tile_size);
  attributes_to_proto(options.attributes, po->mutable_attributes());
  if (asks.memory_budget_mib != 0) po->set_memory_budget_mib(asks.memory_budget_mib);
  if (asks.max_chunk_bytes != 0) po->set_max_chunk_bytes(asks.max_chunk_bytes);
  return request;
}

}  // namespace topovox::wire
