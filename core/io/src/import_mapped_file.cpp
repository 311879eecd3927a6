// MappedFile (import_mapped_file.h): mmap of the whole file, read ahead as it is parsed in order.
#include "import_mapped_file.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "topovox/status.h"

namespace topovox::io::detail {

MappedFile::MappedFile(const std::string& path) {
  // O_NONBLOCK: a FIFO named by an untrusted file (a glTF buffer's uri) must not block the open;
  // it is then refused as not a regular file.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY);
  if (fd < 0) throw Error(StatusCode::kInvalidArgument, path + ": cannot open for reading");
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw Error(StatusCode::kInvalidArgument, path + ": not a regular file");
  }
  size_ = size_t(st.st_size);
  if (size_ > 0) {
    void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
    if (p == MAP_FAILED) {
      ::close(fd);
      throw Error(StatusCode::kInvalidArgument, path + ": cannot be mapped into memory");
    }
    data_ = static_cast<const char*>(p);
  }
  ::close(fd);
}

MappedFile::~MappedFile() {
  if (data_) ::munmap(const_cast<char*>(data_), size_);
}

}  // namespace topovox::io::detail
