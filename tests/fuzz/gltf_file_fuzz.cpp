// Fuzz target of our own glTF reader (io::detail::read_gltf) on the input as a .glb: the JSON
// chunk, the BIN chunk and every count, offset and stride they hold are untrusted. Assimp, the
// fallback for what the reader declines, is not fuzzed here (a declined file just returns). A
// mesh the reader accepts must pass validate_for_report() (validate() with non-finite positions
// allowed; load_mesh refuses them), unless it has no triangles (load_mesh refuses that too,
// naming the file).
#include <cstdint>
#include <string>

#include "fuzz_support.h"
#include "gltf_reader.h"
#include "topovox/mesh_report.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static topovox::fuzz::ScratchFile file(".glb");
  topovox::fuzz::run_expecting_errors_only([&] {
    topovox::io::MeshImport out;
    std::string declined;
    if (!topovox::io::detail::read_gltf(file.write(data, size), true, nullptr, out, &declined))
      return;
    if (out.mesh.triangles.empty() && out.mesh.quads.empty()) return;
    if (const topovox::Status s = topovox::validate_for_report(out.mesh); !s.ok())
      topovox::fuzz::finding("read_gltf returned an invalid mesh: " + s.message());
    for (uint32_t m : out.mesh.face_materials)
      if (m >= out.materials.size())
        topovox::fuzz::finding("read_gltf gave a face material beyond its materials");
  });
  return 0;
}
