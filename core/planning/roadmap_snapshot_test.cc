// Planners started from an earlier planner's roadmap (RoadmapSnapshot, Planner::startFrom): the
// snapshot restores the same graph, a warm solve is accepted by the exact tree checker, and it
// is never worse than the roadmap it started from.

#include "pto/core/planning/roadmap_snapshot.h"

#include <algorithm>
#include <set>

#include <gtest/gtest.h>

#include "pto/core/planning/planner.h"
#include "pto/core/testing/test_scenes.h"
#include "pto/core/testing/tree_checker.h"

namespace pto::core {
namespace {

void expectValid(const std::shared_ptr<const Problem>& problem, const PathTree& tree) {
  for (const auto& p : TreeChecker(problem).check(tree)) ADD_FAILURE() << p;
}

Scene doors(std::uint64_t iterations) {
  Scene scene = testing::twoDoorScene();
  scene.planner.max_iterations = iterations;
  scene.planner.shortcut_rounds = 0;  // compare DP values with the trees' costs
  return scene;
}

TEST(RoadmapSnapshot, RestoresTheSameGraph) {
  const auto problem = Problem::create(doors(300));
  Planner cold(problem);
  (void)cold.solve();
  const auto snapshot = cold.roadmapSnapshot();
  ASSERT_EQ(snapshot->vertices.size(), static_cast<std::size_t>(cold.roadmap().vertexCount()));
  Planner warm(problem);
  warm.startFrom(*snapshot);
  const Roadmap& a = cold.roadmap();
  const Roadmap& b = warm.roadmap();
  ASSERT_EQ(a.vertexCount(), b.vertexCount());
  EXPECT_EQ(a.edgeCount(), b.edgeCount());
  EXPECT_EQ(a.partitionCount(), b.partitionCount());
  for (int v = 0; v < a.vertexCount(); ++v) {
    EXPECT_EQ(a.vertex(v).valid, b.vertex(v).valid) << v;
    EXPECT_EQ(a.vertex(v).goal, b.vertex(v).goal) << v;
    EXPECT_EQ(a.space().toConfiguration(a.vertex(v).state),
              b.space().toConfiguration(b.vertex(v).state)) << v;
    ASSERT_EQ(a.outEdges(v).size(), b.outEdges(v).size()) << v;
    for (std::size_t k = 0; k < a.outEdges(v).size(); ++k) {
      const auto& ea = a.outEdges(v)[k];
      const auto& eb = b.outEdges(v)[k];
      EXPECT_EQ(ea.to, eb.to);
      EXPECT_EQ(ea.cost, eb.cost);
      EXPECT_EQ(a.mask(ea.mask), b.mask(eb.mask));
    }
  }
  // And a snapshot of the restored roadmap is the same snapshot.
  const auto again = warm.roadmapSnapshot();
  EXPECT_EQ(again->edges.size(), snapshot->edges.size());
  EXPECT_EQ(again->bytes(), snapshot->bytes());
}

TEST(RoadmapSnapshot, AReplayedStartEndsWithTheWholeSnapshotAndIsNeverWorse) {
  const auto problem = Problem::create(doors(400));
  Planner cold(problem);
  const PlanResult first = cold.solve();
  ASSERT_TRUE(first.tree);
  const auto snapshot = cold.roadmapSnapshot();
  const auto problem_one = Problem::create(doors(1));
  Planner warm(problem_one);
  warm.startFrom(*snapshot, /*replay=*/true);
  EXPECT_EQ(warm.roadmap().vertexCount(), 0);  // replayed by solve()
  const PlanResult second = warm.solve();
  ASSERT_TRUE(second.tree);
  // Every snapshot vertex and edge is there (the snapshot's edges, in whatever order the replay
  // adds the vertices), plus the start and one sample.
  EXPECT_EQ(second.stats.vertices, first.stats.vertices + 2);
  EXPECT_GE(warm.roadmap().edgeCount(), cold.roadmap().edgeCount());
  EXPECT_EQ(second.stats.iterations, 1u);
  EXPECT_GT(second.stats.dp_runs, 1u);  // solved on the way, as the roadmap grew
  EXPECT_LE(second.dp_cost, first.dp_cost + 1e-9);
  EXPECT_NEAR(second.tree->expected_cost, second.dp_cost, 1e-9);
  expectValid(problem_one, *second.tree);
}

Scene firstComplete(const Scene& scene) {
  Scene s = scene;
  s.planner.max_iterations = 1000;
  s.planner.stop_at_first_complete = true;
  return s;
}

/// A cold run on doors and the snapshot of its roadmap.
struct ColdRun {
  PlanResult result;
  std::shared_ptr<const RoadmapSnapshot> snapshot;
};

ColdRun coldRun(std::uint64_t iterations) {
  Planner cold(Problem::create(doors(iterations)));
  ColdRun run{cold.solve(), nullptr};
  run.snapshot = cold.roadmapSnapshot();
  return run;
}

TEST(RoadmapSnapshot, AReplayFromTheStartOrANodeOfTheSnapshotsTreeCompletesAfterItsTreeVertices) {
  const auto [first, snapshot] = coldRun(600);
  ASSERT_EQ(first.status, PlanStatus::kComplete);
  const std::vector<int>& tree = snapshot->tree_vertices;
  ASSERT_GT(tree.size(), 2u);
  EXPECT_LT(tree.size(), snapshot->vertices.size() / 4);
  EXPECT_TRUE(std::is_sorted(tree.begin(), tree.end()));
  // The same start: complete right after the tree vertices (no sample, the rest not replayed),
  // at the cold run's optimum: the subgraph holds its optimal policy, and it is a subgraph.
  const auto again = Problem::create(firstComplete(doors(1)));
  Planner warm(again);
  warm.startFrom(snapshot);
  const PlanResult r = warm.solve();
  ASSERT_EQ(r.status, PlanStatus::kComplete) << r.message;
  EXPECT_EQ(r.termination, Termination::kFirstComplete);
  EXPECT_EQ(r.stats.iterations, 0u);
  EXPECT_EQ(r.stats.vertices, tree.size() + warm.ownConfigurations().size());
  EXPECT_TRUE(warm.replayPending());
  EXPECT_NEAR(r.dp_cost, first.dp_cost, 1e-9);
  expectValid(again, *r.tree);
  // At the tree's first observation, with what the robot knows after it (one outcome's belief):
  // the subtree's vertices are among the tree vertices replayed first too.
  int look = -1;
  for (std::size_t n = 0; n < first.tree->nodes.size() && look < 0; ++n) {
    const PathTreeNode& node = first.tree->nodes[n];
    if (node.kind == PathTreeNodeKind::kObservation && !node.children.empty()) look = static_cast<int>(n);
  }
  ASSERT_GE(look, 0);
  const PathTreeNode& at = first.tree->nodes[static_cast<std::size_t>(look)];
  StartKnowledge k;
  k.start = at.configuration;
  for (const int h : first.tree->nodes[static_cast<std::size_t>(at.children[0])].belief) {
    k.possible_hypotheses.push_back(first.tree->hypothesis_names[static_cast<std::size_t>(h)]);
  }
  const auto replan = Problem::create(firstComplete(doors(1)), k);
  Planner from_node(replan);
  from_node.startFrom(snapshot);
  const PlanResult n = from_node.solve();
  ASSERT_EQ(n.status, PlanStatus::kComplete) << n.message;
  EXPECT_EQ(n.stats.vertices, tree.size() + from_node.ownConfigurations().size());
  EXPECT_EQ(n.tree->nodes[0].configuration, *k.start);
  expectValid(replan, *n.tree);
}

TEST(RoadmapSnapshot, ARunsSnapshotKeepsTheTreesItInheritedWithItsOwn) {
  // A plan from the scene's start, then a whole re-plan from elsewhere on its roadmap: the
  // re-plan's snapshot holds both trees' vertices, so a third plan from the scene's start again
  // completes right after them, at no more than the first plan's optimum.
  const auto [first, from_a] = coldRun(600);
  ASSERT_EQ(first.status, PlanStatus::kComplete);
  StartKnowledge k;
  k.start = Configuration{1.0, -1.0, 0.0};
  k.known_states = {{"east", "closed"}};
  const auto elsewhere = Problem::create(doors(100), k);
  Planner b(elsewhere);
  b.startFrom(from_a);
  const PlanResult second = b.solve();
  ASSERT_EQ(second.status, PlanStatus::kComplete) << second.message;
  ASSERT_TRUE(b.inheritedAll());
  const auto from_b = b.roadmapSnapshot();
  std::set<Configuration> kept;
  for (const int v : from_b->tree_vertices) kept.insert(from_b->vertices[static_cast<std::size_t>(v)].configuration);
  for (const int v : from_a->tree_vertices) {
    EXPECT_EQ(kept.count(from_a->vertices[static_cast<std::size_t>(v)].configuration), 1u) << v;
  }
  EXPECT_GT(kept.count(*k.start), 0u);  // b's own start is in its own tree
  const auto again = Problem::create(firstComplete(doors(1)));
  Planner c(again);
  c.startFrom(from_b);
  const PlanResult third = c.solve();
  ASSERT_EQ(third.status, PlanStatus::kComplete) << third.message;
  EXPECT_EQ(third.stats.vertices, from_b->tree_vertices.size() + c.ownConfigurations().size());
  EXPECT_LE(third.dp_cost, first.dp_cost + 1e-9);
  expectValid(again, *third.tree);
}

TEST(RoadmapSnapshot, ConfigurationsInsertedAfterTheReplayJoinTheRoadmapChecked) {
  // Two cold runs of other seeds (two concurrent jobs); a third replays the first's roadmap and
  // then inserts the second's own vertices (Planner::insertAfterReplay): its roadmap holds both.
  const auto problem = Problem::create(doors(150));
  Planner a(problem);
  (void)a.solve();
  Scene other = doors(150);
  other.planner.seed = 77;
  Planner b(Problem::create(other));
  (void)b.solve();
  const auto snapshot = a.roadmapSnapshot();
  const std::vector<Configuration> added = b.ownConfigurations();
  ASSERT_EQ(added.size(), static_cast<std::size_t>(b.roadmap().vertexCount()));  // all its own
  const auto problem_one = Problem::create(doors(1));
  Planner c(problem_one);
  c.startFrom(*snapshot, /*replay=*/true);
  c.insertAfterReplay(added);
  const PlanResult r = c.solve();
  ASSERT_TRUE(r.tree);
  EXPECT_TRUE(c.inheritedAll());
  EXPECT_EQ(r.stats.iterations, 1u);
  // The start, the snapshot, b's vertices (each free somewhere: they were b's vertices), and one
  // sample when it is free somewhere.
  EXPECT_GE(r.stats.vertices, snapshot->vertices.size() + added.size() + 1);
  EXPECT_LE(r.stats.vertices, snapshot->vertices.size() + added.size() + 2);
  const auto grown = c.roadmapSnapshot();
  std::set<Configuration> held;
  for (const auto& v : grown->vertices) held.insert(v.configuration);
  for (const auto& v : snapshot->vertices) EXPECT_EQ(held.count(v.configuration), 1u);
  for (const Configuration& q : added) EXPECT_EQ(held.count(q), 1u);
  // Its own vertices are the start and the sample only.
  EXPECT_EQ(c.ownConfigurations().size(),
            r.stats.vertices - snapshot->vertices.size() - added.size());
  expectValid(problem_one, *r.tree);
  // A run that stops before it has added everything says so.
  Scene first_complete = doors(1000);
  first_complete.planner.stop_at_first_complete = true;
  Planner d(Problem::create(first_complete));
  d.startFrom(*grown, /*replay=*/true);
  d.insertAfterReplay(added);
  (void)d.solve();
  EXPECT_FALSE(d.inheritedAll());
}

TEST(RoadmapSnapshot, AWarmSolveIsNeverWorseThanTheRoadmapItStartsFrom) {
  const auto problem = Problem::create(doors(400));
  Planner cold(problem);
  const PlanResult first = cold.solve();
  ASSERT_TRUE(first.tree);
  // One more sample: the warm roadmap holds the cold one, plus the start again (joined to the old
  // start vertex at cost 0), so its optimal value cannot be higher.
  Scene one = doors(1);
  const auto problem_one = Problem::create(one);
  Planner warm(problem_one);
  warm.startFrom(*cold.roadmapSnapshot());
  const PlanResult second = warm.solve();
  ASSERT_TRUE(second.tree);
  EXPECT_EQ(second.stats.warm_vertices, first.stats.vertices);
  EXPECT_GT(second.stats.vertices, first.stats.vertices);
  EXPECT_LE(second.dp_cost, first.dp_cost + 1e-9);
  EXPECT_NEAR(second.tree->expected_cost, second.dp_cost, 1e-9);
  EXPECT_GE(second.tree->solved_probability, first.tree->solved_probability - 1e-12);
  expectValid(problem_one, *second.tree);
}

TEST(RoadmapSnapshot, AWarmReplanFromAnotherStartWithFewerHypothesesIsValid) {
  const auto problem = Problem::create(doors(600));
  Planner cold(problem);
  (void)cold.solve();
  StartKnowledge k;
  k.start = Configuration{1.0, -1.0, 0.0};
  k.known_states = {{"east", "closed"}};
  const auto replan = Problem::create(doors(200), k);
  Planner warm(replan);
  warm.startFrom(*cold.roadmapSnapshot());
  const PlanResult r = warm.solve();
  ASSERT_EQ(r.status, PlanStatus::kComplete) << r.message;
  EXPECT_EQ(r.tree->nodes[0].configuration, *k.start);
  EXPECT_EQ(r.tree->trajectories.size(), 2U);
  expectValid(replan, *r.tree);
  // The old start stays an ordinary vertex; the new one is the newest start vertex.
  EXPECT_GT(warm.roadmap().vertexCount(), cold.roadmap().vertexCount());
}

TEST(RoadmapSnapshot, AWarmRunDrawsOtherSamplesThanTheColdOne) {
  const auto problem = Problem::create(doors(50));
  Planner cold(problem);
  (void)cold.solve();
  const auto snapshot = cold.roadmapSnapshot();
  Planner warm(problem);
  warm.startFrom(*snapshot);
  (void)warm.solve();
  const auto grown = warm.roadmapSnapshot();
  const std::size_t n = snapshot->vertices.size();
  ASSERT_GT(grown->vertices.size(), n + 1);
  int repeats = 0;
  for (std::size_t v = n; v < grown->vertices.size(); ++v) {
    for (std::size_t u = 0; u < n; ++u) {
      repeats += grown->vertices[v].configuration == snapshot->vertices[u].configuration;
    }
  }
  // Only the start and its start views (one per object at most) repeat the cold run's.
  EXPECT_LE(repeats, 1 + static_cast<int>(problem->scene().objects.size()));
}

}  // namespace
}  // namespace pto::core
