// Tests of the .vdb writer (core/io/src/export_vdb.cpp), read back with OpenVDB itself.
#include <gtest/gtest.h>

#include <openvdb/io/Archive.h>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <cstring>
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
// (all but file_mem_bytes, which it leaves out), with compression "active values"; with
// attributes `which` also their grids (values test::values_at), compression "blosc + active
// values".
class ReferenceArchive final : public openvdb::io::Archive {
 public:
  std::string bytes(const Grid& g, const std::set<test::Voxel>& voxels,
                    const AttributeSet& which = {}) const {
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
    openvdb::GridCPtrVec grids{grid};
    if (which.any()) add_attribute_grids(grids, *grid, voxels, which);
    const uint32_t compression = openvdb::io::COMPRESS_ACTIVE_MASK |
                                 (which.any() ? uint32_t{openvdb::io::COMPRESS_BLOSC} : 0u);
    for (const openvdb::GridBase::ConstPtr& each : grids) add_file_stats(*each, compression);
    ReferenceArchive archive;
    archive.setCompression(compression);
    archive.setGridStatsMetadataEnabled(false);
    std::ostringstream out;
    archive.Archive::write(out, grids, /*seekable=*/true);
    return out.str();
  }

 private:
  // The statistics the writer stores (not file_mem_bytes).
  static void add_file_stats(const openvdb::GridBase& const_grid, uint32_t compression) {
    auto& grid = const_cast<openvdb::GridBase&>(const_grid);
    const openvdb::CoordBBox box = grid.evalActiveVoxelBoundingBox();
    grid.insertMeta("file_bbox_min", openvdb::Vec3IMetadata(box.min().asVec3i()));
    grid.insertMeta("file_bbox_max", openvdb::Vec3IMetadata(box.max().asVec3i()));
    grid.insertMeta("file_voxel_count", openvdb::Int64Metadata(int64_t(grid.activeVoxelCount())));
    grid.insertMeta("file_compression",
                    openvdb::StringMetadata(openvdb::io::compressionToString(compression)));
  }

  // A grid `name` beside `voxels_grid` (its transform and topovox metadata), set voxel by voxel
  // to value(values_at(voxel)).
  template <class GridT, class Value>
  static openvdb::GridBase::Ptr value_grid(const char* name, const openvdb::GridBase& voxels_grid,
                                           const std::set<test::Voxel>& voxels, Value&& value) {
    typename GridT::Ptr grid = GridT::create();
    grid->setName(name);
    // The voxels grid's own transform (UniformScaleTranslateMap; Transform::copy would make it
    // a ScaleTranslateMap, as the OpenVDB writer's attribute grids had: the same six vectors).
    grid->setTransform(
        std::const_pointer_cast<openvdb::math::Transform>(voxels_grid.constTransformPtr()));
    for (const char* meta : {"topovox_origin", "topovox_voxel_size", "topovox_dims"})
      grid->insertMeta(meta, *voxels_grid[meta]);
    typename GridT::Accessor accessor = grid->getAccessor();
    for (const test::Voxel& v : voxels)
      accessor.setValueOn(openvdb::Coord(int32_t(v[0]), int32_t(v[1]), int32_t(v[2])),
                          value(test::values_at(v)));
    return grid;
  }

  // The attribute grids in the writer's order: color, material, normal, geometry, primitive.
  static void add_attribute_grids(openvdb::GridCPtrVec& grids, const openvdb::GridBase& voxels_grid,
                                  const std::set<test::Voxel>& voxels, const AttributeSet& which) {
    if (which.color)
      grids.push_back(value_grid<openvdb::Vec3SGrid>(
          "color", voxels_grid, voxels, [](const test::VoxelValues& x) {
            const std::array<float, 4> linear = unpack_rgba8(x.color);
            return openvdb::Vec3s(linear[0], linear[1], linear[2]);
          }));
    if (which.material)
      grids.push_back(value_grid<openvdb::Int32Grid>(
          "material", voxels_grid, voxels,
          [](const test::VoxelValues& x) { return int32_t(x.material); }));
    if (which.normal)
      grids.push_back(value_grid<openvdb::Vec3SGrid>(
          "normal", voxels_grid, voxels, [](const test::VoxelValues& x) {
            return openvdb::Vec3s(x.normal[0], x.normal[1], x.normal[2]);
          }));
    if (which.primitive) {
      grids.push_back(value_grid<openvdb::Int32Grid>(
          "geometry", voxels_grid, voxels,
          [](const test::VoxelValues& x) { return int32_t(x.geometry); }));
      grids.push_back(value_grid<openvdb::Int32Grid>(
          "primitive", voxels_grid, voxels,
          [](const test::VoxelValues& x) { return int32_t(x.primitive); }));
    }
  }
};

std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Bytes [21, 57) are the random UUID (after magic, versions and the offsets flag).
void expect_same_but_uuid(std::string a, std::string b) {
  ASSERT_GE(a.size(), 57u);
  ASSERT_GE(b.size(), 57u);
  for (std::string* s : {&a, &b}) s->replace(21, 36, 36, '-');
  const size_t common = std::min(a.size(), b.size());
  const auto first_difference = std::mismatch(a.begin(), a.begin() + ptrdiff_t(common), b.begin());
  EXPECT_TRUE(a == b) << "sizes " << a.size() << " and " << b.size()
                      << ", first difference at byte " << first_difference.first - a.begin();
}

// `file` (a seekable OpenVDB file as io::Archive writes it) without the grids' "file_delayed_load"
// metadata (DelayedLoadMetadata, an optional index for delayed loading that our writer does not
// store), with each grid's metadata count and stream positions adjusted to match.
std::string without_delayed_load_metadata(const std::string& file) {
  size_t at = 57;
  const auto u32 = [&](size_t pos) {
    uint32_t v;
    std::memcpy(&v, file.data() + pos, 4);
    return v;
  };
  const auto skip_string = [&](size_t& pos) { pos += 4 + u32(pos); };
  at += 4 + 0;  // file metadata: none (count 0)
  const uint32_t grids = u32(at);
  at += 4;
  std::string out = file.substr(0, at);
  int64_t removed = 0;
  for (uint32_t n = 0; n < grids; ++n) {
    size_t pos = at;
    for (int s = 0; s < 3; ++s) skip_string(pos);
    out += file.substr(at, pos - at);
    int64_t positions[3];
    std::memcpy(positions, file.data() + pos, sizeof positions);
    std::string grid = file.substr(size_t(positions[0]), size_t(positions[2] - positions[0]));
    size_t meta = 8;  // after the compression flags and the metadata count
    const uint32_t count = u32(size_t(positions[0]) + 4);
    int64_t cut = 0;
    for (uint32_t m = 0; m < count; ++m) {
      const size_t entry = meta;
      const std::string name = grid.substr(meta + 4, u32(size_t(positions[0]) + meta));
      for (int s = 0; s < 2; ++s) meta += 4 + u32(size_t(positions[0]) + meta);
      meta += 4 + u32(size_t(positions[0]) + meta);
      if (name == "file_delayed_load") {
        grid.erase(entry, meta - entry);
        cut = int64_t(meta - entry);
        const uint32_t fewer = count - 1;
        std::memcpy(grid.data() + 4, &fewer, 4);
        break;
      }
    }
    const int64_t shifted[3] = {positions[0] - removed, positions[1] - removed - cut,
                                positions[2] - removed - cut};
    out.append(reinterpret_cast<const char*>(shifted), sizeof shifted);
    out += grid;
    removed += cut;
    at = size_t(positions[2]);
  }
  return out;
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

TEST(Vdb, FileWithAttributesIsByteForByteWhatOpenVdbWritesButItsDelayedLoadIndex) {
  openvdb::initialize();
  const test::ScratchDir dir("io_vdb");
  const Grid g = spread_grid();
  const std::set<test::Voxel> voxels = spread_voxels(g);
  for (const char* list : {"color,material,normal,primitive", "normal", "material", "primitive"})
    for (const int64_t tile : {16, 1024}) {
      const std::string path = dir.file("a" + std::to_string(tile) + ".vdb");
      io::write_voxels(path, test::attributed_set(g, voxels, test::attributes(list), tile));
      SCOPED_TRACE(std::string(list) + " tile " + std::to_string(tile));
      expect_same_but_uuid(file_bytes(path), without_delayed_load_metadata(ReferenceArchive().bytes(
                                                 g, voxels, test::attributes(list))));
    }
}

// More leaves than the writer encodes in one parallel batch (8192): the batches meet in the middle
// of internal nodes, and the file is still byte for byte OpenVDB's.
TEST(Vdb, ManyBatchesOfLeavesAreByteForByteWhatOpenVdbWrites) {
  openvdb::initialize();
  const test::ScratchDir dir("io_vdb");
  const Grid g = spread_grid();
  std::set<test::Voxel> voxels = test::scattered_voxels(g, 20000, 33);
  for (const test::Voxel& v : spread_voxels(g)) voxels.insert(v);
  const std::string path = dir.file("batches.vdb");
  io::write_voxels(path, test::attributed_set(g, voxels, {}, 256));
  expect_same_but_uuid(file_bytes(path), ReferenceArchive().bytes(g, voxels));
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

TEST(Vdb, EveryVec3ValueReadBackThroughOpenVdbIsTheVoxelsAttribute) {
  const test::ScratchDir dir("io_vdb");
  const Grid g = test::small_grid();
  std::set<test::Voxel> voxels = test::scattered_voxels(g, 900, 8);
  for (const test::Voxel& v : test::box_voxels({8, 8, 8}, {16, 16, 16})) voxels.insert(v);
  const std::string path = dir.file("vec3.vdb");
  io::write_voxels(path, test::attributed_set(g, voxels, test::attributes("color,normal"), 16));
  const auto colors = active_values<openvdb::Vec3SGrid>(path, "color");
  const auto normals = active_values<openvdb::Vec3SGrid>(path, "normal");
  ASSERT_EQ(colors.size(), voxels.size());
  ASSERT_EQ(normals.size(), voxels.size());
  for (const test::Voxel& v : voxels) {
    const test::VoxelValues x = test::values_at(v);
    const std::array<float, 4> linear = unpack_rgba8(x.color);
    ASSERT_EQ(colors.at(v), openvdb::Vec3s(linear[0], linear[1], linear[2]))
        << v[0] << " " << v[1] << " " << v[2];
    ASSERT_EQ(normals.at(v), openvdb::Vec3s(x.normal[0], x.normal[1], x.normal[2]))
        << v[0] << " " << v[1] << " " << v[2];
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
