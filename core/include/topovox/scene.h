// A scene: meshes, analytic primitives known in closed form, and primitives a library user
// defines (the extension point), voxelized together with every target.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "topovox/attributes.h"
#include "topovox/geometry.h"
#include "topovox/status.h"

namespace topovox {

// world = M * local + t, with M the 3x3 block of `m` (row-major 3x4: m[4 r + c], t = column 3).
struct Affine {
  std::array<double, 12> m{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
  Vec3d apply(const Vec3d& p) const;         // M p + t
  Vec3d apply_linear(const Vec3d& v) const;  // M v
  static Affine translation(const Vec3d& t);
  static Affine scaling(const Vec3d& s);
  Affine then(const Affine& next) const;  // next after this
};

// Receives the crossings of a line with a primitive's surface.
class LineHits {
 public:
  virtual ~LineHits() = default;
  // A crossing at parameter t with the surface's normal there (any length, pointing out of the
  // solid for closed surfaces; the tie rule and the center target's winding use its direction).
  virtual void hit(double t, const Vec3d& normal) = 0;
};

// The extension point: any surface that can report every crossing of a line. topovox casts each
// target's lattice lines (or foam's segments) against it, in world space, from many threads at
// once (intersect and may_meet must be thread-safe and must not throw). A crossing exactly at a
// tangent point is a double root: report it twice or not at all, so that the winding stays
// right.
class Primitive {
 public:
  virtual ~Primitive() = default;
  // Closed world-space bounds of the surface (finite).
  virtual Box3d bounds() const = 0;
  // Every crossing of the line o + t d (world space, d not normalized) with t in [tmin, tmax].
  virtual void intersect(const Vec3d& o, const Vec3d& d, double tmin, double tmax,
                         LineHits& hits) const = 0;
  // Conservative: false only if the surface surely misses the closed box (used to skip tiles and
  // foam's candidate voxels; the default never skips).
  virtual bool may_meet(const Box3d& box) const;
  // Closed surfaces only take part in the center target and --fill.
  virtual bool closed() const { return true; }
};

// Analytic primitives, defined in a local frame and placed by `transform` (any invertible
// affine map: ellipsoids, sheared cylinders). Parameters in local units:
//   sphere    radius a, centred at the origin
//   ellipsoid semi-axes a, b, c along x, y, z
//   box       half extents a, b, c, centred at the origin
//   cylinder  radius a, axis z from -b to +b, capped
//   cone      base radius a at z = -b, apex at z = +b, capped at the base
//   capsule   radius a around the segment z in [-b, b]
//   torus     ring radius a in the xy plane, tube radius b (b < a)
//   disc      radius a in the xy plane (a surface with no inside: center and fill skip it)
struct Analytic {
  enum class Kind { kSphere, kEllipsoid, kBox, kCylinder, kCone, kCapsule, kTorus, kDisc };
  Kind kind = Kind::kSphere;
  double a = 1, b = 1, c = 1;
  Affine transform;
  std::string name;       // for messages
  uint32_t material = 0;  // index into Scene::materials
};

std::string_view analytic_kind_name(Analytic::Kind kind);
std::optional<Analytic::Kind> parse_analytic_kind(std::string_view name);

// The validation gate for analytic primitives: finite positive parameters (b < a for the torus),
// a finite invertible transform. The message names the primitive and the field.
Status validate(const Analytic& analytic);

// The closed-form intersector of a validated analytic primitive.
std::shared_ptr<const Primitive> make_primitive(const Analytic& analytic);

// Curves (Embree's bases), voxelized as their centre lines with the 1D targets (sheets, faces):
// each segment is a cubic (linear: a line) in its parameter t in [0, 1], and its crossings with
// the lattice planes are the polynomial's roots, found to full double precision (no flattening).
// Consecutive segments that share an end point give one connected curve.
struct Curves {
  enum class Basis { kLinear, kBezier, kBSpline, kCatmullRom, kHermite };
  // As surfaces: round tubes, or flat ribbons of width 2 * radius facing `normals` (Embree's
  // normal-oriented curves; Bezier, B-spline and Catmull-Rom). Both are their centre line in 1D.
  enum class Shape { kRound, kRibbon };
  Basis basis = Basis::kBezier;
  Shape shape = Shape::kRound;
  // x, y, z, radius per control point (world units; the radius is kept for tubes and reported,
  // the centre line ignores it).
  std::vector<float> points;
  // Hermite only: the derivative (x, y, z, radius) at each control point.
  std::vector<float> tangents;
  // Ribbons only: the strip's normal (x, y, z) at each control point.
  std::vector<float> normals;
  // The first control point of each segment: linear and Hermite segments use points i, i+1;
  // Bezier, B-spline and Catmull-Rom use i..i+3 (Bezier chains share ends: 0, 3, 6, ...).
  std::vector<uint32_t> segments;
  std::string name;
  Dimension dimension = Dimension::kAuto;
  uint32_t material = 0;      // index into Scene::materials
  std::vector<float> colors;  // optional: linear RGBA per control point (interpolated along t)
  size_t point_count() const { return points.size() / 4; }
};

std::string_view curve_basis_name(Curves::Basis basis);
std::optional<Curves::Basis> parse_curve_basis(std::string_view name);
// Control points per segment: 2 (linear, Hermite) or 4.
int points_per_segment(Curves::Basis basis);

// The validation gate for curves: whole points, finite coordinates, radii >= 0, tangents for
// Hermite, every segment's control points in range; the message names the curves and field.
Status validate(const Curves& curves);

// A Catmull-Clark subdivision surface (Embree SUBDIVISION): the limit surface of the control
// mesh, with edge and vertex creases (weight infinity: sharp) and a boundary rule. Voxelized by
// the Embree engine on Embree's tessellation of the limit surface, `level_per_voxel` segments per
// voxel of control-edge length (1: the tessellation error is well under a voxel; at most 16).
struct SubdivisionMesh {
  enum class Boundary { kNone, kSmooth, kPinCorners, kPinBoundary, kPinAll };
  std::vector<float> positions;              // 3 per vertex, world units
  std::vector<uint32_t> face_sizes;          // vertices per face (3 or more)
  std::vector<uint32_t> indices;             // the faces' vertices, face after face
  std::vector<uint32_t> crease_edges;        // 2 vertex indices per creased edge
  std::vector<float> crease_weights;         // 1 per creased edge, >= 0
  std::vector<uint32_t> crease_vertices;     // creased (corner) vertices
  std::vector<float> vertex_crease_weights;  // 1 per creased vertex, >= 0
  Boundary boundary = Boundary::kSmooth;
  float level_per_voxel = 1;
  std::string name;
  uint32_t material = 0;  // index into Scene::materials
  size_t vertex_count() const { return positions.size() / 3; }
};

// The validation gate for subdivision meshes (sizes, finite coordinates, indices in range,
// weights >= 0, level in (0, 16]); the message names the mesh and the field.
Status validate(const SubdivisionMesh& mesh);

// One more placement of a prototype mesh (Scene::prototypes) by an affine map: instancing
// without copying the mesh (the engines transform its vertices straight into lattice space).
struct Instance {
  uint32_t prototype = 0;
  Affine transform;
  // Overrides the prototype's materials (every primitive of this placement), if set.
  std::optional<uint32_t> material;
};

struct Scene {
  std::vector<Mesh> meshes;
  std::vector<Mesh> prototypes;  // meshes voxelized only where instances place them
  std::vector<Instance> instances;
  std::vector<Analytic> analytic;
  std::vector<std::shared_ptr<const Primitive>> primitives;  // user primitives
  // With the 1D targets (sheets, faces): centre lines. With the surface targets: tubes of the
  // control points' radii (Embree round curves, Embree engine).
  std::vector<Curves> curves;
  std::vector<SubdivisionMesh> subdivision;
  // What the material indices of the geometry name (attributes.h). Empty: every index must be 0
  // and means the default material (label 0, white, untextured).
  std::vector<Material> materials;
  std::vector<uint32_t> primitive_materials;  // empty, or one per user primitive
  bool empty() const {
    return meshes.empty() && instances.empty() && analytic.empty() && primitives.empty() &&
           curves.empty() && subdivision.empty();
  }
};

// The scene's geometry order, which the geometry attribute (attributes.h) and messages use: the
// meshes, then the instances, the analytic primitives, the user primitives, the curves and the
// subdivision meshes, each in its vector's order. geometry_index(scene, kind, i) is the index of
// the i-th geometry of that kind.
enum class GeometryKind { kMesh, kInstance, kAnalytic, kUserPrimitive, kCurves, kSubdivision };
uint32_t geometry_index(const Scene& scene, GeometryKind kind, size_t i);

// The scene's meshes with every instance expanded into a transformed copy (for tools and checks
// that take plain meshes, such as check_separation).
std::vector<Mesh> scene_meshes(const Scene& scene);

// Validates every mesh and analytic primitive (and that the scene is not empty).
Status validate(const Scene& scene, uint64_t max_primitives = uint64_t{1} << 32);

// Bounds of everything in a validated scene.
Box3d scene_bounds(const Scene& scene);

}  // namespace topovox
