// The generalized winding number of a triangle soup (Jacobson et al. 2013), evaluated
// hierarchically (Barill et al. 2018, "fast winding numbers"): the solid of an open mesh.
#pragma once

#include <cstdint>
#include <memory>
#include <span>

#include "topovox/voxelize.h"

namespace topovox {

// The far field. A node of the tree (its triangles within radius r of their area-weighted centre
// p) is replaced by its order-`order` Taylor expansion about p when |q - p| > beta * r; nearer
// nodes are opened down to their triangles, whose solid angles are exact (van Oosterom-Strackee).
struct WindingNumberOptions {
  int order = 2;      // 1 (dipole terms) or 2 (plus the quadrupole terms); else kInvalidArgument
  double beta = 2.0;  // > 1 (else kInvalidArgument): larger is more accurate and slower
};

// One evaluation. The error bound is rigorous for the truncation (floating-point rounding aside):
// a node of total triangle area A (unsigned) replaced at distance D = |q - p| adds
//   A * (order + 2) * r^(order + 1) / (4 pi * (D - r)^(order + 3))
// (the Lagrange remainder of n.(x - q)/|x - q|^3, whose m-th derivatives are at most
// m! / |x - q|^(m + 1) in every direction). With D > beta * r each node adds at most
// A * (order + 2) / (4 pi * (beta - 1)^(order + 1) * (D - r)^2).
struct WindingValue {
  double value = 0;  // w(q): solid angle / (4 pi); an integer off the surface of a closed mesh
  double error_bound = 0;  // |value - exact w(q)| <= error_bound
  // q lies on a triangle (in its plane within 1e-12 relative, inside or on its edges): w jumps
  // there by 1 and `value` is not meaningful; callers decide such points another way.
  bool on_surface = false;
};

// The exact winding number w(q) of one triangle (a, b, c) seen from q: its signed solid angle
// over 4 pi, positive when q is behind the triangle's counter-clockwise side. In double.
double triangle_winding(const double a[3], const double b[3], const double c[3], const double q[3]);
// The same, and whether q lies on the triangle (in its plane within 1e-12 relative, inside or on
// its edges), where the angle jumps by 2 pi: then it returns 0.
double triangle_winding(const double a[3], const double b[3], const double c[3], const double q[3],
                        bool& on_triangle);

class WindingNumber {
 public:
  // Builds the tree over `triangles` (3 indices per triangle into `xyz`, 3 doubles per vertex;
  // indices must be in range and coordinates finite: validated input). Copies what it needs.
  // Triangles of zero area (exactly) are dropped: they add nothing. Runs on the calling thread's
  // oneTBB arena. Memory: bytes_for(triangle count), checked against `memory_budget` before
  // anything is allocated (Error kResourceExhausted); `cancel` (may be null) is checked as it goes.
  WindingNumber(std::span<const double> xyz, std::span<const uint32_t> triangles,
                const WindingNumberOptions& options = {}, uint64_t memory_budget = UINT64_MAX,
                const CancelToken* cancel = nullptr);
  ~WindingNumber();
  WindingNumber(WindingNumber&&) noexcept;
  WindingNumber& operator=(WindingNumber&&) noexcept;

  // The hierarchical value at q. Thread-safe; the same q always gives the same bits (the
  // traversal order is fixed by the tree, which does not depend on the thread count).
  WindingValue operator()(const double q[3]) const;
  // The sum over every triangle, no tree: the reference the tree is tested against.
  double brute_force(const double q[3]) const;

  size_t triangle_count() const;
  uint64_t bytes() const;
  // Worst-case bytes of a tree over n triangles.
  static uint64_t bytes_for(uint64_t triangles);

 private:
  struct Tree;
  std::unique_ptr<Tree> tree_;
};

}  // namespace topovox
