// The .vox writer (MagicaVoxel, version 150). MagicaVoxel models are at most 256 voxels per axis,
// so the grid is cut into 256^3 blocks, one model per non-empty block, placed by the scene graph.
//
// Layout: "VOX " 150, then MAIN with children: (SIZE, XYZI) per model, then the scene graph
//   nTRN 0 (root) -> nGRP 1 -> for model m: nTRN 2+2m (frame attribute _t) -> nSHP 3+2m -> model m.
// Without colours or materials: no RGBA chunk, the default palette, every voxel colour index
// kColourIndex. With them: an RGBA chunk after the scene graph (export_vox_palette.cpp makes the
// palette) and each voxel's palette index; the file's RGBA entry e is colour index e + 1.
// Axes are kept as they are (topovox k is MagicaVoxel's z, which is up there). MagicaVoxel puts a
// model's voxel v at _t + v - floor(size / 2), so _t = block start + floor(size / 2) puts voxel
// (i,j,k) at (i,j,k). An empty set is written as one empty model so the file stays loadable.
#include <algorithm>
#include <array>
#include <optional>
#include <string>
#include <tuple>

#include "export_formats.h"

namespace topovox::io::detail {

namespace {

constexpr int64_t kModelSize = 256;  // MagicaVoxel's limit per axis
constexpr int kBricksPerModel = kModelSize / kBrickSize;
constexpr uint8_t kColourIndex = 1;      // colour index in the default palette
constexpr size_t kPaletteEntries = 255;  // colour indices 1..255 (0 is empty)

struct Model {
  std::array<int32_t, 3> block{};  // block coordinate, units of 256 voxels
  std::array<int32_t, 3> size{};   // voxels per axis, the block clipped to the grid
  size_t first = 0, last = 0;      // its bricks: [first, last) of the block-sorted brick list
  uint64_t voxels = 0;
};

// Little-endian byte writer for the chunk contents.
class Bytes {
 public:
  void i32(int64_t v) {
    const uint32_t u = uint32_t(v);
    const uint8_t b[4] = {uint8_t(u), uint8_t(u >> 8), uint8_t(u >> 16), uint8_t(u >> 24)};
    data_.insert(data_.end(), b, b + 4);
  }
  void tag(const char (&id)[5]) { data_.insert(data_.end(), id, id + 4); }
  void str(const std::string& s) {
    i32(int64_t(s.size()));
    data_.insert(data_.end(), s.begin(), s.end());
  }
  // A DICT of (key, value) string pairs.
  void dict(std::initializer_list<std::pair<std::string, std::string>> pairs) {
    i32(int64_t(pairs.size()));
    for (const auto& [key, value] : pairs) {
      str(key);
      str(value);
    }
  }
  // A chunk without children whose content `fill` appends.
  template <class F>
  void chunk(const char (&id)[5], F&& fill) {
    tag(id);
    const size_t size_at = data_.size();
    i32(0);
    i32(0);
    const size_t start = data_.size();
    fill();
    const uint32_t content = uint32_t(data_.size() - start);
    for (int b = 0; b < 4; ++b) data_[size_at + size_t(b)] = uint8_t(content >> (8 * b));
  }
  const std::vector<uint8_t>& data() const { return data_; }
  void clear() { data_.clear(); }

 private:
  std::vector<uint8_t> data_;
};

std::array<int32_t, 3> block_of(const Brick& b) {
  return {b.coord.x / kBricksPerModel, b.coord.y / kBricksPerModel, b.coord.z / kBricksPerModel};
}

bool block_less(const std::array<int32_t, 3>& a, const std::array<int32_t, 3>& b) {
  return std::tie(a[2], a[1], a[0]) < std::tie(b[2], b[1], b[0]);
}

// The palette of the voxel colours, or of their materials when they have no colours; none (the
// default palette) for a set with neither. The key is what the palette maps: colour or material.
struct KeyedPalette {
  VoxPalette palette;
  const std::vector<uint32_t> TileAttributes::*key = nullptr;
};

KeyedPalette palette_of(const VoxelSet& voxels) {
  const AttributeSet carried = carried_attributes(voxels);
  KeyedPalette p;
  if (!carried.color && !carried.material) return p;
  p.key = carried.color ? &TileAttributes::color : &TileAttributes::material;
  std::unordered_map<uint32_t, uint64_t> histogram;
  for (const TileBricks& tile : voxels.tiles())
    for (uint32_t value : tile.attributes.*p.key) ++histogram[value];
  p.palette = carried.color ? quantize_palette(histogram, kPaletteEntries)
                            : material_palette(histogram, kPaletteEntries);
  return p;
}

}  // namespace

void write_vox(OutputFile& out, const VoxelSet& voxels, VoxelWriteReport* report) {
  const Grid& g = voxels.grid();
  std::vector<const Brick*> bricks = bricks_in_order(voxels, out.path());
  std::erase_if(bricks, [](const Brick* b) { return b->empty(); });
  // Stable: within a block the bricks stay in BrickCoord order.
  std::stable_sort(bricks.begin(), bricks.end(), [](const Brick* a, const Brick* b) {
    return block_less(block_of(*a), block_of(*b));
  });
  const KeyedPalette keyed = palette_of(voxels);
  if (report && keyed.key) {
    report->palette_entries = int(keyed.palette.colors.size());
    report->palette_mean_error = keyed.palette.mean_error;
    report->palette_max_error = keyed.palette.max_error;
  }

  std::vector<Model> models;
  for (size_t i = 0; i < bricks.size(); ++i) {
    const std::array<int32_t, 3> block = block_of(*bricks[i]);
    if (models.empty() || models.back().block != block) {
      Model m;
      m.block = block;
      m.first = i;
      for (int a = 0; a < 3; ++a)
        m.size[size_t(a)] =
            int32_t(std::min(kModelSize, g.dims[size_t(a)] - block[size_t(a)] * kModelSize));
      models.push_back(m);
    }
    models.back().last = i + 1;
    models.back().voxels += uint64_t(bricks[i]->count());
  }
  if (models.empty()) {
    Model m;
    for (int a = 0; a < 3; ++a)
      m.size[size_t(a)] = int32_t(std::min(kModelSize, g.dims[size_t(a)]));
    models.push_back(m);
  }

  Bytes scene;
  scene.chunk("nTRN", [&] {
    scene.i32(0);    // node id
    scene.dict({});  // node attributes
    scene.i32(1);    // child: the group
    scene.i32(-1);   // reserved
    scene.i32(-1);   // layer: none for the root
    scene.i32(1);    // frames
    scene.dict({});
  });
  scene.chunk("nGRP", [&] {
    scene.i32(1);
    scene.dict({});
    scene.i32(int64_t(models.size()));
    for (size_t m = 0; m < models.size(); ++m) scene.i32(int64_t(2 + 2 * m));
  });
  for (size_t m = 0; m < models.size(); ++m) {
    const Model& model = models[m];
    std::string t;
    for (int a = 0; a < 3; ++a) {
      const int64_t start = int64_t(model.block[size_t(a)]) * kModelSize;
      if (a) t += ' ';
      t += std::to_string(start + model.size[size_t(a)] / 2);
    }
    scene.chunk("nTRN", [&] {
      scene.i32(int64_t(2 + 2 * m));
      scene.dict({});
      scene.i32(int64_t(3 + 2 * m));
      scene.i32(-1);
      scene.i32(0);  // layer 0
      scene.i32(1);
      scene.dict({{"_t", t}});
    });
    scene.chunk("nSHP", [&] {
      scene.i32(int64_t(3 + 2 * m));
      scene.dict({});
      scene.i32(1);  // one model
      scene.i32(int64_t(m));
      scene.dict({});
    });
  }

  // Chunk sizes are int32: refuse what does not fit rather than write a corrupt file.
  uint64_t children = scene.data().size();
  for (const Model& m : models) children += 12 + 12 + 12 + 4 + 4 * m.voxels;
  if (keyed.key) children += 12 + 4 * 256;  // the RGBA chunk
  if (children > uint64_t{0x7FFFFFFF})
    throw Error(StatusCode::kResourceExhausted,
                out.path() + ": " + std::to_string(voxels.voxel_count()) +
                    " voxels are too many for a .vox file (chunks are limited to 2 GiB)");

  std::optional<AttributeLocator> locator;  // only for a palette: the one-bit file pays nothing
  if (keyed.key) locator.emplace(voxels);
  Bytes head;
  head.tag("VOX ");
  head.i32(150);
  head.tag("MAIN");
  head.i32(0);
  head.i32(int64_t(children));
  out.write(head.data().data(), head.data().size());
  for (const Model& m : models) {
    head.clear();
    head.chunk("SIZE", [&] {
      for (int a = 0; a < 3; ++a) head.i32(m.size[size_t(a)]);
    });
    head.tag("XYZI");
    head.i32(int64_t(4 + 4 * m.voxels));
    head.i32(0);
    head.i32(int64_t(m.voxels));
    out.write(head.data().data(), head.data().size());
    const int64_t x0 = int64_t(m.block[0]) * kModelSize, y0 = int64_t(m.block[1]) * kModelSize,
                  z0 = int64_t(m.block[2]) * kModelSize;
    for (size_t b = m.first; b < m.last; ++b) {
      uint8_t* const begin =
          reinterpret_cast<uint8_t*>(out.reserve(size_t(kBrickSize * kBrickSize * kBrickSize) * 4));
      uint8_t* p = begin;
      const Brick& brick = *bricks[b];
      // The brick's voxels in its own order are its attribute values' order.
      const AttributeLocator::Where where =
          locator ? locator->find(brick) : AttributeLocator::Where{};
      uint64_t n = where.first;
      for_each_voxel_of(brick, [&](int64_t i, int64_t j, int64_t k) {
        p[0] = uint8_t(i - x0);
        p[1] = uint8_t(j - y0);
        p[2] = uint8_t(k - z0);
        p[3] = keyed.key
                   ? uint8_t(1 + keyed.palette.entry_of.at((where.attributes->*keyed.key)[n++]))
                   : kColourIndex;
        p += 4;
      });
      out.commit(size_t(p - begin));
    }
  }
  out.write(scene.data().data(), scene.data().size());
  if (keyed.key) {
    head.clear();
    head.chunk("RGBA", [&] {
      for (size_t e = 0; e < 256; ++e) {
        const uint32_t c = e < keyed.palette.colors.size() ? keyed.palette.colors[e] : 0;
        head.i32(int64_t(c));  // little-endian: the bytes r g b a
      }
    });
    out.write(head.data().data(), head.data().size());
  }
}

}  // namespace topovox::io::detail
