#pragma once

// A SceneRegistry kept in memory only: for tests of other components, and for servers that need
// no persistence.

#include <mutex>

#include "pto/server/scene_index.h"
#include "pto/server/scene_registry.h"

namespace pto::server {

/// Thread safe (one mutex). Not copyable or movable.
class InMemorySceneRegistry final : public SceneRegistry {
 public:
  InMemorySceneRegistry() = default;

  [[nodiscard]] RegistryResult<SceneRecord> put(const std::string& id,
                                                const pto::v1::Scene& scene) override;
  [[nodiscard]] RegistryResult<StoredScene> get(
      const std::string& id, std::optional<std::int64_t> version = std::nullopt) const override;
  [[nodiscard]] RegistryResult<ScenePage> list(int page_size,
                                               const std::string& page_token) const override;
  [[nodiscard]] RegistryResult<bool> remove(const std::string& id) override;
  [[nodiscard]] std::size_t size() const override {
    const std::lock_guard<std::mutex> lock(mutex_);
    return index_.liveIds();
  }

 private:
  mutable std::mutex mutex_;
  internal::SceneIndex index_;
};

}  // namespace pto::server
