#include "pto/server/bearer_auth.h"

#include <unistd.h>

#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace pto::server {
namespace {

namespace fs = std::filesystem;

// A file with `contents` in a fresh temporary folder, removed with it.
class TokenFile {
 public:
  explicit TokenFile(const std::string& contents)
      : dir_(fs::temp_directory_path() / ("pto_bearer_auth_test_" + std::to_string(::getpid()) +
                                          "_" + std::to_string(counter_++))) {
    fs::create_directories(dir_);
    std::ofstream(path(), std::ios::binary) << contents;
  }
  TokenFile(const TokenFile&) = delete;
  TokenFile& operator=(const TokenFile&) = delete;
  ~TokenFile() { fs::remove_all(dir_); }

  [[nodiscard]] std::string path() const { return (dir_ / "tokens").string(); }

 private:
  static inline int counter_ = 0;
  fs::path dir_;
};

// The message of the std::runtime_error that fromFile(path) throws.
std::string loadError(const std::string& path) {
  try {
    (void)BearerTokenAuthenticator::fromFile(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no error)";
}

// check() on metadata holding `authorization` (or no authorization entry when nullptr). The
// strings stay alive in `storage_` for the string_refs.
class Metadata {
 public:
  explicit Metadata(const char* authorization) {
    add("user-agent", "grpc-c++/test");
    if (authorization != nullptr) add("authorization", authorization);
  }

  [[nodiscard]] grpc::Status checkWith(const BearerTokenAuthenticator& auth) const {
    return auth.check(map_);
  }

 private:
  void add(const std::string& key, const std::string& value) {
    const std::string& k = storage_.emplace_back(key);
    const std::string& v = storage_.emplace_back(value);
    map_.emplace(grpc::string_ref(k), grpc::string_ref(v));
  }

  std::deque<std::string> storage_;  // stable addresses
  std::multimap<grpc::string_ref, grpc::string_ref> map_;
};

grpc::Status check(const BearerTokenAuthenticator& auth, const char* authorization) {
  return Metadata(authorization).checkWith(auth);
}

TEST(BearerTokenAuthenticatorTest, ParsesTokenFile) {
  const TokenFile file(
      "# tokens for pto-server\n"
      "\n"
      "  alpha-token  \n"
      "beta.token\r\n"
      "   # an indented comment\n"
      "\t\r\n"
      "gamma_token");  // no final line feed
  const auto auth = BearerTokenAuthenticator::fromFile(file.path());
  EXPECT_EQ(auth.tokenCount(), 3U);
  EXPECT_TRUE(check(auth, "Bearer alpha-token").ok());
  EXPECT_TRUE(check(auth, "Bearer beta.token").ok());
  EXPECT_TRUE(check(auth, "Bearer gamma_token").ok());
  EXPECT_EQ(check(auth, "Bearer # tokens for pto-server").error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
}

TEST(BearerTokenAuthenticatorTest, FileWithoutTokensFailsNamingThePath) {
  for (const std::string contents : {"", "\n\n", "# only a comment\n   \n"}) {
    const TokenFile file(contents);
    EXPECT_EQ(loadError(file.path()), "token file '" + file.path() + "': holds no token");
  }
}

TEST(BearerTokenAuthenticatorTest, MissingFileFailsNamingThePath) {
  const std::string path = "/nonexistent/pto/tokens";
  const std::string message = loadError(path);
  EXPECT_EQ(message.rfind("token file '" + path + "': cannot read", 0), 0U) << message;
}

TEST(BearerTokenAuthenticatorTest, TokenWithWhitespaceFailsNamingTheLine) {
  const TokenFile file("good\n# comment\nnot good\n");
  EXPECT_EQ(loadError(file.path()),
            "token file '" + file.path() + "': line 3: a token must not contain whitespace");
}

TEST(BearerTokenAuthenticatorTest, ConstructorRejectsEmptyTokens) {
  using Tokens = std::vector<std::string>;
  EXPECT_THROW((void)BearerTokenAuthenticator(Tokens{}), std::invalid_argument);
  EXPECT_THROW((void)BearerTokenAuthenticator(Tokens{"ok", ""}), std::invalid_argument);
  EXPECT_THROW((void)BearerTokenAuthenticator(Tokens{"a b"}), std::invalid_argument);
}

TEST(BearerTokenAuthenticatorTest, AcceptsAKnownToken) {
  const BearerTokenAuthenticator auth({"s3cret", "other"});
  EXPECT_TRUE(check(auth, "Bearer s3cret").ok());
  EXPECT_TRUE(check(auth, "Bearer other").ok());
  EXPECT_TRUE(check(auth, "bearer s3cret").ok());     // the scheme is case-insensitive
  EXPECT_TRUE(check(auth, "Bearer   s3cret ").ok());  // spaces around the token
}

TEST(BearerTokenAuthenticatorTest, RejectsMissingToken) {
  const BearerTokenAuthenticator auth({"s3cret"});
  for (const char* authorization :
       {static_cast<const char*>(nullptr), "", "  ", "Bearer", "Bearer   "}) {
    const grpc::Status status = check(auth, authorization);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_EQ(status.error_message(), "authorization: missing bearer token")
        << (authorization != nullptr ? authorization : "(none)");
  }
}

TEST(BearerTokenAuthenticatorTest, RejectsOtherSchemesAndShapes) {
  const BearerTokenAuthenticator auth({"s3cret"});
  for (const char* authorization :
       {"s3cret", "Basic czNjcmV0", "Bearers3cret", "Bearer s3cret extra", "Token s3cret"}) {
    const grpc::Status status = check(auth, authorization);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_EQ(status.error_message(), "authorization: expected 'Bearer <token>'") << authorization;
  }
}

TEST(BearerTokenAuthenticatorTest, RejectsUnknownTokenWithoutEchoingIt) {
  const BearerTokenAuthenticator auth({"s3cret"});
  for (const char* authorization : {"Bearer s3cre", "Bearer s3cret2", "Bearer S3CRET"}) {
    const grpc::Status status = check(auth, authorization);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_EQ(status.error_message(), "authorization: unknown token") << authorization;
  }
}

}  // namespace
}  // namespace pto::server
