// Tests of the .ijk reader (core/io/src/read_voxels.cpp) on files written with attribute columns:
// it returns the same voxels as the one-bit file, each voxel's values, and names bad lines.
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "io/attributed_set.h"
#include "support/scratch_dir.h"
#include "topovox/io/voxel_io.h"

namespace topovox {
namespace {

using test::attributed_set;
using test::small_grid;
using test::Voxel;
using test::VoxelValues;

std::set<Voxel> voxels_of(const VoxelSet& set) {
  std::set<Voxel> out;
  set.for_each_voxel([&](int64_t i, int64_t j, int64_t k) { out.insert({i, j, k}); });
  return out;
}

// Every voxel's values in `set` (read back) equal values_at's for the attributes of `which`.
void expect_values_of_every_voxel(const VoxelSet& set, const AttributeSet& which) {
  ASSERT_TRUE(carried_attributes(set) == which);
  std::string why;
  ASSERT_TRUE(attributes_consistent(set, &why)) << why;
  const AttributeLocator locator(set);
  for (const TileBricks& tile : set.tiles())
    for (const Brick& b : tile.bricks)
      for (int lz = 0; lz < 8; ++lz)
        for (int ly = 0; ly < 8; ++ly)
          for (int lx = 0; lx < 8; ++lx) {
            if (!b.test(lx, ly, lz)) continue;
            const Voxel v{b.coord.x * 8 + lx, b.coord.y * 8 + ly, b.coord.z * 8 + lz};
            const VoxelValues x = test::values_at(v);
            const AttributeLocator::Where where = locator.find(b);
            const uint64_t n = locator.index(where, b, lx, ly, lz);
            const TileAttributes& a = *where.attributes;
            if (which.color) {
              EXPECT_EQ(a.color[n], x.color);
            }
            if (which.material) {
              EXPECT_EQ(a.material[n], x.material);
            }
            for (size_t c = 0; which.normal && c < 3; ++c) {
              EXPECT_EQ(a.normal[3 * n + c], x.normal[c]);
            }
            if (which.primitive) {
              EXPECT_EQ(a.geometry[n], x.geometry);  // -1 in the file reads back as kNoIndex
              EXPECT_EQ(a.primitive[n], x.primitive);
            }
          }
}

TEST(IjkAttributesRead, EverySubsetReadsBackTheOneBitVoxelsAndEachVoxelsValues) {
  const test::ScratchDir dir("io_ijk_attr_read");
  const Grid g = small_grid();
  const std::set<Voxel> voxels = test::scattered_voxels(g, 1500, 11);
  for (const char* list : {"color", "material", "normal", "primitive", "color,primitive",
                           "material,normal", "color,material,normal,primitive"}) {
    SCOPED_TRACE(list);
    const AttributeSet which = test::attributes(list);
    const std::string path = dir.file(std::string("a_") + list + ".ijk");
    io::write_voxels(path, attributed_set(g, voxels, which, 8));
    const VoxelSet back = io::read_voxels(path);
    EXPECT_EQ(back.grid().dims, g.dims);
    EXPECT_EQ(back.voxel_count(), voxels.size());
    EXPECT_TRUE(voxels_of(back) == voxels);
    expect_values_of_every_voxel(back, which);
  }
}

TEST(IjkAttributesRead, WritingWhatWasReadGivesTheSameBytes) {
  const test::ScratchDir dir("io_ijk_attr_read");
  const Grid g = small_grid();
  const std::string first = dir.file("first.ijk"), second = dir.file("second.ijk");
  io::write_voxels(
      first, attributed_set(g, test::scattered_voxels(g, 800, 12), test::all_attributes(), 16));
  io::write_voxels(second, io::read_voxels(first));
  EXPECT_EQ(test::read_text(first), test::read_text(second));
}

TEST(IjkAttributesRead, AColumnsLineWithoutAttributesIsTheOneBitFile) {
  const test::ScratchDir dir("io_ijk_attr_read");
  const std::string path = dir.file("plain.ijk");
  test::write_text(path,
                   "# origin 0 0 0\n# voxel_size 1\n# dims 4 4 4\n# columns i j k\n1 2 3\n0 0 0\n");
  const VoxelSet set = io::read_voxels(path);
  EXPECT_EQ(set.voxel_count(), 2u);
  EXPECT_FALSE(carried_attributes(set).any());
}

// Expects read_voxels on a file of `header` lines and then `body` to throw kInvalidArgument with
// every piece of `parts` in its message.
void expect_rejected(const test::ScratchDir& dir, const std::string& columns,
                     const std::string& body, const std::vector<std::string>& parts) {
  const std::string path = dir.file("bad.ijk");
  test::write_text(path, "# origin 0 0 0\n# voxel_size 1\n# dims 4 4 4\n" + columns + body);
  try {
    io::read_voxels(path);
    ADD_FAILURE() << columns << body << " was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kInvalidArgument) << e.what();
    for (const std::string& p : parts)
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what() << " lacks " << p;
  }
}

TEST(IjkAttributesRead, MalformedColumnsAndLinesAreRefusedNamingTheLineAndColumn) {
  const test::ScratchDir dir("io_ijk_attr_read");
  const std::string all = "# columns i j k r g b a material nx ny nz geometry primitive\n";
  const std::string good = "1 1 1 10 20 30 255 2 0 0 1 0 5\n";
  // The columns line itself.
  expect_rejected(dir, "# columns j i k material\n", "", {"bad.ijk:4:", "i j k"});
  expect_rejected(dir, "# columns i j k color\n", "", {":4:", "unknown or out-of-order", "color"});
  expect_rejected(dir, "# columns i j k r g b\n", "", {":4:", "'r'", "'a'"});
  expect_rejected(dir, "# columns i j k material r g b a\n", "", {":4:", "out-of-order", "'r'"});
  expect_rejected(dir, all + all, "", {":5:", "second '# columns'"});
  expect_rejected(dir, "", "1 1 1\n" + all, {":5:", "after the first voxel line"});
  // Voxel lines.
  expect_rejected(dir, all, good + "1 1 2 10 20 30 255 2 0 0 1 0\n", {":6:", "'primitive'"});
  expect_rejected(dir, all, "1 1 1 10 20 300 255 2 0 0 1 0 5\n", {":5:", "'b'", "[0, 255]"});
  expect_rejected(dir, all, "1 1 1 10 20 30 255 2 0 nan 1 0 5\n", {":5:", "'ny'", "finite"});
  expect_rejected(dir, all, "1 1 1 10 20 30 255 x 0 0 1 0 5\n", {":5:", "'material'"});
  expect_rejected(dir, all, "1 1 1 10 20 30 255 2 0 0 1 -2147483649 5\n", {":5:", "'geometry'"});
  expect_rejected(dir, all, "1 1 1 10 20 30 255 2 0 0 1 0 5 7\n", {":5:", "more columns"});
  expect_rejected(dir, all, good + good, {":6:", "1 1 1", "listed twice"});
  expect_rejected(dir, all, "1 1 9 10 20 30 255 2 0 0 1 0 5\n", {":5:", "outside the grid"});
  // Extra columns with no columns line.
  expect_rejected(dir, "", good, {":4:", "'# columns' line"});
}

}  // namespace
}  // namespace topovox
