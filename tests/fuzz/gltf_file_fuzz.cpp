// Fuzz target of our own glTF reader (io::detail::read_gltf) on the input as a .glb: the JSON
// chunk, the BIN chunk and every count, offset and stride they hold are untrusted. Assimp, the
// fallback for what the reader declines, is not fuzzed here (a declined file just returns). A
// mesh the reader accepts must pass validate(), unless it has no triangles or a position is not
// finite (the reader leaves both to load_mesh, which refuses them naming the file).
#include <cmath>
#include <cstdint>
#include <string>

#include "fuzz_support.h"
#include "gltf_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static topovox::fuzz::ScratchFile file(".glb");
  topovox::fuzz::run_expecting_errors_only([&] {
    topovox::io::MeshImport out;
    std::string declined;
    if (!topovox::io::detail::read_gltf(file.write(data, size), true, nullptr, out, &declined))
      return;
    if (out.mesh.triangles.empty() && out.mesh.quads.empty()) return;
    const topovox::Status s = topovox::validate(out.mesh);
    bool finite = true;
    for (float p : out.mesh.positions) finite = finite && std::isfinite(p);
    if (!s.ok() && finite)
      topovox::fuzz::finding("read_gltf returned an invalid mesh: " + s.message());
    if (!out.mesh.face_materials.empty())
      for (uint32_t m : out.mesh.face_materials)
        if (m >= out.materials.size())
          topovox::fuzz::finding("read_gltf gave a face material beyond its materials");
  });
  return 0;
}
