// Internals shared by the voxel writers: brick/voxel iteration, and one writer per format, each
// writing into an OutputFile (output_file.h).
#pragma once

#include <array>
#include <bit>
#include <cmath>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "output_file.h"
#include "topovox/io/voxel_io.h"
#include "topovox/voxel_set.h"

namespace topovox::io::detail {

// Visits every brick in the VoxelSet's iteration order (tiles in order, bricks in tile order).
template <class F>
void for_each_brick(const VoxelSet& set, F&& f) {
  for (const TileBricks& tile : set.tiles())
    for (const Brick& brick : tile.bricks) f(brick);
}

// Visits the voxels of one brick in VoxelSet::for_each_voxel's order (z, then y, then x), without
// the std::function call per voxel.
template <class F>
void for_each_voxel_of(const Brick& brick, F&& f) {
  const int64_t bx = int64_t{brick.coord.x} * kBrickSize;
  const int64_t by = int64_t{brick.coord.y} * kBrickSize;
  const int64_t bz = int64_t{brick.coord.z} * kBrickSize;
  for (int lz = 0; lz < kBrickSize; ++lz) {
    uint64_t word = brick.mask[size_t(lz)];
    while (word) {
      const int bit = std::countr_zero(word);
      word &= word - 1;
      f(bx + (bit & 7), by + (bit >> 3), bz + lz);
    }
  }
}

// The value mask of the OpenVDB leaf that is `brick`. Topovox mask word lz holds bit
// (lx + 8 ly); a leaf's linear offset is (lx << 6) | (ly << 3) | lz, so its word lx holds bit
// (8 ly + lz). Both keep ly in the byte, so the change is, in each byte lane of the eight words
// at once, the 8x8 bit-matrix transpose (word index <-> bit in the byte): three rounds of block
// swaps (4x4, 2x2, 1x1).
inline std::array<uint64_t, 8> vdb_leaf_words(const Brick& brick) {
  std::array<uint64_t, 8> w = brick.mask;
  const auto swap_blocks = [&w](size_t r, size_t step, uint64_t low_bits) {
    const uint64_t t = ((w[r] >> step) ^ w[r + step]) & low_bits;
    w[r + step] ^= t;
    w[r] ^= t << step;
  };
  for (size_t r : {0, 1, 2, 3}) swap_blocks(r, 4, 0x0F0F0F0F0F0F0F0Full);
  for (size_t r : {0, 1, 4, 5}) swap_blocks(r, 2, 0x3333333333333333ull);
  for (size_t r : {0, 2, 4, 6}) swap_blocks(r, 1, 0x5555555555555555ull);
  return w;
}

// The bricks of `set` in BrickCoord order (z, then y, then x), as pointers into the set: no copy of
// the bricks. The tiles of one tile layer (equal tile z, the engine's order) are merged by brick
// coordinate, their bricks being sorted within each tile; a set laid out otherwise is sorted
// whole. Throws Error(kInvalidArgument, "<path>: ...") for a brick coordinate that occurs twice (a
// VoxelSet holds each at most once; writing it would list voxels twice).
std::vector<const Brick*> bricks_in_order(const VoxelSet& set, const std::string& path);
// Error(kInvalidArgument, "<path>: the voxel set holds brick X Y Z twice"): every writer's refusal.
[[noreturn]] void refuse_repeated_brick(const std::string& path, const BrickCoord& c);

// Visits the voxels of `bricks` (from bricks_in_order) in the canonical order of the voxel files:
// sorted by k, then j, then i, whatever the tiling that produced them. f(brick, i0, j, k, bits)
// gets one row of 8 voxels along x of `brick` at a time: voxel (i0 + b, j, k) for each bit b set
// in `bits` (never 0).
template <class F>
void for_each_voxel_row_in_order(const std::vector<const Brick*>& bricks, F&& f) {
  std::vector<size_t> rows;  // starts of the runs of equal brick y in one slab of equal brick z
  for (size_t slab = 0; slab < bricks.size();) {
    const int32_t bz = bricks[slab]->coord.z;
    rows.clear();
    size_t end = slab;
    for (; end < bricks.size() && bricks[end]->coord.z == bz; ++end)
      if (end == slab || bricks[end]->coord.y != bricks[end - 1]->coord.y) rows.push_back(end);
    rows.push_back(end);
    for (int lz = 0; lz < kBrickSize; ++lz) {
      const int64_t k = int64_t{bz} * kBrickSize + lz;
      for (size_t r = 0; r + 1 < rows.size(); ++r) {
        const int64_t j0 = int64_t{bricks[rows[r]]->coord.y} * kBrickSize;
        for (int ly = 0; ly < kBrickSize; ++ly)
          for (size_t b = rows[r]; b < rows[r + 1]; ++b)
            if (const auto bits = uint8_t(bricks[b]->mask[size_t(lz)] >> (8 * ly)))
              f(*bricks[b], int64_t{bricks[b]->coord.x} * kBrickSize, j0 + ly, k, bits);
      }
    }
    slab = end;
  }
}

// The attribute values of voxels met in any brick order (the writers' canonical orders): remembers
// the last brick's place, so that a run of voxels of one brick costs one lookup. Built only for a
// set that carries attributes (`carried`), so that one-bit files cost nothing more.
class VoxelAttributes {
 public:
  VoxelAttributes(const VoxelSet& set, const AttributeSet& carried) {
    if (carried.any()) locator_.emplace(set);
  }
  struct Ref {
    const TileAttributes* arrays;
    uint64_t index;  // of the voxel in each array (times 3 for normal)
  };
  // Voxel (i, j, k), set in `brick` (one of the set's bricks).
  Ref at(const Brick& brick, int64_t i, int64_t j, int64_t k) {
    if (&brick != brick_) {
      where_ = locator_->find(brick);
      brick_ = &brick;
    }
    return {where_.attributes, locator_->index(where_, brick, int(i & 7), int(j & 7), int(k & 7))};
  }

 private:
  std::optional<AttributeLocator> locator_;
  const Brick* brick_ = nullptr;
  AttributeLocator::Where where_;
};

// The format writers. Each writes `voxels` (whose grid is valid and holds every voxel) into `out`,
// naming out.path() in its errors; write_voxels creates `out` and closes it. .png is in a
// module (modules.cpp), which writes through the FileSink interface.
void write_ijk(OutputFile& out, const VoxelSet& voxels);
void write_ply(OutputFile& out, const VoxelSet& voxels);
void write_binvox(OutputFile& out, const VoxelSet& voxels);
void write_vox(OutputFile& out, const VoxelSet& voxels, VoxelWriteReport* report);
// The .vdb (the voxels and the attribute grids), streamed from the bricks (export_vdb.cpp).
void write_vdb(OutputFile& out, const VoxelSet& voxels);
void write_png(FileSink& out, const VoxelSet& voxels, const PngOptions& options);

// A colour as a point (L, a, b, alpha): Oklab (Ottosson 2020) of its linear sRGB, alpha in
// [0, 1]. The .vox palette is quantized in this space.
using OklabAlpha = std::array<double, 4>;

inline OklabAlpha oklab_of(uint32_t rgba8) {
  const std::array<float, 4> lin = unpack_rgba8(rgba8);
  const double r = lin[0], g = lin[1], b = lin[2];
  const double l = std::cbrt(0.4122214708 * r + 0.5363325363 * g + 0.0514459929 * b);
  const double m = std::cbrt(0.2119034982 * r + 0.6806995451 * g + 0.1073969566 * b);
  const double s = std::cbrt(0.0883024619 * r + 0.2817188376 * g + 0.6299787005 * b);
  return {0.2104542553 * l + 0.7936177850 * m - 0.0040720468 * s,
          1.9779984951 * l - 2.4285922050 * m + 0.4505937099 * s,
          0.0259040371 * l + 0.7827717662 * m - 0.8086757660 * s, lin[3]};
}

// Back to RGBA8 (out-of-gamut values clamped by pack_rgba8).
inline uint32_t rgba8_of_oklab(const OklabAlpha& p) {
  const double l = p[0] + 0.3963377774 * p[1] + 0.2158037573 * p[2];
  const double m = p[0] - 0.1055613458 * p[1] - 0.0638541728 * p[2];
  const double s = p[0] - 0.0894841775 * p[1] - 1.2914855480 * p[2];
  const double l3 = l * l * l, m3 = m * m * m, s3 = s * s * s;
  return pack_rgba8({float(4.0767416621 * l3 - 3.3077115913 * m3 + 0.2309699292 * s3),
                     float(-1.2684380046 * l3 + 2.6097574011 * m3 - 0.3413193965 * s3),
                     float(-0.0041960863 * l3 - 0.7034186168 * m3 + 1.7076147010 * s3),
                     float(p[3])});
}

// The colour that shows material (or any label) `id` in the .vox palette and the slice picture:
// hues a golden angle apart by id, at two lightnesses, so that neighbouring ids differ clearly.
inline uint32_t label_color(uint32_t id) {
  const double hue = std::fmod(double(id) * 137.50776405, 360.0) * (3.14159265358979323846 / 180);
  return rgba8_of_oklab({id % 2 ? 0.62 : 0.78, 0.12 * std::cos(hue), 0.12 * std::sin(hue), 1});
}

// A .vox palette (export_vox_palette.cpp, where the space and the algorithm are described):
// RGBA8 entries (attributes.h packing) and the entry (0-based) of every key it was made from.
struct VoxPalette {
  std::vector<uint32_t> colors;
  std::unordered_map<uint32_t, uint8_t> entry_of;
  double mean_error = 0, max_error = 0;  // over the voxels (weighted by count)
};
// From the voxel colours: `histogram` maps each distinct RGBA8 colour to its voxel count.
VoxPalette quantize_palette(const std::unordered_map<uint32_t, uint64_t>& histogram,
                            size_t max_entries);
// From the materials (histogram of material ids): a distinct colour per material in id order;
// beyond max_entries materials share entries in turn (rank % max_entries).
VoxPalette material_palette(const std::unordered_map<uint32_t, uint64_t>& materials,
                            size_t max_entries);

// Lower-case extension of the file name in `path`, with the dot ("" if none).
std::string lower_extension(const std::string& path);

}  // namespace topovox::io::detail
