// The .vdb writer: the OpenVDB file (format 224, as OpenVDB 10's io::Archive writes it) of the
// BoolGrid "voxels" and of a grid per carried attribute, streamed straight from the bricks, without
// OpenVDB: no library to load (0.1-0.2 s of dynamic linking) and no tree in memory (160 bytes per
// leaf and 33 KiB per internal node beside the VoxelSet; an attribute leaf would hold 512 values).
//
// What OpenVDB writes for a BoolGrid whose leaves are the bricks, with the archive's compression
// COMPRESS_ACTIVE_MASK (zip and blosc never apply to bool leaves; with the active-value mask the
// internal nodes' all-inactive tiles cost one byte per node):
//   header: int64 magic, uint32 file version, uint32 library major and minor, uint8 "has grid
//     offsets" (1), the UUID as 36 ASCII characters; the file's metadata (count 0); int32 grids;
//   descriptor: string name, string type "Tree_bool_5_4_3", string instance parent (""), int64
//     grid, block and end positions (patched once known);
//   grid: uint32 compression, metadata (count, then sorted by name: string name, string type,
//     uint32 size, value), transform (string map type, six Vec3d), topology, buffers.
//   topology: int32 buffer count 1; root: background (bool), uint32 tiles (0), uint32 children,
//     then per child in Coord order its origin and, depth first, each internal node's child mask,
//     value mask (none), the mask-compression byte 0 (no inactive values but the background) and
//     its children; a leaf's topology is its value mask.
//   buffers: per leaf in the same order: value mask, origin, value mask again (its values).
// A file with attributes has compression COMPRESS_ACTIVE_MASK | COMPRESS_BLOSC for every grid
// (OpenVDB applies it per grid; bool leaves still ignore blosc) and, after "voxels", the attribute
// grids (Tree_vec3s_5_4_3 color and normal, Tree_int32_5_4_3 material, geometry, primitive), each
// with "voxels"' active voxels, background zero and no "class" metadata. What differs from a bool
// tree: the root's background is a value, each internal node's (empty) list of active tile values
// is a blosc chunk of no bytes, and a leaf's buffer is its value mask, the mask-compression byte 0
// (inactive values all the background) and a blosc chunk of its active values in offset order.
// A blosc chunk is int64 size and the bytes of blosc_compress_ctx(level 9, shuffle, type size 4,
// LZ4, one block, one thread), or, where blosc fails, minus the raw size and the raw bytes.
// Strings are a uint32 length and the bytes; numbers little-endian.
// Grid statistics as OpenVDB adds them (file_bbox_min/max, file_voxel_count, file_compression),
// except file_mem_bytes, the size an OpenVDB tree would take in memory, which only OpenVDB can say.
#include <blosc.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <bit>
#include <climits>
#include <cstring>
#include <random>

#include "export_formats.h"

namespace topovox::io::detail {

namespace {

static_assert(std::endian::native == std::endian::little, "the .vdb file is little-endian");

constexpr int64_t kMagic = 0x56444220;  // "VDB "
constexpr uint32_t kFileVersion = 224, kLibraryMajor = 10, kLibraryMinor = 0;
constexpr uint32_t kCompressActiveMask = 0x2, kCompressBlosc = 0x4;
// Node sizes of the standard tree (5, 4, 3): log2 of the children per axis of each level and of
// the voxels a node spans per axis.
constexpr int kRootChildLog2 = 12, kUpperLog2 = 5, kLowerLog2 = 4;

class VdbStream {
 public:
  explicit VdbStream(OutputFile& out) : out_(out) {}
  template <class T>
  void put(const T& value) {
    out_.write(&value, sizeof value);
  }
  void bytes(const void* data, size_t size) { out_.write(data, size); }
  void string(std::string_view s) {
    put(uint32_t(s.size()));
    out_.write(s.data(), s.size());
  }
  void vec3(const double (&v)[3]) { bytes(v, sizeof v); }
  void zeros(size_t size) {
    static constexpr char kZeros[4096] = {};
    for (; size > 0; size -= std::min(size, sizeof kZeros))
      out_.write(kZeros, std::min(size, sizeof kZeros));
  }
  uint64_t position() const { return out_.size(); }
  OutputFile& file() { return out_; }

 private:
  OutputFile& out_;
};

// A leaf to write: its place in OpenVDB's depth-first order and its brick.
struct LeafRef {
  uint64_t order;
  const Brick* brick;
};

// Depth-first order of the tree (5, 4, 3): root children by origin (x, y, z), then the upper
// node's children and the lower node's leaves by their offset in the node (x-major): for brick
// coordinates (nonnegative, < 2^17) the key of fields bx>>9, by>>9, bz>>9 (8 bits each), the
// lower node in the upper (5 bits per axis), the leaf in the lower (4 bits per axis).
uint64_t leaf_order(const BrickCoord& c) {
  const auto x = uint64_t(c.x), y = uint64_t(c.y), z = uint64_t(c.z);
  const auto upper = [](uint64_t v) { return (v >> 4) & 31; };
  return (x >> 9) << 43 | (y >> 9) << 35 | (z >> 9) << 27 | upper(x) << 22 | upper(y) << 17 |
         upper(z) << 12 | (x & 15) << 8 | (y & 15) << 4 | (z & 15);
}
uint64_t root_child_of(uint64_t order) {
  return order >> 27;
}
uint64_t lower_node_of(uint64_t order) {
  return order >> 12;
}
// Offsets of a leaf's lower node in its upper node and of the leaf in its lower node.
uint32_t upper_offset(uint64_t order) {
  return uint32_t((order >> 22 & 31) << (2 * kUpperLog2) | (order >> 17 & 31) << kUpperLog2 |
                  (order >> 12 & 31));
}
uint32_t lower_offset(uint64_t order) {
  return uint32_t((order >> 8 & 15) << (2 * kLowerLog2) | (order >> 4 & 15) << kLowerLog2 |
                  (order & 15));
}

// The leaves in depth-first order. A brick coordinate held twice (two tiles claiming one brick,
// which a VoxelSet never holds) is refused as every writer refuses it (voxel_order.cpp).
std::vector<LeafRef> leaves_in_order(const VoxelSet& voxels, const std::string& path) {
  std::vector<LeafRef> leaves;
  leaves.reserve(voxels.brick_count());
  for (const TileBricks& tile : voxels.tiles())
    for (const Brick& brick : tile.bricks)
      if (!brick.empty()) leaves.push_back({leaf_order(brick.coord), &brick});
  tbb::parallel_sort(leaves.begin(), leaves.end(),
                     [](const LeafRef& a, const LeafRef& b) { return a.order < b.order; });
  const auto twice =
      std::adjacent_find(leaves.begin(), leaves.end(),
                         [](const LeafRef& a, const LeafRef& b) { return a.order == b.order; });
  if (twice != leaves.end()) refuse_repeated_brick(path, twice->brick->coord);
  return leaves;
}

// Leaves are encoded in batches, each in parallel: the bricks' masks lie scattered in memory (the
// file's order is not the engine's), so reading them is most of the cost; a batch bounds the
// memory.
constexpr size_t kLeafBatch = 8192;

// f(i, brick) for leaves[first + i], i < count, in parallel, each thread's range in order with the
// masks a few leaves ahead already on their way into the cache.
template <class F>
void for_each_in_batch(const std::vector<LeafRef>& leaves, size_t first, size_t count, F&& f) {
  constexpr size_t kAhead = 8;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, count, 256),
                    [&](const tbb::blocked_range<size_t>& range) {
                      for (size_t i = range.begin(); i != range.end(); ++i) {
                        if (i + kAhead < range.end())
                          __builtin_prefetch(leaves[first + i + kAhead].brick->mask.data());
                        f(i, *leaves[first + i].brick);
                      }
                    });
}

// The OpenVDB value-mask words of each leaf, for a writer that walks the leaves in order: the
// batch holding leaf n is computed, in parallel, when the walk reaches it.
class LeafWords {
 public:
  explicit LeafWords(const std::vector<LeafRef>& leaves) : leaves_(leaves) {}
  // Leaf n's words; n must not decrease from one call to the next.
  const std::array<uint64_t, 8>& operator[](size_t n) {
    if (n >= first_ + words_.size()) fill(n);
    return words_[n - first_];
  }

 private:
  void fill(size_t first) {
    first_ = first;
    words_.resize(std::min(kLeafBatch, leaves_.size() - first));
    for_each_in_batch(leaves_, first, words_.size(),
                      [&](size_t i, const Brick& brick) { words_[i] = vdb_leaf_words(brick); });
  }

  const std::vector<LeafRef>& leaves_;
  size_t first_ = 0;
  std::vector<std::array<uint64_t, 8>> words_;
};

// The end of the run of leaves from `first` with the same f(order) (one internal node's).
template <class Key>
size_t run_end(const std::vector<LeafRef>& leaves, size_t first, Key&& key) {
  const uint64_t k = key(leaves[first].order);
  size_t last = first + 1;
  while (last < leaves.size() && key(leaves[last].order) == k) ++last;
  return last;
}

void write_origin(VdbStream& s, const Brick& brick, int log2_span) {
  const int32_t shift = log2_span - 3;  // brick coordinates are in units of 8 voxels
  const int32_t origin[3] = {(brick.coord.x >> shift) << log2_span,
                             (brick.coord.y >> shift) << log2_span,
                             (brick.coord.z >> shift) << log2_span};
  s.bytes(origin, sizeof origin);
}

// How a grid's values are stored: the root's background (zero) and the chunk of no active
// values that follows each internal node's mask-compression byte (empty without blosc).
struct TreeLayout {
  size_t background_size;
  std::string no_values;
};

// An internal node's topology before its children: child mask, an empty value mask, and the
// mask-compression byte (all values inactive and equal to the background: none follow).
void write_internal_node(VdbStream& s, const std::vector<uint64_t>& child_mask,
                         const TreeLayout& layout) {
  s.bytes(child_mask.data(), child_mask.size() * sizeof(uint64_t));
  s.zeros(child_mask.size() * sizeof(uint64_t));
  s.put(uint8_t{0});
  s.bytes(layout.no_values.data(), layout.no_values.size());
}

void write_topology(VdbStream& s, const std::vector<LeafRef>& leaves, const TreeLayout& layout) {
  s.put(int32_t{1});  // buffer count
  s.zeros(layout.background_size);
  size_t root_children = 0;
  for (size_t n = 0; n < leaves.size(); n = run_end(leaves, n, root_child_of)) ++root_children;
  s.put(uint32_t{0});
  s.put(uint32_t(root_children));
  std::vector<uint64_t> upper_mask(size_t{1} << (3 * kUpperLog2) >> 6);
  std::vector<uint64_t> lower_mask(size_t{1} << (3 * kLowerLog2) >> 6);
  LeafWords words(leaves);
  for (size_t root = 0; root < leaves.size();) {
    const size_t root_end = run_end(leaves, root, root_child_of);
    write_origin(s, *leaves[root].brick, kRootChildLog2);
    std::fill(upper_mask.begin(), upper_mask.end(), 0);
    for (size_t n = root; n < root_end; ++n)
      upper_mask[upper_offset(leaves[n].order) >> 6] |= uint64_t{1}
                                                        << (upper_offset(leaves[n].order) & 63);
    write_internal_node(s, upper_mask, layout);
    for (size_t lower = root; lower < root_end;) {
      const size_t lower_end = run_end(leaves, lower, lower_node_of);
      std::fill(lower_mask.begin(), lower_mask.end(), 0);
      for (size_t n = lower; n < lower_end; ++n)
        lower_mask[lower_offset(leaves[n].order) >> 6] |= uint64_t{1}
                                                          << (lower_offset(leaves[n].order) & 63);
      write_internal_node(s, lower_mask, layout);
      for (size_t leaf = lower; leaf < lower_end; ++leaf) s.bytes(words[leaf].data(), 64);
      lower = lower_end;
    }
    root = root_end;
  }
}

// The bool leaves' buffers: per leaf its value mask, origin and value mask again (140 bytes), a
// batch of leaves encoded in parallel into one block.
void write_buffers(VdbStream& s, const std::vector<LeafRef>& leaves) {
  constexpr size_t kLeafBytes = 64 + 12 + 64;
  std::vector<char> block(std::min(kLeafBatch, leaves.size()) * kLeafBytes);
  for (size_t batch = 0; batch < leaves.size(); batch += kLeafBatch) {
    const size_t count = std::min(kLeafBatch, leaves.size() - batch);
    for_each_in_batch(leaves, batch, count, [&](size_t i, const Brick& b) {
      const std::array<uint64_t, 8> words = vdb_leaf_words(b);
      const int32_t origin[3] = {b.coord.x * kBrickSize, b.coord.y * kBrickSize,
                                 b.coord.z * kBrickSize};
      char* p = block.data() + i * kLeafBytes;
      std::memcpy(p, words.data(), 64);
      std::memcpy(p + 64, origin, 12);
      std::memcpy(p + 76, words.data(), 64);
    });
    s.bytes(block.data(), count * kLeafBytes);
  }
}

// The active voxels' bounding box, inclusive, as OpenVDB's evalActiveVoxelBoundingBox (an empty
// set: min INT32_MAX, max INT32_MIN on every axis). Walks the bricks where they lie in memory,
// tile by tile (the file's order would visit them at random).
std::array<int32_t, 6> active_bounds(const VoxelSet& voxels) {
  using Box = std::array<int32_t, 6>;
  const Box none = {INT32_MAX, INT32_MAX, INT32_MAX, INT32_MIN, INT32_MIN, INT32_MIN};
  const auto unite = [](Box a, const Box& b) {
    for (size_t i = 0; i < 3; ++i) {
      a[i] = std::min(a[i], b[i]);
      a[i + 3] = std::max(a[i + 3], b[i + 3]);
    }
    return a;
  };
  const auto& tiles = voxels.tiles();
  return tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, tiles.size()), none,
      [&](const tbb::blocked_range<size_t>& range, Box box) {
        for (size_t t = range.begin(); t != range.end(); ++t)
          for (const Brick& b : tiles[t].bricks) {
            uint64_t any = 0, z = 0;
            for (size_t w = 0; w < 8; ++w) {
              any |= b.mask[w];
              z |= uint64_t(b.mask[w] != 0) << w;
            }
            if (!any) continue;
            uint64_t y = 0;
            for (int r = 0; r < 8; ++r) y |= uint64_t((any >> (8 * r) & 0xFF) != 0) << r;
            const uint64_t x = (any | any >> 32 | any >> 16 | any >> 8) & 0xFF;
            const uint64_t axis_bits[3] = {x, y, z};
            const int32_t origin[3] = {b.coord.x * kBrickSize, b.coord.y * kBrickSize,
                                       b.coord.z * kBrickSize};
            for (size_t a = 0; a < 3; ++a) {
              box[a] = std::min(box[a], origin[a] + std::countr_zero(axis_bits[a]));
              box[a + 3] = std::max(box[a + 3], origin[a] + 63 - std::countl_zero(axis_bits[a]));
            }
          }
        return box;
      },
      unite);
}

// A random (version 4) UUID in the 8-4-4-4-12 form OpenVDB writes and reads.
std::string random_uuid() {
  std::random_device device;
  std::mt19937_64 random((uint64_t(device()) << 32) ^ device());
  uint8_t b[16];
  for (int i = 0; i < 16; i += 8) {
    const uint64_t r = random();
    std::memcpy(b + i, &r, 8);
  }
  b[6] = uint8_t((b[6] & 0x0F) | 0x40);
  b[8] = uint8_t((b[8] & 0x3F) | 0x80);
  static constexpr char kHex[] = "0123456789abcdef";
  std::string s;
  for (int i = 0; i < 16; ++i) {
    if (i == 4 || i == 6 || i == 8 || i == 10) s += '-';
    s += kHex[b[i] >> 4];
    s += kHex[b[i] & 15];
  }
  return s;
}

// The grid's metadata, in OpenVDB's order (by name); "class" only on "voxels". `box`: the active
// voxels' bounds (active_bounds), the same for every grid of the file.
void write_metadata(VdbStream& s, std::string_view name, std::string_view compression,
                    const Grid& g, const std::array<int32_t, 6>& box, uint64_t voxel_count) {
  const auto entry = [&](std::string_view key, std::string_view type, const void* value,
                         size_t size) {
    s.string(key);
    s.string(type);
    s.put(uint32_t(size));
    s.bytes(value, size);
  };
  const int64_t count = int64_t(voxel_count);
  const int32_t dims[3] = {int32_t(g.dims[0]), int32_t(g.dims[1]), int32_t(g.dims[2])};
  const double origin[3] = {g.origin.x, g.origin.y, g.origin.z};
  const bool voxels_grid = name == "voxels";
  s.put(uint32_t{voxels_grid ? 9u : 8u});
  if (voxels_grid) entry("class", "string", "unknown", 7);
  entry("file_bbox_max", "vec3i", box.data() + 3, 12);
  entry("file_bbox_min", "vec3i", box.data(), 12);
  entry("file_compression", "string", compression.data(), compression.size());
  entry("file_voxel_count", "int64", &count, 8);
  entry("name", "string", name.data(), name.size());
  entry("topovox_dims", "vec3i", dims, 12);
  entry("topovox_origin", "vec3d", origin, 24);
  entry("topovox_voxel_size", "double", &g.voxel_size, 8);
}

// A UniformScaleTranslateMap putting index (i,j,k) at the centre of voxel (i,j,k), its six
// vectors computed as OpenVDB's ScaleTranslateMap constructor computes them.
void write_transform(VdbStream& s, const Grid& g) {
  const double v = g.voxel_size;
  s.string("UniformScaleTranslateMap");
  const double translation[3] = {g.origin.x + 0.5 * v, g.origin.y + 0.5 * v, g.origin.z + 0.5 * v};
  const double inverse = 1.0 / v;
  const double scale[3] = {v, v, v}, size[3] = {std::abs(v), std::abs(v), std::abs(v)};
  const double inv[3] = {inverse, inverse, inverse};
  const double inv_sqr[3] = {inverse * inverse, inverse * inverse, inverse * inverse};
  const double inv_twice[3] = {inverse / 2, inverse / 2, inverse / 2};
  for (const auto* vec : {&translation, &scale, &size, &inv, &inv_sqr, &inv_twice}) s.vec3(*vec);
}

// Appends to `out` the blosc chunk of `size` bytes at `data` (see the top of the file).
void append_blosc_chunk(std::string& out, const void* data, size_t size) {
  const size_t at = out.size();
  out.resize(at + 8 + size + BLOSC_MAX_OVERHEAD);
  const int packed =
      blosc_compress_ctx(9, BLOSC_SHUFFLE, sizeof(float), size, data, out.data() + at + 8,
                         size + BLOSC_MAX_OVERHEAD, BLOSC_LZ4_COMPNAME, size, 1);
  int64_t header = packed > 0 ? int64_t(packed) : -int64_t(size);
  std::memcpy(out.data() + at, &header, 8);
  if (packed <= 0) std::memcpy(out.data() + at + 8, data, size);
  out.resize(at + 8 + (packed > 0 ? size_t(packed) : size));
}

// An attribute grid's leaf buffers, from value(arrays, index) of each active voxel: a batch of
// leaves encoded in parallel, then written in order.
template <class T, class Value>
void write_value_buffers(VdbStream& s, const std::vector<LeafRef>& leaves,
                         const AttributeLocator& locator, Value&& value) {
  std::vector<std::string> encoded(std::min(kLeafBatch, leaves.size()));
  for (size_t batch = 0; batch < leaves.size(); batch += kLeafBatch) {
    const size_t count = std::min(kLeafBatch, leaves.size() - batch);
    tbb::parallel_for(size_t{0}, count, [&](size_t e) {
      const Brick& brick = *leaves[batch + e].brick;
      std::array<T, 512> dense{};
      const AttributeLocator::Where where = locator.find(brick);
      uint64_t index = where.first;  // a brick's voxels in its own order: the arrays' order
      for_each_voxel_of(brick, [&](int64_t i, int64_t j, int64_t k) {
        dense[size_t((i & 7) << 6 | (j & 7) << 3 | (k & 7))] = value(*where.attributes, index++);
      });
      const std::array<uint64_t, 8> words = vdb_leaf_words(brick);
      std::array<T, 512> active;
      size_t on = 0;
      for (size_t w = 0; w < 8; ++w)
        for (uint64_t bits = words[w]; bits; bits &= bits - 1)
          active[on++] = dense[64 * w + size_t(std::countr_zero(bits))];
      std::string& out = encoded[e];
      out.assign(reinterpret_cast<const char*>(words.data()), sizeof words);
      out.push_back('\0');  // mask compression: every inactive value is the background
      append_blosc_chunk(out, active.data(), on * sizeof(T));
    });
    for (size_t e = 0; e < count; ++e) s.bytes(encoded[e].data(), encoded[e].size());
  }
}

// What every grid of the file shares: the voxels, their leaves in file order and their bounds.
struct FileLeaves {
  const VoxelSet& voxels;
  const std::vector<LeafRef>& leaves;
  std::array<int32_t, 6> box;
};

// One grid: its descriptor, header, metadata, transform, topology and buffers (write_buffers),
// with the descriptor's stream positions patched once known.
template <class WriteBuffers>
void write_grid(VdbStream& s, std::string_view name, std::string_view tree_type,
                uint32_t compression, const TreeLayout& layout, const FileLeaves& file,
                WriteBuffers&& write_buffers) {
  const VoxelSet& voxels = file.voxels;
  s.string(name);
  s.string(tree_type);
  s.string("");
  const uint64_t positions_at = s.position();
  s.zeros(3 * sizeof(int64_t));
  const int64_t grid_pos = int64_t(s.position());
  s.put(compression);
  const std::string_view compression_name =
      compression & kCompressBlosc ? "blosc + active values" : "active values";
  write_metadata(s, name, compression_name, voxels.grid(), file.box, voxels.voxel_count());
  write_transform(s, voxels.grid());
  write_topology(s, file.leaves, layout);
  const int64_t block_pos = int64_t(s.position());
  write_buffers();
  const int64_t positions[3] = {grid_pos, block_pos, int64_t(s.position())};
  s.file().write_at(positions, sizeof positions, positions_at);
}

// The attribute grids of the attributes the voxels carry (`carried`), named as in voxel_io.h.
void write_attribute_grids(VdbStream& s, const FileLeaves& file, const AttributeSet& carried,
                           const TreeLayout& int32_layout, const TreeLayout& vec3_layout) {
  const std::vector<LeafRef>& leaves = file.leaves;
  const AttributeLocator locator(file.voxels);
  constexpr uint32_t kCompression = kCompressActiveMask | kCompressBlosc;
  using Vec3 = std::array<float, 3>;
  const auto vec3_grid = [&](std::string_view name, auto value) {
    write_grid(s, name, "Tree_vec3s_5_4_3", kCompression, vec3_layout, file,
               [&] { write_value_buffers<Vec3>(s, leaves, locator, value); });
  };
  const auto index_grid = [&](std::string_view name, auto array) {
    write_grid(s, name, "Tree_int32_5_4_3", kCompression, int32_layout, file, [&] {
      write_value_buffers<int32_t>(
          s, leaves, locator,
          [array](const TileAttributes& a, uint64_t n) { return int32_t((a.*array)[n]); });
    });
  };
  if (carried.color)
    vec3_grid("color", [](const TileAttributes& a, uint64_t n) {
      const std::array<float, 4> linear = unpack_rgba8(a.color[n]);
      return Vec3{linear[0], linear[1], linear[2]};
    });
  if (carried.material) index_grid("material", &TileAttributes::material);
  if (carried.normal)
    vec3_grid("normal", [](const TileAttributes& a, uint64_t n) {
      return Vec3{a.normal[3 * n], a.normal[3 * n + 1], a.normal[3 * n + 2]};
    });
  if (carried.primitive) {
    index_grid("geometry", &TileAttributes::geometry);
    index_grid("primitive", &TileAttributes::primitive);
  }
}

}  // namespace

void write_vdb(OutputFile& out, const VoxelSet& voxels) {
  const std::vector<LeafRef> leaves = leaves_in_order(voxels, out.path());
  const FileLeaves file{voxels, leaves, active_bounds(voxels)};
  const AttributeSet carried = carried_attributes(voxels);
  VdbStream s(out);
  s.put(kMagic);
  s.put(kFileVersion);
  s.put(kLibraryMajor);
  s.put(kLibraryMinor);
  s.put(uint8_t{1});  // grid offsets follow each descriptor
  const std::string uuid = random_uuid();
  s.bytes(uuid.data(), uuid.size());
  s.put(uint32_t{0});  // file metadata
  s.put(int32_t(1 + int(carried.color) + int(carried.material) + int(carried.normal) +
                2 * int(carried.primitive)));
  const auto write_bits = [&] { write_buffers(s, leaves); };
  if (!carried.any()) {
    write_grid(s, "voxels", "Tree_bool_5_4_3", kCompressActiveMask, TreeLayout{1, {}}, file,
               write_bits);
    return;
  }
  std::string no_values;
  const char nothing = 0;
  append_blosc_chunk(no_values, &nothing, 0);
  write_grid(s, "voxels", "Tree_bool_5_4_3", kCompressActiveMask | kCompressBlosc,
             TreeLayout{1, no_values}, file, write_bits);
  write_attribute_grids(s, file, carried, TreeLayout{4, no_values}, TreeLayout{12, no_values});
}

}  // namespace topovox::io::detail
