// Server TLS: PEM files checked with OpenSSL before listening, gRPC SSL server credentials, and
// which listen addresses count as loopback (see tls.h).
#include "tls.h"

#include <arpa/inet.h>
#include <grpcpp/security/server_credentials.h>
#include <openssl/bio.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/x509.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "topovox/status.h"

namespace topovox::service {

namespace {

[[noreturn]] void bad(const std::string& flag, const std::string& path, const std::string& why) {
  throw Error(StatusCode::kInvalidArgument, flag + " " + path + ": " + why);
}

std::string read_pem_file(const std::string& flag, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) bad(flag, path, std::string("cannot read it (") + std::strerror(errno) + ")");
  std::stringstream text;
  text << in.rdbuf();
  if (text.str().empty()) bad(flag, path, "the file is empty");
  return text.str();
}

struct BioDeleter {
  void operator()(BIO* b) const { BIO_free(b); }
};
struct X509Deleter {
  void operator()(X509* x) const { X509_free(x); }
};
struct KeyDeleter {
  void operator()(EVP_PKEY* k) const { EVP_PKEY_free(k); }
};
using Bio = std::unique_ptr<BIO, BioDeleter>;
using Certificate = std::unique_ptr<X509, X509Deleter>;
using PrivateKey = std::unique_ptr<EVP_PKEY, KeyDeleter>;

Bio memory_bio(const std::string& pem) {
  return Bio(BIO_new_mem_buf(pem.data(), int(pem.size())));
}

// The first certificate of `pem`; every further block must parse too (a chain).
Certificate first_certificate(const std::string& flag, const std::string& path,
                              const std::string& pem) {
  Bio bio = memory_bio(pem);
  Certificate first(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
  if (!first)
    bad(flag, path, "not a PEM certificate (no -----BEGIN CERTIFICATE----- block parses)");
  while (Certificate next{PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr)}) {
  }
  return first;
}

}  // namespace

void load_tls_files(const TlsFiles& files, ServerConfig& config) {
  if (files.cert.empty() != files.key.empty())
    throw Error(StatusCode::kInvalidArgument,
                "--tls-cert and --tls-key go together (the server's certificate and its key)");
  if (!files.client_ca.empty() && files.cert.empty())
    throw Error(StatusCode::kInvalidArgument,
                "--tls-client-ca: only with --tls-cert and --tls-key (mutual TLS)");
  if (files.cert.empty()) return;
  config.tls_cert_pem = read_pem_file("--tls-cert", files.cert);
  config.tls_key_pem = read_pem_file("--tls-key", files.key);
  const Certificate cert = first_certificate("--tls-cert", files.cert, config.tls_cert_pem);
  Bio key_bio = memory_bio(config.tls_key_pem);
  const PrivateKey key(PEM_read_bio_PrivateKey(key_bio.get(), nullptr, nullptr, nullptr));
  if (!key) bad("--tls-key", files.key, "not an unencrypted PEM private key");
  if (X509_check_private_key(cert.get(), key.get()) != 1)
    bad("--tls-key", files.key, "is not the key of --tls-cert " + files.cert);
  if (!files.client_ca.empty()) {
    config.tls_client_ca_pem = read_pem_file("--tls-client-ca", files.client_ca);
    first_certificate("--tls-client-ca", files.client_ca, config.tls_client_ca_pem);
  }
}

std::shared_ptr<grpc::ServerCredentials> server_credentials(const ServerConfig& config) {
  if (config.tls_cert_pem.empty()) return grpc::InsecureServerCredentials();
  grpc::SslServerCredentialsOptions options(
      config.tls_client_ca_pem.empty()
          ? GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE
          : GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY);
  options.pem_root_certs = config.tls_client_ca_pem;
  options.pem_key_cert_pairs.push_back({config.tls_key_pem, config.tls_cert_pem});
  return grpc::SslServerCredentials(options);
}

bool is_loopback_listen(const std::string& listen) {
  if (listen.rfind("unix:", 0) == 0 || listen.rfind("unix-abstract:", 0) == 0) return true;
  std::string host;
  if (!listen.empty() && listen[0] == '[') {
    host = listen.substr(1, listen.find(']') - 1);
  } else {
    host = listen.substr(0, listen.rfind(':'));
  }
  std::transform(host.begin(), host.end(), host.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  if (host == "localhost") return true;
  in_addr v4{};
  if (inet_pton(AF_INET, host.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;
  in6_addr v6{};
  if (inet_pton(AF_INET6, host.c_str(), &v6) != 1) return false;
  if (IN6_IS_ADDR_LOOPBACK(&v6)) return true;
  return IN6_IS_ADDR_V4MAPPED(&v6) && v6.s6_addr[12] == 127;
}

}  // namespace topovox::service
