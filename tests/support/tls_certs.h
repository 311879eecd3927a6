// Test certificates made at test time with the openssl CLI (never committed): a CA, a server
// certificate it signed for 127.0.0.1 and localhost, one for another name only, a client
// certificate, and an unrelated second CA with a client certificate of its own.
#pragma once

#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <vector>

#include "support/run_cli.h"

namespace topovox::test {

class TestCertificates {
 public:
  // Writes everything into `dir` (an existing, empty scratch directory). ok() says whether openssl
  // made every file; its output is in log().
  explicit TestCertificates(const std::string& dir) : dir_(dir) {
    // EC P-256 keys: generated in milliseconds, unlike RSA.
    const std::string key = " -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes";
    const std::string script =
        "set -e\n"
        "ca() { openssl req -x509" +
        key +
        " -keyout $1.key -out $1.pem -days 2 "
        "-subj /CN=$1 -addext basicConstraints=critical,CA:TRUE "
        "-addext keyUsage=critical,keyCertSign,cRLSign; }\n"
        "leaf() { openssl req" +
        key +
        " -keyout $2.key -out $2.csr -subj /CN=$2\n"
        "  printf '%s\\n' \"$3\" > $2.ext\n"
        "  openssl x509 -req -in $2.csr -CA $1.pem -CAkey $1.key -CAcreateserial -days 2 "
        "-out $2.pem -extfile $2.ext; }\n"
        "ca ca; ca other-ca\n"
        "leaf ca server 'subjectAltName=IP:127.0.0.1,DNS:localhost'\n"
        "leaf ca named-server 'subjectAltName=DNS:topovox.internal'\n"
        "leaf ca client 'extendedKeyUsage=clientAuth'\n"
        "leaf other-ca stranger 'extendedKeyUsage=clientAuth'\n";
    std::ofstream(dir + "/make-certificates.sh") << script;
    const CmdRun r = shell("cd '" + dir + "' && bash make-certificates.sh");
    ok_ = r.code == 0;
    log_ = r.output;
  }
  bool ok() const { return ok_; }
  const std::string& log() const { return log_; }
  // The PEM file of `name` (ca, other-ca, server, named-server, client, stranger): .pem is the
  // certificate, .key its key.
  std::string pem(const std::string& name) const { return dir_ + "/" + name + ".pem"; }
  std::string key(const std::string& name) const { return dir_ + "/" + name + ".key"; }
  // The server flags for a certificate `name`.
  std::vector<std::string> server_flags(const std::string& name = "server") const {
    return {"--tls-cert", pem(name), "--tls-key", key(name)};
  }

 private:
  std::string dir_, log_;
  bool ok_ = false;
};

}  // namespace topovox::test
