// Fuzz target of the Rasterize call's path in the server: RasterizeRequest bytes through the
// bounded parse and the wire gate (raster_from_proto) with small limits, then rasterize() with its
// result checked.
#include <algorithm>
#include <cstdint>

#include "fuzz_support.h"
#include "topovox/wire/parse.h"
#include "topovox/wire/raster.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  topovox::fuzz::run_expecting_errors_only([&] {
    // As the server's Rasterize job: the bounded parse, then the gate with small limits.
    constexpr uint64_t kBudget = uint64_t{64} << 20;
    topovox::v1::RasterizeRequest request;
    uint64_t request_bytes = 0;
    topovox::throw_if_error(
        topovox::wire::parse_within_budget({reinterpret_cast<const char*>(data), size}, kBudget,
                                           "--memory-budget-mib", &request, &request_bytes));
    topovox::wire::RasterLimits limits;
    limits.max_pixels = 256 * 256;
    limits.max_segments = 4096;
    limits.threads = 1;
    limits.memory_budget = kBudget - std::min(kBudget, request_bytes);
    topovox::wire::RasterJob job;
    topovox::throw_if_error(topovox::wire::raster_from_proto(request, limits, &job));
    topovox::fuzz::rasterize_and_check(job.input, job.options);
  });
  return 0;
}
