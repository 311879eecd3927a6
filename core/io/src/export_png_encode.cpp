// PNG encoding with zlib (see export_png_encode.h): signature, IHDR, the deflated rows as IDAT
// chunks of at most one output block, IEND; each chunk with its CRC-32.
#include "export_png_encode.h"

#include <zlib.h>

#include <algorithm>
#include <string>
#include <vector>

namespace topovox::io::detail {

namespace {

constexpr size_t kBlockBytes = 256 << 10;  // deflate output per IDAT chunk

void put_be32(uint8_t* p, uint32_t v) {
  p[0] = uint8_t(v >> 24);
  p[1] = uint8_t(v >> 16);
  p[2] = uint8_t(v >> 8);
  p[3] = uint8_t(v);
}

class ChunkWriter {
 public:
  explicit ChunkWriter(FileSink& out) : out_(out) {}
  void raw(const void* data, size_t size) {
    out_.write_at(data, size, offset_);
    offset_ += size;
  }
  // One chunk: length, type, data, CRC-32 of type and data.
  void chunk(const char (&type)[5], const uint8_t* data, size_t size) {
    uint8_t head[8];
    put_be32(head, uint32_t(size));
    std::copy(type, type + 4, head + 4);
    uLong crc = crc32(0, head + 4, 4);
    if (size) crc = crc32(crc, data, uInt(size));
    uint8_t tail[4];
    put_be32(tail, uint32_t(crc));
    raw(head, sizeof head);
    if (size) raw(data, size);
    raw(tail, sizeof tail);
  }

 private:
  FileSink& out_;
  uint64_t offset_ = 0;
};

// Owns a deflate stream, so that a throw on the way frees zlib's state.
class Deflater {
 public:
  Deflater(const std::string& path, int level) {
    const int rc = deflateInit(&z_, level);
    if (rc == Z_MEM_ERROR)
      throw Error(StatusCode::kResourceExhausted, path + ": out of memory for png compression");
    if (rc != Z_OK)
      throw Error(StatusCode::kInternal,
                  path + ": zlib deflateInit failed (" + std::to_string(rc) + ")");
  }
  ~Deflater() { deflateEnd(&z_); }
  Deflater(const Deflater&) = delete;
  Deflater& operator=(const Deflater&) = delete;
  z_stream& stream() { return z_; }

 private:
  z_stream z_{};
};

}  // namespace

void write_rgb_png(FileSink& out, int width, int height, const uint8_t* rgb,
                   int compression_level) {
  ChunkWriter writer(out);
  static constexpr uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  writer.raw(kSignature, sizeof kSignature);
  uint8_t header[13];
  put_be32(header, uint32_t(width));
  put_be32(header + 4, uint32_t(height));
  header[8] = 8;   // bits per channel
  header[9] = 2;   // colour type: RGB
  header[10] = 0;  // deflate
  header[11] = 0;  // adaptive filtering, each row's filter byte says which (here: none)
  header[12] = 0;  // no interlace
  writer.chunk("IHDR", header, sizeof header);

  Deflater deflater(out.path(), compression_level);
  z_stream& z = deflater.stream();
  std::vector<uint8_t> block(kBlockBytes);
  z.next_out = block.data();
  z.avail_out = uInt(block.size());
  const auto flush_block = [&] {
    writer.chunk("IDAT", block.data(), block.size() - z.avail_out);
    z.next_out = block.data();
    z.avail_out = uInt(block.size());
  };
  // Feeds `size` bytes (or finishes the stream), emitting every full block as a chunk.
  const auto feed = [&](const uint8_t* data, size_t size, int flush) {
    z.next_in = const_cast<Bytef*>(data);
    z.avail_in = uInt(size);
    for (;;) {
      const int rc = deflate(&z, flush);
      if (rc == Z_STREAM_END) return;
      if (rc != Z_OK && rc != Z_BUF_ERROR)
        throw Error(StatusCode::kInternal,
                    out.path() + ": zlib deflate failed (" + std::to_string(rc) + ")");
      if (z.avail_out == 0) {
        flush_block();
        continue;
      }
      if (z.avail_in == 0 && flush == Z_NO_FLUSH) return;
    }
  };
  static constexpr uint8_t kNoFilter = 0;
  const size_t row_bytes = size_t(width) * 3;
  for (int y = 0; y < height; ++y) {
    feed(&kNoFilter, 1, Z_NO_FLUSH);
    feed(rgb + size_t(y) * row_bytes, row_bytes, Z_NO_FLUSH);
  }
  feed(nullptr, 0, Z_FINISH);
  if (z.avail_out < block.size()) flush_block();
  writer.chunk("IEND", nullptr, 0);
}

}  // namespace topovox::io::detail
