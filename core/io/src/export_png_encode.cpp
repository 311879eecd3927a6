// PNG encoding with zlib (see export_png_encode.h): signature, IHDR, the zlib stream as IDAT
// chunks (header, one chunk per band, the Adler-32 of all rows), IEND; each chunk with its CRC-32.
// A band's deflate stream ends with a sync flush (an empty stored block on a byte boundary) and the
// last band's with the final block, so that the bands concatenate into one valid stream; each band
// starts with an empty window, which costs a little compression at band starts.
#include "export_png_encode.h"

#include "export_png_buffer.h"

#include <tbb/parallel_for.h>
#include <zlib.h>

#include <algorithm>
#include <string>
#include <vector>

namespace topovox::io::detail {

namespace {

constexpr size_t kBandBytes = 128 << 10;  // uncompressed row bytes per band, about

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

// Owns a raw deflate stream, so that a throw on the way frees zlib's state.
class Deflater {
 public:
  Deflater(const std::string& path, int level) {
    const int rc = deflateInit2(&z_, level, Z_DEFLATED, -15, 8, Z_DEFAULT_STRATEGY);
    if (rc == Z_MEM_ERROR)
      throw Error(StatusCode::kResourceExhausted, path + ": out of memory for png compression");
    if (rc != Z_OK)
      throw Error(StatusCode::kInternal,
                  path + ": zlib deflateInit failed (" + std::to_string(rc) + ")");
  }
  ~Deflater() { deflateEnd(&z_); }
  Deflater(const Deflater&) = delete;
  Deflater& operator=(const Deflater&) = delete;

  // Compresses `size` bytes onto out[0, used), growing `out`, ending the stream (Z_FINISH), on a
  // byte boundary (Z_SYNC_FLUSH) or not at all (Z_NO_FLUSH).
  void feed(const uint8_t* data, size_t size, int flush, BufferOf<uint8_t>& out, size_t& used,
            const std::string& path) {
    z_.next_in = const_cast<Bytef*>(data);
    z_.avail_in = uInt(size);
    for (;;) {
      if (out.size() - used < 64) out.resize(2 * out.size() + 4096);
      z_.next_out = out.data() + used;
      z_.avail_out = uInt(out.size() - used);
      const int rc = deflate(&z_, flush);
      used = out.size() - z_.avail_out;
      if (rc != Z_OK && rc != Z_BUF_ERROR && rc != Z_STREAM_END)
        throw Error(StatusCode::kInternal,
                    path + ": zlib deflate failed (" + std::to_string(rc) + ")");
      // Done when the input is in and, for a flush, the output had room to spare.
      if (z_.avail_in == 0 && (flush == Z_NO_FLUSH || z_.avail_out > 0)) return;
    }
  }

 private:
  z_stream z_{};
};

struct Band {
  int y_begin = 0, y_end = 0;
  BufferOf<uint8_t> deflated;  // the first deflated_size bytes
  size_t deflated_size = 0;
  uLong adler = 1;  // of the band's filtered rows
};

}  // namespace

void write_rgb_png(FileSink& out, int width, int height, const RgbRows& rows,
                   int compression_level) {
  const size_t row_bytes = size_t(width) * 3;
  const int band_rows = int(std::max<size_t>(1, kBandBytes / (row_bytes + 1)));
  std::vector<Band> bands(size_t((height + band_rows - 1) / band_rows));
  tbb::parallel_for(size_t(0), bands.size(), [&](size_t n) {
    Band& band = bands[n];
    band.y_begin = int(n) * band_rows;
    band.y_end = std::min(height, band.y_begin + band_rows);
    BufferOf<uint8_t> rgb(row_bytes * size_t(band.y_end - band.y_begin));
    rows(band.y_begin, band.y_end, rgb.data());
    Deflater deflater(out.path(), compression_level);
    band.deflated.resize(rgb.size() / 4 + 1024);
    static constexpr uint8_t kNoFilter = 0;
    for (int y = band.y_begin; y < band.y_end; ++y) {
      const uint8_t* row = rgb.data() + size_t(y - band.y_begin) * row_bytes;
      band.adler = adler32(band.adler, &kNoFilter, 1);
      band.adler = adler32(band.adler, row, uInt(row_bytes));
      deflater.feed(&kNoFilter, 1, Z_NO_FLUSH, band.deflated, band.deflated_size, out.path());
      deflater.feed(row, row_bytes, Z_NO_FLUSH, band.deflated, band.deflated_size, out.path());
    }
    deflater.feed(nullptr, 0, n + 1 == bands.size() ? Z_FINISH : Z_SYNC_FLUSH, band.deflated,
                  band.deflated_size, out.path());
  });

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
  // zlib header: deflate with a 32 KiB window, no dictionary, the check bits making it a multiple
  // of 31.
  static constexpr uint8_t kZlibHeader[2] = {0x78, 0x01};
  writer.chunk("IDAT", kZlibHeader, sizeof kZlibHeader);
  uLong adler = 1;
  for (const Band& band : bands) {
    writer.chunk("IDAT", band.deflated.data(), band.deflated_size);
    adler = adler32_combine(adler, band.adler,
                            z_off_t(size_t(band.y_end - band.y_begin) * (row_bytes + 1)));
  }
  uint8_t trailer[4];
  put_be32(trailer, uint32_t(adler));
  writer.chunk("IDAT", trailer, sizeof trailer);
  writer.chunk("IEND", nullptr, 0);
}

}  // namespace topovox::io::detail
