#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "pto/core/world/scene.h"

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
///
/// Scene diffs: PutScene notes how each new version differs from the one before (derive, with
/// scene_diff's changed solids). A job on a version with no entry of its own starts from the
/// entry of the nearest earlier version it derives from through rebasable diffs (up to
/// kMaxDerivationChain back, same options), rebased onto its version (Planner::rebaseFrom with
/// the union of the changed solids); its roadmap then becomes its version's entry.
class RoadmapCache {
 public:
  struct Stats {
    std::uint64_t hits = 0;
    std::uint64_t misses = 0;
    std::uint64_t vertices_reused = 0;  ///< the vertices of every snapshot handed out
    std::uint64_t stores = 0;           ///< offers that replaced or added an entry
    std::uint64_t evictions = 0;
    std::uint64_t rebases = 0;            ///< jobs started from an earlier version's roadmap
    std::uint64_t motions_rechecked = 0;  ///< by those rebases (RebaseStats)
    std::uint64_t motions_reused = 0;
    std::size_t bytes = 0;
    std::size_t entries = 0;
  };

  /// How many versions back a job looks for a roadmap to rebase, and how many diffs are kept.
  static constexpr int kMaxDerivationChain = 16;
  static constexpr std::size_t kMaxDerivations = 4096;

  /// Where a job starts: nothing (cold), the entry of its own key, or (`changed` set) an
  /// earlier version's entry to rebase with those changed solids.
  struct Start {
    std::shared_ptr<const core::RoadmapSnapshot> snapshot;
    std::optional<std::vector<core::Solid>> changed;
  };

  explicit RoadmapCache(std::size_t max_bytes) : max_bytes_(max_bytes) {}
  RoadmapCache(const RoadmapCache&) = delete;
  RoadmapCache& operator=(const RoadmapCache&) = delete;

  /// The roadmap stored under `key`, or null; counts a hit or a miss.
  [[nodiscard]] std::shared_ptr<const core::RoadmapSnapshot> find(const std::string& key);
  /// Where a job on `key` (roadmapKey: scene id, version, options) starts; counts a hit, a
  /// rebase or a miss.
  [[nodiscard]] Start start(const std::string& key);
  /// Notes that version `to` of scene `scene_id` differs from version `from` in `changed`
  /// (changedSolids), or not rebasably (nullopt). The oldest notes go past kMaxDerivations.
  void derive(const std::string& scene_id, std::int64_t from, std::int64_t to,
              std::optional<std::vector<core::Solid>> changed);
  /// Counts a rebase's rechecked and reused motions (for the metrics).
  void noteRebase(std::uint64_t motions_rechecked, std::uint64_t motions);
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
  struct Derivation {
    std::int64_t from = 0;
    std::optional<std::vector<core::Solid>> changed;
  };
  using Version = std::pair<std::string, std::int64_t>;  // scene id, version
  void evict();  // mutex_ held
  std::shared_ptr<const core::RoadmapSnapshot> hit(Entry& entry);  // mutex_ held; counts it
  Start rebaseStart(const std::string& key);  // mutex_ held; a miss leaves it empty

  const std::size_t max_bytes_;
  mutable std::mutex mutex_;
  std::unordered_map<std::string, Entry> entries_;
  std::list<std::string> lru_;
  std::map<Version, Derivation> derivations_;
  std::deque<Version> derivation_order_;  // oldest first
  Stats stats_;
};

}  // namespace pto::server
