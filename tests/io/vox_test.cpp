// Tests of the .vox writer (core/io/src/export_vox.cpp): the chunks are parsed back here and the
// scene graph is resolved to world voxel positions.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string>

#include "io/attributed_set.h"
#include "support/scratch_dir.h"
#include "topovox/io/voxel_io.h"

namespace topovox {
namespace {

using Voxel = std::array<int64_t, 3>;

struct VoxModel {
  std::array<int32_t, 3> size{};
  std::vector<std::array<uint8_t, 4>> voxels;  // x y z colour
};

struct VoxScene {
  std::vector<VoxModel> models;
  std::map<int32_t, std::pair<int32_t, std::array<int32_t, 3>>> transforms;  // id -> child, _t
  std::map<int32_t, std::vector<int32_t>> groups;                            // id -> children
  std::map<int32_t, int32_t> shapes;                                         // id -> model
  std::vector<uint32_t> palette;  // the RGBA chunk's 256 entries (entry e: colour index e + 1)
};

class Reader {
 public:
  explicit Reader(const std::string& data) : data_(data) {}
  int32_t i32() {
    EXPECT_LE(pos_ + 4, data_.size());
    int32_t v = 0;
    if (pos_ + 4 <= data_.size()) std::memcpy(&v, data_.data() + pos_, 4);
    pos_ += 4;
    return v;
  }
  std::string str(size_t n) {
    std::string s = data_.substr(std::min(pos_, data_.size()), n);
    pos_ += n;
    return s;
  }
  std::string str() { return str(size_t(i32())); }
  std::map<std::string, std::string> dict() {
    std::map<std::string, std::string> d;
    for (int32_t n = i32(); n > 0; --n) {
      std::string key = str();
      d[key] = str();
    }
    return d;
  }
  size_t pos() const { return pos_; }
  void seek(size_t p) { pos_ = p; }

 private:
  const std::string& data_;
  size_t pos_ = 0;
};

VoxScene parse_vox(const std::string& file) {
  VoxScene scene;
  Reader r(file);
  EXPECT_EQ(r.str(4), "VOX ");
  EXPECT_EQ(r.i32(), 150);
  EXPECT_EQ(r.str(4), "MAIN");
  EXPECT_EQ(r.i32(), 0);
  EXPECT_EQ(size_t(r.i32()), file.size() - 20);  // MAIN's children are the rest of the file
  while (r.pos() + 12 <= file.size()) {
    const std::string id = r.str(4);
    const int32_t content = r.i32(), children = r.i32();
    EXPECT_EQ(children, 0) << id;
    const size_t end = r.pos() + size_t(content);
    if (id == "SIZE") {
      VoxModel m;
      for (int a = 0; a < 3; ++a) m.size[size_t(a)] = r.i32();
      scene.models.push_back(m);
    } else if (id == "XYZI") {
      EXPECT_FALSE(scene.models.empty());
      const int32_t n = r.i32();
      EXPECT_EQ(content, 4 + 4 * n);
      for (int32_t v = 0; v < n; ++v) {
        const std::string b = r.str(4);
        scene.models.back().voxels.push_back(
            {uint8_t(b[0]), uint8_t(b[1]), uint8_t(b[2]), uint8_t(b[3])});
      }
    } else if (id == "nTRN") {
      const int32_t node = r.i32();
      r.dict();
      const int32_t child = r.i32();
      EXPECT_EQ(r.i32(), -1);  // reserved
      r.i32();                 // layer
      const int32_t frames = r.i32();
      EXPECT_EQ(frames, 1);
      std::array<int32_t, 3> t{};
      const auto attributes = r.dict();
      if (auto it = attributes.find("_t"); it != attributes.end()) {
        std::istringstream s(it->second);
        s >> t[0] >> t[1] >> t[2];
      }
      scene.transforms[node] = {child, t};
    } else if (id == "nGRP") {
      const int32_t node = r.i32();
      r.dict();
      std::vector<int32_t>& kids = scene.groups[node];
      for (int32_t n = r.i32(); n > 0; --n) kids.push_back(r.i32());
    } else if (id == "nSHP") {
      const int32_t node = r.i32();
      r.dict();
      EXPECT_EQ(r.i32(), 1);
      scene.shapes[node] = r.i32();
      r.dict();
    } else if (id == "RGBA") {
      EXPECT_TRUE(scene.palette.empty()) << "two RGBA chunks";
      EXPECT_EQ(content, 1024);
      for (int e = 0; e < 256; ++e) scene.palette.push_back(uint32_t(r.i32()));
    } else {
      ADD_FAILURE() << "unexpected chunk " << id;
    }
    EXPECT_EQ(r.pos(), end) << id;
    r.seek(end);
  }
  EXPECT_EQ(r.pos(), file.size());
  return scene;
}

// World voxel positions through the scene graph: MagicaVoxel puts model voxel v at
// translation + v - floor(size / 2).
// `indices`, if given, gets each world voxel's colour index.
std::multiset<Voxel> resolve(const VoxScene& scene, std::set<int32_t>* models_seen,
                             std::map<Voxel, uint8_t>* indices = nullptr) {
  std::multiset<Voxel> world;
  std::function<void(int32_t, std::array<int64_t, 3>)> visit = [&](int32_t node,
                                                                   std::array<int64_t, 3> t) {
    if (auto tr = scene.transforms.find(node); tr != scene.transforms.end()) {
      for (size_t a = 0; a < 3; ++a) t[a] += tr->second.second[a];
      visit(tr->second.first, t);
    } else if (auto g = scene.groups.find(node); g != scene.groups.end()) {
      for (int32_t child : g->second) visit(child, t);
    } else if (auto s = scene.shapes.find(node); s != scene.shapes.end()) {
      models_seen->insert(s->second);
      const VoxModel& m = scene.models.at(size_t(s->second));
      for (const auto& v : m.voxels) {
        EXPECT_LT(v[0], m.size[0]);
        EXPECT_LT(v[1], m.size[1]);
        EXPECT_LT(v[2], m.size[2]);
        EXPECT_NE(v[3], 0);  // colour index 0 would be an empty voxel
        const Voxel w = {t[0] + v[0] - m.size[0] / 2, t[1] + v[1] - m.size[1] / 2,
                         t[2] + v[2] - m.size[2] / 2};
        world.insert(w);
        if (indices) (*indices)[w] = v[3];
      }
    } else {
      ADD_FAILURE() << "dangling node " << node;
    }
  };
  visit(0, {0, 0, 0});
  return world;
}

std::string write_and_read(const std::string& name, const VoxelSet& set,
                           io::VoxelWriteReport* report = nullptr) {
  const test::ScratchDir dir("io_vox");
  const std::string path = dir.file(name);
  const io::VoxelWriteReport r = io::write_voxels(path, set);
  if (report) *report = r;
  return test::read_text(path);
}

TEST(Vox, SplitsWideGridsIntoModels) {
  Grid g;
  g.dims = {600, 300, 40};  // 3 x 2 blocks of 256; block (1, 1) is left empty
  std::set<Voxel> voxels;
  std::mt19937 rng(11);
  while (voxels.size() < 30000) {
    const Voxel v = {std::uniform_int_distribution<int64_t>(0, 599)(rng),
                     std::uniform_int_distribution<int64_t>(0, 299)(rng),
                     std::uniform_int_distribution<int64_t>(0, 39)(rng)};
    if (v[0] / 256 == 1 && v[1] / 256 == 1) continue;
    voxels.insert(v);
  }
  voxels.insert({599, 299, 39});
  const VoxelSet set = voxel_set_from_indices(g, {voxels.begin(), voxels.end()});
  const VoxScene scene = parse_vox(write_and_read("wide.vox", set));

  ASSERT_EQ(scene.models.size(), 5u);
  std::multiset<std::array<int32_t, 3>> sizes;
  size_t total = 0;
  for (const VoxModel& m : scene.models) {
    sizes.insert(m.size);
    total += m.voxels.size();
  }
  const std::multiset<std::array<int32_t, 3>> expected_sizes = {
      {256, 256, 40}, {256, 256, 40}, {88, 256, 40}, {256, 44, 40}, {88, 44, 40}};
  EXPECT_EQ(sizes, expected_sizes);
  EXPECT_EQ(total, voxels.size());

  std::set<int32_t> seen;
  const std::multiset<Voxel> world = resolve(scene, &seen);
  EXPECT_EQ(seen.size(), 5u);  // every model is placed exactly once
  EXPECT_EQ(world, std::multiset<Voxel>(voxels.begin(), voxels.end()));
}

TEST(Vox, SmallGridIsOneModelAtItsOwnPosition) {
  Grid g;
  g.dims = {10, 21, 3};
  const std::vector<Voxel> voxels = {{0, 0, 0}, {9, 20, 2}, {4, 7, 1}};
  const VoxScene scene = parse_vox(write_and_read("small.vox", voxel_set_from_indices(g, voxels)));
  ASSERT_EQ(scene.models.size(), 1u);
  EXPECT_EQ(scene.models[0].size, (std::array<int32_t, 3>{10, 21, 3}));
  std::set<int32_t> seen;
  EXPECT_EQ(resolve(scene, &seen), std::multiset<Voxel>(voxels.begin(), voxels.end()));
  EXPECT_TRUE(scene.palette.empty());  // one bit: the default palette, no RGBA chunk
}

// Oklab plus alpha of an RGBA8 colour, computed here from the published definition (sRGB curve,
// the LMS matrices, cube roots), not through the writer.
std::array<double, 4> oklab(uint32_t rgba) {
  double lin[3];
  for (int c = 0; c < 3; ++c) {
    const double s = double((rgba >> (8 * c)) & 0xFF) / 255;
    lin[c] = s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4);
  }
  const double l = std::cbrt(0.4122214708 * lin[0] + 0.5363325363 * lin[1] + 0.0514459929 * lin[2]);
  const double m = std::cbrt(0.2119034982 * lin[0] + 0.6806995451 * lin[1] + 0.1073969566 * lin[2]);
  const double s = std::cbrt(0.0883024619 * lin[0] + 0.2817188376 * lin[1] + 0.6299787005 * lin[2]);
  return {0.2104542553 * l + 0.7936177850 * m - 0.0040720468 * s,
          1.9779984951 * l - 2.4285922050 * m + 0.4505937099 * s,
          0.0259040371 * l + 0.7827717662 * m - 0.8086757660 * s, double(rgba >> 24) / 255};
}

double oklab_distance(uint32_t a, uint32_t b) {
  const auto p = oklab(a), q = oklab(b);
  double d = 0;
  for (size_t c = 0; c < 4; ++c) d += (p[c] - q[c]) * (p[c] - q[c]);
  return std::sqrt(d);
}

// Every voxel of `set` (colours `colour_of`) with the palette colour the file gives it.
struct PaletteCheck {
  double mean_error = 0, max_error = 0;
  std::map<Voxel, uint8_t> indices;
  VoxScene scene;
};
PaletteCheck check_palette(const std::string& file, const std::set<Voxel>& voxels,
                           const std::function<uint32_t(const Voxel&)>& colour_of) {
  PaletteCheck check;
  check.scene = parse_vox(file);
  EXPECT_EQ(check.scene.palette.size(), 256u);
  std::set<int32_t> seen;
  const std::multiset<Voxel> world = resolve(check.scene, &seen, &check.indices);
  EXPECT_EQ(world, std::multiset<Voxel>(voxels.begin(), voxels.end()));
  if (check.scene.palette.size() != 256) return check;
  for (const auto& [v, index] : check.indices) {
    const double e = oklab_distance(colour_of(v), check.scene.palette[index - 1u]);
    check.mean_error += e / double(voxels.size());
    check.max_error = std::max(check.max_error, e);
  }
  return check;
}

TEST(VoxPalette, AtMost255DistinctColoursAreExact) {
  Grid g;
  g.dims = {40, 30, 20};
  const std::set<Voxel> voxels = test::scattered_voxels(g, 3000, 12);
  const auto colour = [](const Voxel& v) {  // 255 colours
    const uint32_t n = uint32_t((v[0] * 7 + v[1] * 3 + v[2]) % 255);
    return (n * 37 & 0xFF) | (n * 101 & 0xFF) << 8 | (n * 13 & 0xFF) << 16 | 0xFFu << 24;
  };
  const AttributeSet color = test::attributes("color");
  const auto values = test::with_color(colour);
  io::VoxelWriteReport report;
  const PaletteCheck check = check_palette(
      write_and_read("exact.vox", test::attributed_set(g, voxels, color, 16, values), &report),
      voxels, colour);
  EXPECT_EQ(check.max_error, 0);
  EXPECT_EQ(report.palette_entries, 255);
  EXPECT_EQ(report.palette_mean_error, 0);
  EXPECT_EQ(report.palette_max_error, 0);
}

// A gradient through the whole RGB cube (24,576 distinct colours, the worst case for 255
// entries: nothing to cluster): median cut keeps the mean error under 0.03 and the max under 0.2
// in Oklab (L spans [0, 1]; a uniform 255-level grid of the cube is about 0.03 apart), and the
// report says what the test measures.
TEST(VoxPalette, GradientErrorIsBoundedAndReportedAsMeasured) {
  Grid g;
  g.dims = {64, 64, 16};
  std::set<Voxel> voxels;
  for (int64_t i = 0; i < 64; ++i)
    for (int64_t j = 0; j < 64; ++j)
      for (int64_t k = 0; k < 16; k += 3) voxels.insert({i, j, k});
  const auto colour = [](const Voxel& v) {
    return uint32_t(v[0] * 4) | uint32_t(v[1] * 4) << 8 | uint32_t(v[2] * 16) << 16 | 0xFFu << 24;
  };
  const AttributeSet color = test::attributes("color");
  const auto values = test::with_color(colour);
  io::VoxelWriteReport report;
  const std::string file =
      write_and_read("gradient.vox", test::attributed_set(g, voxels, color, 16, values), &report);
  const PaletteCheck check = check_palette(file, voxels, colour);
  EXPECT_LT(check.mean_error, 0.03);
  EXPECT_LT(check.max_error, 0.2);
  EXPECT_EQ(report.palette_entries, 255);
  EXPECT_NEAR(report.palette_mean_error, check.mean_error, 1e-5);
  EXPECT_NEAR(report.palette_max_error, check.max_error, 1e-5);
  // Deterministic: the same colours in another tiling give the same bytes.
  EXPECT_EQ(write_and_read("gradient8.vox", test::attributed_set(g, voxels, color, 8, values)),
            file);
}

TEST(VoxPalette, MaterialWithoutColourGivesOneEntryPerMaterialAcrossModels) {
  Grid g;
  g.dims = {300, 20, 12};  // two models
  const std::set<Voxel> voxels = test::scattered_voxels(g, 4000, 13);
  const AttributeSet material = test::attributes("material");
  const auto values = [](const Voxel& v) {
    test::VoxelValues x = test::values_at(v);
    x.material = uint32_t(v[0] % 7) * 10 + 3;  // 7 materials, ids not dense
    return x;
  };
  const VoxScene scene = parse_vox(
      write_and_read("material.vox", test::attributed_set(g, voxels, material, 16, values)));
  EXPECT_EQ(scene.models.size(), 2u);
  std::set<int32_t> seen;
  std::map<Voxel, uint8_t> indices;
  EXPECT_EQ(resolve(scene, &seen, &indices), std::multiset<Voxel>(voxels.begin(), voxels.end()));
  std::map<uint32_t, std::set<uint8_t>> index_of_material;
  for (const auto& [v, index] : indices) index_of_material[values(v).material].insert(index);
  std::set<uint8_t> used;
  for (const auto& [m, set] : index_of_material) {
    EXPECT_EQ(set.size(), 1u) << "material " << m;
    used.insert(*set.begin());
  }
  EXPECT_EQ(used.size(), 7u);  // distinct materials, distinct indices
  std::set<uint32_t> colours;
  for (uint8_t index : used) colours.insert(scene.palette.at(index - 1u));
  EXPECT_EQ(colours.size(), 7u);  // and distinct colours
}

}  // namespace
}  // namespace topovox
