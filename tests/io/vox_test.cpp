// Tests of the .vox writer (core/io/src/export_vox.cpp): the chunks are parsed back here and the
// scene graph is resolved to world voxel positions.
#include <gtest/gtest.h>

#include <cstring>
#include <functional>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string>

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
std::multiset<Voxel> resolve(const VoxScene& scene, std::set<int32_t>* models_seen) {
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
        world.insert({t[0] + v[0] - m.size[0] / 2, t[1] + v[1] - m.size[1] / 2,
                      t[2] + v[2] - m.size[2] / 2});
      }
    } else {
      ADD_FAILURE() << "dangling node " << node;
    }
  };
  visit(0, {0, 0, 0});
  return world;
}

std::string write_and_read(const std::string& name, const VoxelSet& set) {
  const test::ScratchDir dir("io_vox");
  const std::string path = dir.file(name);
  io::write_voxels(path, set);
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
}

}  // namespace
}  // namespace topovox
