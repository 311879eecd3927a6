// The validation gates: meshes and grid specs are rejected with messages naming the field, and
// absurd sizes are refused before anything is allocated.
#include "topovox/grid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "support/test_meshes.h"
#include "topovox/voxelize.h"

namespace topovox {
namespace {

TEST(MeshValidation, RejectsNaNAndInfinityNamingTheVertex) {
  Mesh m = test::make_box({0, 0, 0}, {1, 1, 1});
  m.name = "cube";
  m.positions[7] = std::numeric_limits<float>::quiet_NaN();
  Status s = validate(m);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("cube"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("vertex 2"), std::string::npos) << s.message();
  m.positions[7] = std::numeric_limits<float>::infinity();
  EXPECT_FALSE(validate(m).ok());
}

TEST(MeshValidation, RejectsIndicesOutOfRangeAndRaggedArrays) {
  Mesh m = test::make_box({0, 0, 0}, {1, 1, 1});
  m.triangles[5] = 8;
  Status s = validate(m);
  EXPECT_NE(s.message().find("triangles[5]"), std::string::npos) << s.message();
  m = test::make_box({0, 0, 0}, {1, 1, 1});
  m.triangles.push_back(0);
  EXPECT_NE(validate(m).message().find("multiple of 3"), std::string::npos);
  m = test::make_box({0, 0, 0}, {1, 1, 1});
  m.positions.pop_back();
  EXPECT_FALSE(validate(m).ok());
  m = Mesh{};
  EXPECT_NE(validate(m).message().find("no triangles"), std::string::npos);
  m = test::make_box({0, 0, 0}, {1, 1, 1});
  EXPECT_EQ(validate(m, 5).code(), StatusCode::kResourceExhausted);
  EXPECT_TRUE(validate(test::make_box({0, 0, 0}, {1, 1, 1})).ok());
}

TEST(GridSpec, ResolutionSpansTheLongestSideWithPaddingAndCentresTheInput) {
  Box3d b;
  b.extend({-1, 0, 2});
  b.extend({3, 1, 2.5});
  GridSpec spec;
  spec.resolution = 100;
  const Grid g = make_grid(spec, b);
  EXPECT_DOUBLE_EQ(g.voxel_size, 4.0 / 100);
  EXPECT_EQ(g.dims[0], 102);
  EXPECT_EQ(g.dims[1], 25 + 2);
  EXPECT_EQ(g.dims[2], 13 + 2);  // 0.5 / 0.04 = 12.5 -> 13
  // centred: equal margins on each side
  for (int a = 0; a < 3; ++a) {
    const double lo = b.lo[a] - g.origin[a];
    const double hi = g.origin[a] + double(g.dims[a]) * g.voxel_size - b.hi[a];
    EXPECT_NEAR(lo, hi, 1e-9) << a;
    EXPECT_GE(lo, g.voxel_size * 0.999) << a;
  }
}

TEST(GridSpec, AbsurdSizesAreRefusedNamingTheField) {
  Box3d b;
  b.extend({0, 0, 0});
  b.extend({1, 1, 1});
  GridSpec spec;
  spec.resolution = int64_t(1) << 40;
  try {
    make_grid(spec, b);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("grid.resolution"), std::string::npos) << e.what();
  }
  spec = {};
  spec.voxel_size = 1e-9;  // 1e9 voxels per axis
  try {
    make_grid(spec, b);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("over the limit"), std::string::npos) << e.what();
  }
  spec = {};
  spec.voxel_size = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(validate(spec).ok());
  spec = {};
  spec.voxel_size = 1;
  spec.origin = Vec3d{0, 0, 0};
  spec.dims = std::array<int64_t, 3>{1, kMaxGridDim + 1, 1};
  EXPECT_NE(validate(spec).message().find("grid.dims.y"), std::string::npos);
  spec.dims = std::array<int64_t, 3>{kMaxGridDim, kMaxGridDim, kMaxGridDim};
  EXPECT_TRUE(validate(spec).ok());
  spec = {};
  spec.resolution = 10;
  Box3d point;
  point.extend({1, 1, 1});
  EXPECT_THROW(make_grid(spec, point), Error);  // zero extent with only a resolution
}

// A 2^20-per-axis grid is legal: the engine works only where geometry is, and indices near the
// far end of the grid do not overflow.
TEST(GridSpec, MaximalGridVoxelizesOnlyWhereGeometryIs) {
  GridSpec spec;
  spec.voxel_size = 1.0;
  spec.origin = Vec3d{0, 0, 0};
  spec.dims = std::array<int64_t, 3>{kMaxGridDim, kMaxGridDim, kMaxGridDim};
  const Grid g = make_grid(spec, {});
  const double far = double(kMaxGridDim) - 40;
  const Mesh sphere = test::make_sphere(10.0, {far + 0.3, far + 0.2, far + 0.1});
  VoxelizeOptions o;
  for (EngineKind e : {EngineKind::kEmbree, EngineKind::kProjection}) {
    o.engine = e;
    const VoxelSet v = voxelize({sphere}, g, o);
    EXPECT_GT(v.voxel_count(), 1000u);
    int64_t lo = INT64_MAX, hi = 0;
    v.for_each_voxel([&](int64_t i, int64_t j, int64_t k) {
      lo = std::min({lo, i, j, k});
      hi = std::max({hi, i, j, k});
    });
    EXPECT_GE(lo, int64_t(far) - 11);
    EXPECT_LE(hi, int64_t(far) + 11);
  }
}

}  // namespace
}  // namespace topovox
