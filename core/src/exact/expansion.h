// Exact signs of small polynomial expressions in doubles (orientations, plane sides), by
// floating-point expansion arithmetic: every intermediate value is an exact sum of doubles.
// Used only where a hit lies on or next to a target piece's end, so speed does not matter.
#pragma once

#include <cmath>
#include <vector>

namespace topovox::detail::exact {

// A nonoverlapping expansion: the exact value is the sum of the terms.
class Expansion {
 public:
  Expansion() = default;
  explicit Expansion(double v) {
    if (v != 0) terms_.push_back(v);
  }
  static Expansion difference(double a, double b);  // a - b, exactly
  Expansion operator+(const Expansion& o) const;
  Expansion operator-(const Expansion& o) const;
  Expansion operator*(const Expansion& o) const;
  Expansion operator*(double b) const;
  int sign() const;  // -1, 0 or 1, exact

 private:
  void grow(double b);  // adds b exactly
  std::vector<double> terms_;
};

using Vec = Expansion[3];

// The exact sign of det[a, b, c] for 3-vectors of expansions.
int det3_sign(const Vec& a, const Vec& b, const Vec& c);

}  // namespace topovox::detail::exact
