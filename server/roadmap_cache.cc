#include "pto/server/roadmap_cache.h"

#include <exception>

namespace pto::server {

std::shared_ptr<const core::RoadmapSnapshot> RoadmapCache::find(const std::string& key) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = entries_.find(key);
  if (it == entries_.end()) {
    ++stats_.misses;
    return nullptr;
  }
  return hit(it->second);
}

std::shared_ptr<const core::RoadmapSnapshot> RoadmapCache::hit(Entry& entry) {
  ++stats_.hits;
  stats_.vertices_reused += entry.snapshot->vertices.size();
  lru_.splice(lru_.begin(), lru_, entry.lru);
  return entry.snapshot;
}

RoadmapCache::Start RoadmapCache::start(const std::string& key) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = entries_.find(key);
  if (it != entries_.end()) return {hit(it->second), std::nullopt};
  Start s = rebaseStart(key);
  if (s.snapshot != nullptr) {
    ++stats_.rebases;
  } else {
    ++stats_.misses;
  }
  return s;
}

RoadmapCache::Start RoadmapCache::rebaseStart(const std::string& key) {
  // roadmapKey: scene id '\n' version '\n' options (scene ids have no line breaks).
  const std::size_t a = key.find('\n');
  const std::size_t b = a == std::string::npos ? a : key.find('\n', a + 1);
  if (b == std::string::npos) return {};
  const std::string id = key.substr(0, a);
  const std::string options = key.substr(b);
  std::int64_t version = 0;
  try {
    version = std::stoll(key.substr(a + 1, b - a - 1));
  } catch (const std::exception&) {
    return {};
  }
  std::vector<core::Solid> changed;
  for (int step = 0; step < kMaxDerivationChain; ++step) {
    const auto d = derivations_.find({id, version});
    if (d == derivations_.end() || !d->second.changed) return {};
    changed.insert(changed.end(), d->second.changed->begin(), d->second.changed->end());
    version = d->second.from;
    const auto it = entries_.find(id + '\n' + std::to_string(version) + options);
    if (it == entries_.end()) continue;
    lru_.splice(lru_.begin(), lru_, it->second.lru);
    return {it->second.snapshot, std::move(changed)};
  }
  return {};
}

void RoadmapCache::derive(const std::string& scene_id, std::int64_t from, std::int64_t to,
                          std::optional<std::vector<core::Solid>> changed) {
  std::lock_guard<std::mutex> lock(mutex_);
  const Version v{scene_id, to};
  const auto [it, added] = derivations_.insert_or_assign(v, Derivation{from, std::move(changed)});
  (void)it;
  if (added) derivation_order_.push_back(v);
  while (derivation_order_.size() > kMaxDerivations) {
    derivations_.erase(derivation_order_.front());
    derivation_order_.pop_front();
  }
}

void RoadmapCache::noteRebase(std::uint64_t motions_rechecked, std::uint64_t motions) {
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.motions_rechecked += motions_rechecked;
  stats_.motions_reused += motions - motions_rechecked;
}

bool RoadmapCache::wants(const std::string& key, std::size_t vertices) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = entries_.find(key);
  return it == entries_.end() || vertices > it->second.snapshot->vertices.size();
}

void RoadmapCache::offer(const std::string& key,
                         std::shared_ptr<const core::RoadmapSnapshot> snapshot) {
  if (snapshot == nullptr) return;
  const std::size_t bytes = snapshot->bytes();
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = entries_.find(key);
  if (it != entries_.end() && snapshot->vertices.size() <= it->second.snapshot->vertices.size()) {
    return;
  }
  if (bytes > max_bytes_) return;
  if (it == entries_.end()) {
    lru_.push_front(key);
    it = entries_.emplace(key, Entry{nullptr, 0, lru_.begin()}).first;
  } else {
    lru_.splice(lru_.begin(), lru_, it->second.lru);
    stats_.bytes -= it->second.bytes;
  }
  it->second.snapshot = std::move(snapshot);
  it->second.bytes = bytes;
  stats_.bytes += bytes;
  ++stats_.stores;
  evict();
}

void RoadmapCache::evict() {
  while (stats_.bytes > max_bytes_ && !lru_.empty()) {
    const auto it = entries_.find(lru_.back());
    stats_.bytes -= it->second.bytes;
    entries_.erase(it);
    lru_.pop_back();
    ++stats_.evictions;
  }
}

RoadmapCache::Stats RoadmapCache::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  Stats s = stats_;
  s.entries = entries_.size();
  return s;
}

}  // namespace pto::server
