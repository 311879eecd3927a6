// Tests of the SVG and JSON path readers (core/io/src/path_import.cpp): the path-data grammar,
// shapes, transforms and viewBox, and errors that name the element and the attribute (or the
// JSON field), and warnings for what is not supported.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "support/scratch_dir.h"
#include "topovox/io/path_io.h"

namespace topovox::io {
namespace {

using raster2d::Path;
using raster2d::Point;
using raster2d::SegmentKind;

std::string svg(const std::string& body, const std::string& root_attrs = "") {
  return "<svg xmlns=\"http://www.w3.org/2000/svg\" " + root_attrs + ">\n" + body + "\n</svg>\n";
}

PathImport read_svg(const std::string& body, const std::string& root_attrs = "") {
  return parse_svg(svg(body, root_attrs), "t.svg", 100, 100);
}

// The error message of parsing `text`, or "" if it parses.
std::string svg_error(const std::string& body) {
  try {
    read_svg(body);
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kInvalidArgument);
    return e.what();
  }
  return "";
}

std::string json_error(const std::string& text) {
  try {
    parse_path_json(text, "t.json", 100, 100);
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kInvalidArgument);
    return e.what();
  }
  return "";
}

std::vector<Point> ends(const Path& p) {
  std::vector<Point> out;
  for (const auto& c : p.contours)
    for (const auto& s : c.segments) out.push_back(s.end());
  return out;
}

void expect_near(Point a, Point b, double tol = 1e-9) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
}

TEST(PathData, RelativeAndAbsoluteCommandsGiveTheSameSegments) {
  const PathImport rel = read_svg(
      "<path d=\"m10 10 l5 0 h5 v5 c1 1 2 2 3 3 s1 1 2 2 q1 1 2 0 t2 0 a5 5 0 0 1 5 5 z\"/>");
  const PathImport abs = read_svg(
      "<path d=\"M10 10 L15 10 H20 V15 C21 16 22 17 23 18 S24 19 25 20 Q26 21 27 20 T29 20 "
      "A5 5 0 0 1 34 25 Z\"/>");
  ASSERT_EQ(rel.paths.size(), 1u);
  ASSERT_EQ(abs.paths.size(), 1u);
  const auto a = ends(rel.paths[0]), b = ends(abs.paths[0]);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) expect_near(a[i], b[i]);
  EXPECT_TRUE(rel.paths[0].contours[0].closed);
  // The smooth cubic reflects the previous control point: (22,17) about (23,18) -> (24,19).
  const auto& segs = abs.paths[0].contours[0].segments;
  EXPECT_EQ(segs[4].kind, SegmentKind::kCubic);
  expect_near(segs[4].p[1], {24, 19});
  // The smooth quadratic reflects (26,21) about (27,20) -> (28,19).
  EXPECT_EQ(segs[6].kind, SegmentKind::kQuadratic);
  expect_near(segs[6].p[1], {28, 19});
}

TEST(PathData, CompactNumbersImplicitCommandsAndPackedArcFlags) {
  // "-4.5.5e1" is -4.5 then .5e1; pairs after M are line-tos; "011" is flags 0, 1 and then 1.
  const PathImport r = read_svg("<path d=\"M1,2L3-4.5.5e1 6M0 0 1 1 2 2a1 1 0 011 1\"/>");
  ASSERT_EQ(r.paths.size(), 1u);
  const Path& p = r.paths[0];
  ASSERT_EQ(p.contours.size(), 2u);
  const auto e = ends(p);
  expect_near(e[0], {3, -4.5});
  expect_near(e[1], {5, 6});
  ASSERT_GE(p.contours[0].segments.size(), 2u);
  expect_near(p.contours[0].segments.back().end(), {5, 6});
  // The arc from (2,2) to (3,1)... relative: to (2+1, 2+1).
  expect_near(p.contours[1].segments.back().end(), {3, 3}, 1e-12);
}

TEST(PathData, ArcsEndExactlyAndLieOnTheirEllipse) {
  // A half circle of radius 10 around (50, 50), and an arc with too-small radii (scaled up).
  const PathImport r = read_svg("<path d=\"M40 50 A10 10 0 0 1 60 50 M0 0 A1 1 0 0 0 30 0\"/>");
  const Path& p = r.paths[0];
  const auto& arc = p.contours[0].segments;
  ASSERT_FALSE(arc.empty());
  expect_near(arc.back().end(), {60, 50}, 0);  // the end point is the one given, exactly
  for (const auto& s : arc) {
    ASSERT_EQ(s.kind, SegmentKind::kConic);
    // The conic's point at t = 1/2 is on the circle.
    const double w = s.weight, d = 0.5 + w * 0.5;
    const Point m{(0.25 * s.p[0].x + 0.5 * w * s.p[1].x + 0.25 * s.p[2].x) / d,
                  (0.25 * s.p[0].y + 0.5 * w * s.p[1].y + 0.25 * s.p[2].y) / d};
    EXPECT_NEAR(std::hypot(m.x - 50, m.y - 50), 10, 1e-9);
    EXPECT_LT(m.y, 50);  // sweep 1 from (40,50) to (60,50) in y-down coordinates goes through y<50
  }
  expect_near(p.contours[1].segments.back().end(), {30, 0}, 0);
}

TEST(Svg, ShapesTransformsAndTheViewBox) {
  const PathImport r = read_svg(
      "<g transform=\"translate(10,0)\"><g transform=\"scale(2)\">"
      "<line x1=\"1\" y1=\"1\" x2=\"4\" y2=\"1\" stroke=\"red\" stroke-width=\"0.25\"/></g></g>"
      "<rect x=\"1\" y=\"2\" width=\"3\" height=\"4\"/>"
      "<circle cx=\"5\" cy=\"5\" r=\"2\" fill=\"none\" stroke=\"#00f\"/>"
      "<ellipse cx=\"5\" cy=\"5\" rx=\"2\" ry=\"1\" style=\"fill: none; stroke: black\"/>"
      "<polyline points=\"0,0 1,1 2,0\" fill=\"none\" stroke=\"black\"/>"
      "<polygon points=\"0,0 1,1 2,0\" fill-rule=\"evenodd\"/>",
      "viewBox=\"0 0 50 50\"");
  ASSERT_EQ(r.paths.size(), 6u);
  // The viewBox 50 wide maps onto 100 pixels: scale 2 on top of the element transforms.
  const Path& line = r.paths[0];
  expect_near(line.contours[0].segments[0].p[0], {2 * (10 + 2 * 1), 2 * 2 * 1});
  expect_near(line.contours[0].segments[0].end(), {2 * (10 + 2 * 4), 2 * 2 * 1});
  EXPECT_DOUBLE_EQ(line.stroke_width, 0.25 * 4);
  EXPECT_FALSE(line.fill);  // a line has no inside
  EXPECT_TRUE(line.stroke);
  EXPECT_EQ(line.color, (std::array<uint8_t, 4>{255, 0, 0, 255}));
  const Path& rect = r.paths[1];
  EXPECT_TRUE(rect.fill);
  EXPECT_FALSE(rect.stroke);
  EXPECT_TRUE(rect.contours[0].closed);
  EXPECT_EQ(r.paths[2].color, (std::array<uint8_t, 4>{0, 0, 255, 255}));
  EXPECT_TRUE(r.paths[3].stroke);
  EXPECT_FALSE(r.paths[3].fill);
  EXPECT_FALSE(r.paths[4].contours[0].closed);
  EXPECT_TRUE(r.paths[5].contours[0].closed);
  EXPECT_EQ(r.paths[5].fill_rule, raster2d::FillRule::kEvenOdd);
  EXPECT_TRUE(r.warnings.empty());
}

TEST(Svg, UnsupportedFeaturesAreReportedNotDropped) {
  const PathImport r = read_svg(
      "<text x=\"1\" y=\"1\">hi</text><text>again</text><use href=\"#a\"/>"
      "<path d=\"M0 0 L1 1\" stroke=\"black\" stroke-dasharray=\"2 2\" fill=\"url(#g)\"/>"
      "<rect width=\"2em\" height=\"3\"/><defs><linearGradient id=\"g\"/></defs>");
  std::string all;
  for (const auto& w : r.warnings) all += w + "\n";
  EXPECT_NE(all.find("<text> not supported (skipped) (2 times)"), std::string::npos) << all;
  EXPECT_NE(all.find("<use>"), std::string::npos) << all;
  EXPECT_NE(all.find("stroke-dasharray"), std::string::npos) << all;
  EXPECT_NE(all.find("url"), std::string::npos) << all;
  EXPECT_NE(all.find("'em'"), std::string::npos) << all;
  EXPECT_NE(all.find("<defs>"), std::string::npos) << all;
}

TEST(Svg, MalformedInputNamesTheElementAndAttribute) {
  std::string e = svg_error("<path id=\"p1\"/>");
  EXPECT_NE(e.find("<path id=\"p1\"> (line 2) attribute d: missing"), std::string::npos) << e;
  e = svg_error("<path id=\"p2\" d=\"M 1 2 L 3 x\"/>");
  EXPECT_NE(e.find("<path id=\"p2\">"), std::string::npos) << e;
  EXPECT_NE(e.find("attribute d: expected a number at offset"), std::string::npos) << e;
  e = svg_error("<path d=\"L 1 2\"/>");
  EXPECT_NE(e.find("attribute d: path data must start with M"), std::string::npos) << e;
  e = svg_error("<path d=\"M0 0 A 1 1 0 2 0 3 3\"/>");
  EXPECT_NE(e.find("arc flag"), std::string::npos) << e;
  e = svg_error("<g transform=\"rotate(1,2)\"><path d=\"M0 0L1 1\"/></g>");
  EXPECT_NE(e.find("<g> (line 2) attribute transform: rotate() takes 1 or 3 numbers"),
            std::string::npos)
      << e;
  e = svg_error("<g transform=\"spin(3)\"/>");
  EXPECT_NE(e.find("attribute transform: unknown transform 'spin'"), std::string::npos) << e;
  e = svg_error("<rect id=\"r\" width=\"-1\" height=\"2\"/>");
  EXPECT_NE(e.find("<rect id=\"r\"> (line 2) attribute width: must be >= 0"), std::string::npos)
      << e;
  e = svg_error("<circle r=\"abc\"/>");
  EXPECT_NE(e.find("<circle> (line 2) attribute r: expected a number"), std::string::npos) << e;
  e = svg_error("<polygon points=\"1 2 3\"/>");
  EXPECT_NE(e.find("attribute points: odd number of coordinates"), std::string::npos) << e;
  e = svg_error("<path d=\"M0 0L1 1\" fill=\"#12\"/>");
  EXPECT_NE(e.find("attribute fill: bad colour '#12'"), std::string::npos) << e;
  e = svg_error("<path d=\"M0 0L1 1\" style=\"stroke-width: wide\"/>");
  EXPECT_NE(e.find("attribute stroke-width: expected a number"), std::string::npos) << e;
  e = svg_error("<path d=\"M0 0L1 1\" fill-rule=\"odd\"/>");
  EXPECT_NE(e.find("attribute fill-rule: must be nonzero or evenodd"), std::string::npos) << e;
  try {
    parse_svg("<svg><path d=\"M0 0\"></svg>", "bad.svg", 10, 10);
    FAIL();
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what()).find("bad.svg: malformed XML (line 1)"), std::string::npos)
        << err.what();
  }
  try {
    parse_svg("<html/>", "x.svg", 10, 10);
    FAIL();
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what()).find("not <svg>"), std::string::npos);
  }
  e = svg_error("");
  EXPECT_EQ(e, "");
}

TEST(Svg, DeeplyNestedGroupsAreRejectedNotACrash) {
  std::string body;
  for (int i = 0; i < 300; ++i) body += "<g>";
  for (int i = 0; i < 300; ++i) body += "</g>";
  // tinyxml2 refuses nesting over 100 itself (the reader's own limit, 256, guards its recursion).
  const std::string e = svg_error(body);
  EXPECT_NE(e.find("malformed XML"), std::string::npos) << e;
  EXPECT_NE(e.find("too deep"), std::string::npos) << e;
}

TEST(Json, ReadsCommandsPathDataAndPaint) {
  const PathImport r = parse_path_json(R"({"paths": [
      {"name": "a", "commands": [["M", 1, 2], ["L", 3, 4], ["Q", 5, 6, 7, 8],
                                  ["C", 1, 1, 2, 2, 3, 3], ["A", 2, 2, 0, 0, 1, 7, 3], ["Z"]],
       "fill": "evenodd", "stroke": false, "color": [10, 20, 30]},
      {"d": "M0 0 l 10 0", "stroke_width": 0.5, "cap": "round", "color": "#ff0000",
       "transform": [2, 0, 0, 2, 1, 1]}]})",
                                       "t.json", 100, 100);
  ASSERT_EQ(r.paths.size(), 2u);
  EXPECT_EQ(r.paths[0].name, "a");
  EXPECT_TRUE(r.paths[0].fill);
  EXPECT_EQ(r.paths[0].fill_rule, raster2d::FillRule::kEvenOdd);
  EXPECT_FALSE(r.paths[0].stroke);
  EXPECT_TRUE(r.paths[0].contours[0].closed);
  EXPECT_EQ(r.paths[0].color, (std::array<uint8_t, 4>{10, 20, 30, 255}));
  expect_near(r.paths[1].contours[0].segments[0].p[0], {1, 1});
  expect_near(r.paths[1].contours[0].segments[0].end(), {21, 1});
  EXPECT_DOUBLE_EQ(r.paths[1].stroke_width, 1.0);
  EXPECT_EQ(r.paths[1].cap, raster2d::LineCap::kRound);
}

TEST(Json, MalformedInputNamesTheField) {
  EXPECT_NE(json_error("{\"paths\": [").find("t.json: malformed JSON"), std::string::npos);
  EXPECT_NE(json_error("{}").find("t.json: paths: missing"), std::string::npos);
  EXPECT_NE(json_error("{\"paths\": 3}").find("paths: expected an array"), std::string::npos);
  std::string e =
      json_error(R"({"paths": [{"d": "M0 0"}, {"commands": [["M", 0, 0], ["L", 1, "x"]]}]})");
  EXPECT_NE(e.find("paths[1].commands[1][2]: expected a number"), std::string::npos) << e;
  e = json_error(R"({"paths": [{"commands": [["M", 0, 0], ["K", 1]]}]})");
  EXPECT_NE(e.find("paths[0].commands[1][0]: unknown command 'K'"), std::string::npos) << e;
  e = json_error(R"({"paths": [{"commands": [["L", 0, 0]]}]})");
  EXPECT_NE(e.find("paths[0].commands[0]: a path must start with M"), std::string::npos) << e;
  e = json_error(R"({"paths": [{"d": "M0 0 Lx"}]})");
  EXPECT_NE(e.find("paths[0].d: expected a number"), std::string::npos) << e;
  e = json_error(R"({"paths": [{"d": "M0 0", "commands": []}]})");
  EXPECT_NE(e.find("paths[0]: needs exactly one of"), std::string::npos) << e;
  e = json_error(R"({"paths": [{"d": "M0 0", "fill": "odd"}]})");
  EXPECT_NE(e.find("paths[0].fill:"), std::string::npos) << e;
  e = json_error(R"({"paths": [{"d": "M0 0", "color": [1, 2, 300]}]})");
  EXPECT_NE(e.find("paths[0].color[2]: expected an integer in [0, 255]"), std::string::npos) << e;
  e = json_error(R"({"paths": [{"d": "M0 0", "stroke_width": -2}]})");
  EXPECT_NE(e.find("paths[0].stroke_width: must be >= 0"), std::string::npos) << e;
  e = json_error(R"({"paths": [{"d": "M0 0", "transform": [1, 2]}]})");
  EXPECT_NE(e.find("paths[0].transform:"), std::string::npos) << e;
  e = json_error(R"({"paths": [{"commands": [["M", 0, 0], ["A", 1, 1, 0, 3, 0, 1, 1]]}]})");
  EXPECT_NE(e.find("paths[0].commands[1][4]: an arc flag must be 0 or 1"), std::string::npos) << e;
  // Unknown fields are reported, not silently dropped.
  const PathImport r = parse_path_json(
      R"({"paths": [{"d": "M0 0 L1 1", "dash": [1]}], "extra": 1})", "t.json", 10, 10);
  ASSERT_EQ(r.warnings.size(), 2u);
}

// A number beyond the range of a double is an input error naming its field.
TEST(Json, NumbersBeyondADoubleAreInputErrorsNamingTheField) {
  EXPECT_NE(json_error(R"({"paths": [{"commands": [["M", 0, 0], ["L", 1, 1e400]]}]})")
                .find("t.json: paths[0].commands[1][2]: the number 1e400 is beyond the range of "
                      "a double"),
            std::string::npos);
  EXPECT_NE(json_error(R"({"viewBox": [0, 0, 10, -1e999], "paths": []})").find("viewBox[3]"),
            std::string::npos);
}

TEST(LoadPaths, MissingFilesAndUnknownExtensions) {
  try {
    load_paths("/nonexistent/x.svg", 10, 10);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kNotFound);
  }
  test::ScratchDir dir("path_import");
  const std::string f = test::write_text(dir.file("a.txt"), "hello");
  try {
    load_paths(f, 10, 10);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), StatusCode::kInvalidArgument);
  }
}

}  // namespace
}  // namespace topovox::io
