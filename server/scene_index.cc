#include "pto/server/scene_index.h"

#include <algorithm>
#include <utility>

namespace pto::server::internal {

std::int64_t SceneIndex::nextVersion(const std::string& id) const {
  const auto it = entries_.find(id);
  return it == entries_.end() ? 1 : it->second.last_version + 1;
}

void SceneIndex::insert(StoredScene stored) {
  PTO_DEMAND(stored.record.version >= nextVersion(stored.record.id));
  Entry& entry = entries_[stored.record.id];
  entry.last_version = stored.record.version;
  const std::int64_t version = stored.record.version;
  entry.versions.emplace(version, std::move(stored));
}

void SceneIndex::noteRemovedThrough(const std::string& id, std::int64_t version) {
  Entry& entry = entries_[id];
  entry.last_version = std::max(entry.last_version, version);
  entry.versions.erase(entry.versions.begin(), entry.versions.upper_bound(version));
}

void SceneIndex::reserveThrough(const std::string& id, std::int64_t version) {
  Entry& entry = entries_[id];
  entry.last_version = std::max(entry.last_version, version);
}

std::int64_t SceneIndex::latestVersion(const std::string& id) const {
  const auto it = entries_.find(id);
  if (it == entries_.end() || it->second.versions.empty()) return 0;
  return it->second.versions.rbegin()->first;
}

bool SceneIndex::remove(const std::string& id) {
  const auto it = entries_.find(id);
  if (it == entries_.end() || it->second.versions.empty()) return false;
  it->second.versions.clear();  // the entry stays: its last_version keeps versions monotonic
  return true;
}

RegistryResult<StoredScene> SceneIndex::get(const std::string& id,
                                            std::optional<std::int64_t> version) const {
  if (auto bad = checkGetArguments(id, version)) return *bad;
  const auto it = entries_.find(id);
  if (it == entries_.end() || it->second.versions.empty()) return noSuchScene(id);
  const auto& versions = it->second.versions;
  if (!version) return versions.rbegin()->second;
  const auto v = versions.find(*version);
  if (v == versions.end()) return noSuchVersion(id, *version, versions.rbegin()->first);
  return v->second;
}

RegistryResult<ScenePage> SceneIndex::list(int page_size, const std::string& page_token) const {
  if (auto bad = checkListArguments(page_size, page_token)) return *bad;
  // The token is the last id of the previous page: ids after it follow, whatever was put or
  // removed in between.
  ScenePage page;
  auto it = page_token.empty() ? entries_.begin() : entries_.upper_bound(page_token);
  for (; it != entries_.end(); ++it) {
    if (it->second.versions.empty()) continue;
    if (page.records.size() == static_cast<std::size_t>(page_size)) {
      page.next_page_token = page.records.back().id;
      break;
    }
    page.records.push_back(it->second.versions.rbegin()->second.record);
  }
  return page;
}

std::size_t SceneIndex::liveIds() const {
  return static_cast<std::size_t>(std::count_if(
      entries_.begin(), entries_.end(), [](const auto& e) { return !e.second.versions.empty(); }));
}

std::vector<std::int64_t> SceneIndex::applyRetention(const std::string& id,
                                                     const VersionRetention& retention) {
  const auto entry = entries_.find(id);
  if (entry == entries_.end()) return {};
  std::vector<std::int64_t> live;
  live.reserve(entry->second.versions.size());
  for (const auto& version : entry->second.versions) live.push_back(version.first);
  std::vector<std::int64_t> drop = retention.toDrop(id, live);
  for (const std::int64_t version : drop) entry->second.versions.erase(version);
  return drop;
}

}  // namespace pto::server::internal
