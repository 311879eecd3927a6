// Writers (and the texture decoder) that live in modules loaded on first use. OpenImageIO drags in
// some 250 shared libraries (~0.2 s of symbol binding at every process start; Debian's brings
// OpenVDB's with it), so a run pays for them only when it writes an image or decodes a texture.
// Search order: $TOPOVOX_MODULE_DIR, the build tree, the executable's directory, and
// ../lib/topovox next to the executable (the installed layout).
#include <dlfcn.h>
#include <unistd.h>

#include <climits>
#include <mutex>
#include <string>
#include <vector>

#include "export_formats.h"
#include "image_module.h"
#include "texture_decode.h"

namespace topovox::io::detail {

namespace {

std::string executable_dir() {
  char buf[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return ".";
  std::string path(buf, size_t(n));
  const size_t slash = path.rfind('/');
  return slash == std::string::npos ? "." : path.substr(0, slash);
}

// dlopen()s module `name` (e.g. "libtopovox_png.so") and returns `symbol`, or nullptr with the
// places tried in `error`.
void* load_symbol(const std::string& name, const char* build_path, const char* symbol,
                  std::string& error) {
  std::vector<std::string> candidates;
  if (const char* dir = std::getenv("TOPOVOX_MODULE_DIR"))
    candidates.push_back(std::string(dir) + "/" + name);
  if (build_path) candidates.push_back(build_path);
  const std::string exe = executable_dir();
  candidates.push_back(exe + "/" + name);
  candidates.push_back(exe + "/../lib/topovox/" + name);
  for (const std::string& c : candidates) {
    if (access(c.c_str(), R_OK) != 0) {
      error += " " + c;
      continue;
    }
    void* handle = dlopen(c.c_str(), RTLD_LAZY | RTLD_LOCAL);
    if (!handle) {
      error += " " + c + " (" + dlerror() + ")";
      continue;
    }
    if (void* sym = dlsym(handle, symbol)) return sym;
    error += " " + c + " (no " + symbol + ")";
  }
  return nullptr;
}

// One module's entry point, loaded once (thread-safe).
template <typename Fn>
class ModuleFunction {
 public:
  ModuleFunction(const char* module, const char* build_path, const char* symbol)
      : module_(module), build_path_(build_path), symbol_(symbol) {}
  Fn get(const std::string& display_path) {
    std::call_once(once_, [this] {
      fn_ = reinterpret_cast<Fn>(load_symbol(module_, build_path_, symbol_, error_));
    });
    if (!fn_)
      throw Error(StatusCode::kInternal, display_path + ": this output needs the module " +
                                             module_ +
                                             ", which could not be loaded; tried:" + error_);
    return fn_;
  }

 private:
  std::string module_;
  const char* build_path_;
  const char* symbol_;
  std::once_flag once_;
  Fn fn_ = nullptr;
  std::string error_;
};

#ifndef TOPOVOX_PNG_MODULE_BUILD_PATH
#define TOPOVOX_PNG_MODULE_BUILD_PATH nullptr
#endif
#ifndef TOPOVOX_IMAGE_MODULE_BUILD_PATH
#define TOPOVOX_IMAGE_MODULE_BUILD_PATH nullptr
#endif

}  // namespace

void write_png(FileSink& out, const VoxelSet& voxels, const PngOptions& options) {
  using Fn = void (*)(FileSink&, const VoxelSet&, const PngOptions&);
  static ModuleFunction<Fn> fn("libtopovox_png.so", TOPOVOX_PNG_MODULE_BUILD_PATH,
                               "topovox_png_write");
  fn.get(out.path())(out, voxels, options);
}

void write_image(FileSink& out, const ImageBuffer& image) {
  using Fn = void (*)(FileSink&, const ImageBuffer&);
  static ModuleFunction<Fn> fn("libtopovox_image.so", TOPOVOX_IMAGE_MODULE_BUILD_PATH,
                               "topovox_image_write");
  fn.get(out.path())(out, image);
}

// A texture decode failure of any kind, the module's absence included, is the caller's warning.
bool decode_texture(const EncodedImage& image, uint64_t max_texels, DecodedTexels& out,
                    std::string& error) {
  using Fn = bool (*)(const EncodedImage&, uint64_t, DecodedTexels&, std::string&);
  static ModuleFunction<Fn> fn("libtopovox_image.so", TOPOVOX_IMAGE_MODULE_BUILD_PATH,
                               "topovox_texture_decode");
  Fn decode = nullptr;
  try {
    decode = fn.get(image.name);
  } catch (const Error& e) {
    error = e.what();
    return false;
  }
  return decode(image, max_texels, out, error);
}

}  // namespace topovox::io::detail
