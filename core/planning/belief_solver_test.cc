#include "pto/core/planning/belief_solver.h"

#include <cmath>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "pto/core/robot/configuration_space.h"
#include "pto/core/planning/path_tree_extractor.h"
#include "pto/core/testing/test_scenes.h"

namespace pto::core {
namespace {

/// A scene whose only use is its hypothesis space: `objects` two-state objects, all combinations.
Scene hypothesisScene(int objects) {
  Scene scene = testing::emptyScene(RobotKind::kDisk);
  for (int o = 0; o < objects; ++o) {
    UncertainObject obj;
    obj.id = "o" + std::to_string(o);
    obj.states.push_back(ObjectState{"a", {}});
    obj.states.push_back(ObjectState{"b", {testing::box(o, 3, 0.5, 0.1, 0.1, 0.1)}});
    scene.objects.push_back(obj);
  }
  return scene;
}

HypothesisSet randomSubset(std::mt19937_64& rng, int n, double p) {
  std::bernoulli_distribution coin(p);
  HypothesisSet s(n);
  for (int h = 0; h < n; ++h) {
    if (coin(rng)) s.set(h);
  }
  return s;
}

/// Builds a random annotated roadmap: random validity, goal and edge masks, and random outcome
/// partitions at some vertices.
void buildRandomRoadmap(std::mt19937_64& rng, const ConfigurationSpace& space, int n_h,
                        int vertices, int edges, Roadmap& roadmap) {
  std::uniform_real_distribution<double> coord(-4.0, 4.0);
  std::bernoulli_distribution informative(0.4), goal(0.35);
  for (int v = 0; v < vertices; ++v) {
    auto* s = space.allocState();
    space.setPose2(coord(rng), coord(rng), 0.0, s);
    HypothesisSet valid = v == 0 ? HypothesisSet(n_h, true) : randomSubset(rng, n_h, 0.85);
    if (valid.empty()) valid.set(0);
    HypothesisSet g = (v > 0 && goal(rng)) ? randomSubset(rng, n_h, 0.6) & valid : HypothesisSet(n_h);
    std::vector<OutcomeClass> partition;
    if (v > 0 && informative(rng)) {
      std::uniform_int_distribution<int> k(2, 3);
      const int classes = k(rng);
      std::uniform_int_distribution<int> pick(0, classes - 1);
      partition.resize(classes);
      for (auto& c : partition) c.hypotheses = HypothesisSet(n_h);
      for (int h = 0; h < n_h; ++h) partition[pick(rng)].hypotheses.set(h);
      std::vector<OutcomeClass> nonempty;
      for (auto& c : partition) {
        if (!c.hypotheses.empty()) nonempty.push_back(c);
      }
      partition = nonempty.size() >= 2 ? nonempty : std::vector<OutcomeClass>{};
    }
    roadmap.addVertex(s, valid, g, partition);
  }
  std::uniform_int_distribution<int> pick(0, vertices - 1);
  std::set<std::pair<int, int>> used;
  for (int e = 0; e < edges; ++e) {
    const int a = pick(rng), b = pick(rng);
    if (a == b || used.count({std::min(a, b), std::max(a, b)})) continue;
    used.insert({std::min(a, b), std::max(a, b)});
    HypothesisSet mask = randomSubset(rng, n_h, 0.8) & roadmap.vertex(a).valid & roadmap.vertex(b).valid;
    if (mask.empty()) continue;
    const double cost = space.distance(roadmap.vertex(a).state, roadmap.vertex(b).state);
    roadmap.addEdge(a, b, cost, mask, true);
  }
}

/// Enumerates every policy from (v, b): give up, stop at a goal, observe, or move along any edge
/// valid in b to a vertex not yet visited in this belief. Exponential; small graphs only.
Value bruteForce(const Roadmap& roadmap, const HypothesisSpace& hyps, double obs_cost, int v,
                 const HypothesisSet& b, std::vector<char>& visited) {
  Value best{1.0, 0.0};
  if (b.isSubsetOf(roadmap.vertex(v).goal)) best = Value{0.0, 0.0};
  const int p = roadmap.vertex(v).partition;
  if (p >= 0) {
    std::vector<HypothesisSet> children;
    for (const auto& c : roadmap.partition(p)) {
      HypothesisSet child = b & c.hypotheses;
      if (!child.empty()) children.push_back(child);
    }
    if (children.size() >= 2) {
      Value q{0.0, obs_cost, 1.0};
      const double pb = hyps.probability(b);
      for (const auto& child : children) {
        std::vector<char> fresh(roadmap.vertexCount(), 0);
        fresh[v] = 1;
        const Value vc = bruteForce(roadmap, hyps, obs_cost, v, child, fresh);
        const double w = hyps.probability(child) / pb;
        q.unsolved += w * vc.unsolved;
        q.cost += w * vc.cost;
        q.observations += w * vc.observations;
      }
      if (q < best) best = q;
    }
  }
  for (const auto& e : roadmap.outEdges(v)) {
    if (visited[e.to] || !b.isSubsetOf(roadmap.mask(e.mask))) continue;
    visited[e.to] = 1;
    Value vw = bruteForce(roadmap, hyps, obs_cost, e.to, b, visited);
    visited[e.to] = 0;
    vw.cost += e.cost;
    if (vw < best) best = vw;
  }
  return best;
}

/// Checks one random instance; returns true when its optimal tree observes and solves something.
bool checkRandomInstance(int seed) {
  std::mt19937_64 rng(seed);
  const int objects = 1 + seed % 3;  // 2, 4 or 8 hypotheses
  const Scene scene = hypothesisScene(objects);
  const HypothesisSpace hyps(scene);
  const ConfigurationSpace space(scene.robot, scene.planner.cost);
  Roadmap roadmap(space);
  buildRandomRoadmap(rng, space, hyps.size(), 8, 18, roadmap);
  const double obs_cost = (seed % 2) * 0.25;

  BeliefSolver solver(roadmap, hyps, obs_cost, BeliefSolver::Strategy::kBounded);
  EXPECT_TRUE(solver.solve(0));
  const Value dp = solver.value(BeliefSolver::initialBelief(), 0);
  // The unpruned solve of every reachable belief agrees with the bounded search.
  BeliefSolver exhaustive(roadmap, hyps, obs_cost, BeliefSolver::Strategy::kExhaustive);
  EXPECT_TRUE(exhaustive.solve(0));
  const Value all = exhaustive.value(BeliefSolver::initialBelief(), 0);
  EXPECT_NEAR(dp.unsolved, all.unsolved, 1e-9) << "seed " << seed;
  EXPECT_NEAR(dp.cost, all.cost, 1e-9) << "seed " << seed;
  EXPECT_LE(solver.expandedCount(), exhaustive.expandedCount()) << "seed " << seed;

  std::vector<char> visited(roadmap.vertexCount(), 0);
  visited[0] = 1;
  const Value brute = bruteForce(roadmap, hyps, obs_cost, 0, hyps.all(), visited);
  EXPECT_NEAR(dp.unsolved, brute.unsolved, 1e-9) << "seed " << seed;
  EXPECT_NEAR(dp.cost, brute.cost, 1e-9) << "seed " << seed;

  if (dp.unsolved < 1.0 - 1e-12) {
    const PathTree tree = PathTreeExtractor(roadmap, solver, hyps).extract(0);
    EXPECT_NEAR(tree.expected_cost, dp.cost, 1e-9) << "seed " << seed;
    EXPECT_NEAR(1.0 - tree.solved_probability, dp.unsolved, 1e-9) << "seed " << seed;
    // Every hypothesis ends in exactly one leaf whose belief contains it.
    for (const auto& t : tree.trajectories) {
      const auto& leaf = tree.nodes[t.leaf];
      EXPECT_TRUE(leaf.children.empty());
      EXPECT_NE(std::find(leaf.belief.begin(), leaf.belief.end(), t.hypothesis), leaf.belief.end());
    }
    return tree.observationCount() > 0 && tree.solved_probability > 0.0;
  }
  return false;
}

TEST(BeliefSolver, MatchesPolicyEnumerationOnRandomGraphs) {
  int interesting = 0;
  for (int seed = 1; seed <= 300; ++seed) interesting += checkRandomInstance(seed) ? 1 : 0;
  // The instances must exercise observations, not only plain shortest paths.
  EXPECT_GE(interesting, 30);
  std::printf("%d of 300 random instances have an optimal tree that observes and solves\n",
              interesting);
}

TEST(BeliefSolver, CreatesOnlyReachableBeliefs) {
  // A chain 0 - 1 - 2 where only vertex 2 observes; vertex 1 is valid only in half the
  // hypotheses, so in the initial belief the robot cannot get past it and vertex 2's partition
  // must not create any belief.
  const Scene scene = hypothesisScene(2);
  const HypothesisSpace hyps(scene);
  const ConfigurationSpace space(scene.robot, scene.planner.cost);
  Roadmap roadmap(space);
  auto add = [&](double x, HypothesisSet valid, std::vector<OutcomeClass> partition) {
    auto* s = space.allocState();
    space.setPose2(x, 0.0, 0.0, s);
    return roadmap.addVertex(s, valid, HypothesisSet(hyps.size()), std::move(partition));
  };
  HypothesisSet half = hyps.stateMask(0, 0);
  add(0.0, hyps.all(), {});
  add(1.0, half, {});
  std::vector<OutcomeClass> partition(2);
  partition[0].hypotheses = hyps.stateMask(1, 0);
  partition[1].hypotheses = hyps.stateMask(1, 1);
  add(2.0, hyps.all(), partition);
  roadmap.addEdge(0, 1, 1.0, half, true);
  roadmap.addEdge(1, 2, 1.0, half, true);
  BeliefSolver solver(roadmap, hyps, 0.0);
  solver.solve(0);
  EXPECT_EQ(solver.beliefs().size(), 1U);
  EXPECT_EQ(solver.belief(0).reach.size(), 1U);
  EXPECT_EQ(solver.observationEdgeCount(), 0U);
}

TEST(BeliefSolver, HandlesMoreThan64Hypotheses) {
  // 7 objects: 128 hypotheses. Observation at vertex 1 reveals object 0; the goal for the
  // hypotheses with object 0 in state a is vertex 2, for the others vertex 3.
  const Scene scene = hypothesisScene(7);
  const HypothesisSpace hyps(scene);
  ASSERT_EQ(hyps.size(), 128);
  const ConfigurationSpace space(scene.robot, scene.planner.cost);
  Roadmap roadmap(space);
  auto add = [&](double x, double y, HypothesisSet goal, std::vector<OutcomeClass> partition) {
    auto* s = space.allocState();
    space.setPose2(x, y, 0.0, s);
    return roadmap.addVertex(s, hyps.all(), goal, std::move(partition));
  };
  std::vector<OutcomeClass> partition(2);
  partition[0].hypotheses = hyps.stateMask(0, 0);
  partition[1].hypotheses = hyps.stateMask(0, 1);
  add(0, 0, HypothesisSet(128), {});
  add(1, 0, HypothesisSet(128), partition);
  add(1, 1, hyps.stateMask(0, 0), {});
  add(1, -2, hyps.stateMask(0, 1), {});
  roadmap.addEdge(0, 1, 1.0, hyps.all(), true);
  roadmap.addEdge(1, 2, 1.0, hyps.all(), true);
  roadmap.addEdge(1, 3, 2.0, hyps.all(), true);
  BeliefSolver solver(roadmap, hyps, 0.0);
  solver.solve(0);
  const Value v = solver.value(0, 0);
  EXPECT_NEAR(v.unsolved, 0.0, 1e-12);
  EXPECT_NEAR(v.cost, 1.0 + 0.5 * 1.0 + 0.5 * 2.0, 1e-12);
  EXPECT_EQ(solver.beliefs().size(), 3U);
}

}  // namespace
}  // namespace pto::core

namespace pto::core {
namespace {

TEST(BeliefSolver, StopsWhenInterruptedOrOverItsMemoryLimit) {
  // 256 hypotheses on a connected random roadmap whose vertices each see one of six objects:
  // the unpruned solve builds up to 3^6 beliefs.
  std::mt19937_64 rng(7);
  const Scene scene = hypothesisScene(8);
  const HypothesisSpace hyps(scene);
  const ConfigurationSpace space(scene.robot, scene.planner.cost);
  Roadmap roadmap(space);
  const int n = 13;
  std::uniform_real_distribution<double> coord(-4.0, 4.0);
  for (int v = 0; v < n; ++v) {
    auto* s = space.allocState();
    space.setPose2(coord(rng), coord(rng), 0.0, s);
    std::vector<OutcomeClass> partition(2);
    partition[0].hypotheses = hyps.stateMask(v % 6, 0);
    partition[1].hypotheses = hyps.stateMask(v % 6, 1);
    const HypothesisSet goal = v % 7 == 6 ? randomSubset(rng, hyps.size(), 0.5) : HypothesisSet(hyps.size());
    roadmap.addVertex(s, hyps.all(), goal, v == 0 ? std::vector<OutcomeClass>{} : partition);
  }
  std::uniform_int_distribution<int> pick(0, n - 1);
  for (int v = 1; v < n; ++v) {
    const int u = pick(rng) % v;
    roadmap.addEdge(u, v, space.distance(roadmap.vertex(u).state, roadmap.vertex(v).state),
                    hyps.all(), true);
  }
  for (const auto strategy : {BeliefSolver::Strategy::kExhaustive, BeliefSolver::Strategy::kBounded,
                              BeliefSolver::Strategy::kIncremental}) {
    BeliefSolver full(roadmap, hyps, 0.1, strategy);
    ASSERT_TRUE(full.solve(0));
    const Value v = full.value(0, 0);

    BeliefSolver solver(roadmap, hyps, 0.1, strategy);
    int polls = 0;
    EXPECT_FALSE(solver.solve(0, [&]() { return ++polls >= 3; }));
    EXPECT_FALSE(solver.solved());
    EXPECT_EQ(polls, 3);
    // The next solve starts afresh and finds the same value.
    ASSERT_TRUE(solver.solve(0));
    EXPECT_NEAR(solver.value(0, 0).cost, v.cost, 1e-9);

    if (full.expandedCount() > BeliefSolver::kMemoryCheckBeliefs) {
      BeliefSolver limited(roadmap, hyps, 0.1, strategy);
      limited.setMemoryLimit(1);
      EXPECT_FALSE(limited.solve(0));
      EXPECT_LE(limited.expandedCount(), BeliefSolver::kMemoryCheckBeliefs + 1);
      EXPECT_GT(limited.memoryBytes(), 1U);
    }
    std::printf("strategy %d: %zu beliefs expanded of %zu created\n", static_cast<int>(strategy),
                full.expandedCount(), full.beliefs().size());
  }
}

}  // namespace
}  // namespace pto::core

namespace pto::core {
namespace {

/// Grows a random roadmap in steps (new vertices, edges from them to older vertices and, now and
/// then, between older vertices) and solves after each step: the kept, incremental solve gives
/// the same value as a solve from scratch, and its tree costs what its value says.
bool checkIncrementalInstance(int seed) {
  std::mt19937_64 rng(seed * 7919 + 3);
  const int objects = 1 + seed % 3;  // 2, 4 or 8 hypotheses
  const Scene scene = hypothesisScene(objects);
  const HypothesisSpace hyps(scene);
  const ConfigurationSpace space(scene.robot, scene.planner.cost);
  Roadmap roadmap(space);
  const double obs_cost = (seed % 2) * 0.25;
  // Step 0: a small random roadmap; then growth steps of 1 to 4 vertices.
  buildRandomRoadmap(rng, space, hyps.size(), 4, 6, roadmap);
  BeliefSolver incremental(roadmap, hyps, obs_cost, BeliefSolver::Strategy::kIncremental);
  std::bernoulli_distribution informative(0.4), goal(0.3), old_edge(0.3);
  std::uniform_real_distribution<double> coord(-4.0, 4.0);
  bool observed = false;
  for (int step = 0; step < 6; ++step) {
    if (step > 0) {
      const int added = 1 + static_cast<int>(rng() % 4);
      for (int a = 0; a < added; ++a) {
        auto* s = space.allocState();
        space.setPose2(coord(rng), coord(rng), 0.0, s);
        HypothesisSet valid = randomSubset(rng, hyps.size(), 0.85);
        if (valid.empty()) valid.set(0);
        const HypothesisSet g = goal(rng) ? randomSubset(rng, hyps.size(), 0.6) & valid
                                          : HypothesisSet(hyps.size());
        std::vector<OutcomeClass> partition;
        if (informative(rng)) {
          partition.resize(2);
          for (auto& c : partition) c.hypotheses = HypothesisSet(hyps.size());
          for (int h = 0; h < hyps.size(); ++h) partition[rng() % 2].hypotheses.set(h);
          if (partition[0].hypotheses.empty() || partition[1].hypotheses.empty()) partition.clear();
        }
        const int v = roadmap.addVertex(s, valid, g, partition);
        for (int k = 0; k < 3; ++k) {
          const int u = static_cast<int>(rng() % static_cast<std::uint64_t>(v));
          const HypothesisSet mask =
              randomSubset(rng, hyps.size(), 0.8) & roadmap.vertex(u).valid & valid;
          if (mask.empty()) continue;
          roadmap.addEdge(u, v, space.distance(roadmap.vertex(u).state, s), mask, true);
        }
      }
      if (old_edge(rng)) {  // an edge between two vertices that were there before
        const int n = roadmap.vertexCount();
        const int a = static_cast<int>(rng() % n), b = static_cast<int>(rng() % n);
        const HypothesisSet mask = roadmap.vertex(a).valid & roadmap.vertex(b).valid;
        if (a != b && !mask.empty()) {
          roadmap.addEdge(a, b, space.distance(roadmap.vertex(a).state, roadmap.vertex(b).state),
                          mask, rng() % 2 == 0);
        }
      }
    }
    EXPECT_TRUE(incremental.solve(0));
    BeliefSolver scratch(roadmap, hyps, obs_cost, BeliefSolver::Strategy::kExhaustive);
    EXPECT_TRUE(scratch.solve(0));
    const Value a = incremental.value(BeliefSolver::initialBelief(), 0);
    const Value b = scratch.value(BeliefSolver::initialBelief(), 0);
    EXPECT_NEAR(a.unsolved, b.unsolved, 1e-9) << "seed " << seed << " step " << step;
    EXPECT_NEAR(a.cost, b.cost, 1e-9) << "seed " << seed << " step " << step;
    EXPECT_EQ(incremental.beliefs().size(), scratch.beliefs().size()) << "seed " << seed;
    if (a.unsolved < 1.0 - 1e-12) {
      const PathTree tree = PathTreeExtractor(roadmap, incremental, hyps).extract(0);
      EXPECT_NEAR(tree.expected_cost, a.cost, 1e-9) << "seed " << seed << " step " << step;
      EXPECT_NEAR(1.0 - tree.solved_probability, a.unsolved, 1e-9) << "seed " << seed;
      observed = observed || (step > 0 && tree.observationCount() > 0);
    }
  }
  return observed;
}

TEST(BeliefSolver, IncrementalSolveEqualsTheSolveFromScratchAfterEveryGrowthStep) {
  int interesting = 0;
  for (int seed = 1; seed <= 300; ++seed) interesting += checkIncrementalInstance(seed) ? 1 : 0;
  // Growth must change observing trees, not only plain shortest paths.
  EXPECT_GE(interesting, 30);
  std::printf("%d of 300 grown instances have an optimal tree that observes after growth\n",
              interesting);
}

TEST(BeliefSolver, IncrementalSolveStartsAfreshAfterAnInterruptedSolve) {
  std::mt19937_64 rng(11);
  const Scene scene = hypothesisScene(3);
  const HypothesisSpace hyps(scene);
  const ConfigurationSpace space(scene.robot, scene.planner.cost);
  Roadmap roadmap(space);
  buildRandomRoadmap(rng, space, hyps.size(), 12, 40, roadmap);
  BeliefSolver solver(roadmap, hyps, 0.1, BeliefSolver::Strategy::kIncremental);
  int polls = 0;
  EXPECT_FALSE(solver.solve(0, [&]() { return ++polls >= 2; }));
  ASSERT_TRUE(solver.solve(0));
  BeliefSolver scratch(roadmap, hyps, 0.1, BeliefSolver::Strategy::kExhaustive);
  ASSERT_TRUE(scratch.solve(0));
  EXPECT_NEAR(solver.value(0, 0).cost, scratch.value(0, 0).cost, 1e-9);
  EXPECT_NEAR(solver.value(0, 0).unsolved, scratch.value(0, 0).unsolved, 1e-9);
}

}  // namespace
}  // namespace pto::core
