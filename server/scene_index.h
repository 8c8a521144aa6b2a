#pragma once

// The bookkeeping shared by the embedded registries: ids, versions, paging. Not thread safe: its
// owner locks.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "pto/server/scene_registry.h"

namespace pto::server::internal {

class SceneIndex {
 public:
  /// The version the next put of `id` gets: one after the highest it ever had (removed included).
  [[nodiscard]] std::int64_t nextVersion(const std::string& id) const;

  /// Adds a version; its number must be at least nextVersion(record.id).
  void insert(StoredScene stored);

  /// Notes that versions up to `version` of `id` were removed (so they are never reused).
  void noteRemovedThrough(const std::string& id, std::int64_t version);

  /// Reserves versions up to `version` of `id` without dropping any (a file that failed to load).
  void reserveThrough(const std::string& id, std::int64_t version);

  /// The latest live version of `id`, 0 when it has none.
  [[nodiscard]] std::int64_t latestVersion(const std::string& id) const;

  /// Drops the versions of `id` that `retention` no longer keeps; returns them.
  std::vector<std::int64_t> applyRetention(const std::string& id,
                                           const VersionRetention& retention);

  /// Drops every version of `id` (versions stay reserved); true if it had any.
  bool remove(const std::string& id);

  /// As SceneRegistry::get and list, argument checks included.
  [[nodiscard]] RegistryResult<StoredScene> get(const std::string& id,
                                                std::optional<std::int64_t> version) const;
  [[nodiscard]] RegistryResult<ScenePage> list(int page_size, const std::string& page_token) const;

  /// Ids with at least one version.
  [[nodiscard]] std::size_t liveIds() const;

 private:
  struct Entry {
    std::map<std::int64_t, StoredScene> versions;
    std::int64_t last_version = 0;  // the highest ever used, removed ones included
  };
  std::map<std::string, Entry> entries_;
};

}  // namespace pto::server::internal
