// SVG's attribute grammars (see path_data.h): numbers, path data, number lists, transforms and
// paints, parsed by hand so that every error can name its offset.
#include "path_data.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>

namespace topovox::io::path_input {

using raster2d::Path;
using raster2d::Point;

double Scanner::number() {
  skip_separators();
  const size_t start = i_;
  size_t j = i_;
  if (j < s_.size() && (s_[j] == '+' || s_[j] == '-')) ++j;
  bool digits = false;
  while (j < s_.size() && s_[j] >= '0' && s_[j] <= '9') ++j, digits = true;
  if (j < s_.size() && s_[j] == '.') {
    ++j;
    while (j < s_.size() && s_[j] >= '0' && s_[j] <= '9') ++j, digits = true;
  }
  if (!digits) fail(where_, "expected a number at offset " + std::to_string(start));
  if (j < s_.size() && (s_[j] == 'e' || s_[j] == 'E')) {
    size_t k = j + 1;
    if (k < s_.size() && (s_[k] == '+' || s_[k] == '-')) ++k;
    if (k < s_.size() && s_[k] >= '0' && s_[k] <= '9') {
      while (k < s_.size() && s_[k] >= '0' && s_[k] <= '9') ++k;
      j = k;
    }
  }
  const char* b = s_.data() + start;
  const char* e = s_.data() + j;
  if (*b == '+') ++b;
  double v = 0;
  const auto r = std::from_chars(b, e, v);
  if (r.ec != std::errc() || r.ptr != e || !std::isfinite(v))
    fail(where_, "bad number '" + std::string(s_.substr(start, j - start)) + "' at offset " +
                     std::to_string(start));
  i_ = j;
  return v;
}
bool Scanner::flag() {
  skip_separators();
  if (i_ < s_.size() && (s_[i_] == '0' || s_[i_] == '1')) return s_[i_++] == '1';
  fail(where_, "expected an arc flag (0 or 1) at offset " + std::to_string(i_));
}

namespace {

// Where the pen is between path commands: what relative coordinates and smooth curves refer to.
struct Pen {
  Point cur{0, 0}, start{0, 0}, last_control{0, 0};
  char prev = 0;  // the previous command, upper case
};

// The next command: a letter, or the current command repeated by more numbers.
char next_command(Scanner& sc, char current, const std::string& where) {
  const char c = sc.peek();
  if ((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z')) {
    const char cmd = sc.next();
    if (std::string_view("MmLlHhVvCcSsQqTtAaZz").find(cmd) == std::string_view::npos)
      fail(where, std::string("unknown path command '") + cmd + "' at offset " +
                      std::to_string(sc.offset() - 1));
    return cmd;
  }
  if (current == 0)
    fail(where, "path data must start with a command (offset " + std::to_string(sc.offset()) + ")");
  if (current == 'Z' || current == 'z')
    fail(where, "unexpected number after Z at offset " + std::to_string(sc.offset()));
  return current;
}

// Reads the numbers of one command (`up`: its upper-case letter) and draws it.
void draw_command(char up, bool rel, Scanner& sc, Pen& pen, Path& path) {
  Point& cur = pen.cur;
  const Point base = rel ? cur : Point{0, 0};
  auto pt = [&]() {
    const double x = sc.number();
    const double y = sc.number();
    return Point{base.x + x, base.y + y};
  };
  // The reflection of the last control point, for S after C or S and T after Q or T.
  auto reflected = [&](char a, char b) {
    return (pen.prev == a || pen.prev == b)
               ? Point{2 * cur.x - pen.last_control.x, 2 * cur.y - pen.last_control.y}
               : cur;
  };
  switch (up) {
    case 'M':
      cur = pt();
      pen.start = cur;
      raster2d::move_to(path, cur);
      break;
    case 'L':
      cur = pt();
      raster2d::line_to(path, cur);
      break;
    case 'H':
      cur = {(rel ? cur.x : 0) + sc.number(), cur.y};
      raster2d::line_to(path, cur);
      break;
    case 'V':
      cur = {cur.x, (rel ? cur.y : 0) + sc.number()};
      raster2d::line_to(path, cur);
      break;
    case 'C': {
      const Point c1 = pt(), c2 = pt(), p = pt();
      raster2d::cubic_to(path, c1, c2, p);
      pen.last_control = c2;
      cur = p;
      break;
    }
    case 'S': {
      const Point c1 = reflected('C', 'S');
      const Point c2 = pt(), p = pt();
      raster2d::cubic_to(path, c1, c2, p);
      pen.last_control = c2;
      cur = p;
      break;
    }
    case 'Q': {
      const Point c1 = pt(), p = pt();
      raster2d::quad_to(path, c1, p);
      pen.last_control = c1;
      cur = p;
      break;
    }
    case 'T': {
      const Point c1 = reflected('Q', 'T');
      const Point p = pt();
      raster2d::quad_to(path, c1, p);
      pen.last_control = c1;
      cur = p;
      break;
    }
    case 'A': {
      const double rx = sc.number(), ry = sc.number(), rot = sc.number();
      const bool large = sc.flag(), sweep = sc.flag();
      const Point p = pt();
      raster2d::svg_arc_to(path, rx, ry, rot, large, sweep, p);
      cur = p;
      break;
    }
    case 'Z':
      raster2d::close_contour(path);
      cur = pen.start;
      // A command after Z without M starts a new contour at the start point.
      raster2d::move_to(path, cur);
      break;
  }
}

}  // namespace

void parse_path_data(std::string_view d, const std::string& where, Path& path) {
  Scanner sc(d, where);
  Pen pen;
  char cmd = 0;
  bool have_point = false;
  while (!sc.done()) {
    cmd = next_command(sc, cmd, where);
    if (!have_point && cmd != 'M' && cmd != 'm')
      fail(where, std::string("path data must start with M (found '") + cmd + "')");
    const bool rel = cmd >= 'a' && cmd <= 'z';
    const char up = char(rel ? cmd - 'a' + 'A' : cmd);
    draw_command(up, rel, sc, pen, path);
    if (up == 'M') {
      have_point = true;
      cmd = rel ? 'l' : 'L';  // following pairs are implicit line-tos
    }
    pen.prev = up;
  }
  drop_trailing_start_marker(path);
}

std::vector<double> number_list(std::string_view text, const std::string& where) {
  Scanner sc(text, where);
  std::vector<double> out;
  while (!sc.done()) out.push_back(sc.number());
  return out;
}

Matrix parse_transform(std::string_view text, const std::string& where) {
  Matrix m = kIdentity;
  size_t i = 0;
  auto space = [&] {
    while (i < text.size() && (std::isspace(static_cast<unsigned char>(text[i])) || text[i] == ','))
      ++i;
  };
  while (true) {
    space();
    if (i >= text.size()) break;
    size_t j = i;
    while (j < text.size() && std::isalpha(static_cast<unsigned char>(text[j]))) ++j;
    const std::string name(text.substr(i, j - i));
    i = j;
    space();
    if (i >= text.size() || text[i] != '(')
      fail(where, "expected '(' after '" + name + "' at offset " + std::to_string(i));
    const size_t close = text.find(')', i);
    if (close == std::string_view::npos) fail(where, "missing ')' after '" + name + "'");
    const std::vector<double> a = number_list(text.substr(i + 1, close - i - 1), where);
    i = close + 1;
    auto need = [&](size_t lo, size_t hi) {
      if (a.size() < lo || a.size() > hi)
        fail(where, name + "() takes " + std::to_string(lo) +
                        (hi != lo ? " to " + std::to_string(hi) : "") + " numbers, got " +
                        std::to_string(a.size()));
    };
    Matrix t = kIdentity;
    const double deg = std::numbers::pi / 180;
    if (name == "matrix") {
      need(6, 6);
      t = {a[0], a[1], a[2], a[3], a[4], a[5]};
    } else if (name == "translate") {
      need(1, 2);
      t = {1, 0, 0, 1, a[0], a.size() > 1 ? a[1] : 0};
    } else if (name == "scale") {
      need(1, 2);
      t = {a[0], 0, 0, a.size() > 1 ? a[1] : a[0], 0, 0};
    } else if (name == "rotate") {
      if (a.size() != 1 && a.size() != 3) fail(where, "rotate() takes 1 or 3 numbers");
      const double c = std::cos(a[0] * deg), s = std::sin(a[0] * deg);
      t = {c, s, -s, c, 0, 0};
      if (a.size() == 3)
        t = multiply(multiply({1, 0, 0, 1, a[1], a[2]}, t), {1, 0, 0, 1, -a[1], -a[2]});
    } else if (name == "skewX") {
      need(1, 1);
      t = {1, 0, std::tan(a[0] * deg), 1, 0, 0};
    } else if (name == "skewY") {
      need(1, 1);
      t = {1, std::tan(a[0] * deg), 0, 1, 0, 0};
    } else {
      fail(where, "unknown transform '" + name + "'");
    }
    m = multiply(m, t);
  }
  return m;
}

namespace {

std::optional<Color> named_color(std::string_view n) {
  static const std::map<std::string_view, Color> table = {
      {"black", {0, 0, 0, 255}},       {"white", {255, 255, 255, 255}},
      {"red", {255, 0, 0, 255}},       {"green", {0, 128, 0, 255}},
      {"lime", {0, 255, 0, 255}},      {"blue", {0, 0, 255, 255}},
      {"yellow", {255, 255, 0, 255}},  {"cyan", {0, 255, 255, 255}},
      {"aqua", {0, 255, 255, 255}},    {"magenta", {255, 0, 255, 255}},
      {"fuchsia", {255, 0, 255, 255}}, {"gray", {128, 128, 128, 255}},
      {"grey", {128, 128, 128, 255}},  {"silver", {192, 192, 192, 255}},
      {"maroon", {128, 0, 0, 255}},    {"olive", {128, 128, 0, 255}},
      {"navy", {0, 0, 128, 255}},      {"purple", {128, 0, 128, 255}},
      {"teal", {0, 128, 128, 255}},    {"orange", {255, 165, 0, 255}},
  };
  const auto it = table.find(n);
  if (it == table.end()) return std::nullopt;
  return it->second;
}

}  // namespace

std::optional<Color> parse_paint(const std::string& value, const std::string& where,
                                 Warnings& warnings) {
  const std::string v = trim(value);
  if (v == "none") return std::nullopt;
  auto hex = [&](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    fail(where, "bad colour '" + v + "'");
  };
  if (!v.empty() && v[0] == '#') {
    if (v.size() == 4)
      return Color{uint8_t(hex(v[1]) * 17), uint8_t(hex(v[2]) * 17), uint8_t(hex(v[3]) * 17), 255};
    if (v.size() == 7)
      return Color{uint8_t(hex(v[1]) * 16 + hex(v[2])), uint8_t(hex(v[3]) * 16 + hex(v[4])),
                   uint8_t(hex(v[5]) * 16 + hex(v[6])), 255};
    fail(where, "bad colour '" + v + "'");
  }
  if (v.rfind("rgb(", 0) == 0 && v.back() == ')') {
    std::string inner = v.substr(4, v.size() - 5);
    const bool percent = inner.find('%') != std::string::npos;
    for (char& c : inner)
      if (c == '%') c = ' ';
    const std::vector<double> n = number_list(inner, where);
    if (n.size() != 3) fail(where, "rgb() takes 3 numbers");
    Color c{0, 0, 0, 255};
    for (int k = 0; k < 3; ++k)
      c[size_t(k)] =
          uint8_t(std::clamp(std::lround(percent ? n[size_t(k)] * 2.55 : n[size_t(k)]), 0L, 255L));
    return c;
  }
  if (auto c = named_color(v)) return c;
  if (v.rfind("url(", 0) == 0 || v == "currentColor" || v == "inherit") {
    warnings.add("unsupported paint '" + v.substr(0, v.find('(')) + "' (black used)");
    return Color{0, 0, 0, 255};
  }
  if (!v.empty() && std::isalpha(static_cast<unsigned char>(v[0]))) {
    warnings.add("unknown colour name '" + v + "' (black used)");
    return Color{0, 0, 0, 255};
  }
  fail(where, "bad colour '" + v + "'");
}

}  // namespace topovox::io::path_input
