// The mesh as report_mesh sees it: faces on welded positions (vertices at the same position are
// one), each face classified, shared by the topology counts and the self-intersection search.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "topovox/geometry.h"
#include "topovox/mesh_report.h"

namespace topovox::report_detail {

constexpr uint32_t kNoVertex = 0xFFFFFFFF;

enum class FaceKind : uint8_t {
  kGood,
  kZeroArea,   // distinct positions, collinear: in the edge counts, not in the intersection search
  kRepeated,   // two corners at one position: left out
  kNonFinite,  // a corner with a non-finite coordinate: left out
};

struct ReportFaces {
  const Mesh* mesh = nullptr;
  // Per vertex: the lowest vertex index at the same position (kNoVertex if not finite).
  std::vector<uint32_t> weld;
  std::vector<FaceKind> kinds;  // per face: the triangles, then the quads
  uint64_t distinct_positions = 0;

  size_t face_count() const { return mesh->triangle_count() + mesh->quad_count(); }
  int corner_count(size_t f) const { return f < mesh->triangle_count() ? 3 : 4; }
  // The welded vertex of corner k of face f.
  uint32_t corner(size_t f, int k) const {
    const size_t t = mesh->triangle_count();
    return weld[f < t ? mesh->triangles[3 * f + size_t(k)] : mesh->quads[4 * (f - t) + size_t(k)]];
  }
  Vec3d centroid(size_t f) const;
  bool in_edge_topology(size_t f) const {
    return kinds[f] == FaceKind::kGood || kinds[f] == FaceKind::kZeroArea;
  }
};

// Welds the positions and classifies the faces (parallel; call inside the report's arena).
ReportFaces prepare_faces(const Mesh& mesh);

// Counts one defect and keeps it as an example while there are fewer than `max_examples`.
void note_defect(DefectCount& count, size_t max_examples, uint32_t a, uint32_t b,
                 const Vec3d& position);

// Fills report.self_intersections, self_intersections_capped, faces_searched and
// intersection_tests: an Embree BVH of the faces' triangle boxes finds the candidate pairs, an
// exact test confirms them (self_intersections.cpp).
void find_self_intersections(const ReportFaces& faces, const MeshReportOptions& options,
                             MeshReport& report);

// Whether two triangles on welded vertices meet other than in the vertices and edges they share:
// exact on the coordinates (both triangles of positive area, distinct corners). Exposed for tests
// of the predicate itself.
bool triangles_meet_beyond_shared(const std::array<uint32_t, 3>& ids1,
                                  const std::array<Vec3d, 3>& t1,
                                  const std::array<uint32_t, 3>& ids2,
                                  const std::array<Vec3d, 3>& t2);

}  // namespace topovox::report_detail
