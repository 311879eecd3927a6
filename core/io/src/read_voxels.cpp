// read_voxels: the .ijk (with its attribute columns, if any) and .binvox readers. Both files may be
// untrusted: every field is checked, the grid is validated before anything is built, and nothing
// dense in the grid is allocated.
#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string_view>
#include <unordered_map>

#include "export_formats.h"
#include "topovox/io/voxel_io.h"

namespace topovox::io {

namespace {

// Buffered reading of text lines and, after them, raw bytes (binvox is a text header followed by
// binary data). Lines end at '\n'; a trailing '\r' is dropped.
class InputFile {
 public:
  explicit InputFile(const std::string& path) : path_(path) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec))
      throw Error(StatusCode::kNotFound, path + ": no such file");
    file_ = std::fopen(path.c_str(), "rb");
    if (!file_) {
      const int err = errno;
      throw Error(StatusCode::kInvalidArgument,
                  path + ": cannot open for reading: " + std::strerror(err));
    }
    buffer_.resize(kBufferSize);
  }
  ~InputFile() { std::fclose(file_); }
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  // The next line without its end, or nullopt at the end of the file. The view is valid until
  // the next call.
  std::optional<std::string_view> next_line() {
    for (;;) {
      const char* nl =
          static_cast<const char*>(std::memchr(buffer_.data() + begin_, '\n', end_ - begin_));
      if (nl || (eof_ && begin_ < end_)) {
        const size_t stop = nl ? size_t(nl - buffer_.data()) : end_;
        std::string_view line(buffer_.data() + begin_, stop - begin_);
        begin_ = nl ? stop + 1 : stop;
        ++line_;
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        return line;
      }
      if (eof_) return std::nullopt;
      if (begin_ == 0 && end_ == buffer_.size()) {
        ++line_;
        fail("line longer than " + std::to_string(kBufferSize) + " bytes");
      }
      refill();
    }
  }

  // Up to `size` raw bytes into `out`; returns how many (0 at the end of the file).
  size_t read_bytes(uint8_t* out, size_t size) {
    if (begin_ == end_ && !eof_) refill();
    const size_t n = std::min(size, end_ - begin_);
    std::memcpy(out, buffer_.data() + begin_, n);
    begin_ += n;
    return n;
  }

  int64_t line() const { return line_; }
  const std::string& path() const { return path_; }

  [[noreturn]] void fail(const std::string& what) const {
    throw Error(StatusCode::kInvalidArgument, path_ + ":" + std::to_string(line_) + ": " + what);
  }

 private:
  static constexpr size_t kBufferSize = size_t{1} << 20;

  void refill() {
    std::memmove(buffer_.data(), buffer_.data() + begin_, end_ - begin_);
    end_ -= begin_;
    begin_ = 0;
    const size_t got = std::fread(buffer_.data() + end_, 1, buffer_.size() - end_, file_);
    end_ += got;
    if (got == 0) {
      if (std::ferror(file_))
        throw Error(StatusCode::kInternal, path_ + ": read error: " + std::strerror(errno));
      eof_ = true;
    }
  }

  std::string path_;
  std::FILE* file_ = nullptr;
  std::vector<char> buffer_;
  size_t begin_ = 0, end_ = 0;
  bool eof_ = false;
  int64_t line_ = 0;
};

// One voxel's attribute columns as read, and where the voxel is (to lay them out in bit order).
struct AttributedVoxel {
  uint32_t color = 0, material = 0, geometry = 0, primitive = 0;
  std::array<float, 3> normal{};
  BrickCoord brick;
  uint16_t bit = 0;  // z * 64 + y * 8 + x in the brick
};

// Collects voxels into bricks; the last brick is cached because both formats list voxels with
// strong locality (ijk in brick order, binvox along y).
class BrickBuilder {
 public:
  void add(int64_t i, int64_t j, int64_t k) {
    const uint64_t key = brick_key(i, j, k);
    if (key != last_key_ || bricks_.empty()) {
      auto [it, inserted] = index_.try_emplace(key, uint32_t(bricks_.size()));
      if (inserted) {
        Brick b;
        b.coord = {int32_t(i >> 3), int32_t(j >> 3), int32_t(k >> 3)};
        bricks_.push_back(b);
      }
      last_key_ = key;
      last_ = it->second;
    }
    bricks_[last_].set(int(i & 7), int(j & 7), int(k & 7));
  }

  // Whether voxel (i, j, k) is already set (a voxel listed twice).
  bool has(int64_t i, int64_t j, int64_t k) const {
    const auto it = index_.find(brick_key(i, j, k));
    return it != index_.end() && bricks_[it->second].test(int(i & 7), int(j & 7), int(k & 7));
  }

  // The attribute values of voxel (i, j, k) (added once).
  void set_attributes(int64_t i, int64_t j, int64_t k, const AttributedVoxel& values) {
    AttributedVoxel v = values;
    v.brick = {int32_t(i >> 3), int32_t(j >> 3), int32_t(k >> 3)};
    v.bit = uint16_t((k & 7) << 6 | (j & 7) << 3 | (i & 7));
    records_.push_back(v);
  }

  VoxelSet build(const Grid& grid, const AttributeSet& carried = {}) && {
    std::sort(bricks_.begin(), bricks_.end(),
              [](const Brick& a, const Brick& b) { return a.coord < b.coord; });
    VoxelSet set(grid);
    if (!bricks_.empty()) {
      TileBricks tile;
      tile.bricks = std::move(bricks_);
      if (carried.any()) tile.attributes = attributes_in_bit_order(carried);
      set.append(std::move(tile));
    }
    return set;
  }

 private:
  static uint64_t brick_key(int64_t i, int64_t j, int64_t k) {
    return uint64_t(k >> 3) << 42 | uint64_t(j >> 3) << 21 | uint64_t(i >> 3);
  }

  // The records laid out by the TileAttributes rule: the one tile's bricks in order, each brick's
  // voxels by local z, then y, then x (the mask's bit order).
  TileAttributes attributes_in_bit_order(const AttributeSet& carried) {
    std::sort(records_.begin(), records_.end(),
              [](const AttributedVoxel& a, const AttributedVoxel& b) {
                return a.brick < b.brick || (!(b.brick < a.brick) && a.bit < b.bit);
              });
    TileAttributes a;
    for (const AttributedVoxel& v : records_) {
      if (carried.color) a.color.push_back(v.color);
      if (carried.material) a.material.push_back(v.material);
      if (carried.normal) a.normal.insert(a.normal.end(), v.normal.begin(), v.normal.end());
      if (carried.primitive) {
        a.geometry.push_back(v.geometry);
        a.primitive.push_back(v.primitive);
      }
    }
    records_ = {};
    return a;
  }

  std::unordered_map<uint64_t, uint32_t> index_;
  std::vector<Brick> bricks_;
  std::vector<AttributedVoxel> records_;
  uint64_t last_key_ = 0;
  uint32_t last_ = 0;
};

// Token scanning over one line: whitespace-separated numbers.
class Fields {
 public:
  explicit Fields(std::string_view line) : p_(line.data()), end_(line.data() + line.size()) {}

  template <class T>
  bool number(T& value) {
    skip_space();
    const auto [ptr, ec] = std::from_chars(p_, end_, value);
    if (ec != std::errc() || ptr == p_) return false;
    if (ptr != end_ && *ptr != ' ' && *ptr != '\t') return false;  // "12abc"
    p_ = ptr;
    return true;
  }
  std::string_view word() {
    skip_space();
    const char* start = p_;
    while (p_ != end_ && *p_ != ' ' && *p_ != '\t') ++p_;
    return {start, size_t(p_ - start)};
  }
  bool at_end() {
    skip_space();
    return p_ == end_;
  }

 private:
  void skip_space() {
    while (p_ != end_ && (*p_ == ' ' || *p_ == '\t')) ++p_;
  }
  const char* p_;
  const char* end_;
};

std::string dims_text(const Grid& g) {
  return std::to_string(g.dims[0]) + " " + std::to_string(g.dims[1]) + " " +
         std::to_string(g.dims[2]);
}

void check_grid(const InputFile& in, const Grid& grid) {
  if (Status s = validate(grid); !s.ok())
    throw Error(StatusCode::kInvalidArgument, in.path() + ": " + s.message());
}

// The attribute columns a '# columns i j k ...' line names (after "columns"): whole groups in the
// order the writer (export.cpp) puts them.
AttributeSet parse_columns(const InputFile& in, Fields& f) {
  struct Group {
    bool AttributeSet::*member;
    std::vector<std::string_view> names;
  };
  static const Group groups[] = {{&AttributeSet::color, {"r", "g", "b", "a"}},
                                 {&AttributeSet::material, {"material"}},
                                 {&AttributeSet::normal, {"nx", "ny", "nz"}},
                                 {&AttributeSet::primitive, {"geometry", "primitive"}}};
  if (f.word() != "i" || f.word() != "j" || f.word() != "k")
    in.fail("expected '# columns i j k' followed by the attribute columns");
  AttributeSet carried;
  std::string_view word = f.word();
  for (const Group& g : groups) {
    if (word != g.names[0]) continue;
    for (size_t n = 1; n < g.names.size(); ++n)
      if (f.word() != g.names[n])
        in.fail("column '" + std::string(g.names[0]) + "' is not followed by '" +
                std::string(g.names[n]) + "'");
    carried.*g.member = true;
    word = f.word();
  }
  if (!word.empty())
    in.fail("unknown or out-of-order column '" + std::string(word) +
            "' (known, in this order: r g b a material nx ny nz geometry primitive)");
  return carried;
}

// One voxel's attribute columns after i j k, as `carried` names them; a bad one fails naming it.
AttributedVoxel parse_attribute_columns(const InputFile& in, Fields& f,
                                        const AttributeSet& carried) {
  const auto integer = [&](const char* name, int64_t low, int64_t high) {
    int64_t v = 0;
    if (!f.number(v) || v < low || v > high)
      in.fail("column '" + std::string(name) + "': expected an integer in [" + std::to_string(low) +
              ", " + std::to_string(high) + "]");
    return v;
  };
  // Indices as the writer prints them (int32, -1 for kNoIndex), or their uint32 value.
  const auto index = [&](const char* name) {
    return uint32_t(integer(name, INT32_MIN, UINT32_MAX));
  };
  AttributedVoxel v;
  if (carried.color) {
    const char* names[] = {"r", "g", "b", "a"};
    for (int c = 0; c < 4; ++c) v.color |= uint32_t(integer(names[c], 0, 255)) << (8 * c);
  }
  if (carried.material) v.material = index("material");
  if (carried.normal) {
    const char* names[] = {"nx", "ny", "nz"};
    for (size_t c = 0; c < 3; ++c)
      if (!f.number(v.normal[c]) || !std::isfinite(v.normal[c]))
        in.fail("column '" + std::string(names[c]) + "': expected a finite float");
  }
  if (carried.primitive) {
    v.geometry = index("geometry");
    v.primitive = index("primitive");
  }
  if (!f.at_end()) in.fail("more columns than the '# columns' line names");
  return v;
}

VoxelSet read_ijk(const std::string& path) {
  InputFile in(path);
  Grid grid;
  bool have_origin = false, have_size = false, have_dims = false, have_grid = false;
  std::optional<AttributeSet> carried;  // from the '# columns' line, if any
  BrickBuilder builder;
  while (std::optional<std::string_view> line = in.next_line()) {
    const size_t first = line->find_first_not_of(" \t");
    if (first == std::string_view::npos) continue;  // blank line
    if ((*line)[first] == '#') {
      Fields k(line->substr(first + 1));
      const std::string_view name = k.word();
      const bool known =
          name == "origin" || name == "voxel_size" || name == "dims" || name == "columns";
      if (known && have_grid) in.fail("'# " + std::string(name) + "' after the first voxel line");
      if (name == "origin") {
        if (!k.number(grid.origin.x) || !k.number(grid.origin.y) || !k.number(grid.origin.z) ||
            !k.at_end())
          in.fail("expected '# origin X Y Z'");
        have_origin = true;
      } else if (name == "voxel_size") {
        if (!k.number(grid.voxel_size) || !k.at_end()) in.fail("expected '# voxel_size S'");
        have_size = true;
      } else if (name == "dims") {
        if (!k.number(grid.dims[0]) || !k.number(grid.dims[1]) || !k.number(grid.dims[2]) ||
            !k.at_end())
          in.fail("expected '# dims NX NY NZ'");
        have_dims = true;
      } else if (name == "columns") {
        if (carried) in.fail("a second '# columns' line");
        carried = parse_columns(in, k);
      }
      continue;  // other '#' lines are comments
    }
    if (!have_grid) {
      if (!have_origin || !have_size || !have_dims)
        in.fail("voxel line before the '# origin', '# voxel_size' and '# dims' header lines");
      check_grid(in, grid);
      have_grid = true;
    }
    Fields f(*line);
    int64_t v[3];
    if (!f.number(v[0]) || !f.number(v[1]) || !f.number(v[2]))
      in.fail("expected three integers 'i j k'");
    const bool attributed = carried && carried->any();
    if (!attributed && !f.at_end())
      in.fail("expected three integers 'i j k' (attribute columns need a '# columns' line)");
    for (size_t a = 0; a < 3; ++a) {
      if (v[a] < 0 || v[a] >= grid.dims[a])
        in.fail("voxel " + std::to_string(v[0]) + " " + std::to_string(v[1]) + " " +
                std::to_string(v[2]) + " is outside the grid of dims " + dims_text(grid));
    }
    if (attributed) {
      const AttributedVoxel values = parse_attribute_columns(in, f, *carried);
      if (builder.has(v[0], v[1], v[2]))
        in.fail("voxel " + std::to_string(v[0]) + " " + std::to_string(v[1]) + " " +
                std::to_string(v[2]) + " is listed twice (its attributes would be ambiguous)");
      builder.set_attributes(v[0], v[1], v[2], values);
    }
    builder.add(v[0], v[1], v[2]);
  }
  if (!have_grid) {  // a file with a header and no voxels is an empty result
    if (!have_origin || !have_size || !have_dims)
      throw Error(StatusCode::kInvalidArgument,
                  path + ": missing '# origin', '# voxel_size' or '# dims' header line");
    check_grid(in, grid);
  }
  return std::move(builder).build(grid, carried.value_or(AttributeSet{}));
}

// See export_binvox.cpp for the conventions: cubic dim D, index = x*D*D + z*D + y,
// origin = translate, voxel_size = scale / D.
VoxelSet read_binvox(const std::string& path) {
  InputFile in(path);
  std::optional<std::string_view> line = in.next_line();
  {
    if (!line) in.fail("empty file, expected '#binvox 1'");
    Fields f(*line);
    int version = 0;
    if (f.word() != "#binvox" || !f.number(version) || !f.at_end()) in.fail("expected '#binvox 1'");
    if (version != 1) in.fail("unsupported binvox version " + std::to_string(version));
  }
  std::optional<int64_t> dim;
  Vec3d translate;
  double scale = 1;
  for (;;) {
    line = in.next_line();
    if (!line) in.fail("header ends without a 'data' line");
    Fields f(*line);
    const std::string_view key = f.word();
    if (key == "data") {
      if (!f.at_end()) in.fail("unexpected text after 'data'");
      break;
    }
    if (key == "dim") {
      int64_t d[3];
      if (!f.number(d[0]) || !f.number(d[1]) || !f.number(d[2]) || !f.at_end())
        in.fail("expected 'dim D D D'");
      // Before anything is allocated or multiplied: D^3 fits 64 bits only for D <= 2^21.
      for (int64_t v : d)
        if (v < 1 || v > kMaxGridDim)
          in.fail("dim " + std::to_string(v) + " is outside [1, " + std::to_string(kMaxGridDim) +
                  "]");
      if (d[0] != d[1] || d[1] != d[2])
        in.fail("non-cubic dims " + std::to_string(d[0]) + " " + std::to_string(d[1]) + " " +
                std::to_string(d[2]) + " are not supported");
      dim = d[0];
    } else if (key == "translate") {
      if (!f.number(translate.x) || !f.number(translate.y) || !f.number(translate.z) || !f.at_end())
        in.fail("expected 'translate X Y Z'");
    } else if (key == "scale") {
      if (!f.number(scale) || !f.at_end()) in.fail("expected 'scale S'");
    } else {
      in.fail("unknown binvox header line '" + std::string(*line) + "'");
    }
  }
  if (!dim) in.fail("binvox header has no 'dim' line");
  Grid grid;
  grid.origin = translate;
  grid.voxel_size = scale / double(*dim);
  grid.dims = {*dim, *dim, *dim};
  check_grid(in, grid);

  const uint64_t d = uint64_t(*dim), total = d * d * d;
  uint64_t pos = 0, byte_offset = 0;  // voxels covered so far; offset into the data section
  auto fail_data = [&](const std::string& what) {
    throw Error(StatusCode::kInvalidArgument,
                path + ": data byte " + std::to_string(byte_offset) + ": " + what);
  };
  BrickBuilder builder;
  std::vector<uint8_t> chunk(size_t{1} << 16);
  size_t have = 0, at = 0;  // bytes in chunk, and the next unread one
  for (;;) {
    if (at + 2 > have) {
      std::memmove(chunk.data(), chunk.data() + at, have - at);
      have -= at;
      at = 0;
      const size_t got = in.read_bytes(chunk.data() + have, chunk.size() - have);
      have += got;
      if (got == 0) {
        if (have == 1) fail_data("odd trailing byte");
        break;
      }
      if (have < 2) continue;
    }
    const uint8_t value = chunk[at], count = chunk[at + 1];
    if (pos == total) fail_data("data beyond the " + std::to_string(total) + " voxels of the grid");
    if (value > 1) fail_data("run value " + std::to_string(value) + " is not 0 or 1");
    if (count == 0) fail_data("run of length 0");
    if (count > total - pos)
      fail_data("run of " + std::to_string(count) + " passes the end of the grid");
    if (value == 1) {
      // Walk (x, z, y) from pos with y fastest: two divisions per run, none per voxel.
      int64_t x = int64_t(pos / (d * d)), z = int64_t(pos / d % d), y = int64_t(pos % d);
      for (int n = 0; n < count; ++n) {
        builder.add(x, y, z);
        if (++y == *dim) {
          y = 0;
          if (++z == *dim) {
            z = 0;
            ++x;
          }
        }
      }
    }
    pos += count;
    at += 2;
    byte_offset += 2;
  }
  if (pos != total)
    fail_data("data ends after " + std::to_string(pos) + " of " + std::to_string(total) +
              " voxels");
  return std::move(builder).build(grid);
}

}  // namespace

VoxelSet read_voxels(const std::string& path) {
  const std::string ext = detail::lower_extension(path);
  if (ext == ".ijk") return read_ijk(path);
  if (ext == ".binvox") return read_binvox(path);
  throw Error(StatusCode::kInvalidArgument,
              path + ": cannot read '" + ext + "' voxel files (readable: .ijk .binvox)");
}

}  // namespace topovox::io
