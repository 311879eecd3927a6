// Internals shared by the voxel writers: a buffered output file that reports errors as
// topovox::Error naming the user's path, brick/voxel iteration, and one writer per format.
#pragma once

#include <bit>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "topovox/io/voxel_io.h"
#include "topovox/voxel_set.h"

namespace topovox::io::detail {

// A file opened for writing through a large user-space buffer. Every failure throws
// Error(kInternal, "<display path>: ..."); `display_path` is the final path the user asked for,
// while `file_path` is the temporary file actually written. Not thread-safe.
class OutputFile {
 public:
  OutputFile(const std::string& file_path, const std::string& display_path);
  ~OutputFile();  // closes without reporting errors; call close() to learn about them
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  void write(const void* data, size_t size);
  void write(std::string_view text) { write(text.data(), text.size()); }
  // Room for at least `size` bytes (size <= kBufferSize) at the end of the buffer; commit() says
  // how many were used. Lets formatters (std::to_chars) write in place without copies.
  char* reserve(size_t size);
  void commit(size_t used) { used_ += used; }
  // Flushes and closes; throws if any write or the close failed (e.g. disk full).
  void close();

  static constexpr size_t kBufferSize = size_t{1} << 20;

 private:
  void flush();
  [[noreturn]] void fail(const char* what) const;

  std::FILE* file_ = nullptr;
  std::string display_path_;
  std::vector<char> buffer_;
  size_t used_ = 0;
};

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

// The format writers. Each writes `voxels` (whose grid is valid) to `file_path` and names
// `display_path` in its errors; write_voxels owns the temporary file and the rename.
void write_ijk(const std::string& file_path, const std::string& display_path,
               const VoxelSet& voxels);
void write_ply(const std::string& file_path, const std::string& display_path,
               const VoxelSet& voxels);
void write_binvox(const std::string& file_path, const std::string& display_path,
                  const VoxelSet& voxels);
void write_vdb(const std::string& file_path, const std::string& display_path,
               const VoxelSet& voxels);
void write_vox(const std::string& file_path, const std::string& display_path,
               const VoxelSet& voxels);
void write_png(const std::string& file_path, const std::string& display_path,
               const VoxelSet& voxels, const PngOptions& options);

// Lower-case extension of the file name in `path`, with the dot ("" if none).
std::string lower_extension(const std::string& path);

}  // namespace topovox::io::detail
