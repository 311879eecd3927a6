// The remote side of the CLI in a build without the service (TOPOVOX_BUILD_SERVICE=OFF): every
// --server use and `topovox health` is refused with one clear message.
#include "remote.h"
#include "topovox/status.h"

namespace topovox::remote {

namespace {

[[noreturn]] void unavailable(const char* what) {
  throw Error(StatusCode::kInvalidArgument,
              std::string(what) +
                  ": this topovox was built without the service (TOPOVOX_BUILD_SERVICE=OFF)");
}

}  // namespace

int run_voxelize(const cli::VoxelizeArgs&) {
  unavailable("voxelize --server");
}

raster2d::RasterResult rasterize(const std::string&, const cli::TlsArgs&,
                                 const raster2d::RasterInput&, const raster2d::RasterOptions&,
                                 double) {
  unavailable("rasterize --server");
}

int run_health(const std::vector<std::string>&) {
  unavailable("health");
}

}  // namespace topovox::remote
