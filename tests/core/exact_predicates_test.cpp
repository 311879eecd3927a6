// The exact predicates that settle ties (core/src/exact/lattice_lines.h): their double fast path
// for coordinates on the lattice's 1/16 grid against the expansions, by scaling. Scaling every
// position by s > 0 (exactly: s = 3/1024) keeps every predicate's answer (the determinants scale
// by a positive power of s, the perturbation's terms too), and moves most inputs off the 1/16
// grid, where only the expansions decide.
#include <gtest/gtest.h>

#include <array>
#include <random>

#include "exact/lattice_lines.h"

namespace topovox::detail {
namespace {

using P3 = std::array<double, 3>;

P3 scaled(const P3& p, double s) {
  return {p[0] * s, p[1] * s, p[2] * s};
}

// Random points from a few grid values (many coplanar and collinear ties), then far ones.
struct Inputs {
  std::mt19937 rng{20261218};
  double value(double spread) {
    std::uniform_int_distribution<int> pick(-6, 6);
    return pick(rng) * spread / 4;
  }
  P3 point(double spread, double base) {
    return {base + value(spread), base + value(spread), base + value(spread)};
  }
};

// Every direction with components in {-1, 0, 1} (the families' lines).
std::vector<P3> directions() {
  std::vector<P3> out;
  for (int x = -1; x <= 1; ++x)
    for (int y = -1; y <= 1; ++y)
      for (int z = -1; z <= 1; ++z)
        if (x || y || z) out.push_back({double(x), double(y), double(z)});
  return out;
}

TEST(ExactPredicates, GridFastPathGivesTheExpansionsAnswers) {
  Inputs in;
  const std::vector<P3> dirs = directions();
  constexpr double kScale = 3.0 / 1024;
  int meets = 0, ties = 0, sides[4] = {0, 0, 0, 0};
  // Spreads and bases inside the fast path's bounds, at them and beyond (the expansions' path).
  const std::array<std::array<double, 2>, 5> ranges = {
      {{1, 0}, {4, 512.5}, {1000, 0}, {16, 4093}, {1, 0x1p20 - 2}}};
  for (const auto& [spread, base] : ranges)
    for (int trial = 0; trial < 4000; ++trial) {
      const P3 p0 = in.point(spread, base), p1 = in.point(spread, base),
               p2 = in.point(spread, base);
      P3 X = in.point(spread, base);
      for (double& x : X) x = std::floor(x);  // a lattice point
      const P3& D = dirs[size_t(trial) % dirs.size()];
      const P3 q0 = scaled(p0, kScale), q1 = scaled(p1, kScale), q2 = scaled(p2, kScale),
               Y = scaled(X, kScale);
      const bool meet =
          perturbed_line_meets_triangle(X.data(), D.data(), p0.data(), p1.data(), p2.data());
      ASSERT_EQ(meet,
                perturbed_line_meets_triangle(Y.data(), D.data(), q0.data(), q1.data(), q2.data()))
          << "trial " << trial << " base " << base;
      meets += meet;
      const int side = crossing_side(p0.data(), p1.data(), p2.data(), X.data(), D.data());
      ASSERT_EQ(side, crossing_side(q0.data(), q1.data(), q2.data(), Y.data(), D.data()))
          << "trial " << trial << " base " << base;
      ++sides[side == 2 ? 3 : side + 1];
      const PieceRange r = exact_tie_pieces(7, p0.data(), p1.data(), p2.data(), D.data());
      const PieceRange t = exact_tie_pieces(7, q0.data(), q1.data(), q2.data(), D.data());
      ASSERT_EQ(r.first, t.first) << "trial " << trial << " base " << base;
      ASSERT_EQ(r.last, t.last) << "trial " << trial << " base " << base;
      ties += r.first != r.last;
    }
  // Every outcome was met, so each branch of the fast path was compared.
  EXPECT_GT(meets, 1000);
  EXPECT_GT(ties, 100);
  for (int k = 0; k < 4; ++k) EXPECT_GT(sides[k], 100) << "side " << k - 1;
}

}  // namespace
}  // namespace topovox::detail
