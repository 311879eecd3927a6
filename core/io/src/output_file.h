// How every topovox output file is written: into a unique temporary beside the destination, every
// write and the close checked, synced to disk if asked, then renamed over the destination (see
// output.h).
#pragma once

#include <cstdint>
#include <exception>
#include <string>
#include <string_view>
#include <vector>

#include "topovox/io/output.h"
#include "topovox/status.h"

namespace topovox::io::detail {

// Where the writers' bytes go. Abstract so that the writer modules (libtopovox_png.so,
// libtopovox_image.so), which do not link topovox_io, can call it through the
// vtable. Every method throws Error naming the destination on failure.
class FileSink {
 public:
  virtual ~FileSink() = default;
  virtual void write_at(const void* data, size_t size, uint64_t offset) = 0;
  // Reads back bytes already written (libtiff may); returns how many were there.
  virtual size_t read_at(void* data, size_t size, uint64_t offset) = 0;
  virtual uint64_t size() const = 0;  // one past the last byte written
  virtual const std::string& path() const = 0;
};

// A FileSink behind a library that reports failures its own way (a stream state, a short count)
// or not at all: calls never throw, the first error is kept, and rethrow_if_failed() raises it
// once the library has returned, whatever the library made of the failure.
class SinkCursor {
 public:
  explicit SinkCursor(FileSink& sink) : sink_(sink) {}

  bool write(const void* data, size_t size) noexcept {
    if (error_) return false;
    try {
      sink_.write_at(data, size, position_);
      position_ += size;
      return true;
    } catch (...) {
      error_ = std::current_exception();
      return false;
    }
  }
  size_t read(void* data, size_t size) noexcept {
    if (error_) return 0;
    try {
      const size_t n = sink_.read_at(data, size, position_);
      position_ += n;
      return n;
    } catch (...) {
      error_ = std::current_exception();
      return 0;
    }
  }
  void seek(uint64_t position) { position_ = position; }
  uint64_t position() const { return position_; }
  uint64_t size() const { return sink_.size(); }
  void rethrow_if_failed() const {
    if (error_) std::rethrow_exception(error_);
  }

 private:
  FileSink& sink_;
  uint64_t position_ = 0;
  std::exception_ptr error_;
};

// One output being written. The constructor creates ".NAME.topovox-XXXXXX.tmp" in the
// destination's directory (O_EXCL | O_NOFOLLOW: never an existing file, never through a link;
// mode 0666 less the umask, as a plain create). close() flushes, fsyncs (OutputOptions::sync),
// closes and renames it
// over the destination; if close() is not reached (an error, an exception) the destructor
// removes the temporary and the destination is untouched. A destination that exists and is not a
// regular file (a device, a FIFO), or one in /dev or /proc (/dev/stdout, /proc/self/fd/N), is
// written directly, without a temporary (it cannot be replaced by a rename).
// Errors: kInvalidArgument for a path that cannot be written (missing or unwritable directory, a
// directory as the destination), kResourceExhausted for a full disk, an exhausted quota or the
// file size limit (ENOSPC, EDQUOT, EFBIG), kInternal for any other I/O failure. Not thread-safe;
// distinct objects are independent, also for the same destination (the last close() wins, and
// the file is always one whole output).
class OutputFile final : public FileSink {
 public:
  explicit OutputFile(const std::string& path, const OutputOptions& options = {});
  ~OutputFile() override;
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  // Appends through a large buffer.
  void write(const void* data, size_t size);
  void write(std::string_view text) { write(text.data(), text.size()); }
  // Room for at least `size` bytes (size <= kBufferSize) at the end of the buffer; commit() says
  // how many were used. Lets formatters (std::to_chars) write in place without copies.
  char* reserve(size_t size);
  void commit(size_t used) { used_ += used; }
  // Flushes, syncs to disk if asked, closes and moves the file into place; throws on any failure,
  // and then the destination is untouched.
  void close();

  void write_at(const void* data, size_t size, uint64_t offset) override;
  size_t read_at(void* data, size_t size, uint64_t offset) override;
  uint64_t size() const override { return end_ + used_; }
  const std::string& path() const override { return path_; }

  static constexpr size_t kBufferSize = size_t{1} << 20;
  // How many files this process has fsync()ed (OutputOptions::sync): what the tests observe.
  static uint64_t syncs();

 private:
  void flush();
  void write_fully(const void* data, size_t size, uint64_t offset);
  [[noreturn]] void fail(const std::string& what, int err) const;

  std::string path_, temporary_;
  OutputOptions options_;
  int fd_ = -1;
  std::vector<char> buffer_;
  size_t used_ = 0;   // bytes in buffer_, to be written at end_
  uint64_t end_ = 0;  // bytes written to the file so far
};

}  // namespace topovox::io::detail
