#include "pto/server/scene_registry.h"

#include <algorithm>

#include <openssl/evp.h>

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>

namespace pto::server {

std::optional<RegistryError> checkSceneId(const std::string& id) {
  const auto bad = [](std::string message) {
    return RegistryError{RegistryErrorCode::kInvalidArgument, "scene_id", std::move(message)};
  };
  if (id.empty()) return bad("must not be empty");
  if (id.size() > kMaxSceneIdLength) {
    return bad("must have at most " + std::to_string(kMaxSceneIdLength) + " characters, has " +
               std::to_string(id.size()));
  }
  for (const char c : id) {
    const bool allowed = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') ||
                         (c >= '0' && c <= '9') || c == '_' || c == '.' || c == '-';
    if (!allowed) {
      return bad("may contain only A-Z, a-z, 0-9, '_', '.' and '-', found character code " +
                 std::to_string(static_cast<int>(static_cast<unsigned char>(c))));
    }
  }
  if (id == "." || id == "..") return bad("must not be '.' or '..'");
  return std::nullopt;
}

std::string sceneSerialization(const pto::v1::Scene& scene) {
  std::string bytes;
  {
    google::protobuf::io::StringOutputStream string_stream(&bytes);
    google::protobuf::io::CodedOutputStream coded(&string_stream);
    coded.SetSerializationDeterministic(true);
    PTO_DEMAND(scene.SerializePartialToCodedStream(&coded));
  }  // the coded stream flushes into `bytes` here
  return bytes;
}

std::string sha256Hex(const std::string& bytes) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  PTO_DEMAND(EVP_Digest(bytes.data(), bytes.size(), md, &length, EVP_sha256(), nullptr) == 1);
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  hex.reserve(2 * length);
  for (unsigned int i = 0; i < length; ++i) {
    hex.push_back(kHex[md[i] >> 4]);
    hex.push_back(kHex[md[i] & 0xf]);
  }
  return hex;
}

std::string sceneDigest(const pto::v1::Scene& scene) {
  return sha256Hex(sceneSerialization(scene));
}

std::vector<std::int64_t> VersionRetention::toDrop(
    const std::string& id, const std::vector<std::int64_t>& versions) const {
  std::vector<std::int64_t> drop;
  if (keep_versions <= 0 || static_cast<std::int64_t>(versions.size()) <= keep_versions) {
    return drop;
  }
  const std::size_t old = versions.size() - static_cast<std::size_t>(keep_versions);
  for (std::size_t i = 0; i < old; ++i) {
    if (!pinned || !pinned(id, versions[i])) drop.push_back(versions[i]);
  }
  return drop;
}

std::optional<RegistryError> checkGetArguments(const std::string& id,
                                               std::optional<std::int64_t> version) {
  if (auto bad = checkSceneId(id)) return bad;
  if (version && *version < 1) {
    return RegistryError{RegistryErrorCode::kInvalidArgument, "version",
                         "must be at least 1 (or absent for the latest), got " +
                             std::to_string(*version)};
  }
  return std::nullopt;
}

std::optional<RegistryError> checkListArguments(int& page_size, const std::string& page_token) {
  if (page_size < 0) {
    return RegistryError{RegistryErrorCode::kInvalidArgument, "page_size",
                         "must not be negative, got " + std::to_string(page_size)};
  }
  if (page_size == 0) page_size = kDefaultScenePageSize;
  page_size = std::min(page_size, kMaxScenePageSize);
  if (!page_token.empty() && checkSceneId(page_token)) {
    return RegistryError{RegistryErrorCode::kInvalidArgument, "page_token",
                         "not a token of an earlier list call"};
  }
  return std::nullopt;
}

RegistryError noSuchScene(const std::string& id) {
  return RegistryError{RegistryErrorCode::kNotFound, "scene_id", "no scene '" + id + "'"};
}

RegistryError noSuchVersion(const std::string& id, std::int64_t version, std::int64_t latest) {
  return RegistryError{RegistryErrorCode::kNotFound, "version",
                       "scene '" + id + "' has no version " + std::to_string(version) +
                           " (latest: " + std::to_string(latest) + ")"};
}

}  // namespace pto::server
