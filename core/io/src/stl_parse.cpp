// read_stl (stl_reader.h): binary records copied out of the mapped file in parallel; ASCII text
// split at line ends into chunks whose vertex lines are parsed in parallel, facets checked after.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <string_view>
#include <vector>

#include "import_mapped_file.h"
#include "import_text_chunks.h"
#include "stl_reader.h"

namespace topovox::io::detail {

namespace {

constexpr size_t kHeaderBytes = 84, kRecordBytes = 50;
constexpr uint64_t kMaxTriangles = 0xFFFFFFFF / 3;  // 3 vertices each, uint32 indices

[[noreturn]] void refuse(const std::string& path, const std::string& what) {
  throw Error(StatusCode::kInvalidArgument, path + ": " + what);
}

uint32_t binary_count(std::string_view text) {
  uint32_t n = 0;
  std::memcpy(&n, text.data() + 80, 4);  // little endian, as the format says and x86 is
  return n;
}

bool is_binary(std::string_view text) {
  return text.size() >= kHeaderBytes &&
         kHeaderBytes + uint64_t(binary_count(text)) * kRecordBytes == text.size();
}

Mesh read_binary(const std::string& path, std::string_view text, bool non_finite_positions) {
  const size_t n = binary_count(text);
  if (n > kMaxTriangles) refuse(path, std::to_string(n) + " triangles exceed the index range");
  Mesh mesh;
  mesh.positions.resize(9 * n);
  mesh.triangles.resize(3 * n);
  std::vector<uint8_t> bad(n, 0);  // per triangle: a non-finite coordinate
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const auto& r) {
    for (size_t t = r.begin(); t != r.end(); ++t) {
      float* xyz = &mesh.positions[9 * t];
      std::memcpy(xyz, text.data() + kHeaderBytes + t * kRecordBytes + 12, 36);  // after the normal
      bad[t] = !std::all_of(xyz, xyz + 9, [](float x) { return std::isfinite(x); });
      for (uint32_t c = 0; c < 3; ++c) mesh.triangles[3 * t + c] = uint32_t(3 * t + c);
    }
  });
  if (const auto it = std::find(bad.begin(), bad.end(), 1);
      it != bad.end() && !non_finite_positions)
    refuse(path, "triangle " + std::to_string(it - bad.begin()) +
                     " has a coordinate that is not finite (binary STL, byte offset " +
                     std::to_string(kHeaderBytes + size_t(it - bad.begin()) * kRecordBytes) + ")");
  return mesh;
}

// One chunk of an ASCII file: its vertices, and for each endloop the chunk's vertex count there.
struct AsciiChunk {
  std::string_view text;
  std::vector<float> vertices;
  std::vector<uint64_t> loop_ends;
  std::vector<uint64_t> loop_lines;  // the line of each endloop, within the chunk (1-based)
  uint64_t lines = 0;
  std::string error;  // "<line within the chunk>: ..." of the first problem
  uint64_t error_line = 0;
};

void parse_ascii_chunk(AsciiChunk& c, bool non_finite_positions) {
  c.vertices.reserve(c.text.size() / 16 * 3);  // "vertex 0 0 0\n" is at least 13 bytes
  for_each_line(c.text, [&](const char* p, const char* end) {
    ++c.lines;
    if (!c.error.empty()) return;
    while (p != end && is_blank(*p)) ++p;
    const char* word = p;
    while (p != end && !is_blank(*p)) ++p;
    const std::string_view k(word, size_t(p - word));
    if (k == "endloop") {
      c.loop_ends.push_back(c.vertices.size() / 3);
      c.loop_lines.push_back(c.lines);
      return;
    }
    if (k != "vertex") return;  // solid, facet normal, outer loop, endfacet, endsolid, ...
    for (int a = 0; a < 3; ++a) {
      while (p != end && is_blank(*p)) ++p;
      if (p != end && *p == '+') ++p;
      float v = 0;
      const auto [ptr, ec] = std::from_chars(p, end, v);
      if (ec != std::errc() || (ptr != end && !is_blank(*ptr)) ||
          (!non_finite_positions && !std::isfinite(v))) {
        c.error = ec == std::errc() || ec == std::errc::result_out_of_range
                      ? "a vertex coordinate that is not finite"
                      : "expected 'vertex x y z'";
        c.error_line = c.lines;
        return;
      }
      c.vertices.push_back(v);
      p = ptr;
    }
  });
}

Mesh read_ascii(const std::string& path, std::string_view text, bool non_finite_positions) {
  std::vector<AsciiChunk> chunks;
  for (const std::string_view piece : split_at_lines(text, size_t{1} << 20))
    chunks.push_back({piece, {}, {}, {}, 0, {}, 0});
  tbb::parallel_for(size_t{0}, chunks.size(),
                    [&](size_t i) { parse_ascii_chunk(chunks[i], non_finite_positions); });
  // Facets: every endloop three vertices after the one before; no vertex after the last.
  uint64_t line = 0, vertices = 0, previous_end = 0;
  for (const AsciiChunk& c : chunks) {
    if (!c.error.empty()) refuse(path + ":" + std::to_string(line + c.error_line), c.error);
    for (size_t e = 0; e < c.loop_ends.size(); ++e) {
      const uint64_t at = vertices + c.loop_ends[e];
      if (at - previous_end != 3)
        refuse(path + ":" + std::to_string(line + c.loop_lines[e]),
               "a facet of " + std::to_string(at - previous_end) + " vertices, not 3");
      previous_end = at;
    }
    line += c.lines;
    vertices += c.vertices.size() / 3;
  }
  if (vertices != previous_end) refuse(path, "the file ends inside a facet");
  if (vertices / 3 > kMaxTriangles) refuse(path, "too many triangles for the index range");
  Mesh mesh;
  concatenate(chunks, &AsciiChunk::vertices, mesh.positions);
  mesh.triangles.resize(vertices);
  for (uint32_t v = 0; v < uint32_t(vertices); ++v) mesh.triangles[v] = v;
  return mesh;
}

bool starts_with_solid(std::string_view text) {
  while (!text.empty() && (is_blank(text[0]) || text[0] == '\n')) text.remove_prefix(1);
  return text.starts_with("solid");
}

}  // namespace

std::optional<Mesh> read_stl(const std::string& path, ImportStats& stats, bool* colored_binary,
                             bool non_finite_positions) {
  const MappedFile file(path);
  const std::string_view text = file.text();
  Mesh mesh;
  if (is_binary(text)) {
    if (colored_binary && std::string_view(text.data(), 80).find("COLOR=") != std::string::npos) {
      *colored_binary = true;
      return std::nullopt;
    }
    mesh = read_binary(path, text, non_finite_positions);
  } else if (starts_with_solid(text)) {
    mesh = read_ascii(path, text, non_finite_positions);
  } else {
    refuse(path, text.size() < kHeaderBytes
                     ? "too small for a binary STL and not an ASCII one (no 'solid')"
                     : "neither a binary STL (its size is not 84 + 50 x its " +
                           std::to_string(binary_count(text)) +
                           " triangles) nor an ASCII one (no 'solid')");
  }
  mesh.name = std::filesystem::path(path).filename().string();
  stats.meshes = 1;
  stats.triangles = mesh.triangle_count();
  return mesh;
}

}  // namespace topovox::io::detail
