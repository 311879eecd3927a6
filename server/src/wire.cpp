// Request messages to core types (the one gate), chunk encoding/decoding, content hashes.
#include "topovox/service/wire.h"

#include <openssl/evp.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <string>

namespace topovox::service {

namespace {

Status invalid(const std::string& message) {
  return {StatusCode::kInvalidArgument, message};
}

std::string field(const char* base, size_t i) {
  return std::string(base) + "[" + std::to_string(i) + "]";
}

}  // namespace

Status scene_from_proto(const v1::Scene& scene, uint64_t max_primitives, SceneData* out) {
  if (scene.meshes_size() == 0) return invalid("scene: has no geometry (no meshes)");
  // Counts first, so an oversized scene is refused before anything is copied.
  uint64_t primitives = 0;
  for (const v1::TriangleMesh& m : scene.meshes())
    primitives += uint64_t(m.triangles_size() / 3) + uint64_t(m.quads_size() / 4);
  if (primitives > max_primitives)
    return {StatusCode::kResourceExhausted,
            "scene: " + std::to_string(primitives) +
                " triangles and quads exceed the server's limit of " +
                std::to_string(max_primitives) + " (--max-triangles)"};
  SceneData data;
  data.meshes.reserve(size_t(scene.meshes_size()));
  for (int i = 0; i < scene.meshes_size(); ++i) {
    const v1::TriangleMesh& m = scene.meshes(i);
    const std::string where = field("scene.meshes", size_t(i));
    const int nt = m.transform().m_size();
    if (nt != 0 && nt != 12)
      return invalid(where + ".transform.m: has " + std::to_string(nt) +
                     " values; give 0 (identity) or 12 (3x4 row-major)");
    for (int k = 0; k < nt; ++k)
      if (!std::isfinite(m.transform().m(k)))
        return invalid(where + ".transform.m[" + std::to_string(k) + "] is not finite");
    Mesh mesh;
    mesh.name = m.name();
    mesh.positions.assign(m.positions().begin(), m.positions().end());
    mesh.triangles.assign(m.triangles().begin(), m.triangles().end());
    mesh.quads.assign(m.quads().begin(), m.quads().end());
    if (Status s = validate(mesh, max_primitives); !s.ok())
      return {s.code(), where + ": " + s.message()};
    if (nt == 12) {
      const auto& t = m.transform().m();
      for (size_t v = 0; v < mesh.vertex_count(); ++v) {
        const double p[3] = {mesh.positions[3 * v], mesh.positions[3 * v + 1],
                             mesh.positions[3 * v + 2]};
        for (int r = 0; r < 3; ++r) {
          const double w =
              t[4 * r] * p[0] + t[4 * r + 1] * p[1] + t[4 * r + 2] * p[2] + t[4 * r + 3];
          const float f = float(w);
          if (!std::isfinite(f))
            return invalid(where + ".transform: maps vertex " + std::to_string(v) +
                           " to a non-finite (or float-overflowing) position");
          mesh.positions[3 * v + size_t(r)] = f;
        }
      }
    }
    data.primitives += mesh.triangle_count() + mesh.quad_count();
    data.bytes += (mesh.positions.size() + mesh.triangles.size() + mesh.quads.size()) * 4 +
                  sizeof(Mesh) + mesh.name.size();
    data.meshes.push_back(std::move(mesh));
  }
  *out = std::move(data);
  return Status::Ok();
}

v1::Scene scene_to_proto(const std::vector<Mesh>& meshes) {
  v1::Scene scene;
  for (const Mesh& m : meshes) {
    v1::TriangleMesh* pm = scene.add_meshes();
    pm->set_name(m.name);
    pm->mutable_positions()->Add(m.positions.begin(), m.positions.end());
    pm->mutable_triangles()->Add(m.triangles.begin(), m.triangles.end());
    pm->mutable_quads()->Add(m.quads.begin(), m.quads.end());
  }
  return scene;
}

Box3d scene_bounds(const std::vector<Mesh>& meshes) {
  Box3d box;
  for (const Mesh& m : meshes) {
    const Box3d b = referenced_bounds(m);
    if (b.empty()) continue;
    box.extend(b.lo);
    box.extend(b.hi);
  }
  return box;
}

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
  // Target.
  const std::string target_name = request.target().empty() ? "crosshair" : request.target();
  const std::optional<Target> target = parse_target(target_name);
  if (!target) {
    std::string names;
    for (const TargetInfo& t : target_catalogue())
      names += (names.empty() ? "" : ", ") + std::string(t.name);
    return invalid("target: unknown target '" + target_name + "' (one of " + names + ")");
  }
  VoxelizeOptions& o = job.options;
  o.target = *target;

  // Grid.
  const v1::GridRequest& g = request.grid();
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
  try {
    job.grid = make_grid(spec, bounds);  // decides in double; nothing allocated
  } catch (const Error& e) {
    return e.status();
  }
  for (size_t a = 0; a < 3; ++a)
    if (job.grid.dims[a] > limits.max_grid_dim)
      return {StatusCode::kResourceExhausted,
              std::string("grid: dims.") + "xyz"[a] + " = " + std::to_string(job.grid.dims[a]) +
                  " exceeds the server's --max-grid-dim " + std::to_string(limits.max_grid_dim)};

  // Region.
  job.region.hi = job.grid.dims;
  if (g.has_region()) {
    const v1::VoxelBox& r = g.region();
    job.region.lo = {r.lo_x(), r.lo_y(), r.lo_z()};
    job.region.hi = {r.hi_x(), r.hi_y(), r.hi_z()};
    for (size_t a = 0; a < 3; ++a) {
      const std::string axis(1, "xyz"[a]);
      if (job.region.lo[a] < 0 || job.region.hi[a] > job.grid.dims[a] ||
          job.region.lo[a] >= job.region.hi[a])
        return invalid("grid.region: lo_" + axis + " = " + std::to_string(job.region.lo[a]) +
                       ", hi_" + axis + " = " + std::to_string(job.region.hi[a]) +
                       " must satisfy 0 <= lo < hi <= dims." + axis + " = " +
                       std::to_string(job.grid.dims[a]));
    }
    job.options.region = job.region;
  }

  // Options.
  const v1::VoxelizeOptions& po = request.options();
  switch (po.engine()) {
    case v1::ENGINE_AUTO:
      o.engine = EngineKind::kAuto;
      break;
    case v1::ENGINE_EMBREE:
      o.engine = EngineKind::kEmbree;
      break;
    case v1::ENGINE_PROJECTION:
      o.engine = EngineKind::kProjection;
      break;
    default:
      return invalid("options.engine = " + std::to_string(int(po.engine())) +
                     " is not a known engine");
  }
  switch (po.rays()) {
    case v1::RAYS_LONG:
      o.rays = RayMode::kLong;
      break;
    case v1::RAYS_SHORT:
      o.rays = RayMode::kShort;
      break;
    default:
      return invalid("options.rays = " + std::to_string(int(po.rays())) + " is not a known mode");
  }
  o.fill = po.fill();
  o.solid_vote = po.solid_vote();
  if (po.has_seed()) o.foam_seed = po.seed();
  o.tile_size = po.tile_size() == 0 ? 128 : po.tile_size();
  o.threads = limits.engine_threads;
  o.memory_budget = limits.memory_budget;
  if (po.memory_budget_mib() != 0) {
    if (po.memory_budget_mib() > (limits.memory_budget >> 20))
      return {StatusCode::kResourceExhausted,
              "options.memory_budget_mib = " + std::to_string(po.memory_budget_mib()) +
                  " exceeds the server's per-job budget of " +
                  std::to_string(limits.memory_budget >> 20) + " MiB"};
    o.memory_budget = po.memory_budget_mib() << 20;
  }
  o.max_bricks = limits.max_bricks;
  if (po.max_bricks() != 0) {
    if (po.max_bricks() > limits.max_bricks)
      return {StatusCode::kResourceExhausted,
              "options.max_bricks = " + std::to_string(po.max_bricks()) +
                  " exceeds the server's limit of " + std::to_string(limits.max_bricks)};
    o.max_bricks = po.max_bricks();
  }
  if (Status s = validate(o); !s.ok()) return s;
  job.max_chunk_bytes = po.max_chunk_bytes();
  *out = std::move(job);
  return Status::Ok();
}

void encode_tile(const TileBricks& tile, size_t max_chunk_bytes,
                 const std::function<void(v1::BrickChunk&&)>& emit) {
  const size_t per_chunk = std::max<size_t>(1, max_chunk_bytes / kBrickWireBytes);
  v1::BrickChunk chunk;
  std::string* masks = nullptr;
  size_t in_chunk = 0;
  auto start = [&] {
    chunk.Clear();
    for (int32_t c : tile.tile) chunk.add_tile(c);
    chunk.mutable_brick_coords()->Reserve(int(3 * std::min(per_chunk, tile.bricks.size())));
    masks = chunk.mutable_masks();
    masks->reserve(64 * std::min(per_chunk, tile.bricks.size()));
    in_chunk = 0;
  };
  bool pending = false;  // a chunk with bricks is waiting to be emitted
  for (const Brick& b : tile.bricks) {
    if (pending && in_chunk == per_chunk) {
      emit(std::move(chunk));
      pending = false;
    }
    if (!pending) {
      start();
      pending = true;
    }
    chunk.add_brick_coords(b.coord.x);
    chunk.add_brick_coords(b.coord.y);
    chunk.add_brick_coords(b.coord.z);
    char bytes[64];
    if constexpr (std::endian::native == std::endian::little) {
      std::memcpy(bytes, b.mask.data(), 64);  // the wire's words are little-endian
    } else {
      for (size_t w = 0; w < 8; ++w)
        for (size_t k = 0; k < 8; ++k) bytes[8 * w + k] = char((b.mask[w] >> (8 * k)) & 0xFF);
    }
    masks->append(bytes, 64);
    ++in_chunk;
  }
  if (pending) {
    chunk.set_tile_done(true);
    emit(std::move(chunk));
  }
}

Status ChunkDecoder::add(const v1::BrickChunk& chunk) {
  if (chunk.tile_size() != 3)
    return invalid("chunk.tile: has " + std::to_string(chunk.tile_size()) + " values, not 3");
  const std::array<int32_t, 3> tile{chunk.tile(0), chunk.tile(1), chunk.tile(2)};
  if (chunk.brick_coords_size() % 3 != 0)
    return invalid("chunk.brick_coords: length " + std::to_string(chunk.brick_coords_size()) +
                   " is not a multiple of 3");
  const size_t n = size_t(chunk.brick_coords_size()) / 3;
  if (chunk.masks().size() != 64 * n)
    return invalid("chunk.masks: " + std::to_string(chunk.masks().size()) + " bytes for " +
                   std::to_string(n) + " bricks (64 per brick)");
  if (open_ && open_->tile != tile)
    return invalid("chunk.tile: a new tile began before the previous one's tile_done");
  if (!open_) {
    open_.emplace();
    open_->tile = tile;
  }
  const Grid& grid = out_.grid();
  const unsigned char* bytes = reinterpret_cast<const unsigned char*>(chunk.masks().data());
  for (size_t b = 0; b < n; ++b) {
    Brick brick;
    brick.coord = {chunk.brick_coords(int(3 * b)), chunk.brick_coords(int(3 * b + 1)),
                   chunk.brick_coords(int(3 * b + 2))};
    const int32_t c[3] = {brick.coord.x, brick.coord.y, brick.coord.z};
    for (size_t a = 0; a < 3; ++a)
      if (c[a] < 0 || int64_t(c[a]) * 8 >= grid.dims[a])
        return invalid("chunk.brick_coords[" + std::to_string(3 * b + a) +
                       "] = " + std::to_string(c[a]) + " is outside the grid");
    if constexpr (std::endian::native == std::endian::little) {
      std::memcpy(brick.mask.data(), bytes + 64 * b, 64);
    } else {
      for (size_t w = 0; w < 8; ++w) {
        uint64_t word = 0;
        for (size_t k = 0; k < 8; ++k) word |= uint64_t(bytes[64 * b + 8 * w + k]) << (8 * k);
        brick.mask[w] = word;
      }
    }
    open_->bricks.push_back(brick);
  }
  bricks_ += n;
  if (chunk.tile_done()) {
    out_.append(std::move(*open_));
    open_.reset();
  }
  return Status::Ok();
}

Status ChunkDecoder::finish() {
  if (open_) return invalid("chunk: the stream ended inside a tile (no tile_done)");
  return Status::Ok();
}

std::string content_hash(std::string_view bytes) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  if (!EVP_Digest(bytes.data(), bytes.size(), digest, &len, EVP_sha256(), nullptr))
    throw Error(StatusCode::kInternal, "sha256 failed");
  static const char* hex = "0123456789abcdef";
  std::string out = "sha256:";
  for (unsigned int i = 0; i < len; ++i) {
    out += hex[digest[i] >> 4];
    out += hex[digest[i] & 15];
  }
  return out;
}

}  // namespace topovox::service
