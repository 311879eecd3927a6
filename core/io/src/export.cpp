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

// A float in its shortest form that reads back exactly, and `terminator`.
char* put_float(char* out, float value, char terminator) {
  out = std::to_chars(out, out + 24, value).ptr;
  *out++ = terminator;
  return out;
}

// The names of the attribute columns (.ijk) after the position, each preceded by `separator`:
// colour as r g b a (sRGB bytes, alpha linear), material, normal nx ny nz, geometry primitive.
std::string attribute_columns(const AttributeSet& carried, const char* separator) {
  std::string names;
  const auto add = [&](std::initializer_list<const char*> words) {
    for (const char* w : words) names += std::string(separator) + w;
  };
  if (carried.color) add({"r", "g", "b", "a"});
  if (carried.material) add({"material"});
  if (carried.normal) add({"nx", "ny", "nz"});
  if (carried.primitive) add({"geometry", "primitive"});
  return names;
}

// One voxel's attribute columns, each followed by a space. Indices print as int32 (kNoIndex: -1),
// as the .ply writer stores them.
char* put_attribute_columns(char* p, const AttributeSet& carried, const VoxelAttributes::Ref& v) {
  const TileAttributes& a = *v.arrays;
  if (carried.color)
    for (int c = 0; c < 4; ++c) p = put_int(p, (a.color[v.index] >> (8 * c)) & 0xFF, ' ');
  if (carried.material) p = put_int(p, int32_t(a.material[v.index]), ' ');
  if (carried.normal)
    for (size_t c = 0; c < 3; ++c) p = put_float(p, a.normal[3 * v.index + c], ' ');
  if (carried.primitive) {
    p = put_int(p, int32_t(a.geometry[v.index]), ' ');
    p = put_int(p, int32_t(a.primitive[v.index]), ' ');
  }
  return p;
}

// The .ply vertex properties after x y z, in the order of attribute_columns.
std::string ply_properties(const AttributeSet& carried) {
  std::string lines;
  if (carried.color)
    lines +=
        "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n";
  if (carried.material) lines += "property int material\n";
  if (carried.normal) lines += "property float nx\nproperty float ny\nproperty float nz\n";
  if (carried.primitive) lines += "property int geometry\nproperty int primitive\n";
  return lines;
}

size_t ply_attribute_bytes(const AttributeSet& carried) {
  return (carried.color ? 4 : 0) + (carried.material ? 4 : 0) + (carried.normal ? 12 : 0) +
         (carried.primitive ? 8 : 0);
}

char* put_ply_attributes(char* p, const AttributeSet& carried, const VoxelAttributes::Ref& v) {
  const TileAttributes& a = *v.arrays;
  const auto put = [&](const void* data, size_t size) {
    std::memcpy(p, data, size);
    p += size;
  };
  if (carried.color) put(&a.color[v.index], 4);  // r | g << 8 | ...: the bytes r g b a
  if (carried.material) put(&a.material[v.index], 4);
  if (carried.normal) put(&a.normal[3 * v.index], 12);
  if (carried.primitive) {
    put(&a.geometry[v.index], 4);
    put(&a.primitive[v.index], 4);
  }
  return p;
}

}  // namespace

void write_ijk(OutputFile& out, const VoxelSet& voxels) {
  const Grid& g = voxels.grid();
  const AttributeSet carried = carried_attributes(voxels);
  // %.17g: every double prints with enough digits to read back bit-exactly.
  char header[256];
  const int n = std::snprintf(header, sizeof header,
                              "# origin %.17g %.17g %.17g\n# voxel_size %.17g\n# dims %lld %lld "
                              "%lld\n",
                              g.origin.x, g.origin.y, g.origin.z, g.voxel_size,
                              static_cast<long long>(g.dims[0]), static_cast<long long>(g.dims[1]),
                              static_cast<long long>(g.dims[2]));
  out.write(header, size_t(n));
  if (carried.any()) out.write("# columns i j k" + attribute_columns(carried, " ") + "\n");
  // Room for three int64 numbers with their separators (indices are < 2^20: 7 digits), and the
  // attribute columns: 4 bytes, 3 floats (shortest form, at most 15 characters) and 3 int32s.
  constexpr size_t kMaxLine = 3 * 24 + 4 * 4 + 3 * 16 + 3 * 12;
  VoxelAttributes attributes(voxels, carried);
  for_each_voxel_row_in_order(
      bricks_in_order(voxels, out.path()),
      [&](const Brick& brick, int64_t i0, int64_t j, int64_t k, uint8_t bits) {
        char* const begin = out.reserve(size_t(kBrickSize) * kMaxLine);
        char* p = begin;
        for (; bits; bits &= uint8_t(bits - 1)) {
          const int64_t i = i0 + std::countr_zero(bits);
          p = put_int(p, i, ' ');
          p = put_int(p, j, ' ');
          p = put_int(p, k, carried.any() ? ' ' : '\n');
          if (carried.any()) {
            p = put_attribute_columns(p, carried, attributes.at(brick, i, j, k));
            p[-1] = '\n';  // the last column's separator ends the line
          }
        }
        out.commit(size_t(p - begin));
      });
}

void write_ply(OutputFile& out, const VoxelSet& voxels) {
  static_assert(std::endian::native == std::endian::little,
                "the .ply writer copies floats as little-endian bytes");
  const Grid& g = voxels.grid();
  const AttributeSet carried = carried_attributes(voxels);
  out.write(
      "ply\nformat binary_little_endian 1.0\ncomment topovox voxel centres, world units\n"
      "element vertex " +
      std::to_string(voxels.voxel_count()) +
      "\nproperty float x\nproperty float y\nproperty float z\n" + ply_properties(carried) +
      "end_header\n");
  const size_t point_bytes = 3 * sizeof(float) + ply_attribute_bytes(carried);
  const auto world = [&](int64_t index, double origin) {
    return float(origin + (double(index) + 0.5) * g.voxel_size);
  };
  VoxelAttributes attributes(voxels, carried);
  for_each_voxel_row_in_order(
      bricks_in_order(voxels, out.path()),
      [&](const Brick& brick, int64_t i0, int64_t j, int64_t k, uint8_t bits) {
        char* const begin = out.reserve(size_t(kBrickSize) * point_bytes);
        char* p = begin;
        const float y = world(j, g.origin.y), z = world(k, g.origin.z);
        for (; bits; bits &= uint8_t(bits - 1)) {
          const int64_t i = i0 + std::countr_zero(bits);
          const float xyz[3] = {world(i, g.origin.x), y, z};
          std::memcpy(p, xyz, sizeof xyz);
          p += sizeof xyz;
          if (carried.any()) p = put_ply_attributes(p, carried, attributes.at(brick, i, j, k));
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

VoxelWriteReport write_voxels(const std::string& path, const VoxelSet& voxels,
                              const PngOptions& png, const OutputOptions& output) {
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
  if (std::string why; !attributes_consistent(voxels, &why))
    throw Error(StatusCode::kInvalidArgument, path + ": " + why);
  if (ext == ".binvox" && carried_attributes(voxels).any())
    throw Error(StatusCode::kInvalidArgument,
                path + ": binvox has no attributes (write .vdb, .vox, .ply or .ijk for " +
                    attributes_name(carried_attributes(voxels)) + ")");

  VoxelWriteReport report;
  detail::OutputFile out(path, output);
  try {
    if (ext == ".ijk") {
      detail::write_ijk(out, voxels);
    } else if (ext == ".ply") {
      detail::write_ply(out, voxels);
    } else if (ext == ".binvox") {
      detail::write_binvox(out, voxels);
    } else if (ext == ".vdb") {
      // Streamed from the bricks by our own serializer, what OpenVDB 10 writes (vdb_test.cpp).
      detail::write_vdb(out, voxels);
    } else if (ext == ".vox") {
      detail::write_vox(out, voxels, &report);
    } else {
      detail::write_png(out, voxels, png);
    }
    out.close();
    return report;
  } catch (const Error&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw Error(StatusCode::kResourceExhausted, path + ": out of memory while writing");
  } catch (const std::exception& e) {  // OpenVDB and OpenImageIO report through exceptions
    throw Error(StatusCode::kInternal, path + ": " + e.what());
  }
}

}  // namespace topovox::io
