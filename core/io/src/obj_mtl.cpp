// read_mtl (obj_reader.h): the few statements of a Wavefront material library that topovox's
// materials carry (name, diffuse colour, opacity, diffuse texture), read as Assimp reads them.
#include <charconv>
#include <cmath>
#include <string_view>

#include "import_off.h"
#include "obj_reader.h"

namespace topovox::io::detail {

namespace {

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

std::string_view trimmed(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

std::string_view first_word(std::string_view& rest) {
  rest = trimmed(rest);
  size_t n = 0;
  while (n < rest.size() && !is_space(rest[n])) ++n;
  const std::string_view word = rest.substr(0, n);
  rest.remove_prefix(n);
  return word;
}

// The values each map_Kd option takes (-o, -s and -t take up to three: as many as are numbers).
int option_values(std::string_view option) {
  if (option == "-o" || option == "-s" || option == "-t") return 3;
  if (option == "-mm") return 2;
  return 1;  // -blendu -blendv -boost -cc -clamp -texres -imfchan -type -bm
}

bool is_number(std::string_view w) {
  double d = 0;
  if (!w.empty() && w[0] == '+') w.remove_prefix(1);
  const auto [ptr, ec] = std::from_chars(w.data(), w.data() + w.size(), d);
  return ec == std::errc() && ptr == w.data() + w.size();
}

// map_Kd's file name: the rest of the line after its options.
std::string texture_name(std::string_view rest) {
  for (;;) {
    rest = trimmed(rest);
    if (rest.empty() || rest[0] != '-') return std::string(rest);
    const std::string_view option = first_word(rest);
    const int values = option_values(option);
    for (int k = 0; k < values; ++k) {
      std::string_view after = rest;
      const std::string_view value = first_word(after);
      if (value.empty() || (values > 1 && k > 0 && !is_number(value))) break;
      rest = after;
    }
  }
}

class MtlReader {
 public:
  MtlReader(const std::string& path, std::vector<ObjMaterial>& materials)
      : path_(path), materials_(materials) {}

  void statement(std::string_view line) {
    std::string_view rest = line;
    const std::string_view k = first_word(rest);
    if (k == "newmtl") {
      std::string name(trimmed(rest));
      if (name.empty()) name = "DefaultMaterial";  // Assimp's name for "newmtl" alone
      current_ = materials_.size();
      for (size_t m = 0; m < materials_.size(); ++m)
        if (materials_[m].name == name) current_ = m;
      if (current_ == materials_.size()) materials_.push_back({name, {0.6f, 0.6f, 0.6f}, 1.0f, {}});
      return;
    }
    if (current_ >= materials_.size()) return;  // before the first newmtl
    ObjMaterial& m = materials_[current_];
    if (k == "Kd") {
      // "Kd r" alone is (r, 0, 0), as Assimp reads it; "Kd spectral ..." or "Kd xyz ..." is 0.
      m.diffuse = {number(rest, "Kd", m), 0.0f, 0.0f};
      if (!trimmed(rest).empty()) {
        m.diffuse[1] = number(rest, "Kd", m);
        m.diffuse[2] = number(rest, "Kd", m);
      }
    } else if (k == "d") {
      m.opacity = number(rest, "d", m);
    } else if (k == "Tr") {
      m.opacity = 1.0f - number(rest, "Tr", m);
    } else if (k == "map_Kd") {
      m.texture = texture_name(rest);
    }
  }

  void next_line() { ++line_; }

 private:
  // A value as Assimp's fast_atof reads it (the number at the word's start, 0 if none); it must
  // be finite.
  float number(std::string_view& rest, const char* what, const ObjMaterial& m) const {
    std::string_view w = first_word(rest);
    if (!w.empty() && w[0] == '+') w.remove_prefix(1);
    float value = 0;
    const auto [ptr, ec] = std::from_chars(w.data(), w.data() + w.size(), value);
    if (ec == std::errc::result_out_of_range || (ec == std::errc() && !std::isfinite(value)))
      throw Error(StatusCode::kInvalidArgument, path_ + ":" + std::to_string(line_) + ": " + what +
                                                    " of material '" + m.name + "' is not finite");
    return ec == std::errc() ? value : 0.0f;
  }

  const std::string& path_;
  std::vector<ObjMaterial>& materials_;
  size_t current_ = size_t(-1);  // the material of the last newmtl
  uint64_t line_ = 0;
};

}  // namespace

void read_mtl(const std::string& mtl_path, std::vector<ObjMaterial>& materials) {
  const std::string text = read_whole_file(mtl_path);
  MtlReader reader(mtl_path, materials);
  std::string_view rest = text;
  while (!rest.empty()) {
    const size_t nl = rest.find('\n');
    reader.next_line();
    reader.statement(rest.substr(0, nl));
    rest.remove_prefix(nl == std::string_view::npos ? rest.size() : nl + 1);
  }
}

}  // namespace topovox::io::detail
