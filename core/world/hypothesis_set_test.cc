#include "pto/core/world/hypothesis_set.h"

#include <random>
#include <set>
#include <unordered_set>
#include <vector>

#include <gtest/gtest.h>

#include "pto/core/testing/test_scenes.h"

namespace pto::core {
namespace {

// Sizes on both sides of the 64-bit word boundaries.
const std::vector<int> kSizes = {1, 63, 64, 65, 127, 128, 129, 200, 1024};

/// A random set over `size` hypotheses, each member with probability `p`, and its members.
HypothesisSet randomSet(int size, double p, std::mt19937_64& rng, std::set<int>* members) {
  std::bernoulli_distribution coin(p);
  HypothesisSet s(size);
  for (int h = 0; h < size; ++h) {
    if (coin(rng)) {
      s.set(h);
      if (members != nullptr) members->insert(h);
    }
  }
  return s;
}

std::vector<int> sorted(const std::set<int>& s) { return {s.begin(), s.end()}; }

TEST(HypothesisSet, DefaultIsEmptyOfSizeZero) {
  const HypothesisSet s;
  EXPECT_EQ(s.size(), 0);
  EXPECT_TRUE(s.empty());
  EXPECT_EQ(s.count(), 0);
  EXPECT_TRUE(s.indices().empty());
  EXPECT_EQ(s.toString(), "{}");
}

TEST(HypothesisSet, EmptyAndFullAtEverySize) {
  for (int n : kSizes) {
    SCOPED_TRACE(n);
    const HypothesisSet empty(n);
    const HypothesisSet full(n, true);
    EXPECT_EQ(empty.size(), n);
    EXPECT_EQ(full.size(), n);
    EXPECT_TRUE(empty.empty());
    EXPECT_FALSE(full.empty());
    EXPECT_EQ(empty.count(), 0);
    // The tail bits past `size` must be zero: count would include them otherwise.
    EXPECT_EQ(full.count(), n);
    std::vector<int> all(n);
    for (int h = 0; h < n; ++h) all[h] = h;
    EXPECT_EQ(full.indices(), all);
    for (int h = 0; h < n; ++h) {
      EXPECT_TRUE(full.test(h));
      EXPECT_FALSE(empty.test(h));
    }
  }
}

TEST(HypothesisSet, FullSetTailBitsAreClear) {
  // A full set equals a set with every member set one by one (equality compares the words, so
  // any stray tail bit would show here), and removing every member leaves an empty set.
  for (int n : kSizes) {
    SCOPED_TRACE(n);
    HypothesisSet built(n);
    for (int h = 0; h < n; ++h) built.set(h);
    const HypothesisSet full(n, true);
    EXPECT_EQ(built, full);
    EXPECT_EQ(built.hash(), full.hash());
    HypothesisSet drained = full;
    for (int h = 0; h < n; ++h) drained.reset(h);
    EXPECT_TRUE(drained.empty());
    EXPECT_EQ(drained, HypothesisSet(n));
    // The complement of the empty set within the full set is the full set.
    HypothesisSet comp(n, true);
    comp.subtract(HypothesisSet(n));
    EXPECT_EQ(comp.count(), n);
  }
}

TEST(HypothesisSet, SetResetTestAroundWordBoundaries) {
  for (int n : kSizes) {
    SCOPED_TRACE(n);
    HypothesisSet s(n);
    std::vector<int> probe = {0, n - 1};
    for (int b : {62, 63, 64, 65, 127, 128, 199, 1023}) {
      if (b < n) probe.push_back(b);
    }
    for (int h : probe) {
      s.set(h);
      EXPECT_TRUE(s.test(h));
    }
    const std::set<int> expected(probe.begin(), probe.end());
    EXPECT_EQ(s.count(), static_cast<int>(expected.size()));
    EXPECT_EQ(s.indices(), sorted(expected));
    for (int h = 0; h < n; ++h) EXPECT_EQ(s.test(h), expected.count(h) == 1) << h;
    s.set(n - 1);  // setting twice keeps one member
    EXPECT_EQ(s.count(), static_cast<int>(expected.size()));
    s.reset(n - 1);
    EXPECT_FALSE(s.test(n - 1));
    s.reset(n - 1);  // resetting a non-member is a no-op
    EXPECT_EQ(s.count(), static_cast<int>(expected.size()) - 1);
    s.clear();
    EXPECT_TRUE(s.empty());
    EXPECT_EQ(s.size(), n);
  }
}

TEST(HypothesisSet, OperationsMatchStdSet) {
  std::mt19937_64 rng(42);
  for (int n : kSizes) {
    for (int trial = 0; trial < 20; ++trial) {
      SCOPED_TRACE(::testing::Message() << "n=" << n << " trial=" << trial);
      std::set<int> ma, mb;
      const double p = trial % 4 == 0 ? 0.02 : 0.5;
      const HypothesisSet a = randomSet(n, p, rng, &ma);
      const HypothesisSet b = randomSet(n, p, rng, &mb);
      std::set<int> inter, uni, diff;
      for (int h : ma) {
        if (mb.count(h)) inter.insert(h);
        else diff.insert(h);
      }
      uni = ma;
      uni.insert(mb.begin(), mb.end());

      EXPECT_EQ((a & b).indices(), sorted(inter));
      EXPECT_EQ((a | b).indices(), sorted(uni));
      HypothesisSet d = a;
      d.subtract(b);
      EXPECT_EQ(d.indices(), sorted(diff));
      HypothesisSet c = a;
      c &= b;
      EXPECT_EQ(c, a & b);
      c = a;
      c |= b;
      EXPECT_EQ(c, a | b);

      EXPECT_EQ(a.count(), static_cast<int>(ma.size()));
      EXPECT_EQ(a.empty(), ma.empty());
      EXPECT_EQ(a.indices(), sorted(ma));
      EXPECT_EQ(a.intersects(b), !inter.empty());
      EXPECT_EQ(a.isSubsetOf(b), diff.empty());
      EXPECT_TRUE((a & b).isSubsetOf(a));
      EXPECT_TRUE((a & b).isSubsetOf(b));
      EXPECT_TRUE(a.isSubsetOf(a | b));
      EXPECT_TRUE(a.isSubsetOf(HypothesisSet(n, true)));
      EXPECT_TRUE(HypothesisSet(n).isSubsetOf(a));
      EXPECT_FALSE(HypothesisSet(n).intersects(a));
      EXPECT_EQ(a.intersects(HypothesisSet(n, true)), !ma.empty());
    }
  }
}

TEST(HypothesisSet, SubsetAndIntersectsAcrossWords) {
  // Members only in the last word must be seen by the word loops.
  HypothesisSet a(200), b(200);
  a.set(199);
  EXPECT_FALSE(a.isSubsetOf(b));
  EXPECT_FALSE(a.intersects(b));
  b.set(199);
  EXPECT_TRUE(a.isSubsetOf(b));
  EXPECT_TRUE(a.intersects(b));
  b.set(3);
  EXPECT_TRUE(a.isSubsetOf(b));
  EXPECT_FALSE(b.isSubsetOf(a));
  a.set(64);
  EXPECT_FALSE(a.isSubsetOf(b));
}

TEST(HypothesisSet, ForEachVisitsMembersInIncreasingOrder) {
  HypothesisSet s(1024);
  const std::vector<int> members = {0, 1, 63, 64, 65, 511, 512, 1000, 1023};
  for (int h : members) s.set(h);
  std::vector<int> visited;
  s.forEach([&](int h) { visited.push_back(h); });
  EXPECT_EQ(visited, members);
  EXPECT_EQ(s.indices(), members);
  EXPECT_EQ(s.toString(), "{0,1,63,64,65,511,512,1000,1023}");
}

TEST(HypothesisSet, EqualityAndHash) {
  std::mt19937_64 rng(7);
  for (int n : kSizes) {
    SCOPED_TRACE(n);
    const HypothesisSet a = randomSet(n, 0.5, rng, nullptr);
    HypothesisSet b(n);
    a.forEach([&](int h) { b.set(h); });
    EXPECT_EQ(a, b);
    EXPECT_FALSE(a != b);
    EXPECT_EQ(a.hash(), b.hash());
    EXPECT_EQ(HypothesisSetHash{}(a), a.hash());
    // Flipping any one bit breaks equality.
    for (int h : {0, n / 2, n - 1}) {
      HypothesisSet c = a;
      if (c.test(h)) c.reset(h);
      else c.set(h);
      EXPECT_NE(a, c) << h;
    }
  }
  // Same members, different size: not equal.
  HypothesisSet s64(64), s65(65);
  s64.set(5);
  s65.set(5);
  EXPECT_NE(s64, s65);
  EXPECT_NE(HypothesisSet(1), HypothesisSet(2));
}

TEST(HypothesisSet, HashSpreadsSingletons) {
  // Every singleton and every pair of a 200-set hashes differently (a weak but real check that
  // the hash depends on the bit position and on all words).
  std::unordered_set<std::size_t> hashes;
  int made = 0;
  for (int i = 0; i < 200; ++i) {
    HypothesisSet s(200);
    s.set(i);
    hashes.insert(s.hash());
    ++made;
    for (int j = i + 1; j < 200; j += 7) {
      HypothesisSet t = s;
      t.set(j);
      hashes.insert(t.hash());
      ++made;
    }
  }
  EXPECT_EQ(static_cast<int>(hashes.size()), made);
  // The top bits of different words must not cancel or stand in for each other.
  auto of = [](std::vector<int> members) {
    HypothesisSet s(200);
    for (int h : members) s.set(h);
    return s.hash();
  };
  EXPECT_NE(of({63}), of({127}));
  EXPECT_NE(of({63}), of({191}));
  EXPECT_NE(of({63, 127}), of({}));
  EXPECT_NE(of({62, 126}), of({}));
  // Usable as a key.
  std::unordered_set<HypothesisSet, HypothesisSetHash> keys;
  keys.insert(HypothesisSet(65, true));
  keys.insert(HypothesisSet(65, true));
  keys.insert(HypothesisSet(65));
  EXPECT_EQ(keys.size(), 2U);
}

}  // namespace
}  // namespace pto::core
