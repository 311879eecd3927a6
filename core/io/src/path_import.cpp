// load_paths: the 2D path input of topovox rasterize, read by the SVG (svg_import.cpp) or the
// JSON reader (json_paths_import.cpp) by the file's extension.
#include <cctype>
#include <fstream>
#include <sstream>

#include "topovox/io/path_io.h"

namespace topovox::io {

PathImport load_paths(const std::string& path, int width, int height) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(StatusCode::kNotFound, path + ": cannot open the file");
  std::stringstream s;
  s << in.rdbuf();
  std::string ext;
  const size_t dot = path.find_last_of('.');
  if (dot != std::string::npos) ext = path.substr(dot);
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".svg") return parse_svg(s.str(), path, width, height);
  if (ext == ".json") return parse_path_json(s.str(), path, width, height);
  throw Error(StatusCode::kInvalidArgument, path + ": unknown input format (use .svg or .json)");
}

}  // namespace topovox::io
