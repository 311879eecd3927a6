// SHA-256 content hashes (OpenSSL) as scene ids.
#include "topovox/wire/content_hash.h"

#include <openssl/evp.h>

#include "topovox/status.h"

namespace topovox::wire {

std::string content_hash(std::string_view bytes) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  if (!EVP_Digest(bytes.data(), bytes.size(), digest, &len, EVP_sha256(), nullptr))
    throw Error(StatusCode::kInternal, "sha256 failed");
  static const char* hex = "0123456789abcdef";
  std::string out = "sha256:";
  for (unsigned int i = 0; i < len; ++i) {
    out += hex[digest[i] >> 4];
    out += hex[digest[i] & 15];
  }
  return out;
}

}  // namespace topovox::wire
