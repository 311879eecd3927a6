// An exact, independent oracle for the segment targets (crosshair, diagonals, edges,
// single-diagonal, tunnel-free-18, tunnel-free-26) against triangle meshes under the paper's
// perturbation (section 3.2: the input is shifted by d = (e, e^2, e^3), e infinitesimal), and an
// adversarial comparison of the engines with it.
//
// All geometry is on the quarter-voxel lattice, so coordinates are multiplied by 4 and every test
// is done in integers. Lattice coordinates here stay below 2^12 (times 4: 2^14), so the products
// below (cross products < 2^31, determinants < 2^47) fit in int64 with room to spare.
//
// The engines must never lack a voxel the oracle has (a missing voxel breaks the guarantees);
// extra voxels (engine has, oracle lacks) are allowed by the design's conservative tie rule and
// are only counted and printed.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <utility>
#include <vector>

#include "topovox/geometry.h"
#include "topovox/grid.h"
#include "topovox/targets.h"
#include "topovox/voxel_set.h"
#include "topovox/voxelize.h"

namespace topovox {
namespace {

// ---------------------------------------------------------------------------------------------
// Exact predicate. Points are integer vectors in quarter-voxel units.

using P3 = std::array<int64_t, 3>;

constexpr int64_t kMaxCoord = int64_t{1} << 14;  // |coordinate| bound (quarter units)

P3 sub(const P3& a, const P3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
P3 cross(const P3& a, const P3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
int64_t dot(const P3& a, const P3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
int sgn(int64_t v) {
  return (v > 0) - (v < 0);
}

// Sign of a polynomial v0 + c[0] e + c[1] e^2 + c[2] e^3 for e -> 0+.
int poly_sign(int64_t v0, const P3& c) {
  if (v0 != 0) return sgn(v0);
  for (int64_t x : c)
    if (x != 0) return sgn(x);
  return 0;
}

// Side of X - d relative to plane(A, B, C): sign of det[B-A, C-A, X-d-A] = n.(X-A) - n.d.
int plane_side_shifted(const P3& a, const P3& n, const P3& x) {
  return poly_sign(dot(n, sub(x, a)), {-n[0], -n[1], -n[2]});
}

// Sign of orient3d(P-d, Q-d, U, V) = det[Q-P, U-P+d, V-P+d] = D0 + d.g,
// g = (Q-P)x(U-P) + (V-P)x(Q-P) (the d x d term vanishes).
int line_side_shifted(const P3& p, const P3& q, const P3& u, const P3& v) {
  const P3 w = sub(q, p), uu = sub(u, p), vv = sub(v, p);
  const int64_t d0 = dot(w, cross(uu, vv));
  const P3 g1 = cross(w, uu), g2 = cross(vv, w);
  return poly_sign(d0, {g1[0] + g2[0], g1[1] + g2[1], g1[2] + g2[2]});
}

// Whether the triangle (A, B, C) shifted by +d meets the closed segment [P, Q]. Everything that
// stays degenerate under the perturbation (degenerate triangle, segment parallel to the plane)
// is "not met".
bool segment_meets_triangle(const P3& p, const P3& q, const P3& a, const P3& b, const P3& c) {
  const P3 n = cross(sub(b, a), sub(c, a));
  if (n[0] == 0 && n[1] == 0 && n[2] == 0) return false;
  const int sp = plane_side_shifted(a, n, p), sq = plane_side_shifted(a, n, q);
  if (sp == 0 || sq == 0 || sp == sq) return false;
  const int s0 = line_side_shifted(p, q, a, b);
  if (s0 == 0) return false;
  if (line_side_shifted(p, q, b, c) != s0) return false;
  return line_side_shifted(p, q, c, a) == s0;
}

// ---------------------------------------------------------------------------------------------
// Target segments of voxel (i, j, k), in quarter units relative to its min corner (4i, 4j, 4k).

struct Seg {
  P3 p, q;
};

enum SegGroup : uint32_t {
  kCrossBits = 0x7u,            // segments 0..2
  kDiagBits = 0xFu << 3,        // 3..6
  kEdgeBits = 0xFFFu << 7,      // 7..18
  kFaceDiagBits = 0x3Fu << 19,  // 19..24
  kSingleBit = 1u << 25,        // 25 (depends on the voxel's parity)
};

std::vector<Seg> fixed_segments() {
  std::vector<Seg> s;
  // crosshair
  s.push_back({{0, 2, 2}, {4, 2, 2}});
  s.push_back({{2, 0, 2}, {2, 4, 2}});
  s.push_back({{2, 2, 0}, {2, 2, 4}});
  // space diagonals
  s.push_back({{0, 0, 0}, {4, 4, 4}});
  s.push_back({{4, 0, 0}, {0, 4, 4}});
  s.push_back({{0, 4, 0}, {4, 0, 4}});
  s.push_back({{4, 4, 0}, {0, 0, 4}});
  // edges
  for (int64_t a : {0, 4})
    for (int64_t b : {0, 4}) {
      s.push_back({{0, a, b}, {4, a, b}});
      s.push_back({{a, 0, b}, {a, 4, b}});
      s.push_back({{a, b, 0}, {a, b, 4}});
    }
  // face diagonals through the centre (edge midpoint to opposite edge midpoint)
  s.push_back({{0, 0, 2}, {4, 4, 2}});
  s.push_back({{0, 4, 2}, {4, 0, 2}});
  s.push_back({{0, 2, 0}, {4, 2, 4}});
  s.push_back({{0, 2, 4}, {4, 2, 0}});
  s.push_back({{2, 0, 0}, {2, 4, 4}});
  s.push_back({{2, 0, 4}, {2, 4, 0}});
  return s;
}

// The single diagonal: from the voxel's all-even corner to its all-odd corner.
Seg single_diagonal(int64_t i, int64_t j, int64_t k) {
  const P3 e = {(i & 1) ? 4 : 0, (j & 1) ? 4 : 0, (k & 1) ? 4 : 0};
  return {e, {4 - e[0], 4 - e[1], 4 - e[2]}};
}

struct TargetCase {
  Target target;
  const char* name;
  uint32_t bits;
};

const std::vector<TargetCase>& segment_targets() {
  static const std::vector<TargetCase> t = {
      {Target::kCrosshair, "crosshair", kCrossBits},
      {Target::kDiagonals, "diagonals", kDiagBits},
      {Target::kEdges, "edges", kEdgeBits},
      {Target::kSingleDiagonal, "single-diagonal", kSingleBit},
      {Target::kTunnelFree18, "tunnel-free-18", kCrossBits | kFaceDiagBits},
      {Target::kTunnelFree26, "tunnel-free-26", kCrossBits | kFaceDiagBits | kDiagBits},
  };
  return t;
}

struct Tri {
  P3 a, b, c;
};

// The bitmask of the voxel's segments (numbered as above) that any of `tris` meets.
uint32_t voxel_segment_mask(int64_t i, int64_t j, int64_t k, const std::vector<Tri>& tris) {
  static const std::vector<Seg> fixed = fixed_segments();
  const P3 base = {4 * i, 4 * j, 4 * k};
  std::vector<Seg> segs;
  segs.reserve(26);
  for (const Seg& s : fixed) segs.push_back(s);
  segs.push_back(single_diagonal(i, j, k));
  uint32_t mask = 0;
  for (const Tri& t : tris) {
    P3 lo, hi;
    for (int ax = 0; ax < 3; ++ax) {
      const size_t a = size_t(ax);
      lo[a] = std::min({t.a[a], t.b[a], t.c[a]}) - base[a];
      hi[a] = std::max({t.a[a], t.b[a], t.c[a]}) - base[a];
    }
    for (size_t s = 0; s < segs.size(); ++s) {
      if (mask >> s & 1u) continue;
      const Seg& sg = segs[s];
      bool apart = false;  // closed bounding boxes disjoint: no contact, even perturbed
      for (size_t a = 0; a < 3 && !apart; ++a)
        apart = std::max(sg.p[a], sg.q[a]) < lo[a] || std::min(sg.p[a], sg.q[a]) > hi[a];
      if (apart) continue;
      const P3 p = {sg.p[0] + base[0], sg.p[1] + base[1], sg.p[2] + base[2]};
      const P3 q = {sg.q[0] + base[0], sg.q[1] + base[1], sg.q[2] + base[2]};
      if (segment_meets_triangle(p, q, t.a, t.b, t.c)) mask |= 1u << s;
    }
  }
  return mask;
}

// ---------------------------------------------------------------------------------------------
// Hand cases for the predicate.

P3 q4(double x, double y, double z) {
  return {int64_t(x * 4), int64_t(y * 4), int64_t(z * 4)};
}

TEST(OraclePredicate, CrossesInteriorAndMisses) {
  const P3 a = q4(0, 0, 0), b = q4(2, 0, 0), c = q4(0, 2, 0);
  EXPECT_TRUE(segment_meets_triangle(q4(0.5, 0.5, -1), q4(0.5, 0.5, 1), a, b, c));
  EXPECT_TRUE(segment_meets_triangle(q4(0.5, 0.5, 1), q4(0.5, 0.5, -1), a, c, b));
  EXPECT_FALSE(segment_meets_triangle(q4(1.5, 1.5, -1), q4(1.5, 1.5, 1), a, b, c));
  EXPECT_FALSE(segment_meets_triangle(q4(0.5, 0.5, 0.25), q4(0.5, 0.5, 1), a, b, c));
  // A slanted segment through the interior.
  EXPECT_TRUE(segment_meets_triangle(q4(0, 0, -1), q4(1, 1, 1), a, b, c));
  // Degenerate triangle: never met.
  EXPECT_FALSE(segment_meets_triangle(q4(0.5, 0, -1), q4(0.5, 0, 1), a, b, q4(1, 0, 0)));
}

TEST(OraclePredicate, SegmentInPlaneMeetsNothing) {
  const P3 a = q4(0, 0, 0), b = q4(2, 0, 0), c = q4(0, 2, 0);
  EXPECT_FALSE(segment_meets_triangle(q4(-1, 0.5, 0), q4(3, 0.5, 0), a, b, c));
  EXPECT_FALSE(segment_meets_triangle(q4(0, 0, 0), q4(2, 0, 0), a, b, c));  // along an edge
  EXPECT_FALSE(segment_meets_triangle(q4(-1, -1, 0), q4(1, 1, 0), a, b, c));
  // Tilted plane x + y + z = 1 with a segment inside it.
  EXPECT_FALSE(
      segment_meets_triangle(q4(0, 0, 1), q4(1, 0, 0), q4(1, 0, 0), q4(0, 1, 0), q4(0, 0, 1)));
}

// Segment endpoint exactly on the plane: the perturbation puts it on one side.
TEST(OraclePredicate, EndpointOnPlaneIsDecidedOnce) {
  // Triangle in z = 0 with the segment [z = 0, z = 1] through its interior, and the one below.
  const P3 a = q4(0, 0, 0), b = q4(2, 0, 0), c = q4(0, 2, 0);
  const bool up = segment_meets_triangle(q4(0.5, 0.5, 0), q4(0.5, 0.5, 1), a, b, c);
  const bool down = segment_meets_triangle(q4(0.5, 0.5, -1), q4(0.5, 0.5, 0), a, b, c);
  EXPECT_NE(up, down);
  // Shifting the input by +e^3 in z moves the plane up: the point at z = 0 is below it.
  EXPECT_TRUE(up);
}

// Two coplanar triangles sharing an edge (both windings): a segment exactly through the shared
// edge meets exactly one of them.
TEST(OraclePredicate, SharedEdgeMetExactlyOnce) {
  struct Plane {
    P3 o, u, v;  // points o + s u + t v
  };
  const std::vector<Plane> planes = {
      {q4(0, 0, 0), q4(1, 0, 0), q4(0, 1, 0)},  {q4(0, 0, 0), q4(0, 1, 0), q4(0, 0, 1)},
      {q4(0, 0, 0), q4(1, 0, 0), q4(0, 0, 1)},  {q4(0, 0, 0), q4(1, 1, 0), q4(0, 0, 1)},
      {q4(0, 0, 0), q4(1, -1, 0), q4(0, 1, 1)}, {q4(0, 0, 0), q4(1, 1, 1), q4(0, 1, -1)},
  };
  const std::vector<std::pair<P3, P3>> dirs = {
      {q4(0, 0, -1), q4(0, 0, 1)},   {q4(-1, 0, 0), q4(1, 0, 0)},   {q4(0, -1, 0), q4(0, 1, 0)},
      {q4(-1, -1, -1), q4(1, 1, 1)}, {q4(1, -1, -1), q4(-1, 1, 1)}, {q4(-1, 1, 0), q4(1, -1, 0)}};
  auto at = [](const Plane& pl, int64_t s, int64_t t) {
    return P3{pl.o[0] + s * pl.u[0] + t * pl.v[0], pl.o[1] + s * pl.u[1] + t * pl.v[1],
              pl.o[2] + s * pl.u[2] + t * pl.v[2]};
  };
  int checked = 0;
  for (const Plane& pl : planes) {
    // Square (0,0)-(2,2) in plane coordinates split along its diagonal; the edge midpoint is
    // at (1,1) (quarter units are already folded into u, v).
    const P3 p00 = at(pl, 0, 0), p20 = at(pl, 2, 0), p02 = at(pl, 0, 2), p22 = at(pl, 2, 2);
    const P3 mid = at(pl, 1, 1);
    const P3 n = cross(sub(p20, p00), sub(p02, p00));
    for (const auto& [lo, hi] : dirs) {
      const P3 p = {mid[0] + lo[0], mid[1] + lo[1], mid[2] + lo[2]};
      const P3 q = {mid[0] + hi[0], mid[1] + hi[1], mid[2] + hi[2]};
      if (dot(n, sub(q, p)) == 0) continue;  // parallel to the plane
      for (bool flip : {false, true}) {
        const int hits = int(flip ? segment_meets_triangle(p, q, p00, p22, p20)
                                  : segment_meets_triangle(p, q, p00, p20, p22)) +
                         int(flip ? segment_meets_triangle(p, q, p00, p02, p22)
                                  : segment_meets_triangle(p, q, p00, p22, p02));
        EXPECT_EQ(hits, 1) << "plane " << pl.u[0] << pl.u[1] << pl.u[2];
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 20);
}

// A fan of triangles around a shared vertex, covering the full disc: a segment exactly through
// the vertex meets exactly one of them.
TEST(OraclePredicate, FanVertexMetExactlyOnce) {
  const P3 c = q4(1, 1, 1);
  // Ring in the plane z = 1 (axis plane) and in the plane x + y + z = 3 (tilted), 6 or 8 points.
  const std::vector<std::vector<P3>> rings = {
      {q4(2, 1, 1), q4(2, 2, 1), q4(1, 2, 1), q4(0, 2, 1), q4(0, 1, 1), q4(0, 0, 1), q4(1, 0, 1),
       q4(2, 0, 1)},
      {q4(2, 0, 1), q4(2, 1, 0), q4(1, 2, 0), q4(0, 2, 1), q4(0, 1, 2), q4(1, 0, 2)},
      {q4(1, 2, 2), q4(1, 1, 2), q4(1, 0, 2), q4(1, 0, 1), q4(1, 0, 0), q4(1, 1, 0), q4(1, 2, 0),
       q4(1, 2, 1)},
  };
  const std::vector<std::pair<P3, P3>> segs = {
      {q4(1, 1, 0), q4(1, 1, 2)},    {q4(0, 1, 1), q4(2, 1, 1)}, {q4(1, 0, 1), q4(1, 2, 1)},
      {q4(0, 0, 0), q4(2, 2, 2)},    {q4(2, 0, 0), q4(0, 2, 2)}, {q4(0, 2, 0), q4(2, 0, 2)},
      {q4(0.5, 1, 0), q4(1.5, 1, 2)}};
  for (size_t r = 0; r < rings.size(); ++r) {
    const std::vector<P3>& ring = rings[r];
    const size_t m = ring.size();
    for (const auto& [p, q] : segs) {
      const P3 n = cross(sub(ring[0], c), sub(ring[1], c));
      if (dot(n, sub(q, p)) == 0) continue;
      for (bool flip : {false, true}) {
        int hits = 0;
        for (size_t t = 0; t < m; ++t) {
          const P3& u = ring[t];
          const P3& v = ring[(t + 1) % ring.size()];
          hits += int(flip ? segment_meets_triangle(p, q, c, v, u)
                           : segment_meets_triangle(p, q, c, u, v));
        }
        EXPECT_EQ(hits, 1) << "ring " << r;
      }
    }
  }
}

// On generic (non-degenerate) input the oracle agrees with a plain floating-point test.
TEST(OraclePredicate, AgreesWithFloatTestOnGenericInput) {
  uint64_t state = 12345;
  auto rnd = [&state](int64_t n) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return int64_t((state >> 33) % uint64_t(n));
  };
  int met = 0;
  for (int it = 0; it < 20000; ++it) {
    P3 v[5];
    for (P3& x : v) x = {rnd(1000) * 2 + 1, rnd(1000) * 2 + 1, rnd(1000) * 2 + 1};
    auto o = [](const P3& a, const P3& b, const P3& c, const P3& d) {
      return dot(sub(b, a), cross(sub(c, a), sub(d, a)));
    };
    const int64_t sp = o(v[2], v[3], v[4], v[0]), sq = o(v[2], v[3], v[4], v[1]);
    const int64_t e0 = o(v[0], v[1], v[2], v[3]), e1 = o(v[0], v[1], v[3], v[4]),
                  e2 = o(v[0], v[1], v[4], v[2]);
    if (sp == 0 || sq == 0 || e0 == 0 || e1 == 0 || e2 == 0) continue;
    const bool expect = (sp > 0) != (sq > 0) && (e0 > 0) == (e1 > 0) && (e1 > 0) == (e2 > 0);
    EXPECT_EQ(segment_meets_triangle(v[0], v[1], v[2], v[3], v[4]), expect);
    met += expect;
  }
  EXPECT_GT(met, 100);
}

// ---------------------------------------------------------------------------------------------
// Adversarial cases.

struct Rng {
  uint64_t s;
  uint64_t next() {
    s ^= s << 13;
    s ^= s >> 7;
    s ^= s << 17;
    return s;
  }
  int64_t uniform(int64_t lo, int64_t hi) {  // inclusive
    return lo + int64_t(next() % uint64_t(hi - lo + 1));
  }
  bool chance(int percent) { return uniform(0, 99) < percent; }
};

constexpr int64_t kCell = 8;    // voxels per case cell edge
constexpr int64_t kLo = 4 * 1;  // case geometry within [1, 7] voxels of its cell
constexpr int64_t kHi = 4 * (kCell - 1);

enum CaseKind { kSoup, kTetra, kBox, kOcta, kPatch, kInside, kKindCount };
const char* kind_name(int k) {
  static const char* names[] = {"soup", "tetra", "box", "octa", "patch", "inside"};
  return names[k];
}

// A point of a degeneracy-biased kind, local quarter units in [kLo, kHi].
P3 biased_point(Rng& r) {
  // residues mod 4 per axis: corner (0,0,0), centre (2,2,2), edge midpoint, face centre, any
  const int kind = int(r.uniform(0, 5));
  P3 off{};
  switch (kind) {
    case 0:
      off = {0, 0, 0};
      break;
    case 1:
      off = {2, 2, 2};
      break;
    case 2:
      off = {0, 0, 0};
      off[size_t(r.uniform(0, 2))] = 2;
      break;
    case 3:
      off = {2, 2, 2};
      off[size_t(r.uniform(0, 2))] = 0;
      break;
    case 4:
      for (auto& o : off) o = 2 * r.uniform(0, 1);
      break;
    default:
      for (auto& o : off) o = r.uniform(0, 3);
  }
  P3 p;
  for (size_t a = 0; a < 3; ++a) p[a] = 4 * r.uniform(1, kCell - 2) + off[a];
  return p;
}

bool in_range(const P3& p) {
  for (int64_t v : p)
    if (v < kLo || v > kHi) return false;
  return true;
}

bool in_range(const std::vector<Tri>& tris) {
  for (const Tri& t : tris)
    if (!in_range(t.a) || !in_range(t.b) || !in_range(t.c)) return false;
  return !tris.empty();
}

P3 add(const P3& a, const P3& b) {
  return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}
P3 scale(const P3& a, int64_t s) {
  return {a[0] * s, a[1] * s, a[2] * s};
}

std::vector<Tri> make_case(Rng& r, int kind) {
  std::vector<Tri> tris;
  for (int attempt = 0; attempt < 100; ++attempt) {
    tris.clear();
    switch (kind) {
      case kSoup: {
        const int n = int(r.uniform(1, 4));
        for (int t = 0; t < n; ++t) {
          if (t > 0 && r.chance(60)) {  // share an edge (or a vertex) with the previous triangle
            const Tri& pr = tris.back();
            const P3 vs[3] = {pr.a, pr.b, pr.c};
            const size_t e = size_t(r.uniform(0, 2));
            const P3 u = vs[e], v = vs[(e + 1) % 3];
            P3 w = biased_point(r);
            if (r.chance(30)) w = add(v, sub(v, vs[(e + 2) % 3]));  // coplanar mirror-ish
            if (r.chance(20)) {
              tris.push_back({u, biased_point(r), w});  // share only a vertex
            } else {
              tris.push_back({v, u, w});
            }
          } else {
            tris.push_back({biased_point(r), biased_point(r), biased_point(r)});
          }
        }
        break;
      }
      case kTetra: {
        P3 v[4];
        for (P3& x : v) x = biased_point(r);
        const int64_t o = dot(sub(v[1], v[0]), cross(sub(v[2], v[0]), sub(v[3], v[0])));
        if (o == 0) continue;
        if (o < 0) std::swap(v[1], v[2]);
        tris = {{v[0], v[2], v[1]}, {v[0], v[1], v[3]}, {v[1], v[2], v[3]}, {v[2], v[0], v[3]}};
        break;
      }
      case kBox: {
        P3 lo, hi;
        for (size_t a = 0; a < 3; ++a) {
          const int64_t step = r.chance(70) ? 2 : 1;
          int64_t x = step * r.uniform(kLo / step, kHi / step);
          int64_t y = step * r.uniform(kLo / step, kHi / step);
          if (x == y) y = x + step <= kHi ? x + step : x - step;
          lo[a] = std::min(x, y);
          hi[a] = std::max(x, y);
        }
        P3 c[8];
        for (int m = 0; m < 8; ++m)
          c[m] = {(m & 1) ? hi[0] : lo[0], (m & 2) ? hi[1] : lo[1], (m & 4) ? hi[2] : lo[2]};
        // faces as outward quads (corner indices), each split along a random diagonal
        const int f[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                             {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
        for (const auto& q : f) {
          if (r.chance(50)) {
            tris.push_back({c[q[0]], c[q[1]], c[q[2]]});
            tris.push_back({c[q[0]], c[q[2]], c[q[3]]});
          } else {
            tris.push_back({c[q[0]], c[q[1]], c[q[3]]});
            tris.push_back({c[q[1]], c[q[2]], c[q[3]]});
          }
        }
        break;
      }
      case kOcta: {
        const P3 ctr = biased_point(r);
        P3 rad;
        for (auto& x : rad) x = r.chance(70) ? 2 * r.uniform(1, 4) : r.uniform(1, 8);
        const P3 px = add(ctr, {rad[0], 0, 0}), nx = sub(ctr, {rad[0], 0, 0});
        const P3 py = add(ctr, {0, rad[1], 0}), ny = sub(ctr, {0, rad[1], 0});
        const P3 pz = add(ctr, {0, 0, rad[2]}), nz = sub(ctr, {0, 0, rad[2]});
        for (int half = 0; half < 2; ++half) {
          const bool up = half == 0;
          const P3& z = up ? pz : nz;
          const P3 ring[4] = {px, py, nx, ny};
          for (int t = 0; t < 4; ++t) {
            const P3& u = ring[t];
            const P3& v = ring[(t + 1) % 4];
            if (up)
              tris.push_back({u, v, z});
            else
              tris.push_back({v, u, z});
          }
        }
        break;
      }
      case kPatch: {
        // A planar or folded patch: points o + s U + t V, s, t in 0..n, quads split randomly.
        static const P3 dirs[] = {{4, 0, 0}, {0, 4, 0}, {0, 0, 4}, {4, 4, 0},  {4, 0, 4},
                                  {0, 4, 4}, {2, 2, 0}, {4, 4, 4}, {4, -4, 0}, {0, 4, -4},
                                  {2, 0, 2}, {4, 2, 0}, {2, 2, 2}, {0, 2, 4},  {4, -2, 2}};
        constexpr int64_t nd = int64_t(sizeof(dirs) / sizeof(dirs[0]));
        const P3 u = dirs[r.uniform(0, nd - 1)], v = dirs[r.uniform(0, nd - 1)];
        if (cross(u, v) == P3{0, 0, 0}) continue;
        const P3 o = biased_point(r);
        const int64_t n = r.uniform(1, 3);
        const P3 fold = r.chance(30) ? dirs[r.uniform(0, nd - 1)] : P3{0, 0, 0};
        auto at = [&](int64_t s, int64_t t) {
          P3 p = add(o, add(scale(u, s), scale(v, t)));
          if (s == n && n > 1) p = add(p, fold);  // bend the last column
          return p;
        };
        const bool flip = r.chance(50);
        for (int64_t s = 0; s < n; ++s)
          for (int64_t t = 0; t < n; ++t) {
            const P3 a = at(s, t), b = at(s + 1, t), c = at(s + 1, t + 1), d = at(s, t + 1);
            Tri t1, t2;
            if (r.chance(50)) {
              t1 = {a, b, c};
              t2 = {a, c, d};
            } else {
              t1 = {a, b, d};
              t2 = {b, c, d};
            }
            if (flip) {
              std::swap(t1.b, t1.c);
              std::swap(t2.b, t2.c);
            }
            tris.push_back(t1);
            tris.push_back(t2);
          }
        break;
      }
      case kInside: {
        // Triangles strictly inside one voxel (coordinates 1..3 mod 4), touching its crosshair
        // planes and centre.
        const int n = int(r.uniform(1, 3));
        for (int t = 0; t < n; ++t) {
          P3 base;
          for (auto& b : base) b = 4 * r.uniform(1, kCell - 2);
          auto pt = [&]() {
            return P3{base[0] + r.uniform(1, 3), base[1] + r.uniform(1, 3),
                      base[2] + r.uniform(1, 3)};
          };
          tris.push_back({pt(), pt(), pt()});
        }
        break;
      }
      default:
        break;
    }
    if (in_range(tris)) return tris;
  }
  return {};
}

struct Case {
  int kind = 0;
  P3 cell;                // cell origin, voxel units
  std::vector<Tri> tris;  // global quarter units
};

std::string tri_str(const Tri& t) {
  auto p = [](const P3& v) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "(%g,%g,%g)", double(v[0]) / 4, double(v[1]) / 4,
                  double(v[2]) / 4);
    return std::string(buf);
  };
  return p(t.a) + " " + p(t.b) + " " + p(t.c);
}

TEST(OracleAdversarial, EnginesEqualTheOracle) {
  const auto t_start = std::chrono::steady_clock::now();
#ifdef TOPOVOX_SANITIZED
  // The sanitizer build checks memory and UB on a slice; the Release build runs all 10,240.
  const std::array<int64_t, 3> cells = {16, 16, 5};  // 1280 cases
#else
  const std::array<int64_t, 3> cells = {16, 16, 40};  // 10240 cases
#endif
  Grid grid;
  grid.origin = {0, 0, 0};
  grid.voxel_size = 1;
  grid.dims = {cells[0] * kCell, cells[1] * kCell, cells[2] * kCell};

  Rng rng{0x9E3779B97F4A7C15ull};
  std::vector<Case> cases;
  Mesh mesh;
  mesh.name = "oracle-cases";
  for (int64_t cz = 0; cz < cells[2]; ++cz)
    for (int64_t cy = 0; cy < cells[1]; ++cy)
      for (int64_t cx = 0; cx < cells[0]; ++cx) {
        Case c;
        c.kind = int(rng.uniform(0, kKindCount - 1));
        c.cell = {cx * kCell, cy * kCell, cz * kCell};
        c.tris = make_case(rng, c.kind);
        const P3 off = scale(c.cell, 4);
        for (Tri& t : c.tris) {
          t.a = add(t.a, off), t.b = add(t.b, off), t.c = add(t.c, off);
          for (const P3* v : {&t.a, &t.b, &t.c}) {
            for (int64_t x : *v) ASSERT_LT(std::llabs(x), kMaxCoord);
            mesh.triangles.push_back(uint32_t(mesh.vertex_count()));
            for (int64_t x : *v) mesh.positions.push_back(float(x) * 0.25f);
          }
        }
        cases.push_back(std::move(c));
      }
  ASSERT_TRUE(validate(mesh).ok());

  // Oracle: per voxel, the 6 target bits.
  const auto& targets = segment_targets();
  const auto idx = [&](int64_t i, int64_t j, int64_t k) {
    return size_t((k * grid.dims[1] + j) * grid.dims[0] + i);
  };
  std::vector<uint8_t> oracle(size_t(grid.voxel_count()), 0);
  std::vector<uint32_t> oracle_segs(size_t(grid.voxel_count()), 0);
  for (const Case& c : cases) {
    for (int64_t k = 0; k < kCell; ++k)
      for (int64_t j = 0; j < kCell; ++j)
        for (int64_t i = 0; i < kCell; ++i) {
          const int64_t gi = c.cell[0] + i, gj = c.cell[1] + j, gk = c.cell[2] + k;
          // Only triangles whose closed bounds touch the closed voxel.
          std::vector<Tri> near;
          for (const Tri& t : c.tris) {
            bool apart = false;
            const P3 g = {gi, gj, gk};
            for (size_t a = 0; a < 3 && !apart; ++a) {
              const int64_t lo = std::min({t.a[a], t.b[a], t.c[a]});
              const int64_t hi = std::max({t.a[a], t.b[a], t.c[a]});
              apart = hi < 4 * g[a] || lo > 4 * g[a] + 4;
            }
            if (!apart) near.push_back(t);
          }
          if (near.empty()) continue;
          const uint32_t m = voxel_segment_mask(gi, gj, gk, near);
          oracle_segs[idx(gi, gj, gk)] = m;
          uint8_t bits = 0;
          for (size_t t = 0; t < targets.size(); ++t)
            if (m & targets[t].bits) bits = uint8_t(bits | (1u << t));
          oracle[idx(gi, gj, gk)] = bits;
        }
  }
  const double oracle_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();

  struct Run {
    size_t target;
    EngineKind engine;
    bool quad = false;  // add a quad outside the grid: projection then projects every family
  };
  std::vector<Run> runs;
  for (size_t t = 0; t < targets.size(); ++t) {
    runs.push_back({t, EngineKind::kEmbree});
    runs.push_back({t, EngineKind::kProjection});
  }
  runs.push_back({0, EngineKind::kProjection, true});
  Mesh with_quad = mesh;
  {
    const uint32_t v0 = uint32_t(with_quad.vertex_count());
    for (float p : {-9.f, -9.f, -9.f, -8.f, -9.f, -9.f, -8.f, -8.f, -9.f, -9.f, -8.f, -9.f})
      with_quad.positions.push_back(p);
    with_quad.quads = {v0, v0 + 1, v0 + 2, v0 + 3};
  }

  std::printf("oracle: %zu cases, %zu triangles, %.2f s\n", cases.size(), mesh.triangle_count(),
              oracle_seconds);
  for (const Run& run : runs) {
    const TargetCase& tc = targets[run.target];
    VoxelizeOptions o;
    o.target = tc.target;
    o.engine = run.engine;
    // Many tiny cases in one grid: small tiles are ~20x faster here than the default 128 (the
    // result does not depend on the tiling).
    o.tile_size = 32;
    const auto t0 = std::chrono::steady_clock::now();
    const VoxelSet got = voxelize({run.quad ? with_quad : mesh}, grid, o);
    const double run_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::vector<uint8_t> engine(size_t(grid.voxel_count()), 0);
    got.for_each_voxel([&](int64_t i, int64_t j, int64_t k) {
      if (i >= 0 && j >= 0 && k >= 0 && i < grid.dims[0] && j < grid.dims[1] && k < grid.dims[2])
        engine[idx(i, j, k)] = 1;
    });
    uint64_t missing = 0, extra = 0, oracle_count = 0, inside_extra = 0;
    uint64_t extra_by_kind[kKindCount] = {}, missing_by_kind[kKindCount] = {};
    int printed = 0;
    const Case* smallest = nullptr;
    std::string smallest_msg;
    for (const Case& c : cases)
      for (int64_t k = 0; k < kCell; ++k)
        for (int64_t j = 0; j < kCell; ++j)
          for (int64_t i = 0; i < kCell; ++i) {
            const int64_t gi = c.cell[0] + i, gj = c.cell[1] + j, gk = c.cell[2] + k;
            const size_t x = idx(gi, gj, gk);
            const bool want = oracle[x] >> run.target & 1u;
            const bool have = engine[x] != 0;
            oracle_count += want;
            if (want && !have) {
              ++missing;
              ++missing_by_kind[c.kind];
              if (printed < 3 || smallest == nullptr || c.tris.size() < smallest->tris.size()) {
                std::string msg = std::string("MISSING ") + tc.name + " " +
                                  engine_name(run.engine) + " voxel (" + std::to_string(gi) + "," +
                                  std::to_string(gj) + "," + std::to_string(gk) + ") case kind " +
                                  kind_name(c.kind) + ", segments mask 0x";
                char buf[16];
                std::snprintf(buf, sizeof buf, "%x", oracle_segs[x] & tc.bits);
                msg += buf;
                msg += ", triangles:";
                for (const Tri& t : c.tris) msg += "\n    " + tri_str(t);
                if (smallest == nullptr || c.tris.size() < smallest->tris.size()) {
                  smallest = &c;
                  smallest_msg = msg;
                }
                if (printed < 3) {
                  ++printed;
                  std::printf("%s\n", msg.c_str());
                }
              }
            }
            if (!want && have) {
              ++extra;
              ++extra_by_kind[c.kind];
              if (c.kind == kInside) ++inside_extra;
            }
          }
    const std::string engine_label =
        std::string(engine_name(run.engine)) + (run.quad ? "+quad" : "");
    std::printf("%-16s %-15s oracle %8llu missing %6llu extra %7llu (", tc.name,
                engine_label.c_str(), static_cast<unsigned long long>(oracle_count),
                static_cast<unsigned long long>(missing), static_cast<unsigned long long>(extra));
    for (int kk = 0; kk < kKindCount; ++kk)
      std::printf("%s%s %llu/%llu", kk ? ", " : "", kind_name(kk),
                  static_cast<unsigned long long>(missing_by_kind[kk]),
                  static_cast<unsigned long long>(extra_by_kind[kk]));
    std::printf(" missing/extra) %.2f s\n", run_seconds);
    const std::string key = std::string(tc.name) + "_" + engine_label;
    RecordProperty(key + "_missing", std::to_string(missing));
    RecordProperty(key + "_extra", std::to_string(extra));
    if (smallest != nullptr) std::printf("SMALLEST %s\n", smallest_msg.c_str());
    // Every engine and target gives exactly the perturbed answer: nothing missing, nothing extra.
    EXPECT_EQ(missing, 0u) << key << "\n" << smallest_msg;
    EXPECT_EQ(extra, 0u) << key;
    if (tc.target == Target::kCrosshair) {
      EXPECT_EQ(inside_extra, 0u) << key << ": extras on triangles strictly inside voxels";
    }
  }
  RecordProperty("cases", std::to_string(cases.size()));
  std::printf("total %.2f s\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count());
}

}  // namespace
}  // namespace topovox
