// The JSON path reader of topovox rasterize (nlohmann json; the format is in path_io.h). Every
// error names the JSON field; unknown fields are counted in the warnings.
#include <nlohmann/json.hpp>

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "json_document.h"
#include "path_data.h"
#include "path_input.h"
#include "topovox/io/path_io.h"

namespace topovox::io {

namespace {

using nlohmann::json;
using path_input::Color;
using path_input::fail;
using path_input::Matrix;
using path_input::Warnings;
using raster2d::Path;

double json_number(const json& j, const std::string& where) {
  if (!j.is_number()) fail(where, "expected a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) fail(where, "not finite");
  return v;
}

Color json_color(const json& j, const std::string& where, Warnings& warnings) {
  if (j.is_string()) {
    const auto c = path_input::parse_paint(j.get<std::string>(), where, warnings);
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
  path_input::drop_trailing_start_marker(path);
}

// The top-level "viewBox" fitted to the image, or the identity (coordinates are pixels).
Matrix json_view(const json& doc, const std::string& display_name, int width, int height) {
  if (!doc.contains("viewBox")) return path_input::kIdentity;
  const json& vb = doc["viewBox"];
  const std::string w = display_name + ": viewBox";
  if (!vb.is_array() || vb.size() != 4) fail(w, "expected [min_x, min_y, width, height]");
  double v[4];
  for (size_t k = 0; k < 4; ++k) v[k] = json_number(vb[k], w + "[" + std::to_string(k) + "]");
  if (!(v[2] > 0 && v[3] > 0)) fail(w, "width and height must be > 0");
  return path_input::fit_view_box(v[0], v[1], v[2], v[3], width, height);
}

// "fill", "stroke", "stroke_width", "cap" and "color" of path `p` (at `w`).
void json_path_style(const json& p, const std::string& w, Warnings& warnings, Path& path) {
  if (p.contains("fill")) {
    const json& f = p["fill"];
    const auto rule =
        f.is_string() ? path_input::fill_rule_named(f.get<std::string>()) : std::nullopt;
    if (f.is_boolean() && !f.get<bool>()) {
      path.fill = false;
    } else if (rule) {
      path.fill = true;
      path.fill_rule = *rule;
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
    const auto cap =
        c.is_string() ? path_input::line_cap_named(c.get<std::string>()) : std::nullopt;
    if (!cap) fail(w + ".cap", "expected \"butt\", \"round\" or \"square\"");
    path.cap = *cap;
  }
  if (p.contains("color")) path.color = json_color(p["color"], w + ".color", warnings);
}

// paths[i]: its outline, style and transform (after the view's), in image pixels.
Path json_path(const json& p, size_t i, const std::string& display_name, const Matrix& view,
               Warnings& warnings) {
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
    path_input::parse_path_data(p["d"].get<std::string>(), w + ".d", path);
  } else {
    json_commands(p["commands"], w + ".commands", path);
  }
  json_path_style(p, w, warnings, path);
  Matrix m = view;
  if (p.contains("transform")) {
    const json& t = p["transform"];
    if (!t.is_array() || t.size() != 6) fail(w + ".transform", "expected [a, b, c, d, e, f]");
    Matrix local;
    for (size_t k = 0; k < 6; ++k)
      local[k] = json_number(t[k], w + ".transform[" + std::to_string(k) + "]");
    m = path_input::multiply(view, local);
  }
  raster2d::transform(path, m);
  return path;
}

}  // namespace

PathImport parse_path_json(const std::string& text, const std::string& display_name, int width,
                           int height) {
  json doc;
  try {
    doc = detail::parse_json_document(text, display_name);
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
  const Matrix view = json_view(doc, display_name, width, height);
  PathImport out;
  for (size_t i = 0; i < paths.size(); ++i)
    out.paths.push_back(json_path(paths[i], i, display_name, view, warnings));
  out.warnings = warnings.lines();
  return out;
}

}  // namespace topovox::io
