// Client TLS: PEM files read with errors naming their flag, and the channel credentials (tls.h).
#include "topovox/client/tls.h"

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "topovox/status.h"

namespace topovox::client {

namespace {

[[noreturn]] void usage_error(const std::string& message) {
  throw Error(StatusCode::kInvalidArgument, message);
}

// The whole text of the file given by `flag`; an unreadable file is an error naming both.
std::string read_text(const std::string& flag, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) usage_error(flag + " " + path + ": cannot read it (" + std::strerror(errno) + ")");
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The file's text; it must hold a "-----BEGIN <marker>" block (the full parse is gRPC's, at the
// handshake; this catches a wrong or empty file with a message naming the flag).
std::string read_pem(const std::string& flag, const std::string& path, const std::string& marker,
                     const std::string& what) {
  const std::string pem = read_text(flag, path);
  const size_t begin = pem.find("-----BEGIN ");
  if (begin == std::string::npos || pem.find(marker, begin) == std::string::npos)
    usage_error(flag + " " + path + ": not a PEM " + what);
  return pem;
}

}  // namespace

TlsCredentials load_tls(const std::string& ca_file, const std::string& cert_file,
                        const std::string& key_file, const std::string& server_name) {
  if (cert_file.empty() != key_file.empty())
    usage_error("--tls-cert and --tls-key go together (the client's certificate and its key)");
  if (ca_file.empty() && !cert_file.empty())
    usage_error("--tls-cert: only with --tls-ca (the CA that signed the server's certificate)");
  if (ca_file.empty() && !server_name.empty()) usage_error("--tls-server-name: only with --tls-ca");
  TlsCredentials tls;
  if (ca_file.empty()) return tls;
  tls.ca_pem = read_pem("--tls-ca", ca_file, "CERTIFICATE-----", "certificate");
  if (!cert_file.empty()) {
    tls.cert_pem = read_pem("--tls-cert", cert_file, "CERTIFICATE-----", "certificate");
    tls.key_pem = read_pem("--tls-key", key_file, "PRIVATE KEY-----", "private key");
  }
  tls.server_name = server_name;
  return tls;
}

std::string load_token(const std::string& token_file) {
  std::string token, source = "TOPOVOX_TOKEN";
  if (!token_file.empty()) {
    source = "--token-file " + token_file;
    token = read_text("--token-file", token_file);
  } else if (const char* env = std::getenv("TOPOVOX_TOKEN")) {
    token = env;
  } else {
    return {};
  }
  const char* const kSpace = " \t\n\r";
  token.erase(token.find_last_not_of(kSpace) + 1);  // npos + 1 == 0: all space
  token.erase(0, token.find_first_not_of(kSpace));
  if (token.empty()) usage_error(source + ": holds no token");
  for (const char c : token)
    if (c <= ' ' || c > '~')
      usage_error(source + ": the token may only hold printable ASCII without spaces");
  if (token.size() > 4096) usage_error(source + ": the token is longer than 4096 characters");
  return token;
}

TlsCredentials load_credentials(const std::string& ca_file, const std::string& cert_file,
                                const std::string& key_file, const std::string& server_name,
                                const std::string& token_file) {
  TlsCredentials credentials = load_tls(ca_file, cert_file, key_file, server_name);
  credentials.token = load_token(token_file);
  return credentials;
}

std::shared_ptr<grpc::ChannelCredentials> channel_credentials(const TlsCredentials& tls) {
  if (!tls.enabled()) return grpc::InsecureChannelCredentials();
  grpc::SslCredentialsOptions options;
  options.pem_root_certs = tls.ca_pem;
  options.pem_private_key = tls.key_pem;
  options.pem_cert_chain = tls.cert_pem;
  return grpc::SslCredentials(options);
}

std::string explain_transport(const grpc::Status& status, const TlsCredentials& tls) {
  const std::string& m = status.error_message();
  if (status.error_code() != grpc::StatusCode::UNAVAILABLE) return m;
  const bool handshake = m.find("andshake") != std::string::npos ||
                         m.find("SSL") != std::string::npos || m.find("ssl") != std::string::npos;
  // With TLS 1.3 the client's side of the handshake ends before the server checks the client's
  // certificate: a refused (or missing) one shows as a closed connection.
  const bool closed = m.find("Socket closed") != std::string::npos;
  if (tls.enabled() && handshake)
    return m +
           " (TLS handshake failed: is the server speaking TLS with a certificate signed by "
           "--tls-ca, for this name (--tls-server-name)?)";
  if (tls.enabled() && closed)
    return m +
           " (the server closed the TLS connection: if it requires a client certificate, "
           "give --tls-cert and --tls-key signed by its CA)";
  if (!tls.enabled() && closed) return m + " (if the server speaks TLS, give --tls-ca)";
  return m;
}

}  // namespace topovox::client
