// SVG (tinyxml2) and JSON (nlohmann json) readers of 2D paths for topovox rasterize. Every error
// names the file, the element (tag, id, line) or JSON field, and the attribute; every
// unsupported feature met is counted in the warnings.
#include <tinyxml2.h>
#include <nlohmann/json.hpp>

#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>

#include "topovox/io/path_io.h"

namespace topovox::io {

namespace {

using raster2d::FillRule;
using raster2d::LineCap;
using raster2d::Path;
using raster2d::Point;
using Matrix = std::array<double, 6>;  // SVG order (a b c d e f)
using Color = std::array<uint8_t, 4>;

constexpr Matrix kIdentity{1, 0, 0, 1, 0, 0};
constexpr int kMaxDepth = 256;

Matrix multiply(const Matrix& m, const Matrix& n) {  // m * n: n applied first
  return {m[0] * n[0] + m[2] * n[1],        m[1] * n[0] + m[3] * n[1],
          m[0] * n[2] + m[2] * n[3],        m[1] * n[2] + m[3] * n[3],
          m[0] * n[4] + m[2] * n[5] + m[4], m[1] * n[4] + m[3] * n[5] + m[5]};
}

[[noreturn]] void fail(const std::string& where, const std::string& what) {
  throw Error(StatusCode::kInvalidArgument, where + ": " + what);
}

class Warnings {
 public:
  void add(const std::string& what) { ++counts_[what]; }
  std::vector<std::string> lines() const {
    std::vector<std::string> out;
    for (const auto& [what, n] : counts_)
      out.push_back(what + (n > 1 ? " (" + std::to_string(n) + " times)" : ""));
    return out;
  }

 private:
  std::map<std::string, int> counts_;
};

// A cursor over attribute text: numbers in SVG's grammar, flags, separators.
class Scanner {
 public:
  Scanner(std::string_view text, std::string where) : s_(text), where_(std::move(where)) {}
  void skip_separators() {
    while (i_ < s_.size() && (is_space(s_[i_]) || s_[i_] == ',')) ++i_;
  }
  void skip_spaces() {
    while (i_ < s_.size() && is_space(s_[i_])) ++i_;
  }
  bool done() {
    skip_separators();
    return i_ >= s_.size();
  }
  char peek() const { return i_ < s_.size() ? s_[i_] : '\0'; }
  char next() { return s_[i_++]; }
  size_t offset() const { return i_; }
  bool at_number() {
    skip_separators();
    if (i_ >= s_.size()) return false;
    const char c = s_[i_];
    return (c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.';
  }
  double number() {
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
  bool flag() {
    skip_separators();
    if (i_ < s_.size() && (s_[i_] == '0' || s_[i_] == '1')) return s_[i_++] == '1';
    fail(where_, "expected an arc flag (0 or 1) at offset " + std::to_string(i_));
  }
  const std::string& where() const { return where_; }

 private:
  static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }
  std::string_view s_;
  size_t i_ = 0;
  std::string where_;
};

// SVG path data, every command; appends to `path`.
void parse_path_data(std::string_view d, const std::string& where, Path& path) {
  Scanner sc(d, where);
  Point cur{0, 0}, start{0, 0}, last_control{0, 0};
  char prev = 0;
  char cmd = 0;
  bool have_point = false;
  while (!sc.done()) {
    const char c = sc.peek();
    if ((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z')) {
      cmd = sc.next();
      if (std::string_view("MmLlHhVvCcSsQqTtAaZz").find(cmd) == std::string_view::npos)
        fail(where, std::string("unknown path command '") + cmd + "' at offset " +
                        std::to_string(sc.offset() - 1));
    } else if (cmd == 0) {
      fail(where,
           "path data must start with a command (offset " + std::to_string(sc.offset()) + ")");
    } else if (cmd == 'Z' || cmd == 'z') {
      fail(where, "unexpected number after Z at offset " + std::to_string(sc.offset()));
    }
    if (!have_point && cmd != 'M' && cmd != 'm')
      fail(where, std::string("path data must start with M (found '") + cmd + "')");
    const bool rel = cmd >= 'a' && cmd <= 'z';
    const char up = char(rel ? cmd - 'a' + 'A' : cmd);
    const Point base = rel ? cur : Point{0, 0};
    auto pt = [&]() {
      const double x = sc.number();
      const double y = sc.number();
      return Point{base.x + x, base.y + y};
    };
    switch (up) {
      case 'M': {
        cur = pt();
        start = cur;
        raster2d::move_to(path, cur);
        have_point = true;
        cmd = rel ? 'l' : 'L';  // following pairs are implicit line-tos
        break;
      }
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
        last_control = c2;
        cur = p;
        break;
      }
      case 'S': {
        const Point c1 = (prev == 'C' || prev == 'S')
                             ? Point{2 * cur.x - last_control.x, 2 * cur.y - last_control.y}
                             : cur;
        const Point c2 = pt(), p = pt();
        raster2d::cubic_to(path, c1, c2, p);
        last_control = c2;
        cur = p;
        break;
      }
      case 'Q': {
        const Point c1 = pt(), p = pt();
        raster2d::quad_to(path, c1, p);
        last_control = c1;
        cur = p;
        break;
      }
      case 'T': {
        const Point c1 = (prev == 'Q' || prev == 'T')
                             ? Point{2 * cur.x - last_control.x, 2 * cur.y - last_control.y}
                             : cur;
        const Point p = pt();
        raster2d::quad_to(path, c1, p);
        last_control = c1;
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
        cur = start;
        // A command after Z without M starts a new contour at the start point.
        raster2d::move_to(path, cur);
        break;
    }
    prev = up;
  }
  // Drop a trailing lone start marker (from a final Z or M).
  if (!path.contours.empty()) {
    auto& segs = path.contours.back().segments;
    if (segs.size() == 1 && segs[0].weight == 0) path.contours.pop_back();
  }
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

struct Style {
  bool fill = true;
  Color fill_color{0, 0, 0, 255};
  FillRule fill_rule = FillRule::kNonZero;
  bool stroke = false;
  Color stroke_color{0, 0, 0, 255};
  double stroke_width = 1;
  LineCap cap = LineCap::kButt;
};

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

std::string trim(std::string_view s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return std::string(s.substr(a, b - a));
}

// A paint: nullopt for "none".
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

struct SvgReader {
  std::string file;
  Warnings warnings;
  std::vector<Path> paths;

  std::string describe(const tinyxml2::XMLElement* e) const {
    std::string s = file + ": <" + std::string(e->Name());
    if (const char* id = e->Attribute("id")) s += " id=\"" + std::string(id) + "\"";
    return s + "> (line " + std::to_string(e->GetLineNum()) + ")";
  }
  std::string where(const tinyxml2::XMLElement* e, const std::string& attr) const {
    return describe(e) + " attribute " + attr;
  }

  // A length: a number with an optional unit (px or none; others are reported and read as px).
  double length(const tinyxml2::XMLElement* e, const char* attr, double fallback) {
    const char* v = e->Attribute(attr);
    if (!v) return fallback;
    std::string s = trim(v);
    size_t end = s.size();
    while (end > 0 && (std::isalpha(static_cast<unsigned char>(s[end - 1])) || s[end - 1] == '%'))
      --end;
    const std::string unit = s.substr(end);
    if (!unit.empty() && unit != "px")
      warnings.add("unsupported length unit '" + unit + "' (read as px)");
    Scanner sc(std::string_view(s).substr(0, end), where(e, attr));
    const double x = sc.number();
    if (!sc.done()) fail(where(e, attr), "expected one length, got '" + s + "'");
    return x;
  }

  void apply_property(const tinyxml2::XMLElement* e, const std::string& name,
                      const std::string& value, Style& st, bool& display) {
    const std::string w = where(e, name);
    const std::string v = trim(value);
    if (name == "fill") {
      const auto c = parse_paint(v, w, warnings);
      st.fill = c.has_value();
      if (c) st.fill_color = *c;
    } else if (name == "stroke") {
      const auto c = parse_paint(v, w, warnings);
      st.stroke = c.has_value();
      if (c) st.stroke_color = *c;
    } else if (name == "fill-rule") {
      if (v == "nonzero")
        st.fill_rule = FillRule::kNonZero;
      else if (v == "evenodd")
        st.fill_rule = FillRule::kEvenOdd;
      else
        fail(w, "must be nonzero or evenodd, got '" + v + "'");
    } else if (name == "stroke-width") {
      std::string s = v;
      if (s.size() > 2 && s.substr(s.size() - 2) == "px") s.resize(s.size() - 2);
      Scanner sc(s, w);
      st.stroke_width = sc.number();
      if (!sc.done()) fail(w, "expected one length, got '" + v + "'");
      if (st.stroke_width < 0) fail(w, "must be >= 0");
    } else if (name == "stroke-linecap") {
      if (v == "butt")
        st.cap = LineCap::kButt;
      else if (v == "round")
        st.cap = LineCap::kRound;
      else if (v == "square")
        st.cap = LineCap::kSquare;
      else
        fail(w, "must be butt, round or square, got '" + v + "'");
    } else if (name == "stroke-linejoin") {
      if (v != "round") warnings.add("stroke-linejoin '" + v + "' not supported (round used)");
    } else if (name == "display") {
      display = v != "none";
    } else if (name == "visibility") {
      if (v == "hidden" || v == "collapse") display = false;
    } else if (name == "stroke-dasharray") {
      if (v != "none") warnings.add("stroke-dasharray not supported (solid strokes drawn)");
    } else if (name == "opacity" || name == "fill-opacity" || name == "stroke-opacity") {
      warnings.add(name + " not supported (ignored)");
    } else if (name == "stroke-miterlimit" || name == "color" || name == "font-family" ||
               name == "font-size") {
      // Has no effect on what this rasterizer draws.
    } else {
      warnings.add("style property '" + name + "' not supported (ignored)");
    }
  }

  static bool is_presentation(std::string_view n) {
    return n == "fill" || n == "stroke" || n == "fill-rule" || n == "stroke-width" ||
           n == "stroke-linecap" || n == "stroke-linejoin" || n == "display" || n == "visibility" ||
           n == "stroke-dasharray" || n == "opacity" || n == "fill-opacity" ||
           n == "stroke-opacity" || n == "stroke-miterlimit";
  }

  // Style and visibility of `e` on top of the inherited style.
  bool element_style(const tinyxml2::XMLElement* e, Style& st) {
    bool display = true;
    for (const tinyxml2::XMLAttribute* a = e->FirstAttribute(); a; a = a->Next())
      if (is_presentation(a->Name())) apply_property(e, a->Name(), a->Value(), st, display);
    if (const char* style = e->Attribute("style")) {
      std::string_view s(style);
      size_t i = 0;
      while (i < s.size()) {
        size_t semi = s.find(';', i);
        if (semi == std::string_view::npos) semi = s.size();
        const std::string_view decl = s.substr(i, semi - i);
        i = semi + 1;
        if (trim(decl).empty()) continue;
        const size_t colon = decl.find(':');
        if (colon == std::string_view::npos)
          fail(where(e, "style"), "expected 'property: value' in '" + trim(decl) + "'");
        apply_property(e, trim(decl.substr(0, colon)), std::string(decl.substr(colon + 1)), st,
                       display);
      }
    }
    return display;
  }

  void emit(const tinyxml2::XMLElement* e, Path path, const Style& st, const Matrix& ctm,
            bool fillable) {
    if (path.contours.empty()) return;
    path.name = describe(e).substr(file.size() + 2);
    path.fill = fillable && st.fill;
    path.fill_rule = st.fill_rule;
    path.stroke = st.stroke;
    path.stroke_width = st.stroke_width;
    path.cap = st.cap;
    path.color = st.stroke ? st.stroke_color : st.fill_color;
    raster2d::transform(path, ctm);
    if (path.fill || path.stroke) paths.push_back(std::move(path));
  }

  void shape(const tinyxml2::XMLElement* e, const std::string& tag, const Style& st,
             const Matrix& ctm) {
    Path p;
    auto nonneg = [&](const char* attr, double v) {
      if (v < 0) fail(where(e, attr), "must be >= 0");
      return v;
    };
    if (tag == "path") {
      const char* d = e->Attribute("d");
      if (!d) fail(where(e, "d"), "missing");
      parse_path_data(d, where(e, "d"), p);
      emit(e, std::move(p), st, ctm, true);
    } else if (tag == "rect") {
      const double x = length(e, "x", 0), y = length(e, "y", 0);
      const double w = nonneg("width", length(e, "width", 0));
      const double h = nonneg("height", length(e, "height", 0));
      if (w == 0 || h == 0) return;  // SVG: not rendered
      double rx = e->Attribute("rx") ? nonneg("rx", length(e, "rx", 0)) : -1;
      double ry = e->Attribute("ry") ? nonneg("ry", length(e, "ry", 0)) : -1;
      if (rx < 0) rx = ry < 0 ? 0 : ry;
      if (ry < 0) ry = rx;
      rx = std::min(rx, w / 2);
      ry = std::min(ry, h / 2);
      if (rx == 0 || ry == 0) {
        raster2d::move_to(p, {x, y});
        raster2d::line_to(p, {x + w, y});
        raster2d::line_to(p, {x + w, y + h});
        raster2d::line_to(p, {x, y + h});
      } else {
        raster2d::move_to(p, {x + rx, y});
        raster2d::line_to(p, {x + w - rx, y});
        raster2d::svg_arc_to(p, rx, ry, 0, false, true, {x + w, y + ry});
        raster2d::line_to(p, {x + w, y + h - ry});
        raster2d::svg_arc_to(p, rx, ry, 0, false, true, {x + w - rx, y + h});
        raster2d::line_to(p, {x + rx, y + h});
        raster2d::svg_arc_to(p, rx, ry, 0, false, true, {x, y + h - ry});
        raster2d::line_to(p, {x, y + ry});
        raster2d::svg_arc_to(p, rx, ry, 0, false, true, {x + rx, y});
      }
      raster2d::close_contour(p);
      emit(e, std::move(p), st, ctm, true);
    } else if (tag == "circle" || tag == "ellipse") {
      const double cx = length(e, "cx", 0), cy = length(e, "cy", 0);
      double rx, ry;
      if (tag == "circle") {
        rx = ry = nonneg("r", length(e, "r", 0));
      } else {
        rx = nonneg("rx", length(e, "rx", 0));
        ry = nonneg("ry", length(e, "ry", 0));
      }
      if (rx == 0 || ry == 0) return;
      raster2d::arc_to(p, {cx, cy}, rx, ry, 0, 0, 2 * std::numbers::pi);
      raster2d::close_contour(p);
      emit(e, std::move(p), st, ctm, true);
    } else if (tag == "line") {
      raster2d::move_to(p, {length(e, "x1", 0), length(e, "y1", 0)});
      raster2d::line_to(p, {length(e, "x2", 0), length(e, "y2", 0)});
      emit(e, std::move(p), st, ctm, false);
    } else {  // polyline, polygon
      const char* pts = e->Attribute("points");
      if (!pts) fail(where(e, "points"), "missing");
      const std::vector<double> n = number_list(pts, where(e, "points"));
      if (n.size() % 2) fail(where(e, "points"), "odd number of coordinates");
      if (n.size() < 4) return;
      raster2d::move_to(p, {n[0], n[1]});
      for (size_t k = 2; k < n.size(); k += 2) raster2d::line_to(p, {n[k], n[k + 1]});
      if (tag == "polygon") raster2d::close_contour(p);
      emit(e, std::move(p), st, ctm, true);
    }
  }

  void element(const tinyxml2::XMLElement* e, Style st, Matrix ctm, int depth) {
    if (depth > kMaxDepth) fail(describe(e), "elements nested deeper than 256");
    const std::string tag = e->Name();
    if (tag == "title" || tag == "desc" || tag == "metadata") return;
    if (tag == "defs" || tag == "style" || tag == "symbol" || tag == "clipPath" || tag == "mask" ||
        tag == "linearGradient" || tag == "radialGradient" || tag == "pattern" || tag == "marker") {
      warnings.add("<" + tag + "> not supported (its content is not drawn)");
      return;
    }
    const bool known = tag == "svg" || tag == "g" || tag == "path" || tag == "rect" ||
                       tag == "circle" || tag == "ellipse" || tag == "line" || tag == "polyline" ||
                       tag == "polygon";
    if (!known) {
      warnings.add("<" + tag + "> not supported (skipped)");
      return;
    }
    if (!element_style(e, st)) return;
    if (const char* t = e->Attribute("transform"))
      ctm = multiply(ctm, parse_transform(t, where(e, "transform")));
    if (e->Attribute("clip-path")) warnings.add("clip-path not supported (ignored)");
    if (e->Attribute("mask")) warnings.add("mask not supported (ignored)");
    if (e->Attribute("filter")) warnings.add("filter not supported (ignored)");
    if (tag == "svg" || tag == "g") {
      if (tag == "svg" && depth > 0)
        warnings.add("nested <svg> (drawn as a group: its viewBox and size are ignored)");
      for (const tinyxml2::XMLElement* c = e->FirstChildElement(); c; c = c->NextSiblingElement())
        element(c, st, ctm, depth + 1);
      return;
    }
    shape(e, tag, st, ctm);
  }
};

}  // namespace

PathImport parse_svg(const std::string& text, const std::string& display_name, int width,
                     int height) {
  tinyxml2::XMLDocument doc;
  if (doc.Parse(text.data(), text.size()) != tinyxml2::XML_SUCCESS)
    fail(display_name, "malformed XML (line " + std::to_string(doc.ErrorLineNum()) +
                           "): " + std::string(doc.ErrorStr() ? doc.ErrorStr() : ""));
  const tinyxml2::XMLElement* root = doc.RootElement();
  if (!root || std::string(root->Name()) != "svg")
    fail(display_name, "the root element is not <svg>");
  SvgReader r;
  r.file = display_name;
  Matrix view = kIdentity;
  if (const char* vb = root->Attribute("viewBox")) {
    const std::vector<double> v = number_list(vb, r.where(root, "viewBox"));
    if (v.size() != 4) fail(r.where(root, "viewBox"), "expected 4 numbers");
    if (!(v[2] > 0 && v[3] > 0)) fail(r.where(root, "viewBox"), "width and height must be > 0");
    std::string par = root->Attribute("preserveAspectRatio")
                          ? trim(root->Attribute("preserveAspectRatio"))
                          : "xMidYMid meet";
    if (par == "xMidYMid") par = "xMidYMid meet";
    if (par == "none") {
      const double sx = width / v[2], sy = height / v[3];
      view = {sx, 0, 0, sy, -v[0] * sx, -v[1] * sy};
    } else {
      if (par != "xMidYMid meet")
        r.warnings.add("preserveAspectRatio '" + par + "' not supported (xMidYMid meet used)");
      const double s = std::min(width / v[2], height / v[3]);
      view = {
          s, 0, 0, s, -v[0] * s + 0.5 * (width - v[2] * s), -v[1] * s + 0.5 * (height - v[3] * s)};
    }
  }
  r.element(root, Style{}, view, 0);
  return {std::move(r.paths), r.warnings.lines()};
}

namespace {

using nlohmann::json;

double json_number(const json& j, const std::string& where) {
  if (!j.is_number()) fail(where, "expected a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) fail(where, "not finite");
  return v;
}

Color json_color(const json& j, const std::string& where, Warnings& warnings) {
  if (j.is_string()) {
    const auto c = parse_paint(j.get<std::string>(), where, warnings);
    if (!c) fail(where, "a colour cannot be none");
    return *c;
  }
  if (!j.is_array() || (j.size() != 3 && j.size() != 4))
    fail(where, "expected \"#rrggbb\" or [r, g, b(, a)]");
  Color c{0, 0, 0, 255};
  for (size_t k = 0; k < j.size(); ++k) {
    const std::string w = where + "[" + std::to_string(k) + "]";
    if (!j[k].is_number_integer() || j[k].get<int64_t>() < 0 || j[k].get<int64_t>() > 255)
      fail(w, "expected an integer in [0, 255]");
    c[k] = uint8_t(j[k].get<int64_t>());
  }
  return c;
}

void json_commands(const json& cmds, const std::string& where, Path& path) {
  if (!cmds.is_array()) fail(where, "expected an array of commands");
  bool started = false;
  for (size_t i = 0; i < cmds.size(); ++i) {
    const std::string w = where + "[" + std::to_string(i) + "]";
    const json& c = cmds[i];
    if (!c.is_array() || c.empty() || !c[0].is_string())
      fail(w, "expected [\"M\" | \"L\" | \"Q\" | \"C\" | \"A\" | \"Z\", numbers...]");
    const std::string op = c[0].get<std::string>();
    const std::map<std::string, size_t> arity = {{"M", 2}, {"L", 2}, {"Q", 4},
                                                 {"C", 6}, {"A", 7}, {"Z", 0}};
    const auto it = arity.find(op);
    if (it == arity.end()) fail(w + "[0]", "unknown command '" + op + "'");
    if (c.size() != it->second + 1)
      fail(w, op + " takes " + std::to_string(it->second) + " numbers, got " +
                  std::to_string(c.size() - 1));
    std::vector<double> n;
    for (size_t k = 1; k < c.size(); ++k)
      n.push_back(json_number(c[k], w + "[" + std::to_string(k) + "]"));
    if (op != "M" && !started) fail(w, "a path must start with M");
    if (op == "M") {
      raster2d::move_to(path, {n[0], n[1]});
      started = true;
    } else if (op == "L") {
      raster2d::line_to(path, {n[0], n[1]});
    } else if (op == "Q") {
      raster2d::quad_to(path, {n[0], n[1]}, {n[2], n[3]});
    } else if (op == "C") {
      raster2d::cubic_to(path, {n[0], n[1]}, {n[2], n[3]}, {n[4], n[5]});
    } else if (op == "A") {
      for (int k : {3, 4})
        if (n[size_t(k)] != 0 && n[size_t(k)] != 1)
          fail(w + "[" + std::to_string(k + 1) + "]", "an arc flag must be 0 or 1");
      raster2d::svg_arc_to(path, n[0], n[1], n[2], n[3] != 0, n[4] != 0, {n[5], n[6]});
    } else {
      raster2d::close_contour(path);
    }
  }
  if (!path.contours.empty()) {
    auto& segs = path.contours.back().segments;
    if (segs.size() == 1 && segs[0].weight == 0) path.contours.pop_back();
  }
}

}  // namespace

PathImport parse_path_json(const std::string& text, const std::string& display_name, int width,
                           int height) {
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::parse_error& e) {
    fail(display_name, std::string("malformed JSON: ") + e.what());
  }
  Warnings warnings;
  if (!doc.is_object()) fail(display_name, "expected an object with \"paths\"");
  for (const auto& [key, value] : doc.items())
    if (key != "paths" && key != "viewBox" && key != "width" && key != "height")
      warnings.add("unknown top-level field '" + key + "' (ignored)");
  if (!doc.contains("paths")) fail(display_name + ": paths", "missing");
  const json& paths = doc["paths"];
  if (!paths.is_array()) fail(display_name + ": paths", "expected an array");
  Matrix view = kIdentity;
  if (doc.contains("viewBox")) {
    const json& vb = doc["viewBox"];
    const std::string w = display_name + ": viewBox";
    if (!vb.is_array() || vb.size() != 4) fail(w, "expected [min_x, min_y, width, height]");
    double v[4];
    for (size_t k = 0; k < 4; ++k) v[k] = json_number(vb[k], w + "[" + std::to_string(k) + "]");
    if (!(v[2] > 0 && v[3] > 0)) fail(w, "width and height must be > 0");
    const double s = std::min(width / v[2], height / v[3]);
    view = {
        s, 0, 0, s, -v[0] * s + 0.5 * (width - v[2] * s), -v[1] * s + 0.5 * (height - v[3] * s)};
  }
  PathImport out;
  for (size_t i = 0; i < paths.size(); ++i) {
    const json& p = paths[i];
    const std::string w = display_name + ": paths[" + std::to_string(i) + "]";
    if (!p.is_object()) fail(w, "expected an object");
    Path path;
    path.name = p.contains("name") && p["name"].is_string() ? p["name"].get<std::string>()
                                                            : "paths[" + std::to_string(i) + "]";
    for (const auto& [key, value] : p.items())
      if (key != "name" && key != "d" && key != "commands" && key != "fill" && key != "stroke" &&
          key != "stroke_width" && key != "cap" && key != "color" && key != "transform")
        warnings.add("unknown path field '" + key + "' (ignored)");
    if (p.contains("d") == p.contains("commands"))
      fail(w, "needs exactly one of \"d\" (SVG path data) and \"commands\"");
    if (p.contains("d")) {
      if (!p["d"].is_string()) fail(w + ".d", "expected a string");
      parse_path_data(p["d"].get<std::string>(), w + ".d", path);
    } else {
      json_commands(p["commands"], w + ".commands", path);
    }
    if (p.contains("fill")) {
      const json& f = p["fill"];
      if (f.is_boolean() && !f.get<bool>()) {
        path.fill = false;
      } else if (f == "nonzero") {
        path.fill = true;
        path.fill_rule = FillRule::kNonZero;
      } else if (f == "evenodd") {
        path.fill = true;
        path.fill_rule = FillRule::kEvenOdd;
      } else {
        fail(w + ".fill", "expected false, \"nonzero\" or \"evenodd\"");
      }
    }
    if (p.contains("stroke")) {
      if (!p["stroke"].is_boolean()) fail(w + ".stroke", "expected true or false");
      path.stroke = p["stroke"].get<bool>();
    }
    if (p.contains("stroke_width")) {
      path.stroke_width = json_number(p["stroke_width"], w + ".stroke_width");
      if (path.stroke_width < 0) fail(w + ".stroke_width", "must be >= 0");
    }
    if (p.contains("cap")) {
      const json& c = p["cap"];
      if (c == "butt")
        path.cap = LineCap::kButt;
      else if (c == "round")
        path.cap = LineCap::kRound;
      else if (c == "square")
        path.cap = LineCap::kSquare;
      else
        fail(w + ".cap", "expected \"butt\", \"round\" or \"square\"");
    }
    if (p.contains("color")) path.color = json_color(p["color"], w + ".color", warnings);
    Matrix m = view;
    if (p.contains("transform")) {
      const json& t = p["transform"];
      if (!t.is_array() || t.size() != 6) fail(w + ".transform", "expected [a, b, c, d, e, f]");
      Matrix local;
      for (size_t k = 0; k < 6; ++k)
        local[k] = json_number(t[k], w + ".transform[" + std::to_string(k) + "]");
      m = multiply(view, local);
    }
    raster2d::transform(path, m);
    out.paths.push_back(std::move(path));
  }
  out.warnings = warnings.lines();
  return out;
}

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
