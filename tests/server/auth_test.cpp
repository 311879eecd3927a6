// Bearer-token authentication of topovox-server: refusals before any work (the server's counters
// prove it), per-token job and upload limits, the SIGHUP reload, scene ids that do not cross
// tokens, --no-reflection, and every client (CLI over TLS, topovox-load, Python) with a token.
#include <gtest/gtest.h>

#include <cctype>
#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "support/remote_files.h"
#include "support/run_cli.h"
#include "support/scratch_dir.h"
#include "support/server_process.h"
#include "support/service_client.h"
#include "support/test_meshes.h"
#include "support/tls_certs.h"
#include "topovox/wire/content_hash.h"
#include "topovox/wire/scene.h"

namespace topovox {
namespace {

using service::ServerConfig;
using test::CmdRun;
using test::read_text;
using test::shell;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// A token file line for `token`: its SHA-256 in hex, the name, optional limits.
std::string token_line(const std::string& token, const std::string& name,
                       const std::string& limits = "") {
  return wire::content_hash(token).substr(7) + "  " + name + " " + limits + "\n";
}

constexpr const char* kTokenA = "alpha-7c1f0e9b2d";
constexpr const char* kTokenB = "bravo-55aa01c3e4";

v1::VoxelizeRequest small_request() {
  v1::VoxelizeRequest r;
  *r.mutable_scene() = wire::scene_to_proto({test::make_box({0, 0, 0}, {1, 2, 3})});
  r.mutable_grid()->set_resolution(16);
  return r;
}

// A solid box filling a 640^3 grid: far more chunk bytes than HTTP/2 flow control and the sockets
// hold, so a client that reads nothing keeps the job in progress until it cancels.
v1::VoxelizeRequest stalling_request() {
  v1::VoxelizeRequest r = small_request();
  *r.mutable_scene() = wire::scene_to_proto({test::make_box({0, 0, 0}, {1, 1, 1})});
  r.mutable_grid()->set_resolution(638);
  r.set_target("center");
  r.mutable_options()->set_tile_size(64);
  return r;
}

CmdRun cli(const std::string& args) {
  return shell(std::string(TOPOVOX_CLI) + " " + args);
}

class Auth : public ::testing::Test {
 protected:
  std::string path(const std::string& name) const { return dir_.file(name); }
  std::string write_tokens(const std::string& text, const std::string& name = "tokens") const {
    return test::write_text(path(name), text);
  }
  // The client's token file (the token itself, with a newline as editors leave it).
  std::string client_token(const std::string& token) const {
    return test::write_text(path(std::string("client-") + token), token + "\n");
  }
  // An in-process server accepting kTokenA (studio-a, `limits_a`) and kTokenB (studio-b).
  void start(ServerConfig c = test::server_config(), const std::string& limits_a = "") {
    c.token_file = write_tokens("# test tokens\n\n" + token_line(kTokenA, "studio-a", limits_a) +
                                token_line(kTokenB, "studio-b") + "   # trailing comment\n");
    server_ = std::make_unique<service::Server>(c);
  }
  // A stub whose every call carries `token` (none when empty), on a connection of its own.
  std::unique_ptr<v1::Voxelizer::Stub> stub(const std::string& token) const {
    client::ChannelOptions options;
    options.own_connection = true;
    options.tls.token = token;
    return v1::Voxelizer::NewStub(
        client::open_channel("127.0.0.1:" + std::to_string(server_->port()), options));
  }
  grpc::Status voxelize(const std::string& token, const v1::VoxelizeRequest& r) const {
    return test::voxelize_remote(*stub(token), r, 60).status;
  }
  // ListTargets with the `authorization` values given (any number, any text).
  grpc::Status list_targets(const std::vector<std::string>& authorization) const {
    grpc::ClientContext ctx;
    client::set_deadline(ctx, 30);
    for (const std::string& v : authorization) ctx.AddMetadata("authorization", v);
    v1::ListTargetsResponse response;
    return stub("")->ListTargets(&ctx, v1::ListTargetsRequest(), &response);
  }
  grpc::Status upload(const std::string& token, const std::string& bytes, std::string* id) const {
    return test::upload_scene(*stub(token), bytes, 1 << 20, id);
  }
  // A process server with `flags` and a token file accepting `tokens` (its path in *file).
  test::ServerProcess& start_process(const std::vector<std::string>& flags,
                                     const std::string& tokens, std::string* file = nullptr) {
    const std::string f =
        write_tokens(tokens, "process-tokens" + std::to_string(processes_.size()));
    if (file) *file = f;
    std::vector<std::string> all = {"--threads", "2", "--token-file", f};
    all.insert(all.end(), flags.begin(), flags.end());
    log_ = path("server" + std::to_string(processes_.size()) + ".log");
    processes_.push_back(std::make_unique<test::ServerProcess>(TOPOVOX_SERVER_BIN, all, log_));
    EXPECT_GT(processes_.back()->port(), 0) << read_text(log_);
    return *processes_.back();
  }
  // Waits (up to a generous 60 s) until the last process's log holds `part` `count` times.
  bool wait_for_log(const std::string& part, size_t count) const {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (std::chrono::steady_clock::now() < until) {
      const std::string log = read_text(log_);
      size_t n = 0;
      for (size_t at = log.find(part); at != std::string::npos; at = log.find(part, at + 1)) ++n;
      if (n >= count) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }

  test::ScratchDir dir_{"auth"};
  std::unique_ptr<service::Server> server_;
  std::vector<std::unique_ptr<test::ServerProcess>> processes_;
  std::string log_;
};

TEST_F(Auth, MissingAndRefusedTokensAreUnauthenticatedBeforeAnyWork) {
  start();
  // No token: every Voxelizer call, an upload of 3 MiB included.
  const grpc::Status missing = voxelize("", small_request());
  EXPECT_EQ(missing.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_TRUE(contains(missing.error_message(), "requires a bearer token"))
      << missing.error_message();
  std::string id;
  EXPECT_EQ(upload("", std::string(3 << 20, 'x'), &id).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(list_targets({}).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  {
    grpc::ClientContext ctx;
    client::set_deadline(ctx, 30);
    v1::RasterizeRequest r;
    r.set_width(1 << 20);
    r.set_height(1 << 20);
    auto reader = stub("")->Rasterize(&ctx, r);
    v1::RasterizeResponse m;
    while (reader->Read(&m)) {
    }
    EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::UNAUTHENTICATED);
  }
  // A token that is wrong, malformed, the hash itself, or given twice: one answer for them all,
  // which names none of them.
  const grpc::Status wrong = voxelize("charlie-not-a-token", small_request());
  EXPECT_EQ(wrong.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_FALSE(contains(wrong.error_message(), "charlie")) << wrong.error_message();
  const std::string hash_of_a = wire::content_hash(kTokenA).substr(7);
  const std::vector<std::vector<std::string>> refused = {
      {"Bearer charlie-not-a-token"},
      {"Bearer " + hash_of_a},
      {"Basic " + std::string(kTokenA)},
      {"Bearer"},
      {"Bearer two words"},
      {std::string(kTokenA)},
      {"Bearer " + std::string(kTokenA), "Bearer " + std::string(kTokenB)}};
  for (const auto& values : refused) {
    const grpc::Status s = list_targets(values);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::UNAUTHENTICATED) << values[0];
    EXPECT_EQ(s.error_message(), wrong.error_message()) << values[0];
  }
  // Counters: every refusal counted, nothing started, received or kept.
  const service::ServiceStats s = server_->stats();
  EXPECT_EQ(s.unauthenticated_calls, 5u + refused.size());
  EXPECT_EQ(s.started_jobs, 0u);
  EXPECT_EQ(s.refused_jobs, 0u);
  EXPECT_EQ(s.upload_bytes, 0u);
  EXPECT_EQ(s.cached_scenes, 0u);
  EXPECT_TRUE(s.recent.empty());
  // A known token, in any case of the scheme, is served.
  EXPECT_TRUE(voxelize(kTokenA, small_request()).ok());
  EXPECT_TRUE(list_targets({"bearer " + std::string(kTokenB)}).ok());
  EXPECT_EQ(server_->stats().started_jobs, 1u);
  EXPECT_EQ(server_->stats().unauthenticated_calls, 5u + refused.size());
}

TEST_F(Auth, ATokenAtItsJobLimitIsRefusedWhileAnotherTokenIsServed) {
  ServerConfig c = test::server_config();
  c.max_jobs = 4;
  start(c, "max_jobs=1");
  // studio-a's one job: a stream nobody reads, so it stays in progress until cancelled.
  auto stalled_stub = stub(kTokenA);
  grpc::ClientContext stalled;
  auto reader = stalled_stub->Voxelize(&stalled, stalling_request());
  v1::VoxelizeResponse header;
  ASSERT_TRUE(reader->Read(&header));
  test::wait_for_streaming(*server_);
  const grpc::Status over = voxelize(kTokenA, small_request());
  EXPECT_EQ(over.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(contains(over.error_message(), "max_jobs: this token's limit of 1"))
      << over.error_message();
  EXPECT_FALSE(contains(over.error_message(), kTokenA));
  EXPECT_EQ(server_->stats().token_limited_calls, 1u);
  // studio-b is served meanwhile, as many times as it likes.
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(voxelize(kTokenB, small_request()).ok());
  EXPECT_EQ(server_->stats().started_jobs, 4u);  // the stalled job and studio-b's three
  // Once the stalled call has ended, studio-a has its job back (the call gives it back as it
  // finishes, which the client sees at once or a moment later: polled, with a generous bound).
  stalled.TryCancel();
  while (reader->Read(&header)) {
  }
  (void)reader->Finish();
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  grpc::Status again = voxelize(kTokenA, small_request());
  while (again.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED &&
         std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    again = voxelize(kTokenA, small_request());
  }
  EXPECT_TRUE(again.ok()) << again.error_message();
}

TEST_F(Auth, AReloadAddsAndRevokesTokensAtOnceAndABadFileKeepsTheOldSet) {
  start();
  EXPECT_TRUE(voxelize(kTokenA, small_request()).ok());
  // A call of studio-a in progress when studio-a is revoked.
  auto running_stub = stub(kTokenA);
  grpc::ClientContext running;
  auto reader = running_stub->Voxelize(&running, stalling_request());
  v1::VoxelizeResponse streamed;
  ASSERT_TRUE(reader->Read(&streamed));
  const std::string charlie = "charlie-0d9e8f7a6b";
  EXPECT_EQ(voxelize(charlie, small_request()).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  // studio-a revoked, studio-c added.
  write_tokens(token_line(kTokenB, "studio-b") + token_line(charlie, "studio-c"));
  const auto [ok, message] = server_->reload_tokens();
  EXPECT_TRUE(ok) << message;
  EXPECT_TRUE(contains(message, "2 tokens")) << message;
  EXPECT_EQ(voxelize(kTokenA, small_request()).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_TRUE(voxelize(charlie, small_request()).ok());
  // The revoked token's running call goes on streaming.
  for (int i = 0; i < 20; ++i) ASSERT_TRUE(reader->Read(&streamed)) << i;
  running.TryCancel();
  while (reader->Read(&streamed)) {
  }
  EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::CANCELLED);
  // A bad file is refused naming its line; the set stays as it was.
  write_tokens(token_line(kTokenA, "studio-a") + "not-a-hash studio-x\n");
  const auto [bad_ok, bad_message] = server_->reload_tokens();
  EXPECT_FALSE(bad_ok);
  EXPECT_TRUE(contains(bad_message, "line 2")) << bad_message;
  EXPECT_TRUE(contains(bad_message, "the previous 2 tokens stay")) << bad_message;
  EXPECT_EQ(voxelize(kTokenA, small_request()).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_TRUE(voxelize(charlie, small_request()).ok());
  EXPECT_TRUE(voxelize(kTokenB, small_request()).ok());
  EXPECT_EQ(server_->stats().token_reloads, 1u);
  EXPECT_EQ(server_->stats().token_reloads_refused, 1u);
  EXPECT_EQ(server_->stats().accepted_tokens, 2u);
}

TEST_F(Auth, SighupReloadsTheTokenFileOfARunningServer) {
  std::string file;
  const test::ServerProcess& server = start_process({}, token_line(kTokenA, "studio-a"), &file);
  EXPECT_TRUE(contains(server.first_line(),
                       "topovox-server: plaintext, bearer tokens (1 accepted), listening on"))
      << server.first_line();
  const std::string run = "voxelize " + test::testdata_path("elephant.off") + " -r 12 --quiet -o " +
                          path("e.ijk") + " --server " + server.address() + " --token-file ";
  EXPECT_EQ(cli(run + client_token(kTokenA)).code, 0);
  EXPECT_EQ(cli(run + client_token(kTokenB)).code, 2);
  // studio-b replaces studio-a.
  test::write_text(file, token_line(kTokenB, "studio-b"));
  server.signal(SIGHUP);
  ASSERT_TRUE(wait_for_log("SIGHUP: --token-file " + file + ": reloaded, 1 tokens", 1))
      << read_text(log_);
  const CmdRun revoked = cli(run + client_token(kTokenA));
  EXPECT_EQ(revoked.code, 2) << revoked.output;
  EXPECT_TRUE(contains(revoked.output, "UNAUTHENTICATED") ||
              contains(revoked.output, "did not accept"))
      << revoked.output;
  EXPECT_FALSE(contains(revoked.output, kTokenA)) << revoked.output;
  EXPECT_EQ(cli(run + client_token(kTokenB)).code, 0);
  // A bad file: refused with a log line naming the file and the line; studio-b stays.
  test::write_text(file, token_line(kTokenA, "studio-a") + token_line(kTokenB, "studio-a"));
  server.signal(SIGHUP);
  ASSERT_TRUE(wait_for_log("SIGHUP: refused: --token-file " + file + ": line 2", 1))
      << read_text(log_);
  EXPECT_EQ(cli(run + client_token(kTokenB)).code, 0);
  EXPECT_EQ(cli(run + client_token(kTokenA)).code, 2);
  // The request log names the token's name, never the token.
  const std::string log = read_text(log_);
  EXPECT_TRUE(contains(log, " token=studio-b ")) << log;
  EXPECT_FALSE(contains(log, kTokenA) || contains(log, kTokenB)) << log;
}

TEST_F(Auth, SceneIdsDoNotCrossTokensUnlessScenesAreShared) {
  for (const bool shared : {false, true}) {
    ServerConfig c = test::server_config();
    c.shared_scenes = shared;
    start(c);
    const v1::Scene scene = small_request().scene();
    const std::string bytes = scene.SerializeAsString();
    std::string id;
    ASSERT_TRUE(upload(kTokenA, bytes, &id).ok());
    v1::VoxelizeRequest by_id = small_request();
    by_id.set_scene_id(id);
    EXPECT_TRUE(voxelize(kTokenA, by_id).ok());
    const grpc::Status b = voxelize(kTokenB, by_id);
    if (shared) {
      EXPECT_TRUE(b.ok()) << b.error_message();
      continue;
    }
    // studio-b hears what it would for an id nobody uploaded.
    v1::VoxelizeRequest unknown = small_request();
    unknown.set_scene_id("sha256:" + std::string(64, '0'));
    const grpc::Status nobody = voxelize(kTokenB, unknown);
    EXPECT_EQ(b.error_code(), grpc::StatusCode::NOT_FOUND);
    EXPECT_EQ(nobody.error_code(), grpc::StatusCode::NOT_FOUND);
    // The same text but for the id's digits (which the message may shorten).
    auto without_digits = [](std::string m) {
      for (size_t at = m.find("sha256:"); at != std::string::npos; at = m.find("sha256:", at + 1))
        for (size_t i = at + 7; i < m.size() && std::isxdigit(static_cast<unsigned char>(m[i]));
             ++i)
          m[i] = '0';
      return m;
    };
    EXPECT_EQ(without_digits(b.error_message()), without_digits(nobody.error_message()));
    EXPECT_EQ(b.error_message().size(), nobody.error_message().size());
    // The same bytes uploaded by studio-b are its own copy.
    std::string id_b;
    ASSERT_TRUE(upload(kTokenB, bytes, &id_b).ok());
    EXPECT_EQ(id_b, id);
    EXPECT_TRUE(voxelize(kTokenB, by_id).ok());
    EXPECT_EQ(server_->stats().cached_scenes, 2u);
  }
}

TEST_F(Auth, UploadLimitsPerTokenRefuseOrEvictOnlyThatTokensScenes) {
  // studio-a may hold 1 MiB; a token with max_upload_mib=0 may not upload at all.
  ServerConfig c = test::server_config();
  c.token_file = write_tokens(token_line(kTokenA, "studio-a", "max_upload_mib=1") +
                              token_line(kTokenB, "studio-b") +
                              token_line("inline-only-1234", "studio-i", "max_upload_mib=0"));
  server_ = std::make_unique<service::Server>(c);
  std::string id;
  const std::string box_bytes = small_request().scene().SerializeAsString();
  const grpc::Status denied = upload("inline-only-1234", box_bytes, &id);
  EXPECT_EQ(denied.error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_TRUE(contains(denied.error_message(), "max_upload_mib=0")) << denied.error_message();
  EXPECT_TRUE(voxelize("inline-only-1234", small_request()).ok());  // inline scenes still go
  EXPECT_EQ(server_->stats().permission_denied_calls, 1u);
  // Over 1 MiB in one upload: refused while it arrives, its bytes released.
  const grpc::Status over = upload(kTokenA, std::string((1 << 20) + 4096, 'x'), &id);
  EXPECT_EQ(over.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(contains(over.error_message(), "max_upload_mib")) << over.error_message();
  EXPECT_EQ(server_->stats().upload_bytes, 0u);
  // Two scenes of ~0.6 MiB each: the second evicts studio-a's first, never studio-b's.
  // n unit boxes side by side: 12 n triangles.
  auto scene_of = [](int n) {
    const Mesh box = test::make_box({0, 0, 0}, {1, 1, 1});
    Mesh many;
    for (int i = 0; i < n; ++i) {
      const uint32_t base = uint32_t(many.positions.size() / 3);
      for (size_t k = 0; k < box.positions.size(); ++k)
        many.positions.push_back(box.positions[k] + (k % 3 == 0 ? 2.0f * float(i) : 0.0f));
      for (const uint32_t v : box.triangles) many.triangles.push_back(base + v);
    }
    return wire::scene_to_proto({many}).SerializeAsString();
  };
  std::string b_id, a1, a2;
  ASSERT_TRUE(upload(kTokenB, scene_of(10), &b_id).ok());
  const uint64_t per_box = server_->stats().cached_bytes / 10;
  const int boxes = int((uint64_t{6} << 20) / 10 / per_box);  // ~0.6 MiB of cached geometry
  ASSERT_TRUE(upload(kTokenA, scene_of(boxes), &a1).ok());
  ASSERT_TRUE(upload(kTokenA, scene_of(boxes + 1), &a2).ok());
  EXPECT_EQ(server_->stats().cached_scenes, 2u);  // studio-b's and studio-a's newest
  v1::VoxelizeRequest r = small_request();
  r.set_scene_id(a1);
  EXPECT_EQ(voxelize(kTokenA, r).error_code(), grpc::StatusCode::NOT_FOUND);
  r.set_scene_id(a2);
  EXPECT_TRUE(voxelize(kTokenA, r).ok());
  r.set_scene_id(b_id);
  EXPECT_TRUE(voxelize(kTokenB, r).ok());
}

TEST_F(Auth, AMalformedTokenFileStopsTheServerNamingTheFileAndTheLine) {
  const std::string good = token_line(kTokenA, "studio-a");
  const struct {
    std::string text, message;
  } cases[] = {
      {good + "abc studio-b\n", ":line 2: the first word is not 64 hex digits"},
      {good + token_line(kTokenB, ""), ":line 2: a name must follow the hash"},
      {good + token_line(kTokenB, "studio a"), ":line 2:"},
      {good + token_line(kTokenB, "studio/b"), ":line 2: the name (word 2) is not"},
      {"\n# c\n" + good + token_line(kTokenA, "studio-b"), ":line 4: this hash is already"},
      {good + token_line(kTokenB, "studio-a"), ":line 2: name 'studio-a' is already"},
      {token_line(kTokenA, "studio-a", "max_jobs=0"), ":line 1: max_jobs"},
      {token_line(kTokenA, "studio-a", "max_jobs=1 max_cpus=2"), ":line 1: word 4 is not a limit"},
  };
  int n = 0;
  for (const auto& c : cases) {
    const std::string file = write_tokens(c.text, "bad" + std::to_string(n++));
    const CmdRun r = shell(std::string("timeout 20 ") + TOPOVOX_SERVER_BIN +
                           " --listen 127.0.0.1:0 --token-file " + file);
    EXPECT_EQ(r.code, 2) << c.text << r.output;
    std::string expected = c.message;
    expected.replace(0, 1, "--token-file " + file + ": ");
    EXPECT_TRUE(contains(r.output, expected)) << expected << "\n" << r.output;
    EXPECT_FALSE(contains(r.output, "listening on")) << r.output;
    EXPECT_FALSE(contains(r.output, "studio/b") || contains(r.output, "max_cpus")) << r.output;
  }
  const CmdRun empty_flag = shell(std::string("TOPOVOX_SERVER_TOKEN_FILE= timeout 20 ") +
                                  TOPOVOX_SERVER_BIN + " --listen 127.0.0.1:0");
  EXPECT_EQ(empty_flag.code, 2) << empty_flag.output;
  EXPECT_TRUE(contains(empty_flag.output, "TOPOVOX_SERVER_TOKEN_FILE")) << empty_flag.output;
  const CmdRun missing = shell(std::string("timeout 20 ") + TOPOVOX_SERVER_BIN +
                               " --listen 127.0.0.1:0 --token-file " + path("none"));
  EXPECT_EQ(missing.code, 2);
  EXPECT_TRUE(contains(missing.output, "--token-file " + path("none") + ": cannot read it"))
      << missing.output;
}

TEST_F(Auth, HealthAndReflectionStayOpenAndNoReflectionTurnsReflectionOff) {
  const std::string script = test::write_text(
      path("reflect.py"),
      "import sys\n"
      "sys.path.insert(0, sys.argv[1])\n"
      "import grpc, reflection_pb2 as r, reflection_pb2_grpc as g\n"
      "stub = g.ServerReflectionStub(grpc.insecure_channel(sys.argv[2]))\n"
      "reply = "
      "next(stub.ServerReflectionInfo(iter([r.ServerReflectionRequest(list_services='')])))\n"
      "print(' '.join(s.name for s in reply.list_services_response.service))\n");
  const std::string reflect = "/usr/bin/python3 " + script + " " + TOPOVOX_PYTHON_STUBS + " ";
  const test::ServerProcess& open = start_process({}, token_line(kTokenA, "studio-a"));
  const CmdRun listed = shell(reflect + open.address());
  EXPECT_EQ(listed.code, 0) << listed.output;
  EXPECT_TRUE(contains(listed.output, "topovox.v1.Voxelizer")) << listed.output;
  EXPECT_EQ(cli("health --server " + open.address()).code, 0);  // no token needed
  for (const std::vector<std::string>& flags :
       {std::vector<std::string>{"--no-reflection"}, std::vector<std::string>{}}) {
    if (flags.empty()) setenv("TOPOVOX_SERVER_NO_REFLECTION", "1", 1);
    const test::ServerProcess& closed = start_process(flags, token_line(kTokenA, "studio-a"));
    unsetenv("TOPOVOX_SERVER_NO_REFLECTION");
    const CmdRun refused = shell(reflect + closed.address());
    EXPECT_NE(refused.code, 0) << refused.output;
    EXPECT_TRUE(contains(refused.output, "UNIMPLEMENTED")) << refused.output;
    const CmdRun health = cli("health --server " + closed.address());
    EXPECT_EQ(health.code, 0) << health.output;
    EXPECT_TRUE(contains(health.output, "SERVING")) << health.output;
  }
}

TEST_F(Auth, TheRemoteCliWithTlsAndATokenWritesTheLocalRunsBytes) {
  test::ScratchDir cert_dir("auth_certs");
  const test::TestCertificates certs(cert_dir.path().string());
  ASSERT_TRUE(certs.ok()) << certs.log();
  const test::ServerProcess& server =
      start_process(certs.server_flags(), token_line(kTokenA, "studio-a"));
  EXPECT_TRUE(contains(server.first_line(), "TLS, bearer tokens (1 accepted), listening on"))
      << server.first_line();
  const std::string tls = " --server " + server.address() + " --tls-ca " + certs.pem("ca");
  const std::string token = " --token-file " + client_token(kTokenA);
  test::expect_remote_files_equal_local(
      dir_.path().string(), test::testdata_path("fandisk.off") + " --resolution 28 --quiet",
      {tls + token, tls + token + " --upload", tls + token + " --shards 2"});
  // TOPOVOX_TOKEN instead of the file; without either the run is refused, exit 2.
  const std::string run = "voxelize " + test::testdata_path("elephant.off") + " -r 12 --quiet -o " +
                          path("env.ijk") + tls;
  const CmdRun env = shell(std::string("TOPOVOX_TOKEN=") + kTokenA + " " + TOPOVOX_CLI + " " + run);
  EXPECT_EQ(env.code, 0) << env.output;
  const CmdRun none = cli(run);
  EXPECT_EQ(none.code, 2) << none.output;
  EXPECT_TRUE(contains(none.output, "requires a bearer token")) << none.output;
  const CmdRun rasterize =
      cli("rasterize " +
          test::write_text(path("p.svg"),
                           R"(<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10">)"
                           R"(<path d="M1 1 L9 3 L4 8 Z" fill="black"/></svg>)") +
          " --size 20 --quiet -o " + path("p.txt") + tls + token);
  EXPECT_EQ(rasterize.code, 0) << rasterize.output;
}

TEST_F(Auth, TheClientsRefuseABadTokenFileNamingItAndNeverPrintTheToken) {
  const std::string empty = test::write_text(path("empty-token"), "\n\n");
  const std::string spaced = test::write_text(path("spaced-token"), "two words-secret\n");
  const std::string mesh = test::testdata_path("elephant.off");
  const std::string run = "voxelize " + mesh + " -o " + path("x.ijk") + " --server 127.0.0.1:1";
  const struct {
    std::string args, message;
  } cases[] = {
      {run + " --token-file " + path("none"), "--token-file " + path("none") + ": cannot read"},
      {run + " --token-file " + empty, "--token-file " + empty + ": holds no token"},
      {run + " --token-file " + spaced, "--token-file " + spaced + ": the token may only"},
      {"voxelize " + mesh + " -o " + path("x.ijk") + " --token-file " + empty,
       "--token-file: only with --server"},
  };
  for (const auto& c : cases) {
    const CmdRun r = cli(c.args);
    EXPECT_EQ(r.code, 2) << c.args << "\n" << r.output;
    EXPECT_TRUE(contains(r.output, c.message)) << r.output;
    EXPECT_FALSE(contains(r.output, "words-secret")) << r.output;
  }
}

TEST_F(Auth, TheLoadGeneratorAndThePythonClientSendTheirToken) {
  const test::ServerProcess& server = start_process({}, token_line(kTokenA, "studio-a"));
  const std::string load = std::string(TOPOVOX_LOAD_BIN) + " --quiet --server " + server.address() +
                           " --total 10 --concurrency 2 --resolution 8";
  const CmdRun ok = shell(load + " --token-file " + client_token(kTokenA));
  EXPECT_EQ(ok.code, 0) << ok.output;
  EXPECT_TRUE(contains(ok.output, "status  OK ")) << ok.output;
  const CmdRun refused = shell(load);
  EXPECT_NE(refused.code, 0) << refused.output;
  EXPECT_TRUE(contains(refused.output, "requires a bearer token")) << refused.output;
  EXPECT_FALSE(contains(refused.output, "status  OK ")) << refused.output;

  const std::string mesh = test::write_text(
      path("tetrahedron.off"),
      "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  const std::string python = std::string("/usr/bin/python3 ") + TOPOVOX_PYTHON_CLIENT +
                             " --stubs " + TOPOVOX_PYTHON_STUBS + " --server " + server.address() +
                             " " + mesh + " --resolution 16 -o " + path("py.ijk");
  for (const std::string& how :
       {" --token-file " + client_token(kTokenA), std::string(" --upload"), std::string()}) {
    const bool env = how == " --upload";  // by id, the token from the environment
    const CmdRun py =
        shell((env ? std::string("TOPOVOX_TOKEN=") + kTokenA + " " : std::string()) + python + how);
    if (how.empty()) {
      EXPECT_EQ(py.code, 2) << py.output;
      EXPECT_TRUE(contains(py.output, "UNAUTHENTICATED")) << py.output;
      continue;
    }
    ASSERT_EQ(py.code, 0) << py.output;
    const CmdRun cpp = cli("voxelize " + mesh + " --resolution 16 --quiet -o " + path("cpp.ijk"));
    ASSERT_EQ(cpp.code, 0) << cpp.output;
    EXPECT_EQ(read_text(path("py.ijk")), read_text(path("cpp.ijk"))) << how;
  }
}

}  // namespace
}  // namespace topovox
