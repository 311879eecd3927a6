// The attribute pass over one tile: candidate primitives gathered once per tile, the nearest
// triangle of every set voxel by the brick sweep (triangle_sweep.h), then per voxel the other
// candidates (analytic primitives, curves) and the interior rule for the rest.
#include "attributes/tile_attributes.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstring>
#include <tuple>

#include "attributes/gather.h"
#include "attributes/triangle_sweep.h"

namespace topovox::detail {

namespace {

using V3 = Vec3;
constexpr double kRadius = kNearRadius;
constexpr double kSlack = kNearSlack;

// Any other candidate: an analytic or user primitive, a curve segment, Embree-only geometry.
struct OtherCandidate {
  PrimitiveKind kind;
  double lo[3], hi[3];
  uint32_t geometry, primitive, p;
  uint16_t pass;
  size_t samples_begin = 0, samples_end = 0;  // curves: sampled centre-line points (t, xyz)
};

// The best source found so far for one voxel: ordered by squared distance, then geometry, then
// primitive.
struct Best {
  double d2 = kRadius * kRadius;
  uint32_t geometry = kNoIndex, primitive = kNoIndex;
  bool found = false;
  // What gives the attributes.
  const TriangleCandidate* triangle = nullptr;
  const OtherCandidate* other = nullptr;
  double normal[3] = {0, 0, 0};
  double t = 0;

  bool improves(double d2_new, uint32_t g, uint32_t p) const {
    if (!(d2_new <= kRadius * kRadius)) return false;
    if (!found) return true;
    return std::tie(d2_new, g, p) < std::tie(d2, geometry, primitive);
  }
  double limit() const { return d2 + kSlack; }
};

double box_distance2(const V3& c, const double lo[3], const double hi[3]) {
  double d = 0;
  for (size_t k = 0; k < 3; ++k) {
    const double e = std::max({0.0, lo[k] - c[k], c[k] - hi[k]});
    d += e * e;
  }
  return d;
}

// The full record of a voxel's nearest triangle (`candidate`, at squared distance d2).
void take_triangle(uint32_t candidate, double d2, const std::vector<TriangleCandidate>& triangles,
                   Best& best) {
  if (candidate == kNoIndex) return;
  const TriangleCandidate& t = triangles[candidate];
  best.d2 = d2, best.geometry = t.geometry, best.primitive = t.primitive, best.found = true;
  best.triangle = &t;
}

// Analytic and user primitives: the nearest crossing of the three axis lines through the centre
// within the radius (distance |t| along the line).
void try_shape(const OtherCandidate& o, const LatticeGeometry& g, double voxel_size, const V3& c,
               Best& best) {
  if (box_distance2(c, o.lo, o.hi) > best.limit()) return;
  struct Nearest final : LineHits {
    double t2 = 1e300;
    Vec3d n;
    void hit(double t, const Vec3d& normal) override {
      if (t * t < t2) t2 = t * t, n = normal;
    }
  };
  const double centre[3] = {c[0], c[1], c[2]};
  const Vec3d o_world = g.world(centre);
  for (int axis = 0; axis < 3; ++axis) {
    Vec3d d{0, 0, 0};
    d[axis] = voxel_size;
    Nearest hits;
    g.shape(o.p).prim->intersect(o_world, d, -kRadius, kRadius, hits);
    if (!best.improves(hits.t2, o.geometry, o.primitive)) continue;
    best.d2 = hits.t2, best.geometry = o.geometry, best.primitive = o.primitive;
    best.found = true, best.triangle = nullptr, best.other = &o;
    best.normal[0] = hits.n.x, best.normal[1] = hits.n.y, best.normal[2] = hits.n.z;
  }
}

// Curves: the nearest of the centre line's samples (at most 1/8 voxel apart).
void try_curve(const OtherCandidate& o, const std::vector<std::array<double, 4>>& samples,
               const V3& c, Best& best) {
  if (box_distance2(c, o.lo, o.hi) > best.limit()) return;
  for (size_t i = o.samples_begin; i < o.samples_end; ++i) {
    const auto& s = samples[i];
    const double d2 = (s[1] - c[0]) * (s[1] - c[0]) + (s[2] - c[1]) * (s[2] - c[1]) +
                      (s[3] - c[2]) * (s[3] - c[2]);
    if (!best.improves(d2, o.geometry, o.primitive)) continue;
    best.d2 = d2, best.geometry = o.geometry, best.primitive = o.primitive, best.found = true;
    best.triangle = nullptr, best.other = &o, best.t = s[0];
    best.normal[0] = best.normal[1] = best.normal[2] = 0;
  }
}

void sample_curve(const LatticeCurve& lc, std::vector<std::array<double, 4>>& out) {
  double speed = 0;  // a bound on |dq/dt|
  for (int a = 0; a < 3; ++a)
    speed += std::fabs(lc.q[a][1]) + 2 * std::fabs(lc.q[a][2]) + 3 * std::fabs(lc.q[a][3]);
  const int n = std::clamp(int(std::ceil(8 * speed)), 1, 1 << 16);
  for (int i = 0; i <= n; ++i) {
    const double t = double(i) / n;
    std::array<double, 4> s{t, 0, 0, 0};
    for (size_t a = 0; a < 3; ++a)
      s[a + 1] = lc.q[a][0] + t * (lc.q[a][1] + t * (lc.q[a][2] + t * lc.q[a][3]));
    out.push_back(s);
  }
}

// What one thread reuses from tile to tile.
struct Scratch {
  std::vector<uint32_t> ids;
  SeenPrimitives seen;
  std::vector<TriangleCandidate> triangles;
  std::vector<OtherCandidate> others;
  std::vector<std::array<double, 4>> samples;
  TriangleSweep sweep;
  std::vector<uint32_t> nearest;  // per voxel its nearest triangle candidate, or kNoIndex
  std::vector<double> d2;         // with other candidates: that triangle's squared distance
  // With colour, per voxel: whether its closest point is its centre's projection, else its
  // closest point's weights (SweepOutput).
  std::vector<uint8_t> projected;
  std::vector<std::array<double, 3>> weights;
  // A triangle gives every voxel the same attributes but the colour: computed once per triangle
  // (when it first wins a voxel), with what its colour needs.
  std::vector<VoxelAttributes> triangle_values;
  std::vector<TriangleColour> triangle_colours;
  std::vector<uint8_t> triangle_known;
  // pack_nearest_triangles, per triangle: how its colour goes (its Way: uniform, four at a time or
  // each voxel on its own) and its colour when that is the same at every point; small, beside the
  // large TriangleColour.
  std::vector<uint8_t> colour_ways;
  std::vector<uint32_t> uniform_colours;
  std::vector<VoxelAttributes> values;
  std::vector<InteriorVoxel> interior;
};

// triangle_candidate of a lattice triangle, as an initializer: emplace_back constructs the
// candidate in the vector from it, without a copy.
struct Built {
  const LatticeGeometry& g;
  const uint32_t* v;
  operator TriangleCandidate() const {
    return triangle_candidate(g.vertex(v[0]), g.vertex(v[1]), g.vertex(v[2]));
  }
};

void add_candidates(const AttributePassInput& in, uint16_t pass, const std::vector<uint32_t>& ids,
                    Scratch& s) {
  const PassSources& src = *in.sources;
  const LatticeGeometry& g = src.lattice();
  for (const uint32_t p : ids) {
    const uint32_t geometry = src.geometry(p), primitive = src.primitive(p);
    if (g.is_mesh(p)) {
      uint32_t tri[2][3];
      const int n = primitive_triangles(g, p, tri);
      for (int k = 0; k < n; ++k) {
        // Built in place (the candidate is a quarter of a kilobyte).
        TriangleCandidate& c = s.triangles.emplace_back(Built{g, tri[k]});
        c.geometry = geometry, c.primitive = primitive, c.p = p, c.pass = pass;
        c.sub = uint8_t(k);
      }
      continue;
    }
    OtherCandidate o{};
    o.kind = g.kind_of(p);
    primitive_bounds(g, p, o.lo, o.hi);
    o.geometry = geometry, o.primitive = primitive, o.p = p, o.pass = pass;
    if (o.kind == PrimitiveKind::kCurve) {
      o.samples_begin = s.samples.size();
      sample_curve(g.curve(p), s.samples);
      o.samples_end = s.samples.size();
    }
    s.others.push_back(o);
  }
}

// The attributes a voxel's best source gives when that is not a triangle.
VoxelAttributes attributes_of(const Best& best, const std::vector<AttributePassInput>& passes) {
  const OtherCandidate& o = *best.other;
  const PassSources& src = *passes[o.pass].sources;
  if (o.kind == PrimitiveKind::kCurve) return src.at_curve(o.p, best.t);
  return src.at_shape(o.p, best.normal);
}

// A voxel no surface is near and no shell contains: the first Embree-only geometry (subdivision
// surface, tube) whose bounds contain its centre, else none.
void bounds_fallback(const Scratch& s, const std::vector<AttributePassInput>& passes, const V3& c,
                     VoxelAttributes& out) {
  const OtherCandidate* first = nullptr;
  for (const OtherCandidate& o : s.others)
    if (o.kind == PrimitiveKind::kEmbreeOnly && box_distance2(c, o.lo, o.hi) == 0 &&
        (!first || o.geometry < first->geometry))
      first = &o;
  if (!first) return;
  const double none[3] = {0, 0, 0};
  out = passes[first->pass].sources->at_shape(first->p, none);
}

// The packed arrays of the requested attributes, sized for n voxels.
void size_arrays(const AttributeSet& set, size_t n, TileAttributes& out) {
  if (set.color) out.color.resize(n);
  if (set.material) out.material.resize(n);
  if (set.normal) out.normal.resize(3 * n);
  if (set.primitive) out.geometry.resize(n), out.primitive.resize(n);
}

// Voxel i's requested attributes into the sized arrays (its colour given apart).
void store(const AttributeSet& set, size_t i, const VoxelAttributes& v, uint32_t color,
           TileAttributes& out) {
  if (set.color) out.color[i] = color;
  if (set.material) out.material[i] = v.material;
  if (set.normal)
    for (size_t k = 0; k < 3; ++k) out.normal[3 * i + k] = v.normal[k];
  if (set.primitive) out.geometry[i] = v.geometry, out.primitive[i] = v.primitive;
}

void pack(const std::vector<VoxelAttributes>& values, const AttributeSet& set,
          TileAttributes& out) {
  const size_t n = values.size();
  size_arrays(set, n, out);
  for (size_t i = 0; i < n; ++i) {
    store(set, i, values[i], values[i].color, out);
  }
}

// f(n, v) for every set voxel of `bricks` in slot order: n its slot, v its lattice coordinates.
template <typename PerVoxel>
void for_each_voxel(const TileBricks& bricks, PerVoxel&& f) {
  size_t n = 0;
  for (const Brick& b : bricks.bricks) {
    const int64_t base[3] = {int64_t(b.coord.x) * kBrickSize, int64_t(b.coord.y) * kBrickSize,
                             int64_t(b.coord.z) * kBrickSize};
    for (int z = 0; z < kBrickSize; ++z)
      for (uint64_t word = b.mask[size_t(z)]; word; word &= word - 1, ++n) {
        const int bit = __builtin_ctzll(word);
        const int64_t v[3] = {base[0] + (bit & 7), base[1] + (bit >> 3), base[2] + z};
        f(n, v);
      }
  }
}

V3 centre_of(const int64_t v[3]) {
  return {double(v[0]) + 0.5, double(v[1]) + 0.5, double(v[2]) + 0.5};
}

// The colour of voxel n (centre c) on its nearest triangle, whose colour is `colour`.
uint32_t colour_at(const Scratch& s, const TriangleColour& colour, size_t n, const V3& c,
                   LastRgba8& last) {
  return s.projected[n] ? colour.at_projection(c, last) : colour.at(s.weights[n]);
}

// Array `a` holding f(i) for i in [0, n), written once (no zero fill first).
template <typename T, typename F>
void fill_array(std::vector<T>& a, size_t n, F&& f) {
  a.clear();
  a.reserve(n);
  for (size_t i = 0; i < n; ++i) a.push_back(f(i));
}

// A bound on the distance from triangle t's first vertex of any centre it gives a colour to (one
// within the radius of the triangle).
double colour_reach(const TriangleCandidate& t) {
  auto length = [](const Vec3& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); };
  return std::max(length(t.ab), length(t.ac)) + kRadius + 1;
}

// Voxels whose closest point is their centre's projection, gathered by nearest triangle into
// fours that take their colour at once (at_projection4, bit for bit the colours one at a time):
// a few triangles at a time (voxels in slot order come in runs of one triangle, interleaved
// where triangles meet in a brick), the least recently started group going when a new triangle
// needs its place.
class Quads {
 public:
  void add(uint32_t triangle, uint32_t slot, const V3& c, const TriangleColour* colours,
           LastRgba8& last, uint32_t* color) {
    size_t k = latest_;  // mostly the triangle of the voxel before
    if (groups_[k].triangle != triangle) {
      k = 0;
      while (k < kGroups && groups_[k].triangle != triangle) ++k;
      if (k == kGroups) {  // a new triangle: the oldest group's voxels go as they are
        k = oldest_, oldest_ = (oldest_ + 1) % kGroups;
        finish(groups_[k], colours, last, color);
        groups_[k].triangle = triangle;
      }
      latest_ = k;
    }
    Group& g = groups_[k];
    g.slots[g.count] = slot, g.centres[g.count] = c;
    if (++g.count == 4) {
      uint32_t out[4];
      colours[triangle].at_projection4(g.centres, last, out);
      for (size_t j = 0; j < 4; ++j) color[g.slots[j]] = out[j];
      g.count = 0;
    }
  }
  void flush(const TriangleColour* colours, LastRgba8& last, uint32_t* color) {
    for (Group& g : groups_) finish(g, colours, last, color);
  }

 private:
  static constexpr size_t kGroups = 4;
  struct Group {
    uint32_t triangle = kNoIndex;
    size_t count = 0;
    uint32_t slots[4];
    std::array<double, 3> centres[4];
  };
  // A group's voxels short of four: three as a four (the last centre twice), fewer one by one.
  static void finish(Group& g, const TriangleColour* colours, LastRgba8& last, uint32_t* color) {
    if (g.count == 3) {
      g.centres[3] = g.centres[2];
      uint32_t out[4];
      colours[g.triangle].at_projection4(g.centres, last, out);
      for (size_t j = 0; j < 3; ++j) color[g.slots[j]] = out[j];
    } else {
      for (size_t j = 0; j < g.count; ++j)
        color[g.slots[j]] = colours[g.triangle].at_projection(g.centres[j], last);
    }
    g.count = 0;
  }
  Group groups_[kGroups];
  size_t oldest_ = 0, latest_ = 0;
};

// Every voxel's values from its nearest triangle (each voxel has one), written to the packed
// arrays as pack does: what compute's general path gives, without the per-voxel record. Each
// triangle's values are prepared once, then every array is written in a loop of its own.
template <typename TriangleValue>
void pack_nearest_triangles(const TileBricks& bricks, Scratch& s, const AttributeSet& set,
                            TriangleValue& triangle_value, TileAttributes& out) {
  const size_t n = s.nearest.size();
  const uint32_t* nearest = s.nearest.data();
  for (size_t i = 0; i < n; ++i) triangle_value(nearest[i]);  // prepares the colour too
  const VoxelAttributes* values = s.triangle_values.data();
  if (set.material)
    fill_array(out.material, n, [&](size_t i) { return values[nearest[i]].material; });
  if (set.normal) {
    out.normal.resize(3 * n);
    float* normal = out.normal.data();
    for (size_t i = 0; i < n; ++i)
      std::memcpy(normal + 3 * i, values[nearest[i]].normal.data(), 12);
  }
  if (set.primitive) {
    fill_array(out.geometry, n, [&](size_t i) { return values[nearest[i]].geometry; });
    fill_array(out.primitive, n, [&](size_t i) { return values[nearest[i]].primitive; });
  }
  if (set.color) {
    out.color.resize(n);
    uint32_t* color = out.color.data();
    // Per triangle (every one a voxel names is prepared above): one colour, four at a time where
    // the centres project, or each voxel on its own.
    enum Way : uint8_t { kUniform, kBatched, kEach };
    const size_t triangles = s.triangles.size();
    s.colour_ways.assign(triangles, kEach), s.uniform_colours.resize(triangles);
    for (size_t t = 0; t < triangles; ++t) {
      if (!s.triangle_known[t]) continue;
      const TriangleColour& c = s.triangle_colours[t];
      if (c.uniform())
        s.colour_ways[t] = kUniform, s.uniform_colours[t] = c.constant;
      else if (c.batched())
        s.colour_ways[t] = kBatched;
    }
    const uint8_t* ways = s.colour_ways.data();
    const uint32_t* uniform = s.uniform_colours.data();
    LastRgba8 last(srgb_bytes());
    Quads quads;
    for_each_voxel(bricks, [&](size_t i, const int64_t v[3]) {
      const uint32_t t = nearest[i];
      const uint8_t way = ways[t];
      if (way == kUniform)  // at and at_projection give the constant
        color[i] = uniform[t];
      else if (way == kBatched && s.projected[i])
        quads.add(t, uint32_t(i), centre_of(v), s.triangle_colours.data(), last, color);
      else
        color[i] = colour_at(s, s.triangle_colours[t], i, centre_of(v), last);
    });
    quads.flush(s.triangle_colours.data(), last, color);
  }
}

}  // namespace

namespace {
std::atomic<double> radius_override{0};
}  // namespace

void override_surface_search_radius(double radius) {
  radius_override.store(radius, std::memory_order_relaxed);
}

double surface_search_radius(const std::vector<Target>& pass_targets, bool meshes_only,
                             bool any_solid) {
  if (!meshes_only || any_solid || pass_targets.empty()) return kNearRadius;
  if (const double r = radius_override.load(std::memory_order_relaxed); r > 0) return r;
  double reach = 0;
  for (Target t : pass_targets) {
    switch (t) {
      case Target::kCrosshair:
        reach = std::max(reach, 0.5);
        break;
      case Target::kDiagonals:
      case Target::kEdges:
      case Target::kSingleDiagonal:
      case Target::kTunnelFree18:
      case Target::kTunnelFree26:
      case Target::kFoam:
      case Target::kCover:
        reach = std::max(reach, std::sqrt(3.0) / 2);
        break;
      default:  // solids and the rest: the rule's own radius
        return kNearRadius;
    }
  }
  return std::min(kNearRadius, reach + 1e-3);
}

AttributePass::AttributePass(std::vector<AttributePassInput> passes, const AttributeSet& set,
                             double radius)
    : passes_(std::move(passes)), set_(set), radius_(radius) {
  for (const AttributePassInput& in : passes_)
    boxes_.push_back(std::make_unique<PrimitiveBoxes>(in.sources->lattice(), in.bins));
}

AttributePass::~AttributePass() = default;

uint64_t AttributePass::bytes() const {
  uint64_t total = 0;
  for (const auto& b : boxes_) total += b->bytes();
  return total;
}

void AttributePass::compute(const TileJob& tile, const TileBricks& bricks,
                            TileAttributes& out) const {
  if (bricks.bricks.empty()) return;
  thread_local Scratch s;
  s.values.clear(), s.interior.clear();
  const std::array<bool, 27> needed = neighbours_in_reach(tile, bricks);
  size_t count = 0;
  for (const Brick& b : bricks.bricks) count += size_t(b.count());
  s.nearest.resize(count);
  if (set_.color) s.weights.resize(count), s.projected.resize(count);
  // The candidates within `radius` of the tile's centres and each voxel's nearest among them.
  auto search = [&](double radius) {
    s.triangles.clear(), s.others.clear(), s.samples.clear();
    for (size_t i = 0; i < passes_.size(); ++i) {
      gather(passes_[i], *boxes_[i], tile, needed, radius, s.seen, s.ids);
      add_candidates(passes_[i], uint16_t(i), s.ids, s);
    }
    // Without other candidates a voxel's distance to its nearest triangle is compared with no
    // other.
    if (!s.others.empty()) s.d2.resize(count);
    s.sweep.run(
        tile, bricks, s.triangles,
        {s.nearest.data(), s.others.empty() ? nullptr : s.d2.data(),
         set_.color ? s.weights.data() : nullptr, set_.color ? s.projected.data() : nullptr},
        radius);
  };
  search(radius_);
  // The smaller radius finds the same where every voxel has a triangle within it, as it must
  // (surface_search_radius); a voxel without one (a closest point rounded past the margin on a
  // sliver, say) has the tile searched again with the rule's radius, so the result is always
  // radius 1's.
  if (radius_ < kRadius &&
      std::find(s.nearest.begin(), s.nearest.end(), kNoIndex) != s.nearest.end())
    search(kRadius);
  const bool triangles_only = s.others.empty();
  s.triangle_values.resize(s.triangles.size()), s.triangle_known.assign(s.triangles.size(), 0);
  if (set_.color) s.triangle_colours.resize(s.triangles.size());
  // A triangle's values, the same at every point of it but the colour, computed when first used.
  auto triangle_value = [&](uint32_t ti) -> const VoxelAttributes& {
    if (!s.triangle_known[ti]) {
      const TriangleCandidate& t = s.triangles[ti];
      const Vec3 edges[2] = {t.ab, t.ac};  // B - A, C - A of the same vertices
      s.triangle_values[ti] = passes_[t.pass].sources->at_mesh_triangle(
          t.p, t.sub, set_.color ? &s.triangle_colours[ti] : nullptr, edges);
      if (set_.color && !s.triangle_colours[ti].uniform())  // a uniform one never reads it
        s.triangle_colours[ti].set_projection(t.a, plane_dual(t).weights, colour_reach(t));
      s.triangle_known[ti] = 1;
    }
    return s.triangle_values[ti];
  };
  // The values of the nearest triangle of voxel n (centre c; its colour at the closest point).
  LastRgba8 last(srgb_bytes());
  auto triangle_at = [&](uint32_t ti, size_t n, const V3& c) {
    VoxelAttributes value = triangle_value(ti);
    if (set_.color) value.color = colour_at(s, s.triangle_colours[ti], n, c, last);
    return value;
  };
  // With no other kind of candidate, a voxel a triangle is near takes its values directly; when
  // that is every voxel (a surface target), straight into the packed arrays.
  if (triangles_only &&
      std::find(s.nearest.begin(), s.nearest.end(), kNoIndex) == s.nearest.end()) {
    pack_nearest_triangles(bricks, s, set_, triangle_value, out);
    return;
  }
  const uint32_t default_color = passes_.front().sources->default_color();
  const LatticeGeometry& g0 = passes_.front().sources->lattice();
  for_each_voxel(bricks, [&](size_t n, const int64_t v[3]) {
    const uint32_t nearest = s.nearest[n];
    const V3 c = centre_of(v);
    if (triangles_only && nearest != kNoIndex) {
      s.values.push_back(triangle_at(nearest, n, c));
      return;
    }
    Best best;
    take_triangle(nearest, triangles_only ? 0.0 : s.d2[n], s.triangles, best);
    for (const OtherCandidate& o : s.others) {
      if (o.kind == PrimitiveKind::kShape)
        try_shape(o, passes_[o.pass].sources->lattice(), g0.voxel_size, c, best);
      else if (o.kind == PrimitiveKind::kCurve)
        try_curve(o, s.samples, c, best);
    }
    VoxelAttributes value;
    value.color = default_color;
    if (best.triangle) {
      value = triangle_at(nearest, n, c);
    } else if (best.found) {
      value = attributes_of(best, passes_);
    } else {
      bounds_fallback(s, passes_, c, value);
      s.interior.push_back({v[0], v[1], v[2], s.values.size()});
    }
    s.values.push_back(value);
  });
  // Voxels no surface is near: the innermost shell that contains them (the pass with a solid).
  if (!s.interior.empty())
    for (const AttributePassInput& p : passes_)
      if (p.solid)
        interior_attributes(*p.sources, *p.solid, p.windings, tile, s.interior, s.values);
  pack(s.values, set_, out);
}

}  // namespace topovox::detail
