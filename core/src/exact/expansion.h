// Exact signs of small polynomial expressions in doubles (orientations, plane sides), by
// floating-point expansion arithmetic: every intermediate value is an exact sum of doubles.
// Used where a hit lies on or next to a target piece's end; on lattice-aligned input (boxes, CAD,
// voxel art) that is most hits, so the terms live inline and every operation works in place.
#pragma once

#include <cmath>
#include <cstddef>
#include <vector>

namespace topovox::detail::exact {

// A nonoverlapping expansion: the exact value is the sum of the terms, in increasing magnitude.
class Expansion {
 public:
  Expansion() = default;
  explicit Expansion(double v) {
    if (v != 0) push(v);
  }
  Expansion(const Expansion& o) { assign(o); }
  Expansion& operator=(const Expansion& o) {
    if (this != &o) assign(o);
    return *this;
  }
  static Expansion difference(double a, double b);  // a - b, exactly
  Expansion operator+(const Expansion& o) const;
  Expansion operator-(const Expansion& o) const;
  Expansion operator*(const Expansion& o) const;
  Expansion operator*(double b) const;
  int sign() const;  // -1, 0 or 1, exact

 private:
  // Up to kInline terms inline (no allocation: the determinants of the engines' ties stay under
  // it); more spill to heap_, which then holds all of them.
  static constexpr size_t kInline = 24;
  double* data() { return heap_.empty() ? inline_ : heap_.data(); }
  const double* data() const { return heap_.empty() ? inline_ : heap_.data(); }
  void push(double v);
  void assign(const Expansion& o);
  void grow(double b);                            // adds b exactly, in place
  void add_scaled(const Expansion& e, double b);  // adds e * b exactly, in place

  size_t n_ = 0;
  double inline_[kInline];
  std::vector<double> heap_;
};

using Vec = Expansion[3];

// The exact sign of det[a, b, c] for 3-vectors of expansions.
int det3_sign(const Vec& a, const Vec& b, const Vec& c);

}  // namespace topovox::detail::exact
