// RoadmapCache on its own: hits and misses, replace-if-larger, the LRU bound, concurrent use.

#include "pto/server/roadmap_cache.h"

#include <thread>
#include <vector>

#include <gtest/gtest.h>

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
    s->vertices.push_back(v);
  }
  return s;
}

TEST(RoadmapCache, HitsMissesAndReplaceIfLarger) {
  RoadmapCache cache(std::size_t{64} << 20);
  EXPECT_EQ(cache.find("a"), nullptr);
  cache.offer("a", snapshotOf(10));
  ASSERT_NE(cache.find("a"), nullptr);
  EXPECT_EQ(cache.find("a")->vertices.size(), 10u);
  EXPECT_FALSE(cache.wants("a", 10));
  EXPECT_TRUE(cache.wants("a", 11));
  EXPECT_TRUE(cache.wants("b", 1));
  cache.offer("a", snapshotOf(5));  // smaller: kept the larger one
  EXPECT_EQ(cache.find("a")->vertices.size(), 10u);
  cache.offer("a", snapshotOf(20));
  EXPECT_EQ(cache.find("a")->vertices.size(), 20u);
  EXPECT_EQ(cache.find("b"), nullptr);  // another key never sees a's roadmap
  const RoadmapCache::Stats s = cache.stats();
  EXPECT_EQ(s.hits, 4u);
  EXPECT_EQ(s.misses, 2u);
  EXPECT_EQ(s.vertices_reused, 10u + 10u + 10u + 20u);
  EXPECT_EQ(s.stores, 2u);
  EXPECT_EQ(s.entries, 1u);
  EXPECT_EQ(s.bytes, snapshotOf(20)->bytes());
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

TEST(RoadmapCache, ConcurrentFindsAndOffersKeepTheLargest) {
  RoadmapCache cache(std::size_t{64} << 20);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&cache, t] {
      for (std::size_t i = 1; i <= 50; ++i) {
        const auto found = cache.find("scene");
        if (found != nullptr) {
          EXPECT_GE(found->vertices.size(), 1u);
        }
        cache.offer("scene", snapshotOf(i * 4 + static_cast<std::size_t>(t)));
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(cache.find("scene")->vertices.size(), 50u * 4u + 3u);
  EXPECT_EQ(cache.stats().entries, 1u);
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
        cache.offer("s\n" + std::to_string(version) + "\no",
                    snapshotOf(5 + static_cast<std::size_t>(i)));
      }
    });
  }
  for (auto& th : threads) th.join();
  const RoadmapCache::Stats s = cache.stats();
  EXPECT_EQ(s.hits + s.rebases + s.misses, 160u);
  EXPECT_EQ(cache.start("s\n1\no").snapshot->vertices.size(), 45u);
}

}  // namespace
}  // namespace pto::server
