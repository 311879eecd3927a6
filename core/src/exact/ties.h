// The tie rule of the infinitesimal perturbation (paper section 3.2) and the piece ranges a
// crossing of a lattice line gives.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace topovox::detail {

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

// Whether lattice coordinate w is next to a piece end (TieKind::kNear: k is that end) or clearly
// inside piece k = floor(w) (kNone).
enum class TieKind { kNone, kNear };
inline TieKind tie_kind(double w, int64_t& k) {
  const double f = std::floor(w);
  const double frac = w - f, tol = tie_tolerance(w);
  if (frac > tol && frac < 1 - tol) {
    k = int64_t(f);
    return TieKind::kNone;
  }
  k = int64_t(frac <= tol ? f : f + 1);
  return TieKind::kNear;
}

}  // namespace topovox::detail
