// Text mesh formats parsed in parallel (OBJ, ASCII STL): the text split into chunks at line ends,
// the lines of a chunk, and the chunks' results joined.
#pragma once

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstring>
#include <string_view>
#include <vector>

namespace topovox::io::detail {

inline bool is_blank(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

// Pieces of about `bytes` each, every one ending after a '\n' (the last at the end of the text).
inline std::vector<std::string_view> split_at_lines(std::string_view text, size_t bytes) {
  std::vector<std::string_view> chunks;
  const char* p = text.data();
  const char* const end = text.data() + text.size();
  while (p != end) {
    const char* stop = end;
    if (size_t(end - p) > bytes) {
      const void* nl = std::memchr(p + bytes, '\n', size_t(end - p) - bytes);
      stop = nl ? static_cast<const char*>(nl) + 1 : end;
    }
    chunks.emplace_back(p, size_t(stop - p));
    p = stop;
  }
  return chunks;
}

// Calls line(begin, end) for each line of `chunk`, without its '\n'.
template <class F>
void for_each_line(std::string_view chunk, F&& line) {
  const char* p = chunk.data();
  const char* const end = chunk.data() + chunk.size();
  while (p != end) {
    const void* nl = std::memchr(p, '\n', size_t(end - p));
    const char* stop = nl ? static_cast<const char*>(nl) : end;
    line(p, stop);
    p = stop == end ? end : stop + 1;
  }
}

// The `part` vectors of `chunks` one after the other into `out` (resized to their total),
// copied in parallel; each emptied after its copy.
template <class Chunk, class T>
void concatenate(std::vector<Chunk>& chunks, std::vector<T> Chunk::*part, std::vector<T>& out) {
  std::vector<size_t> offsets(chunks.size() + 1, 0);
  for (size_t i = 0; i < chunks.size(); ++i) offsets[i + 1] = offsets[i] + (chunks[i].*part).size();
  out.resize(offsets.back());
  tbb::parallel_for(size_t{0}, chunks.size(), [&](size_t i) {
    std::copy((chunks[i].*part).begin(), (chunks[i].*part).end(), out.begin() + long(offsets[i]));
    chunks[i].*part = {};
  });
}

}  // namespace topovox::io::detail
