#pragma once

// Bearer token authentication for the gRPC services: a call passes when its "authorization"
// metadata is "Bearer <token>" with one of the configured tokens.
//
// Only SHA-256 digests of the tokens are kept, and a presented token is compared with every one
// of them in constant time (the digests all have the same length), so neither the time a check
// takes nor a memory dump tells a token. Status messages never repeat the presented token.

#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include <grpcpp/support/status.h>
#include <grpcpp/support/string_ref.h>

namespace pto::server {

/// Immutable once built, so check() is thread safe. Copyable and movable.
class BearerTokenAuthenticator {
 public:
  /// Loads tokens from a file: one per line, surrounding whitespace (and a CR of CRLF endings)
  /// trimmed, blank lines and lines starting with '#' ignored. Throws std::runtime_error naming
  /// the path when the file cannot be read, when a token holds whitespace (naming the line), or
  /// when it holds no token.
  [[nodiscard]] static BearerTokenAuthenticator fromFile(const std::string& path);

  /// Throws std::invalid_argument when `tokens` is empty or a token is empty or holds whitespace.
  explicit BearerTokenAuthenticator(std::vector<std::string> tokens);

  /// OK when the call's "authorization" metadata (the first, if there are several) is
  /// "Bearer <token>" (the scheme in any case) with a known token; otherwise UNAUTHENTICATED with
  /// "authorization: missing bearer token" (no metadata, or no token after the scheme),
  /// "authorization: expected 'Bearer <token>'" or "authorization: unknown token".
  [[nodiscard]] grpc::Status check(
      const std::multimap<grpc::string_ref, grpc::string_ref>& client_metadata) const;

  [[nodiscard]] std::size_t tokenCount() const { return digests_.size(); }

 private:
  std::vector<std::string> digests_;  ///< hex SHA-256 of each token
};

}  // namespace pto::server
