// The generalized winding number (topovox/winding.h): the tree against the brute-force sum, the
// values on closed meshes, the stated error bound.
#include "topovox/winding.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "support/test_meshes.h"
#include "topovox/voxelize.h"

namespace topovox {
namespace {

struct DoubleMesh {
  std::vector<double> xyz;
  std::vector<uint32_t> triangles;
};

DoubleMesh doubles(const Mesh& m) {
  DoubleMesh d;
  d.xyz.assign(m.positions.begin(), m.positions.end());
  d.triangles = m.triangles;
  return d;
}

// Random points in the mesh's bounds grown by `grow` on every side.
std::vector<std::array<double, 3>> random_points(const DoubleMesh& m, double grow, int count,
                                                 uint32_t seed) {
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (size_t i = 0; i < m.xyz.size(); ++i) {
    lo[i % 3] = std::min(lo[i % 3], m.xyz[i]);
    hi[i % 3] = std::max(hi[i % 3], m.xyz[i]);
  }
  std::mt19937 rng(seed);
  std::vector<std::array<double, 3>> out(static_cast<size_t>(count));
  for (auto& p : out)
    for (int ax = 0; ax < 3; ++ax)
      p[size_t(ax)] = std::uniform_real_distribution<double>(lo[ax] - grow, hi[ax] + grow)(rng);
  return out;
}

TEST(WindingNumber, OneTriangleFromAboveIsItsSolidAngle) {
  // A point on the axis of an equilateral-free right triangle is awkward; a square's quarter is
  // not: the unit square [0,1]^2 seen from (0,0,1)... use the octant: the triangle (1,0,0),
  // (0,1,0), (0,0,1) seen from the origin subtends one eighth of the sphere.
  const double a[3] = {1, 0, 0}, b[3] = {0, 1, 0}, c[3] = {0, 0, 1}, q[3] = {0, 0, 0};
  EXPECT_NEAR(triangle_winding(a, b, c, q), 1.0 / 8, 1e-15);
  EXPECT_NEAR(triangle_winding(a, c, b, q), -1.0 / 8, 1e-15);
}

TEST(WindingNumber, SmallMeshTreeEqualsBruteForceExactly) {
  // With a huge beta no node is far: every triangle exact, in the brute force's order.
  const DoubleMesh box = doubles(test::make_box({0, 0, 0}, {1, 2, 3}));
  const WindingNumber w(box.xyz, box.triangles, {.beta = 1e12});
  for (const auto& q : random_points(box, 2, 200, 1)) {
    const WindingValue v = w(q.data());
    EXPECT_DOUBLE_EQ(v.value, w.brute_force(q.data()));
    EXPECT_EQ(v.error_bound, 0);
  }
}

TEST(WindingNumber, ClosedMeshIsWithinAMillionthOfAnIntegerAwayFromTheSurface) {
  for (const char* name : {"bunny00", "fandisk"}) {
    const DoubleMesh m = doubles(test::load_cgal_mesh(name));
    const WindingNumber w(m.xyz, m.triangles);
    int inside = 0;
    for (const auto& q : random_points(m, 0.1, 300, 2)) {
      const double exact = w.brute_force(q.data());
      EXPECT_NEAR(exact, std::round(exact), 1e-6) << name;
      inside += std::round(exact) == 1;
      EXPECT_TRUE(std::round(exact) == 0 || std::round(exact) == 1) << name;
    }
    EXPECT_GT(inside, 10) << name;
  }
}

TEST(WindingNumber, TreeIsWithinItsErrorBoundOfBruteForce) {
  // Open meshes too: half the bunny's faces gone.
  Mesh bunny = test::load_cgal_mesh("bunny00");
  Mesh half = bunny;
  half.triangles.resize(half.triangles.size() / 2);
  for (const Mesh* mesh : {&bunny, &half})
    for (int order : {1, 2})
      for (double beta : {1.5, 2.0}) {
        const DoubleMesh m = doubles(*mesh);
        const WindingNumber w(m.xyz, m.triangles, {.order = order, .beta = beta});
        double worst = 0, bound = 0;
        for (const auto& q : random_points(m, 0.05, 60, 3)) {
          const WindingValue v = w(q.data());
          const double exact = w.brute_force(q.data());
          EXPECT_LE(std::fabs(v.value - exact), v.error_bound + 1e-9)
              << "order " << order << " beta " << beta;
          worst = std::max(worst, std::fabs(v.value - exact));
          bound = std::max(bound, v.error_bound);
        }
        // The far field is used (else the test proves nothing) and order 2 at beta 2 is good.
        EXPECT_GT(bound, 0);
        if (order == 2 && beta >= 2) {
          EXPECT_LT(worst, 0.01);
        }
      }
}

TEST(WindingNumber, PointsOnTheSurfaceAreFlagged) {
  const DoubleMesh box = doubles(test::make_box({0, 0, 0}, {2, 2, 2}));
  const WindingNumber w(box.xyz, box.triangles);
  for (const std::array<double, 3>& q : std::vector<std::array<double, 3>>{
           {1, 0.5, 0}, {1, 1, 0}, {0, 0, 0}, {2, 1.3, 0.7}, {1, 1, 2}})
    EXPECT_TRUE(w(q.data()).on_surface) << q[0] << " " << q[1] << " " << q[2];
  const double inside[3] = {1, 1, 1e-9};
  EXPECT_FALSE(w(inside).on_surface);
  // 1e-9 above the diagonal shared by two faces: the angles' conditioning there costs ~1e-7.
  EXPECT_NEAR(w(inside).value, 1, 1e-6);
}

TEST(WindingNumber, ZeroAreaTrianglesAreDroppedAndTriangleSoupEqualsIndexedMesh) {
  const Mesh sphere = test::make_sphere(1, {0, 0, 0}, 24, 12);
  DoubleMesh indexed = doubles(sphere), soup;
  for (uint32_t v : indexed.triangles) {
    soup.triangles.push_back(uint32_t(soup.xyz.size() / 3));
    for (int ax = 0; ax < 3; ++ax) soup.xyz.push_back(indexed.xyz[3 * size_t(v) + size_t(ax)]);
  }
  soup.triangles.insert(soup.triangles.end(), {0, 0, 1, 2, 2, 2});  // zero area
  const WindingNumber a(indexed.xyz, indexed.triangles), b(soup.xyz, soup.triangles);
  EXPECT_EQ(b.triangle_count(), a.triangle_count());
  for (const auto& q : random_points(indexed, 0.5, 200, 4))
    EXPECT_NEAR(a(q.data()).value, b(q.data()).value, 1e-9);
}

TEST(WindingNumber, BadOptionsAndBudgetAreRefusedNamingTheField) {
  const DoubleMesh box = doubles(test::make_box({0, 0, 0}, {1, 1, 1}));
  try {
    WindingNumber w(box.xyz, box.triangles, {.order = 3});
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("winding.order"), std::string::npos);
  }
  try {
    WindingNumber w(box.xyz, box.triangles, {.beta = 1});
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("winding.beta"), std::string::npos);
  }
  try {
    WindingNumber w(box.xyz, box.triangles, {}, 100);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kResourceExhausted);
  }
  EXPECT_LE(WindingNumber(box.xyz, box.triangles).bytes(), WindingNumber::bytes_for(12));
}

// The estimate is what the job's ledger checks before anything of the tree is allocated: for 10M
// tiny triangles (issue 16) it fits the default budget with room for the rest of the job, and a
// real tree over 260k tiny triangles holds no more than it; a byte less of budget is refused.
TEST(WindingNumber, TreeMemoryStaysWithinItsEstimateAndTenMillionTrianglesFitTheDefaultBudget) {
  constexpr uint64_t kTenMillion = 10'000'000;
  EXPECT_LE(WindingNumber::bytes_for(kTenMillion), VoxelizeOptions{}.memory_budget / 2);
  EXPECT_LE(WindingNumber::bytes_for(kTenMillion) / kTenMillion, 256u);
  const DoubleMesh fine = doubles(test::make_sphere(1, {0, 0, 0}, 512, 256));
  const uint64_t n = fine.triangles.size() / 3;
  ASSERT_GT(n, 250'000u);
  const WindingNumber tree(fine.xyz, fine.triangles, {}, WindingNumber::bytes_for(n));
  EXPECT_GT(tree.triangle_count(), n - 2 * 512);  // the poles' zero-area triangles may go
  EXPECT_LE(tree.bytes(), WindingNumber::bytes_for(n));
  EXPECT_GE(tree.bytes(), WindingNumber::bytes_for(n) / 2);  // an estimate, not a wild guess
  const double centre[3] = {0.01, 0.02, 0.03};
  const WindingValue inside = tree(centre);
  EXPECT_NEAR(inside.value, 1, inside.error_bound + 1e-9);
  try {
    WindingNumber refused(fine.xyz, fine.triangles, {}, WindingNumber::bytes_for(n) - 1);
    FAIL() << "not refused";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kResourceExhausted);
    EXPECT_NE(std::string(e.what()).find("memory_budget"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace topovox
