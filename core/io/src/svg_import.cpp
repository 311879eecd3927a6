// The SVG reader of topovox rasterize (tinyxml2): shapes, groups, transforms, the viewBox and
// presentation attributes (see path_io.h). Every error names the element (tag, id, line) and the
// attribute; every unsupported feature met is counted in the warnings.
#include <tinyxml2.h>

#include <cmath>
#include <numbers>

#include "path_data.h"
#include "path_input.h"
#include "topovox/io/path_io.h"

namespace topovox::io {

namespace {

using path_input::Color;
using path_input::fail;
using path_input::fit_view_box;
using path_input::kIdentity;
using path_input::Matrix;
using path_input::multiply;
using path_input::number_list;
using path_input::parse_paint;
using path_input::parse_path_data;
using path_input::parse_transform;
using path_input::Scanner;
using path_input::trim;
using path_input::Warnings;
using raster2d::FillRule;
using raster2d::LineCap;
using raster2d::Path;

constexpr int kMaxDepth = 256;

// The presentation state an element inherits from its ancestors and passes on to its children.
struct Style {
  bool fill = true;
  Color fill_color{0, 0, 0, 255};
  FillRule fill_rule = FillRule::kNonZero;
  bool stroke = false;
  Color stroke_color{0, 0, 0, 255};
  double stroke_width = 1;
  LineCap cap = LineCap::kButt;
};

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
      const auto rule = path_input::fill_rule_named(v);
      if (!rule) fail(w, "must be nonzero or evenodd, got '" + v + "'");
      st.fill_rule = *rule;
    } else if (name == "stroke-width") {
      std::string s = v;
      if (s.size() > 2 && s.substr(s.size() - 2) == "px") s.resize(s.size() - 2);
      Scanner sc(s, w);
      st.stroke_width = sc.number();
      if (!sc.done()) fail(w, "expected one length, got '" + v + "'");
      if (st.stroke_width < 0) fail(w, "must be >= 0");
    } else if (name == "stroke-linecap") {
      const auto cap = path_input::line_cap_named(v);
      if (!cap) fail(w, "must be butt, round or square, got '" + v + "'");
      st.cap = *cap;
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
      view = fit_view_box(v[0], v[1], v[2], v[3], width, height);
    }
  }
  r.element(root, Style{}, view, 0);
  return {std::move(r.paths), r.warnings.lines()};
}

}  // namespace topovox::io
