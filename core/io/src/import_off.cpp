// A strict reader for ASCII OFF meshes (the format of the CGAL test meshes), one line per vertex
// and per face as Assimp's reader assumes too, but rejecting what Assimp would quietly repair.
#include "import_off.h"

#include <charconv>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string_view>

namespace topovox::io::detail {

namespace {

class OffParser {
 public:
  OffParser(const std::string& path, std::string text) : path_(path), text_(std::move(text)) {}

  // The next line that is not blank after removing its '#' comment; false at the end.
  bool next_line() {
    while (pos_ < text_.size()) {
      const size_t nl = text_.find('\n', pos_);
      const size_t stop = nl == std::string::npos ? text_.size() : nl;
      ++line_;
      p_ = text_.data() + pos_;
      end_ = text_.data() + stop;
      pos_ = stop + 1;
      if (const void* hash = std::memchr(p_, '#', size_t(end_ - p_)))
        end_ = static_cast<const char*>(hash);
      skip_space();
      if (p_ != end_) return true;
    }
    return false;
  }

  std::string_view word() {
    skip_space();
    const char* start = p_;
    while (p_ != end_ && !is_space(*p_)) ++p_;
    return {start, size_t(p_ - start)};
  }

  template <class T>
  bool number(T& value) {
    skip_space();
    if constexpr (std::is_floating_point_v<T>) {
      if (p_ != end_ && *p_ == '+') ++p_;  // from_chars takes no '+'
    }
    const auto [ptr, ec] = std::from_chars(p_, end_, value);
    if (ec != std::errc() || (ptr != end_ && !is_space(*ptr))) return false;
    p_ = ptr;
    return true;
  }

  bool at_end() {
    skip_space();
    return p_ == end_;
  }
  void rewind_line(const char* to) { p_ = to; }
  const char* here() const { return p_; }

  [[noreturn]] void fail(const std::string& what) const {
    throw Error(StatusCode::kInvalidArgument, path_ + ":" + std::to_string(line_) + ": " + what);
  }
  [[noreturn]] void fail_at_end(const std::string& what) const {
    throw Error(StatusCode::kInvalidArgument, path_ + ": " + what);
  }
  size_t size() const { return text_.size(); }

 private:
  static bool is_space(char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
  }
  void skip_space() {
    while (p_ != end_ && is_space(*p_)) ++p_;
  }

  const std::string& path_;
  std::string text_;
  size_t pos_ = 0;
  int64_t line_ = 0;
  const char* p_ = nullptr;
  const char* end_ = nullptr;
};

}  // namespace

std::string read_whole_file(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw Error(StatusCode::kInvalidArgument, path + ": cannot open for reading");
  std::string text;
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (!ec) text.resize(size_t(size));
  const size_t got = std::fread(text.data(), 1, text.size(), f);
  std::fclose(f);
  if (got != text.size()) throw Error(StatusCode::kInvalidArgument, path + ": read error");
  return text;
}

Mesh read_off(const std::string& path, ImportStats& stats) {
  OffParser in(path, read_whole_file(path));
  if (!in.next_line()) in.fail_at_end("empty file, expected an OFF header");

  // Header keyword [ST][C][N]OFF, optionally followed by the counts on the same line.
  const char* line_start = in.here();
  const std::string_view keyword = in.word();
  if (keyword.size() >= 3 && keyword.substr(keyword.size() - 3) == "OFF") {
    const std::string_view prefix = keyword.substr(0, keyword.size() - 3);
    if (prefix.find_first_of("4n") != std::string_view::npos)
      in.fail("'" + std::string(keyword) + "' is not a 3D OFF file");
    if (prefix.find_first_not_of("STCN") != std::string_view::npos)
      in.fail("unknown OFF header keyword '" + std::string(keyword) + "'");
    if (in.at_end() && !in.next_line()) in.fail_at_end("file ends before the vertex count");
    const char* counts_start = in.here();
    if (in.word() == "BINARY") in.fail("binary OFF is not supported");
    in.rewind_line(counts_start);
  } else {
    in.rewind_line(line_start);  // the keyword is optional: this is the counts line
  }
  uint64_t vertices = 0, faces = 0, edges = 0;
  if (!in.number(vertices) || !in.number(faces) || (!in.at_end() && !in.number(edges)) ||
      !in.at_end())
    in.fail("expected the counts 'vertices faces [edges]'");
  // Refuse absurd counts before reserving: every vertex line takes at least 6 bytes ("0 0 0\n")
  // and every face line at least 2 ("0\n").
  if (vertices > uint64_t{0xFFFFFFFF} || vertices > in.size() || faces > in.size() ||
      vertices * 6 + faces * 2 > in.size() + 8)
    in.fail("the counts (" + std::to_string(vertices) + " vertices, " + std::to_string(faces) +
            " faces) do not fit in the file's " + std::to_string(in.size()) + " bytes");

  Mesh mesh;
  mesh.name = std::filesystem::path(path).filename().string();
  mesh.positions.resize(3 * vertices);
  for (uint64_t v = 0; v < vertices; ++v) {
    if (!in.next_line())
      in.fail_at_end("file ends after " + std::to_string(v) + " of " + std::to_string(vertices) +
                     " vertices");
    float* xyz = &mesh.positions[3 * v];
    // Extra values (normals, colours, texture coordinates) after x y z are ignored.
    if (!in.number(xyz[0]) || !in.number(xyz[1]) || !in.number(xyz[2]))
      in.fail("expected vertex " + std::to_string(v) + " as 'x y z'");
  }
  mesh.triangles.reserve(3 * faces);
  for (uint64_t f = 0; f < faces; ++f) {
    if (!in.next_line())
      in.fail_at_end("file ends after " + std::to_string(f) + " of " + std::to_string(faces) +
                     " faces");
    uint32_t n = 0;
    if (!in.number(n) || n == 0) in.fail("expected face " + std::to_string(f) + " as 'n i1 .. in'");
    uint32_t first = 0, previous = 0;
    for (uint32_t c = 0; c < n; ++c) {
      uint32_t index = 0;
      if (!in.number(index))
        in.fail("face " + std::to_string(f) + " has fewer than its " + std::to_string(n) +
                " indices");
      if (index >= vertices)
        in.fail("face " + std::to_string(f) + " index " + std::to_string(index) +
                " is not below the " + std::to_string(vertices) + " vertices");
      if (c == 0) first = index;
      if (c >= 2) mesh.triangles.insert(mesh.triangles.end(), {first, previous, index});
      previous = index;
    }
    // A colour may follow the indices; it is ignored.
    if (n < 3)
      ++stats.skipped_primitives;
    else
      stats.triangles += n - 2;
  }
  stats.meshes = 1;
  return mesh;
}

}  // namespace topovox::io::detail
