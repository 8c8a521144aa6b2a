#include "pto/server/bearer_auth.h"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string_view>
#include <utility>

#include <openssl/crypto.h>

#include "pto/server/scene_registry.h"

namespace pto::server {
namespace {

constexpr std::string_view kWhitespace = " \t\r\n\v\f";
constexpr std::string_view kScheme = "bearer";

std::string_view trim(std::string_view text) {
  const auto first = text.find_first_not_of(kWhitespace);
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(kWhitespace);
  return text.substr(first, last - first + 1);
}

bool holdsWhitespace(std::string_view token) {
  return token.find_first_of(kWhitespace) != std::string_view::npos;
}

bool equalsIgnoringCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto lower = [](char c) {
      return c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c;
    };
    if (lower(a[i]) != lower(b[i])) return false;
  }
  return true;
}

grpc::Status unauthenticated(const char* message) {
  return {grpc::StatusCode::UNAUTHENTICATED, message};
}

}  // namespace

BearerTokenAuthenticator BearerTokenAuthenticator::fromFile(const std::string& path) {
  const std::string where = "token file '" + path + "'";
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(where + ": cannot read (" + std::strerror(errno) + ")");
  std::vector<std::string> tokens;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const std::string_view token = trim(line);
    if (token.empty() || token.front() == '#') continue;
    if (holdsWhitespace(token)) {
      throw std::runtime_error(where + ": line " + std::to_string(number) +
                               ": a token must not contain whitespace");
    }
    tokens.emplace_back(token);
  }
  if (in.bad()) throw std::runtime_error(where + ": cannot read");
  if (tokens.empty()) throw std::runtime_error(where + ": holds no token");
  return BearerTokenAuthenticator(std::move(tokens));
}

BearerTokenAuthenticator::BearerTokenAuthenticator(std::vector<std::string> tokens) {
  if (tokens.empty()) throw std::invalid_argument("bearer tokens: at least one is required");
  digests_.reserve(tokens.size());
  for (std::size_t i = 0; i < tokens.size(); ++i) {
    if (tokens[i].empty() || holdsWhitespace(tokens[i])) {
      throw std::invalid_argument("bearer tokens[" + std::to_string(i) +
                                  "]: must be non-empty and without whitespace");
    }
    digests_.push_back(sha256Hex(tokens[i]));
  }
}

grpc::Status BearerTokenAuthenticator::check(
    const std::multimap<grpc::string_ref, grpc::string_ref>& client_metadata) const {
  static constexpr const char* kMissing = "authorization: missing bearer token";
  static constexpr const char* kMalformed = "authorization: expected 'Bearer <token>'";

  const auto entry = client_metadata.find("authorization");
  if (entry == client_metadata.end()) return unauthenticated(kMissing);
  const std::string_view value = trim({entry->second.data(), entry->second.size()});
  if (value.empty()) return unauthenticated(kMissing);
  if (value.size() < kScheme.size() ||
      !equalsIgnoringCase(value.substr(0, kScheme.size()), kScheme)) {
    return unauthenticated(kMalformed);
  }
  const std::string_view rest = value.substr(kScheme.size());
  if (rest.empty()) return unauthenticated(kMissing);  // "Bearer" alone
  if (rest.front() != ' ' && rest.front() != '\t') return unauthenticated(kMalformed);
  const std::string_view token = trim(rest);
  if (holdsWhitespace(token)) return unauthenticated(kMalformed);

  // Compare with every digest, without stopping at a match, so the time does not depend on
  // which token (if any) matched.
  const std::string digest = sha256Hex(std::string(token));
  bool known = false;
  for (const std::string& candidate : digests_) {
    known |= CRYPTO_memcmp(candidate.data(), digest.data(), digest.size()) == 0;
  }
  return known ? grpc::Status::OK : unauthenticated("authorization: unknown token");
}

}  // namespace pto::server
