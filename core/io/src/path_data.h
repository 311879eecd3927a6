// SVG's attribute grammars, shared by the SVG and JSON path readers: numbers, path data (the
// "d" attribute), number lists, transforms and paints. Errors name `where` and the offset.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "path_input.h"

namespace topovox::io::path_input {

// A cursor over attribute text: numbers in SVG's grammar, flags, separators.
class Scanner {
 public:
  Scanner(std::string_view text, std::string where) : s_(text), where_(std::move(where)) {}
  void skip_separators() {
    while (i_ < s_.size() && (is_space(s_[i_]) || s_[i_] == ',')) ++i_;
  }
  bool done() {
    skip_separators();
    return i_ >= s_.size();
  }
  char peek() const { return i_ < s_.size() ? s_[i_] : '\0'; }
  char next() { return s_[i_++]; }
  size_t offset() const { return i_; }
  double number();  // finite, else an error naming the offset
  bool flag();      // an arc flag: 0 or 1

 private:
  static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }
  std::string_view s_;
  size_t i_ = 0;
  std::string where_;
};

// SVG path data, every command; appends to `path`.
void parse_path_data(std::string_view d, const std::string& where, raster2d::Path& path);

// Numbers separated by white space or commas.
std::vector<double> number_list(std::string_view text, const std::string& where);

// An SVG transform list (matrix, translate, scale, rotate, skewX, skewY), composed left to right.
Matrix parse_transform(std::string_view text, const std::string& where);

// A paint: nullopt for "none". Unsupported paints (url(), currentColor, unknown names) are
// warned about and read as black.
std::optional<Color> parse_paint(const std::string& value, const std::string& where,
                                 Warnings& warnings);

}  // namespace topovox::io::path_input
