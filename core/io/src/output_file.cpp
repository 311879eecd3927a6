// OutputFile (output_file.h): the unique temporary, checked writes, fsync if asked and rename of
// every topovox output; write_file and check_output_path (topovox/io/output.h) on top of it.
#include "output_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>

#include "topovox/io/output.h"

namespace topovox::io {

namespace detail {

namespace {

// Longest part of the destination's name kept in its temporary's name: with the 21 added
// characters it stays under NAME_MAX (255).
constexpr size_t kMaxNameInTemporary = 200;
constexpr int kCreateAttempts = 64;

std::atomic<uint64_t> files_synced{0};

std::string directory_of(const std::string& path) {
  const std::string dir = std::filesystem::path(path).parent_path().string();
  return dir.empty() ? "." : dir;
}

// Six random characters of [0-9A-Za-z]: 62^6 names, so a clash (retried) is rare even with many
// concurrent writers, and a planted file cannot predict the name.
std::string random_suffix() {
  static constexpr char kChars[] = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz";
  thread_local std::mt19937_64 random{(uint64_t(std::random_device{}()) << 32) ^
                                      uint64_t(std::random_device{}())};
  std::string s(6, '0');
  for (char& c : s) c = kChars[random() % (sizeof kChars - 1)];
  return s;
}

std::string temporary_name(const std::string& path, const std::string& suffix) {
  const std::string name = std::filesystem::path(path).filename().string();
  const std::string dir = std::filesystem::path(path).parent_path().string();
  std::string temporary = "." + name.substr(0, kMaxNameInTemporary) + ".topovox-" + suffix + ".tmp";
  return dir.empty() ? temporary : dir + "/" + temporary;
}

// A destination that a rename cannot replace: an existing device, FIFO or socket, or a name in
// /dev or /proc (/dev/stdout and /proc/self/fd/N are links to whatever the descriptor is).
bool written_directly(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) return true;
  char real[PATH_MAX];
  if (!::realpath(directory_of(path).c_str(), real)) return false;
  const std::string_view dir(real);
  return dir == "/dev" || dir == "/proc" || dir.starts_with("/proc/");
}

// The reasons a path cannot be written at all: the user's to fix by naming another one.
bool is_bad_path(int err) {
  switch (err) {
    case EACCES:
    case EPERM:
    case EROFS:
    case ENOENT:
    case ENOTDIR:
    case EISDIR:
    case ENAMETOOLONG:
    case ELOOP:
    case ENXIO:
    case ETXTBSY:
    case EEXIST:
      return true;
    default:
      return false;
  }
}

// The error for an operation on `path` that failed with `err` (an errno value): its status code
// as OutputFile documents, and a message naming the path and what to do.
Error output_error(const std::string& path, const std::string& what, int err) {
  std::string message = path + ": " + what + ": " + std::strerror(err);
  if (err == ENOSPC || err == EDQUOT || err == EFBIG) {
    message += err == EFBIG ? " (over the file size limit)" : " (the disk or the quota is full)";
    return Error(StatusCode::kResourceExhausted, message);
  }
  return Error(is_bad_path(err) ? StatusCode::kInvalidArgument : StatusCode::kInternal, message);
}

}  // namespace

OutputFile::OutputFile(const std::string& path, const OutputOptions& options)
    : path_(path), options_(options) {
  if (std::filesystem::path(path).filename().empty())
    throw Error(StatusCode::kInvalidArgument, path + ": names a directory, not a file");
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
    throw Error(StatusCode::kInvalidArgument, path + ": is a directory");
  if (written_directly(path)) {
    fd_ = ::open(path.c_str(), O_WRONLY | O_TRUNC | O_CLOEXEC | O_NOCTTY);
    if (fd_ < 0) fail("cannot open for writing", errno);
  } else {
    for (int attempt = 0; fd_ < 0; ++attempt) {
      temporary_ = temporary_name(path, random_suffix());
      // O_EXCL with O_CREAT never opens an existing file and never follows a link at the name.
      fd_ = ::open(temporary_.c_str(), O_RDWR | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
      if (fd_ >= 0) break;
      const int err = errno;
      if (err != EEXIST || attempt + 1 == kCreateAttempts) {
        temporary_.clear();
        fail("cannot create a file in " + directory_of(path), err);
      }
    }
  }
  buffer_.resize(kBufferSize);
}

OutputFile::~OutputFile() {
  if (fd_ >= 0) ::close(fd_);
  if (!temporary_.empty()) ::unlink(temporary_.c_str());
}

void OutputFile::fail(const std::string& what, int err) const {
  Error e = output_error(path_, what, err);
  if (!temporary_.empty() && e.code() != StatusCode::kInvalidArgument)
    throw Error(e.code(), e.what() + std::string("; ") + path_ + " was not changed");
  throw e;
}

uint64_t OutputFile::syncs() {
  return files_synced.load(std::memory_order_relaxed);
}

void OutputFile::write_fully(const void* data, size_t size, uint64_t offset) {
  const char* p = static_cast<const char*>(data);
  // A temporary is written with pwrite (libraries seek in it); a device or a pipe in order.
  const bool sequential = temporary_.empty() && offset == end_;
  while (size > 0) {
    const ssize_t n = sequential ? ::write(fd_, p, size) : ::pwrite(fd_, p, size, off_t(offset));
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("cannot write", errno);
    }
    if (n == 0) fail("cannot write", EIO);
    p += n;
    size -= size_t(n);
    offset += uint64_t(n);
  }
  end_ = std::max(end_, offset);
}

void OutputFile::flush() {
  if (used_ == 0) return;
  const size_t n = used_;
  used_ = 0;  // a failed write is not retried by the destructor's close
  write_fully(buffer_.data(), n, end_);
}

void OutputFile::write(const void* data, size_t size) {
  const char* bytes = static_cast<const char*>(data);
  if (used_ + size <= kBufferSize) {
    std::memcpy(buffer_.data() + used_, bytes, size);
    used_ += size;
    return;
  }
  flush();
  if (size >= kBufferSize) {  // large blocks go straight to the file
    write_fully(bytes, size, end_);
    return;
  }
  std::memcpy(buffer_.data(), bytes, size);
  used_ = size;
}

char* OutputFile::reserve(size_t size) {
  if (used_ + size > kBufferSize) flush();
  return buffer_.data() + used_;
}

void OutputFile::write_at(const void* data, size_t size, uint64_t offset) {
  if (offset == end_ + used_) return write(data, size);
  flush();
  write_fully(data, size, offset);
}

size_t OutputFile::read_at(void* data, size_t size, uint64_t offset) {
  flush();
  size_t got = 0;
  while (got < size) {
    const ssize_t n = ::pread(fd_, static_cast<char*>(data) + got, size - got, off_t(offset + got));
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("cannot read back", errno);
    }
    if (n == 0) break;
    got += size_t(n);
  }
  return got;
}

void OutputFile::close() {
  flush();
  // fsync before the rename: after a power loss the destination is the old file or the whole new
  // one. Asked for (output.h): a run would otherwise wait for the disk longer than it writes.
  if (options_.sync && !temporary_.empty()) {
    if (::fsync(fd_) != 0) fail("cannot write", errno);
    files_synced.fetch_add(1, std::memory_order_relaxed);
  }
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) fail("cannot write", errno);
  if (temporary_.empty()) return;
  if (::rename(temporary_.c_str(), path_.c_str()) != 0)
    fail("cannot move " + temporary_ + " into place", errno);
  temporary_.clear();
}

}  // namespace detail

Status check_output_path(const std::string& path) {
  const auto bad = [&](const std::string& what) {
    return Status(StatusCode::kInvalidArgument, path + ": " + what);
  };
  if (std::filesystem::path(path).filename().empty()) return bad("names a directory, not a file");
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) return bad("is a directory");
    if (!S_ISREG(st.st_mode)) {
      if (::access(path.c_str(), W_OK) != 0)
        return bad(std::string("cannot write: ") + std::strerror(errno));
      return Status::Ok();
    }
  }
  const std::string dir = detail::directory_of(path);
  if (::stat(dir.c_str(), &st) != 0)
    return bad("cannot write in " + dir + ": " + std::strerror(errno));
  if (!S_ISDIR(st.st_mode)) return bad(dir + " is not a directory");
  if (::access(dir.c_str(), W_OK | X_OK) != 0)
    return bad("cannot write in " + dir + ": " + std::strerror(errno));
  return Status::Ok();
}

void write_file(const std::string& path, std::string_view contents, const OutputOptions& options) {
  detail::OutputFile out(path, options);
  out.write(contents);
  out.close();
}

}  // namespace topovox::io
