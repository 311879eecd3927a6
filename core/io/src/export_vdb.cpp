// The .vdb writer of sets with attributes (a set without is export_vdb_bits.cpp's): an OpenVDB
// BoolGrid "voxels" whose leaves are the topovox bricks, and a grid per carried attribute with the
// same active voxels (color, material, normal, geometry, primitive), each grid's leaves built from
// the bricks in parallel just before it is written and freed after, written through our FileSink
// (not OpenVDB's own std::ofstream, whose failed writes it does not report).
#include <functional>
#include <memory>
#include <mutex>
#include <streambuf>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <openvdb/io/Archive.h>
#include <openvdb/io/GridDescriptor.h>
#include <openvdb/openvdb.h>

#include "export_formats.h"

namespace topovox::io::detail {

namespace {

using BoolLeaf = openvdb::BoolTree::LeafNodeType;

// Compression of the files with attributes: only the active values, by blosc when OpenVDB has it
// (Debian's has). Measured on bunny00 at 1024 with normal,primitive (bench/results/
// issue14-export.md): none 35.2 bytes per voxel, zip 19.2 at twice the write time, blosc 24.7 at
// the time of none. Bool leaves are never compressed (OpenVDB writes their masks as they are).
uint32_t attribute_compression() {
  return openvdb::io::COMPRESS_ACTIVE_MASK |
         (openvdb::io::Archive::hasBloscCompression() ? uint32_t{openvdb::io::COMPRESS_BLOSC} : 0u);
}
static_assert(BoolLeaf::DIM == kBrickSize, "a topovox brick must be exactly one OpenVDB leaf");
static_assert(BoolLeaf::NodeMaskType::WORD_COUNT == 8);

// The linear offset in an OpenVDB leaf of voxel (i, j, k).
openvdb::Index leaf_offset(int64_t i, int64_t j, int64_t k) {
  return openvdb::Index((i & 7) << 6 | (j & 7) << 3 | (k & 7));
}

// The OpenVDB leaf holding brick `brick`: origin = brick coordinate * 8 on each axis (the gate in
// write_voxels keeps every non-empty brick inside the grid, so the products fit in int32).
openvdb::Coord leaf_origin(const Brick& brick) {
  return openvdb::Coord(int32_t(int64_t{brick.coord.x} * kBrickSize),
                        int32_t(int64_t{brick.coord.y} * kBrickSize),
                        int32_t(int64_t{brick.coord.z} * kBrickSize));
}

// Fills `tree` with one leaf per non-empty brick, made by make_leaf(brick) (a unique_ptr to a new
// leaf): the leaves of each tile in parallel (oneTBB over the tiles), then linked into the tree
// in tile order through one accessor (a pointer insertion each, no per-voxel calls).
template <class TreeT, class MakeLeaf>
void add_brick_leaves(TreeT& tree, const VoxelSet& voxels, MakeLeaf&& make_leaf) {
  using Leaf = typename TreeT::LeafNodeType;
  const std::vector<TileBricks>& tiles = voxels.tiles();
  std::vector<std::vector<std::unique_ptr<Leaf>>> leaves(tiles.size());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, tiles.size()), [&](const auto& range) {
    for (size_t t = range.begin(); t != range.end(); ++t) {
      leaves[t].reserve(tiles[t].bricks.size());
      for (const Brick& brick : tiles[t].bricks)
        if (!brick.empty()) leaves[t].push_back(make_leaf(brick));
    }
  });
  openvdb::tree::ValueAccessor<TreeT> accessor(tree);
  for (std::vector<std::unique_ptr<Leaf>>& tile : leaves) {
    for (std::unique_ptr<Leaf>& leaf : tile) {
      // A VoxelSet holds a brick coordinate at most once; should one come twice, its voxels are
      // united, as setting them one by one would, rather than the first leaf replaced.
      if (Leaf* existing = accessor.probeLeaf(leaf->origin())) {
        for (auto it = leaf->cbeginValueOn(); it; ++it) existing->setValueOn(it.pos(), *it);
        continue;
      }
      accessor.addLeaf(leaf.release());
    }
    std::vector<std::unique_ptr<Leaf>>().swap(tile);
  }
}

// The "voxels" leaf of one brick: active and true on exactly its voxels, set by whole words.
std::unique_ptr<BoolLeaf> bool_leaf(const Brick& brick) {
  auto leaf = std::make_unique<BoolLeaf>(leaf_origin(brick), false, false);
  const std::array<uint64_t, 8> words = vdb_leaf_words(brick);
  BoolLeaf::NodeMaskType& active = leaf->getValueMask();
  uint64_t* values = leaf->buffer().data();
  for (size_t w = 0; w < 8; ++w) {
    active.template getWord<uint64_t>(openvdb::Index(w)) = words[w];
    values[w] = words[w];
  }
  return leaf;
}

// A seekable output stream buffer over a FileSink. Failures are kept in the cursor (OpenVDB sees
// a failing stream) and rethrown once OpenVDB has returned.
class SinkStreamBuffer final : public std::streambuf {
 public:
  explicit SinkStreamBuffer(FileSink& sink) : cursor_(sink) {
    setp(buffer_, buffer_ + sizeof buffer_);
  }
  const SinkCursor& cursor() const { return cursor_; }

 protected:
  int_type overflow(int_type c) override {
    if (!drain()) return traits_type::eof();
    if (!traits_type::eq_int_type(c, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(c);
      pbump(1);
    }
    return traits_type::not_eof(c);
  }
  int sync() override { return drain() ? 0 : -1; }
  pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode) override {
    if (!drain()) return pos_type(off_type(-1));
    const off_type base = dir == std::ios_base::beg   ? 0
                          : dir == std::ios_base::cur ? off_type(cursor_.position())
                                                      : off_type(cursor_.size());
    if (base + off < 0) return pos_type(off_type(-1));
    cursor_.seek(uint64_t(base + off));
    return pos_type(base + off);
  }
  pos_type seekpos(pos_type pos, std::ios_base::openmode which) override {
    return seekoff(off_type(pos), std::ios_base::beg, which);
  }

 private:
  bool drain() {
    const size_t n = size_t(pptr() - pbase());
    setp(buffer_, buffer_ + sizeof buffer_);
    return n == 0 || cursor_.write(buffer_, n);
  }

  char buffer_[1 << 16];
  SinkCursor cursor_;
};

// A grid to write, made when its turn comes.
using GridMaker = std::function<openvdb::GridBase::Ptr()>;

// Writes what io::File::write writes (Archive::write(stream, grids, seekable = true)) but makes
// each grid just before writing it and frees it after: one grid's tree in memory at a time, not
// all of them (an attribute grid's leaves are dense: 512 values each).
class SinkArchive final : public openvdb::io::Archive {
 public:
  explicit SinkArchive(uint32_t compression) { setCompression(compression); }
  void write_one_by_one(std::ostream& out, const std::vector<GridMaker>& makers) const {
    openvdb::io::StreamMetadata::Ptr stream_metadata(new openvdb::io::StreamMetadata);
    openvdb::io::setStreamMetadataPtr(out, stream_metadata, /*transfer=*/false);
    openvdb::io::setDataCompression(out, compression());
    openvdb::io::setWriteGridStatsMetadata(out, isGridStatsMetadataEnabled());
    writeHeader(out, /*seekable=*/true);
    openvdb::MetaMap().writeMeta(out);  // no file metadata
    const int32_t count = int32_t(makers.size());
    out.write(reinterpret_cast<const char*>(&count), sizeof count);
    for (const GridMaker& make : makers) {
      const openvdb::GridBase::ConstPtr grid = make();  // names are unique: no suffix needed
      openvdb::io::GridDescriptor descriptor(grid->getName(), grid->type(),
                                             grid->saveFloatAsHalf());
      writeGrid(descriptor, grid, out, /*seekable=*/true);
      openvdb::io::setDataCompression(out, compression());  // as Archive::write, per grid
    }
  }
};

// A grid beside "voxels" with its transform and metadata and exactly its active voxels, valued
// by value(index of the voxel in its tile's attribute arrays, those arrays): a leaf per brick
// with the brick's value mask, the values stored at the set bits in voxel order.
template <class GridT, class Value>
typename GridT::Ptr attribute_grid(const char* name, const openvdb::GridBase& voxels_grid,
                                   const VoxelSet& voxels, const AttributeLocator& locator,
                                   Value&& value) {
  using Leaf = typename GridT::TreeType::LeafNodeType;
  typename GridT::Ptr grid = GridT::create();
  grid->setTransform(voxels_grid.transform().copy());
  for (auto it = voxels_grid.beginMeta(); it != voxels_grid.endMeta(); ++it)
    if (it->first.rfind("topovox_", 0) == 0) grid->insertMeta(it->first, *it->second);
  grid->setName(name);
  add_brick_leaves(grid->tree(), voxels, [&](const Brick& brick) {
    auto leaf = std::make_unique<Leaf>(leaf_origin(brick),
                                       openvdb::zeroVal<typename Leaf::ValueType>(), false);
    const std::array<uint64_t, 8> words = vdb_leaf_words(brick);
    for (size_t w = 0; w < 8; ++w)
      leaf->getValueMask().template getWord<uint64_t>(openvdb::Index(w)) = words[w];
    typename Leaf::ValueType* values = leaf->buffer().data();
    const AttributeLocator::Where where = locator.find(brick);
    uint64_t n = where.first;  // voxels come in the brick's own order: the attributes' order
    for_each_voxel_of(brick, [&](int64_t i, int64_t j, int64_t k) {
      values[leaf_offset(i, j, k)] = value(*where.attributes, n++);
    });
    return leaf;
  });
  return grid;
}

// The makers of the grids of the attributes `voxels` carries, named as in voxel_io.h, after
// `header` (an empty grid with the voxels grid's transform and metadata).
void add_attribute_grids(std::vector<GridMaker>& makers, const openvdb::GridBase& header,
                         const VoxelSet& voxels, const AttributeLocator& locator) {
  const AttributeSet carried = carried_attributes(voxels);
  const auto index_grid = [&](const char* name, auto array) {
    makers.push_back([&, name, array] {
      return attribute_grid<openvdb::Int32Grid>(
          name, header, voxels, locator,
          [array](const TileAttributes& a, uint64_t n) { return int32_t((a.*array)[n]); });
    });
  };
  if (carried.color)
    makers.push_back([&] {
      return attribute_grid<openvdb::Vec3SGrid>(
          "color", header, voxels, locator, [](const TileAttributes& a, uint64_t n) {
            const std::array<float, 4> linear = unpack_rgba8(a.color[n]);
            return openvdb::Vec3s(linear[0], linear[1], linear[2]);
          });
    });
  if (carried.material) index_grid("material", &TileAttributes::material);
  if (carried.normal)
    makers.push_back([&] {
      return attribute_grid<openvdb::Vec3SGrid>(
          "normal", header, voxels, locator, [](const TileAttributes& a, uint64_t n) {
            return openvdb::Vec3s(a.normal[3 * n], a.normal[3 * n + 1], a.normal[3 * n + 2]);
          });
    });
  if (carried.primitive) {
    index_grid("geometry", &TileAttributes::geometry);
    index_grid("primitive", &TileAttributes::primitive);
  }
}

}  // namespace

void write_vdb_grid(FileSink& sink, const VoxelSet& voxels) {
  static std::once_flag initialized;
  std::call_once(initialized, [] { openvdb::initialize(); });

  const Grid& g = voxels.grid();
  openvdb::BoolGrid::Ptr grid = openvdb::BoolGrid::create(false);
  grid->setName("voxels");
  grid->setGridClass(openvdb::GRID_UNKNOWN);
  // Index (i,j,k) is the centre of voxel (i,j,k): world = origin + (ijk + 0.5) * voxel_size.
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
                   openvdb::Vec3IMetadata(
                       openvdb::Vec3i(int32_t(g.dims[0]), int32_t(g.dims[1]), int32_t(g.dims[2]))));

  // `grid` stays empty: the header of every grid; "voxels" is a copy filled when written.
  const AttributeLocator locator(voxels);
  std::vector<GridMaker> makers = {[&] {
    openvdb::BoolGrid::Ptr bits =
        openvdb::gridPtrCast<openvdb::BoolGrid>(grid->copyGridWithNewTree());
    add_brick_leaves(bits->tree(), voxels, bool_leaf);
    return bits;
  }};
  add_attribute_grids(makers, *grid, voxels, locator);

  SinkStreamBuffer buffer(sink);
  std::ostream out(&buffer);
  try {
    SinkArchive(attribute_compression()).write_one_by_one(out, makers);
    out.flush();
  } catch (...) {
    buffer.cursor().rethrow_if_failed();  // the write that failed, not what OpenVDB made of it
    throw;
  }
  buffer.cursor().rethrow_if_failed();
  if (!out) throw Error(StatusCode::kInternal, sink.path() + ": OpenVDB could not write the grid");
}

}  // namespace topovox::io::detail

// Entry point of the libtopovox_vdb module (see modules.cpp for why it is one).
extern "C" __attribute__((visibility("default"))) void topovox_vdb_write(
    topovox::io::detail::FileSink& sink, const topovox::VoxelSet& voxels) {
  topovox::io::detail::write_vdb_grid(sink, voxels);
}
