#pragma once

#include <cstddef>
#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>

#include "pto/core/planning/roadmap_snapshot.h"

namespace pto::server {

/// The roadmaps earlier jobs built, one per stored scene version (and roadmap options), so that a
/// later job on the same version starts from it instead of from nothing (docs/service.md,
/// "Roadmap cache").
///
/// Concurrency: entries are immutable snapshots (std::shared_ptr<const core::RoadmapSnapshot>).
/// A job takes the current one (find), copies it into its own planner's roadmap and extends that
/// copy alone; when it ends it offers its roadmap back, which replaces the entry only when it has
/// more vertices. Two concurrent jobs on one version thus never share a mutable roadmap; the
/// larger of their roadmaps wins, and what the other added is not merged (it is lost, not
/// corrupted). One mutex guards the map and the LRU order; no planner work is done under it.
///
/// Keys: the scene id, its version and every planner option the roadmap depends on
/// (roadmapKey in plan_request.cc); a job never sees another version's or option set's roadmap.
/// Bounded: past `max_bytes` (RoadmapSnapshot::bytes) the least recently used entries go; a
/// snapshot larger than the bound is not kept. Thread safe.
class RoadmapCache {
 public:
  struct Stats {
    std::uint64_t hits = 0;
    std::uint64_t misses = 0;
    std::uint64_t vertices_reused = 0;  ///< the vertices of every snapshot handed out
    std::uint64_t stores = 0;           ///< offers that replaced or added an entry
    std::uint64_t evictions = 0;
    std::size_t bytes = 0;
    std::size_t entries = 0;
  };

  explicit RoadmapCache(std::size_t max_bytes) : max_bytes_(max_bytes) {}
  RoadmapCache(const RoadmapCache&) = delete;
  RoadmapCache& operator=(const RoadmapCache&) = delete;

  /// The roadmap stored under `key`, or null; counts a hit or a miss.
  [[nodiscard]] std::shared_ptr<const core::RoadmapSnapshot> find(const std::string& key);
  /// Would a roadmap of `vertices` vertices replace what `key` holds (more vertices than it)?
  [[nodiscard]] bool wants(const std::string& key, std::size_t vertices) const;
  /// Keeps `snapshot` under `key` when it has more vertices than the entry there, then evicts
  /// least recently used entries past the bound.
  void offer(const std::string& key, std::shared_ptr<const core::RoadmapSnapshot> snapshot);
  [[nodiscard]] Stats stats() const;
  [[nodiscard]] std::size_t maxBytes() const { return max_bytes_; }

 private:
  struct Entry {
    std::shared_ptr<const core::RoadmapSnapshot> snapshot;
    std::size_t bytes = 0;
    std::list<std::string>::iterator lru;  ///< position in lru_ (front: most recent)
  };
  void evict();  // mutex_ held

  const std::size_t max_bytes_;
  mutable std::mutex mutex_;
  std::unordered_map<std::string, Entry> entries_;
  std::list<std::string> lru_;
  Stats stats_;
};

}  // namespace pto::server
