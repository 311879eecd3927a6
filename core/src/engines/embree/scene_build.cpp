// The Embree engine's scene: a device with a memory monitor that can refuse, the triangles and
// quads on the lattice's float vertices, analytic and user primitives as user geometry, and the
// geometry only Embree intersects (subdivision surfaces, curve tubes).
#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <string>

#include "engines/embree/embree_engine.h"

namespace topovox::detail::embree {
namespace {

bool memory_monitor(void* user, ssize_t bytes, bool /*post*/) {
  auto* b = static_cast<DeviceBudget*>(user);
  const int64_t left = b->remaining.fetch_sub(int64_t(bytes)) - int64_t(bytes);
  if (bytes > 0 && left < 0) {
    b->remaining.fetch_add(int64_t(bytes));
    return false;
  }
  return true;
}

// Embree's build progress monitor: returning false cancels the build (RTC_ERROR_CANCELLED).
bool build_progress(void* user, double /*fraction*/) {
  const auto* cancel = static_cast<const CancelToken*>(user);
  return !cancel->stop_requested();
}

// Tiles build their own BVHs concurrently: the first message is kept under a lock.
void error_callback(void* user, RTCError code, const char* message) {
  auto* errors = static_cast<DeviceErrors*>(user);
  const std::lock_guard<std::mutex> lock(errors->mutex);
  if (errors->first.empty())
    errors->first = "Embree error " + std::to_string(int(code)) + ": " + message;
}

// The tessellation level of each face edge: level_per_voxel per voxel of its length (the control
// points in lattice space, xyz each).
std::vector<float> edge_levels(const SubdivisionMesh& m, const std::vector<float>& points) {
  std::vector<float> level(m.indices.size());
  size_t base = 0;
  for (uint32_t n : m.face_sizes) {
    for (uint32_t k = 0; k < n; ++k) {
      const uint32_t a = m.indices[base + k], b = m.indices[base + (k + 1) % n];
      double len = 0;
      for (int c = 0; c < 3; ++c) {
        const double d = double(points[3 * a + size_t(c)]) - points[3 * b + size_t(c)];
        len += d * d;
      }
      level[base + k] = float(std::clamp(std::sqrt(len) * m.level_per_voxel, 1.0, 256.0));
    }
    base += n;
  }
  return level;
}

}  // namespace

EmbreeEngine::EmbreeEngine(const LatticeGeometry& g, Target target, uint64_t foam_seed,
                           RayMode rays, uint64_t budget, const CancelToken* cancel)
    : g_(g),
      families_(line_families(target)),
      short_rays_(rays == RayMode::kShort),
      target_(target),
      foam_(foam_seed),
      tile_scenes_(rays == RayMode::kLong && target != Target::kFoam && g.shapes.empty() &&
                   g.embree_only.empty()),
      build_cancel_(cancel) {
  new_device(budget, cancel);
  add_mesh(RTC_GEOMETRY_TYPE_TRIANGLE, g.triangles, 3, RTC_FORMAT_UINT3);
  add_mesh(RTC_GEOMETRY_TYPE_QUAD, g.quads, 4, RTC_FORMAT_UINT4);
  for (const LatticeEmbreeOnly& e : g.embree_only) add_embree_only(e);
  if (!g.shapes.empty()) add_shapes();
  rtcCommitScene(scene_);
  if (rtcGetDeviceError(device_) != RTC_ERROR_NONE || !error_.message().empty()) fail_build();
}

EmbreeEngine::~EmbreeEngine() {
  if (scene_) rtcReleaseScene(scene_);
  if (vertices_) rtcReleaseBuffer(vertices_);
  if (device_) rtcReleaseDevice(device_);
}

uint64_t EmbreeEngine::bytes() const {
  return uint64_t(std::max<int64_t>(0, budget_start_ - budget_.remaining.load()));
}

void EmbreeEngine::new_device(uint64_t budget, const CancelToken* cancel) {
  budget_start_ = int64_t(std::min<uint64_t>(budget, uint64_t(1) << 62));
  budget_.remaining = budget_start_;
  device_ = rtcNewDevice("verbose=0");
  if (!device_) throw Error(StatusCode::kInternal, "Embree: could not create a device");
  rtcSetDeviceErrorFunction(device_, error_callback, &error_);
  rtcSetDeviceMemoryMonitorFunction(device_, memory_monitor, &budget_);
  scene_ = rtcNewScene(device_);
  if (cancel)
    rtcSetSceneProgressMonitorFunction(scene_, build_progress, const_cast<CancelToken*>(cancel));
  rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_MEDIUM);
}

void EmbreeEngine::add_mesh(RTCGeometryType type, const std::vector<uint32_t>& indices,
                            int per_primitive, RTCFormat format) {
  if (indices.empty()) return;
  const size_t nv = g_.positions.size() / 3;
  if (!vertices_) {
    // One float more than the vertices: Embree reads 16 bytes at the last one.
    vertices_ = rtcNewBuffer(device_, (g_.positions.size() + 1) * sizeof(float));
    if (!vertices_) fail_build();
    auto* v = static_cast<float*>(rtcGetBufferData(vertices_));
    std::memcpy(v, g_.positions.data(), g_.positions.size() * sizeof(float));
    v[g_.positions.size()] = 0;
  }
  if (tile_scenes_) {  // each tile builds its own BVH on the shared vertices, with these ids
    const unsigned id = mesh_geoms_++;
    if (type == RTC_GEOMETRY_TYPE_TRIANGLE) tri_geom_ = id;
    if (type == RTC_GEOMETRY_TYPE_QUAD) quad_geom_ = id;
    return;
  }
  RTCGeometry geom = rtcNewGeometry(device_, type);
  rtcSetGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, vertices_, 0, 12, nv);
  auto* i = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, format,
                                                           size_t(per_primitive) * 4,
                                                           indices.size() / size_t(per_primitive)));
  if (!i) {
    rtcReleaseGeometry(geom);
    fail_build();
  }
  std::memcpy(i, indices.data(), indices.size() * sizeof(uint32_t));
  rtcSetGeometryIntersectFilterFunction(geom, filter_hits);
  rtcCommitGeometry(geom);
  const unsigned id = rtcAttachGeometry(scene_, geom);
  rtcReleaseGeometry(geom);
  if (type == RTC_GEOMETRY_TYPE_TRIANGLE) tri_geom_ = id;
  if (type == RTC_GEOMETRY_TYPE_QUAD) quad_geom_ = id;
  mesh_geoms_ = id + 1;  // meshes are attached before any other geometry
}

// The callback intersects each primitive in closed form (double precision) and passes every
// crossing through the filter.
void EmbreeEngine::add_shapes() {
  RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_USER);
  rtcSetGeometryUserPrimitiveCount(geom, unsigned(g_.shapes.size()));
  rtcSetGeometryUserData(geom, this);
  rtcSetGeometryBoundsFunction(geom, shape_bounds, this);
  rtcSetGeometryIntersectFunction(geom, shape_intersect);
  rtcSetGeometryIntersectFilterFunction(geom, filter_hits);
  rtcCommitGeometry(geom);
  shape_geom_ = rtcAttachGeometry(scene_, geom);
  rtcReleaseGeometry(geom);
}

void EmbreeEngine::add_embree_only(const LatticeEmbreeOnly& e) {
  RTCGeometry geom = e.subdivision ? new_subdivision(e) : new_tube(e);
  rtcSetGeometryIntersectFilterFunction(geom, filter_hits);
  rtcCommitGeometry(geom);
  const unsigned id = rtcAttachGeometry(scene_, geom);
  rtcReleaseGeometry(geom);
  if (float_geoms_.size() <= id) float_geoms_.resize(id + 1, false);
  float_geoms_[id] = true;
}

RTCGeometry EmbreeEngine::new_subdivision(const LatticeEmbreeOnly& e) {
  const SubdivisionMesh& m = *e.subdivision;
  RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_SUBDIVISION);
  fill_buffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, e.points.size() / 3,
              e.points.data());
  fill_buffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT, 4, m.indices.size(),
              m.indices.data());
  fill_buffer(geom, RTC_BUFFER_TYPE_FACE, 0, RTC_FORMAT_UINT, 4, m.face_sizes.size(),
              m.face_sizes.data());
  const std::vector<float> level = edge_levels(m, e.points);
  fill_buffer(geom, RTC_BUFFER_TYPE_LEVEL, 0, RTC_FORMAT_FLOAT, 4, level.size(), level.data());
  fill_buffer(geom, RTC_BUFFER_TYPE_EDGE_CREASE_INDEX, 0, RTC_FORMAT_UINT2, 8,
              m.crease_edges.size() / 2, m.crease_edges.data());
  fill_buffer(geom, RTC_BUFFER_TYPE_EDGE_CREASE_WEIGHT, 0, RTC_FORMAT_FLOAT, 4,
              m.crease_weights.size(), m.crease_weights.data());
  fill_buffer(geom, RTC_BUFFER_TYPE_VERTEX_CREASE_INDEX, 0, RTC_FORMAT_UINT, 4,
              m.crease_vertices.size(), m.crease_vertices.data());
  fill_buffer(geom, RTC_BUFFER_TYPE_VERTEX_CREASE_WEIGHT, 0, RTC_FORMAT_FLOAT, 4,
              m.vertex_crease_weights.size(), m.vertex_crease_weights.data());
  const RTCSubdivisionMode modes[] = {
      RTC_SUBDIVISION_MODE_NO_BOUNDARY, RTC_SUBDIVISION_MODE_SMOOTH_BOUNDARY,
      RTC_SUBDIVISION_MODE_PIN_CORNERS, RTC_SUBDIVISION_MODE_PIN_BOUNDARY,
      RTC_SUBDIVISION_MODE_PIN_ALL};
  rtcSetGeometrySubdivisionMode(geom, 0, modes[int(m.boundary)]);
  return geom;
}

RTCGeometry EmbreeEngine::new_tube(const LatticeEmbreeOnly& e) {
  const Curves& c = *e.curves;
  const RTCGeometryType round[] = {
      RTC_GEOMETRY_TYPE_ROUND_LINEAR_CURVE, RTC_GEOMETRY_TYPE_ROUND_BEZIER_CURVE,
      RTC_GEOMETRY_TYPE_ROUND_BSPLINE_CURVE, RTC_GEOMETRY_TYPE_ROUND_CATMULL_ROM_CURVE,
      RTC_GEOMETRY_TYPE_ROUND_HERMITE_CURVE};
  // Ribbons (validated: Bezier, B-spline or Catmull-Rom).
  const RTCGeometryType ribbon[] = {RTC_GEOMETRY_TYPE_ROUND_LINEAR_CURVE,
                                    RTC_GEOMETRY_TYPE_NORMAL_ORIENTED_BEZIER_CURVE,
                                    RTC_GEOMETRY_TYPE_NORMAL_ORIENTED_BSPLINE_CURVE,
                                    RTC_GEOMETRY_TYPE_NORMAL_ORIENTED_CATMULL_ROM_CURVE,
                                    RTC_GEOMETRY_TYPE_NORMAL_ORIENTED_HERMITE_CURVE};
  const bool flat = c.shape == Curves::Shape::kRibbon;
  RTCGeometry geom = rtcNewGeometry(device_, flat ? ribbon[int(c.basis)] : round[int(c.basis)]);
  if (flat)  // a direction: the lattice transform scales it uniformly, so it stays valid
    fill_buffer(geom, RTC_BUFFER_TYPE_NORMAL, 0, RTC_FORMAT_FLOAT3, 12, c.normals.size() / 3,
                c.normals.data());
  fill_buffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, 16, e.points.size() / 4,
              e.points.data());
  fill_buffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT, 4, c.segments.size(),
              c.segments.data());
  fill_buffer(geom, RTC_BUFFER_TYPE_TANGENT, 0, RTC_FORMAT_FLOAT4, 16, e.tangents.size() / 4,
              e.tangents.data());
  return geom;
}

void EmbreeEngine::fill_buffer(RTCGeometry geom, RTCBufferType type, unsigned slot,
                               RTCFormat format, size_t stride, size_t count, const void* data) {
  if (count == 0) return;
  void* p = rtcSetNewGeometryBuffer(geom, type, slot, format, stride, count);
  if (!p) {
    rtcReleaseGeometry(geom);
    fail_build();
  }
  std::memcpy(p, data, stride * count);
}

void EmbreeEngine::fail_build() {
  const RTCError code = rtcGetDeviceError(device_);
  const bool oom = budget_.remaining.load() < 0 || code == RTC_ERROR_OUT_OF_MEMORY;
  const std::string first = error_.message();
  const std::string msg = first.empty() ? std::string("Embree could not build the BVH") : first;
  if (scene_) rtcReleaseScene(scene_);
  rtcReleaseDevice(device_);
  scene_ = nullptr;
  device_ = nullptr;
  // A build cancelled by the progress monitor: the token's own error (cancelled, or deadline).
  if (build_cancel_) build_cancel_->check();
  if (oom || msg.find("out of memory") != std::string::npos)
    throw Error(StatusCode::kResourceExhausted,
                "memory_budget: the BVH does not fit (" + msg + ")");
  throw Error(StatusCode::kInternal, msg);
}

void EmbreeEngine::fail_tile() const {
  const std::string first = error_.message();
  if (budget_.remaining.load() < 0 || first.find("out of memory") != std::string::npos)
    throw Error(StatusCode::kResourceExhausted,
                "memory_budget: a tile's BVH does not fit (" + first + ")");
  throw Error(StatusCode::kInternal,
              first.empty() ? std::string("Embree could not build a tile's BVH") : first);
}

uint32_t EmbreeEngine::mesh_primitive(const HitContext& ctx, unsigned geom, unsigned prim) const {
  if (ctx.tile_scene) return ctx.tile_scene->primitive(geom == tri_geom_ ? 0 : 1, prim);
  return g_.primitive(geom == tri_geom_ ? PrimitiveKind::kTriangle : PrimitiveKind::kQuad, prim);
}

// --- a tile's own BVH ----------------------------------------------------------------------
// Only the tile's triangles and quads, on the engine's shared float vertex buffer, so that every
// ray-triangle test is the global BVH's.
TileScene::TileScene(const EmbreeEngine& engine, const TileJob& job, const CancelToken* cancel) {
  const LatticeGeometry& g = engine.geometry();
  const PrimitiveRange tris = g.range(PrimitiveKind::kTriangle);
  const PrimitiveRange quads = g.range(PrimitiveKind::kQuad);
  size_t ntri = 0, nquad = 0;
  for (uint32_t p : job.primitives) {
    if (tris.contains(p))
      ++ntri;
    else if (quads.contains(p))
      ++nquad;
    else
      break;  // a tile's primitives ascend: the meshes come first
  }
  first_[0] = 0;
  first_[1] = ntri;
  prims_ = job.primitives.data();
  scene_ = rtcNewScene(engine.device());
  if (cancel)  // a big tile's build stops when the job does
    rtcSetSceneProgressMonitorFunction(scene_, build_progress, const_cast<CancelToken*>(cancel));
  rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_MEDIUM);
  auto add = [&](RTCGeometryType type, unsigned id, size_t first, size_t count, int per,
                 RTCFormat format) {
    if (count == 0 || id == RTC_INVALID_GEOMETRY_ID) return;
    RTCGeometry geom = rtcNewGeometry(engine.device(), type);
    rtcSetGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, engine.vertices(), 0,
                         12, g.positions.size() / 3);
    auto* idx = static_cast<uint32_t*>(
        rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, format, size_t(per) * 4, count));
    if (!idx) {
      rtcReleaseGeometry(geom);
      fail(engine, cancel);
    }
    const std::vector<uint32_t>& src = per == 3 ? g.triangles : g.quads;
    const uint32_t base = per == 3 ? tris.first : quads.first;
    for (size_t i = 0; i < count; ++i)
      std::memcpy(idx + i * size_t(per), &src[size_t(job.primitives[first + i] - base) * per],
                  size_t(per) * 4);
    rtcSetGeometryIntersectFilterFunction(geom, filter_hits);
    rtcCommitGeometry(geom);
    rtcAttachGeometryByID(scene_, geom, id);
    rtcReleaseGeometry(geom);
  };
  add(RTC_GEOMETRY_TYPE_TRIANGLE, engine.triangle_geom(), 0, ntri, 3, RTC_FORMAT_UINT3);
  add(RTC_GEOMETRY_TYPE_QUAD, engine.quad_geom(), ntri, nquad, 4, RTC_FORMAT_UINT4);
  rtcCommitScene(scene_);
  if (rtcGetDeviceError(engine.device()) != RTC_ERROR_NONE) fail(engine, cancel);
}

void TileScene::fail(const EmbreeEngine& engine, const CancelToken* cancel) {
  rtcReleaseScene(scene_);
  scene_ = nullptr;
  if (cancel) cancel->check();  // a build the progress monitor stopped: the token's own error
  engine.fail_tile();
}

TileScene::~TileScene() {
  if (scene_) rtcReleaseScene(scene_);
}

void shape_bounds(const RTCBoundsFunctionArguments* args) {
  const auto* engine = static_cast<const EmbreeEngine*>(args->geometryUserPtr);
  const LatticeShape& s = engine->geometry().shapes[args->primID];
  // Float bounds that contain the double ones.
  auto down = [](double v) { return std::nextafter(float(v), -std::numeric_limits<float>::max()); };
  auto up = [](double v) { return std::nextafter(float(v), std::numeric_limits<float>::max()); };
  args->bounds_o->lower_x = down(s.lo[0]);
  args->bounds_o->lower_y = down(s.lo[1]);
  args->bounds_o->lower_z = down(s.lo[2]);
  args->bounds_o->upper_x = up(s.hi[0]);
  args->bounds_o->upper_y = up(s.hi[1]);
  args->bounds_o->upper_z = up(s.hi[2]);
}

}  // namespace topovox::detail::embree
