// Tests of the .vdb writer (core/io/src/export_vdb.cpp), read back with OpenVDB itself.
#include <gtest/gtest.h>

#include <openvdb/io/Archive.h>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <fstream>
#include <random>
#include <set>
#include <sstream>

#include "io/attributed_set.h"
#include "support/scratch_dir.h"
#include "topovox/io/voxel_io.h"

namespace topovox {
namespace {

TEST(Vdb, ReadBackHasSameActiveVoxelsAndTransform) {
  const test::ScratchDir dir("io_vdb");
  const std::string path = dir.file("voxels.vdb");

  Grid g;
  g.origin = {-3.5, 0.125, 100};
  g.voxel_size = 0.1;
  g.dims = {200, 90, 70};
  std::set<std::array<int64_t, 3>> voxels;
  std::mt19937 rng(3);
  for (int n = 0; n < 20000; ++n)
    voxels.insert({std::uniform_int_distribution<int64_t>(0, 199)(rng),
                   std::uniform_int_distribution<int64_t>(0, 89)(rng),
                   std::uniform_int_distribution<int64_t>(0, 69)(rng)});
  for (int64_t i = 16; i < 24; ++i)  // one completely full brick
    for (int64_t j = 8; j < 16; ++j)
      for (int64_t k = 0; k < 8; ++k) voxels.insert({i, j, k});
  const VoxelSet set =
      voxel_set_from_indices(g, std::vector<std::array<int64_t, 3>>(voxels.begin(), voxels.end()));
  io::write_voxels(path, set);

  openvdb::initialize();
  openvdb::io::File file(path);
  file.open();
  openvdb::GridBase::Ptr base = file.readGrid("voxels");
  file.close();
  openvdb::BoolGrid::Ptr grid = openvdb::gridPtrCast<openvdb::BoolGrid>(base);
  ASSERT_TRUE(grid) << "grid 'voxels' is not a BoolGrid";

  EXPECT_EQ(grid->activeVoxelCount(), voxels.size());
  std::set<std::array<int64_t, 3>> active;
  for (auto it = grid->cbeginValueOn(); it; ++it) {
    ASSERT_TRUE(it.isVoxelValue());
    EXPECT_TRUE(it.getValue());
    const openvdb::Coord c = it.getCoord();
    active.insert({c.x(), c.y(), c.z()});
  }
  EXPECT_TRUE(active == voxels);

  // Index (i,j,k) is the centre of topovox voxel (i,j,k).
  EXPECT_DOUBLE_EQ(grid->voxelSize().x(), 0.1);
  for (const openvdb::Coord c : {openvdb::Coord(0, 0, 0), openvdb::Coord(199, 3, 69)}) {
    const openvdb::Vec3d w = grid->indexToWorld(c);
    EXPECT_NEAR(w.x(), g.origin.x + (c.x() + 0.5) * g.voxel_size, 1e-12);
    EXPECT_NEAR(w.y(), g.origin.y + (c.y() + 0.5) * g.voxel_size, 1e-12);
    EXPECT_NEAR(w.z(), g.origin.z + (c.z() + 0.5) * g.voxel_size, 1e-12);
  }
  EXPECT_EQ(grid->metaValue<openvdb::Vec3i>("topovox_dims"), openvdb::Vec3i(200, 90, 70));
  EXPECT_EQ(grid->metaValue<openvdb::Vec3d>("topovox_origin"), openvdb::Vec3d(-3.5, 0.125, 100));
}

// What OpenVDB's own io::Archive writes for `voxels` in `grid`: a BoolGrid made voxel by voxel
// with setValueOn, the writer's transform and metadata, and the grid statistics the writer stores
// (all but file_mem_bytes, which it leaves out), with compression "active values".
class ReferenceArchive final : public openvdb::io::Archive {
 public:
  std::string bytes(const Grid& g, const std::set<test::Voxel>& voxels) const {
    openvdb::BoolGrid::Ptr grid = openvdb::BoolGrid::create(false);
    grid->setName("voxels");
    grid->setGridClass(openvdb::GRID_UNKNOWN);
    openvdb::math::Transform::Ptr transform =
        openvdb::math::Transform::createLinearTransform(g.voxel_size);
    transform->postTranslate(openvdb::Vec3d(g.origin.x + 0.5 * g.voxel_size,
                                            g.origin.y + 0.5 * g.voxel_size,
                                            g.origin.z + 0.5 * g.voxel_size));
    grid->setTransform(transform);
    grid->insertMeta("topovox_origin",
                     openvdb::Vec3DMetadata(openvdb::Vec3d(g.origin.x, g.origin.y, g.origin.z)));
    grid->insertMeta("topovox_voxel_size", openvdb::DoubleMetadata(g.voxel_size));
    grid->insertMeta("topovox_dims",
                     openvdb::Vec3IMetadata(openvdb::Vec3i(int32_t(g.dims[0]), int32_t(g.dims[1]),
                                                           int32_t(g.dims[2]))));
    openvdb::BoolGrid::Accessor accessor = grid->getAccessor();
    for (const test::Voxel& v : voxels)
      accessor.setValueOn(openvdb::Coord(int32_t(v[0]), int32_t(v[1]), int32_t(v[2])), true);
    const openvdb::CoordBBox box = grid->evalActiveVoxelBoundingBox();
    grid->insertMeta("file_bbox_min", openvdb::Vec3IMetadata(box.min().asVec3i()));
    grid->insertMeta("file_bbox_max", openvdb::Vec3IMetadata(box.max().asVec3i()));
    grid->insertMeta("file_voxel_count", openvdb::Int64Metadata(int64_t(grid->activeVoxelCount())));
    grid->insertMeta("file_compression", openvdb::StringMetadata("active values"));
    ReferenceArchive archive;
    archive.setCompression(openvdb::io::COMPRESS_ACTIVE_MASK);
    archive.setGridStatsMetadataEnabled(false);
    std::ostringstream out;
    archive.Archive::write(out, openvdb::GridCPtrVec{grid}, /*seekable=*/true);
    return out.str();
  }
};

std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Bytes [21, 57) are the random UUID (after magic, versions and the offsets flag).
void expect_same_but_uuid(std::string a, std::string b) {
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GE(a.size(), 57u);
  for (std::string* s : {&a, &b}) s->replace(21, 36, 36, '-');
  EXPECT_TRUE(a == b) << "first difference at byte "
                      << std::mismatch(a.begin(), a.end(), b.begin()).first - a.begin();
}

// Voxels in several root children (x and z beyond 4096), lower nodes and leaves, a full brick,
// and the grid's far corner (a brick at the lattice edge, clipped by dims not a multiple of 8).
std::set<test::Voxel> spread_voxels(const Grid& g) {
  std::set<test::Voxel> voxels = test::scattered_voxels(g, 3000, 21);
  voxels.insert({g.dims[0] - 1, g.dims[1] - 1, g.dims[2] - 1});
  voxels.insert({0, 0, 0});
  voxels.insert({4095, 0, 4096});
  voxels.insert({4096, 31, 4095});
  return voxels;
}

Grid spread_grid() {
  Grid g;
  g.origin = {-7.25, 3, -1e3};
  g.voxel_size = 0.3;
  g.dims = {4501, 37, 4203};
  return g;
}

TEST(Vdb, OneBitFileIsByteForByteWhatOpenVdbWritesForTheSameGrid) {
  openvdb::initialize();
  const test::ScratchDir dir("io_vdb");
  const Grid g = spread_grid();
  const std::set<test::Voxel> voxels = spread_voxels(g);
  for (const int64_t tile : {16, 64, 1024}) {
    const std::string path = dir.file("t" + std::to_string(tile) + ".vdb");
    io::write_voxels(path, test::attributed_set(g, voxels, {}, tile));
    expect_same_but_uuid(file_bytes(path), ReferenceArchive().bytes(g, voxels));
  }
}

TEST(Vdb, EmptySetIsByteForByteWhatOpenVdbWritesAndReadsBackEmpty) {
  openvdb::initialize();
  const test::ScratchDir dir("io_vdb");
  const Grid g = spread_grid();
  const std::string path = dir.file("empty.vdb");
  io::write_voxels(path, VoxelSet(g));
  expect_same_but_uuid(file_bytes(path), ReferenceArchive().bytes(g, {}));
  openvdb::io::File file(path);
  file.open();
  EXPECT_EQ(file.readGrid("voxels")->activeVoxelCount(), 0u);
  file.close();
}

TEST(Vdb, EachFileHasItsOwnUuid) {
  const test::ScratchDir dir("io_vdb");
  const Grid g = test::small_grid();
  const VoxelSet set = test::attributed_set(g, test::scattered_voxels(g, 50, 2), {});
  io::write_voxels(dir.file("a.vdb"), set);
  io::write_voxels(dir.file("b.vdb"), set);
  EXPECT_NE(file_bytes(dir.file("a.vdb")).substr(21, 36),
            file_bytes(dir.file("b.vdb")).substr(21, 36));
}

// Every active voxel of grid `name` in the file, with its value.
template <class GridT>
std::map<test::Voxel, typename GridT::ValueType> active_values(const std::string& path,
                                                               const char* name) {
  openvdb::initialize();
  openvdb::io::File file(path);
  file.open();
  const auto grid = openvdb::gridPtrCast<GridT>(file.readGrid(name));
  file.close();
  std::map<test::Voxel, typename GridT::ValueType> out;
  if (!grid) return out;
  for (auto it = grid->cbeginValueOn(); it; ++it)
    out[{it.getCoord().x(), it.getCoord().y(), it.getCoord().z()}] = it.getValue();
  return out;
}

TEST(Vdb, VoxelsGridWithAttributesIsTheOneBitGridAndEveryValueSitsOnItsVoxel) {
  const test::ScratchDir dir("io_vdb");
  const Grid g = spread_grid();
  const std::set<test::Voxel> voxels = spread_voxels(g);
  io::write_voxels(dir.file("bits.vdb"), test::attributed_set(g, voxels, {}, 64));
  io::write_voxels(dir.file("attr.vdb"),
                   test::attributed_set(g, voxels, test::attributes("material,primitive"), 32));
  const auto bits = active_values<openvdb::BoolGrid>(dir.file("bits.vdb"), "voxels");
  EXPECT_EQ(bits.size(), voxels.size());
  EXPECT_TRUE(bits == active_values<openvdb::BoolGrid>(dir.file("attr.vdb"), "voxels"));
  for (const auto& [name, field] : {std::pair{"material", &test::VoxelValues::material},
                                    std::pair{"geometry", &test::VoxelValues::geometry},
                                    std::pair{"primitive", &test::VoxelValues::primitive}}) {
    const auto values = active_values<openvdb::Int32Grid>(dir.file("attr.vdb"), name);
    ASSERT_EQ(values.size(), voxels.size()) << name;
    for (const auto& [v, value] : values)
      ASSERT_EQ(value, int32_t(test::values_at(v).*field))
          << name << " at " << v[0] << " " << v[1] << " " << v[2];
  }
}

TEST(Vdb, EmptyBricksAtNegativeCoordinatesAddNoLeafWithOrWithoutAttributes) {
  openvdb::initialize();
  const test::ScratchDir dir("io_vdb");
  const Grid g = test::small_grid();
  const std::set<test::Voxel> voxels = test::scattered_voxels(g, 200, 5);
  for (const AttributeSet& which : {AttributeSet{}, test::attributes("material")}) {
    VoxelSet set = test::attributed_set(g, voxels, which);
    TileBricks stray;  // what a tile of the grid's -1 corner could hand over: empty bricks
    stray.tile = {-1, -1, -1};
    stray.bricks.push_back(Brick{BrickCoord{-1, -1, -1}, {}});
    stray.bricks.push_back(Brick{BrickCoord{-1, 0, -3}, {}});
    set.append(std::move(stray));
    const std::string path = dir.file("negative.vdb");
    io::write_voxels(path, set);
    if (!which.any()) expect_same_but_uuid(file_bytes(path), ReferenceArchive().bytes(g, voxels));
    const auto bits = active_values<openvdb::BoolGrid>(path, "voxels");
    EXPECT_EQ(bits.size(), voxels.size());
    for (const auto& [v, on] : bits) EXPECT_TRUE(voxels.count(v) && on);
  }
}

}  // namespace
}  // namespace topovox
