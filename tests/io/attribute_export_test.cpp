// Tests of the attributes in the voxel files (core/io/src/export*.cpp): each format is read back
// here by its own parser (PLY header and records, .ijk columns, OpenVDB grids) and every voxel's
// values compared with the hand-built set's; files of sets without attributes are unchanged.
#include <gtest/gtest.h>

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>

#include <cstring>
#include <map>
#include <sstream>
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

std::string write_read(const test::ScratchDir& dir, const std::string& name, const VoxelSet& set) {
  const std::string path = dir.file(name);
  io::write_voxels(path, set);
  return test::read_text(path);
}

Voxel voxel_of_centre(const Grid& g, float x, float y, float z) {
  return {int64_t(std::floor((x - g.origin.x) / g.voxel_size)),
          int64_t(std::floor((y - g.origin.y) / g.voxel_size)),
          int64_t(std::floor((z - g.origin.z) / g.voxel_size))};
}

// A binary little-endian PLY's vertex records by property name (values as double).
struct PlyFile {
  std::vector<std::pair<std::string, std::string>> properties;  // type, name
  std::vector<std::map<std::string, double>> vertices;
  std::string header;
};

PlyFile parse_ply(const std::string& file) {
  PlyFile ply;
  const size_t end = file.find("end_header\n");
  EXPECT_NE(end, std::string::npos);
  ply.header = file.substr(0, end + 11);
  std::istringstream lines(ply.header);
  size_t count = 0;
  for (std::string line; std::getline(lines, line);) {
    std::istringstream words(line);
    std::string first, a, b;
    words >> first >> a >> b;
    if (first == "element") count = std::stoul(b);
    if (first == "property") ply.properties.push_back({a, b});
  }
  size_t at = end + 11;
  for (size_t v = 0; v < count; ++v) {
    std::map<std::string, double> record;
    for (const auto& [type, name] : ply.properties) {
      if (type == "float") {
        float f;
        std::memcpy(&f, file.data() + at, 4);
        record[name] = f;
        at += 4;
      } else if (type == "int") {
        int32_t i;
        std::memcpy(&i, file.data() + at, 4);
        record[name] = i;
        at += 4;
      } else if (type == "uchar") {
        record[name] = uint8_t(file[at]);
        at += 1;
      } else {
        ADD_FAILURE() << "unexpected type " << type;
      }
    }
    ply.vertices.push_back(record);
  }
  EXPECT_EQ(at, file.size());
  return ply;
}

TEST(PlyAttributes, EveryVertexCarriesItsVoxelsValuesAsNamedProperties) {
  const test::ScratchDir dir("io_attr_ply");
  const Grid g = small_grid();
  const std::set<Voxel> voxels = test::scattered_voxels(g, 1500, 4);
  const PlyFile ply =
      parse_ply(write_read(dir, "a.ply", attributed_set(g, voxels, test::all_attributes())));
  const std::vector<std::pair<std::string, std::string>> expected_properties = {
      {"float", "x"},      {"float", "y"},    {"float", "z"},     {"uchar", "red"},
      {"uchar", "green"},  {"uchar", "blue"}, {"uchar", "alpha"}, {"int", "material"},
      {"float", "nx"},     {"float", "ny"},   {"float", "nz"},    {"int", "geometry"},
      {"int", "primitive"}};
  EXPECT_EQ(ply.properties, expected_properties);
  ASSERT_EQ(ply.vertices.size(), voxels.size());
  std::set<Voxel> seen;
  for (const auto& r : ply.vertices) {
    const Voxel v = voxel_of_centre(g, float(r.at("x")), float(r.at("y")), float(r.at("z")));
    seen.insert(v);
    const VoxelValues x = test::values_at(v);
    EXPECT_EQ(r.at("red"), x.color & 0xFF);
    EXPECT_EQ(r.at("green"), (x.color >> 8) & 0xFF);
    EXPECT_EQ(r.at("blue"), (x.color >> 16) & 0xFF);
    EXPECT_EQ(r.at("alpha"), x.color >> 24);
    EXPECT_EQ(r.at("material"), x.material);
    EXPECT_EQ(float(r.at("nx")), x.normal[0]);
    EXPECT_EQ(float(r.at("ny")), x.normal[1]);
    EXPECT_EQ(float(r.at("nz")), x.normal[2]);
    EXPECT_EQ(r.at("geometry"), int32_t(x.geometry));
    EXPECT_EQ(r.at("primitive"), int32_t(x.primitive));
  }
  EXPECT_TRUE(seen == voxels);
}

TEST(PlyAttributes, PositionsAreThoseOfTheOneBitFileAndASubsetWritesOnlyItsProperties) {
  const test::ScratchDir dir("io_attr_ply");
  const Grid g = small_grid();
  const std::set<Voxel> voxels = test::scattered_voxels(g, 800, 5);
  const PlyFile plain = parse_ply(write_read(dir, "p.ply", attributed_set(g, voxels, {})));
  const PlyFile with =
      parse_ply(write_read(dir, "n.ply", attributed_set(g, voxels, test::attributes("normal"))));
  EXPECT_EQ(plain.properties.size(), 3u);
  ASSERT_EQ(with.properties.size(), 6u);
  EXPECT_EQ(with.properties[3].second, "nx");
  ASSERT_EQ(plain.vertices.size(), with.vertices.size());
  for (size_t v = 0; v < plain.vertices.size(); ++v)
    for (const char* axis : {"x", "y", "z"})
      EXPECT_EQ(plain.vertices[v].at(axis), with.vertices[v].at(axis));
}

TEST(IjkAttributes, ColumnsLineNamesTheColumnsAndEveryLineHoldsItsVoxelsValues) {
  const test::ScratchDir dir("io_attr_ijk");
  const Grid g = small_grid();
  const std::set<Voxel> voxels = test::scattered_voxels(g, 1200, 6);
  const std::string file =
      write_read(dir, "a.ijk", attributed_set(g, voxels, test::all_attributes(), 8));
  std::istringstream lines(file);
  std::vector<std::string> columns;
  std::set<Voxel> seen;
  for (std::string line; std::getline(lines, line);) {
    std::istringstream words(line);
    if (line.rfind("# columns ", 0) == 0) {
      std::string w;
      words >> w >> w;
      while (words >> w) columns.push_back(w);
      continue;
    }
    if (line[0] == '#') continue;
    ASSERT_EQ(columns, (std::vector<std::string>{"i", "j", "k", "r", "g", "b", "a", "material",
                                                 "nx", "ny", "nz", "geometry", "primitive"}));
    Voxel v;
    int64_t rgba[4], material, geometry, primitive;
    float n[3];
    words >> v[0] >> v[1] >> v[2] >> rgba[0] >> rgba[1] >> rgba[2] >> rgba[3] >> material >> n[0] >>
        n[1] >> n[2] >> geometry >> primitive;
    ASSERT_TRUE(words && words.eof()) << line;
    seen.insert(v);
    const VoxelValues x = test::values_at(v);
    for (int c = 0; c < 4; ++c) EXPECT_EQ(rgba[c], (x.color >> (8 * c)) & 0xFF) << line;
    EXPECT_EQ(material, x.material) << line;
    for (size_t c = 0; c < 3; ++c) EXPECT_EQ(n[c], x.normal[c]) << line;  // exact: shortest form
    EXPECT_EQ(geometry, int32_t(x.geometry)) << line;
    EXPECT_EQ(primitive, int32_t(x.primitive)) << line;
  }
  EXPECT_TRUE(seen == voxels);
}

TEST(IjkAttributes, ReaderStillReadsTheOneBitFileAndTilingDoesNotChangeIt) {
  const test::ScratchDir dir("io_attr_ijk");
  const Grid g = small_grid();
  const std::set<Voxel> voxels = test::scattered_voxels(g, 900, 7);
  const std::string tiled = write_read(dir, "t.ijk", attributed_set(g, voxels, {}, 8));
  const std::string one = write_read(
      dir, "o.ijk", voxel_set_from_indices(g, std::vector<Voxel>(voxels.begin(), voxels.end())));
  EXPECT_EQ(tiled, one);
  EXPECT_EQ(tiled.find("# columns"), std::string::npos);
}

// Every .vdb grid by name.
std::map<std::string, openvdb::GridBase::Ptr> read_vdb(const std::string& path) {
  openvdb::initialize();
  openvdb::io::File file(path);
  file.open();
  std::map<std::string, openvdb::GridBase::Ptr> grids;
  for (auto it = file.beginName(); it != file.endName(); ++it) grids[*it] = file.readGrid(*it);
  file.close();
  return grids;
}

template <class GridT, class Check>
void expect_grid(const std::map<std::string, openvdb::GridBase::Ptr>& grids, const char* name,
                 const std::set<Voxel>& voxels, const openvdb::BoolGrid& topology, Check&& check) {
  ASSERT_TRUE(grids.count(name)) << name;
  const auto grid = openvdb::gridPtrCast<GridT>(grids.at(name));
  ASSERT_TRUE(grid) << name << " has the wrong value type";
  EXPECT_EQ(grid->activeVoxelCount(), voxels.size()) << name;
  EXPECT_TRUE(grid->tree().hasSameTopology(topology.tree())) << name;
  EXPECT_EQ(grid->transform(), topology.transform()) << name;
  for (const char* key : {"topovox_origin", "topovox_voxel_size", "topovox_dims"})
    EXPECT_TRUE((*grid)[key]) << name << " lacks " << key;
  for (auto it = grid->cbeginValueOn(); it; ++it) {
    const openvdb::Coord c = it.getCoord();
    const Voxel v{c.x(), c.y(), c.z()};
    ASSERT_TRUE(voxels.count(v)) << name;
    check(test::values_at(v), it.getValue());
  }
}

TEST(VdbAttributes, EachAttributeIsAGridWithTheVoxelsTopologyAndTheVoxelsValues) {
  const test::ScratchDir dir("io_attr_vdb");
  const Grid g = small_grid();
  const std::set<Voxel> voxels = test::scattered_voxels(g, 1500, 8);
  const std::string path = dir.file("a.vdb");
  io::write_voxels(path, attributed_set(g, voxels, test::all_attributes()));
  const auto grids = read_vdb(path);
  EXPECT_EQ(grids.size(), 6u);
  const auto bits = openvdb::gridPtrCast<openvdb::BoolGrid>(grids.at("voxels"));
  ASSERT_TRUE(bits);
  expect_grid<openvdb::Vec3SGrid>(
      grids, "color", voxels, *bits, [](const VoxelValues& x, const openvdb::Vec3s& c) {
        for (int ch = 0; ch < 3; ++ch) {
          // linear: the sRGB byte decoded by the standard's curve
          const double s = double((x.color >> (8 * ch)) & 0xFF) / 255;
          const double linear = s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4);
          EXPECT_NEAR(c[ch], linear, 1e-6);
        }
      });
  expect_grid<openvdb::Int32Grid>(
      grids, "material", voxels, *bits,
      [](const VoxelValues& x, int32_t m) { EXPECT_EQ(m, int32_t(x.material)); });
  expect_grid<openvdb::Vec3SGrid>(
      grids, "normal", voxels, *bits, [](const VoxelValues& x, const openvdb::Vec3s& n) {
        EXPECT_EQ(n, openvdb::Vec3s(x.normal[0], x.normal[1], x.normal[2]));
      });
  expect_grid<openvdb::Int32Grid>(
      grids, "geometry", voxels, *bits,
      [](const VoxelValues& x, int32_t v) { EXPECT_EQ(v, int32_t(x.geometry)); });
  expect_grid<openvdb::Int32Grid>(
      grids, "primitive", voxels, *bits,
      [](const VoxelValues& x, int32_t v) { EXPECT_EQ(v, int32_t(x.primitive)); });
}

TEST(VdbAttributes, WithoutAttributesTheFileHoldsOnlyTheVoxelsGrid) {
  const test::ScratchDir dir("io_attr_vdb");
  const Grid g = small_grid();
  const std::set<Voxel> voxels = test::scattered_voxels(g, 300, 9);
  const std::string tiled = dir.file("t.vdb");
  io::write_voxels(tiled, attributed_set(g, voxels, {}, 8));
  EXPECT_EQ(read_vdb(tiled).size(), 1u);
}

TEST(AttributeGate, BinvoxRefusesASetWithAttributesNamingThePath) {
  const test::ScratchDir dir("io_attr_gate");
  const Grid g = small_grid();
  const std::string path = dir.file("a.binvox");
  try {
    io::write_voxels(
        path, attributed_set(g, test::scattered_voxels(g, 50, 1), test::attributes("material")));
    ADD_FAILURE() << "written";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find(path + ": binvox has no attributes"), std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(AttributeGate, ArraysThatDoNotMatchTheVoxelsAreRefusedByEveryFormat) {
  const test::ScratchDir dir("io_attr_gate");
  const Grid g = small_grid();
  for (const char* field : {"color", "normal", "primitive"}) {
    VoxelSet good = attributed_set(g, test::scattered_voxels(g, 200, 2), test::all_attributes());
    VoxelSet bad(g);
    bool first = true;
    for (const TileBricks& t : good.tiles()) {
      TileBricks copy = t;
      if (first && std::string(field) == "color") copy.attributes.color.pop_back();
      if (first && std::string(field) == "normal") copy.attributes.normal.push_back(0);
      if (first && std::string(field) == "primitive") copy.attributes.primitive.clear();
      first = false;
      bad.append(std::move(copy));
    }
    for (const std::string& ext : io::voxel_output_extensions()) {
      const std::string path = dir.file(std::string("bad") + ext);
      try {
        io::write_voxels(path, bad);
        ADD_FAILURE() << path << " written with a short " << field << " array";
      } catch (const Error& e) {
        EXPECT_EQ(e.code(), StatusCode::kInvalidArgument) << e.what();
        EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      }
    }
  }
}

TEST(AttributeLocator, FindsEveryVoxelsValueWhateverTheBrickOrder) {
  const Grid g = small_grid();
  const std::set<Voxel> voxels = test::scattered_voxels(g, 2000, 3);
  const VoxelSet set = attributed_set(g, voxels, test::all_attributes(), 8);
  const AttributeLocator locator(set);
  std::vector<const Brick*> bricks;
  for (const TileBricks& t : set.tiles())
    for (const Brick& b : t.bricks) bricks.push_back(&b);
  std::reverse(bricks.begin(), bricks.end());
  size_t checked = 0;
  for (const Brick* b : bricks) {
    const AttributeLocator::Where where = locator.find(*b);
    for (int lz = 0; lz < 8; ++lz)
      for (int ly = 0; ly < 8; ++ly)
        for (int lx = 0; lx < 8; ++lx) {
          if (!b->test(lx, ly, lz)) continue;
          const uint64_t n = locator.index(where, *b, lx, ly, lz);
          const Voxel v{b->coord.x * 8 + lx, b->coord.y * 8 + ly, b->coord.z * 8 + lz};
          EXPECT_EQ(where.attributes->primitive[n], test::values_at(v).primitive);
          EXPECT_EQ(where.attributes->color[n], test::values_at(v).color);
          ++checked;
        }
  }
  EXPECT_EQ(checked, voxels.size());
  EXPECT_TRUE(attributes_consistent(set));
  EXPECT_EQ(carried_attributes(set), test::all_attributes());
}

}  // namespace
}  // namespace topovox
