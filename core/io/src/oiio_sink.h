// OpenImageIO writing into a FileSink (output_file.h), for the OpenImageIO modules: an IOProxy
// over the sink, so every byte goes through our checked writes, not through OpenImageIO's own
// files (whose failed writes its PNG writer does not report).
#pragma once

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <memory>
#include <string>

#include "output_file.h"

namespace topovox::io::detail {

class SinkProxy final : public OIIO::Filesystem::IOProxy {
 public:
  explicit SinkProxy(FileSink& sink) : IOProxy(sink.path(), Write), cursor_(sink) {}
  const char* proxytype() const override { return "topovox"; }
  int64_t tell() override { return int64_t(cursor_.position()); }
  bool seek(int64_t offset) override {
    if (offset < 0) return false;
    cursor_.seek(uint64_t(offset));
    return true;
  }
  size_t write(const void* data, size_t size) override {
    return cursor_.write(data, size) ? size : 0;
  }
  size_t read(void* data, size_t size) override { return cursor_.read(data, size); }
  size_t pwrite(const void* data, size_t size, int64_t offset) override {
    const uint64_t here = cursor_.position();
    if (!seek(offset)) return 0;
    const size_t n = write(data, size);
    cursor_.seek(here);
    return n;
  }
  size_t pread(void* data, size_t size, int64_t offset) override {
    const uint64_t here = cursor_.position();
    if (!seek(offset)) return 0;
    const size_t n = read(data, size);
    cursor_.seek(here);
    return n;
  }
  size_t size() const override { return size_t(cursor_.size()); }
  const SinkCursor& cursor() const { return cursor_; }

 private:
  SinkCursor cursor_;
};

// Writes `pixels` (of `pixel_type`, laid out as `spec` says) into `sink` in the image format of
// sink.path()'s extension. Throws Error naming the path: the sink's own error for a failed write,
// else kInternal with OpenImageIO's message.
inline void write_oiio_image(FileSink& sink, const OIIO::ImageSpec& spec, OIIO::TypeDesc pixel_type,
                             const void* pixels) {
  // create() only picks the format by the name's extension; nothing is opened by name.
  std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create(sink.path());
  if (!out)
    throw Error(StatusCode::kInternal,
                sink.path() + ": OpenImageIO has no writer for it: " + OIIO::geterror());
  SinkProxy proxy(sink);
  if (!out->set_ioproxy(&proxy))
    throw Error(StatusCode::kInternal, sink.path() + ": OpenImageIO's " +
                                           std::string(out->format_name()) +
                                           " writer cannot write through an IOProxy");
  const bool ok =
      out->open(sink.path(), spec) && out->write_image(pixel_type, pixels) && out->close();
  proxy.cursor().rethrow_if_failed();
  if (!ok) throw Error(StatusCode::kInternal, sink.path() + ": " + out->geterror());
}

}  // namespace topovox::io::detail
