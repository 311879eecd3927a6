// The image writer of topovox rasterize (module libtopovox_image.so): a dense 8-bit buffer to
// PNG, TIFF or EXR through OpenImageIO.
#include "image_module.h"
#include "oiio_sink.h"

#include <OpenImageIO/strutil.h>

namespace topovox::io::detail {

void write_image(FileSink& out, const ImageBuffer& image) {  // in the module
  const std::string ext = OIIO::Strutil::lower(OIIO::Filesystem::extension(out.path()));
  const bool exr = ext == ".exr";
  OIIO::ImageSpec spec(image.width, image.height, image.channels,
                       exr ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::UINT8);
  if (image.channels == 1) spec.channelnames = {"Y"};
  if (image.channels == 4) spec.alpha_channel = 3;
  if (ext == ".png") spec.attribute("png:compressionLevel", 2);
  write_oiio_image(out, spec, OIIO::TypeDesc::UINT8, image.pixels);
}

}  // namespace topovox::io::detail

// Entry point of the libtopovox_image module (see modules.cpp for why it is one).
extern "C" __attribute__((visibility("default"))) void topovox_image_write(
    topovox::io::detail::FileSink& out, const topovox::io::detail::ImageBuffer& image) {
  topovox::io::detail::write_image(out, image);
}
