// The 1D targets on one path segment: each target as families of lattice lines, crossings found
// exactly per segment (segment_crossings.h), owners by position along the line, ties by the
// perturbation rule; the crosshair's two arm families skip the crossings the other is sure to
// find; foam-2d as short pieces per candidate pixel.
#include "raster2d/line_targets.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "exact/expansion.h"

namespace topovox::raster2d::detail {

namespace {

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
  const Point t = tangent_at(c, x.t);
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
  return for_each_crossing(
      c, f.nx, f.ny, f.offset, f.k_step, k_min, k_max,
      [&](const Crossing& x) __attribute__((always_inline)) {
        const double v = f.along == 0 ? x.p.x : x.p.y;
        const double scaled = v * scale;
        // The nearest piece end, and whether the crossing is (nearly) on it.
        const double nearest_d = std::floor(scaled + 0.5);
        const double b = nearest_d * f.spacing;
        if (std::abs(v - b) <= 1e-6 * std::max(1.0, std::abs(v))) [[unlikely]] {
          const int64_t nearest = floor_i(nearest_d);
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
    const int nr =
        quadratic_roots_in_unit(dX[2] + sgn * dY[2], dX[1] + sgn * dY[1], dX[0] + sgn * dY[0], r);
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

uint64_t rasterize_foam(const Curve& c, uint64_t seed, Marks& marks, uint32_t path,
                        WorkPoll& poll) {
  // Candidates: the pixels the curve touches (crossings of pixel edges, both sides, both pieces
  // near a corner), plus those of its end points.
  std::vector<std::pair<int64_t, int64_t>> cand;
  auto add = [&](int64_t i, int64_t j) {
    if (i >= 0 && j >= 0 && i < marks.width() && j < marks.height()) cand.emplace_back(i, j);
  };
  for (const Family* f : {&kRowEdges, &kColumnEdges}) {
    int64_t k_min, k_max;
    level_range(*f, marks.width(), marks.height(), k_min, k_max);
    for_each_crossing(c, f->nx, f->ny, f->offset, 1, k_min, k_max, [&](const Crossing& x) {
      const double v = f->along == 0 ? x.p.x : x.p.y;
      const int64_t m = floor_i(v);
      const bool near_end = std::abs(v - std::round(v)) < 1e-6;
      const int64_t m0 = near_end ? floor_i(v + 0.5) - 1 : m, m1 = near_end ? m0 + 1 : m;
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
    poll.add(4);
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
      crossings += for_each_crossing(c, nx, ny, level, 1, 0, 0, [&](const Crossing& x) {
        const double s = ((x.p.x - a.x) * dx + (x.p.y - a.y) * dy) / (dx * dx + dy * dy);
        if (s >= -1e-9 && s <= 1 + 1e-9) hit = true;  // inclusive at the ends: conservative
      });
    }
    if (hit) marks.mark(i, j, path);
  }
  return crossings;
}

}  // namespace

uint64_t rasterize_centre_line(const Curve& c, Target2D target, uint64_t foam_seed, Marks& marks,
                               uint32_t path, WorkPoll& poll) {
  if (target == Target2D::kFoam) return rasterize_foam(c, foam_seed, marks, path, poll);
  const FamilySet fams = families_of(target);
  uint64_t n = 0;
  int f0 = 0;
  if (fams.n >= 2 && fams.f[0] == &kRowArms && fams.f[1] == &kColumnArms && !c.rational) {
    n += rasterize_crosshair_arms(c, marks, path);
    f0 = 2;
  }
  for (int f = f0; f < fams.n; ++f) n += rasterize_family(*fams.f[f], c, marks, path);
  poll.add(n + 1);
  return n;
}

}  // namespace topovox::raster2d::detail
