#include "pto/server/in_memory_scene_registry.h"

#include <chrono>
#include <memory>

namespace pto::server {

RegistryResult<SceneRecord> InMemorySceneRegistry::put(const std::string& id,
                                                       const pto::v1::Scene& scene) {
  if (auto bad = checkSceneId(id)) return *bad;
  StoredScene stored;
  stored.record.id = id;
  stored.record.digest = sceneDigest(scene);
  // Microseconds, as FileSceneRegistry stores them, so both report the same times.
  stored.record.created = std::chrono::time_point_cast<std::chrono::microseconds>(
      std::chrono::system_clock::now());
  stored.scene = std::make_shared<const pto::v1::Scene>(scene);
  const std::lock_guard<std::mutex> lock(mutex_);
  stored.record.version = index_.nextVersion(id);
  SceneRecord record = stored.record;
  index_.insert(std::move(stored));
  index_.applyRetention(id, retention());
  return record;
}

RegistryResult<StoredScene> InMemorySceneRegistry::get(const std::string& id,
                                                       std::optional<std::int64_t> version) const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return index_.get(id, version);
}

RegistryResult<ScenePage> InMemorySceneRegistry::list(int page_size,
                                                      const std::string& page_token) const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return index_.list(page_size, page_token);
}

RegistryResult<bool> InMemorySceneRegistry::remove(const std::string& id) {
  if (auto bad = checkSceneId(id)) return *bad;
  const std::lock_guard<std::mutex> lock(mutex_);
  return index_.remove(id);
}

}  // namespace pto::server
