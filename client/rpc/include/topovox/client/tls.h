// The clients' transport security and identity: the PEM files of --tls-ca/--tls-cert/--tls-key and
// the bearer token of --token-file (or TOPOVOX_TOKEN) read once, and the gRPC channel credentials
// made from them (one place for the CLI, sharding, topovox-load).
#pragma once

#include <grpcpp/grpcpp.h>

#include <memory>
#include <string>

namespace topovox::client {

struct TlsCredentials {
  std::string ca_pem;             // the server is verified against this CA; empty: plaintext
  std::string cert_pem, key_pem;  // a client certificate for mutual TLS (optional)
  std::string server_name;        // the name checked in the server's certificate; empty: the
                                  // target's host
  // The bearer token sent as `authorization: Bearer TOKEN` on every call of the channels made
  // with these credentials (open_channel); empty: none. Never printed.
  std::string token;
  bool enabled() const { return !ca_pem.empty(); }
};

// Reads the files given to --tls-ca, --tls-cert, --tls-key (empty: not given). --tls-ca turns
// TLS on; --tls-cert and --tls-key go together and, like --tls-server-name, need --tls-ca.
// Throws Error(kInvalidArgument) naming the flag and the file (unreadable, or no PEM block of
// the kind expected).
TlsCredentials load_tls(const std::string& ca_file, const std::string& cert_file,
                        const std::string& key_file, const std::string& server_name);

// The bearer token: the content of `token_file` (--token-file; the token itself, surrounding
// whitespace dropped) when given, else the environment's TOPOVOX_TOKEN, else none. Throws
// Error(kInvalidArgument) naming the flag or the variable (an unreadable or empty file, a token
// with spaces or control characters); the token never appears in a message.
std::string load_token(const std::string& token_file);

// load_tls and load_token together: what every channel of a client needs.
TlsCredentials load_credentials(const std::string& ca_file, const std::string& cert_file,
                                const std::string& key_file, const std::string& server_name,
                                const std::string& token_file);

// SSL channel credentials for an enabled `tls`, else insecure ones.
std::shared_ptr<grpc::ChannelCredentials> channel_credentials(const TlsCredentials& tls);

// A failed call's message with a hint when the failure is likely the transport's security: a TLS
// handshake that failed (wrong CA, a plaintext server, a refused client certificate) or a
// plaintext client whose connection a TLS server closed.
std::string explain_transport(const grpc::Status& status, const TlsCredentials& tls);

}  // namespace topovox::client
