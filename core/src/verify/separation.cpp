// k-separation (the paper's definition) on dense bitmaps of the grid: every voxel classified as
// touched, inside or outside exactly, then a word-parallel flood fill from the outside.
#include <algorithm>
#include <bit>
#include <cmath>
#include <string>
#include <vector>

#include "topovox/grid.h"
#include "topovox/status.h"
#include "topovox/verify.h"
#include "verify/predicates.h"
#include "verify/triangles.h"
#include "verify/voxel_keys.h"

namespace topovox {

using namespace verify_detail;

namespace {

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

}  // namespace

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

}  // namespace topovox
