// The Rasterize RPC through a real gRPC server on 127.0.0.1: the streamed pixels (and path
// indices) equal the local raster2d::rasterize() result for paths read from the JSON path
// description, chunks stay within their byte bound, bad input is refused naming the field
// (absurd sizes before anything is allocated), and the call's deadline and cancellation stop the
// rasterizer itself.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

#include "support/service_client.h"
#include "topovox/io/path_io.h"
#include "topovox/raster2d.h"
#include "topovox/service/server.h"
#include "topovox/wire/raster.h"

namespace topovox {
namespace {

using Clock = std::chrono::steady_clock;

struct RasterRemote {
  grpc::Status status;
  v1::RasterizeHeader header;
  v1::RasterizeSummary summary;
  std::vector<raster2d::Pixel> pixels;
  std::vector<uint32_t> path_index;
  uint64_t chunks = 0;
  size_t largest_chunk_pixels = 0;
  std::string error;  // a malformed stream
};

RasterRemote rasterize_remote(v1::Voxelizer::Stub& stub, const v1::RasterizeRequest& request,
                              double deadline_s = 60, grpc::ClientContext* own = nullptr) {
  RasterRemote r;
  grpc::ClientContext local_ctx;
  grpc::ClientContext& ctx = own ? *own : local_ctx;
  client::set_deadline(ctx, deadline_s);
  wire::RasterizeStreamReader stream(request);
  r.status = client::read_rasterize(stub, ctx, request, stream);
  if (!stream.error().ok() || (r.status.ok() && !stream.finish().ok()))
    r.error = stream.error().message();
  r.header = stream.header();
  r.summary = stream.summary();
  r.chunks = stream.chunks();
  r.largest_chunk_pixels = stream.largest_chunk_pixels();
  raster2d::RasterResult result = stream.take_result();
  r.pixels = std::move(result.pixels);
  r.path_index = std::move(result.path_of_pixel);
  return r;
}

// Lines, quadratic and cubic Beziers, arcs (conics on the wire), an even-odd fill, a wide
// round-capped stroke (filled outline) and a transformed path.
const char* kPathsJson = R"({"paths": [
  {"d": "M 3.5 4 L 180 20 L 60 120 Z"},
  {"commands": [["M", 10, 140], ["Q", 90, 20, 190, 130], ["C", 150, 60, 40, 60, 12, 100]]},
  {"d": "M 100 75 A 40 25 30 1 1 140 60", "stroke_width": 0.5},
  {"d": "M 20 20 L 80 20 L 80 80 L 20 80 Z M 35 35 L 65 35 L 65 65 L 35 65 Z",
   "fill": "evenodd", "stroke": false},
  {"d": "M 120 100 C 150 140 170 90 195 145", "stroke_width": 4.5, "cap": "round"},
  {"d": "M 0 0 L 30 10 L 5 25", "transform": [1.5, 0.3, -0.2, 1.1, 140, 5]}
]})";

class Raster : public ::testing::Test {
 protected:
  void start(const service::ServerConfig& config = test::server_config()) {
    server_ = std::make_unique<service::Server>(config);
    stub_ = test::voxelizer_stub(server_->port());
  }
  static raster2d::RasterInput input(int w, int h) {
    raster2d::RasterInput in;
    in.width = w;
    in.height = h;
    in.paths = io::parse_path_json(kPathsJson, "paths.json", w, h).paths;
    return in;
  }
  void expect_still_serving() {
    v1::RasterizeRequest r = wire::raster_to_proto(input(40, 30));
    const RasterRemote rr = rasterize_remote(*stub_, r);
    EXPECT_TRUE(rr.status.ok()) << rr.status.error_message();
    EXPECT_GT(rr.pixels.size(), 0u);
  }
  std::unique_ptr<service::Server> server_;
  std::unique_ptr<v1::Voxelizer::Stub> stub_;
};

TEST_F(Raster, RemotePixelsEqualTheLocalRasterizerForEveryTarget) {
  start();
  const raster2d::RasterInput in = input(200, 150);
  for (const raster2d::Target2DInfo& info : raster2d::target2d_catalogue()) {
    const std::string what(info.name);
    raster2d::RasterOptions o;
    o.target = info.target;
    o.path_index = true;
    o.foam_seed = 7;
    o.threads = 2;
    const raster2d::RasterResult expected = raster2d::rasterize(in, o);
    ASSERT_GT(expected.pixels.size(), 500u) << what;

    v1::RasterizeRequest req = wire::raster_to_proto(in);
    req.set_target(what);
    req.mutable_options()->set_path_index(true);
    req.mutable_options()->set_seed(7);
    req.mutable_options()->set_max_chunk_bytes(1500);  // 100 pixels per chunk with the index
    const RasterRemote r = rasterize_remote(*stub_, req);
    ASSERT_TRUE(r.status.ok()) << what << ": " << r.status.error_message();
    EXPECT_TRUE(r.error.empty()) << what << ": " << r.error;
    EXPECT_EQ(r.header.width(), 200);
    EXPECT_EQ(r.header.height(), 150);
    EXPECT_EQ(r.header.target(), what);
    EXPECT_TRUE(r.pixels == expected.pixels)
        << what << ": " << r.pixels.size() << " pixels vs " << expected.pixels.size() << " locally";
    EXPECT_EQ(r.path_index, expected.path_of_pixel) << what;
    EXPECT_EQ(r.summary.pixels(), expected.pixels.size()) << what;
    EXPECT_EQ(r.summary.segments(), expected.stats.segments) << what;
    EXPECT_EQ(r.summary.chunks(), r.chunks) << what;
    EXPECT_LE(r.largest_chunk_pixels, 100u) << what;
    EXPECT_GE(r.chunks, expected.pixels.size() / 100) << what;
  }
  // Without the index and with the server's default chunk size: one chunk, no indices.
  const RasterRemote plain = rasterize_remote(*stub_, wire::raster_to_proto(in));
  ASSERT_TRUE(plain.status.ok()) << plain.status.error_message();
  raster2d::RasterOptions o;
  EXPECT_TRUE(plain.pixels == raster2d::rasterize(in, o).pixels);
  EXPECT_TRUE(plain.path_index.empty());
  EXPECT_EQ(plain.header.target(), "crosshair-2d");
}

TEST_F(Raster, BadInputIsRefusedNamingTheFieldAndAbsurdSizesBeforeAllocating) {
  start();
  const v1::RasterizeRequest good = wire::raster_to_proto(input(64, 48));
  struct Case {
    const char* name;
    std::function<void(v1::RasterizeRequest&)> spoil;
    grpc::StatusCode code;
    std::string field;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Case cases[] = {
      {"zero width", [](v1::RasterizeRequest& r) { r.set_width(0); },
       grpc::StatusCode::INVALID_ARGUMENT, "width = 0"},
      {"negative height", [](v1::RasterizeRequest& r) { r.set_height(-3); },
       grpc::StatusCode::INVALID_ARGUMENT, "height = -3"},
      {"side over the maximum", [](v1::RasterizeRequest& r) { r.set_width(70000); },
       grpc::StatusCode::INVALID_ARGUMENT, "width = 70000"},
      // 65536^2 = 2^32 pixels: a 512 MiB mask if allocated; refused from the numbers.
      {"image over the server's pixels",
       [](v1::RasterizeRequest& r) {
         r.set_width(65536);
         r.set_height(65536);
       },
       grpc::StatusCode::RESOURCE_EXHAUSTED, "--max-raster-pixels"},
      {"no paths", [](v1::RasterizeRequest& r) { r.clear_paths(); },
       grpc::StatusCode::INVALID_ARGUMENT, "paths: no paths"},
      {"NaN point", [&](v1::RasterizeRequest& r) { r.mutable_paths(1)->set_points(3, nan); },
       grpc::StatusCode::INVALID_ARGUMENT, "paths[1].points[3] is not finite"},
      {"unknown segment kind",
       [](v1::RasterizeRequest& r) { r.mutable_paths(0)->set_kinds(1, v1::SegmentKind2D(9)); },
       grpc::StatusCode::INVALID_ARGUMENT, "paths[0].kinds[1] = 9"},
      {"points missing",
       [](v1::RasterizeRequest& r) { r.mutable_paths(0)->mutable_points()->RemoveLast(); },
       grpc::StatusCode::INVALID_ARGUMENT, "paths[0].points: has"},
      {"kinds and contours disagree",
       [](v1::RasterizeRequest& r) { r.mutable_paths(0)->add_kinds(v1::SEGMENT_KIND_LINE); },
       grpc::StatusCode::INVALID_ARGUMENT, "paths[0].kinds: has"},
      {"empty contour",
       [](v1::RasterizeRequest& r) { r.mutable_paths(0)->set_contour_segments(0, 0); },
       grpc::StatusCode::INVALID_ARGUMENT, "paths[0].contour_segments[0] = 0"},
      {"conic weight zero",
       [](v1::RasterizeRequest& r) { r.mutable_paths(2)->set_conic_weights(0, 0); },
       grpc::StatusCode::INVALID_ARGUMENT, "paths[2].conic_weights[0]"},
      {"negative stroke width",
       [](v1::RasterizeRequest& r) { r.mutable_paths(4)->set_stroke_width(-1); },
       grpc::StatusCode::INVALID_ARGUMENT, "paths[4].stroke_width = -1"},
      {"unknown fill rule",
       [](v1::RasterizeRequest& r) { r.mutable_paths(3)->set_fill_rule(v1::FillRule2D(5)); },
       grpc::StatusCode::INVALID_ARGUMENT, "paths[3].fill_rule = 5"},
      {"unknown cap",
       [](v1::RasterizeRequest& r) { r.mutable_paths(4)->set_cap(v1::LineCap2D(8)); },
       grpc::StatusCode::INVALID_ARGUMENT, "paths[4].cap = 8"},
      {"coordinate far outside the image",
       [](v1::RasterizeRequest& r) { r.mutable_paths(0)->set_points(2, 1e12); },
       grpc::StatusCode::INVALID_ARGUMENT, "paths[0]"},
      {"unknown target", [](v1::RasterizeRequest& r) { r.set_target("banana"); },
       grpc::StatusCode::INVALID_ARGUMENT, "target: unknown 2D target 'banana'"},
  };
  for (const Case& c : cases) {
    v1::RasterizeRequest req = good;
    c.spoil(req);
    const auto t0 = Clock::now();
    const RasterRemote r = rasterize_remote(*stub_, req);
    EXPECT_EQ(r.status.error_code(), c.code) << c.name << ": " << r.status.error_message();
    EXPECT_NE(r.status.error_message().find(c.field), std::string::npos)
        << c.name << ": '" << r.status.error_message() << "' does not name " << c.field;
    EXPECT_EQ(r.chunks, 0u) << c.name;
    EXPECT_LT(std::chrono::duration<double>(Clock::now() - t0).count(), 2.0) << c.name;
    expect_still_serving();
  }
  // A server with a smaller pixel limit refuses what the default accepts.
  service::ServerConfig cfg = test::server_config();
  cfg.max_raster_pixels = 1000;
  start(cfg);
  const RasterRemote r = rasterize_remote(*stub_, good);
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(r.status.error_message().find("3072"), std::string::npos) << r.status.error_message();
}

// Many long wiggly centre lines over a large image: about 14 s of work on 2 cores (Release)
// unless stopped.
v1::RasterizeRequest slow_request() {
  raster2d::RasterInput in;
  in.width = in.height = 4096;
  for (int i = 0; i < 2000; ++i) {
    raster2d::Path p;
    raster2d::move_to(p, {1.0 + i, 2.0});
    for (int k = 0; k < 50; ++k)
      raster2d::cubic_to(p, {4090.0 - i, 100.0 + 13 * k}, {3.0 + i, 4000.0 - 11 * k},
                         {4000.0 - 1.7 * i, 4090.0 - 3 * k});
    in.paths.push_back(std::move(p));
  }
  return wire::raster_to_proto(in);
}

// The server's record of the first job after job `after_id` once it has stopped (a generous
// bound: the job may start late on a loaded machine, even after the client gave up).
service::JobRecord wait_for_stop(const service::Server& server, uint64_t after_id) {
  return test::wait_for_job(
      server, [&](const service::JobRecord& r) { return r.id > after_id && !r.running; }, 60,
      "the rasterizer's stop");
}

TEST_F(Raster, DeadlineAndCancellationStopTheRasterizer) {
  start();
  const v1::RasterizeRequest slow = slow_request();
  uint64_t first_id = 0;
  {
    const auto t0 = Clock::now();
    const RasterRemote r = rasterize_remote(*stub_, slow, 0.5);
    EXPECT_EQ(r.status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED)
        << r.status.error_message();
    const service::JobRecord job = wait_for_stop(*server_, 0);
    first_id = job.id;
    // gRPC cancels the call at its deadline, which may reach the token before its own clock.
    EXPECT_TRUE(job.status == "DEADLINE_EXCEEDED" || job.status == "CANCELLED")
        << job.status << r.status.error_message();
    EXPECT_LT(std::chrono::duration<double>(job.engine_stopped - t0).count(), 2.5)
        << "the rasterizer did not stop at the deadline";
  }
  {
    grpc::ClientContext ctx;
    std::thread canceller([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
      ctx.TryCancel();
    });
    const auto t0 = Clock::now();
    const RasterRemote r = rasterize_remote(*stub_, slow, 60, &ctx);
    canceller.join();
    EXPECT_EQ(r.status.error_code(), grpc::StatusCode::CANCELLED) << r.status.error_message();
    const service::JobRecord job = wait_for_stop(*server_, first_id);
    EXPECT_EQ(job.status, "CANCELLED");
    EXPECT_LT(std::chrono::duration<double>(job.engine_stopped - t0).count(), 2.5)
        << "the rasterizer did not stop on cancel";
  }
  expect_still_serving();
}

}  // namespace
}  // namespace topovox
