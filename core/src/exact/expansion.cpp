// Expansion arithmetic (Shewchuk's error-free transformations: two-sum and the fused
// multiply-add two-product), written for the exact decisions the engines make at ties.
#include "exact/expansion.h"

#include <algorithm>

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

void Expansion::push(double v) {
  if (heap_.empty() && n_ < kInline) {
    inline_[n_++] = v;
    return;
  }
  if (heap_.empty()) heap_.assign(inline_, inline_ + n_);
  heap_.push_back(v);
  ++n_;
}

void Expansion::assign(const Expansion& o) {
  n_ = o.n_;
  if (o.heap_.empty()) {
    heap_.clear();
    std::copy(o.inline_, o.inline_ + o.n_, inline_);
  } else {
    heap_ = o.heap_;
  }
}

void Expansion::grow(double b) {
  // Adds b to every term in order of increasing magnitude, keeping the rounding errors. Each
  // term gives at most one output, so the outputs overwrite the terms already read.
  double* t = data();
  size_t k = 0;
  double q = b;
  for (size_t i = 0; i < n_; ++i) {
    double x, y;
    two_sum(q, t[i], x, y);
    if (y != 0) t[k++] = y;
    q = x;
  }
  n_ = k;
  if (!heap_.empty()) heap_.resize(k);
  if (q != 0) push(q);
}

void Expansion::add_scaled(const Expansion& e, double b) {
  const double* t = e.data();
  for (size_t i = 0; i < e.n_; ++i) {
    double x, y;
    two_product(t[i], b, x, y);
    if (y != 0) grow(y);
    if (x != 0) grow(x);
  }
}

Expansion Expansion::difference(double a, double b) {
  double x, y;
  two_sum(a, -b, x, y);
  Expansion e;
  if (y != 0) e.push(y);
  if (x != 0) e.push(x);
  return e;
}

Expansion Expansion::operator+(const Expansion& o) const {
  Expansion r = *this;
  const double* t = o.data();
  for (size_t i = 0; i < o.n_; ++i) r.grow(t[i]);
  return r;
}

Expansion Expansion::operator-(const Expansion& o) const {
  Expansion r = *this;
  const double* t = o.data();
  for (size_t i = 0; i < o.n_; ++i) r.grow(-t[i]);
  return r;
}

Expansion Expansion::operator*(double b) const {
  Expansion r;
  r.add_scaled(*this, b);
  return r;
}

Expansion Expansion::operator*(const Expansion& o) const {
  // The same sequence of exact additions as summing (*this * t) for each term t of o.
  Expansion r;
  const double* t = o.data();
  for (size_t i = 0; i < o.n_; ++i) {
    const Expansion part = *this * t[i];
    const double* p = part.data();
    for (size_t j = 0; j < part.n_; ++j) r.grow(p[j]);
  }
  return r;
}

int Expansion::sign() const {
  // grow() keeps the terms nonoverlapping and increasing in magnitude: the last one decides.
  const double* t = data();
  for (size_t i = n_; i-- > 0;)
    if (t[i] != 0) return t[i] > 0 ? 1 : -1;
  return 0;
}

int det3_sign(const Vec& a, const Vec& b, const Vec& c) {
  const Expansion m0 = b[1] * c[2] - b[2] * c[1];
  const Expansion m1 = b[2] * c[0] - b[0] * c[2];
  const Expansion m2 = b[0] * c[1] - b[1] * c[0];
  return (a[0] * m0 + a[1] * m1 + a[2] * m2).sign();
}

}  // namespace topovox::detail::exact
