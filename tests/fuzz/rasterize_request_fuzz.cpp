// Fuzz target of the Rasterize call's path in the server: RasterizeRequest bytes through the wire
// gate (raster_from_proto) with small limits, then rasterize() with its result checked.
#include <cstdint>

#include "fuzz_support.h"
#include "topovox/wire/raster.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  topovox::v1::RasterizeRequest request;
  if (!request.ParseFromArray(data, int(size))) return 0;  // the server answers INVALID_ARGUMENT
  topovox::fuzz::run_expecting_errors_only([&] {
    topovox::wire::RasterLimits limits;
    limits.max_pixels = 256 * 256;
    limits.max_segments = 4096;
    limits.threads = 1;
    topovox::wire::RasterJob job;
    topovox::throw_if_error(topovox::wire::raster_from_proto(request, limits, &job));
    topovox::fuzz::rasterize_and_check(job.input, job.options);
  });
  return 0;
}
