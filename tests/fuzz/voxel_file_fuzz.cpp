// Fuzz target of verify's voxel readers through io::read_voxels: the input is the file, written
// with the extension it dispatches on (TOPOVOX_FUZZ_EXTENSION: ".ijk" or ".binvox"; one
// executable each). A result must have a valid grid and hold only voxels inside it.
#include <cstdint>
#include <string>

#include "fuzz_support.h"
#include "topovox/io/voxel_io.h"

namespace {

void check_inside_its_grid(const topovox::VoxelSet& voxels) {
  using topovox::fuzz::finding;
  const topovox::Grid& grid = voxels.grid();
  if (const topovox::Status s = topovox::validate(grid); !s.ok())
    finding("read_voxels returned an invalid grid: " + s.message());
  uint64_t counted = 0;
  voxels.for_each_voxel([&](int64_t i, int64_t j, int64_t k) {
    ++counted;
    if (i < 0 || j < 0 || k < 0 || i >= grid.dims[0] || j >= grid.dims[1] || k >= grid.dims[2])
      finding("read_voxels returned voxel (" + std::to_string(i) + ", " + std::to_string(j) + ", " +
              std::to_string(k) + ") outside its grid");
  });
  if (counted != voxels.voxel_count())
    finding("read_voxels counts " + std::to_string(voxels.voxel_count()) + " voxels, holds " +
            std::to_string(counted));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static topovox::fuzz::ScratchFile file(TOPOVOX_FUZZ_EXTENSION);
  topovox::fuzz::run_expecting_errors_only(
      [&] { check_inside_its_grid(topovox::io::read_voxels(file.write(data, size))); });
  return 0;
}
