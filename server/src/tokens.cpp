// The token file, the authentication gate and the reload (see tokens.h).
#include "tokens.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>

#include <cctype>
#include <cerrno>
#include <climits>
#include <cstring>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <unordered_map>

#include "topovox/parse.h"
#include "topovox/status.h"

namespace topovox::service {

namespace {

constexpr const char* kMissingToken =
    "authorization: this server requires a bearer token (metadata 'authorization: Bearer "
    "TOKEN'; the clients take --token-file FILE or TOPOVOX_TOKEN)";
// Every refusal of a token that was given: the same words whatever the cause (malformed,
// unknown, revoked), so that a caller learns nothing from them.
constexpr const char* kRefusedToken = "authorization: the bearer token was not accepted";

constexpr size_t kMaxTokenChars = 4096;

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool parse_hash(const std::string& text, std::array<unsigned char, 32>* out) {
  if (text.size() != 64) return false;
  for (size_t i = 0; i < 32; ++i) {
    const int hi = hex_digit(text[2 * i]), lo = hex_digit(text[2 * i + 1]);
    if (hi < 0 || lo < 0) return false;
    (*out)[i] = static_cast<unsigned char>(hi * 16 + lo);
  }
  return true;
}

bool valid_name(const std::string& name) {
  if (name.empty() || name.size() > 64) return false;
  for (const char c : name)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '_' && c != '-')
      return false;
  return true;
}

// One `key=value` limit of a token line (its word `number`) into `limits`; throws naming the key
// or the word's place, never echoing a word that may be a misplaced token.
void parse_limit(const std::string& word, int number, TokenLimits& limits) {
  const size_t eq = word.find('=');
  const std::string key = word.substr(0, eq);
  const std::string value = eq == std::string::npos ? "" : word.substr(eq + 1);
  if (key == "max_jobs") {
    limits.max_jobs = int(parse_int(key, value, 1, 4096));
  } else if (key == "max_upload_mib") {
    limits.max_upload_bytes = uint64_t(parse_int(key, value, 0, 1 << 24)) << 20;
  } else {
    throw Error(StatusCode::kInvalidArgument, "word " + std::to_string(number) +
                                                  " is not a limit (max_jobs=N or "
                                                  "max_upload_mib=N)");
  }
}

// The token of one line (the comment already removed), or false for a blank line.
bool parse_line(const std::string& line, Token* token) {
  std::istringstream words(line);
  std::string hash;
  if (!(words >> hash)) return false;
  if (!parse_hash(hash, &token->hash))
    throw Error(StatusCode::kInvalidArgument,
                "the first word is not 64 hex digits (the SHA-256 of the token, e.g. from "
                "`printf %s TOKEN | sha256sum`)");
  if (!(words >> token->name))
    throw Error(StatusCode::kInvalidArgument, "a name must follow the hash");
  if (!valid_name(token->name))
    throw Error(StatusCode::kInvalidArgument,
                "the name (word 2) is not 1-64 characters of A-Z a-z 0-9 . _ -");
  int number = 2;
  for (std::string word; words >> word;) parse_limit(word, ++number, token->limits);
  return true;
}

std::array<unsigned char, 32> sha256(const std::string& text) {
  std::array<unsigned char, 32> digest{};
  unsigned int n = 0;
  EVP_Digest(text.data(), text.size(), digest.data(), &n, EVP_sha256(), nullptr);
  return digest;
}

// The token of an `authorization` value "Bearer TOKEN" (the scheme in any case); empty when the
// value is not one.
std::string bearer_token(const std::string& value) {
  constexpr size_t kScheme = 7;  // "Bearer "
  if (value.size() <= kScheme || value.size() > kScheme + kMaxTokenChars) return {};
  for (size_t i = 0; i < 6; ++i)
    if (std::tolower(static_cast<unsigned char>(value[i])) != "bearer"[i]) return {};
  if (value[6] != ' ') return {};
  std::string token = value.substr(kScheme);
  for (const char c : token)
    if (c <= ' ' || c > '~') return {};
  return token;
}

}  // namespace

std::vector<Token> read_token_file(const std::string& path) {
  const std::string where = "--token-file " + path;
  std::ifstream in(path);
  if (!in)
    throw Error(StatusCode::kInvalidArgument,
                where + ": cannot read it (" + std::strerror(errno) + ")");
  std::vector<Token> tokens;
  std::set<std::array<unsigned char, 32>> hashes;
  std::set<std::string> names;
  int number = 0;
  for (std::string line; std::getline(in, line);) {
    ++number;
    if (const size_t hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    Token token;
    try {
      if (!parse_line(line, &token)) continue;
      if (!hashes.insert(token.hash).second)
        throw Error(StatusCode::kInvalidArgument, "this hash is already on an earlier line");
      if (!names.insert(token.name).second)
        throw Error(StatusCode::kInvalidArgument,
                    "name '" + token.name + "' is already on an earlier line");
    } catch (const Error& e) {
      throw Error(StatusCode::kInvalidArgument,
                  where + ": line " + std::to_string(number) + ": " + e.what());
    }
    token.usage = std::make_shared<TokenUsage>();
    tokens.push_back(std::move(token));
  }
  if (in.bad())
    throw Error(StatusCode::kInvalidArgument,
                where + ": read error after line " + std::to_string(number));
  return tokens;
}

std::string Caller::log_field() const {
  return usage ? " token=" + name : std::string();
}

bool Caller::claim_job() const {
  return !usage || add_within(usage->jobs, 1, limits.max_jobs > 0 ? limits.max_jobs : INT_MAX);
}

void Caller::release_job() const {
  if (usage) --usage->jobs;
}

TokenGate::TokenGate(const std::string& path) : path_(path) {
  if (enabled()) tokens_ = std::make_shared<const std::vector<Token>>(read_token_file(path_));
}

size_t TokenGate::size() const {
  std::lock_guard lock(mutex_);
  return tokens_ ? tokens_->size() : 0;
}

grpc::Status TokenGate::check(const grpc::CallbackServerContext& context, Caller* caller) const {
  if (!enabled()) return grpc::Status::OK;
  const auto& metadata = context.client_metadata();
  const auto range = metadata.equal_range("authorization");
  if (range.first == range.second) return {grpc::StatusCode::UNAUTHENTICATED, kMissingToken};
  const grpc::Status refused(grpc::StatusCode::UNAUTHENTICATED, kRefusedToken);
  if (std::next(range.first) != range.second) return refused;  // two tokens: which one?
  const std::string token =
      bearer_token(std::string(range.first->second.data(), range.first->second.size()));
  if (token.empty()) return refused;
  const std::array<unsigned char, 32> hash = sha256(token);
  std::shared_ptr<const std::vector<Token>> tokens;
  {
    std::lock_guard lock(mutex_);
    tokens = tokens_;
  }
  // Every accepted hash is compared, each in constant time, so that the time taken says
  // nothing of which one matched or how much of one did.
  const Token* match = nullptr;
  for (const Token& t : *tokens)
    if (CRYPTO_memcmp(t.hash.data(), hash.data(), hash.size()) == 0) match = &t;
  if (!match) return refused;
  caller->name = match->name;
  caller->limits = match->limits;
  caller->usage = match->usage;
  return grpc::Status::OK;
}

TokenReload TokenGate::reload() {
  if (!enabled()) return {false, "no --token-file: nothing to reload"};
  std::vector<Token> fresh;
  try {
    fresh = read_token_file(path_);
  } catch (const Error& e) {
    return {false, std::string(e.what()) + "; the previous " + std::to_string(size()) +
                       " tokens stay accepted"};
  }
  std::lock_guard lock(mutex_);
  // A name that stays keeps its usage: its running jobs and uploads go on counting.
  std::unordered_map<std::string, std::shared_ptr<TokenUsage>> usage_of;
  for (const Token& t : *tokens_) usage_of[t.name] = t.usage;
  for (Token& t : fresh)
    if (const auto it = usage_of.find(t.name); it != usage_of.end()) t.usage = it->second;
  const size_t n = fresh.size();
  tokens_ = std::make_shared<const std::vector<Token>>(std::move(fresh));
  return {true, "--token-file " + path_ + ": reloaded, " + std::to_string(n) + " tokens"};
}

}  // namespace topovox::service
