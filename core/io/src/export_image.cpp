// The image writer of topovox rasterize (module libtopovox_image.so): a dense 8-bit buffer to
// PNG, TIFF or EXR through OpenImageIO.
#include <OpenImageIO/imageio.h>

#include <memory>

#include "image_module.h"
#include "topovox/status.h"

namespace topovox::io::detail {

void write_image(const std::string& file_path, const std::string& display_path,
                 const ImageBuffer& image) {  // in the module
  std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create(file_path);
  if (!out)
    throw Error(StatusCode::kInternal,
                display_path + ": OpenImageIO has no writer for it: " + OIIO::geterror());
  const bool exr = std::string(out->format_name()) == "openexr";
  OIIO::ImageSpec spec(image.width, image.height, image.channels,
                       exr ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::UINT8);
  if (image.channels == 1) spec.channelnames = {exr ? "Y" : "Y"};
  if (image.channels == 4) spec.alpha_channel = 3;
  if (std::string(out->format_name()) == "png") spec.attribute("png:compressionLevel", 2);
  if (!out->open(file_path, spec) || !out->write_image(OIIO::TypeDesc::UINT8, image.pixels) ||
      !out->close())
    throw Error(StatusCode::kInternal, display_path + ": " + out->geterror());
}

}  // namespace topovox::io::detail

// Entry point of the libtopovox_image module (see modules.cpp for why it is one).
extern "C" __attribute__((visibility("default"))) void topovox_image_write(
    const std::string& file_path, const std::string& display_path,
    const topovox::io::detail::ImageBuffer& image) {
  topovox::io::detail::write_image(file_path, display_path, image);
}
