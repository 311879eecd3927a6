// The wire format of topovox.v1 in C++: the one validation gate from request messages to core
// types, chunk encoding and decoding of brick streams, and content hashes. Shared by the server,
// the remote CLI and the tests; no gRPC calls are made here.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "topovox/geometry.h"
#include "topovox/grid.h"
#include "topovox/raster2d.h"
#include "topovox/scene.h"
#include "topovox/status.h"
#include "topovox/v1/voxelizer.pb.h"
#include "topovox/voxel_set.h"
#include "topovox/voxelize.h"

namespace topovox::service {

// Bytes of one brick on the wire: 3 coordinates (counted as 4 bytes each) + a 64-byte mask.
inline constexpr size_t kBrickWireBytes = 12 + 64;

// A validated scene in world units (mesh and subdivision transforms applied, instances expanded)
// and its size.
struct SceneData {
  Scene scene;
  uint64_t primitives = 0;  // triangles + quads (instanced copies included) + analytic + curve
                            // segments + subdivision faces
  uint64_t bytes = 0;       // memory held by the geometry's arrays
};

// The gate for untrusted scenes (every kind: meshes, subdivision surfaces, curves, analytic
// primitives, instances): every array length, number, enum value and index is checked, as are
// the transforms, then the whole scene passes topovox::validate(Scene). Primitives over
// `max_primitives` (all kinds together, instanced copies counted) or control points over it ->
// kResourceExhausted before anything is copied. Messages name the proto field
// ("scene.meshes[2].positions[7] is not finite", "scene.curves[0].segments[3] = 9 needs ...").
// Thread-safe.
Status scene_from_proto(const v1::Scene& scene, uint64_t max_primitives, SceneData* out);

// The meshes as a Scene message (identity transforms), e.g. for the client to send.
v1::Scene scene_to_proto(const std::vector<Mesh>& meshes);

// A whole core scene as a Scene message (identity transforms; analytic transforms as their 12
// doubles), so that scene_from_proto gives back the same geometry bit for bit. User primitives
// have no wire form: kInvalidArgument (thrown as Error) if the scene has any.
v1::Scene to_proto(const Scene& scene);

// What a VoxelizeRequest asks for, past the gate.
struct JobSpec {
  Grid grid;
  VoxelRegion region;  // options.region, or the whole grid when the request names none
  VoxelizeOptions options;
  uint32_t max_chunk_bytes = 0;  // 0: the server's default
};

// Limits a request is checked against (the server's configuration).
struct RequestLimits {
  int64_t max_grid_dim = kMaxGridDim;
  uint64_t max_bricks = uint64_t{1} << 32;
  uint64_t memory_budget = uint64_t{8} << 30;  // bytes per job
  int engine_threads = 0;
};

// Converts the grid, target and options of `request` for the scene bounds `bounds`.
// kInvalidArgument naming the field, or kResourceExhausted for a grid or budget over `limits`.
Status job_from_proto(const v1::VoxelizeRequest& request, const Box3d& bounds,
                      const RequestLimits& limits, JobSpec* out);

// Bounds of every referenced vertex of every mesh.
Box3d scene_bounds(const std::vector<Mesh>& meshes);

v1::Grid grid_to_proto(const Grid& grid);
// kInvalidArgument (naming the field) unless `message` is a usable grid.
Status grid_from_proto(const v1::Grid& message, Grid* out);
v1::VoxelBox region_to_proto(const VoxelRegion& region);

// Splits a tile's bricks into chunks of at most max(kBrickWireBytes, max_chunk_bytes) payload
// bytes each and calls `emit` with each in order (the last has tile_done); nothing for a tile
// without bricks. Builds one chunk at a time: memory is one chunk.
void encode_tile(const TileBricks& tile, size_t max_chunk_bytes,
                 const std::function<void(v1::BrickChunk&&)>& emit);

// Rebuilds a VoxelSet from chunks: tiles are appended in arrival order, so the set equals the
// engine's own (tiles and brick order included). The chunks may be untrusted: sizes, coordinates
// inside the grid and non-interleaved tiles are checked (kInvalidArgument naming the field).
class ChunkDecoder {
 public:
  explicit ChunkDecoder(VoxelSet& out) : out_(out) {}
  Status add(const v1::BrickChunk& chunk);
  // kInvalidArgument if a tile was left unfinished.
  Status finish();
  uint64_t bricks() const { return bricks_; }

 private:
  VoxelSet& out_;
  std::optional<TileBricks> open_;
  uint64_t bricks_ = 0;
};

// --- Rasterize ---

struct RasterLimits {
  uint64_t max_pixels = raster2d::kDefaultMaxRasterPixels;  // width * height
  uint64_t max_segments = uint64_t{1} << 26;                // over all paths
  int threads = 0;
};

struct RasterJob {
  raster2d::RasterInput input;
  raster2d::RasterOptions options;
  uint32_t max_chunk_bytes = 0;  // 0: the server's default
};

// The gate for Rasterize requests: size and segment counts against `limits` first
// (kResourceExhausted, before anything is copied), then every array length, enum value and
// number of the packed paths (kInvalidArgument naming the field, "paths[1].points[6] is not
// finite"), then raster2d::validate. Thread-safe.
Status raster_from_proto(const v1::RasterizeRequest& request, const RasterLimits& limits,
                         RasterJob* out);

// Paths in packed form (each contour's segments must be chained, as validate requires), with
// the image size; target and options are left for the caller.
v1::RasterizeRequest raster_to_proto(const raster2d::RasterInput& input);

// Pixels per PixelChunk for a payload bound: 10 bytes per pixel (two varints of at most 5
// bytes), 15 with the path index; at least 1.
size_t pixels_per_chunk(size_t max_chunk_bytes, bool path_index);

// "sha256:" + 64 lowercase hex digits of `bytes`.
std::string content_hash(std::string_view bytes);

}  // namespace topovox::service
