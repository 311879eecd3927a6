// The independent judge of voxelizations: exact triangle/voxel overlap, inside/outside by crossing
// parity with simulation of simplicity, the k-separation flood fill on dense bitmaps, and the
// sparse tunnel, cover, thinness and connectivity checks. Shares no code with the engine.
#include "topovox/verify.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <string>
#include <unordered_map>
#include <utility>

#include "topovox/grid.h"
#include "topovox/status.h"

namespace topovox {
namespace {

// ---------------------------------------------------------------------------------------------
// Exact signs of small polynomials in doubles: a floating-point filter with a proven error bound,
// then exact evaluation. Underflow is not considered (lattice coordinates are float-derived and
// bounded by kMaxLatticeCoordinate, so products stay far from the subnormal range).

__extension__ typedef __float128 Binary128;

constexpr double kEpsilon = 0x1p-53;  // half an ulp of 1.0
// Shewchuk's bounds for these exact expression shapes (differences rounded, then products) are
// (3 + 16e)e and (7 + 56e)e; we use a bit more, which only sends more cases to the exact stage.
constexpr double kOrient2dErrorBound = 4 * kEpsilon;
constexpr double kOrient3dErrorBound = 8 * kEpsilon;

// Lattice coordinates beyond this are rejected: cubes of differences then stay below 2^190.
constexpr double kMaxLatticeCoordinate = 0x1p60;

struct TwoTerm {
  double hi, lo;  // the exact value is hi + lo
};

inline TwoTerm two_sum(double a, double b) {
  const double s = a + b;
  const double bv = s - a;
  const double av = s - bv;
  return {s, (a - av) + (b - bv)};
}
inline TwoTerm two_diff(double a, double b) {
  return two_sum(a, -b);
}
inline TwoTerm two_product(double a, double b) {
  const double p = a * b;
  return {p, std::fma(a, b, -p)};
}

// A sum of doubles held exactly as a nonoverlapping expansion (components by increasing magnitude,
// zeros dropped), so its sign is the sign of its last component. Capacity covers orient3d.
class ExactSum {
 public:
  void add(double b) {
    double q = b;
    int n = 0;
    for (int i = 0; i < size_; ++i) {
      const TwoTerm s = two_sum(q, terms_[size_t(i)]);
      q = s.hi;
      if (s.lo != 0) terms_[size_t(n++)] = s.lo;
    }
    if (q != 0) terms_[size_t(n++)] = q;
    size_ = n;
  }
  void add_product(double a, double b) {
    const TwoTerm p = two_product(a, b);
    add(p.lo);
    add(p.hi);
  }
  void add_product(double a, double b, double c) {
    const TwoTerm ab = two_product(a, b);
    const TwoTerm hi = two_product(ab.hi, c), lo = two_product(ab.lo, c);
    add(lo.lo);
    add(lo.hi);
    add(hi.lo);
    add(hi.hi);
  }
  int sign() const { return size_ == 0 ? 0 : (terms_[size_t(size_ - 1)] > 0 ? 1 : -1); }

 private:
  // Each add grows the expansion by at most one component; orient3d adds 6 * 8 * 4 = 192 times.
  std::array<double, 200> terms_{};
  int size_ = 0;
};

// Sign of (b - a) x (c - a) in the plane: +1 when a, b, c turn counterclockwise.
int orient2d(double ax, double ay, double bx, double by, double cx, double cy) {
  const double d1 = bx - ax, d2 = cy - ay, d3 = by - ay, d4 = cx - ax;
  const double left = d1 * d2, right = d3 * d4, det = left - right;
  const double bound = kOrient2dErrorBound * (std::fabs(left) + std::fabs(right));
  if (det > bound) return 1;
  if (det < -bound) return -1;
  const TwoTerm e1 = two_diff(bx, ax), e2 = two_diff(cy, ay), e3 = two_diff(by, ay),
                e4 = two_diff(cx, ax);
  if (e1.lo == 0 && e2.lo == 0 && e3.lo == 0 && e4.lo == 0) {
    // The differences are exact doubles (53 bits), so each product is exact in binary128 (113
    // bits), and comparing two floating-point numbers is exact.
    const Binary128 l = Binary128(d1) * Binary128(d2), r = Binary128(d3) * Binary128(d4);
    return l > r ? 1 : (l < r ? -1 : 0);
  }
  ExactSum sum;
  for (const double x : {e1.hi, e1.lo})
    for (const double y : {e2.hi, e2.lo}) sum.add_product(x, y);
  for (const double x : {e3.hi, e3.lo})
    for (const double y : {e4.hi, e4.lo}) sum.add_product(-x, y);
  return sum.sign();
}

// Sign of (p - a) . ((b - a) x (c - a)): which side of the plane through a, b, c the point p is.
int orient3d(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& p) {
  const double adx = p.x - a.x, ady = p.y - a.y, adz = p.z - a.z;
  const double bdx = b.x - a.x, bdy = b.y - a.y, bdz = b.z - a.z;
  const double cdx = c.x - a.x, cdy = c.y - a.y, cdz = c.z - a.z;
  const double bdxcdy = bdx * cdy, cdxbdy = cdx * bdy;
  const double cdxady = cdx * ady, adxcdy = adx * cdy;
  const double adxbdy = adx * bdy, bdxady = bdx * ady;
  const double det = adz * (bdxcdy - cdxbdy) + bdz * (cdxady - adxcdy) + cdz * (adxbdy - bdxady);
  const double permanent = (std::fabs(bdxcdy) + std::fabs(cdxbdy)) * std::fabs(adz) +
                           (std::fabs(cdxady) + std::fabs(adxcdy)) * std::fabs(bdz) +
                           (std::fabs(adxbdy) + std::fabs(bdxady)) * std::fabs(cdz);
  const double bound = kOrient3dErrorBound * permanent;
  if (det > bound) return 1;
  if (det < -bound) return -1;
  const TwoTerm ax = two_diff(p.x, a.x), ay = two_diff(p.y, a.y), az = two_diff(p.z, a.z);
  const TwoTerm bx = two_diff(b.x, a.x), by = two_diff(b.y, a.y), bz = two_diff(b.z, a.z);
  const TwoTerm cx = two_diff(c.x, a.x), cy = two_diff(c.y, a.y), cz = two_diff(c.z, a.z);
  ExactSum sum;
  auto triple = [&sum](double sign, const TwoTerm& x, const TwoTerm& y, const TwoTerm& z) {
    for (const double xi : {x.hi, x.lo})
      for (const double yi : {y.hi, y.lo})
        for (const double zi : {z.hi, z.lo}) sum.add_product(sign * xi, yi, zi);
  };
  triple(1, az, bx, cy);
  triple(-1, az, cx, by);
  triple(1, bz, cx, ay);
  triple(-1, bz, ax, cy);
  triple(1, cz, ax, by);
  triple(-1, cz, bx, ay);
  return sum.sign();
}

// Side of the point q + (e, e^2) (e infinitesimal) of the directed edge a -> b, in the xy plane.
// The perturbed point lies on no line through two distinct points, so it is inside exactly one
// of two triangles sharing an edge, and inside no zero-area triangle. E(q') = E(q) - e (by - ay) +
// e^2 (bx - ax): when E(q) is exactly zero the first nonzero coefficient decides.
int perturbed_side(const Vec3d& a, const Vec3d& b, double qx, double qy) {
  const int s = orient2d(a.x, a.y, b.x, b.y, qx, qy);
  if (s != 0) return s;
  if (a.y != b.y) return a.y > b.y ? 1 : -1;
  if (a.x != b.x) return b.x > a.x ? 1 : -1;
  return 0;
}

// ---------------------------------------------------------------------------------------------
// Triangles in lattice space and the conservative overlap test.

Vec3d sub(const Vec3d& a, const Vec3d& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
Vec3d cross(const Vec3d& a, const Vec3d& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
double dot(const Vec3d& a, const Vec3d& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}

struct Triangle {
  Vec3d v[3];
  Vec3d lo, hi;  // bounds (exact)
  double scale;  // largest coordinate magnitude
};

Triangle make_triangle(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  Triangle t{{a, b, c}, a, a, 0};
  for (const Vec3d& p : t.v) {
    for (int i = 0; i < 3; ++i) {
      t.lo[i] = std::min(t.lo[i], p[i]);
      t.hi[i] = std::max(t.hi[i], p[i]);
      t.scale = std::max(t.scale, std::fabs(p[i]));
    }
  }
  return t;
}

// Relative slack of the separating-axis tests. Each projection is a 3-term dot product (error at
// most 3.4e-16 |axis|_1 * magnitude), so separation is only declared when it is certain; voxels
// within ~1e-12 * magnitude of a triangle count as touched (erring toward touched is safe: it
// only removes voxels from I^d and O^d, or hides a stray voxel in check_within_cover).
constexpr double kTouchSlack = 1e-12;

bool separated_on_axis(const Triangle& t, const Vec3d& axis, const Vec3d& centre,
                       double magnitude) {
  const double axis_norm = std::fabs(axis.x) + std::fabs(axis.y) + std::fabs(axis.z);
  if (!(axis_norm > 0)) return false;
  const double p0 = dot(axis, t.v[0]), p1 = dot(axis, t.v[1]), p2 = dot(axis, t.v[2]);
  const double pc = dot(axis, centre);
  const double radius = 0.5 * axis_norm;
  const double tol = kTouchSlack * axis_norm * magnitude;
  const double lo = std::min({p0, p1, p2}), hi = std::max({p0, p1, p2});
  return lo - pc > radius + tol || pc - hi > radius + tol;
}

// Whether the closed triangle meets the closed voxel box [i,i+1]x[j,j+1]x[k,k+1]; conservative
// (see kTouchSlack). The 13 axes of the separating axis theorem; a rounded axis is still an axis,
// so rounding in the axes themselves cannot cause a wrong "separated".
bool triangle_meets_voxel(const Triangle& t, int64_t i, int64_t j, int64_t k) {
  const Vec3d lo{double(i), double(j), double(k)};
  for (int a = 0; a < 3; ++a)
    if (t.hi[a] < lo[a] || t.lo[a] > lo[a] + 1) return false;  // exact: bounds are exact
  const Vec3d centre{lo.x + 0.5, lo.y + 0.5, lo.z + 0.5};
  const double magnitude =
      std::max({t.scale, std::fabs(centre.x), std::fabs(centre.y), std::fabs(centre.z)}) + 1;
  const Vec3d e[3] = {sub(t.v[1], t.v[0]), sub(t.v[2], t.v[1]), sub(t.v[0], t.v[2])};
  if (separated_on_axis(t, cross(e[0], e[1]), centre, magnitude)) return false;
  for (const Vec3d& d : e) {
    if (separated_on_axis(t, {0, d.z, -d.y}, centre, magnitude)) return false;
    if (separated_on_axis(t, {-d.z, 0, d.x}, centre, magnitude)) return false;
    if (separated_on_axis(t, {d.y, -d.x, 0}, centre, magnitude)) return false;
  }
  return true;
}

int64_t clamp_index(double v, int64_t lo, int64_t hi) {
  if (!(v > double(lo))) return lo;  // also NaN
  if (v > double(hi)) return hi;
  return int64_t(v);
}

using Index3 = std::array<int64_t, 3>;

// Calls f(c) for a superset of the cells (cell c covers [c * cell, (c + 1) * cell] per axis,
// inclusive cell range [clip_lo, clip_hi]) that the closed triangle meets: its bounding box cut to
// the slab around its plane along the dominant normal axis, column by column. `cell` is 1 (voxels)
// or 8 (bricks). The slab is widened by the largest deviation of the vertices from the computed
// plane, so a badly rounded normal (slivers) only widens the candidate set.
template <class F>
void for_each_candidate_cell(const Triangle& t, double cell, const Index3& clip_lo,
                             const Index3& clip_hi, F&& f) {
  Index3 lo, hi;
  for (int a = 0; a < 3; ++a) {
    lo[a] = clamp_index(std::ceil(t.lo[a] / cell) - 1, clip_lo[a], clip_hi[a] + 1);
    hi[a] = clamp_index(std::floor(t.hi[a] / cell), clip_lo[a] - 1, clip_hi[a]);
    if (lo[a] > hi[a]) return;
  }
  const Vec3d n = cross(sub(t.v[1], t.v[0]), sub(t.v[2], t.v[0]));
  int d = 0;
  for (int a = 1; a < 3; ++a)
    if (std::fabs(n[a]) > std::fabs(n[d])) d = a;
  const int a1 = (d + 1) % 3, a2 = (d + 2) % 3;
  Index3 c;
  if (!(std::fabs(n[d]) > 0) || !std::isfinite(n[d])) {
    for (c[2] = lo[2]; c[2] <= hi[2]; ++c[2])
      for (c[1] = lo[1]; c[1] <= hi[1]; ++c[1])
        for (c[0] = lo[0]; c[0] <= hi[0]; ++c[0]) f(c);
    return;
  }
  const double g1 = -n[a1] / n[d], g2 = -n[a2] / n[d];  // |g| <= 1
  const Vec3d& o = t.v[0];
  auto plane = [&](double x1, double x2) { return o[d] + g1 * (x1 - o[a1]) + g2 * (x2 - o[a2]); };
  double deviation = 0;
  for (const Vec3d& p : t.v) deviation = std::max(deviation, std::fabs(plane(p[a1], p[a2]) - p[d]));
  const double slack = deviation * (1 + 1e-9) + 1e-9 * (1 + t.scale + cell);
  const double g_lo = cell * (std::min(g1, 0.0) + std::min(g2, 0.0));
  const double g_hi = cell * (std::max(g1, 0.0) + std::max(g2, 0.0));
  for (c[a2] = lo[a2]; c[a2] <= hi[a2]; ++c[a2]) {
    for (c[a1] = lo[a1]; c[a1] <= hi[a1]; ++c[a1]) {
      const double z = plane(double(c[a1]) * cell, double(c[a2]) * cell);
      const double z_lo = std::max(z + g_lo - slack, t.lo[d]);
      const double z_hi = std::min(z + g_hi + slack, t.hi[d]);
      if (z_lo > z_hi) continue;
      const int64_t k_lo = clamp_index(std::ceil(z_lo / cell) - 1, lo[d], hi[d] + 1);
      const int64_t k_hi = clamp_index(std::floor(z_hi / cell), lo[d] - 1, hi[d]);
      for (c[d] = k_lo; c[d] <= k_hi; ++c[d]) f(c);
    }
  }
}

// The meshes in lattice coordinates (double), quads split along their 0-2 diagonal.
struct LatticeMesh {
  std::vector<Vec3d> vertices;
  std::vector<std::array<uint32_t, 3>> triangles;
};

std::vector<LatticeMesh> to_lattice(const std::vector<Mesh>& meshes, const Grid& grid) {
  std::vector<LatticeMesh> out;
  out.reserve(meshes.size());
  for (const Mesh& mesh : meshes) {
    throw_if_error(validate(mesh));
    LatticeMesh& lm = out.emplace_back();
    lm.vertices.resize(mesh.vertex_count());
    for (size_t v = 0; v < mesh.vertex_count(); ++v)
      lm.vertices[v] = grid.lattice_from_world(mesh.vertex(v));
    lm.triangles.reserve(mesh.triangle_count() + 2 * mesh.quad_count());
    for (size_t t = 0; t < mesh.triangle_count(); ++t)
      lm.triangles.push_back(
          {mesh.triangles[3 * t], mesh.triangles[3 * t + 1], mesh.triangles[3 * t + 2]});
    for (size_t q = 0; q < mesh.quad_count(); ++q) {
      const uint32_t* v = &mesh.quads[4 * q];
      lm.triangles.push_back({v[0], v[1], v[2]});
      lm.triangles.push_back({v[0], v[2], v[3]});
    }
    for (const auto& tri : lm.triangles) {
      for (const uint32_t v : tri) {
        const Vec3d& p = lm.vertices[v];
        if (!(std::fabs(p.x) <= kMaxLatticeCoordinate && std::fabs(p.y) <= kMaxLatticeCoordinate &&
              std::fabs(p.z) <= kMaxLatticeCoordinate)) {
          throw Error(StatusCode::kInvalidArgument,
                      "verify: mesh '" + mesh.name + "' vertex " + std::to_string(v) +
                          " is more than 2^60 voxels from the grid origin");
        }
      }
    }
  }
  return out;
}

template <class F>
void for_each_triangle(const std::vector<LatticeMesh>& meshes, F&& f) {
  for (const LatticeMesh& m : meshes)
    for (const auto& tri : m.triangles)
      f(make_triangle(m.vertices[tri[0]], m.vertices[tri[1]], m.vertices[tri[2]]));
}

// ---------------------------------------------------------------------------------------------
// Dense bitmaps over a voxel box: rows along x packed in 64-bit words, rows ordered by y then z.

class BoxBits {
 public:
  explicit BoxBits(const Index3& size)
      : nx_(size[0]),
        ny_(size[1]),
        nz_(size[2]),
        words_per_row_((size[0] + 63) / 64),
        words_(size_t(words_per_row_ * ny_ * nz_), 0) {
    const int64_t tail = nx_ - 64 * (words_per_row_ - 1);
    tail_mask_ = tail == 64 ? ~uint64_t{0} : (uint64_t{1} << tail) - 1;
  }
  int64_t words_per_row() const { return words_per_row_; }
  int64_t ny() const { return ny_; }
  int64_t nz() const { return nz_; }
  size_t word_count() const { return words_.size(); }
  size_t row(int64_t y, int64_t z) const { return size_t((z * ny_ + y) * words_per_row_); }
  uint64_t& word(size_t w) { return words_[w]; }
  uint64_t word(size_t w) const { return words_[w]; }
  // The valid bits of word w (all but the padding past nx at the end of each row).
  uint64_t valid_mask(size_t w) const {
    return int64_t(w % size_t(words_per_row_)) == words_per_row_ - 1 ? tail_mask_ : ~uint64_t{0};
  }
  bool test(int64_t x, int64_t y, int64_t z) const {
    return (words_[row(y, z) + size_t(x >> 6)] >> (x & 63)) & 1u;
  }
  void set(int64_t x, int64_t y, int64_t z) {
    words_[row(y, z) + size_t(x >> 6)] |= uint64_t{1} << (x & 63);
  }
  void flip(int64_t x, int64_t y, int64_t z) {
    words_[row(y, z) + size_t(x >> 6)] ^= uint64_t{1} << (x & 63);
  }
  uint64_t count() const {
    uint64_t n = 0;
    for (const uint64_t w : words_) n += uint64_t(std::popcount(w));
    return n;
  }

 private:
  int64_t nx_, ny_, nz_, words_per_row_;
  std::vector<uint64_t> words_;
  uint64_t tail_mask_;
};

struct VoxelBox {
  Index3 lo;    // lattice index of the box's first voxel
  Index3 size;  // voxels per axis
  Index3 hi() const { return {lo[0] + size[0] - 1, lo[1] + size[1] - 1, lo[2] + size[2] - 1}; }
};

uint64_t checked_voxel_count(const VoxelBox& box, uint64_t max_voxels, const char* what) {
  for (int a = 0; a < 3; ++a) {
    if (box.size[a] < 1 || box.size[a] > kMaxGridDim + 2)
      throw Error(StatusCode::kInvalidArgument, std::string(what) + ": box size " +
                                                    std::to_string(box.size[a]) + " on axis " +
                                                    "xyz"[a] + " is outside [1, 2^20 + 2]");
  }
  const uint64_t n = uint64_t(box.size[0]) * uint64_t(box.size[1]) * uint64_t(box.size[2]);
  if (n > max_voxels)
    throw Error(StatusCode::kResourceExhausted,
                std::string(what) + ": the checked box has " + std::to_string(n) +
                    " voxels, over the limit of " + std::to_string(max_voxels));
  return n;
}

// Lowest k in [k_min, k_max] whose centre (q, k + 0.5) is strictly above the plane of t at q, or
// k_max + 1. `sigma` is the sign of t's projected area (nonzero). Exact: orient3d per probe, the
// double estimate of the crossing depth only chooses the first probe.
int64_t first_centre_above(const Triangle& t, int sigma, double qx, double qy, int64_t k_min,
                           int64_t k_max) {
  auto above = [&](int64_t k) {
    return sigma * orient3d(t.v[0], t.v[1], t.v[2], {qx, qy, double(k) + 0.5}) > 0;
  };
  // The crossing lies in [lo.z, hi.z]: below that range nothing is above, beyond it all is.
  int64_t lo = clamp_index(std::floor(t.lo.z - 0.5) - 1, k_min, k_max + 1);
  int64_t hi = clamp_index(std::ceil(t.hi.z - 0.5) + 1, k_min, k_max + 1);
  if (lo >= hi) return lo;
  // Estimate of the depth from the plane equation, clamped into the triangle's z range.
  const Vec3d n = cross(sub(t.v[1], t.v[0]), sub(t.v[2], t.v[0]));
  double depth = t.v[0].z - (n.x * (qx - t.v[0].x) + n.y * (qy - t.v[0].y)) / n.z;
  if (!std::isfinite(depth)) depth = 0.5 * (t.lo.z + t.hi.z);
  depth = std::clamp(depth, t.lo.z, t.hi.z);
  const int64_t guess = clamp_index(std::floor(depth + 0.5), lo, hi - 1);
  // Invariant: the answer is in [lo, hi]; every k < lo is not above, hi is above or k_max + 1.
  if (above(guess)) {
    if (guess == lo || !above(guess - 1)) return guess;
    hi = guess - 1;
  } else {
    lo = guess + 1;
  }
  while (lo < hi) {
    const int64_t mid = lo + (hi - lo) / 2;
    if (above(mid)) {
      hi = mid;
    } else {
      lo = mid + 1;
    }
  }
  return lo;
}

struct BoxClasses {
  BoxBits touched;
  BoxBits parity;  // centre inside by crossing parity (meaningful where not touched)
};

BoxClasses classify_box(const std::vector<LatticeMesh>& meshes, const VoxelBox& box) {
  BoxClasses out{BoxBits(box.size), BoxBits(box.size)};
  const Index3 hi = box.hi();
  for_each_triangle(meshes, [&](const Triangle& t) {
    // Touched voxels.
    for_each_candidate_cell(t, 1.0, box.lo, hi, [&](const Index3& c) {
      const int64_t x = c[0] - box.lo[0], y = c[1] - box.lo[1], z = c[2] - box.lo[2];
      if (!out.touched.test(x, y, z) && triangle_meets_voxel(t, c[0], c[1], c[2]))
        out.touched.set(x, y, z);
    });
    // Crossings of the column lines x = i + 0.5, y = j + 0.5 (perturbed by (e, e^2)). Each one
    // flips the parity of every centre above it: mark the flip at the first such voxel.
    const int sigma = orient2d(t.v[0].x, t.v[0].y, t.v[1].x, t.v[1].y, t.v[2].x, t.v[2].y);
    if (sigma == 0) return;  // zero projected area: the perturbed line misses it
    // Columns whose centre can be in the closed projection (widened by one for rounding).
    const int64_t i_lo = clamp_index(std::floor(t.lo.x - 0.5), box.lo[0], hi[0] + 1);
    const int64_t i_hi = clamp_index(std::ceil(t.hi.x - 0.5), box.lo[0] - 1, hi[0]);
    const int64_t j_lo = clamp_index(std::floor(t.lo.y - 0.5), box.lo[1], hi[1] + 1);
    const int64_t j_hi = clamp_index(std::ceil(t.hi.y - 0.5), box.lo[1] - 1, hi[1]);
    for (int64_t j = j_lo; j <= j_hi; ++j) {
      const double qy = double(j) + 0.5;
      for (int64_t i = i_lo; i <= i_hi; ++i) {
        const double qx = double(i) + 0.5;
        if (perturbed_side(t.v[0], t.v[1], qx, qy) != sigma ||
            perturbed_side(t.v[1], t.v[2], qx, qy) != sigma ||
            perturbed_side(t.v[2], t.v[0], qx, qy) != sigma)
          continue;
        const int64_t k = first_centre_above(t, sigma, qx, qy, box.lo[2], hi[2]);
        if (k <= hi[2]) out.parity.flip(i - box.lo[0], j - box.lo[1], k - box.lo[2]);
      }
    }
  });
  // Prefix XOR along z turns flips into parities, 64 columns per word.
  const size_t plane_words = size_t(out.parity.words_per_row() * out.parity.ny());
  for (size_t w = plane_words; w < out.parity.word_count(); ++w)
    out.parity.word(w) ^= out.parity.word(w - plane_words);
  return out;
}

bool valid_k(int k) {
  return k == 6 || k == 18 || k == 26;
}

std::string voxel_string(const std::array<int64_t, 3>& v) {
  return "(" + std::to_string(v[0]) + ", " + std::to_string(v[1]) + ", " + std::to_string(v[2]) +
         ")";
}

// Occluded fills within one word (Kogge-Stone): the bits of `free` connected to `seeds` along x.
uint64_t fill_up(uint64_t g, uint64_t p) {
  g |= p & (g << 1);
  p &= p << 1;
  g |= p & (g << 2);
  p &= p << 2;
  g |= p & (g << 4);
  p &= p << 4;
  g |= p & (g << 8);
  p &= p << 8;
  g |= p & (g << 16);
  p &= p << 16;
  g |= p & (g << 32);
  return g;
}
uint64_t fill_down(uint64_t g, uint64_t p) {
  g |= p & (g >> 1);
  p &= p >> 1;
  g |= p & (g >> 2);
  p &= p >> 2;
  g |= p & (g >> 4);
  p &= p >> 4;
  g |= p & (g >> 8);
  p &= p >> 8;
  g |= p & (g >> 16);
  p &= p >> 16;
  g |= p & (g >> 32);
  return g;
}

// The bit of `targets` nearest to a bit of `sources` (both nonzero in the word).
int nearest_bit(uint64_t targets, uint64_t sources) {
  for (int d = 0; d < 64; ++d) {
    const uint64_t m = targets & ((sources << d) | (sources >> d));
    if (m) return std::countr_zero(m);
  }
  return std::countr_zero(targets);
}

struct FillResult {
  bool leaked = false;
  size_t word = 0;
  int bit = 0;
};

// Breadth-first k-fill over the words of `reached` (initially the sources, a subset of
// `passable`) through `passable`, stopping at the first bit of `targets` reached. Each word is
// processed when it has pending bits: its x-runs within `passable` are filled at once, then the new
// front is spread to the x-adjacent words and the neighbouring rows (dilated by one along x where k
// allows).
FillResult flood_fill(BoxBits& reached, const BoxBits& passable, const BoxBits& targets, int k) {
  const size_t wpr = size_t(reached.words_per_row());
  const int64_t ny = reached.ny(), nz = reached.nz();
  std::vector<uint64_t> pending(reached.word_count(), 0);
  std::vector<size_t> queue;
  for (size_t w = 0; w < reached.word_count(); ++w) {
    if (reached.word(w)) {
      pending[w] = reached.word(w);
      queue.push_back(w);
    }
  }
  FillResult leak;
  auto seed = [&](size_t w, uint64_t bits) {
    bits &= passable.word(w) & ~reached.word(w);
    if (!bits) return false;
    reached.word(w) |= bits;
    if (const uint64_t hit = bits & targets.word(w)) {
      leak = {true, w, std::countr_zero(hit)};
      return true;
    }
    if (!pending[w]) queue.push_back(w);
    pending[w] |= bits;
    return false;
  };
  struct RowStep {
    int dy, dz;
    bool dilate;
  };
  std::vector<RowStep> steps;
  for (int dz = -1; dz <= 1; ++dz) {
    for (int dy = -1; dy <= 1; ++dy) {
      const int nonzero = (dy != 0) + (dz != 0);
      if (nonzero == 0) continue;
      if (k == 6 && nonzero == 1) steps.push_back({dy, dz, false});
      if (k == 18) steps.push_back({dy, dz, nonzero == 1});
      if (k == 26) steps.push_back({dy, dz, true});
    }
  }
  size_t head = 0;
  while (head < queue.size()) {
    if (head > (size_t{1} << 20) && head * 2 > queue.size()) {
      queue.erase(queue.begin(), queue.begin() + std::ptrdiff_t(head));
      head = 0;
    }
    const size_t w = queue[head++];
    const uint64_t pend = pending[w];
    pending[w] = 0;
    if (!pend) continue;
    const uint64_t f = passable.word(w);
    const uint64_t run = fill_up(pend, f) | fill_down(pend, f);
    const uint64_t fresh = run & ~reached.word(w);
    reached.word(w) |= run;
    if (const uint64_t hit = fresh & targets.word(w)) {
      return {true, w, nearest_bit(hit, pend)};
    }
    const uint64_t front = pend | fresh;
    const size_t wx = w % wpr;
    const size_t row = w / wpr;
    const int64_t y = int64_t(row % size_t(ny)), z = int64_t(row / size_t(ny));
    const uint64_t carry_up = front >> 63, carry_down = front << 63;
    if (wx + 1 < wpr && carry_up && seed(w + 1, carry_up)) return leak;
    if (wx > 0 && carry_down && seed(w - 1, carry_down)) return leak;
    const uint64_t dilated = front | (front << 1) | (front >> 1);
    for (const RowStep& s : steps) {
      if (y + s.dy < 0 || y + s.dy >= ny || z + s.dz < 0 || z + s.dz >= nz) continue;
      const size_t n = reached.row(y + s.dy, z + s.dz) + wx;
      if (seed(n, s.dilate ? dilated : front)) return leak;
      if (s.dilate) {
        if (wx + 1 < wpr && carry_up && seed(n + 1, carry_up)) return leak;
        if (wx > 0 && carry_down && seed(n - 1, carry_down)) return leak;
      }
    }
  }
  return leak;
}

// Brick keys for hash maps: 21 bits per axis (brick coordinates are below 2^17, offset by 2^20
// so that small negative coordinates are fine).
uint64_t brick_key(int64_t bx, int64_t by, int64_t bz) {
  constexpr int64_t kOffset = int64_t{1} << 20;
  return uint64_t(bz + kOffset) << 42 | uint64_t(by + kOffset) << 21 | uint64_t(bx + kOffset);
}

struct KeyHash {
  size_t operator()(uint64_t k) const { return size_t((k * 0x9E3779B97F4A7C15ull) >> 17); }
};

// ---------------------------------------------------------------------------------------------
// Exact closed segment/triangle intersection for the tunnel check. Every decision is the sign of
// an exact predicate, so "meets" is neither conservative nor optimistic: it is the truth for the
// closed segment and the closed (possibly zero-area) triangle.

// Closed segment [p, q] against closed segment [u, v] in the coordinate plane (a0, a1), either
// possibly a single point; the four points are known to be collinear when all four signs are 0.
bool segments_meet_2d(const Vec3d& p, const Vec3d& q, const Vec3d& u, const Vec3d& v, int a0,
                      int a1) {
  auto orient = [&](const Vec3d& a, const Vec3d& b, const Vec3d& c) {
    return orient2d(a[a0], a[a1], b[a0], b[a1], c[a0], c[a1]);
  };
  // x lies in the bounding box of [a, b] (exact; with x collinear, that is x on the segment).
  auto within = [&](const Vec3d& a, const Vec3d& b, const Vec3d& x) {
    return std::min(a[a0], b[a0]) <= x[a0] && x[a0] <= std::max(a[a0], b[a0]) &&
           std::min(a[a1], b[a1]) <= x[a1] && x[a1] <= std::max(a[a1], b[a1]);
  };
  const int d1 = orient(u, v, p), d2 = orient(u, v, q), d3 = orient(p, q, u), d4 = orient(p, q, v);
  if (d1 * d2 < 0 && d3 * d4 < 0) return true;
  return (d1 == 0 && within(u, v, p)) || (d2 == 0 && within(u, v, q)) ||
         (d3 == 0 && within(p, q, u)) || (d4 == 0 && within(p, q, v));
}

// Closed segment against closed triangle in the coordinate plane (a0, a1). A zero-area projected
// triangle is the union of its edges, so only a positive-area one gets the point-inside test.
bool segment_meets_triangle_2d(const Vec3d& p, const Vec3d& q, const Triangle& t, int a0, int a1) {
  const Vec3d& a = t.v[0];
  const Vec3d& b = t.v[1];
  const Vec3d& c = t.v[2];
  const int area = orient2d(a[a0], a[a1], b[a0], b[a1], c[a0], c[a1]);
  if (area != 0) {
    auto inside = [&](const Vec3d& x) {
      return area * orient2d(a[a0], a[a1], b[a0], b[a1], x[a0], x[a1]) >= 0 &&
             area * orient2d(b[a0], b[a1], c[a0], c[a1], x[a0], x[a1]) >= 0 &&
             area * orient2d(c[a0], c[a1], a[a0], a[a1], x[a0], x[a1]) >= 0;
    };
    if (inside(p) || inside(q)) return true;
  }
  return segments_meet_2d(p, q, a, b, a0, a1) || segments_meet_2d(p, q, b, c, a0, a1) ||
         segments_meet_2d(p, q, c, a, a0, a1);
}

// Whether the closed segment [p, q] (p != q) meets the closed triangle t. `side_p` and `side_q`
// are orient3d(t, p) and orient3d(t, q), which the caller has at hand.
bool segment_meets_triangle(const Vec3d& p, const Vec3d& q, int side_p, int side_q,
                            const Triangle& t) {
  if (side_p * side_q > 0) return false;  // both strictly on one side of the plane
  const Vec3d& a = t.v[0];
  const Vec3d& b = t.v[1];
  const Vec3d& c = t.v[2];
  const int e0 = orient3d(p, q, a, b), e1 = orient3d(p, q, b, c), e2 = orient3d(p, q, c, a);
  if (side_p != 0 || side_q != 0) {
    // The triangle has positive area (a zero-area one gives side 0 everywhere) and the line pq
    // meets its plane in a single point, which lies on the segment. That point is in the closed
    // triangle iff the line passes no edge on the wrong side: the three signs do not disagree.
    return (e0 >= 0 && e1 >= 0 && e2 >= 0) || (e0 <= 0 && e1 <= 0 && e2 <= 0);
  }
  // Both ends on the plane, or a zero-area triangle. The edge signs all vanish iff the five points
  // are coplanar (with a zero-area triangle, one of the three pairs spans its line unless it is a
  // point, and a point is coplanar with any line). Coplanar sets meet iff their projections meet
  // in every coordinate plane: each projection preserves a meeting, and at least one of them is
  // injective on the common plane.
  if (e0 != 0 || e1 != 0 || e2 != 0) return false;
  return segment_meets_triangle_2d(p, q, t, 1, 2) && segment_meets_triangle_2d(p, q, t, 2, 0) &&
         segment_meets_triangle_2d(p, q, t, 0, 1);
}

// Half of the k-neighbourhood (offsets later in z, y, x order), so each pair is visited once.
std::vector<Index3> half_neighbourhood(int k) {
  std::vector<Index3> offsets;
  for (int64_t dz = -1; dz <= 1; ++dz)
    for (int64_t dy = -1; dy <= 1; ++dy)
      for (int64_t dx = -1; dx <= 1; ++dx) {
        const int nonzero = (dx != 0) + (dy != 0) + (dz != 0);
        const bool later = dz > 0 || (dz == 0 && (dy > 0 || (dy == 0 && dx > 0)));
        if (!later) continue;
        if ((k == 6 && nonzero == 1) || (k == 18 && nonzero <= 2) || k == 26)
          offsets.push_back({dx, dy, dz});
      }
  return offsets;
}

// The voxels of the grid whose centres lie in t's bounding box grown by one voxel: every
// neighbour pair whose segment can reach the triangle has both centres there. Empty: lo > hi.
void tunnel_candidate_range(const Triangle& t, const Grid& grid, Index3& lo, Index3& hi) {
  for (int a = 0; a < 3; ++a) {
    // Centre i + 0.5 in [t.lo - 1, t.hi + 1]. Past 2^52 the +-1.5 may round, but the grid clip
    // then decides anyway (grid indices are below 2^20).
    lo[a] = clamp_index(std::ceil(t.lo[a] - 1.5), 0, grid.dims[a]);
    hi[a] = clamp_index(std::floor(t.hi[a] + 0.5), -1, grid.dims[a] - 1);
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------

namespace verify_detail {
int orient2d(double ax, double ay, double bx, double by, double cx, double cy) {
  return topovox::orient2d(ax, ay, bx, by, cx, cy);
}
int orient3d(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& p) {
  return topovox::orient3d(a, b, c, p);
}
bool triangle_meets_voxel(const std::array<Vec3d, 3>& triangle, int64_t i, int64_t j, int64_t k) {
  return topovox::triangle_meets_voxel(make_triangle(triangle[0], triangle[1], triangle[2]), i, j,
                                       k);
}
}  // namespace verify_detail

VoxelClassification classify_voxels(const std::vector<Mesh>& closed_meshes, const Grid& grid,
                                    const std::array<int64_t, 3>& lo,
                                    const std::array<int64_t, 3>& size, uint64_t max_voxels) {
  throw_if_error(validate(grid));
  for (int a = 0; a < 3; ++a) {
    if (lo[a] < -(int64_t{1} << 24) || lo[a] > (int64_t{1} << 24))
      throw Error(StatusCode::kInvalidArgument, std::string("classify_voxels: lo.") + "xyz"[a] +
                                                    " = " + std::to_string(lo[a]) +
                                                    " is outside [-2^24, 2^24]");
  }
  const VoxelBox box{lo, size};
  const uint64_t n = checked_voxel_count(box, max_voxels, "classify_voxels");
  const std::vector<LatticeMesh> meshes = to_lattice(closed_meshes, grid);
  const BoxClasses bits = classify_box(meshes, box);
  VoxelClassification out;
  out.lo = lo;
  out.size = size;
  out.classes.resize(size_t(n));
  size_t index = 0;
  for (int64_t z = 0; z < size[2]; ++z)
    for (int64_t y = 0; y < size[1]; ++y)
      for (int64_t x = 0; x < size[0]; ++x)
        out.classes[index++] = bits.touched.test(x, y, z)  ? VoxelClass::kTouched
                               : bits.parity.test(x, y, z) ? VoxelClass::kInside
                                                           : VoxelClass::kOutside;
  return out;
}

SeparationReport check_separation(const std::vector<Mesh>& closed_meshes, const VoxelSet& result,
                                  int k, uint64_t max_voxels) {
  if (!valid_k(k))
    throw Error(StatusCode::kInvalidArgument,
                "check_separation: k = " + std::to_string(k) + " is not 6, 18 or 26");
  const Grid& grid = result.grid();
  throw_if_error(validate(grid));
  const VoxelBox box{{-1, -1, -1}, {grid.dims[0] + 2, grid.dims[1] + 2, grid.dims[2] + 2}};
  checked_voxel_count(box, max_voxels, "check_separation");
  const std::vector<LatticeMesh> meshes = to_lattice(closed_meshes, grid);

  BoxClasses classes = classify_box(meshes, box);
  // In place: parity becomes I^d (untouched, inside), touched becomes O^d (untouched, outside).
  BoxBits& inside = classes.parity;
  BoxBits& outside = classes.touched;
  for (size_t w = 0; w < inside.word_count(); ++w) {
    const uint64_t untouched = ~outside.word(w) & inside.valid_mask(w);
    const uint64_t parity = inside.word(w);
    inside.word(w) = parity & untouched;
    outside.word(w) = ~parity & untouched;
  }
  SeparationReport report;
  report.k = k;
  report.inside_voxels = inside.count();
  report.outside_voxels = outside.count();

  BoxBits passable(box.size);  // free: not in the result
  for (size_t w = 0; w < passable.word_count(); ++w) passable.word(w) = passable.valid_mask(w);
  const Index3 hi = box.hi();
  result.for_each_voxel([&](int64_t i, int64_t j, int64_t l) {
    if (i < box.lo[0] || i > hi[0] || j < box.lo[1] || j > hi[1] || l < box.lo[2] || l > hi[2])
      return;
    const int64_t x = i - box.lo[0], y = j - box.lo[1], z = l - box.lo[2];
    passable.word(passable.row(y, z) + size_t(x >> 6)) &= ~(uint64_t{1} << (x & 63));
  });

  const std::string ks = std::to_string(k);
  if (report.inside_voxels == 0 || report.outside_voxels == 0) {
    report.separating = true;
    report.message = std::string("nothing to separate: ") +
                     (report.inside_voxels == 0 ? "no voxel is wholly inside (I^d is empty)"
                                                : "no voxel is wholly outside (O^d is empty)");
    return report;
  }
  // The fill starts at the free voxels of O^d.
  BoxBits& reached = outside;
  for (size_t w = 0; w < reached.word_count(); ++w) reached.word(w) &= passable.word(w);
  const FillResult fill = flood_fill(reached, passable, inside, k);
  if (!fill.leaked) {
    report.separating = true;
    report.message = ks + "-separating: no " + ks + "-path of free voxels joins the " +
                     std::to_string(report.inside_voxels) + " voxels wholly inside to the " +
                     std::to_string(report.outside_voxels) + " wholly outside";
    return report;
  }
  const size_t wpr = size_t(reached.words_per_row());
  const size_t row = fill.word / wpr;
  report.leak = {box.lo[0] + int64_t(fill.word % wpr) * 64 + fill.bit,
                 box.lo[1] + int64_t(row % size_t(reached.ny())),
                 box.lo[2] + int64_t(row / size_t(reached.ny()))};
  report.separating = false;
  report.message = "not " + ks + "-separating: voxel " + voxel_string(report.leak) +
                   " is wholly inside, not in the result, and joined by a " + ks +
                   "-path of non-result voxels to a voxel wholly outside";
  return report;
}

CoverReport check_within_cover(const std::vector<Mesh>& meshes, const VoxelSet& result) {
  const Grid& grid = result.grid();
  throw_if_error(validate(grid));
  const std::vector<LatticeMesh> lattice = to_lattice(meshes, grid);
  const std::vector<Brick> bricks = result.sorted_bricks();
  CoverReport report;
  if (bricks.empty()) return report;

  std::unordered_map<uint64_t, uint32_t, KeyHash> brick_index;
  brick_index.reserve(bricks.size());
  Index3 lo{bricks[0].coord.x, bricks[0].coord.y, bricks[0].coord.z}, hi = lo;
  for (size_t b = 0; b < bricks.size(); ++b) {
    const Index3 c{bricks[b].coord.x, bricks[b].coord.y, bricks[b].coord.z};
    brick_index.emplace(brick_key(c[0], c[1], c[2]), uint32_t(b));
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], c[a]);
      hi[a] = std::max(hi[a], c[a]);
    }
  }
  // Bin the triangles into the result's bricks only (sparse, however large the grid): pairs of
  // (brick, triangle id), the id counting triangles over all meshes in order.
  std::vector<std::pair<uint32_t, uint64_t>> pairs;
  uint64_t id = 0;
  for_each_triangle(lattice, [&](const Triangle& t) {
    for_each_candidate_cell(t, double(kBrickSize), lo, hi, [&](const Index3& c) {
      const auto it = brick_index.find(brick_key(c[0], c[1], c[2]));
      if (it != brick_index.end()) pairs.emplace_back(it->second, id);
    });
    ++id;
  });
  std::sort(pairs.begin(), pairs.end());
  std::vector<uint64_t> first_id{0};  // first triangle id of each mesh
  for (const LatticeMesh& m : lattice) first_id.push_back(first_id.back() + m.triangles.size());
  auto triangle = [&](uint64_t tid) {
    const size_t m =
        size_t(std::upper_bound(first_id.begin(), first_id.end(), tid) - first_id.begin() - 1);
    const LatticeMesh& mesh = lattice[m];
    const auto& tri = mesh.triangles[size_t(tid - first_id[m])];
    return make_triangle(mesh.vertices[tri[0]], mesh.vertices[tri[1]], mesh.vertices[tri[2]]);
  };

  size_t p = 0;
  for (size_t b = 0; b < bricks.size(); ++b) {
    const Brick& brick = bricks[b];
    std::array<uint64_t, 8> uncovered = brick.mask;
    const int64_t bx = int64_t(brick.coord.x) * kBrickSize,
                  by = int64_t(brick.coord.y) * kBrickSize,
                  bz = int64_t(brick.coord.z) * kBrickSize;
    for (; p < pairs.size() && pairs[p].first == b; ++p) {
      const Triangle t = triangle(pairs[p].second);
      for (int lz = 0; lz < kBrickSize; ++lz) {
        uint64_t w = uncovered[size_t(lz)];
        while (w) {
          const int bit = std::countr_zero(w);
          w &= w - 1;
          if (triangle_meets_voxel(t, bx + (bit & 7), by + (bit >> 3), bz + lz))
            uncovered[size_t(lz)] &= ~(uint64_t{1} << bit);
        }
      }
    }
    for (int lz = 0; lz < kBrickSize; ++lz) {
      const uint64_t w = uncovered[size_t(lz)];
      if (!w) continue;
      if (report.stray_voxels == 0) {
        const int bit = std::countr_zero(w);
        report.first_stray = {bx + (bit & 7), by + (bit >> 3), bz + lz};
      }
      report.stray_voxels += uint64_t(std::popcount(w));
    }
  }
  return report;
}

int64_t max_voxels_per_column(const VoxelSet& result, int axis) {
  if (axis < 0 || axis > 2)
    throw Error(StatusCode::kInvalidArgument,
                "max_voxels_per_column: axis = " + std::to_string(axis) + " is not 0, 1 or 2");
  const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
  std::unordered_map<uint64_t, int64_t, KeyHash> columns;
  int64_t best = 0;
  for (const Brick& brick : result.sorted_bricks()) {
    const Index3 base{int64_t(brick.coord.x) * kBrickSize, int64_t(brick.coord.y) * kBrickSize,
                      int64_t(brick.coord.z) * kBrickSize};
    // Count per column of the brick first, then add the 64 local counts to the global columns.
    std::array<int, 64> local{};
    for (int lz = 0; lz < kBrickSize; ++lz) {
      uint64_t w = brick.mask[size_t(lz)];
      while (w) {
        const int bit = std::countr_zero(w);
        w &= w - 1;
        const int l[3] = {bit & 7, bit >> 3, lz};
        ++local[size_t(l[a1] + 8 * l[a2])];
      }
    }
    for (int c = 0; c < 64; ++c) {
      if (!local[size_t(c)]) continue;
      const uint64_t key = uint64_t(base[a1] + (c & 7)) << 32 | uint64_t(base[a2] + (c >> 3));
      int64_t& n = columns[key];
      n += local[size_t(c)];
      best = std::max(best, n);
    }
  }
  return best;
}

namespace {

template <class Index>
uint64_t count_components(const std::vector<Brick>& bricks, int k) {
  std::unordered_map<uint64_t, uint32_t, KeyHash> brick_index;
  brick_index.reserve(bricks.size());
  // First voxel index of each brick and of each of its z-words, for ranks of set bits.
  std::vector<Index> first(bricks.size() * 8);
  Index total = 0;
  for (size_t b = 0; b < bricks.size(); ++b) {
    brick_index.emplace(brick_key(bricks[b].coord.x, bricks[b].coord.y, bricks[b].coord.z),
                        uint32_t(b));
    for (int lz = 0; lz < 8; ++lz) {
      first[b * 8 + size_t(lz)] = total;
      total = Index(total + Index(std::popcount(bricks[b].mask[size_t(lz)])));
    }
  }
  std::vector<Index> parent(total);
  for (Index i = 0; i < total; ++i) parent[i] = i;
  auto find = [&](Index x) {
    while (parent[x] != x) {
      parent[x] = parent[parent[x]];
      x = parent[x];
    }
    return x;
  };
  uint64_t components = total;
  // Neighbours later in (z, y, x) order: half of the k-neighbourhood.
  std::vector<std::array<int, 3>> offsets;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int nonzero = (dx != 0) + (dy != 0) + (dz != 0);
        const bool later = dz > 0 || (dz == 0 && (dy > 0 || (dy == 0 && dx > 0)));
        if (!later) continue;
        if ((k == 6 && nonzero == 1) || (k == 18 && nonzero <= 2) || k == 26)
          offsets.push_back({dx, dy, dz});
      }
  auto rank = [&](size_t b, int lx, int ly, int lz) {
    const int bit = Brick::bit(lx, ly);
    const uint64_t below = bricks[b].mask[size_t(lz)] & ((uint64_t{1} << bit) - 1);
    return Index(first[b * 8 + size_t(lz)] + Index(std::popcount(below)));
  };
  for (size_t b = 0; b < bricks.size(); ++b) {
    const BrickCoord& bc = bricks[b].coord;
    // The 27 bricks around this one (-1 when absent).
    std::array<int64_t, 27> around;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const auto it = brick_index.find(brick_key(bc.x + dx, bc.y + dy, bc.z + dz));
          around[size_t((dz + 1) * 9 + (dy + 1) * 3 + (dx + 1))] =
              it == brick_index.end() ? -1 : int64_t(it->second);
        }
    for (int lz = 0; lz < 8; ++lz) {
      uint64_t w = bricks[b].mask[size_t(lz)];
      while (w) {
        const int bit = std::countr_zero(w);
        w &= w - 1;
        const int lx = bit & 7, ly = bit >> 3;
        const Index self = rank(b, lx, ly, lz);
        for (const auto& o : offsets) {
          int nx = lx + o[0], ny = ly + o[1], nz = lz + o[2];
          const int sx = nx < 0 ? -1 : (nx > 7 ? 1 : 0), sy = ny < 0 ? -1 : (ny > 7 ? 1 : 0),
                    sz = nz < 0 ? -1 : (nz > 7 ? 1 : 0);
          const int64_t nb = around[size_t((sz + 1) * 9 + (sy + 1) * 3 + (sx + 1))];
          if (nb < 0) continue;
          nx -= 8 * sx;
          ny -= 8 * sy;
          nz -= 8 * sz;
          if (!bricks[size_t(nb)].test(nx, ny, nz)) continue;
          const Index ra = find(self), rb = find(rank(size_t(nb), nx, ny, nz));
          if (ra != rb) {
            parent[std::max(ra, rb)] = std::min(ra, rb);
            --components;
          }
        }
      }
    }
  }
  return components;
}

}  // namespace

uint64_t connected_components(const VoxelSet& result, int k) {
  if (!valid_k(k))
    throw Error(StatusCode::kInvalidArgument,
                "connected_components: k = " + std::to_string(k) + " is not 6, 18 or 26");
  const std::vector<Brick> bricks = result.sorted_bricks();
  uint64_t voxels = 0;
  for (const Brick& b : bricks) voxels += uint64_t(b.count());
  if (voxels < (uint64_t{1} << 32)) return count_components<uint32_t>(bricks, k);
  return count_components<uint64_t>(bricks, k);
}

TunnelReport check_tunnel_free(const std::vector<Mesh>& meshes, const VoxelSet& result, int k) {
  if (!valid_k(k))
    throw Error(StatusCode::kInvalidArgument,
                "check_tunnel_free: k = " + std::to_string(k) + " is not 6, 18 or 26");
  const Grid& grid = result.grid();
  throw_if_error(validate(grid));
  const std::vector<LatticeMesh> lattice = to_lattice(meshes, grid);
  const std::vector<Index3> offsets = half_neighbourhood(k);

  // Count the candidate (triangle, pair) checks first, so that an oversized job is refused
  // before any work (a 2-triangle quad across a 2^11 grid already needs ~10^11).
  constexpr uint64_t kMaxChecks = uint64_t{1} << 31;
  uint64_t checks = 0;
  for_each_triangle(lattice, [&](const Triangle& t) {
    Index3 lo, hi;
    tunnel_candidate_range(t, grid, lo, hi);
    uint64_t n = offsets.size();
    for (int a = 0; a < 3; ++a) n = hi[a] < lo[a] ? 0 : n * uint64_t(hi[a] - lo[a] + 1);
    checks += n;  // n < 13 * 2^60 and checks <= 2^31 before: no overflow
    if (checks > kMaxChecks)
      throw Error(StatusCode::kResourceExhausted,
                  "check_tunnel_free: over " + std::to_string(kMaxChecks) +
                      " segment checks (triangles spanning many voxels); use a coarser grid");
  });

  const VoxelLookup in_result(result);
  TunnelReport report;
  report.k = k;
  report.tunnel_free = true;
  report.segments_checked = checks;
  const std::string ks = std::to_string(k);
  size_t mesh_index = 0;
  for (const LatticeMesh& mesh : lattice) {
    for (size_t ti = 0; ti < mesh.triangles.size(); ++ti) {
      const auto& tri = mesh.triangles[ti];
      const Triangle t =
          make_triangle(mesh.vertices[tri[0]], mesh.vertices[tri[1]], mesh.vertices[tri[2]]);
      Index3 lo, hi;
      tunnel_candidate_range(t, grid, lo, hi);
      auto centre = [](const Index3& v) {
        return Vec3d{double(v[0]) + 0.5, double(v[1]) + 0.5, double(v[2]) + 0.5};
      };
      Index3 v;
      for (v[2] = lo[2]; v[2] <= hi[2]; ++v[2]) {
        for (v[1] = lo[1]; v[1] <= hi[1]; ++v[1]) {
          for (v[0] = lo[0]; v[0] <= hi[0]; ++v[0]) {
            const Vec3d p = centre(v);
            const int side_p = orient3d(t.v[0], t.v[1], t.v[2], p);
            for (const Index3& o : offsets) {
              const Index3 n{v[0] + o[0], v[1] + o[1], v[2] + o[2]};
              if (n[0] >= grid.dims[0] || n[1] >= grid.dims[1] || n[2] >= grid.dims[2] ||
                  n[0] < 0 || n[1] < 0)
                continue;  // pairs of grid voxels only (offsets never lower z)
              // The geometry first: few segments meet a triangle, and only those need lookups.
              const Vec3d q = centre(n);
              const int side_q = orient3d(t.v[0], t.v[1], t.v[2], q);
              if (!segment_meets_triangle(p, q, side_p, side_q, t)) continue;
              if (in_result.contains(v[0], v[1], v[2]) || in_result.contains(n[0], n[1], n[2]))
                continue;
              report.tunnel_free = false;
              report.a = v;
              report.b = n;
              report.message = "the segment joining the centres of " + voxel_string(v) + " and " +
                               voxel_string(n) + ", both outside the result, meets triangle " +
                               std::to_string(ti) + " of mesh " + std::to_string(mesh_index) +
                               " ('" + meshes[mesh_index].name + "')";
              return report;
            }
          }
        }
      }
    }
    ++mesh_index;
  }
  report.message = "no segment joining the centres of two " + ks +
                   "-neighbouring voxels outside the result meets the surface; " +
                   std::to_string(checks) + " segments checked";
  return report;
}

}  // namespace topovox
