// The interior rule of the attribute pass: a voxel no surface is near takes the attributes of the
// first crossing below its centre (along -z) of a geometry that contains it (its own winding there
// non-zero; under the generalized rule its own generalized winding at least 1/2, else the first
// such crossing above).
#include <algorithm>
#include <cmath>
#include <limits>
#include <span>
#include <tuple>
#include <utility>

#include "attributes/tile_attributes.h"
#include "exact/lattice_lines.h"

namespace topovox::detail {

namespace {

// A crossing of a z line of the tile: its height, the geometry and primitive, the winding change
// (+1 entering along +z) and, for meshes, the point on the triangle.
struct ZCrossing {
  uint32_t line;
  double z;
  uint32_t geometry, primitive;
  int32_t sign;
  uint32_t p;
  int sub;  // which triangle of a quad; -1: a shape
  std::array<double, 3> weights;
};

using V3 = std::array<double, 3>;

// The crossing of the z line through (x, y) with triangle (A, B, C), if the line meets it (exact,
// the perturbation deciding edges, so each geometry's winding is right at shared edges).
bool z_crossing(const V3& A, const V3& B, const V3& C, double x, double y, ZCrossing& out) {
  const double X[3] = {x, y, 0}, D[3] = {0, 0, 1};
  if (!perturbed_line_meets_triangle(X, D, A.data(), B.data(), C.data())) return false;
  // Barycentric weights in the xy projection, then the height on the plane.
  const double area = (B[0] - A[0]) * (C[1] - A[1]) - (B[1] - A[1]) * (C[0] - A[0]);
  if (area == 0) return false;
  const double wb = ((x - A[0]) * (C[1] - A[1]) - (y - A[1]) * (C[0] - A[0])) / area;
  const double wc = ((B[0] - A[0]) * (y - A[1]) - (B[1] - A[1]) * (x - A[0])) / area;
  out.weights = {1 - wb - wc, wb, wc};
  out.z = out.weights[0] * A[2] + wb * B[2] + wc * C[2];
  // Entering a solid along +z crosses a face whose normal points to -z: +1.
  out.sign = area > 0 ? -1 : 1;
  return true;
}

// Every crossing below `top` of the lines marked in `wanted` (local x + NX y) with the column's
// primitives.
void column_crossings(const PassSources& src, const ColumnBins& bins, int64_t column,
                      const TileJob& tile, const std::vector<char>& wanted, double top,
                      std::vector<ZCrossing>& out) {
  const LatticeGeometry& g = src.lattice();
  const int64_t X0 = tile.origin[0], Y0 = tile.origin[1], NX = tile.size[0], NY = tile.size[1];
  for (uint64_t i = bins.offsets[size_t(column)]; i < bins.offsets[size_t(column) + 1]; ++i) {
    const uint32_t p = bins.prims[i];
    double lo[3], hi[3];
    primitive_bounds(g, p, lo, hi);
    if (lo[2] > top) continue;
    const int64_t x0 = std::max<int64_t>(X0, int64_t(std::ceil(lo[0] - 0.5 - 1e-9)));
    const int64_t x1 = std::min<int64_t>(X0 + NX - 1, int64_t(std::floor(hi[0] - 0.5 + 1e-9)));
    const int64_t y0 = std::max<int64_t>(Y0, int64_t(std::ceil(lo[1] - 0.5 - 1e-9)));
    const int64_t y1 = std::min<int64_t>(Y0 + NY - 1, int64_t(std::floor(hi[1] - 0.5 + 1e-9)));
    const bool mesh = g.is_mesh(p);
    if (!mesh && !(g.kind_of(p) == PrimitiveKind::kShape && g.shape(p).prim->closed())) continue;
    const uint32_t geometry = src.geometry(p), primitive = src.primitive(p);
    uint32_t tri[2][3];
    const int ntri = mesh ? primitive_triangles(g, p, tri) : 0;
    for (int64_t y = y0; y <= y1; ++y)
      for (int64_t x = x0; x <= x1; ++x) {
        const uint32_t line = uint32_t((y - Y0) * NX + (x - X0));
        if (!wanted[line]) continue;
        ZCrossing c{line, 0, geometry, primitive, 0, p, -1, {}};
        if (mesh) {
          for (int k = 0; k < ntri; ++k) {
            c.sub = k;
            if (z_crossing(g.vertex(tri[k][0]), g.vertex(tri[k][1]), g.vertex(tri[k][2]),
                           double(x) + 0.5, double(y) + 0.5, c) &&
                c.z < top)
              out.push_back(c);
          }
          continue;
        }
        struct Hits final : LineHits {
          ZCrossing c;
          double top;
          std::vector<ZCrossing>* out;
          void hit(double t, const Vec3d& n) override {
            if (!(t < top)) return;
            c.z = t;
            c.sign = n.z < 0 ? 1 : -1;
            out->push_back(c);
          }
        } hits;
        hits.c = c, hits.top = top, hits.out = &out;
        const double X[3] = {double(x) + 0.5, double(y) + 0.5, 0};
        g.shape(p).prim->intersect(g.world(X), {0, 0, g.voxel_size}, lo[2] - 1,
                                   std::min(top, hi[2] + 1), hits);
      }
  }
}

// Per geometry met so far on a line: its winding from below and its last crossing.
struct Shell {
  uint32_t geometry;
  int64_t winding;
  const ZCrossing* last;
};

// Whether crossing x is nearer below the centre than `named` (higher; at equal heights the lower
// geometry, then primitive).
bool nearer_below(const ZCrossing& x, const ZCrossing* named) {
  return !named || x.z > named->z ||
         (x.z == named->z &&
          std::tie(x.geometry, x.primitive) < std::tie(named->geometry, named->primitive));
}

// The crossing that names the voxel at lattice centre q. The winding rule (no `windings`): the
// nearest below of a geometry whose winding from below is non-zero. The generalized rule: the
// containing geometries (|own w| >= 1/2) are those met below (`shells`) and those met only above
// (in `above`, the line's crossings above q by height) that contain q. The -z line finds the
// innermost of them unless it leaves one of them through a hole (a containing geometry with no
// winding from below): then the +z line decides, the nearest crossing above of a containing
// geometry; else (or with no such crossing above) the nearest below of a containing geometry.
// Null: none. `scratch` is reused between voxels.
const ZCrossing* naming_crossing(const std::vector<Shell>& shells, const GeometryWindings* windings,
                                 const double q[3], std::span<const ZCrossing> above,
                                 std::vector<std::pair<uint32_t, bool>>& scratch) {
  const ZCrossing* below = nullptr;
  if (!windings) {
    for (const Shell& s : shells)
      if (s.winding != 0 && nearer_below(*s.last, below)) below = s.last;
    return below;
  }
  // scratch: each geometry on the line once, and whether it contains q.
  scratch.clear();
  bool leaves_through_a_hole = false;
  for (const Shell& s : shells) {
    const bool in = windings->contains(s.geometry, q, s.winding);
    scratch.push_back({s.geometry, in});
    if (!in) continue;
    if (s.winding == 0) leaves_through_a_hole = true;
    if (nearer_below(*s.last, below)) below = s.last;
  }
  auto contains = [&](uint32_t geometry) {
    for (const auto& [g, in] : scratch)
      if (g == geometry) return in;
    const bool in = windings->contains(geometry, q, 0);  // met above only: no winding from below
    scratch.push_back({geometry, in});
    leaves_through_a_hole = leaves_through_a_hole || in;
    return in;
  };
  for (const ZCrossing& x : above) contains(x.geometry);
  if (leaves_through_a_hole)
    for (const ZCrossing& x : above)  // by height, then geometry, then primitive
      if (contains(x.geometry)) return &x;
  return below;
}

}  // namespace

void interior_attributes(const PassSources& src, const SolidTiles& solid,
                         const GeometryWindings* windings, const TileJob& tile,
                         std::span<InteriorVoxel> voxels, std::vector<VoxelAttributes>& out) {
  const ColumnBins& bins = solid.axis(2);
  const int64_t column = bins.find(tile.coord[0], tile.coord[1]);
  if (column < 0) return;
  const int64_t X0 = tile.origin[0], Y0 = tile.origin[1], NX = tile.size[0];
  auto line_of = [&](const InteriorVoxel& v) { return uint32_t((v.y - Y0) * NX + (v.x - X0)); };
  std::vector<char> wanted(size_t(tile.size[0]) * size_t(tile.size[1]), 0);
  double top = 0;
  for (const InteriorVoxel& v : voxels) {
    wanted[line_of(v)] = 1;
    top = std::max(top, double(v.z) + 0.5);
  }
  // The generalized rule may name a crossing above the centre: every crossing of the line.
  if (windings) top = std::numeric_limits<double>::infinity();
  std::vector<ZCrossing> crossings;
  column_crossings(src, bins, column, tile, wanted, top, crossings);
  std::sort(crossings.begin(), crossings.end(), [](const ZCrossing& a, const ZCrossing& b) {
    return std::tie(a.line, a.z, a.geometry, a.primitive) <
           std::tie(b.line, b.z, b.geometry, b.primitive);
  });
  std::sort(voxels.begin(), voxels.end(), [&](const InteriorVoxel& a, const InteriorVoxel& b) {
    return std::make_pair(line_of(a), a.z) < std::make_pair(line_of(b), b.z);
  });
  std::vector<Shell> shells;
  std::vector<std::pair<uint32_t, bool>> scratch;
  size_t c = 0;
  for (size_t i = 0; i < voxels.size();) {
    const uint32_t line = line_of(voxels[i]);
    while (c < crossings.size() && crossings[c].line < line) ++c;
    size_t line_end = c;
    while (line_end < crossings.size() && crossings[line_end].line == line) ++line_end;
    shells.clear();
    for (; i < voxels.size() && line_of(voxels[i]) == line; ++i) {
      const double centre = double(voxels[i].z) + 0.5;
      for (; c < line_end && crossings[c].z < centre; ++c) {
        const ZCrossing& x = crossings[c];
        auto it = std::find_if(shells.begin(), shells.end(),
                               [&](const Shell& s) { return s.geometry == x.geometry; });
        if (it == shells.end()) it = shells.insert(shells.end(), {x.geometry, 0, nullptr});
        it->winding += x.sign;
        if (!it->last || x.z > it->last->z) it->last = &x;  // equal heights: the lower primitive
      }
      const double q[3] = {double(voxels[i].x) + 0.5, double(voxels[i].y) + 0.5, centre};
      const ZCrossing* named =
          naming_crossing(shells, windings, q,
                          std::span<const ZCrossing>(crossings.data() + c, line_end - c), scratch);
      if (!named) continue;
      VoxelAttributes& v = out[voxels[i].slot];
      const double none[3] = {0, 0, 0};
      v = named->sub >= 0 ? src.at_mesh_point({named->p, named->sub, named->weights})
                          : src.at_shape(named->p, none);
      v.normal = {0, 0, 0};
    }
  }
}

}  // namespace topovox::detail
