// The Rasterize messages of topovox.v1: the request gate (the server's side), paths to a request
// and the one reader of a Rasterize response stream (the clients' side). No gRPC calls.
#pragma once

#include <cstddef>
#include <cstdint>

#include "topovox/raster2d.h"
#include "topovox/status.h"
#include "topovox/v1/voxelizer.pb.h"

namespace topovox::wire {

struct RasterLimits {
  uint64_t max_pixels = raster2d::kDefaultMaxRasterPixels;  // width * height
  uint64_t max_segments = uint64_t{1} << 26;                // over all paths
  int threads = 0;
  uint64_t memory_budget = raster2d::RasterOptions{}.memory_budget;  // the rasterizer's, bytes
};

struct RasterJob {
  raster2d::RasterInput input;
  raster2d::RasterOptions options;
  uint32_t max_chunk_bytes = 0;  // 0: the server's default
};

// The gate for Rasterize requests: size and segment counts against `limits` first
// (kResourceExhausted, before anything is copied), then every array length, enum value and
// number of the packed paths (kInvalidArgument naming the field, "paths[1].points[6] is not
// finite"), then raster2d::validate. Thread-safe.
Status raster_from_proto(const v1::RasterizeRequest& request, const RasterLimits& limits,
                         RasterJob* out);

// Paths in packed form (each contour's segments must be chained, as validate requires), with
// the image size; target and options are left for the caller.
v1::RasterizeRequest raster_to_proto(const raster2d::RasterInput& input);

// Pixels per PixelChunk for a payload bound: 10 bytes per pixel (two varints of at most 5
// bytes), 15 with the path index; at least 1.
size_t pixels_per_chunk(size_t max_chunk_bytes, bool path_index);

// Decodes the Rasterize stream answering `request` message by message and checks it: one header
// first, of the request's size and path-index choice; chunks of x, y pairs inside the image (and
// one path index per pixel, below the request's path count, when asked for); a summary last
// whose pixel count is that of the pixels received. The messages may be untrusted. One reader
// per stream; not thread-safe.
class RasterizeStreamReader {
 public:
  explicit RasterizeStreamReader(const v1::RasterizeRequest& request);

  // The next message. Returns the stream's first violation (kInvalidArgument, a phrase such as
  // "a pixel outside the image") and from then on returns it again without decoding anything.
  Status add(const v1::RasterizeResponse& message);
  // For a call that ended OK: the first violation, or a stream that ended without a summary.
  Status finish();

  const Status& error() const { return error_; }
  const v1::RasterizeHeader& header() const { return header_; }
  const v1::RasterizeSummary& summary() const { return summary_; }
  // Pixels and path indices so far; stats from the summary (segments, crossings, engine time).
  const raster2d::RasterResult& result() const { return result_; }
  raster2d::RasterResult take_result() { return std::move(result_); }
  uint64_t chunks() const { return chunks_; }
  size_t largest_chunk_pixels() const { return largest_chunk_pixels_; }

 private:
  Status fail(const std::string& what);
  Status add_chunk(const v1::PixelChunk& chunk);

  bool path_index_ = false;
  size_t paths_ = 0;
  Status error_;
  bool got_header_ = false, got_summary_ = false;
  v1::RasterizeHeader header_;
  v1::RasterizeSummary summary_;
  raster2d::RasterResult result_;
  uint64_t chunks_ = 0;
  size_t largest_chunk_pixels_ = 0;
};

}  // namespace topovox::wire
