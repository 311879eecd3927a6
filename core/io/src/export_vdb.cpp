// The .vdb writer: an OpenVDB BoolGrid "voxels" whose leaves are the topovox bricks, mask words
// transposed from topovox's layout into OpenVDB's.
#include <mutex>

#include <openvdb/io/File.h>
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

}  // namespace

void write_vdb_grid(const std::string& file_path, const VoxelSet& voxels) {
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

  openvdb::io::File file(file_path);
  file.write(openvdb::GridCPtrVec{grid});
  file.close();
}

}  // namespace topovox::io::detail

// Entry point of the libtopovox_vdb module (see modules.cpp for why it is one).
extern "C" __attribute__((visibility("default"))) void topovox_vdb_write(
    const std::string& file_path, const std::string& /*display_path*/,
    const topovox::VoxelSet& voxels) {
  topovox::io::detail::write_vdb_grid(file_path, voxels);
}
