#include "pto/server/roadmap_cache.h"

namespace pto::server {

std::shared_ptr<const core::RoadmapSnapshot> RoadmapCache::find(const std::string& key) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = entries_.find(key);
  if (it == entries_.end()) {
    ++stats_.misses;
    return nullptr;
  }
  ++stats_.hits;
  stats_.vertices_reused += it->second.snapshot->vertices.size();
  lru_.splice(lru_.begin(), lru_, it->second.lru);
  return it->second.snapshot;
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
