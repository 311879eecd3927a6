// The 2D rasterizer: each 1D target as families of lattice lines (crossings found exactly per
// segment, owners by position along the line, ties by the perturbation rule), foam-2d as short
// pieces per candidate pixel, fills by pixel-centre scanlines, wide strokes as filled outlines.
// Marks go into one shared bitmap with atomic ORs (and a last-path index with atomic max), so the
// result does not depend on the order work runs in.
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <numbers>

#include "exact/expansion.h"
#include "raster2d/segment_crossings.h"

namespace topovox::raster2d {

namespace {

using detail::Crossing;
using detail::Curve;

// One family of parallel target lines n.p = offset + k (k a multiple of k_step). Along a line the
// pieces are [m, m + 1) * spacing of the coordinate `along` (0: x, 1: y); L is the line's
// direction of increasing `along`. owners() lists the pixels a piece belongs to.
enum class Owner : uint8_t {
  kRowArm,       // crosshair horizontal arm: y = k + 1/2, pixel (m, k)
  kColumnArm,    // crosshair vertical arm: x = k + 1/2, pixel (k, m)
  kMainDiag,     // x - y = k, pixel (m, m - k)
  kAntiDiag,     // x + y = k, pixel (m, k - m - 1)
  kDiamondMain,  // x - y = k + 1/2, half-pixel pieces: the pixel of the piece's midpoint
  kDiamondAnti,  // x + y = k + 1/2
  kRowEdge,      // y = k: pixels (m, k - 1) and (m, k)
  kColumnEdge,   // x = k: pixels (k - 1, m) and (k, m)
};

struct Family {
  double nx, ny, offset;
  int64_t k_step;
  int along;
  double spacing;
  double lx, ly;
  Owner owner;
};

constexpr Family kRowArms{0, 1, 0.5, 1, 0, 1, 1, 0, Owner::kRowArm};
constexpr Family kColumnArms{1, 0, 0.5, 1, 1, 1, 0, 1, Owner::kColumnArm};
constexpr Family kMainDiags{1, -1, 0, 1, 0, 1, 1, 1, Owner::kMainDiag};
constexpr Family kAntiDiags{1, 1, 0, 1, 0, 1, 1, -1, Owner::kAntiDiag};
constexpr Family kEvenMainDiags{1, -1, 0, 2, 0, 1, 1, 1, Owner::kMainDiag};
constexpr Family kEvenAntiDiags{1, 1, 0, 2, 0, 1, 1, -1, Owner::kAntiDiag};
constexpr Family kDiamondMains{1, -1, 0.5, 1, 0, 0.5, 1, 1, Owner::kDiamondMain};
constexpr Family kDiamondAntis{1, 1, 0.5, 1, 0, 0.5, 1, -1, Owner::kDiamondAnti};
constexpr Family kRowEdges{0, 1, 0, 1, 0, 1, 1, 0, Owner::kRowEdge};
constexpr Family kColumnEdges{1, 0, 0, 1, 1, 1, 0, 1, Owner::kColumnEdge};

struct FamilySet {
  const Family* f[4];
  int n;
};

FamilySet families_of(Target2D t) {
  switch (t) {
    case Target2D::kCrosshair:
      return {{&kRowArms, &kColumnArms}, 2};
    case Target2D::kCrossDiagonal:
      return {{&kMainDiags, &kAntiDiags}, 2};
    case Target2D::kDiamond:
      return {{&kDiamondMains, &kDiamondAntis}, 2};
    case Target2D::kSquare:
      return {{&kRowEdges, &kColumnEdges}, 2};
    case Target2D::kSingleDiagonal:
      return {{&kEvenMainDiags, &kEvenAntiDiags}, 2};
    case Target2D::kTunnelFree8:
      return {{&kRowArms, &kColumnArms, &kMainDiags, &kAntiDiags}, 4};
    default:
      return {{}, 0};
  }
}

int64_t floor_i(double v) {
  return int64_t(std::floor(v));
}

// The image's marks: a bitmap of 8x8-pixel tiles, one 64-bit word each (bit 8 * (y % 8) + x % 8),
// so that steps along a curve in x or in y mostly stay in one word; and optionally the last path
// index + 1 per pixel (atomic max). A Marks is a view: either of one shared bitmap set with atomic
// ORs, or of a bitmap private to a worker thread (plain ORs; the bitmaps are ORed together at the
// end), so the result never depends on the order work runs in.
class Marks {
 public:
  Marks(int w, int h, uint64_t* bits, bool atomic, uint32_t* index)
      : w_(w), h_(h), tiles_x_((size_t(w) + 7) / 8), bits_(bits), atomic_(atomic), index_(index) {}
  static size_t words(int w, int h) { return ((size_t(w) + 7) / 8) * ((size_t(h) + 7) / 8); }
  __attribute__((always_inline)) void mark(int64_t x, int64_t y, uint32_t path) {
    if (x < 0 || y < 0 || x >= w_ || y >= h_) return;
    uint64_t& word = bits_[size_t(y >> 3) * tiles_x_ + size_t(x >> 3)];
    const uint64_t bit = uint64_t{1} << ((y & 7) * 8 + (x & 7));
    if (!atomic_) {
      word |= bit;
    } else {
      std::atomic_ref<uint64_t> a(word);
      if (!(a.load(std::memory_order_relaxed) & bit)) a.fetch_or(bit, std::memory_order_relaxed);
    }
    if (index_) set_index(size_t(y) * size_t(w_) + size_t(x), path);
  }
  // Pixels [x0, x1] of row y.
  void mark_span(int64_t y, int64_t x0, int64_t x1, uint32_t path) {
    if (y < 0 || y >= h_) return;
    x0 = std::max<int64_t>(x0, 0);
    x1 = std::min<int64_t>(x1, w_ - 1);
    if (x0 > x1) return;
    uint64_t* row = &bits_[size_t(y >> 3) * tiles_x_];
    const int shift = int(y & 7) * 8;
    for (int64_t tx = x0 >> 3; tx <= x1 >> 3; ++tx) {
      const int64_t lo = std::max(x0, tx * 8) - tx * 8, hi = std::min(x1, tx * 8 + 7) - tx * 8;
      const uint64_t m = (((uint64_t{1} << (hi + 1)) - 1) & ~((uint64_t{1} << lo) - 1)) << shift;
      if (atomic_)
        std::atomic_ref<uint64_t>(row[tx]).fetch_or(m, std::memory_order_relaxed);
      else
        row[tx] |= m;
    }
    if (index_)
      for (int64_t x = x0; x <= x1; ++x) set_index(size_t(y) * size_t(w_) + size_t(x), path);
  }
  // The 8 bits of row y in tile column tx (bit i: pixel 8 tx + i).
  unsigned row_bits(int y, size_t tx) const {
    return unsigned(bits_[size_t(y >> 3) * tiles_x_ + tx] >> ((y & 7) * 8)) & 0xFFu;
  }
  uint64_t tile(int y, size_t tx) const { return bits_[size_t(y >> 3) * tiles_x_ + tx]; }
  int width() const { return w_; }
  int height() const { return h_; }
  size_t tiles_x() const { return tiles_x_; }
  uint32_t index_at(int x, int y) const { return index_[size_t(y) * size_t(w_) + size_t(x)]; }

 private:
  void set_index(size_t p, uint32_t path) {
    std::atomic_ref<uint32_t> a(index_[p]);
    uint32_t cur = a.load(std::memory_order_relaxed);
    while (cur < path + 1 && !a.compare_exchange_weak(cur, path + 1, std::memory_order_relaxed)) {
    }
  }
  int w_, h_;
  size_t tiles_x_;
  uint64_t* bits_;
  bool atomic_;
  uint32_t* index_;
};

// Which side of a piece end `b` (along the line) the crossing belongs to: +1 the later piece,
// -1 the earlier, 0 both. Straight segments decide exactly; curves conservatively.
int tie_side(const Family& f, const Curve& c, const Crossing& x, double b) {
  const double v = f.along == 0 ? x.p.x : x.p.y;
  if (x.at_end || !c.straight) {
    if (x.at_end) {
      if (v != b) return v > b ? 1 : -1;
    } else if (std::abs(v - b) > 1e-8 * std::max(1.0, std::abs(v))) {
      return v > b ? 1 : -1;
    } else {
      return 0;  // a curve crossing within float error of a piece end: both owners
    }
  } else {
    if (std::abs(v - b) > 1e-6 * std::max(1.0, std::abs(v))) return v > b ? 1 : -1;
    // Exact: sign(v - b) = sign((v0 - b) * uD + (level - u0) * vD) * sign(uD) on the line
    // p0 + t D, with u = n.p and v the coordinate along.
    using topovox::detail::exact::Expansion;
    const Expansion dx = Expansion::difference(c.p1.x, c.p0.x);
    const Expansion dy = Expansion::difference(c.p1.y, c.p0.y);
    const Expansion ud = dx * f.nx + dy * f.ny;
    const Expansion u0 = Expansion(c.p0.x) * f.nx + Expansion(c.p0.y) * f.ny;
    const double v0 = f.along == 0 ? c.p0.x : c.p0.y;
    const Expansion& vd = f.along == 0 ? dx : dy;
    const Expansion level(f.offset + double(x.k));
    const int s = (Expansion::difference(v0, b) * ud + (level - u0) * vd).sign() * ud.sign();
    if (s != 0) return s;
  }
  // Exactly on the end: the perturbation d = (e, e^2) moves the crossing along L by
  // (L.d) - (n.d)(L.T)/(n.T); the sign of its leading term picks the piece.
  const Point t = detail::tangent_at(c, x.t);
  const double nt = f.nx * t.x + f.ny * t.y, lt = f.lx * t.x + f.ly * t.y;
  if (nt == 0) return 0;
  const double c1 = f.lx * nt - f.nx * lt;
  if (c1 != 0) return (c1 > 0) == (nt > 0) ? 1 : -1;
  const double c2 = f.ly * nt - f.ny * lt;
  if (c2 != 0) return (c2 > 0) == (nt > 0) ? 1 : -1;
  return 0;
}

template <Owner kOwner>
inline void mark_piece(int64_t k, int64_t m, Marks& marks, uint32_t path) {
  switch (kOwner) {
    case Owner::kRowArm:
      marks.mark(m, k, path);
      break;
    case Owner::kColumnArm:
      marks.mark(k, m, path);
      break;
    case Owner::kMainDiag:
      marks.mark(m, m - k, path);
      break;
    case Owner::kAntiDiag:
      marks.mark(m, k - m - 1, path);
      break;
    case Owner::kDiamondMain:
    case Owner::kDiamondAnti: {
      const double xm = (double(m) + 0.5) * 0.5;
      const double level = double(k) + 0.5;
      const double ym = kOwner == Owner::kDiamondMain ? xm - level : level - xm;
      marks.mark(floor_i(xm), floor_i(ym), path);
      break;
    }
    case Owner::kRowEdge:
      marks.mark(m, k - 1, path);
      marks.mark(m, k, path);
      break;
    case Owner::kColumnEdge:
      marks.mark(k - 1, m, path);
      marks.mark(k, m, path);
      break;
  }
}

bool is_point(const Segment& s) {
  const int n = s.kind == SegmentKind::kLine ? 2 : s.kind == SegmentKind::kCubic ? 4 : 3;
  for (int k = 1; k < n; ++k)
    if (s.p[size_t(k)].x != s.p[0].x || s.p[size_t(k)].y != s.p[0].y) return false;
  return true;
}

// Line levels k of a family whose lines can reach the image.
void level_range(const Family& f, int w, int h, int64_t& k_min, int64_t& k_max) {
  // u = n.p over the image box [0, w] x [0, h].
  double lo = 0, hi = 0;
  const double xs[2] = {0, double(w)}, ys[2] = {0, double(h)};
  lo = hi = f.nx * xs[0] + f.ny * ys[0];
  for (double x : xs)
    for (double y : ys) {
      lo = std::min(lo, f.nx * x + f.ny * y);
      hi = std::max(hi, f.nx * x + f.ny * y);
    }
  k_min = floor_i(lo - f.offset) - 1;
  k_max = floor_i(hi - f.offset) + 1;
}

template <Owner kOwner>
uint64_t rasterize_family_as(const Family& f, const Curve& c, Marks& marks, uint32_t path,
                             double t_lo = 0, double t_hi = 1) {
  int64_t k_min, k_max;
  level_range(f, marks.width(), marks.height(), k_min, k_max);
  const double scale = 1 / f.spacing;  // 1 or 2: exact
  return detail::for_each_crossing(
      c, f.nx, f.ny, f.offset, f.k_step, k_min, k_max,
      [&](const Crossing& x) __attribute__((always_inline)) {
        const double v = f.along == 0 ? x.p.x : x.p.y;
        const double scaled = v * scale;
        // The nearest piece end, and whether the crossing is (nearly) on it.
        const double nearest_d = std::floor(scaled + 0.5);
        const double b = nearest_d * f.spacing;
        if (std::abs(v - b) <= 1e-6 * std::max(1.0, std::abs(v))) [[unlikely]] {
          const int64_t nearest = int64_t(nearest_d);
          const int s = tie_side(f, c, x, b);
          if (s >= 0) mark_piece<kOwner>(x.k, nearest, marks, path);
          if (s <= 0) mark_piece<kOwner>(x.k, nearest - 1, marks, path);
          return;
        }
        mark_piece<kOwner>(x.k, floor_i(scaled), marks, path);
      },
      t_lo, t_hi);
}

uint64_t rasterize_family(const Family& f, const Curve& c, Marks& marks, uint32_t path) {
  switch (f.owner) {
    case Owner::kRowArm:
      return rasterize_family_as<Owner::kRowArm>(f, c, marks, path);
    case Owner::kColumnArm:
      return rasterize_family_as<Owner::kColumnArm>(f, c, marks, path);
    case Owner::kMainDiag:
      return rasterize_family_as<Owner::kMainDiag>(f, c, marks, path);
    case Owner::kAntiDiag:
      return rasterize_family_as<Owner::kAntiDiag>(f, c, marks, path);
    case Owner::kDiamondMain:
      return rasterize_family_as<Owner::kDiamondMain>(f, c, marks, path);
    case Owner::kDiamondAnti:
      return rasterize_family_as<Owner::kDiamondAnti>(f, c, marks, path);
    case Owner::kRowEdge:
      return rasterize_family_as<Owner::kRowEdge>(f, c, marks, path);
    case Owner::kColumnEdge:
      return rasterize_family_as<Owner::kColumnEdge>(f, c, marks, path);
  }
  return 0;
}

// The crosshair's two arm families on a polynomial curve, skipping the crossings the other family
// is sure to find. On a sub-arc where the curve is x-major (|y'| <= |x'|, so x is monotone), a
// crossing of a row arm y = j + 1/2 at x_h in column m marks (m, j); if the sub-arc also reaches
// the column's centre line x = m + 1/2, it meets it within |x_h - (m + 1/2)| < 1/2 of y = j + 1/2,
// i.e. on the column arm of the same pixel, which the column family marks (a crossing there near
// a piece end is a tie, whose conservative rule keeps this pixel too). So row arms are needed only
// where the sub-arc has not yet reached, or has passed, its first and last column centre lines
// (with half a column to spare); symmetrically for column arms on y-major sub-arcs. This halves
// the root finding on long curves and changes no pixel.
uint64_t rasterize_crosshair_arms(const Curve& c, Marks& marks, uint32_t path) {
  // Sub-arcs between the roots of x' - y' and x' + y'.
  double dX[3] = {c.X[1], 2 * c.X[2], 3 * c.X[3]}, dY[3] = {c.Y[1], 2 * c.Y[2], 3 * c.Y[3]};
  if (c.degree < 3) dX[2] = dY[2] = 0;
  if (c.degree < 2) dX[1] = dY[1] = 0;
  double split[6];
  int n = 0;
  split[n++] = 0;
  for (double sgn : {-1.0, 1.0}) {
    double r[2];
    const int nr = detail::quadratic_roots_in_unit(dX[2] + sgn * dY[2], dX[1] + sgn * dY[1],
                                                   dX[0] + sgn * dY[0], r);
    for (int i = 0; i < nr; ++i) split[n++] = r[i];
  }
  split[n++] = 1;
  for (int i = 1; i < n; ++i)  // insertion sort of at most 6
    for (int j = i; j > 0 && split[j - 1] > split[j]; --j) std::swap(split[j - 1], split[j]);
  auto x_at = [&](double t, int axis) {
    const double* P = axis == 0 ? c.X : c.Y;
    return ((P[3] * t + P[2]) * t + P[1]) * t + P[0];
  };
  // The parameter where the monotone coordinate `axis` reaches v on [ta, tb] (bisection: the
  // margins make precision irrelevant).
  auto solve_axis = [&](double ta, double tb, int axis, double v) {
    const bool rising = x_at(tb, axis) > x_at(ta, axis);
    for (int i = 0; i < 64; ++i) {
      const double tm = 0.5 * (ta + tb);
      if ((x_at(tm, axis) < v) == rising)
        ta = tm;
      else
        tb = tm;
    }
    return 0.5 * (ta + tb);
  };
  uint64_t count = 0;
  for (int i = 0; i + 1 < n; ++i) {
    const double ta = split[i], tb = split[i + 1];
    if (!(tb > ta)) continue;
    const double tm = 0.5 * (ta + tb);
    const double dx = (dX[2] * tm + dX[1]) * tm + dX[0], dy = (dY[2] * tm + dY[1]) * tm + dY[0];
    const int major = std::abs(dx) >= std::abs(dy) ? 0 : 1;  // 0: x-major
    // The family along the major axis (column arms for x-major) runs over the whole sub-arc.
    if (major == 0)
      count += rasterize_family_as<Owner::kColumnArm>(kColumnArms, c, marks, path, ta, tb);
    else
      count += rasterize_family_as<Owner::kRowArm>(kRowArms, c, marks, path, ta, tb);
    // The other family only near the sub-arc's ends.
    const double va = x_at(ta, major), vb = x_at(tb, major);
    const double lo = std::min(va, vb), hi = std::max(va, vb);
    const double first = std::floor(lo + 1e-6 - 0.5) + 1.5;  // first centre line past lo
    const double last = std::ceil(hi - 1e-6 - 0.5) - 0.5;    // last one before hi
    auto other = [&](double t0, double t1) {
      if (!(t1 > t0)) return;
      if (major == 0)
        count += rasterize_family_as<Owner::kRowArm>(kRowArms, c, marks, path, t0, t1);
      else
        count += rasterize_family_as<Owner::kColumnArm>(kColumnArms, c, marks, path, t0, t1);
    };
    if (!(first <= last) || std::abs(dx) == std::abs(dy)) {
      other(ta, tb);
      continue;
    }
    const double t_first = solve_axis(ta, tb, major, first);
    const double t_last = solve_axis(ta, tb, major, last);
    other(ta, std::min(t_first, t_last));
    other(std::max(t_first, t_last), tb);
  }
  return count;
}

// foam-2d: points on a 1/1024 lattice in [1/8, 7/8] of the pixel or edge, from (seed, key).
double foam_fraction(uint64_t seed, int64_t a, int64_t b, uint64_t kind) {
  uint64_t h = seed * 0x9E3779B97F4A7C15ull ^ (uint64_t(a) * 0xBF58476D1CE4E5B9ull) ^
               (uint64_t(b) * 0x94D049BB133111EBull) ^ (kind * 0xD6E8FEB86659FD93ull);
  h ^= h >> 31;
  h *= 0x7FB5D329728EA185ull;
  h ^= h >> 27;
  h *= 0x81DADEF4BC2DD44Dull;
  h ^= h >> 33;
  return double(128 + h % 769) / 1024.0;
}

struct FoamPixel {
  Point inner;
  Point edge[4];  // bottom (y = j), right (x = i + 1), top (y = j + 1), left (x = i)
};

FoamPixel foam_pixel(uint64_t seed, int64_t i, int64_t j) {
  FoamPixel p;
  p.inner = {double(i) + foam_fraction(seed, i, j, 0), double(j) + foam_fraction(seed, i, j, 1)};
  // A horizontal edge y = j over [i, i + 1] is keyed (i, j, 2); a vertical edge x = i over
  // [j, j + 1] is keyed (i, j, 3): the neighbour across it computes the same point.
  p.edge[0] = {double(i) + foam_fraction(seed, i, j, 2), double(j)};
  p.edge[1] = {double(i + 1), double(j) + foam_fraction(seed, i + 1, j, 3)};
  p.edge[2] = {double(i) + foam_fraction(seed, i, j + 1, 2), double(j + 1)};
  p.edge[3] = {double(i), double(j) + foam_fraction(seed, i, j, 3)};
  return p;
}

uint64_t rasterize_foam(const Curve& c, uint64_t seed, Marks& marks, uint32_t path) {
  // Candidates: the pixels the curve touches (crossings of pixel edges, both sides, both pieces
  // near a corner), plus those of its end points.
  std::vector<std::pair<int64_t, int64_t>> cand;
  auto add = [&](int64_t i, int64_t j) {
    if (i >= 0 && j >= 0 && i < marks.width() && j < marks.height()) cand.emplace_back(i, j);
  };
  for (const Family* f : {&kRowEdges, &kColumnEdges}) {
    int64_t k_min, k_max;
    level_range(*f, marks.width(), marks.height(), k_min, k_max);
    detail::for_each_crossing(c, f->nx, f->ny, f->offset, 1, k_min, k_max, [&](const Crossing& x) {
      const double v = f->along == 0 ? x.p.x : x.p.y;
      const int64_t m = floor_i(v);
      const bool near_end = std::abs(v - std::round(v)) < 1e-6;
      const int64_t m0 = near_end ? int64_t(std::floor(v + 0.5)) - 1 : m,
                    m1 = near_end ? m0 + 1 : m;
      for (int64_t mm = m0; mm <= m1; ++mm)
        for (int64_t kk = x.k - 1; kk <= x.k; ++kk) f->along == 0 ? add(mm, kk) : add(kk, mm);
    });
  }
  add(floor_i(c.p0.x), floor_i(c.p0.y));
  add(floor_i(c.p1.x), floor_i(c.p1.y));
  std::sort(cand.begin(), cand.end());
  cand.erase(std::unique(cand.begin(), cand.end()), cand.end());
  uint64_t crossings = 0;
  for (const auto& [i, j] : cand) {
    const FoamPixel fp = foam_pixel(seed, i, j);
    bool hit = false;
    for (int e = 0; e < 4 && !hit; ++e) {
      const Point a = fp.inner, b = fp.edge[e];
      const double dx = b.x - a.x, dy = b.y - a.y;
      // The piece's line n.p = n.a with n = (-dy, dx), oriented with its first nonzero
      // component positive (the perturbation's convention).
      double nx = -dy, ny = dx;
      if (nx < 0 || (nx == 0 && ny < 0)) {
        nx = -nx;
        ny = -ny;
      }
      const double level = nx * a.x + ny * a.y;  // exact: 1/1024-lattice values
      crossings += detail::for_each_crossing(c, nx, ny, level, 1, 0, 0, [&](const Crossing& x) {
        const double s = ((x.p.x - a.x) * dx + (x.p.y - a.y) * dy) / (dx * dx + dy * dy);
        if (s >= -1e-9 && s <= 1 + 1e-9) hit = true;  // inclusive at the ends: conservative
      });
    }
    if (hit) marks.mark(i, j, path);
  }
  return crossings;
}

// ---- fills ----

struct RowCrossing {
  int64_t row;
  double x;
  int direction;
  bool operator<(const RowCrossing& o) const { return row != o.row ? row < o.row : x < o.x; }
};

// Collects the crossings of closed contours (open ones closed by a line) with the row centre
// lines y = j + 1/2.
void collect_rows(const std::vector<Contour>& contours, int height, std::vector<RowCrossing>& out) {
  auto add_curve = [&](const Curve& c) {
    detail::for_each_crossing(c, 0, 1, 0.5, 1, 0, height - 1, [&](const Crossing& x) {
      out.push_back({x.k, x.p.x, x.direction});
    });
  };
  for (const Contour& contour : contours) {
    if (contour.segments.empty()) continue;
    for (const Segment& s : contour.segments)
      if (!is_point(s)) add_curve(detail::make_curve(s));
    const Point a = contour.segments.back().end(), b = contour.segments.front().p[0];
    if (a.x != b.x || a.y != b.y) {
      Segment closing;
      closing.p[0] = a;
      closing.p[1] = b;
      add_curve(detail::make_curve(closing));
    }
  }
}

uint64_t fill_contours(const std::vector<Contour>& contours, FillRule rule, Marks& marks,
                       uint32_t path) {
  std::vector<RowCrossing> xs;
  collect_rows(contours, marks.height(), xs);
  std::sort(xs.begin(), xs.end());
  // Crossings at x count as left of a centre c iff x < c (the shape shifted by +e in x), so the
  // centres inside after crossing a and before crossing b are those in (x_a, x_b].
  size_t i = 0;
  while (i < xs.size()) {
    size_t j = i;
    int winding = 0;
    const int64_t row = xs[i].row;
    while (j < xs.size() && xs[j].row == row) {
      winding += xs[j].direction;
      const bool inside = rule == FillRule::kNonZero ? winding != 0 : (winding & 1) != 0;
      if (inside && j + 1 < xs.size() && xs[j + 1].row == row) {
        const double xa = xs[j].x, xb = xs[j + 1].x;
        const int64_t first = floor_i(xa - 0.5) + 1, last = floor_i(xb - 0.5);
        marks.mark_span(row, first, last, path);
      }
      ++j;
    }
    i = j;
  }
  return xs.size();
}

// ---- wide strokes: outline pieces, each filled on its own and united ----

Contour polygon(std::initializer_list<Point> pts) {
  Path p;
  bool first = true;
  for (const Point& q : pts) {
    if (first)
      move_to(p, q);
    else
      line_to(p, q);
    first = false;
  }
  close_contour(p);
  return p.contours.back();
}

Contour disc(Point c, double r) {
  Path p;
  arc_to(p, c, r, r, 0, 0, 2 * std::numbers::pi);
  close_contour(p);
  return p.contours.back();
}

Point unit_normal(Point t) {
  const double len = std::hypot(t.x, t.y);
  if (len == 0) return {0, 0};
  return {-t.y / len, t.x / len};
}

uint64_t stroke_outline(const Path& path, Marks& marks, uint32_t index) {
  const double h = 0.5 * path.stroke_width;
  uint64_t crossings = 0;
  auto fill_one = [&](const Contour& c) {
    crossings += fill_contours({c}, FillRule::kNonZero, marks, index);
  };
  for (const Contour& contour : path.contours) {
    std::vector<const Segment*> segs;
    for (const Segment& s : contour.segments)
      if (!is_point(s)) segs.push_back(&s);
    if (segs.empty()) {
      if (path.cap == LineCap::kRound && !contour.segments.empty())
        fill_one(disc(contour.segments[0].p[0], h));
      continue;
    }
    for (const Segment* s : segs) {
      const Curve c = detail::make_curve(*s);
      // Samples about every pixel of the control polygon: the offset curve is approximated by
      // the chords between offset samples; consecutive quads share their edge (same normal).
      double poly = 0;
      const int np = s->kind == SegmentKind::kLine ? 2 : s->kind == SegmentKind::kCubic ? 4 : 3;
      for (int k = 1; k < np; ++k)
        poly += std::hypot(s->p[size_t(k)].x - s->p[size_t(k - 1)].x,
                           s->p[size_t(k)].y - s->p[size_t(k - 1)].y);
      const int n = s->kind == SegmentKind::kLine ? 1 : std::clamp(int(std::ceil(poly)), 4, 4096);
      Point prev = c.p0, prev_n = unit_normal(detail::tangent_at(c, 0));
      for (int k = 1; k <= n; ++k) {
        const double t = double(k) / n;
        const Point q = k == n ? c.p1 : detail::point_at(c, t);
        const Point qn = unit_normal(detail::tangent_at(c, t));
        fill_one(polygon({{prev.x + h * prev_n.x, prev.y + h * prev_n.y},
                          {q.x + h * qn.x, q.y + h * qn.y},
                          {q.x - h * qn.x, q.y - h * qn.y},
                          {prev.x - h * prev_n.x, prev.y - h * prev_n.y}}));
        prev = q;
        prev_n = qn;
      }
    }
    // Round joins between segments (and at the start of a closed contour).
    for (size_t k = 1; k < segs.size(); ++k) fill_one(disc(segs[k]->p[0], h));
    if (contour.closed) {
      fill_one(disc(segs[0]->p[0], h));
      continue;
    }
    // Caps.
    const Curve first = detail::make_curve(*segs.front()), last = detail::make_curve(*segs.back());
    if (path.cap == LineCap::kRound) {
      fill_one(disc(first.p0, h));
      fill_one(disc(last.p1, h));
    } else if (path.cap == LineCap::kSquare) {
      for (int end = 0; end < 2; ++end) {
        const Curve& c = end == 0 ? first : last;
        const Point p = end == 0 ? c.p0 : c.p1;
        Point t = detail::tangent_at(c, end == 0 ? 0 : 1);
        const double len = std::hypot(t.x, t.y);
        if (len == 0) continue;
        t = {t.x / len * h * (end == 0 ? -1 : 1), t.y / len * h * (end == 0 ? -1 : 1)};
        const Point nrm{-t.y, t.x};
        fill_one(polygon({{p.x + nrm.x, p.y + nrm.y},
                          {p.x + nrm.x + t.x, p.y + nrm.y + t.y},
                          {p.x - nrm.x + t.x, p.y - nrm.y + t.y},
                          {p.x - nrm.x, p.y - nrm.y}}));
      }
    }
  }
  return crossings;
}

// One unit of parallel work: a segment's centre line, or a whole path's fill or wide stroke.
struct WorkItem {
  uint32_t path;
  int32_t contour;  // -1: the whole path (fill and/or wide stroke)
  uint32_t segment;
};

}  // namespace

RasterResult rasterize(const RasterInput& input, const RasterOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  throw_if_error(validate(input, options));
  if (options.cancel) options.cancel->check();
  RasterResult result;
  result.width = input.width;
  result.height = input.height;
  const size_t words = Marks::words(input.width, input.height);
  std::vector<uint64_t> bits(words, 0);
  std::vector<uint32_t> index(options.path_index ? size_t(input.width) * size_t(input.height) : 0);
  const int threads =
      options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency();
  // Private bitmaps per worker (no atomic read-modify-writes in the hot loop) while they cost at
  // most 64 MiB together; a shared atomic one otherwise, and with the path index.
  const bool private_bits =
      !options.path_index && words * 8 * size_t(threads) <= (size_t{64} << 20);
  tbb::enumerable_thread_specific<std::vector<uint64_t>> private_words;
  const Marks shared(input.width, input.height, bits.data(), true,
                     options.path_index ? index.data() : nullptr);

  const bool fill_all = options.target == Target2D::kCenter;
  std::vector<WorkItem> items;
  for (uint32_t p = 0; p < input.paths.size(); ++p) {
    const Path& path = input.paths[p];
    const bool thin_stroke = !fill_all && path.stroke && path.stroke_width < 1;
    if (fill_all || path.fill || (path.stroke && path.stroke_width >= 1))
      items.push_back({p, -1, 0});
    if (!thin_stroke) continue;
    for (int32_t c = 0; c < int32_t(path.contours.size()); ++c)
      for (uint32_t s = 0; s < path.contours[size_t(c)].segments.size(); ++s) {
        if (is_point(path.contours[size_t(c)].segments[s])) continue;
        items.push_back({p, c, s});
      }
  }
  result.stats.segments = 0;
  for (const Path& p : input.paths)
    for (const Contour& c : p.contours) result.stats.segments += c.segments.size();

  const FamilySet fams = families_of(options.target);
  std::atomic<uint64_t> crossings{0};
  std::atomic<bool> stop{false};
  auto run = [&](const WorkItem& item, Marks& marks) -> uint64_t {
    const Path& path = input.paths[item.path];
    if (item.contour < 0) {
      uint64_t n = 0;
      if (fill_all || path.fill)
        n += fill_contours(path.contours, path.fill_rule, marks, item.path);
      if (!fill_all && path.stroke && path.stroke_width >= 1)
        n += stroke_outline(path, marks, item.path);
      return n;
    }
    const Segment& s = path.contours[size_t(item.contour)].segments[item.segment];
    const Curve c = detail::make_curve(s);
    if (options.target == Target2D::kFoam)
      return rasterize_foam(c, options.foam_seed, marks, item.path);
    uint64_t n = 0;
    int f0 = 0;
    if (fams.n >= 2 && fams.f[0] == &kRowArms && fams.f[1] == &kColumnArms && !c.rational) {
      n += rasterize_crosshair_arms(c, marks, item.path);
      f0 = 2;
    }
    for (int f = f0; f < fams.n; ++f) n += rasterize_family(*fams.f[f], c, marks, item.path);
    return n;
  };

  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, items.size(), 16),
                      [&](const tbb::blocked_range<size_t>& r) {
                        if (stop.load(std::memory_order_relaxed)) return;
                        if (options.cancel && options.cancel->stop_requested()) {
                          stop = true;
                          return;
                        }
                        Marks marks = shared;
                        if (private_bits) {
                          std::vector<uint64_t>& mine = private_words.local();
                          if (mine.empty()) mine.assign(words, 0);
                          marks = Marks(input.width, input.height, mine.data(), false, nullptr);
                        }
                        uint64_t n = 0;
                        for (size_t i = r.begin(); i != r.end(); ++i) n += run(items[i], marks);
                        crossings.fetch_add(n, std::memory_order_relaxed);
                      });
  });
  if (options.cancel) options.cancel->check();
  if (stop) throw Error(StatusCode::kCancelled, "rasterize: cancelled");

  if (private_bits) {
    arena.execute([&] {
      tbb::parallel_for(tbb::blocked_range<size_t>(0, words, 4096),
                        [&](const tbb::blocked_range<size_t>& r) {
                          for (const std::vector<uint64_t>& mine : private_words)
                            for (size_t i = r.begin(); i != r.end(); ++i) bits[i] |= mine[i];
                        });
    });
  }
  const Marks& marks = shared;
  const auto t_list = std::chrono::steady_clock::now();
  result.stats.mark_seconds = std::chrono::duration<double>(t_list - t0).count();
  // The sparse list, row by row (blocks of rows in parallel, then concatenated in order).
  const int h = input.height;
  const int block = 64;
  const int blocks = (h + block - 1) / block;
  std::vector<std::vector<Pixel>> parts(static_cast<size_t>(blocks));
  std::vector<std::vector<uint32_t>> part_index(static_cast<size_t>(blocks));
  arena.execute([&] {
    tbb::parallel_for(0, blocks, [&](int b) {
      const int y0 = b * block, y1 = std::min(h, (b + 1) * block);
      size_t n = 0;
      for (int y = y0; y < y1; y += 8)
        for (size_t tx = 0; tx < marks.tiles_x(); ++tx)
          n += size_t(std::popcount(marks.tile(y, tx)));
      std::vector<Pixel>& out = parts[size_t(b)];
      out.resize(n);
      Pixel* o = out.data();
      for (int y = y0; y < y1; ++y)
        for (size_t tx = 0; tx < marks.tiles_x(); ++tx) {
          unsigned row = marks.row_bits(y, tx);
          while (row) {
            *o++ = {int(tx * 8) + std::countr_zero(row), y};
            row &= row - 1;
          }
        }
      if (options.path_index) {
        part_index[size_t(b)].reserve(n);
        for (const Pixel& p : out) part_index[size_t(b)].push_back(marks.index_at(p.x, p.y) - 1);
      }
    });
  });
  size_t total = 0;
  for (const auto& p : parts) total += p.size();
  result.pixels.reserve(total);
  for (const auto& p : parts) result.pixels.insert(result.pixels.end(), p.begin(), p.end());
  if (options.path_index) {
    result.path_of_pixel.reserve(total);
    for (const auto& p : part_index)
      result.path_of_pixel.insert(result.path_of_pixel.end(), p.begin(), p.end());
  }
  result.stats.crossings = crossings.load();
  const auto t_end = std::chrono::steady_clock::now();
  result.stats.list_seconds = std::chrono::duration<double>(t_end - t_list).count();
  result.stats.seconds = std::chrono::duration<double>(t_end - t0).count();
  return result;
}

}  // namespace topovox::raster2d
