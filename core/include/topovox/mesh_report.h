// Why a mesh does or does not bound a solid: the defects (holes, non-manifold and flipped edges,
// degenerate and duplicate faces, self-intersections) that decide whether the z-winding solid
// (`center`, `--fill`) is exact, found by report_mesh and shown by `topovox inspect`.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "topovox/geometry.h"
#include "topovox/scene.h"
#include "topovox/voxelize.h"

namespace topovox {

// One instance of a defect. What `a` and `b` name depends on the count (see MeshReport): two
// faces (primitive indices: the triangles, then the quads, as in Mesh::face_materials), or the two
// vertices of an edge (vertex indices of the mesh, the lowest index among vertices at the same
// position). `position` is a point of the defect in world units (a face's centroid, an edge's
// midpoint, for two faces the midpoint of their centroids).
struct DefectExample {
  uint32_t a = 0, b = 0;
  Vec3d position;
};

struct DefectCount {
  uint64_t count = 0;
  // The first MeshReportOptions::max_examples in a fixed order (by a, then b), the same for any
  // thread count.
  std::vector<DefectExample> examples;
};

// Topology is that of *positions*: vertices at exactly the same position are one vertex (so a
// triangle soup of a closed mesh is closed, as the z-winding sees it), and an edge is a pair of
// such positions. A quad's edges are its four sides.
struct MeshReport {
  std::string name;
  uint64_t vertices = 0, distinct_positions = 0, triangles = 0, quads = 0;
  // a = b = the face. Faces with a non-finite coordinate (only if the mesh got past no validation
  // gate; files with NaN are refused on import) and faces with two corners at the same position are
  // left out of every other count; zero-area faces with distinct corners (slivers) take part in the
  // edge counts, not in the self-intersection search.
  DefectCount non_finite_faces;
  DefectCount degenerate_faces;  // zero area: corners at one position, or collinear (exact test)
  DefectCount duplicate_faces;   // a = an earlier face on the same three or four positions, b = it
  DefectCount boundary_edges;    // edges of one face
  DefectCount non_manifold_edges;  // edges of three or more faces
  DefectCount inconsistent_edges;  // edges of two faces that traverse them in the same direction
  // Edges traversed more often one way than the other: boundary edges, inconsistent edges and the
  // odd non-manifold ones. None: the faces form a cycle, so the winding number of every point off
  // the surface is well defined and the z-winding solid is exact.
  uint64_t unbalanced_edges = 0;
  uint64_t shells = 0;                 // connected components of faces through shared positions
  uint64_t closed_shells = 0;          // shells whose every edge has exactly two faces
  bool closed = false;                 // no boundary and no non-manifold edge
  bool consistently_oriented = false;  // no inconsistent edge
  bool winding_exact = false;          // unbalanced_edges == 0 and no non-finite face
  // Pairs of faces (a < b) whose closed triangles meet other than in the positions and edges they
  // share (decided exactly on the float coordinates; the two triangles of one quad are one face).
  DefectCount self_intersections;
  // The search stops after the chunk of faces at which the exact tests pass
  // max_intersection_tests; then only faces [0, faces_searched) were searched as the first face
  // of a pair and the count is a lower bound.
  bool self_intersections_capped = false;
  uint64_t faces_searched = 0;
  uint64_t intersection_tests = 0;  // candidate pairs (overlapping bounding boxes) tested exactly
};

struct MeshReportOptions {
  int threads = 0;          // 0: all hardware threads
  size_t max_examples = 5;  // per count
  // Exact triangle-pair tests the self-intersection search may make (a mesh whose triangles'
  // boxes overlap massively, such as a soup of long slivers, would otherwise take quadratic time).
  uint64_t max_intersection_tests = uint64_t{1} << 27;
  // Bytes the call may hold (sorted edges, the BVH of triangle boxes: ~250 bytes per face plus
  // ~16 per vertex); more -> Error(kResourceExhausted) before allocating.
  uint64_t memory_budget = uint64_t{8} << 30;
  const CancelToken* cancel = nullptr;  // checked per chunk of faces
};

// Reports on `mesh`. Untrusted input: the mesh passes validate(Mesh) except that non-finite
// coordinates are counted (non_finite_faces), not refused; anything else invalid ->
// Error(kInvalidArgument) naming the field. Runs on its own oneTBB arena of options.threads
// threads; the report is the same for every thread count. Thread-safe (no shared state).
// Throws Error: kInvalidArgument, kResourceExhausted (budget), kCancelled, kDeadlineExceeded.
MeshReport report_mesh(const Mesh& mesh, const MeshReportOptions& options = {});

// What report_mesh accepts: validate(Mesh), except that non-finite coordinates pass (the report
// counts the faces that use them). Readers that feed a report use it in place of validate().
Status validate_for_report(const Mesh& mesh);

struct SceneMeshesReport {
  // One per mesh, then one per instance (the prototype placed by its transform, as the voxelizer
  // places it, named "name#instance"). Meshes of different entries are not checked against each
  // other: overlapping shells are fine for the winding solid.
  std::vector<MeshReport> meshes;
  // Analytic and user primitives, curves and subdivision surfaces: not meshes, not reported.
  uint64_t other_geometries = 0;
};

// Reports on every mesh of a scene (validate(Scene) first, non-finite mesh coordinates allowed as
// report_mesh allows them: kInvalidArgument naming the field).
SceneMeshesReport report_scene(const Scene& scene, const MeshReportOptions& options = {});

// One line saying what the report means for a solid voxelization, e.g. "closed and consistently
// oriented: the z-winding solid (center, --fill) is exact".
std::string solid_advice(const MeshReport& report);

}  // namespace topovox
