// RoadmapCache on its own: hits and misses, replace-or-merge, the LRU bound, concurrent use,
// entries persisted in a RoadmapStore and loaded by a new cache, diffs read from a scene
// registry on a miss.

#include "pto/server/roadmap_cache.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <set>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "pto/io/scene_proto_file.h"
#include "pto/server/in_memory_scene_registry.h"
#include "pto/server/scene_diff.h"

namespace pto::server {
namespace {

// A snapshot of `n` vertices with nothing else in them (the cache only counts and sizes them).
std::shared_ptr<const core::RoadmapSnapshot> snapshotOf(std::size_t n) {
  auto s = std::make_shared<core::RoadmapSnapshot>();
  s->hypothesis_count = 1;
  s->dimension = 2;
  for (std::size_t i = 0; i < n; ++i) {
    core::RoadmapSnapshot::Vertex v;
    v.configuration = {static_cast<double>(i), 0.0};
    v.valid = core::HypothesisSet(1, true);
    v.goal = core::HypothesisSet(1);
    s->vertices.push_back(v);
  }
  return s;
}

std::shared_ptr<RoadmapStore> storeIn(const std::string& dir) {
  RoadmapStore::Options o;
  o.dir = dir;
  o.build = "test";
  o.digest = [](const std::string&, std::int64_t) { return std::optional<std::string>("d"); };
  return RoadmapStore::open(std::move(o));
}

std::string tempPath() {
  return (std::filesystem::temp_directory_path() /
          ("pto-cache-" + std::to_string(::getpid()) + "-" +
           std::to_string(std::chrono::steady_clock::now().time_since_epoch().count())))
      .string();
}

TEST(RoadmapCache, HitsMissesAndReplaceFromTheSameGeneration) {
  RoadmapCache cache(std::size_t{64} << 20);
  EXPECT_EQ(cache.find("a"), nullptr);
  EXPECT_TRUE(cache.wants("a", 0, false));  // no entry: anything is kept
  EXPECT_TRUE(cache.offer("a", snapshotOf(10)));
  ASSERT_NE(cache.find("a"), nullptr);
  const RoadmapCache::Start first = cache.start("a");
  ASSERT_NE(first.snapshot, nullptr);
  EXPECT_EQ(first.snapshot->vertices.size(), 10u);
  ASSERT_NE(first.extra, nullptr);
  EXPECT_TRUE(first.extra->empty());
  EXPECT_GT(first.generation, 0u);
  // A job that started from this generation and added all it inherited replaces it; one that
  // stopped early, or started from another generation, may not.
  EXPECT_TRUE(cache.wants("a", first.generation, true));
  EXPECT_FALSE(cache.wants("a", first.generation, false));
  EXPECT_FALSE(cache.wants("a", first.generation + 7, true));
  EXPECT_FALSE(cache.offer("a", snapshotOf(50), first.generation + 7));
  EXPECT_TRUE(cache.offer("a", snapshotOf(20), first.generation));
  EXPECT_EQ(cache.find("a")->vertices.size(), 20u);
  EXPECT_FALSE(cache.offer("a", snapshotOf(30), first.generation));  // that generation is gone
  EXPECT_EQ(cache.find("b"), nullptr);  // another key never sees a's roadmap
  const RoadmapCache::Stats s = cache.stats();
  EXPECT_EQ(s.hits, 3u);
  EXPECT_EQ(s.misses, 2u);
  EXPECT_EQ(s.vertices_reused, 10u + 10u + 20u);
  EXPECT_EQ(s.stores, 2u);
  EXPECT_EQ(s.entries, 1u);
}

TEST(RoadmapCache, AJobThatMayNotReplaceTheEntryMergesItsOwnVertices) {
  RoadmapCache cache(std::size_t{64} << 20);
  ASSERT_TRUE(cache.offer("a", snapshotOf(10)));
  const RoadmapCache::Start a = cache.start("a");
  const RoadmapCache::Start b = cache.start("a");  // concurrent with a
  ASSERT_EQ(a.generation, b.generation);
  ASSERT_TRUE(cache.offer("a", snapshotOf(15), a.generation));  // a ends first
  EXPECT_FALSE(cache.wants("a", b.generation, true));
  cache.extend("a", {{100.0, 1.0}, {101.0, 1.0}});  // b's own vertices
  RoadmapCache::Start c = cache.start("a");
  EXPECT_EQ(c.snapshot->vertices.size(), 15u);
  ASSERT_EQ(c.extra->size(), 2u);
  EXPECT_EQ((*c.extra)[1], (core::Configuration{101.0, 1.0}));
  EXPECT_NE(c.generation, a.generation);
  cache.extend("a", {});  // nothing to merge: the entry stays as it is
  EXPECT_EQ(cache.start("a").generation, c.generation);
  // What the entry holds already (a vertex, an extra one, a repeat) is not merged again.
  cache.extend("a", {{3.0, 0.0}, {101.0, 1.0}, {5.0, 5.0}, {5.0, 5.0}});
  const RoadmapCache::Start d = cache.start("a");
  ASSERT_EQ(d.extra->size(), 3u);
  EXPECT_EQ((*d.extra)[2], (core::Configuration{5.0, 5.0}));
  c = d;
  // c holds everything (15 + 2 and its own): it replaces the entry, which has no extra then.
  ASSERT_TRUE(cache.offer("a", snapshotOf(18), c.generation));
  EXPECT_TRUE(cache.start("a").extra->empty());
  EXPECT_EQ(cache.stats().vertices_merged, 3u);
  // Without an entry (evicted) there is nothing to merge into.
  cache.extend("gone", {{1.0, 2.0}});
  EXPECT_EQ(cache.find("gone"), nullptr);
}

TEST(RoadmapCache, AnEntryHoldsABoundedNumberOfExtraVertices) {
  RoadmapCache cache(std::size_t{256} << 20);
  ASSERT_TRUE(cache.offer("a", snapshotOf(1)));
  RoadmapCache::Configurations many;
  for (std::size_t i = 0; i + 1 < RoadmapCache::kMaxExtraVertices; ++i) {
    many.push_back({static_cast<double>(i), 1.0});
  }
  cache.extend("a", std::move(many));
  cache.extend("a", {{-1.0, 2.0}, {-2.0, 2.0}, {-3.0, 2.0}});
  EXPECT_EQ(cache.start("a").extra->size(), RoadmapCache::kMaxExtraVertices);
  EXPECT_EQ(cache.stats().merges_dropped, 2u);
  EXPECT_GT(cache.stats().bytes, RoadmapCache::kMaxExtraVertices * 16);  // counted in the bound
}

core::Solid solidNamed(const std::string& name) {
  core::Solid s;
  s.name = name;
  return s;
}

TEST(RoadmapCache, AVersionWithoutARoadmapStartsFromAnEarlierOneThroughRebasableDiffs) {
  RoadmapCache cache(std::size_t{64} << 20);
  const std::string options = "\nopts";
  cache.offer("s\n1" + options, snapshotOf(10));
  cache.derive("s", 1, 2, std::vector<core::Solid>{solidNamed("a")});
  cache.derive("s", 2, 3, std::vector<core::Solid>{solidNamed("b"), solidNamed("c")});
  // Version 3 has no entry: version 1's, with every solid changed since (3 <- 2 <- 1).
  const RoadmapCache::Start three = cache.start("s\n3" + options);
  ASSERT_NE(three.snapshot, nullptr);
  EXPECT_EQ(three.snapshot->vertices.size(), 10u);
  ASSERT_TRUE(three.changed);
  ASSERT_EQ(three.changed->size(), 3u);
  EXPECT_EQ((*three.changed)[0].name, "b");
  EXPECT_EQ((*three.changed)[2].name, "a");
  // Its own entry, once there, is a plain hit.
  cache.offer("s\n3" + options, snapshotOf(12));
  const RoadmapCache::Start own = cache.start("s\n3" + options);
  ASSERT_NE(own.snapshot, nullptr);
  EXPECT_FALSE(own.changed);
  EXPECT_EQ(own.snapshot->vertices.size(), 12u);
  // Other options: no base. A diff that is not rebasable stops the chain.
  EXPECT_EQ(cache.start("s\n2\nother").snapshot, nullptr);
  cache.derive("s", 3, 4, std::nullopt);
  EXPECT_EQ(cache.start("s\n4" + options).snapshot, nullptr);
  cache.derive("s", 4, 5, std::vector<core::Solid>{});
  EXPECT_EQ(cache.start("s\n5" + options).snapshot, nullptr);
  // Another scene id never sees it.
  cache.derive("t", 1, 2, std::vector<core::Solid>{});
  EXPECT_EQ(cache.start("t\n2" + options).snapshot, nullptr);
  const RoadmapCache::Stats s = cache.stats();
  EXPECT_EQ(s.rebases, 1u);
  EXPECT_EQ(s.hits, 1u);
  EXPECT_EQ(s.misses, 4u);
}

TEST(RoadmapCache, KeepsABoundedNumberOfDiffs) {
  RoadmapCache cache(std::size_t{64} << 20);
  cache.offer("s\n1\no", snapshotOf(3));
  cache.derive("s", 1, 2, std::vector<core::Solid>{});
  ASSERT_NE(cache.start("s\n2\no").snapshot, nullptr);
  for (std::size_t k = 0; k < RoadmapCache::kMaxDerivations; ++k) {
    cache.derive("other", static_cast<std::int64_t>(k), static_cast<std::int64_t>(k) + 1, std::nullopt);
  }
  EXPECT_EQ(cache.start("s\n2\no").snapshot, nullptr);  // the oldest diff went
}

TEST(RoadmapCache, EvictsTheLeastRecentlyUsedPastItsBound) {
  const std::size_t one = snapshotOf(100)->bytes();
  RoadmapCache cache(one * 2 + one / 2);  // room for two
  cache.offer("a", snapshotOf(100));
  cache.offer("b", snapshotOf(100));
  (void)cache.find("a");  // b is now the least recently used
  cache.offer("c", snapshotOf(100));
  EXPECT_NE(cache.find("a"), nullptr);
  EXPECT_EQ(cache.find("b"), nullptr);
  EXPECT_NE(cache.find("c"), nullptr);
  EXPECT_EQ(cache.stats().evictions, 1u);
  EXPECT_LE(cache.stats().bytes, cache.maxBytes());
  // A snapshot larger than the whole bound is not kept at all.
  cache.offer("huge", snapshotOf(1000));
  EXPECT_EQ(cache.find("huge"), nullptr);
  EXPECT_EQ(cache.stats().entries, 2u);
}

TEST(RoadmapCache, ConcurrentJobsLoseNoVertex) {
  // Four threads as jobs on one key: start, "plan" (the entry's vertices and extra ones and one
  // new vertex of their own), offer or merge, 50 times each, every change written by the store's
  // writer thread meanwhile (run under TSan: docs/service.md).
  RoadmapCache cache(std::size_t{64} << 20, storeIn(tempPath()));
  const std::string key = "scene\n1\no";  // a roadmapKey: the store writes it
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&cache, &key, t] {
      for (int i = 0; i < 50; ++i) {
        const RoadmapCache::Start start = cache.start(key);
        auto mine = std::make_shared<core::RoadmapSnapshot>();
        mine->hypothesis_count = 1;
        mine->dimension = 2;
        if (start.snapshot != nullptr) {
          mine->vertices = start.snapshot->vertices;
          for (const core::Configuration& q : *start.extra) {
            mine->vertices.push_back({q, {}, {}, -1, {}});
          }
        }
        const core::Configuration own{static_cast<double>(t), static_cast<double>(i)};
        mine->vertices.push_back({own, {}, {}, -1, {}});
        if (cache.wants(key, start.generation, true) &&
            cache.offer(key, mine, start.generation)) {
          continue;
        }
        cache.extend(key, {own});
      }
    });
  }
  for (auto& th : threads) th.join();
  const RoadmapCache::Start end = cache.start(key);
  std::set<core::Configuration> all(end.extra->begin(), end.extra->end());
  for (const auto& v : end.snapshot->vertices) all.insert(v.configuration);
  EXPECT_EQ(all.size(), 200u);
  EXPECT_EQ(end.snapshot->vertices.size() + end.extra->size(), 200u);
  EXPECT_EQ(cache.stats().entries, 1u);
  cache.flush();
  EXPECT_GE(cache.stats().store.writes, 1u);
  EXPECT_EQ(cache.stats().store.files, 1u);
}

TEST(RoadmapCache, ConcurrentStartsDerivesAndOffersAcrossVersions) {
  // Jobs on versions 1..4 of one scene start, rebase and offer while PutScene notes new diffs
  // (run under TSan: docs/benchmarks.md).
  RoadmapCache cache(std::size_t{64} << 20);
  cache.offer("s\n1\no", snapshotOf(5));
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&cache, t] {
      for (int i = 1; i <= 40; ++i) {
        const std::int64_t version = 1 + (i + t) % 4;
        if (t == 0) cache.derive("s", version, version + 1, std::vector<core::Solid>(1));
        const RoadmapCache::Start start = cache.start("s\n" + std::to_string(version) + "\no");
        if (start.snapshot != nullptr) {
          EXPECT_GE(start.snapshot->vertices.size(), 5u);
          if (start.changed) cache.noteRebase(start.changed->size(), 10);
        }
        (void)cache.offer("s\n" + std::to_string(version) + "\no",
                          snapshotOf(5 + static_cast<std::size_t>(i)), start.generation);
      }
    });
  }
  for (auto& th : threads) th.join();
  const RoadmapCache::Stats s = cache.stats();
  EXPECT_EQ(s.hits + s.rebases + s.misses, 160u);
  EXPECT_GE(cache.start("s\n1\no").snapshot->vertices.size(), 5u);
}

TEST(RoadmapCache, ANewCacheOnTheSameStoreStartsFromThePersistedEntry) {
  const std::string dir = tempPath();
  const std::string key = "s\n1\no";
  {
    RoadmapCache cache(std::size_t{64} << 20, storeIn(dir));
    ASSERT_TRUE(cache.offer(key, snapshotOf(30)));
    cache.extend(key, {{7.0, 7.0}});
    cache.flush();
    EXPECT_GE(cache.stats().store.writes, 1u);
  }
  {
    RoadmapCache cache(std::size_t{64} << 20, storeIn(dir));
    const RoadmapCache::Start start = cache.start(key);
    ASSERT_NE(start.snapshot, nullptr);
    EXPECT_EQ(start.snapshot->vertices.size(), 30u);
    ASSERT_EQ(start.extra->size(), 1u);
    EXPECT_EQ(cache.stats().store.loads, 1u);
    EXPECT_EQ(cache.stats().hits, 1u);
    EXPECT_EQ(cache.start("s\n1\nother").snapshot, nullptr);  // other options: no file
  }
  // The memory bound applies to what is loaded.
  RoadmapCache small(snapshotOf(30)->bytes() / 2, storeIn(dir));
  EXPECT_EQ(small.start(key).snapshot, nullptr);
  EXPECT_EQ(small.stats().entries, 0u);
}

// ----- Diffs read from the scene registry on a miss ---------------------------------------------

pto::v1::Scene doorsScene() {
  return io::loadSceneProtoFile(std::string(PTO_SOURCE_DIR) + "/scenes/doors.json");
}

// A cache (on `store`, if given) whose misses read diffs from `registry` with the rule PutScene
// uses (previousVersionDiff), the versions read appended to `reads`.
std::unique_ptr<RoadmapCache> cacheReading(const SceneRegistry& registry,
                                           std::vector<std::int64_t>& reads,
                                           std::shared_ptr<RoadmapStore> store = nullptr) {
  return std::make_unique<RoadmapCache>(
      std::size_t{64} << 20, std::move(store),
      [&registry, &reads](const std::string& id, std::int64_t version) {
        reads.push_back(version);
        return previousVersionDiff(registry, id, version);
      });
}

const std::string kOptions = "\nopts";

TEST(RoadmapCache, AMissReadsTheDiffsItWasNotToldFromTheSceneRegistryOnce) {
  InMemorySceneRegistry registry;
  pto::v1::Scene scene = doorsScene();
  ASSERT_TRUE(registry.put("s", scene).ok());  // 1
  scene.mutable_obstacles(0)->mutable_pose()->mutable_position()->set_x(2.0);
  ASSERT_TRUE(registry.put("s", scene).ok());  // 2: one obstacle moved
  ASSERT_TRUE(registry.put("s", scene).ok());  // 3: the same as 2
  std::vector<std::int64_t> reads;
  const auto cache = cacheReading(registry, reads);
  cache->offer("s\n1" + kOptions, snapshotOf(10));
  // Version 3 reads its diff, then version 2's (the chain back to version 1's entry), and is
  // rebased with the moved obstacle where it was and where it is.
  const RoadmapCache::Start three = cache->start("s\n3" + kOptions);
  ASSERT_NE(three.snapshot, nullptr);
  EXPECT_EQ(three.snapshot->vertices.size(), 10u);
  ASSERT_TRUE(three.changed);
  EXPECT_EQ(three.changed->size(), 2u);
  EXPECT_EQ(reads, (std::vector<std::int64_t>{3, 2}));
  // Noted: version 2 is rebased without reading again; version 1 has nothing before it (a miss
  // under other options reads nothing).
  EXPECT_NE(cache->start("s\n2" + kOptions).snapshot, nullptr);
  EXPECT_NE(cache->start("s\n1" + kOptions).snapshot, nullptr);
  EXPECT_EQ(cache->start("s\n1\nother").snapshot, nullptr);
  EXPECT_EQ(reads.size(), 2u);
  // Another robot is not rebasable: noted as such at the first miss, and cold every time.
  scene.mutable_robot()->mutable_footprint()->mutable_disk()->set_radius(0.21);
  ASSERT_TRUE(registry.put("s", scene).ok());  // 4
  EXPECT_EQ(cache->start("s\n4" + kOptions).snapshot, nullptr);
  EXPECT_EQ(cache->start("s\n4" + kOptions).snapshot, nullptr);
  EXPECT_EQ(reads, (std::vector<std::int64_t>{3, 2, 4}));
  const RoadmapCache::Stats stats = cache->stats();
  EXPECT_EQ(stats.rebases, 2u);
  EXPECT_EQ(stats.hits, 1u);
  EXPECT_EQ(stats.misses, 3u);
}

TEST(RoadmapCache, VersionsTheRegistryNoLongerKeepsEndTheChain) {
  InMemorySceneRegistry registry;
  VersionRetention retention;
  retention.keep_versions = 2;
  registry.setRetention(retention);
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(registry.put("s", doorsScene()).ok());  // 1 dropped
  std::vector<std::int64_t> reads;
  const auto cache = cacheReading(registry, reads);
  cache->offer("s\n1" + kOptions, snapshotOf(10));
  // 3 <- 2 is rebasable (no change), 2 <- 1 is not known any more: cold, and not read again.
  EXPECT_EQ(cache->start("s\n3" + kOptions).snapshot, nullptr);
  EXPECT_EQ(cache->start("s\n3" + kOptions).snapshot, nullptr);
  EXPECT_EQ(reads, (std::vector<std::int64_t>{3, 2}));
  // A version the registry never had, and an id it never had: cold, read once each.
  EXPECT_EQ(cache->start("s\n9" + kOptions).snapshot, nullptr);
  EXPECT_EQ(cache->start("s\n9" + kOptions).snapshot, nullptr);
  EXPECT_EQ(cache->start("t\n2" + kOptions).snapshot, nullptr);
  EXPECT_EQ(reads, (std::vector<std::int64_t>{3, 2, 9, 2}));
  EXPECT_EQ(cache->stats().misses, 5u);
}

TEST(RoadmapCache, AnEarlierVersionsPersistedEntryIsLoadedToRebase) {
  InMemorySceneRegistry registry;
  ASSERT_TRUE(registry.put("s", doorsScene()).ok());
  ASSERT_TRUE(registry.put("s", doorsScene()).ok());
  const std::string dir = tempPath();
  {
    RoadmapCache before(std::size_t{64} << 20, storeIn(dir));
    ASSERT_TRUE(before.offer("s\n1" + kOptions, snapshotOf(30)));
    before.flush();
  }
  // A new cache (a restarted server): version 2 has no file of its own and no diff noted; it
  // reads the diff and loads version 1's file.
  std::vector<std::int64_t> reads;
  const auto cache = cacheReading(registry, reads, storeIn(dir));
  const RoadmapCache::Start two = cache->start("s\n2" + kOptions);
  ASSERT_NE(two.snapshot, nullptr);
  EXPECT_EQ(two.snapshot->vertices.size(), 30u);
  ASSERT_TRUE(two.changed);
  EXPECT_TRUE(two.changed->empty());
  EXPECT_EQ(reads, (std::vector<std::int64_t>{2}));
  EXPECT_EQ(cache->stats().store.loads, 1u);
  EXPECT_EQ(cache->stats().rebases, 1u);
  EXPECT_EQ(cache->stats().misses, 0u);
  std::filesystem::remove_all(dir);
}

TEST(RoadmapCache, ConcurrentMissesReadDiffsAndStartFromTheRebasedRoadmaps) {
  // Jobs on versions 2..5 start at once on a cache told no diff (run under TSan: the reads are
  // outside the lock). Every version is doors unchanged: each start is a rebase or a hit.
  InMemorySceneRegistry registry;
  for (int v = 1; v <= 5; ++v) ASSERT_TRUE(registry.put("s", doorsScene()).ok());
  std::atomic<int> reads{0};
  RoadmapCache cache(std::size_t{64} << 20, nullptr,
                     [&registry, &reads](const std::string& id, std::int64_t version) {
                       ++reads;
                       return previousVersionDiff(registry, id, version);
                     });
  cache.offer("s\n1" + kOptions, snapshotOf(5));
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&cache, t] {
      for (int i = 0; i < 8; ++i) {
        const std::string key = "s\n" + std::to_string(2 + (i + t) % 4) + kOptions;
        const RoadmapCache::Start start = cache.start(key);
        EXPECT_NE(start.snapshot, nullptr) << key;
        (void)cache.offer(key, snapshotOf(6), start.generation);
      }
    });
  }
  for (auto& th : threads) th.join();
  const RoadmapCache::Stats s = cache.stats();
  EXPECT_EQ(s.misses, 0u);
  EXPECT_EQ(s.hits + s.rebases, 32u);
  // Each of the 4 diffs once, but for starts that found it missing at the same time.
  EXPECT_GE(reads.load(), 4);
  EXPECT_LE(reads.load(), 16);
}

}  // namespace
}  // namespace pto::server
