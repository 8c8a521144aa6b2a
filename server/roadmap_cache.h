#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "pto/core/world/scene.h"

#include "pto/core/planning/roadmap_snapshot.h"
#include "pto/core/world/configuration.h"
#include "pto/server/roadmap_store.h"

namespace pto::server {

/// The parts of a roadmapKey: scene id '\n' version '\n' options. Nullopt when it is not one.
struct RoadmapKeyParts {
  std::string scene_id;
  std::int64_t version = 0;
  std::string options;
};
[[nodiscard]] std::optional<RoadmapKeyParts> parseRoadmapKey(const std::string& key);

/// The roadmaps earlier jobs built, one per stored scene version (and roadmap options), so that a
/// later job on the same version starts from it instead of from nothing (docs/service.md,
/// "Roadmap cache").
///
/// Concurrency: an entry is an immutable snapshot (std::shared_ptr<const core::RoadmapSnapshot>)
/// plus the configurations other jobs added after it (`extra`, immutable too), and a generation
/// that changes with every change of the entry. A job takes both (start), replays the snapshot
/// into its own planner's roadmap, inserts the extra configurations after it through the
/// planner's checked insertion (Planner::insertAfterReplay) and extends that copy alone. When it
/// ends it offers its roadmap back (offer): it replaces the entry when the entry is still the
/// generation it started from and it added everything it inherited; otherwise (another job
/// changed the entry meanwhile, or it stopped before adding all it inherited) the
/// configurations of its own vertices are merged into the entry's extra ones (extend). So two
/// concurrent jobs never share a mutable roadmap and neither's additions are lost: the next job
/// holds both. One mutex guards the map and the LRU order; no planner work is done under it.
///
/// Keys: the scene id, its version and every planner option the roadmap depends on
/// (roadmapKey in plan_request.cc); a job never sees another version's or option set's roadmap.
/// Bounded: past `max_bytes` (RoadmapSnapshot::bytes and the extra configurations) the least
/// recently used entries go; an entry larger than the bound is not kept; an entry holds at most
/// kMaxExtraVertices extra configurations (more are dropped, counted). Thread safe.
///
/// Persistence (a RoadmapStore in the roadmap directory: --roadmap-dir or DATA_DIR/roadmaps):
/// every change of an entry is handed to the store, which writes it to a file in the background; a miss first looks for the key's file
/// (RoadmapStore::load) and, when it is good, loads it as the entry (memory bound as above).
///
/// Scene diffs: PutScene notes how each new version differs from the one before (derive, with
/// scene_diff's changed solids). A job on a version with no entry of its own starts from the
/// entry of the nearest earlier version it derives from through rebasable diffs (up to
/// kMaxDerivationChain back, same options), rebased onto its version (Planner::rebaseFrom with
/// the union of the changed solids); its roadmap then becomes its version's entry. A diff the
/// chain lacks (PutScene went to another replica, or the server restarted since) is read from
/// the scene registry (`diffs`, a DiffSource) and noted, once per version; an earlier version's
/// entry not in memory is looked for in the store. Both at start(), outside the mutex.
class RoadmapCache {
 public:
  struct Stats {
    std::uint64_t hits = 0;
    std::uint64_t misses = 0;
    std::uint64_t vertices_reused = 0;  ///< the vertices (and extra ones) of every entry handed out
    std::uint64_t stores = 0;           ///< offers that replaced or added an entry
    std::uint64_t evictions = 0;
    std::uint64_t rebases = 0;            ///< jobs started from an earlier version's roadmap
    std::uint64_t motions_rechecked = 0;  ///< by those rebases (RebaseStats)
    std::uint64_t motions_reused = 0;
    std::uint64_t vertices_merged = 0;    ///< configurations extend() added to entries
    std::uint64_t merges_dropped = 0;     ///< configurations extend() dropped (kMaxExtraVertices)
    std::size_t bytes = 0;
    std::size_t entries = 0;
    RoadmapStore::Stats store;  ///< all zero without a store
  };

  /// How many versions back a job looks for a roadmap to rebase, and how many diffs are kept.
  static constexpr int kMaxDerivationChain = 16;
  static constexpr std::size_t kMaxDerivations = 4096;
  /// Extra (merged) configurations an entry holds at most.
  static constexpr std::size_t kMaxExtraVertices = 65536;

  using Configurations = std::vector<core::Configuration>;

  /// How a version of a scene differs from version `from` (derive's arguments).
  struct Derivation {
    std::int64_t from = 0;
    std::optional<std::vector<core::Solid>> changed;  ///< nullopt: not rebasable
  };
  /// The derivation of version `version` of `scene_id` from the version before it, read from
  /// the scene registry (scene_diff.h, previousVersionDiff); nullopt when there is none to note
  /// now (version 1, or the registry failed). Called by start() on a miss, on the caller's
  /// thread (a job's worker), no lock held; must be thread safe.
  using DiffSource =
      std::function<std::optional<Derivation>(const std::string& scene_id, std::int64_t version)>;

  /// Where a job starts: nothing (cold), the entry of its own key, or (`changed` set) an
  /// earlier version's entry to rebase with those changed solids.
  struct Start {
    std::shared_ptr<const core::RoadmapSnapshot> snapshot;
    std::optional<std::vector<core::Solid>> changed;
    /// Configurations other jobs added to the entry after its snapshot (never null when
    /// `snapshot` is set): to insert after the replay (Planner::insertAfterReplay).
    std::shared_ptr<const Configurations> extra;
    /// The generation of the entry under the job's own key (0: there was none), for offer().
    std::uint64_t generation = 0;
  };

  /// `store`: where entries persist (null: memory only). `diffs`: where a miss reads the diffs
  /// the cache has not been told of (null: only those derive() noted).
  explicit RoadmapCache(std::size_t max_bytes, std::shared_ptr<RoadmapStore> store = nullptr,
                        DiffSource diffs = nullptr)
      : max_bytes_(max_bytes), store_(std::move(store)), diffs_(std::move(diffs)) {}
  RoadmapCache(const RoadmapCache&) = delete;
  RoadmapCache& operator=(const RoadmapCache&) = delete;

  /// The roadmap stored under `key`, or null; counts a hit or a miss (memory only).
  [[nodiscard]] std::shared_ptr<const core::RoadmapSnapshot> find(const std::string& key);
  /// Where a job on `key` (roadmapKey: scene id, version, options) starts; counts a hit, a
  /// rebase or a miss. A key without an entry in memory is looked up in the store first; with
  /// no entry of its own, the chain of derivations back from its version is completed from the
  /// DiffSource and the store where it breaks (registry reads and file loads: call it where
  /// they may block, a job's worker).
  [[nodiscard]] Start start(const std::string& key);
  /// Notes that version `to` of scene `scene_id` differs from version `from` in `changed`
  /// (changedSolids), or not rebasably (nullopt). The oldest notes go past kMaxDerivations.
  void derive(const std::string& scene_id, std::int64_t from, std::int64_t to,
              std::optional<std::vector<core::Solid>> changed);
  /// Counts a rebase's rechecked and reused motions (for the metrics).
  void noteRebase(std::uint64_t motions_rechecked, std::uint64_t motions);
  /// Would offer() keep the roadmap of a job that started from `generation` (Start::generation)
  /// and, `whole`, added everything it inherited: is there no entry under `key`, or is it that
  /// generation and the roadmap whole?
  [[nodiscard]] bool wants(const std::string& key, std::uint64_t generation, bool whole) const;
  /// Keeps `snapshot` as the entry under `key` (with no extra configurations) when there is
  /// none or it is still `generation`, then evicts least recently used entries past the bound.
  /// Returns whether it was kept.
  bool offer(const std::string& key, std::shared_ptr<const core::RoadmapSnapshot> snapshot,
             std::uint64_t generation = 0);
  /// Merges `configurations` (a job's own vertices) into the extra configurations of the entry
  /// under `key`, but for those the entry holds already (as a vertex or an extra one) and
  /// repeats; nothing when there is no entry.
  void extend(const std::string& key, Configurations configurations);
  /// Waits until the store has written every change so far (shutdown; tests).
  void flush();
  [[nodiscard]] Stats stats() const;
  [[nodiscard]] std::size_t maxBytes() const { return max_bytes_; }

 private:
  struct Entry {
    std::shared_ptr<const core::RoadmapSnapshot> snapshot;
    std::shared_ptr<const Configurations> extra;
    std::uint64_t generation = 0;
    std::size_t bytes = 0;
    std::list<std::string>::iterator lru;  ///< position in lru_ (front: most recent)
  };
  using Version = std::pair<std::string, std::int64_t>;  // scene id, version
  /// What the walk back from a key through the derivations found (rebaseStart): a start, or
  /// where the chain might be completed outside the lock (completeChain).
  struct Walk {
    Start start;  ///< snapshot set: found
    /// Earlier keys on the chain with no entry in memory and not yet looked for in the store,
    /// nearest first.
    std::vector<std::string> unloaded;
    /// The version whose derivation the chain lacks, if the DiffSource may tell it.
    std::optional<std::int64_t> underived;
  };
  void evict();  // mutex_ held
  Start hit(Entry& entry);  // mutex_ held; counts it
  /// The nearest earlier version's entry to rebase (its use not counted), or what the chain
  /// lacks. mutex_ held; `tried`: keys already looked for in the store.
  Walk rebaseStart(const RoadmapKeyParts& parts, const std::set<std::string>& tried);
  /// No lock held: loads the nearest of walk.unloaded that the store has, or else notes the
  /// DiffSource's derivation of walk.underived. False when neither added anything.
  bool completeChain(const RoadmapKeyParts& parts, const Walk& walk, std::set<std::string>& tried);
  /// Sets the entry under `key` (added when new), hands it to the store when `persist`, and
  /// evicts past the bound; mutex_ held.
  void put(const std::string& key, std::shared_ptr<const core::RoadmapSnapshot> snapshot,
           std::shared_ptr<const Configurations> extra, bool persist = true);
  /// The store's entry for `key`, when it has one, as the entry (no lock held on entry);
  /// whether there is an entry under `key` now.
  bool loadFromStore(const std::string& key);

  const std::size_t max_bytes_;
  const std::shared_ptr<RoadmapStore> store_;
  const DiffSource diffs_;
  mutable std::mutex mutex_;
  std::unordered_map<std::string, Entry> entries_;
  std::list<std::string> lru_;
  std::map<Version, Derivation> derivations_;
  std::deque<Version> derivation_order_;  // oldest first
  Stats stats_;
  std::uint64_t next_generation_ = 1;
};

}  // namespace pto::server
