// Shared internals of the two engines: lattice-space geometry, triangle binning into tiles, the
// dense per-tile bitmask, and the tie rule of the infinitesimal perturbation (paper section 3.2).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "topovox/scene.h"
#include "topovox/voxelize.h"

namespace topovox::detail {

// Every input mesh moved into lattice space (voxel (i,j,k) = [i,i+1]^3). `exact` holds the lattice
// coordinates in double, computed as Grid::lattice_from_world does (so verify sees the same
// geometry): every decision is made on them. `positions` rounds them to float for the BVH, which
// only finds hits; hits near a piece end are settled on `exact`. Quads stay quads for Embree.
// Analytic and user primitives stay in world space (they intersect world lines); `lo`/`hi` are
// their lattice bounds.
struct LatticeShape {
  const Primitive* prim;
  double lo[3], hi[3];
  // Spheres and ellipsoids: the lattice quadric (L - c)^T Q (L - c) = 1, which the projection
  // engine solves per line with a few multiplications instead of a call.
  bool quadric = false;
  double Q[9], c[3];
};

// The world quadric of an analytic sphere or ellipsoid (geometry/analytic.cpp).
bool analytic_quadric(const Primitive& p, double Q[9], double t[3]);

// A curve segment's centre line in lattice space: q[axis][k] t^k, t in [0, 1].
struct LatticeCurve {
  double q[3][4];
  double lo[3], hi[3];
};

// Geometry only the Embree engine intersects (in float, on Embree's own surfaces): subdivision
// surfaces and curve tubes, one primitive each, in lattice space.
struct LatticeEmbreeOnly {
  const SubdivisionMesh* subdivision = nullptr;  // or
  const Curves* curves = nullptr;
  std::vector<float> points;    // subdivision: xyz per vertex; curves: xyzr per control point
  std::vector<float> tangents;  // Hermite curves: xyzr per control point
  double lo[3], hi[3];
};

struct LatticeGeometry {
  std::vector<double> exact;         // xyz per vertex, lattice space
  std::vector<float> positions;      // the same, rounded to float (Embree's vertex buffer)
  double max_coordinate = 0;         // largest |lattice coordinate| of any vertex or shape bound
  std::vector<uint32_t> triangles;   // 3 per triangle
  std::vector<uint32_t> quads;       // 4 per quad
  std::vector<LatticeShape> shapes;  // primitive indices after the quads
  std::vector<LatticeCurve> curves;  // primitive indices after the shapes
  std::vector<LatticeEmbreeOnly> embree_only;  // primitive indices after the curves
  Vec3d origin;                                // world = origin + voxel_size * lattice
  double voxel_size = 1;
  size_t triangle_count() const { return triangles.size() / 3; }
  size_t quad_count() const { return quads.size() / 4; }
  size_t mesh_primitive_count() const { return triangle_count() + quad_count(); }
  size_t primitive_count() const {
    return mesh_primitive_count() + shapes.size() + curves.size() + embree_only.size();
  }
  bool is_mesh(uint32_t p) const { return p < mesh_primitive_count(); }
  bool is_shape(uint32_t p) const {
    return p >= mesh_primitive_count() && p < mesh_primitive_count() + shapes.size();
  }
  bool is_curve(uint32_t p) const {
    return p >= mesh_primitive_count() + shapes.size() &&
           p < mesh_primitive_count() + shapes.size() + curves.size();
  }
  bool is_embree_only(uint32_t p) const {
    return p >= mesh_primitive_count() + shapes.size() + curves.size();
  }
  const LatticeShape& shape(uint32_t p) const { return shapes[p - mesh_primitive_count()]; }
  const LatticeCurve& curve(uint32_t p) const {
    return curves[p - mesh_primitive_count() - shapes.size()];
  }
  Vec3d world(const double lattice[3]) const {
    return {origin.x + voxel_size * lattice[0], origin.y + voxel_size * lattice[1],
            origin.z + voxel_size * lattice[2]};
  }
  // The world box of lattice box [lo, hi].
  Box3d world_box(const double lo[3], const double hi[3]) const {
    Box3d b;
    b.extend(world(lo));
    b.extend(world(hi));
    return b;
  }
  // Primitive p: triangles first, then quads.
  std::array<double, 3> vertex(uint32_t v) const {
    return {exact[3 * v], exact[3 * v + 1], exact[3 * v + 2]};
  }
};

// A mesh where the scene puts it: its own coordinates, or through an instance's transform.
struct MeshPlacement {
  const Mesh* mesh;
  const Affine* transform = nullptr;  // null: the identity
};

// `curves` become centre lines (the 1D targets); `tubes` and `subdivision` go to embree_only.
LatticeGeometry to_lattice(const std::vector<MeshPlacement>& meshes,
                           const std::vector<const Primitive*>& shapes,
                           const std::vector<Curves>& curves, const std::vector<Curves>& tubes,
                           const std::vector<SubdivisionMesh>& subdivision, const Grid& grid);

// Closed lattice bounds of primitive p.
inline void primitive_bounds(const LatticeGeometry& g, uint32_t p, double lo[3], double hi[3]) {
  if (g.is_shape(p)) {
    const LatticeShape& s = g.shape(p);
    for (int a = 0; a < 3; ++a) lo[a] = s.lo[a], hi[a] = s.hi[a];
    return;
  }
  if (g.is_curve(p)) {
    const LatticeCurve& c = g.curve(p);
    for (int a = 0; a < 3; ++a) lo[a] = c.lo[a], hi[a] = c.hi[a];
    return;
  }
  if (g.is_embree_only(p)) {
    const LatticeEmbreeOnly& e =
        g.embree_only[p - g.mesh_primitive_count() - g.shapes.size() - g.curves.size()];
    for (int a = 0; a < 3; ++a) lo[a] = e.lo[a], hi[a] = e.hi[a];
    return;
  }
  const bool tri = p < g.triangle_count();
  const uint32_t* idx =
      tri ? &g.triangles[3 * size_t(p)] : &g.quads[4 * (size_t(p) - g.triangle_count())];
  const int n = tri ? 3 : 4;
  for (int a = 0; a < 3; ++a) lo[a] = hi[a] = g.exact[3 * size_t(idx[0]) + a];
  for (int c = 1; c < n; ++c)
    for (int a = 0; a < 3; ++a) {
      const double v = g.exact[3 * size_t(idx[c]) + a];
      lo[a] = v < lo[a] ? v : lo[a];
      hi[a] = v > hi[a] ? v : hi[a];
    }
}

// The triangles of primitive p as vertex indices: a triangle, or a quad's two triangles
// (0, 1, 3) and (2, 3, 1), the split Embree uses. Returns how many.
inline int primitive_triangles(const LatticeGeometry& g, uint32_t p, uint32_t tri[2][3]) {
  if (p < g.triangle_count()) {
    const uint32_t* t = &g.triangles[3 * size_t(p)];
    tri[0][0] = t[0], tri[0][1] = t[1], tri[0][2] = t[2];
    return 1;
  }
  const uint32_t* q = &g.quads[4 * (size_t(p) - g.triangle_count())];
  tri[0][0] = q[0], tri[0][1] = q[1], tri[0][2] = q[3];
  tri[1][0] = q[2], tri[1][1] = q[3], tri[1][2] = q[1];
  return 2;
}

struct TileJob {
  std::array<int32_t, 3> coord{};        // tile index
  std::array<int64_t, 3> origin{};       // first voxel of the tile
  std::array<int32_t, 3> size{};         // voxels of the tile inside the grid (<= tile_size)
  std::span<const uint32_t> primitives;  // primitives whose bounds meet the tile (+ epsilon)
};

// Primitives binned into the tiles their bounds meet, tiles in deterministic z-y-x order.
struct TileBins {
  std::vector<std::array<int32_t, 3>> tiles;
  std::vector<uint64_t> offsets;  // tiles.size() + 1 entries into prims
  std::vector<uint32_t> prims;
  size_t size() const { return tiles.size(); }
  TileJob job(size_t t, const Grid& grid, int tile_size) const;
};

// Margin by which primitive bounds are grown for binning and culling: a primitive that merely
// touches a tile boundary can still own a voxel inside it through the tie rule.
inline constexpr double kBinMargin = 1.0 / 64;

// Bins all primitives into tiles. Checks the binning's memory against `budget` before
// allocating it (Error kResourceExhausted).
TileBins bin_primitives(const LatticeGeometry& g, const Grid& grid, int tile_size, uint64_t budget);

// Dense occupancy of one tile in brick-major layout (brick masks exactly as in Brick).
class TileGrid {
 public:
  void reset(const TileJob& job);
  // Marks voxel (x,y,z) (global indices); ignored outside the tile.
  void mark(int64_t x, int64_t y, int64_t z) {
    size_t word;
    int bit;
    if (locate(x, y, z, word, bit)) masks_[word] |= uint64_t{1} << bit;
  }
  // ORs `bits` (bit x + 8y, as in Brick) into the layer z of the brick whose first voxel is
  // (x, y) (x and y multiples of 8, inside the tile, as z). Bits of voxels outside the tile must
  // be clear.
  void or_word(int64_t x, int64_t y, int64_t z, uint64_t bits) {
    size_t word;
    int bit;
    if (locate(x, y, z, word, bit)) masks_[word] |= bits;
  }
  // Whether voxel (x,y,z) is marked (false outside the tile).
  bool test(int64_t x, int64_t y, int64_t z) const {
    size_t word;
    int bit;
    return locate(x, y, z, word, bit) && ((masks_[word] >> bit) & 1);
  }
  // Moves the non-empty bricks out (sorted z-y-x) and leaves the grid empty.
  TileBricks extract();
  const std::array<int64_t, 3>& origin() const { return origin_; }
  const std::array<int32_t, 3>& size() const { return size_; }
  // ORs the voxelwise majority of a, b and c (reset with the same job as this grid) into this
  // grid and leaves a, b and c empty, as extract() would.
  void or_majority(TileGrid& a, TileGrid& b, TileGrid& c) {
    const size_t words = nb_[0] * nb_[1] * nb_[2] * 8;
    for (size_t i = 0; i < words; ++i) {
      const uint64_t x = a.masks_[i], y = b.masks_[i], z = c.masks_[i];
      masks_[i] |= (x & y) | (x & z) | (y & z);
      a.masks_[i] = b.masks_[i] = c.masks_[i] = 0;
    }
  }

 private:
  bool locate(int64_t x, int64_t y, int64_t z, size_t& word, int& bit) const {
    const int64_t lx = x - origin_[0], ly = y - origin_[1], lz = z - origin_[2];
    if (uint64_t(lx) >= uint64_t(size_[0]) || uint64_t(ly) >= uint64_t(size_[1]) ||
        uint64_t(lz) >= uint64_t(size_[2]))
      return false;
    const size_t brick = (size_t(lz >> 3) * nb_[1] + size_t(ly >> 3)) * nb_[0] + size_t(lx >> 3);
    word = brick * 8 + size_t(lz & 7);
    bit = int((lx & 7) + 8 * (ly & 7));
    return true;
  }

  std::array<int32_t, 3> coord_{};
  std::array<int64_t, 3> origin_{};
  std::array<int32_t, 3> size_{};
  std::array<size_t, 3> nb_{};
  std::vector<uint64_t> masks_;
};

// Calls f(x, y, z) for every voxel of the box [origin, origin + size) within the bounds of
// triangle tri (+ kBinMargin) whose closed box meets the triangle's plane (with a relative
// tolerance): a superset of the voxels the triangle passes through. A triangle of zero area
// gives every voxel of its bounds.
template <typename F>
void for_each_voxel_near_triangle(const LatticeGeometry& g, const uint32_t tri[3],
                                  const std::array<int64_t, 3>& origin,
                                  const std::array<int32_t, 3>& size, F&& f) {
  const auto a = g.vertex(tri[0]), b = g.vertex(tri[1]), c = g.vertex(tri[2]);
  int64_t l[3], h[3];
  for (int i = 0; i < 3; ++i) {
    const double lo = std::min({a[i], b[i], c[i]}), hi = std::max({a[i], b[i], c[i]});
    l[i] = std::max<int64_t>(origin[i], int64_t(std::floor(lo - kBinMargin)));
    h[i] = std::min<int64_t>(origin[i] + size[i] - 1, int64_t(std::floor(hi + kBinMargin)));
    if (l[i] > h[i]) return;
  }
  const double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  const double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                       e1[0] * e2[1] - e1[1] * e2[0]};
  const double d = -(n[0] * a[0] + n[1] * a[1] + n[2] * a[2]);
  const double r = 0.5 * (std::fabs(n[0]) + std::fabs(n[1]) + std::fabs(n[2]));
  for (int64_t z = l[2]; z <= h[2]; ++z)
    for (int64_t y = l[1]; y <= h[1]; ++y)
      for (int64_t x = l[0]; x <= h[0]; ++x) {
        const double dist =
            n[0] * (double(x) + 0.5) + n[1] * (double(y) + 0.5) + n[2] * (double(z) + 0.5) + d;
        if (r == 0 || std::fabs(dist) <= r * (1 + 1e-6) + 1e-9) f(x, y, z);
      }
}

// Calls f(x, y, z) for every voxel of the box [origin, origin + size) within the shape's bounds
// whose closed box the shape's surface may meet (Primitive::may_meet, tried on 8^3 bricks first).
template <typename F>
void for_each_voxel_near_shape(const LatticeGeometry& g, const LatticeShape& s,
                               const std::array<int64_t, 3>& origin,
                               const std::array<int32_t, 3>& size, F&& f) {
  int64_t l[3], h[3];
  for (int a = 0; a < 3; ++a) {
    l[a] = std::max<int64_t>(origin[a], int64_t(std::floor(s.lo[a])));
    h[a] = std::min<int64_t>(origin[a] + size[a] - 1, int64_t(std::floor(s.hi[a])));
    if (l[a] > h[a]) return;
  }
  auto meets = [&](int64_t x, int64_t y, int64_t z, int64_t n) {
    const double lo[3] = {double(x), double(y), double(z)};
    const double hi[3] = {double(x + n), double(y + n), double(z + n)};
    return s.prim->may_meet(g.world_box(lo, hi));
  };
  for (int64_t bz = l[2] & ~int64_t{7}; bz <= h[2]; bz += 8)
    for (int64_t by = l[1] & ~int64_t{7}; by <= h[1]; by += 8)
      for (int64_t bx = l[0] & ~int64_t{7}; bx <= h[0]; bx += 8) {
        if (!meets(bx, by, bz, 8)) continue;
        for (int64_t z = std::max(bz, l[2]); z <= std::min(bz + 7, h[2]); ++z)
          for (int64_t y = std::max(by, l[1]); y <= std::min(by + 7, h[1]); ++y)
            for (int64_t x = std::max(bx, l[0]); x <= std::min(bx + 7, h[0]); ++x)
              if (meets(x, y, z, 1)) f(x, y, z);
      }
}

// --- Solids -------------------------------------------------------------------------------------
// The center target needs tiles that no primitive touches (the inside of a big solid) and, for
// every tile, the crossings below it on its lines. Both come from primitives binned into columns
// of tiles along an axis w: a column is a pair of tile coordinates (a, b) on the other two axes
// (a < b), and holds every primitive whose bounds (+ kBinMargin) meet it, at any w, even outside
// the grid along w.
struct ColumnBins {
  int w = 2, a = 0, b = 1;
  std::vector<std::array<int32_t, 2>> columns;  // (tile a, tile b), sorted by b, then a
  std::vector<int32_t> first, last;  // tile range along w spanned by the column's primitives
  std::vector<uint64_t> offsets;     // columns.size() + 1 entries into prims
  std::vector<uint32_t> prims;       // ascending within a column
  // Index of column (ta, tb), or -1 when no primitive meets it.
  int64_t find(int32_t ta, int32_t tb) const;
};

// The tiles of a solid pass: along z only, or (vote) along all three axes. A tile belongs to the
// pass iff it lies between the first and last tile of some column that contains it. Tiles are
// produced one layer (tile z) at a time, never as a dense list of the grid's tiles.
class SolidTiles {
 public:
  // Checks the binning's memory against `budget` (Error kResourceExhausted).
  SolidTiles(const LatticeGeometry& g, const Grid& grid, int tile_size, bool vote, uint64_t budget);
  int32_t layers() const { return layers_; }
  // Appends the pass's tiles of layer z, sorted by y, then x, without duplicates.
  void layer(int32_t z, std::vector<std::array<int32_t, 3>>& out) const;
  const ColumnBins& axis(int w) const { return axes_[size_t(w)]; }
  bool vote() const { return vote_; }
  uint64_t bytes() const;

 private:
  std::array<ColumnBins, 3> axes_;
  bool vote_;
  int32_t layers_;
};

// --- Ties ---------------------------------------------------------------------------------
// The input is shifted by d = (e, e^2, e^3). A hit of a ray o + t*dir on a surface with normal n
// moves by (n.d)/(n.dir): it belongs to the later of two consecutive pieces iff
// s(n) * (n.dir) > 0, where s(n) is the sign of the first nonzero component of n. The engines
// decide ties with the exact predicates of lattice_lines.h.

// floor() of a lattice coordinate as an integer (one roundsd with SSE4.1, see TOPOVOX_ARCH).
inline int64_t fast_floor(double w) {
  return int64_t(std::floor(w));
}

// Distance from a piece end within which a double-precision coordinate is settled by the exact
// predicates instead of by floor(): far above double rounding, far below any real feature.
inline double tie_tolerance(double magnitude) {
  return 1e-11 * (1.0 + std::fabs(magnitude));
}

// Piece indices first..last (inclusive) a hit belongs to; empty when first > last.
struct PieceRange {
  int64_t first, last;
  bool empty() const { return first > last; }
};

inline PieceRange merge(const PieceRange& x, const PieceRange& y) {
  if (x.empty()) return y;
  if (y.empty()) return x;
  return {std::min(x.first, y.first), std::max(x.last, y.last)};
}

// --- Engines ------------------------------------------------------------------------------------

struct TileCounters {
  uint64_t rays = 0;
  uint64_t hits = 0;
};

// One engine instance per voxelize call; process() is called concurrently for distinct tiles.
class TileEngine {
 public:
  virtual ~TileEngine() = default;
  virtual void process(const TileJob& job, TileGrid& out, TileCounters& counters,
                       const CancelToken* cancel) const = 0;
};

std::unique_ptr<TileEngine> make_embree_engine(const LatticeGeometry& g, Target target,
                                               uint64_t foam_seed, RayMode rays,
                                               uint64_t memory_budget);
// The paper's single projection for crosshair on triangles
// (engines/projection/crosshair_engine.cpp).
std::unique_ptr<TileEngine> make_crosshair_projection_engine(const LatticeGeometry& g);
// Projection along each line family of any segment target, and foam, on triangles and quads
// (engines/projection/family_engine.cpp).
std::unique_ptr<TileEngine> make_family_projection_engine(const LatticeGeometry& g, Target target,
                                                          uint64_t foam_seed);
// The cover target: exact closed triangle/box overlap for every candidate voxel of each primitive.
std::unique_ptr<TileEngine> make_cover_engine(const LatticeGeometry& g);
// The center target (voxel centres inside by non-zero winding) for the tile; marks `out`, which
// may already hold a surface target's voxels (--fill: union). `tiles` must outlive the engine.
// The 1D targets (sheets, faces) on curves: their crossings with the lattice planes.
std::unique_ptr<TileEngine> make_sheet_engine(const LatticeGeometry& g, Target target);
std::unique_ptr<TileEngine> make_center_engine(const LatticeGeometry& g, const SolidTiles& tiles);

}  // namespace topovox::detail
