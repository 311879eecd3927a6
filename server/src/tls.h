// The server's transport security: the PEM files of --tls-cert/--tls-key/--tls-client-ca read and
// checked before listening, the gRPC credentials made from them, and the loopback rule for
// plaintext.
#pragma once

#include <memory>
#include <string>

#include "topovox/service/server.h"

namespace grpc {
class ServerCredentials;
}

namespace topovox::service {

struct TlsFiles {
  std::string cert, key, client_ca;  // paths as given; all empty: plaintext
};

// Reads the files into config.tls_*_pem and checks them with OpenSSL: the certificate chain
// parses, the key parses and belongs to the first certificate, the client CA is a certificate.
// Throws Error(kInvalidArgument) naming the flag and the file (an unreadable file, bad PEM, a
// key of another certificate, a flag without its partner).
void load_tls_files(const TlsFiles& files, ServerConfig& config);

// TLS credentials when config.tls_cert_pem is set (client certificates required and verified
// against tls_client_ca_pem when that is set), else insecure ones.
std::shared_ptr<grpc::ServerCredentials> server_credentials(const ServerConfig& config);

// Whether the host of `listen` (HOST:PORT, [V6]:PORT) is a loopback address: 127.0.0.0/8, ::1
// (also as ::ffff:127.x.y.z) or "localhost"; a unix: socket counts as local too. An empty host
// or a wildcard (0.0.0.0, ::) is not.
bool is_loopback_listen(const std::string& listen);

}  // namespace topovox::service
