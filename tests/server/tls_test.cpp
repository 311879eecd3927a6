// TLS between topovox-server and every client (the CLI's remote runs, sharding, health,
// topovox-load, the Python client), with certificates made at test time by the openssl CLI:
// the right CA gives the local run's bytes, everything else is refused with a clear message.
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "support/remote_files.h"
#include "support/run_cli.h"
#include "support/scratch_dir.h"
#include "support/server_process.h"
#include "support/test_meshes.h"
#include "support/tls_certs.h"

namespace topovox {
namespace {

using test::CmdRun;
using test::read_text;
using test::shell;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

CmdRun cli(const std::string& args) {
  return shell(std::string(TOPOVOX_CLI) + " " + args);
}

class Tls : public ::testing::Test {
 protected:
  // One set of certificates for the suite (openssl takes a while on a loaded machine).
  static void SetUpTestSuite() {
    cert_dir_ = new test::ScratchDir("tls_certs");
    shared_certs_ = new test::TestCertificates(cert_dir_->path().string());
  }
  static void TearDownTestSuite() {
    delete shared_certs_;
    delete cert_dir_;
    shared_certs_ = nullptr;
    cert_dir_ = nullptr;
  }
  void SetUp() override { ASSERT_TRUE(certs_.ok()) << certs_.log(); }
  // A server started with `flags` (its --listen is 127.0.0.1:0).
  test::ServerProcess& start(const std::vector<std::string>& flags) {
    std::vector<std::string> all = {"--threads", "2", "--quiet"};
    all.insert(all.end(), flags.begin(), flags.end());
    const std::string log = dir_.file("server" + std::to_string(servers_.size()) + ".log");
    servers_.push_back(std::make_unique<test::ServerProcess>(TOPOVOX_SERVER_BIN, all, log));
    EXPECT_GT(servers_.back()->port(), 0) << read_text(log);
    return *servers_.back();
  }
  // `topovox-server flags...` run to its exit (for the refusals before listening).
  static CmdRun server_refusal(const std::string& flags) {
    return shell(std::string("timeout 20 ") + TOPOVOX_SERVER_BIN + " " + flags);
  }
  std::string ca_flags(const std::string& ca = "ca") const { return " --tls-ca " + certs_.pem(ca); }
  std::string client_cert_flags(const std::string& name = "client") const {
    return " --tls-cert " + certs_.pem(name) + " --tls-key " + certs_.key(name);
  }
  std::string path(const std::string& name) const { return dir_.file(name); }
  std::vector<std::string> mutual_flags() const {
    std::vector<std::string> flags = certs_.server_flags();
    flags.insert(flags.end(), {"--tls-client-ca", certs_.pem("ca")});
    return flags;
  }
  // A small closed mesh for the Python client (its exact OFF reader is slow on big meshes).
  std::string tetrahedron() const {
    return test::write_text(path("tetrahedron.off"),
                            "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n"
                            "3 0 3 2\n3 1 2 3\n");
  }

  static test::ScratchDir* cert_dir_;
  static test::TestCertificates* shared_certs_;
  const test::TestCertificates& certs_ = *shared_certs_;
  test::ScratchDir dir_{"tls"};
  std::vector<std::unique_ptr<test::ServerProcess>> servers_;
};

test::ScratchDir* Tls::cert_dir_ = nullptr;
test::TestCertificates* Tls::shared_certs_ = nullptr;

using test::expect_remote_files_equal_local;

TEST_F(Tls, RemoteCliWithTheRightCaWritesTheLocalRunsBytesWithAttributes) {
  const test::ServerProcess& server = start(certs_.server_flags());
  const std::string flags = test::testdata_path("fandisk.off") +
                            " --resolution 28 --attributes material,normal,primitive --quiet";
  // Inline, and by id (UploadScene over TLS).
  expect_remote_files_equal_local(dir_.path().string(), flags,
                                  {" --server " + server.address() + ca_flags(),
                                   " --upload --server " + server.address() + ca_flags()});
}

TEST_F(Tls, ShardsOverTwoTlsServersMergeIntoTheLocalRunsBytes) {
  const test::ServerProcess& a = start(certs_.server_flags());
  const test::ServerProcess& b = start(certs_.server_flags());
  expect_remote_files_equal_local(
      dir_.path().string(),
      test::testdata_path("fandisk.off") + " --resolution 64 --tile 16 --quiet",
      {" --server " + a.address() + "," + b.address() + " --shards 3" + ca_flags()});
}

TEST_F(Tls, AWrongCaIsRefusedUnavailableSayingTheHandshakeFailed) {
  const test::ServerProcess& server = start(certs_.server_flags());
  const CmdRun r = cli("health --server " + server.address() + ca_flags("other-ca"));
  EXPECT_NE(r.code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "UNAVAILABLE") || contains(r.output, "unavailable")) << r.output;
  EXPECT_TRUE(contains(r.output, "TLS handshake failed")) << r.output;
  const CmdRun v = cli("voxelize " + test::testdata_path("elephant.off") + " -r 16 -o " +
                       path("x.ijk") + " --server " + server.address() + ca_flags("other-ca"));
  EXPECT_NE(v.code, 0) << v.output;
  EXPECT_TRUE(contains(v.output, "TLS handshake failed")) << v.output;
  EXPECT_FALSE(std::filesystem::exists(path("x.ijk")));
}

TEST_F(Tls, APlaintextClientOfATlsServerFailsAndIsToldToGiveTheCa) {
  const test::ServerProcess& server = start(certs_.server_flags());
  const CmdRun r = cli("health --timeout 10 --server " + server.address());
  EXPECT_NE(r.code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "unavailable")) << r.output;
  EXPECT_TRUE(contains(r.output, "if the server speaks TLS, give --tls-ca")) << r.output;
}

TEST_F(Tls, ATlsClientOfAPlaintextServerFailsSayingTheHandshakeFailed) {
  const test::ServerProcess& server = start({});
  const CmdRun r = cli("health --server " + server.address() + ca_flags());
  EXPECT_NE(r.code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "TLS handshake failed")) << r.output;
  // The same server answers a plaintext client.
  EXPECT_EQ(cli("health --server " + server.address()).code, 0);
}

TEST_F(Tls, MutualTlsRefusesClientsWithoutACertificateOfItsCaAndAcceptsOneWith) {
  const test::ServerProcess& server = start(mutual_flags());
  const std::string health = "health --server " + server.address() + ca_flags();
  for (const std::string& refused : {health, health + client_cert_flags("stranger")}) {
    const CmdRun r = cli(refused);
    EXPECT_NE(r.code, 0) << r.output;
    // TLS 1.3: the server refuses after the client's side of the handshake, closing the
    // connection; the client may also read the server's alert as a failed handshake.
    EXPECT_TRUE(contains(r.output, "requires a client certificate") ||
                contains(r.output, "TLS handshake failed"))
        << r.output;
  }
  const CmdRun ok = cli(health + client_cert_flags());
  EXPECT_EQ(ok.code, 0) << ok.output;
  EXPECT_TRUE(contains(ok.output, "SERVING")) << ok.output;
}

TEST_F(Tls, MutualTlsWithTheClientCertificateWritesTheLocalRunsBytes) {
  const test::ServerProcess& server = start(mutual_flags());
  expect_remote_files_equal_local(
      dir_.path().string(), test::testdata_path("elephant.off") + " --resolution 32 --quiet",
      {" --server " + server.address() + ca_flags() + client_cert_flags()});
}

TEST_F(Tls, TheStartUpLineNamesTheMode) {
  EXPECT_TRUE(
      contains(start({}).first_line(), "topovox-server: plaintext, listening on 127.0.0.1:"));
  EXPECT_TRUE(contains(start(certs_.server_flags()).first_line(),
                       "topovox-server: TLS, listening on 127.0.0.1:"));
  EXPECT_TRUE(contains(start(mutual_flags()).first_line(),
                       "topovox-server: TLS (mutual), listening on 127.0.0.1:"));
}

TEST_F(Tls, PlaintextOnANonLoopbackAddressIsRefused) {
  for (const char* listen : {"0.0.0.0:0", "[::]:0", "10.1.2.3:0", "myhost:0"}) {
    const CmdRun r = server_refusal(std::string("--listen ") + listen);
    EXPECT_EQ(r.code, 2) << listen << ": " << r.output;
    EXPECT_TRUE(contains(r.output, "plaintext on a non-loopback address is refused")) << r.output;
    EXPECT_TRUE(contains(r.output, "--tls-cert") && contains(r.output, "--insecure")) << r.output;
  }
  const CmdRun bad_env = server_refusal("--listen 0.0.0.0:0 --insecure=maybe");
  EXPECT_EQ(bad_env.code, 2);
  EXPECT_TRUE(contains(bad_env.output, "--insecure: 'maybe'")) << bad_env.output;
}

TEST_F(Tls, PlaintextServesOnLoopbackAndOnAWildcardOnlyWithInsecureOrTls) {
  // Loopback addresses serve plaintext without --insecure; a wildcard does with it (flag or
  // environment) or with TLS.
  for (const char* listen : {"127.0.0.2:0", "localhost:0", "[::1]:0"}) {
    test::ServerProcess s(TOPOVOX_SERVER_BIN, {"--listen", listen}, path("loopback.log"));
    EXPECT_GT(s.port(), 0) << listen << ": " << read_text(path("loopback.log"));
  }
  const test::ServerProcess& insecure = start({"--listen", "0.0.0.0:0", "--insecure"});
  EXPECT_EQ(cli("health --server " + insecure.address()).code, 0);
  const test::ServerProcess& tls = start({"--listen", "0.0.0.0:0", "--tls-cert",
                                          certs_.pem("server"), "--tls-key", certs_.key("server")});
  EXPECT_EQ(cli("health --server " + tls.address() + ca_flags()).code, 0);
  // The environment's form, as the Docker image sets it (the child inherits it).
  setenv("TOPOVOX_SERVER_INSECURE", "1", 1);
  const test::ServerProcess& env = start({"--listen", "0.0.0.0:0"});
  unsetenv("TOPOVOX_SERVER_INSECURE");
  EXPECT_TRUE(contains(env.first_line(), "plaintext, listening on 0.0.0.0:")) << env.first_line();
}

// Flags that must be refused (exit 2) with a message containing `message`.
struct Refusal {
  std::string flags, message;
};

// Runs `command` + each refusal's flags: exit 2 and the message, nothing served.
void expect_refusals(const std::string& command, const std::vector<Refusal>& refusals) {
  for (const Refusal& c : refusals) {
    const CmdRun r = shell(command + " " + c.flags);
    EXPECT_EQ(r.code, 2) << c.flags << ": " << r.output;
    EXPECT_TRUE(contains(r.output, c.message)) << c.flags << ": " << r.output;
    EXPECT_FALSE(contains(r.output, "listening on") || contains(r.output, "SERVING")) << r.output;
  }
}

TEST_F(Tls, TheServerExitsTwoOnBadPemFilesAndCombinationsNamingTheFlagAndFile) {
  const std::string garbage = test::write_text(path("garbage.pem"), "not a certificate\n");
  const std::string cert = certs_.pem("server"), key = certs_.key("server");
  expect_refusals(
      std::string("timeout 20 ") + TOPOVOX_SERVER_BIN + " --listen 127.0.0.1:0",
      {{"--tls-cert " + path("missing.pem") + " --tls-key " + key,
        "--tls-cert " + path("missing.pem") + ": cannot read it"},
       {"--tls-cert " + cert + " --tls-key " + path("missing.key"),
        "--tls-key " + path("missing.key") + ": cannot read it"},
       {"--tls-cert " + garbage + " --tls-key " + key, "--tls-cert " + garbage + ": not a PEM"},
       {"--tls-cert " + cert + " --tls-key " + garbage, "--tls-key " + garbage + ": not"},
       {"--tls-cert " + cert + " --tls-key " + certs_.key("client"),
        "--tls-key " + certs_.key("client") + ": is not the key of --tls-cert"},
       {"--tls-cert " + cert + " --tls-key " + key + " --tls-client-ca " + garbage,
        "--tls-client-ca " + garbage + ": not a PEM"},
       {"--tls-cert " + cert, "--tls-cert and --tls-key go together"},
       {"--tls-client-ca " + certs_.pem("ca"), "--tls-client-ca: only with --tls-cert"},
       {"--max-connection-age-seconds -1", "--max-connection-age-seconds"}});
}

TEST_F(Tls, TheClientsRefuseBadTlsFilesAndCombinationsNamingTheFlag) {
  const std::string garbage = test::write_text(path("garbage.pem"), "not a certificate\n");
  const std::string cert = certs_.pem("server"), key = certs_.key("server");
  expect_refusals(
      std::string(TOPOVOX_CLI) + " health --server 127.0.0.1:1",
      {{"--tls-ca " + path("missing.pem"), "--tls-ca " + path("missing.pem") + ": cannot read it"},
       {"--tls-ca " + garbage, "--tls-ca " + garbage + ": not a PEM certificate"},
       {"--tls-ca " + cert + " --tls-cert " + cert, "--tls-cert and --tls-key go together"},
       {"--tls-cert " + cert + " --tls-key " + key, "--tls-cert: only with --tls-ca"},
       {"--tls-ca " + cert + " --tls-cert " + cert + " --tls-key " + garbage,
        "--tls-key " + garbage + ": not a PEM private key"}});
  expect_refusals(std::string(TOPOVOX_CLI) + " voxelize " + test::testdata_path("elephant.off") +
                      " -o " + path("x.ijk"),
                  {{"--tls-ca " + cert, "only with --server"}});
}

TEST_F(Tls, TheServerNameFlagChecksTheCertificateForThatName) {
  const test::ServerProcess& server = start(certs_.server_flags("named-server"));
  const std::string health = "health --server " + server.address() + ca_flags();
  EXPECT_NE(cli(health).code, 0);
  const CmdRun ok = cli(health + " --tls-server-name topovox.internal");
  EXPECT_EQ(ok.code, 0) << ok.output;
}

TEST_F(Tls, HealthWithoutServerAsksWhereTheServerListensInThisEnvironment) {
  const test::ServerProcess& server = start(certs_.server_flags());
  const std::string port = std::to_string(server.port());
  for (const std::string& env :
       {"TOPOVOX_SERVER_LISTEN=0.0.0.0:" + port, "TOPOVOX_SERVER_LISTEN=127.0.0.1:" + port,
        "TOPOVOX_SERVER_PORT=" + port}) {
    const CmdRun r = shell(env + " " + TOPOVOX_CLI + " health" + ca_flags());
    EXPECT_EQ(r.code, 0) << env << ": " << r.output;
    EXPECT_TRUE(contains(r.output, "127.0.0.1:" + port + ": SERVING")) << r.output;
  }
}

TEST_F(Tls, TheRemoteRasterizeRunsOverTls) {
  const test::ServerProcess& server = start(certs_.server_flags());
  const std::string svg = test::write_text(
      path("p.svg"),
      R"(<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10"><path d="M1 1 L9 3 L4 8 Z" fill="black"/></svg>)");
  const CmdRun local = cli("rasterize " + svg + " --size 40 -o " + path("local.txt") + " --quiet");
  ASSERT_EQ(local.code, 0) << local.output;
  const CmdRun remote = cli("rasterize " + svg + " --size 40 -o " + path("remote.txt") +
                            " --quiet --server " + server.address() + ca_flags());
  ASSERT_EQ(remote.code, 0) << remote.output;
  EXPECT_EQ(read_text(path("local.txt")), read_text(path("remote.txt")));
  EXPECT_FALSE(read_text(path("local.txt")).empty());
}

TEST_F(Tls, ThePythonClientWithTheCaDecodesTheCliVoxels) {
  const test::ServerProcess& server = start(certs_.server_flags());
  const std::string mesh = tetrahedron();
  const CmdRun py = shell(std::string("/usr/bin/python3 ") + TOPOVOX_PYTHON_CLIENT + " --stubs " +
                          TOPOVOX_PYTHON_STUBS + " --server " + server.address() + " " + mesh +
                          " --resolution 16 -o " + path("py.ijk") + ca_flags());
  ASSERT_EQ(py.code, 0) << py.output;
  const CmdRun cpp = cli("voxelize " + mesh + " --resolution 16 --quiet -o " + path("cpp.ijk"));
  ASSERT_EQ(cpp.code, 0) << cpp.output;
  EXPECT_EQ(read_text(path("py.ijk")), read_text(path("cpp.ijk")));
}

TEST_F(Tls, ThePythonClientWithAnotherCaFailsUnavailable) {
  const test::ServerProcess& server = start(certs_.server_flags());
  const std::string mesh = tetrahedron();
  const CmdRun wrong =
      shell(std::string("/usr/bin/python3 ") + TOPOVOX_PYTHON_CLIENT + " --stubs " +
            TOPOVOX_PYTHON_STUBS + " --server " + server.address() + " " + mesh +
            " --resolution 16 -o " + path("py2.ijk") + ca_flags("other-ca"));
  EXPECT_EQ(wrong.code, 2) << wrong.output;
  EXPECT_TRUE(contains(wrong.output, "UNAVAILABLE")) << wrong.output;
}

TEST_F(Tls, TheLoadGeneratorRunsAShortScenarioOverMutualTls) {
  const test::ServerProcess& server = start(mutual_flags());
  const std::string load = std::string(TOPOVOX_LOAD_BIN) + " --quiet --server " + server.address() +
                           " --total 20 --concurrency 2 --resolution 8";
  const CmdRun ok = shell(load + ca_flags() + client_cert_flags());
  EXPECT_EQ(ok.code, 0) << ok.output;
  EXPECT_TRUE(contains(ok.output, "20")) << ok.output;
  const CmdRun refused = shell(load + ca_flags());
  EXPECT_NE(refused.code, 0) << refused.output;
}

TEST_F(Tls, CallsOutliveTheMaximumConnectionAgeWithoutFailing) {
  // topovox-load keeps its channels for the whole run; the server closes each connection after
  // 1 s (GOAWAY, with --drain-seconds of grace for its calls), so over 3 s every channel
  // reconnects at least once, and no call may fail for it.
  const test::ServerProcess& server =
      start({"--max-connection-age-seconds", "1", "--drain-seconds", "30"});
  const CmdRun r = shell(std::string(TOPOVOX_LOAD_BIN) + " --quiet --server " + server.address() +
                         " --duration 3 --concurrency 2 --resolution 8");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "status  OK ")) << r.output;
  EXPECT_FALSE(contains(r.output, "error x")) << r.output;
}

}  // namespace
}  // namespace topovox
