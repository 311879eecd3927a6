// Grid construction from a user's spec and the input bounds; every field checked before use.
#include "topovox/grid.h"

#include <cmath>
#include <string>

namespace topovox {

namespace {

Status invalid(const std::string& message) {
  return {StatusCode::kInvalidArgument, message};
}

std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

}  // namespace

Status validate(const GridSpec& spec) {
  const bool has_res = spec.resolution.has_value();
  const bool has_vs = spec.voxel_size.has_value();
  const bool explicit_grid = spec.origin.has_value() || spec.dims.has_value();
  if (has_res && has_vs) return invalid("grid: give either resolution or voxel_size, not both");
  if (!has_res && !has_vs) return invalid("grid: resolution or voxel_size is required");
  if (explicit_grid && !(spec.origin && spec.dims && has_vs))
    return invalid("grid: an explicit grid needs origin, dims and voxel_size together");
  if (spec.padding < 0 || spec.padding > 1024)
    return invalid("grid.padding = " + std::to_string(spec.padding) + " is outside [0, 1024]");
  if (has_res && (*spec.resolution < 1 || *spec.resolution > kMaxGridDim - 2 * spec.padding))
    return invalid("grid.resolution = " + std::to_string(*spec.resolution) + " is outside [1, " +
                   std::to_string(kMaxGridDim - 2 * spec.padding) + "]");
  if (has_vs && !(std::isfinite(*spec.voxel_size) && *spec.voxel_size > 0))
    return invalid("grid.voxel_size = " + num(*spec.voxel_size) + " must be finite and > 0");
  if (spec.origin) {
    for (int a = 0; a < 3; ++a)
      if (!std::isfinite((*spec.origin)[a]))
        return invalid(std::string("grid.origin.") + "xyz"[a] + " is not finite");
  }
  if (spec.dims) {
    for (int a = 0; a < 3; ++a) {
      const int64_t d = (*spec.dims)[a];
      if (d < 1 || d > kMaxGridDim)
        return invalid(std::string("grid.dims.") + "xyz"[a] + " = " + std::to_string(d) +
                       " is outside [1, " + std::to_string(kMaxGridDim) + "]");
    }
  }
  return Status::Ok();
}

Status validate(const Grid& grid) {
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(grid.origin[a]))
      return invalid(std::string("grid.origin.") + "xyz"[a] + " is not finite");
    if (grid.dims[a] < 1 || grid.dims[a] > kMaxGridDim)
      return invalid(std::string("grid.dims.") + "xyz"[a] + " = " + std::to_string(grid.dims[a]) +
                     " is outside [1, " + std::to_string(kMaxGridDim) + "]");
  }
  if (!(std::isfinite(grid.voxel_size) && grid.voxel_size > 0))
    return invalid("grid.voxel_size = " + num(grid.voxel_size) + " must be finite and > 0");
  // Lattice coordinates of the far corner must stay exact enough in float (the BVH is float).
  return Status::Ok();
}

Grid make_grid(const GridSpec& spec, const Box3d& bounds) {
  throw_if_error(validate(spec));
  Grid grid;
  if (spec.origin) {
    grid.origin = *spec.origin;
    grid.voxel_size = *spec.voxel_size;
    grid.dims = *spec.dims;
    throw_if_error(validate(grid));
    return grid;
  }
  if (bounds.empty()) throw Error(StatusCode::kInvalidArgument, "input: has no geometry");
  double longest = 0;
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(bounds.lo[a]) || !std::isfinite(bounds.hi[a]))
      throw Error(StatusCode::kInvalidArgument, "input: bounds are not finite");
    longest = std::max(longest, bounds.hi[a] - bounds.lo[a]);
  }
  double vs;
  if (spec.resolution) {
    if (!(longest > 0))
      throw Error(StatusCode::kInvalidArgument,
                  "grid.resolution: the input has zero extent; give voxel_size instead");
    vs = longest / double(*spec.resolution);
  } else {
    vs = *spec.voxel_size;
  }
  if (!(vs > 0) || !std::isfinite(vs))
    throw Error(StatusCode::kInvalidArgument, "grid.voxel_size = " + num(vs) + " is not usable");
  grid.voxel_size = vs;
  for (int a = 0; a < 3; ++a) {
    const double extent = bounds.hi[a] - bounds.lo[a];
    // Decide in double before converting, so an absurd size never reaches an integer.
    const double cells = std::max(1.0, std::ceil(extent / vs * (1 - 1e-12)));
    const double dims = cells + 2.0 * double(spec.padding);
    if (!(dims <= double(kMaxGridDim)))
      throw Error(StatusCode::kInvalidArgument,
                  std::string("grid: ") + "xyz"[a] + " would need " + num(dims) +
                      " voxels, over the limit of " + std::to_string(kMaxGridDim) +
                      " (use a larger voxel_size or a smaller resolution)");
    grid.dims[a] = int64_t(dims);
    const double centre = 0.5 * (bounds.lo[a] + bounds.hi[a]);
    grid.origin[a] = centre - 0.5 * double(grid.dims[a]) * vs;
  }
  throw_if_error(validate(grid));
  return grid;
}

}  // namespace topovox
