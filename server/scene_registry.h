#pragma once

// The scene registry of the planning service: named, versioned wire-format scenes
// (pto.v1.Scene). An interface, so that a shared store can be added beside the embedded ones
// (InMemorySceneRegistry for tests, FileSceneRegistry for the server).
//
// The registry stores what it is given: it does not validate scene *content*. The service
// validates a scene (sceneFromProto + core::validateScene) before it calls put(), so that the
// registry stays free of core and of the engine's rules, and a store can be shared by servers of
// different versions. The registry checks only what it owns: the id, the version, paging.
//
// Versions are per id, start at 1 and only grow, also across remove(): a removed id that is put
// again continues after its last version, so (id, version) never names two different scenes.
// Every version stays readable until the id is removed, or until it falls out of the retention
// (VersionRetention: the latest `keep_versions` of each id are kept, and any older version that
// is pinned, e.g. by a queued or running job; the latest is always kept). Scenes are handed out as
// shared_ptr<const Scene>: a job holding one is never disturbed by a later put or remove.

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "pto/core/base/check.h"
#include "pto/v1/scene.pb.h"

namespace pto::server {

/// Why a registry call did not succeed.
enum class RegistryErrorCode {
  kInvalidArgument,  ///< A bad id, version, page size or page token (`field` names it).
  kNotFound,         ///< No such id, or no such version of it (`field` names which).
  kStorage,          ///< The store failed (disk full, read-only, ...); the message names the path.
};

/// An expected failure. `field` is the request field at fault ("scene_id", "version",
/// "page_size", "page_token"), or "data_dir" for storage failures.
struct RegistryError {
  RegistryErrorCode code = RegistryErrorCode::kInvalidArgument;
  std::string field;
  std::string message;

  /// "field: message".
  [[nodiscard]] std::string toString() const { return field + ": " + message; }
};

/// A value or a RegistryError. Reading the value of an error (or the error of a value) is misuse
/// and aborts.
template <typename T>
class [[nodiscard]] RegistryResult {
 public:
  RegistryResult(T value) : state_(std::move(value)) {}                  // NOLINT: implicit
  RegistryResult(RegistryError error) : state_(std::move(error)) {}      // NOLINT: implicit

  [[nodiscard]] bool ok() const { return state_.index() == 0; }
  explicit operator bool() const { return ok(); }

  [[nodiscard]] const T& value() const& {
    PTO_DEMAND(ok());
    return std::get<0>(state_);
  }
  [[nodiscard]] T& value() & {
    PTO_DEMAND(ok());
    return std::get<0>(state_);
  }
  [[nodiscard]] T&& value() && {
    PTO_DEMAND(ok());
    return std::get<0>(std::move(state_));
  }
  [[nodiscard]] const RegistryError& error() const {
    PTO_DEMAND(!ok());
    return std::get<1>(state_);
  }

 private:
  std::variant<T, RegistryError> state_;
};

/// One stored version of a scene.
struct SceneRecord {
  std::string id;
  std::int64_t version = 0;  ///< 1, 2, ... per id.
  std::string digest;        ///< SHA-256 (lower-case hex) of sceneSerialization(scene).
  std::chrono::system_clock::time_point created;
};

/// A record with its scene. The scene is immutable and shared: keep the pointer as long as needed.
struct StoredScene {
  SceneRecord record;
  std::shared_ptr<const pto::v1::Scene> scene;
};

/// One page of list(): the latest version of each live id, ordered by id (byte order).
struct ScenePage {
  std::vector<SceneRecord> records;
  std::string next_page_token;  ///< Empty on the last page.
};

/// Paging limits of list().
inline constexpr int kDefaultScenePageSize = 100;  ///< Used for page_size 0.
inline constexpr int kMaxScenePageSize = 1000;     ///< Larger page sizes are clamped to this.
/// Ids: 1 to 128 characters from [A-Za-z0-9_.-], and not "." or "..".
inline constexpr std::size_t kMaxSceneIdLength = 128;

/// Which versions of an id a registry keeps (set once, before the registry is shared).
struct VersionRetention {
  /// The latest this many versions of each id are kept; 0 keeps every version. --keep-versions.
  std::int64_t keep_versions = 0;
  /// Older versions for which this returns true are kept too (null: none is pinned). Called
  /// under the registry's lock: it must not call the registry.
  std::function<bool(const std::string& id, std::int64_t version)> pinned;

  /// The versions of `versions` (ascending, live) to drop now under this retention.
  [[nodiscard]] std::vector<std::int64_t> toDrop(const std::string& id,
                                                 const std::vector<std::int64_t>& versions) const;
};

/// The registry interface. Implementations are thread safe: every method may be called from any
/// thread at any time.
class SceneRegistry {
 public:
  SceneRegistry() = default;
  virtual ~SceneRegistry() = default;
  SceneRegistry(const SceneRegistry&) = delete;
  SceneRegistry& operator=(const SceneRegistry&) = delete;
  SceneRegistry(SceneRegistry&&) = delete;
  SceneRegistry& operator=(SceneRegistry&&) = delete;

  /// Stores `scene` as the next version of `id` (creating the id if needed) and returns its
  /// record. The scene is stored as given (its own `id` field is not touched). Errors:
  /// kInvalidArgument "scene_id"; kStorage. On error nothing changes.
  [[nodiscard]] virtual RegistryResult<SceneRecord> put(const std::string& id,
                                                        const pto::v1::Scene& scene) = 0;

  /// The given version of `id`, or its latest when `version` is empty. Errors: kInvalidArgument
  /// "scene_id" or "version" (below 1); kNotFound "scene_id" (no such id) or "version".
  [[nodiscard]] virtual RegistryResult<StoredScene> get(
      const std::string& id, std::optional<std::int64_t> version = std::nullopt) const = 0;

  /// Up to `page_size` records (0: kDefaultScenePageSize; clamped to kMaxScenePageSize) after
  /// `page_token` (empty: from the start; otherwise a next_page_token of an earlier call). The
  /// order is stable, and ids put or removed between calls never make a page repeat or skip an
  /// id that existed throughout. Errors: kInvalidArgument "page_size" (negative), "page_token".
  [[nodiscard]] virtual RegistryResult<ScenePage> list(int page_size,
                                                       const std::string& page_token) const = 0;

  /// Removes `id` with all its versions; true if it existed. Errors: kInvalidArgument
  /// "scene_id"; kStorage (then nothing changes).
  [[nodiscard]] virtual RegistryResult<bool> remove(const std::string& id) = 0;

  /// Number of scene ids that have a readable version.
  [[nodiscard]] virtual std::size_t size() const = 0;

  /// Sets the retention that every later put() applies to its id (after storing the new
  /// version). Call before the registry is shared between threads.
  void setRetention(VersionRetention retention) { retention_ = std::move(retention); }

 protected:
  [[nodiscard]] const VersionRetention& retention() const { return retention_; }

 private:
  VersionRetention retention_;
};

/// The error for a bad id (field "scene_id"), or nothing when `id` is acceptable.
[[nodiscard]] std::optional<RegistryError> checkSceneId(const std::string& id);

/// get()'s argument checks: the id, and a version of at least 1 when given.
[[nodiscard]] std::optional<RegistryError> checkGetArguments(
    const std::string& id, std::optional<std::int64_t> version);

/// list()'s argument checks; on success `page_size` is what the page may hold (0 becomes
/// kDefaultScenePageSize, larger ones kMaxScenePageSize). The token is an id (the last of the
/// previous page) or empty.
[[nodiscard]] std::optional<RegistryError> checkListArguments(int& page_size,
                                                              const std::string& page_token);

/// get()'s kNotFound errors: no live id ("scene_id"), or no such version of it ("version").
[[nodiscard]] RegistryError noSuchScene(const std::string& id);
[[nodiscard]] RegistryError noSuchVersion(const std::string& id, std::int64_t version,
                                          std::int64_t latest);

/// The deterministic binary serialization of `scene` (map entries sorted), the bytes a digest is
/// taken of and that FileSceneRegistry stores.
[[nodiscard]] std::string sceneSerialization(const pto::v1::Scene& scene);

/// Lower-case hex SHA-256 of `bytes`.
[[nodiscard]] std::string sha256Hex(const std::string& bytes);

/// sha256Hex(sceneSerialization(scene)).
[[nodiscard]] std::string sceneDigest(const pto::v1::Scene& scene);

}  // namespace pto::server
