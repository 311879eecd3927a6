// Loads the .png writer from the libtopovox_png module on first use (see export_png.cpp for why
// it is a module). Search order: $TOPOVOX_MODULE_DIR, the build tree's module, the executable's
// directory, and ../lib/topovox next to the executable (the installed layout).
#include <dlfcn.h>
#include <unistd.h>

#include <climits>
#include <mutex>
#include <string>
#include <vector>

#include "export_formats.h"

namespace topovox::io::detail {

namespace {

using PngWriter = void (*)(const std::string&, const std::string&, const VoxelSet&,
                           const PngOptions&);

constexpr const char* kModuleName = "libtopovox_png.so";

std::string executable_dir() {
  char buf[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return ".";
  std::string path(buf, size_t(n));
  const size_t slash = path.rfind('/');
  return slash == std::string::npos ? "." : path.substr(0, slash);
}

PngWriter load_png_writer(std::string& error) {
  std::vector<std::string> candidates;
  if (const char* dir = std::getenv("TOPOVOX_MODULE_DIR"))
    candidates.push_back(std::string(dir) + "/" + kModuleName);
#ifdef TOPOVOX_PNG_MODULE_BUILD_PATH
  candidates.push_back(TOPOVOX_PNG_MODULE_BUILD_PATH);
#endif
  const std::string exe = executable_dir();
  candidates.push_back(exe + "/" + kModuleName);
  candidates.push_back(exe + "/../lib/topovox/" + kModuleName);
  for (const std::string& c : candidates) {
    if (access(c.c_str(), R_OK) != 0) continue;
    void* handle = dlopen(c.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      error += " " + c + " (" + dlerror() + ")";
      continue;
    }
    if (void* sym = dlsym(handle, "topovox_png_write")) return reinterpret_cast<PngWriter>(sym);
    error += " " + c + " (no topovox_png_write)";
  }
  if (error.empty())
    for (const std::string& c : candidates) error += " " + c;
  return nullptr;
}

}  // namespace

void write_png(const std::string& file_path, const std::string& display_path,
               const VoxelSet& voxels, const PngOptions& options) {
  static std::once_flag once;
  static PngWriter writer = nullptr;
  static std::string error;
  std::call_once(once, [] { writer = load_png_writer(error); });
  if (!writer)
    throw Error(StatusCode::kInternal, display_path + ": .png output needs the module " +
                                           kModuleName +
                                           ", which could not be loaded; tried:" + error);
  writer(file_path, display_path, voxels, options);
}

}  // namespace topovox::io::detail
