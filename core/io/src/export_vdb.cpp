// The .vdb writer: an OpenVDB BoolGrid "voxels" whose leaves are the topovox bricks, mask words
// transposed from topovox's layout into OpenVDB's, and a grid per carried attribute with the same
// active voxels (color, material, normal, geometry, primitive), written through our FileSink (not
// OpenVDB's own std::ofstream, whose failed writes it does not report).
#include <mutex>
#include <streambuf>

#include <openvdb/io/Archive.h>
#include <openvdb/openvdb.h>

#include "export_formats.h"

namespace topovox::io::detail {

namespace {

using BoolLeaf = openvdb::BoolTree::LeafNodeType;
static_assert(BoolLeaf::DIM == kBrickSize, "a topovox brick must be exactly one OpenVDB leaf");
static_assert(BoolLeaf::NodeMaskType::WORD_COUNT == 8);

// Topovox mask word lz holds bit (lx + 8 ly); an OpenVDB leaf's linear offset is
// (lx << 6) | (ly << 3) | lz, so its word lx holds bit (8 ly + lz).
std::array<uint64_t, 8> vdb_words(const Brick& brick) {
  std::array<uint64_t, 8> words{};
  for (int lz = 0; lz < kBrickSize; ++lz) {
    uint64_t w = brick.mask[size_t(lz)];
    while (w) {
      const int bit = std::countr_zero(w);
      w &= w - 1;
      words[size_t(bit & 7)] |= uint64_t{1} << ((bit >> 3) * 8 + lz);
    }
  }
  return words;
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

// io::File::write is an std::ofstream plus Archive::write(stream, grids, seekable = true); this
// is the same call on our stream, so the bytes are those of io::File.
class SinkArchive final : public openvdb::io::Archive {
 public:
  void write_to(std::ostream& out, const openvdb::GridCPtrVec& grids) const {
    Archive::write(out, grids, /*seekable=*/true);
  }
};

// A grid beside "voxels" with its transform and metadata and exactly its active voxels, valued
// by value(index of the voxel in its tile's attribute arrays, those arrays).
template <class GridT, class Value>
typename GridT::Ptr attribute_grid(const char* name, const openvdb::GridBase& voxels_grid,
                                   const VoxelSet& voxels, Value&& value) {
  typename GridT::Ptr grid = GridT::create();
  grid->setTransform(voxels_grid.transform().copy());
  for (auto it = voxels_grid.beginMeta(); it != voxels_grid.endMeta(); ++it)
    if (it->first.rfind("topovox_", 0) == 0) grid->insertMeta(it->first, *it->second);
  grid->setName(name);
  typename GridT::Accessor accessor = grid->getAccessor();
  const AttributeLocator locator(voxels);
  for_each_brick(voxels, [&](const Brick& brick) {
    if (brick.empty()) return;
    const AttributeLocator::Where where = locator.find(brick);
    auto* leaf = accessor.touchLeaf(openvdb::Coord(
        brick.coord.x * kBrickSize, brick.coord.y * kBrickSize, brick.coord.z * kBrickSize));
    uint64_t n = where.first;  // voxels come in the brick's own order: the attributes' order
    for_each_voxel_of(brick, [&](int64_t i, int64_t j, int64_t k) {
      const openvdb::Index offset = openvdb::Index((i & 7) << 6 | (j & 7) << 3 | (k & 7));
      leaf->setValueOn(offset, value(*where.attributes, n++));
    });
  });
  return grid;
}

// The grids of the attributes `voxels` carries, named as in voxel_io.h.
openvdb::GridCPtrVec attribute_grids(const openvdb::GridBase& voxels_grid, const VoxelSet& voxels) {
  const AttributeSet carried = carried_attributes(voxels);
  openvdb::GridCPtrVec grids;
  const auto index_grid = [&](const char* name, auto array) {
    grids.push_back(attribute_grid<openvdb::Int32Grid>(
        name, voxels_grid, voxels,
        [array](const TileAttributes& a, uint64_t n) { return int32_t((a.*array)[n]); }));
  };
  if (carried.color)
    grids.push_back(attribute_grid<openvdb::Vec3SGrid>(
        "color", voxels_grid, voxels, [](const TileAttributes& a, uint64_t n) {
          const std::array<float, 4> linear = unpack_rgba8(a.color[n]);
          return openvdb::Vec3s(linear[0], linear[1], linear[2]);
        }));
  if (carried.material) index_grid("material", &TileAttributes::material);
  if (carried.normal)
    grids.push_back(attribute_grid<openvdb::Vec3SGrid>(
        "normal", voxels_grid, voxels, [](const TileAttributes& a, uint64_t n) {
          return openvdb::Vec3s(a.normal[3 * n], a.normal[3 * n + 1], a.normal[3 * n + 2]);
        }));
  if (carried.primitive) {
    index_grid("geometry", &TileAttributes::geometry);
    index_grid("primitive", &TileAttributes::primitive);
  }
  return grids;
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

  // One leaf per brick, filled by whole mask words: active and true on exactly the voxels.
  openvdb::BoolGrid::Accessor accessor = grid->getAccessor();
  for_each_brick(voxels, [&](const Brick& brick) {
    if (brick.empty()) return;
    const std::array<uint64_t, 8> words = vdb_words(brick);
    BoolLeaf* leaf = accessor.touchLeaf(openvdb::Coord(
        brick.coord.x * kBrickSize, brick.coord.y * kBrickSize, brick.coord.z * kBrickSize));
    BoolLeaf::NodeMaskType& active = leaf->getValueMask();
    uint64_t* values = leaf->buffer().data();
    for (size_t w = 0; w < 8; ++w) {
      active.getWord<uint64_t>(openvdb::Index(w)) |= words[w];
      values[w] |= words[w];
    }
  });

  openvdb::GridCPtrVec grids{grid};
  for (const openvdb::GridBase::ConstPtr& extra : attribute_grids(*grid, voxels))
    grids.push_back(extra);

  SinkStreamBuffer buffer(sink);
  std::ostream out(&buffer);
  try {
    SinkArchive().write_to(out, grids);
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
