#include "pto/server/roadmap_cache.h"

#include <algorithm>
#include <exception>
#include <functional>
#include <unordered_set>

#include "pto/core/base/log.h"

namespace pto::server {
namespace {

std::size_t extraBytes(const RoadmapCache::Configurations& extra) {
  std::size_t bytes = sizeof(extra);
  for (const core::Configuration& q : extra) bytes += sizeof(q) + q.size() * sizeof(double);
  return bytes;
}

struct ConfigurationHash {
  std::size_t operator()(const core::Configuration& q) const {
    std::size_t h = q.size();
    for (const double v : q) h = h * 1000003U ^ std::hash<double>()(v);
    return h;
  }
};

/// `configurations` without those the entry holds already (as a vertex or an extra one) and
/// without repeats: a job that re-plans from the scene's start adds that start and its views
/// again, which the entry has.
RoadmapCache::Configurations newOnes(const core::RoadmapSnapshot& snapshot,
                                     const RoadmapCache::Configurations& extra,
                                     RoadmapCache::Configurations configurations) {
  std::unordered_set<core::Configuration, ConfigurationHash> held(extra.begin(), extra.end());
  for (const core::RoadmapSnapshot::Vertex& v : snapshot.vertices) held.insert(v.configuration);
  RoadmapCache::Configurations out;
  for (core::Configuration& q : configurations) {
    if (held.insert(q).second) out.push_back(std::move(q));
  }
  return out;
}

const std::shared_ptr<const RoadmapCache::Configurations>& noExtra() {
  static const auto none = std::make_shared<const RoadmapCache::Configurations>();
  return none;
}

}  // namespace

std::optional<RoadmapKeyParts> parseRoadmapKey(const std::string& key) {
  // roadmapKey: scene id '\n' version '\n' options (scene ids have no line breaks).
  const std::size_t a = key.find('\n');
  const std::size_t b = a == std::string::npos ? a : key.find('\n', a + 1);
  if (b == std::string::npos) return std::nullopt;
  RoadmapKeyParts parts;
  parts.scene_id = key.substr(0, a);
  parts.options = key.substr(b + 1);
  try {
    std::size_t used = 0;
    const std::string version = key.substr(a + 1, b - a - 1);
    parts.version = std::stoll(version, &used);
    if (used != version.size()) return std::nullopt;
  } catch (const std::exception&) {
    return std::nullopt;
  }
  return parts;
}

std::shared_ptr<const core::RoadmapSnapshot> RoadmapCache::find(const std::string& key) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = entries_.find(key);
  if (it == entries_.end()) {
    ++stats_.misses;
    return nullptr;
  }
  return hit(it->second).snapshot;
}

RoadmapCache::Start RoadmapCache::hit(Entry& entry) {
  ++stats_.hits;
  stats_.vertices_reused += entry.snapshot->vertices.size() + entry.extra->size();
  lru_.splice(lru_.begin(), lru_, entry.lru);
  return {entry.snapshot, std::nullopt, entry.extra, entry.generation};
}

RoadmapCache::Start RoadmapCache::start(const std::string& key) {
  if (store_ != nullptr) (void)loadFromStore(key);
  const std::optional<RoadmapKeyParts> parts = parseRoadmapKey(key);
  std::set<std::string> tried;  // earlier keys looked for in the store
  // Each round but the last adds an entry or a derivation to the chain (at most one per
  // version back); the bound holds should concurrent notes push derivations out meanwhile.
  for (int round = 0; round <= 2 * kMaxDerivationChain; ++round) {
    Walk walk;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      const auto it = entries_.find(key);
      if (it != entries_.end()) return hit(it->second);
      if (!parts) break;
      walk = rebaseStart(*parts, tried);
      if (walk.start.snapshot != nullptr) {
        ++stats_.rebases;
        return std::move(walk.start);
      }
    }
    if (!completeChain(*parts, walk, tried)) break;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.misses;
  return {};
}

bool RoadmapCache::loadFromStore(const std::string& key) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (entries_.count(key) != 0) return true;
  }
  if (store_ == nullptr) return false;
  std::optional<RoadmapStore::Entry> loaded = store_->load(key);  // disk I/O: no lock held
  if (!loaded) return false;
  std::lock_guard<std::mutex> lock(mutex_);
  if (entries_.count(key) != 0) return true;  // another job got there first
  if (loaded->snapshot->bytes() + extraBytes(*loaded->extra) > max_bytes_) return false;
  put(key, std::move(loaded->snapshot), std::move(loaded->extra), /*persist=*/false);
  return entries_.count(key) != 0;
}

RoadmapCache::Walk RoadmapCache::rebaseStart(const RoadmapKeyParts& parts,
                                             const std::set<std::string>& tried) {
  Walk walk;
  std::int64_t version = parts.version;
  std::vector<core::Solid> changed;
  for (int step = 0; step < kMaxDerivationChain; ++step) {
    const auto d = derivations_.find({parts.scene_id, version});
    if (d == derivations_.end()) {
      if (version > 1 && diffs_ != nullptr) walk.underived = version;  // 1: nothing before it
      return walk;
    }
    if (!d->second.changed) return walk;
    changed.insert(changed.end(), d->second.changed->begin(), d->second.changed->end());
    version = d->second.from;
    const std::string earlier =
        parts.scene_id + '\n' + std::to_string(version) + '\n' + parts.options;
    const auto it = entries_.find(earlier);
    if (it == entries_.end()) {
      if (store_ != nullptr && tried.count(earlier) == 0) walk.unloaded.push_back(earlier);
      continue;
    }
    lru_.splice(lru_.begin(), lru_, it->second.lru);
    // Generation 0: the job's own key has no entry.
    walk.start = {it->second.snapshot, std::move(changed), it->second.extra, 0};
    return walk;
  }
  return walk;
}

bool RoadmapCache::completeChain(const RoadmapKeyParts& parts, const Walk& walk,
                                 std::set<std::string>& tried) {
  for (const std::string& earlier : walk.unloaded) {
    tried.insert(earlier);
    if (loadFromStore(earlier)) return true;
  }
  if (!walk.underived) return false;
  const std::int64_t version = *walk.underived;
  std::optional<Derivation> d = diffs_(parts.scene_id, version);  // registry reads: no lock held
  if (!d) return false;
  const std::string changed = d->changed ? std::to_string(d->changed->size()) : "not_rebasable";
  core::log::info("event=roadmap_cache_derived scene=" + parts.scene_id +
                  " version=" + std::to_string(version) + " from=" + std::to_string(d->from) +
                  " changed=" + changed);
  derive(parts.scene_id, d->from, version, std::move(d->changed));
  return true;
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

bool RoadmapCache::wants(const std::string& key, std::uint64_t generation, bool whole) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = entries_.find(key);
  return it == entries_.end() || (whole && it->second.generation == generation);
}

bool RoadmapCache::offer(const std::string& key,
                         std::shared_ptr<const core::RoadmapSnapshot> snapshot,
                         std::uint64_t generation) {
  if (snapshot == nullptr) return false;
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = entries_.find(key);
  if (it != entries_.end() && it->second.generation != generation) return false;
  if (snapshot->bytes() + extraBytes(*noExtra()) > max_bytes_) return false;
  put(key, std::move(snapshot), noExtra());
  ++stats_.stores;
  return entries_.count(key) != 0;
}

void RoadmapCache::extend(const std::string& key, Configurations configurations) {
  if (configurations.empty()) return;
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = entries_.find(key);
  if (it == entries_.end()) return;
  configurations = newOnes(*it->second.snapshot, *it->second.extra, std::move(configurations));
  if (configurations.empty()) return;
  auto extra = std::make_shared<Configurations>(*it->second.extra);
  const std::size_t room = kMaxExtraVertices - std::min(kMaxExtraVertices, extra->size());
  const std::size_t taken = std::min(room, configurations.size());
  extra->insert(extra->end(), std::make_move_iterator(configurations.begin()),
                std::make_move_iterator(configurations.begin() + static_cast<long>(taken)));
  stats_.vertices_merged += taken;
  stats_.merges_dropped += configurations.size() - taken;
  if (taken == 0) return;
  put(key, it->second.snapshot, std::move(extra));
}

void RoadmapCache::put(const std::string& key,
                       std::shared_ptr<const core::RoadmapSnapshot> snapshot,
                       std::shared_ptr<const Configurations> extra, bool persist) {
  const std::size_t bytes = snapshot->bytes() + extraBytes(*extra);
  auto it = entries_.find(key);
  if (it == entries_.end()) {
    lru_.push_front(key);
    it = entries_.emplace(key, Entry{}).first;
    it->second.lru = lru_.begin();
  } else {
    lru_.splice(lru_.begin(), lru_, it->second.lru);
    stats_.bytes -= it->second.bytes;
  }
  Entry& entry = it->second;
  entry.snapshot = std::move(snapshot);
  entry.extra = std::move(extra);
  entry.generation = next_generation_++;
  entry.bytes = bytes;
  stats_.bytes += bytes;
  // Queued under the lock, so that the store sees an entry's changes in their order.
  if (persist && store_ != nullptr) store_->save(key, {entry.snapshot, entry.extra});
  evict();
}

void RoadmapCache::evict() {
  // Memory only: an evicted entry's file stays, and a later miss loads it again.
  while (stats_.bytes > max_bytes_ && !lru_.empty()) {
    const auto it = entries_.find(lru_.back());
    stats_.bytes -= it->second.bytes;
    entries_.erase(it);
    lru_.pop_back();
    ++stats_.evictions;
  }
}

void RoadmapCache::flush() {
  if (store_ != nullptr) store_->flush();
}

RoadmapCache::Stats RoadmapCache::stats() const {
  Stats s;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    s = stats_;
    s.entries = entries_.size();
  }
  if (store_ != nullptr) s.store = store_->stats();
  return s;
}

}  // namespace pto::server
