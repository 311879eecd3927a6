// A mesh file mapped read-only into memory (the OBJ reader's input): no zero-filled buffer and no
// copy through the kernel's read path; the pages are shared with the page cache.
#pragma once

#include <string>
#include <string_view>

namespace topovox::io::detail {

class MappedFile {
 public:
  // Throws Error(kInvalidArgument) naming `path` if it cannot be opened or mapped.
  explicit MappedFile(const std::string& path);
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  std::string_view text() const { return {data_, size_}; }

 private:
  const char* data_ = nullptr;
  size_t size_ = 0;
};

}  // namespace topovox::io::detail
