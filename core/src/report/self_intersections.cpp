// The self-intersection search of report_mesh: an Embree BVH over the faces' triangles finds the
// pairs whose bounding boxes overlap (a point query with the sphere around each triangle's box),
// and an exact predicate decides whether the two triangles meet beyond what they share.
#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <string>
#include <utility>

#include "report/report_faces.h"
#include "topovox/verify.h"
#include "verify/predicates.h"
#include "verify/segment_triangle.h"

namespace topovox::report_detail {

namespace {

using verify_detail::orient2d;
using verify_detail::orient3d;

// Faces per step of the search: the cap and the cancel token are checked between steps, and the
// step boundaries do not depend on the thread count, so neither does a capped result.
constexpr size_t kFacesPerChunk = 4096;

// The closed segment [p, q] against the closed triangle t, given the sides of p and q of t's plane.
bool segment_meets(const Vec3d& p, const Vec3d& q, int side_p, int side_q,
                   const std::array<Vec3d, 3>& t) {
  return verify_detail::segment_meets_triangle(p, q, side_p, side_q, t[0], t[1], t[2]);
}

// A coordinate plane (a0, a1) onto which the triangle (a, b, c) of positive area projects with
// positive area, and the sign of that projected area.
int projected_orientation(const Vec3d& a, const Vec3d& b, const Vec3d& c, int& a0, int& a1) {
  for (int d = 0; d < 3; ++d) {
    a0 = (d + 1) % 3, a1 = (d + 2) % 3;
    const int s = orient2d(a[a0], a[a1], b[a0], b[a1], c[a0], c[a1]);
    if (s != 0) return s;
  }
  return 0;
}

// Projected onto a coordinate plane in which the triangles' common plane stays a plane.
struct Plane2d {
  int a0 = 0, a1 = 1;
  int orient(const Vec3d& a, const Vec3d& b, const Vec3d& c) const {
    return orient2d(a[a0], a[a1], b[a0], b[a1], c[a0], c[a1]);
  }
  // Whether x (in the plane) lies within the closed angle of the triangle (apex, e, f) at apex.
  bool in_angle(const Vec3d& apex, const Vec3d& e, const Vec3d& f, const Vec3d& x) const {
    const int o = orient(apex, e, f);
    return o * orient(apex, e, x) >= 0 && o * orient(apex, x, f) >= 0;
  }
};

// Whether the segment from the triangle's corner `apex` = (apex, e, f)[0] towards x starts inside
// the closed triangle: x is in its plane (`side_x` = orient3d(apex, e, f, x) is 0) and within the
// closed angle at the apex.
bool points_into(const Vec3d& apex, const Vec3d& e, const Vec3d& f, const Vec3d& x, int side_x) {
  if (side_x != 0) return false;
  Plane2d plane;
  projected_orientation(apex, e, f, plane.a0, plane.a1);
  return plane.in_angle(apex, e, f, x);
}

// Rotates t (and its ids) so that its corners shared with `other` come first, in other's order.
int shared_first(std::array<uint32_t, 3>& ids, std::array<Vec3d, 3>& t,
                 const std::array<uint32_t, 3>& other) {
  int shared = 0;
  for (uint32_t id : other) {
    for (int k = shared; k < 3; ++k) {
      if (ids[size_t(k)] != id) continue;
      std::swap(ids[size_t(k)], ids[size_t(shared)]);
      std::swap(t[size_t(k)], t[size_t(shared)]);
      ++shared;
      break;
    }
  }
  return shared;
}

// Coplanar triangles sharing nothing: they meet iff an edge of p meets q (which finds q inside p
// too) or a point of q is inside p (p inside q).
bool coplanar_meet(const std::array<Vec3d, 3>& p, const std::array<Vec3d, 3>& q, int a0, int a1) {
  for (size_t k = 0; k < 3; ++k)
    if (verify_detail::segment_meets_triangle_2d(p[k], p[(k + 1) % 3], q[0], q[1], q[2], a0, a1))
      return true;
  return verify_detail::segment_meets_triangle_2d(q[0], q[1], p[0], p[1], p[2], a0, a1);
}

bool all_one_side(const std::array<int, 3>& sides, int from) {
  bool positive = true, negative = true;
  for (size_t k = size_t(from); k < 3; ++k) positive &= sides[k] > 0, negative &= sides[k] < 0;
  return positive || negative;
}

}  // namespace

// The intersection of two closed triangles is convex; if it is more than what they share, it has
// a point off the shared part on an edge of one of them (a vertex of the intersection), which the
// cases below look for:
//  - nothing shared: some edge of one meets the other;
//  - a corner A: an edge opposite A meets the other triangle, or an edge from A starts into it
//    (coplanar: the angles at A overlap, so an edge from A of one lies in the other's angle);
//  - an edge AB: the planes meet in AB's line unless the triangles are coplanar, so only coplanar
//    triangles on the same side of AB overlap.
// A triangle whose unshared corners lie strictly on one side of the other's plane meets it only in
// what they share: the common, cheap answer (the exact predicates are fast away from zero).
bool triangles_meet_beyond_shared(const std::array<uint32_t, 3>& ids1,
                                  const std::array<Vec3d, 3>& t1,
                                  const std::array<uint32_t, 3>& ids2,
                                  const std::array<Vec3d, 3>& t2) {
  std::array<uint32_t, 3> i1 = ids1, i2 = ids2;
  std::array<Vec3d, 3> p = t1, q = t2;
  const int shared = shared_first(i1, p, ids2);
  shared_first(i2, q, i1);
  if (shared == 3) return false;          // the same triangle: a duplicate face, counted as such
  std::array<int, 3> q_side{}, p_side{};  // of p's plane, of q's plane; 0 for shared corners
  for (int k = shared; k < 3; ++k) q_side[size_t(k)] = orient3d(p[0], p[1], p[2], q[size_t(k)]);
  if (all_one_side(q_side, shared)) return false;
  Plane2d plane;
  const bool coplanar = q_side[0] == 0 && q_side[1] == 0 && q_side[2] == 0;
  if (coplanar) projected_orientation(p[0], p[1], p[2], plane.a0, plane.a1);
  if (shared == 2)
    return coplanar && plane.orient(p[0], p[1], p[2]) == plane.orient(p[0], p[1], q[2]);
  if (shared == 1 && coplanar)
    return plane.in_angle(q[0], q[1], q[2], p[1]) || plane.in_angle(q[0], q[1], q[2], p[2]) ||
           plane.in_angle(p[0], p[1], p[2], q[1]) || plane.in_angle(p[0], p[1], p[2], q[2]);
  if (shared == 0 && coplanar) return coplanar_meet(p, q, plane.a0, plane.a1);
  for (int k = shared; k < 3; ++k) p_side[size_t(k)] = orient3d(q[0], q[1], q[2], p[size_t(k)]);
  if (all_one_side(p_side, shared)) return false;
  if (shared == 1) {
    return segment_meets(p[1], p[2], p_side[1], p_side[2], q) ||
           segment_meets(q[1], q[2], q_side[1], q_side[2], p) ||
           points_into(q[0], q[1], q[2], p[1], p_side[1]) ||
           points_into(q[0], q[1], q[2], p[2], p_side[2]) ||
           points_into(p[0], p[1], p[2], q[1], q_side[1]) ||
           points_into(p[0], p[1], p[2], q[2], q_side[2]);
  }
  for (size_t k = 0; k < 3; ++k) {
    if (segment_meets(p[k], p[(k + 1) % 3], p_side[k], p_side[(k + 1) % 3], q)) return true;
    if (segment_meets(q[k], q[(k + 1) % 3], q_side[k], q_side[(k + 1) % 3], p)) return true;
  }
  return false;
}

namespace {

// A triangle of the search: a good triangle face, or one of a good quad's two (0,1,3), (2,3,1).
struct SearchTriangle {
  uint32_t face;
  std::array<uint32_t, 3> ids;  // welded vertices
};

std::vector<SearchTriangle> search_triangles(const ReportFaces& faces) {
  std::vector<SearchTriangle> out;
  const Mesh& m = *faces.mesh;
  auto add = [&](size_t f, int a, int b, int c) {
    const std::array<uint32_t, 3> ids{faces.corner(f, a), faces.corner(f, b), faces.corner(f, c)};
    // A zero-area half of a quad meets its partner along their shared diagonal only.
    int a0 = 0, a1 = 1;
    if (projected_orientation(m.vertex(ids[0]), m.vertex(ids[1]), m.vertex(ids[2]), a0, a1) == 0)
      return;
    out.push_back({uint32_t(f), ids});
  };
  for (size_t f = 0; f < faces.face_count(); ++f) {
    if (faces.kinds[f] != FaceKind::kGood) continue;
    if (faces.corner_count(f) == 3) {
      add(f, 0, 1, 2);
    } else {
      add(f, 0, 1, 3);
      add(f, 2, 3, 1);
    }
  }
  return out;
}

struct Boxes {
  std::vector<Vec3d> lo, hi;
};

// The Embree device and scene of the search triangles (float vertices: the mesh's own floats).
class TriangleBvh {
 public:
  TriangleBvh(const ReportFaces& faces, const std::vector<SearchTriangle>& triangles) {
    device_ = rtcNewDevice("verbose=0");
    if (!device_) throw Error(StatusCode::kInternal, "Embree: could not create a device");
    scene_ = rtcNewScene(device_);
    rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);
    RTCGeometry geometry = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
    const Mesh& m = *faces.mesh;
    auto* vertices = static_cast<float*>(
        rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                3 * sizeof(float), std::max<size_t>(m.vertex_count(), 1)));
    auto* indices = static_cast<uint32_t*>(
        rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                3 * sizeof(uint32_t), std::max<size_t>(triangles.size(), 1)));
    if (!vertices || !indices) {
      rtcReleaseGeometry(geometry);
      fail();
    }
    for (size_t i = 0; i < m.positions.size(); ++i)
      vertices[i] = std::isfinite(m.positions[i]) ? m.positions[i] : 0.0f;
    for (size_t t = 0; t < triangles.size(); ++t)
      for (size_t k = 0; k < 3; ++k) indices[3 * t + k] = triangles[t].ids[k];
    rtcCommitGeometry(geometry);
    rtcAttachGeometry(scene_, geometry);
    rtcReleaseGeometry(geometry);
    rtcCommitScene(scene_);
    if (rtcGetDeviceError(device_) != RTC_ERROR_NONE) fail();
  }
  ~TriangleBvh() {
    if (scene_) rtcReleaseScene(scene_);
    if (device_) rtcReleaseDevice(device_);
  }
  TriangleBvh(const TriangleBvh&) = delete;
  TriangleBvh& operator=(const TriangleBvh&) = delete;
  RTCScene scene() const { return scene_; }

 private:
  [[noreturn]] void fail() {
    // A throwing constructor runs no destructor: release here.
    const RTCError code = rtcGetDeviceError(device_);
    rtcReleaseScene(scene_);
    rtcReleaseDevice(device_);
    throw Error(
        code == RTC_ERROR_OUT_OF_MEMORY ? StatusCode::kResourceExhausted : StatusCode::kInternal,
        "Embree: could not build the BVH of the self-intersection search (error " +
            std::to_string(int(code)) + ")");
  }
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
};

// What one point query collects: the pairs (this triangle's face, a later face) that meet.
struct QueryState {
  const ReportFaces* faces;
  const std::vector<SearchTriangle>* triangles;
  const Boxes* boxes;
  uint32_t self;
  std::vector<std::pair<uint32_t, uint32_t>>* pairs;
  uint64_t tests = 0;
};

bool boxes_overlap(const Boxes& b, uint32_t i, uint32_t j) {
  for (int a = 0; a < 3; ++a)
    if (b.hi[i][a] < b.lo[j][a] || b.hi[j][a] < b.lo[i][a]) return false;
  return true;
}

std::array<Vec3d, 3> corners(const Mesh& m, const SearchTriangle& t) {
  return {m.vertex(t.ids[0]), m.vertex(t.ids[1]), m.vertex(t.ids[2])};
}

bool on_candidate(RTCPointQueryFunctionArguments* args) {
  auto* s = static_cast<QueryState*>(args->userPtr);
  const uint32_t other = args->primID;
  const std::vector<SearchTriangle>& tri = *s->triangles;
  // Each pair once, from its lower face; the triangles of one quad are one face.
  if (tri[other].face <= tri[s->self].face || !boxes_overlap(*s->boxes, s->self, other))
    return false;
  ++s->tests;
  const Mesh& m = *s->faces->mesh;
  if (triangles_meet_beyond_shared(tri[s->self].ids, corners(m, tri[s->self]), tri[other].ids,
                                   corners(m, tri[other])))
    s->pairs->emplace_back(tri[s->self].face, tri[other].face);
  return false;
}

Boxes triangle_boxes(const Mesh& m, const std::vector<SearchTriangle>& triangles) {
  Boxes b;
  b.lo.resize(triangles.size());
  b.hi.resize(triangles.size());
  for (size_t t = 0; t < triangles.size(); ++t) {
    Box3d box;
    for (uint32_t v : triangles[t].ids) box.extend(m.vertex(v));
    b.lo[t] = box.lo, b.hi[t] = box.hi;
  }
  return b;
}

// The query sphere around triangle t's box, grown past float rounding of its centre and radius:
// every box overlapping t's box meets it.
RTCPointQuery query_around(const Boxes& b, size_t t) {
  double radius = 0, magnitude = 0;
  RTCPointQuery q{};
  float* centre[3] = {&q.x, &q.y, &q.z};
  for (int a = 0; a < 3; ++a) {
    *centre[a] = float((b.lo[t][a] + b.hi[t][a]) / 2);
    const double half = std::max(b.hi[t][a] - *centre[a], *centre[a] - b.lo[t][a]);
    radius += half * half;
    magnitude = std::max({magnitude, std::fabs(b.lo[t][a]), std::fabs(b.hi[t][a])});
  }
  q.radius = float(std::sqrt(radius) * (1 + 1e-5) + magnitude * 1e-6 + 1e-30);
  q.time = 0;
  return q;
}

}  // namespace

void find_self_intersections(const ReportFaces& faces, const MeshReportOptions& options,
                             MeshReport& report) {
  const std::vector<SearchTriangle> triangles = search_triangles(faces);
  if (triangles.empty()) {
    report.faces_searched = faces.face_count();
    return;
  }
  const Boxes boxes = triangle_boxes(*faces.mesh, triangles);
  const TriangleBvh bvh(faces, triangles);
  using Pairs = std::vector<std::pair<uint32_t, uint32_t>>;
  tbb::enumerable_thread_specific<Pairs> found;
  size_t begin = 0;
  while (begin < triangles.size()) {
    // A chunk ends at a face boundary, so a quad's two triangles are searched together.
    size_t end = std::min(triangles.size(), begin + kFacesPerChunk);
    while (end < triangles.size() && triangles[end].face == triangles[end - 1].face) ++end;
    std::atomic<uint64_t> tests{0};
    tbb::parallel_for(tbb::blocked_range<size_t>(begin, end, 16),
                      [&](const tbb::blocked_range<size_t>& r) {
                        QueryState state{&faces, &triangles, &boxes, 0, &found.local()};
                        for (size_t t = r.begin(); t != r.end(); ++t) {
                          state.self = uint32_t(t);
                          RTCPointQuery q = query_around(boxes, t);
                          RTCPointQueryContext context;
                          rtcInitPointQueryContext(&context);
                          rtcPointQuery(bvh.scene(), &q, &context, on_candidate, &state);
                        }
                        tests += state.tests;
                      });
    Pairs chunk;
    for (Pairs& p : found) {
      chunk.insert(chunk.end(), p.begin(), p.end());
      p.clear();
    }
    std::sort(chunk.begin(), chunk.end());
    chunk.erase(std::unique(chunk.begin(), chunk.end()), chunk.end());
    for (const auto& [a, b] : chunk) {
      const Vec3d ca = faces.centroid(a), cb = faces.centroid(b);
      note_defect(report.self_intersections, options.max_examples, a, b,
                  {(ca.x + cb.x) / 2, (ca.y + cb.y) / 2, (ca.z + cb.z) / 2});
    }
    report.intersection_tests += tests.load();
    begin = end;
    if (options.cancel) options.cancel->check();
    if (report.intersection_tests > options.max_intersection_tests && begin < triangles.size()) {
      report.self_intersections_capped = true;
      report.faces_searched = triangles[begin].face;
      return;
    }
  }
  report.faces_searched = faces.face_count();
}

}  // namespace topovox::report_detail
