// write_voxels: the gate on the voxel set, extension dispatch into one OutputFile (output_file.h:
// unique temporary, checked writes, rename), and the two simplest formats (.ijk text, .ply points),
// both listing the voxels in the canonical order (sorted by k, then j, then i).
#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cstring>
#include <new>

#include "export_formats.h"
#include "topovox/io/voxel_io.h"

namespace topovox::io {

namespace detail {

std::string lower_extension(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  const size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot);
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return char(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c); });
  return ext;
}

namespace {

// Appends the decimal digits of `value` and `terminator` at `out`; returns the new end.
char* put_int(char* out, int64_t value, char terminator) {
  out = std::to_chars(out, out + 24, value).ptr;
  *out++ = terminator;
  return out;
}

}  // namespace

void write_ijk(OutputFile& out, const VoxelSet& voxels) {
  const Grid& g = voxels.grid();
  // %.17g: every double prints with enough digits to read back bit-exactly.
  char header[256];
  const int n = std::snprintf(header, sizeof header,
                              "# origin %.17g %.17g %.17g\n# voxel_size %.17g\n# dims %lld %lld "
                              "%lld\n",
                              g.origin.x, g.origin.y, g.origin.z, g.voxel_size,
                              static_cast<long long>(g.dims[0]), static_cast<long long>(g.dims[1]),
                              static_cast<long long>(g.dims[2]));
  out.write(header, size_t(n));
  // Room for three int64 numbers with their separators (indices are < 2^20: 7 digits).
  constexpr size_t kMaxLine = 3 * 24;
  for_each_voxel_row_in_order(bricks_in_order(voxels, out.path()),
                              [&](int64_t i0, int64_t j, int64_t k, uint8_t bits) {
                                char* const begin = out.reserve(size_t(kBrickSize) * kMaxLine);
                                char* p = begin;
                                for (; bits; bits &= uint8_t(bits - 1)) {
                                  p = put_int(p, i0 + std::countr_zero(bits), ' ');
                                  p = put_int(p, j, ' ');
                                  p = put_int(p, k, '\n');
                                }
                                out.commit(size_t(p - begin));
                              });
}

void write_ply(OutputFile& out, const VoxelSet& voxels) {
  static_assert(std::endian::native == std::endian::little,
                "the .ply writer copies floats as little-endian bytes");
  const Grid& g = voxels.grid();
  out.write(
      "ply\nformat binary_little_endian 1.0\ncomment topovox voxel centres, world units\n"
      "element vertex " +
      std::to_string(voxels.voxel_count()) +
      "\nproperty float x\nproperty float y\nproperty float z\nend_header\n");
  constexpr size_t kPointBytes = 3 * sizeof(float);
  const auto world = [&](int64_t index, double origin) {
    return float(origin + (double(index) + 0.5) * g.voxel_size);
  };
  for_each_voxel_row_in_order(
      bricks_in_order(voxels, out.path()), [&](int64_t i0, int64_t j, int64_t k, uint8_t bits) {
        char* const begin = out.reserve(size_t(kBrickSize) * kPointBytes);
        char* p = begin;
        const float y = world(j, g.origin.y), z = world(k, g.origin.z);
        for (; bits; bits &= uint8_t(bits - 1)) {
          const float xyz[3] = {world(i0 + std::countr_zero(bits), g.origin.x), y, z};
          std::memcpy(p, xyz, kPointBytes);
          p += kPointBytes;
        }
        out.commit(size_t(p - begin));
      });
}

}  // namespace detail

namespace {

// Past this gate the writers assume every voxel is inside the grid: binvox linearises by the grid
// and .vox sizes its models by it, so a stray bit would corrupt the file rather than fail.
Status check_voxels_inside_grid(const VoxelSet& voxels) {
  const std::array<int64_t, 3>& dims = voxels.grid().dims;
  for (const TileBricks& tile : voxels.tiles()) {
    for (const Brick& b : tile.bricks) {
      const int64_t c[3] = {b.coord.x, b.coord.y, b.coord.z};
      int64_t valid[3];  // local coordinates in the grid per axis, 0..8
      for (size_t a = 0; a < 3; ++a)
        valid[a] = c[a] < 0 ? 0 : std::clamp(dims[a] - c[a] * kBrickSize, int64_t{0}, int64_t{8});
      if (valid[0] == 8 && valid[1] == 8 && valid[2] == 8) continue;
      const uint64_t row = valid[0] == 8 ? 0xFF : (uint64_t{1} << valid[0]) - 1;
      uint64_t allowed = 0;
      for (int64_t y = 0; y < valid[1]; ++y) allowed |= row << (8 * y);
      for (int64_t z = 0; z < 8; ++z) {
        if (b.mask[size_t(z)] & ~(z < valid[2] ? allowed : 0))
          return {StatusCode::kInvalidArgument,
                  "the voxel set has voxels outside its grid (brick " + std::to_string(c[0]) + " " +
                      std::to_string(c[1]) + " " + std::to_string(c[2]) + ")"};
      }
    }
  }
  return Status::Ok();
}

}  // namespace

const std::vector<std::string>& voxel_output_extensions() {
  static const std::vector<std::string> extensions = {".binvox", ".vdb", ".vox",
                                                      ".ply",    ".ijk", ".png"};
  return extensions;
}

bool is_voxel_output(const std::string& path) {
  const std::string ext = detail::lower_extension(path);
  const auto& all = voxel_output_extensions();
  return !ext.empty() && std::find(all.begin(), all.end(), ext) != all.end();
}

void write_voxels(const std::string& path, const VoxelSet& voxels, const PngOptions& png) {
  const std::string ext = detail::lower_extension(path);
  if (!is_voxel_output(path)) {
    std::string known;
    for (const std::string& e : voxel_output_extensions()) {
      if (!known.empty()) known += ' ';
      known += e;
    }
    throw Error(StatusCode::kInvalidArgument,
                path + ": unknown voxel output extension '" + ext + "' (known: " + known + ")");
  }
  if (Status s = validate(voxels.grid()); !s.ok())
    throw Error(StatusCode::kInvalidArgument, path + ": " + s.message());
  if (Status s = check_voxels_inside_grid(voxels); !s.ok())
    throw Error(s.code(), path + ": " + s.message());

  detail::OutputFile out(path);
  try {
    if (ext == ".ijk") {
      detail::write_ijk(out, voxels);
    } else if (ext == ".ply") {
      detail::write_ply(out, voxels);
    } else if (ext == ".binvox") {
      detail::write_binvox(out, voxels);
    } else if (ext == ".vdb") {
      detail::write_vdb(out, voxels);
    } else if (ext == ".vox") {
      detail::write_vox(out, voxels);
    } else {
      detail::write_png(out, voxels, png);
    }
    out.close();
  } catch (const Error&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw Error(StatusCode::kResourceExhausted, path + ": out of memory while writing");
  } catch (const std::exception& e) {  // OpenVDB and OpenImageIO report through exceptions
    throw Error(StatusCode::kInternal, path + ": " + e.what());
  }
}

}  // namespace topovox::io
