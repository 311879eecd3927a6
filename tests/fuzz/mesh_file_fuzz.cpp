// Fuzz target of the mesh readers through io::load_mesh: the input is the file, written with the
// extension the reader dispatches on (TOPOVOX_FUZZ_EXTENSION: ".off", ".obj", ".ply", ".stl";
// one executable each). A mesh that loads must be valid, as load_mesh promises.
#include <cstdint>

#include "fuzz_support.h"
#include "topovox/io/mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static topovox::fuzz::ScratchFile file(TOPOVOX_FUZZ_EXTENSION);
  topovox::fuzz::run_expecting_errors_only([&] {
    const topovox::Mesh mesh = topovox::io::load_mesh(file.write(data, size));
    if (const topovox::Status s = topovox::validate(mesh); !s.ok())
      topovox::fuzz::finding("load_mesh returned an invalid mesh: " + s.message());
  });
  return 0;
}
