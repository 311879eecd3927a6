// Expansion arithmetic (Shewchuk's error-free transformations: two-sum and the fused
// multiply-add two-product), written for the few exact decisions the engines make at ties.
#include "exact/expansion.h"

namespace topovox::detail::exact {

namespace {

inline void two_sum(double a, double b, double& x, double& y) {
  x = a + b;
  const double bv = x - a, av = x - bv;
  y = (a - av) + (b - bv);
}

inline void two_product(double a, double b, double& x, double& y) {
  x = a * b;
  y = std::fma(a, b, -x);
}

}  // namespace

void Expansion::grow(double b) {
  // Adds b to every term in order of increasing magnitude, keeping the rounding errors.
  std::vector<double> out;
  out.reserve(terms_.size() + 1);
  double q = b;
  for (double e : terms_) {
    double x, y;
    two_sum(q, e, x, y);
    if (y != 0) out.push_back(y);
    q = x;
  }
  if (q != 0) out.push_back(q);
  terms_ = std::move(out);
}

Expansion Expansion::difference(double a, double b) {
  double x, y;
  two_sum(a, -b, x, y);
  Expansion e;
  if (y != 0) e.terms_.push_back(y);
  if (x != 0) e.terms_.push_back(x);
  return e;
}

Expansion Expansion::operator+(const Expansion& o) const {
  Expansion r = *this;
  for (double t : o.terms_) r.grow(t);
  return r;
}

Expansion Expansion::operator-(const Expansion& o) const {
  Expansion r = *this;
  for (double t : o.terms_) r.grow(-t);
  return r;
}

Expansion Expansion::operator*(double b) const {
  Expansion r;
  for (double t : terms_) {
    double x, y;
    two_product(t, b, x, y);
    if (y != 0) r.grow(y);
    if (x != 0) r.grow(x);
  }
  return r;
}

Expansion Expansion::operator*(const Expansion& o) const {
  Expansion r;
  for (double t : o.terms_) r = r + (*this * t);
  return r;
}

int Expansion::sign() const {
  // grow() keeps the terms nonoverlapping and increasing in magnitude: the last one decides.
  for (size_t i = terms_.size(); i-- > 0;)
    if (terms_[i] != 0) return terms_[i] > 0 ? 1 : -1;
  return 0;
}

int det3_sign(const Vec& a, const Vec& b, const Vec& c) {
  const Expansion m0 = b[1] * c[2] - b[2] * c[1];
  const Expansion m1 = b[2] * c[0] - b[0] * c[2];
  const Expansion m2 = b[0] * c[1] - b[1] * c[0];
  return (a[0] * m0 + a[1] * m1 + a[2] * m2).sign();
}

}  // namespace topovox::detail::exact
