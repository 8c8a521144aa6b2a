#include "pto/core/planning/planner.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>

#include <gtest/gtest.h>

#include "pto/core/planning/belief_solver.h"
#include "pto/core/testing/test_scenes.h"
#include "pto/core/testing/tree_checker.h"

namespace pto::core {
namespace {

// Optimal expected cost of the corridor (docs/scene-format.md): observe on the line x = 2 at
// y* = 0.524, then go through the door (p = 0.5) or round the wall's end at (4, 2).
constexpr double kCorridorOptimum = 8.5578;

PlanResult plan(const Scene& scene, Planner::ImprovementCallback cb = {}) {
  Planner planner(Problem::create(scene));
  planner.onImprovement(std::move(cb));
  return planner.solve();
}

/// An empty world with a wall to drive round, for a Dubins car (directed edges).
Scene dubinsScene() {
  Scene scene = testing::emptyScene(RobotKind::kDubins);
  scene.robot.turning_radius = 0.5;
  scene.obstacles.push_back(testing::box(0, 0, 0.5, 0.4, 6.0, 1.0));  // wall to drive round
  return scene;
}

void expectValid(const Scene& scene, const PathTree& tree) {
  const auto problems = TreeChecker(Problem::create(scene)).check(tree);
  for (const auto& p : problems) ADD_FAILURE() << p;
}

TEST(Planner, CorridorReachesHandComputedOptimum) {
  const Scene scene = testing::corridorScene();
  const PlanResult r = plan(scene);
  ASSERT_EQ(r.status, PlanStatus::kComplete) << r.message;
  ASSERT_TRUE(r.tree);
  EXPECT_EQ(r.tree->observationCount(), 1);
  // Never below the optimum (up to the goal tolerance and the robot's radius), and close to it.
  EXPECT_GE(r.tree->expected_cost, kCorridorOptimum - 0.03);
  EXPECT_LE(r.tree->expected_cost, kCorridorOptimum * 1.03);
  expectValid(scene, *r.tree);
  std::printf("corridor: expected cost %.4f (optimum %.4f), dp %.4f, %llu vertices\n",
              r.tree->expected_cost, kCorridorOptimum, r.dp_cost,
              static_cast<unsigned long long>(r.stats.vertices));
}

TEST(Planner, ExtractedTreeCostEqualsDynamicProgrammeValue) {
  for (Scene scene : {testing::corridorScene(), testing::twoDoorScene()}) {
    scene.planner.shortcut_rounds = 0;  // no post-processing: the raw optimal tree
    scene.planner.max_iterations = 800;
    int improvements = 0;
    const PlanResult r = plan(scene, [&](const PathTree&, const PlannerStats&) { ++improvements; });
    ASSERT_TRUE(r.tree) << scene.id;
    EXPECT_EQ(r.status, PlanStatus::kComplete) << scene.id;
    EXPECT_NEAR(r.tree->expected_cost, r.dp_cost, 1e-9) << scene.id;
    EXPECT_GT(improvements, 1) << scene.id;
    expectValid(scene, *r.tree);
  }
}

TEST(Planner, ShortcuttingNeverRaisesTheCostAndImprovementsStrictlyImprove) {
  Scene scene = testing::twoDoorScene();
  scene.planner.max_iterations = 800;
  std::vector<Value> reported;
  Planner planner(Problem::create(scene));
  planner.onImprovement([&](const PathTree& t, const PlannerStats&) {
    reported.push_back(Value{1.0 - t.solved_probability, t.expected_cost});
  });
  const PlanResult r = planner.solve();
  ASSERT_TRUE(r.tree);
  EXPECT_LE(r.tree->expected_cost, r.dp_cost + 1e-9);
  ASSERT_GE(reported.size(), 2U);
  for (std::size_t i = 1; i < reported.size(); ++i) EXPECT_TRUE(reported[i] < reported[i - 1]) << i;
  expectValid(scene, *r.tree);
}

TEST(Planner, TwoDoorsTreeObservesAndCoversEveryHypothesis) {
  const Scene scene = testing::twoDoorScene();
  const PlanResult r = plan(scene);
  ASSERT_EQ(r.status, PlanStatus::kComplete) << r.message;
  EXPECT_GE(r.tree->observationCount(), 1);
  EXPECT_TRUE(r.unsolved.empty());
  EXPECT_NEAR(r.tree->solved_probability, 1.0, 1e-12);
  expectValid(scene, *r.tree);
}

TEST(Planner, IsDeterministicForASeed) {
  Scene scene = testing::twoDoorScene();
  scene.planner.max_iterations = 600;
  const PlanResult a = plan(scene);
  const PlanResult b = plan(scene);
  ASSERT_TRUE(a.tree && b.tree);
  EXPECT_EQ(a.stats.vertices, b.stats.vertices);
  EXPECT_EQ(a.stats.edges, b.stats.edges);
  EXPECT_EQ(a.tree->expected_cost, b.tree->expected_cost);
  ASSERT_EQ(a.tree->nodes.size(), b.tree->nodes.size());
  for (std::size_t n = 0; n < a.tree->nodes.size(); ++n) {
    EXPECT_EQ(a.tree->nodes[n].path, b.tree->nodes[n].path);
  }
  scene.planner.seed = 99;
  const PlanResult c = plan(scene);
  EXPECT_NE(a.tree->expected_cost, c.tree->expected_cost);
}

TEST(Planner, ConcurrentPlannersOnOneProblemMatchSerialRuns) {
  Scene scene = testing::twoDoorScene();
  scene.planner.max_iterations = 400;
  const auto problem = Problem::create(scene);
  const PlanResult serial = Planner(problem).solve();
  std::vector<PlanResult> results(4);
  std::vector<std::thread> threads;
  for (auto& out : results) {
    threads.emplace_back([&problem, &out] { out = Planner(problem).solve(); });
  }
  for (auto& t : threads) t.join();
  for (const auto& r : results) {
    ASSERT_TRUE(r.tree);
    EXPECT_EQ(r.tree->expected_cost, serial.tree->expected_cost);
    EXPECT_EQ(r.stats.edges, serial.stats.edges);
  }
}

TEST(Planner, ReportsUnsolvableHypothesesByName) {
  Scene scene = testing::twoDoorScene();
  // Close the permanent gap at the east end: with both doors closed there is no way through.
  scene.obstacles.push_back(testing::box(2.75, 0, 0.5, 0.5, 0.1, 1.0));
  scene.planner.max_iterations = 800;
  const PlanResult r = plan(scene);
  EXPECT_EQ(r.status, PlanStatus::kIncomplete) << r.message;
  ASSERT_EQ(r.unsolved.size(), 1U);
  EXPECT_EQ(r.unsolved[0], "west=closed,east=closed");
  ASSERT_TRUE(r.tree);
  EXPECT_NEAR(r.tree->solved_probability, 0.75, 1e-12);
  expectValid(scene, *r.tree);
}

TEST(Planner, InvalidStartIsAStatusNamingTheHypotheses) {
  Scene scene = testing::twoDoorScene();
  scene.start = {-1.5, 0.0, 0.0};  // inside the west door when it is closed
  const PlanResult r = plan(scene);
  EXPECT_EQ(r.status, PlanStatus::kInvalidStart);
  EXPECT_EQ(r.termination, Termination::kNotStarted);
  EXPECT_NE(r.message.find("west=closed"), std::string::npos) << r.message;
  EXPECT_FALSE(r.tree);
}

TEST(Planner, StopsPromptlyWhenCancelled) {
  Scene scene = testing::twoDoorScene();
  scene.planner.max_iterations = 0;
  scene.planner.time_budget = 0.0;  // only the cancel condition can stop it
  std::atomic<bool> cancel{false};
  Planner planner(Problem::create(scene));
  const auto start = std::chrono::steady_clock::now();
  std::thread canceller([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    cancel = true;
  });
  const PlanResult r = planner.solve(ompl::base::PlannerTerminationCondition([&] { return cancel.load(); }));
  canceller.join();
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(r.termination, Termination::kCancelled);
  EXPECT_GE(elapsed, 0.2);
  EXPECT_LT(elapsed, 5.0);  // generous: one iteration plus one final solve after the flag
  EXPECT_GT(r.stats.iterations, 0U);
}

TEST(Planner, HonoursGraphLimitAndStopAtFirstComplete) {
  Scene scene = testing::twoDoorScene();
  scene.planner.max_iterations = 0;
  scene.planner.max_vertices = 150;
  const PlanResult r = plan(scene);
  EXPECT_EQ(r.termination, Termination::kGraphLimit);
  EXPECT_EQ(r.stats.vertices, 150U);

  scene.planner.max_vertices = 0;
  scene.planner.max_iterations = 5000;
  scene.planner.stop_at_first_complete = true;
  const PlanResult f = plan(scene);
  EXPECT_EQ(f.termination, Termination::kFirstComplete);
  EXPECT_EQ(f.status, PlanStatus::kComplete);
  EXPECT_LT(f.stats.iterations, 5000U);
}

TEST(Planner, HonoursTheMemoryLimit) {
  Scene scene = testing::twoDoorScene();
  scene.planner.max_iterations = 100000;
  scene.planner.max_memory_mb = 1;
  const PlanResult r = plan(scene);
  EXPECT_EQ(r.termination, Termination::kMemoryLimit);
  EXPECT_LT(r.stats.iterations, 100000U);
  // Stopped at the first check past the limit: at most one check interval of growth beyond it.
  EXPECT_LT(r.stats.memory_bytes, 3U * 1024U * 1024U);
}

TEST(Planner, ConnectionRadiusShrinksAboveTheBound) {
  Scene scene = testing::twoDoorScene();
  Planner planner(Problem::create(scene));
  double previous = planner.connectionRadius(10);
  for (std::size_t n = 20; n <= 1000000; n *= 2) {
    const double r = planner.connectionRadius(n);
    EXPECT_LT(r, previous) << n;
    previous = r;
  }
  EXPECT_LT(planner.connectionRadius(1000000), 0.4);
  // gamma is at least the PRM* bound 2 (1 + 1/d)^(1/d) (mu / zeta_d)^(1/d) for d = 3,
  // mu = 36 * 2 pi, zeta = 4 pi / 3 (the unit ball of |dxy| + 0.5 |dyaw|).
  const double bound = 2.0 * std::pow(4.0 / 3.0, 1.0 / 3.0) *
                       std::pow(36.0 * 2.0 * M_PI / (4.0 * M_PI / 3.0), 1.0 / 3.0);
  const double n = 1000.0;
  EXPECT_GE(planner.connectionRadius(1000), bound * std::pow(std::log(n) / n, 1.0 / 3.0) * 0.999);
  EXPECT_GT(planner.connectionK(10000), planner.connectionK(100));
}

TEST(Planner, SolvesWithDirectedDubinsEdges) {
  Scene scene = dubinsScene();
  scene.planner.max_iterations = 1500;
  const PlanResult r = plan(scene);
  ASSERT_EQ(r.status, PlanStatus::kComplete) << r.message;
  expectValid(scene, *r.tree);
}

// ----- Tree sampling (sampler.tree) ------------------------------------------------------------

/// The reference (exhaustive) DP value at the start (vertex 0) of the planner's final roadmap.
Value referenceValue(const Planner& planner, const Problem& problem);

TEST(Planner, TreeSamplesKeepTreesCheckedAndTheDynamicProgrammeExact) {
  // Symmetric (corridor, two doors) and directed (Dubins) edges, with and without a uniform
  // share left to the eager default: trees pass the exact checker, an unshortened tree's cost is
  // the DP value, and the run's DP value is the exhaustive solve's on its final roadmap.
  for (Scene scene : {testing::corridorScene(), testing::twoDoorScene(), dubinsScene()}) {
    scene.planner.max_iterations = 600;
    scene.planner.time_budget = 0.0;
    scene.planner.shortcut_rounds = 0;
    scene.planner.sampler = {0.05, 0.45, 0.0, false, 0.5};
    const auto problem = Problem::create(scene);
    Planner planner(problem);
    const PlanResult r = planner.solve();
    ASSERT_TRUE(r.tree) << scene.id;
    expectValid(scene, *r.tree);
    EXPECT_NEAR(r.tree->expected_cost, r.dp_cost, 1e-9) << scene.id;
    const Value reference = referenceValue(planner, *problem);
    EXPECT_NEAR(reference.cost, r.dp_cost, 1e-9) << scene.id;
    EXPECT_NEAR(reference.unsolved, 1.0 - r.tree->solved_probability, 1e-9) << scene.id;
    if (scene.id == testing::corridorScene().id) {
      // Never below the hand-computed optimum (goal tolerance and radius aside).
      EXPECT_GE(r.tree->expected_cost, kCorridorOptimum - 0.03);
    }
    std::printf("%s, tree 0.5: %llu vertices, expected cost %.4f\n", scene.id.c_str(),
                static_cast<unsigned long long>(r.stats.vertices), r.tree->expected_cost);
  }
}

TEST(Planner, TreeSamplesLeaveTheRunUpToTheFirstCompleteTreeAsItWas) {
  // Until a complete tree exists, tree samples are the uniform ones of the run without them.
  for (Scene scene : {testing::twoDoorScene(), dubinsScene()}) {
    scene.planner.max_iterations = 3000;
    scene.planner.time_budget = 0.0;
    scene.planner.stop_at_first_complete = true;
    scene.planner.sampler = {0.05, 0.95, 0.0, false, 0.0};
    const PlanResult plain = plan(scene);
    scene.planner.sampler = {0.05, 0.45, 0.0, false, 0.5};
    const PlanResult tree = plan(scene);
    ASSERT_TRUE(plain.tree && tree.tree) << scene.id;
    ASSERT_TRUE(plain.tree->complete()) << scene.id;
    EXPECT_EQ(tree.termination, Termination::kFirstComplete) << scene.id;
    EXPECT_EQ(tree.stats.iterations, plain.stats.iterations) << scene.id;
    EXPECT_EQ(tree.stats.edges, plain.stats.edges) << scene.id;
    EXPECT_EQ(tree.dp_cost, plain.dp_cost) << scene.id;
    EXPECT_EQ(tree.tree->expected_cost, plain.tree->expected_cost) << scene.id;
  }
}

TEST(Planner, TreeSamplesAreDeterministicForASeed) {
  Scene scene = testing::twoDoorScene();
  scene.planner.max_iterations = 500;
  scene.planner.time_budget = 0.0;
  const PlanResult plain = plan(scene);
  scene.planner.sampler = {0.05, 0.45, 0.0, false, 0.5};
  const PlanResult a = plan(scene);
  const PlanResult b = plan(scene);
  ASSERT_TRUE(a.tree && b.tree);
  EXPECT_EQ(a.stats.edges, b.stats.edges);
  EXPECT_EQ(a.tree->expected_cost, b.tree->expected_cost);
  // The tree share draws other samples: another roadmap.
  EXPECT_NE(a.stats.edges, plain.stats.edges);
}

// ----- Lazy edge evaluation ----------------------------------------------------------------------

/// The reference (exhaustive) DP value at the start (vertex 0) of the planner's final roadmap.
Value referenceValue(const Planner& planner, const Problem& problem) {
  BeliefSolver solver(planner.roadmap(), problem.hypotheses(), problem.scene().planner.cost.observation,
                      BeliefSolver::Strategy::kExhaustive);
  EXPECT_TRUE(solver.solve(0));
  return solver.value(BeliefSolver::initialBelief(), 0);
}

TEST(Planner, LazyEdgesGiveTheEagerValueWithFewerChecksAndCheckedTrees) {
  // Symmetric (corridor, two doors) and directed (Dubins) edges. Without shortcutting the best
  // tree's value is the DP value, so both the run's and the final roadmap's values must agree.
  for (Scene scene : {testing::corridorScene(), testing::twoDoorScene(), dubinsScene()}) {
    scene.planner.max_iterations = 400;
    scene.planner.time_budget = 0.0;
    scene.planner.shortcut_rounds = 0;
    Value reference[2];
    PlanResult results[2];
    for (int lazy = 0; lazy < 2; ++lazy) {
      scene.planner.edge_evaluation = lazy ? EdgeEvaluation::kLazy : EdgeEvaluation::kEager;
      const auto problem = Problem::create(scene);
      Planner planner(problem);
      results[lazy] = planner.solve();
      reference[lazy] = referenceValue(planner, *problem);
      ASSERT_TRUE(results[lazy].tree) << scene.id << " lazy " << lazy;
      expectValid(scene, *results[lazy].tree);
    }
    const PlanResult& eager = results[0];
    const PlanResult& lazy = results[1];
    EXPECT_EQ(lazy.stats.vertices, eager.stats.vertices) << scene.id;
    EXPECT_EQ(lazy.status, eager.status) << scene.id;
    EXPECT_NEAR(lazy.dp_cost, eager.dp_cost, 1e-9) << scene.id;
    EXPECT_NEAR(lazy.tree->expected_cost, eager.tree->expected_cost, 1e-9) << scene.id;
    EXPECT_NEAR(reference[1].unsolved, reference[0].unsolved, 1e-9) << scene.id;
    EXPECT_NEAR(reference[1].cost, reference[0].cost, 1e-9) << scene.id;
    EXPECT_EQ(eager.stats.unchecked_edges, 0U) << scene.id;
    EXPECT_GT(lazy.stats.unchecked_edges, 0U) << scene.id;
    EXPECT_LT(lazy.stats.motion_checks, eager.stats.motion_checks) << scene.id;
    std::printf("%s: %llu vertices, motion checks eager %llu lazy %llu, DP runs %llu / %llu\n",
                scene.id.c_str(), static_cast<unsigned long long>(eager.stats.vertices),
                static_cast<unsigned long long>(eager.stats.motion_checks),
                static_cast<unsigned long long>(lazy.stats.motion_checks),
                static_cast<unsigned long long>(eager.stats.dp_runs),
                static_cast<unsigned long long>(lazy.stats.dp_runs));
  }
}

TEST(Planner, AnEagerPlannerChecksTheUncheckedEdgesOfALazyRoadmap) {
  Scene scene = testing::twoDoorScene();
  scene.planner.max_iterations = 300;
  scene.planner.time_budget = 0.0;
  scene.planner.edge_evaluation = EdgeEvaluation::kLazy;
  Planner lazy(Problem::create(scene));
  (void)lazy.solve();
  const auto snapshot = lazy.roadmapSnapshot();
  std::size_t unchecked = 0;
  for (const auto& e : snapshot->edges) unchecked += e.checked ? 0 : 1;
  ASSERT_GT(unchecked, 0U);

  Planner lazy_again(Problem::create(scene));
  lazy_again.startFrom(*snapshot);
  EXPECT_EQ(lazy_again.roadmap().uncheckedEdgeCount(), lazy.roadmap().uncheckedEdgeCount());

  scene.planner.edge_evaluation = EdgeEvaluation::kEager;
  Planner eager(Problem::create(scene));
  eager.startFrom(*snapshot);
  EXPECT_EQ(eager.roadmap().uncheckedEdgeCount(), 0U);
  const PlanResult r = eager.solve();
  ASSERT_TRUE(r.tree);
  expectValid(scene, *r.tree);

  // The same through a replayed start (the server's path for a cached roadmap): an eager
  // planner checks each unchecked edge as it is replayed, a lazy one keeps them unchecked.
  Planner eager_replay(Problem::create(scene));
  eager_replay.startFrom(*snapshot, /*replay=*/true);
  const PlanResult replayed = eager_replay.solve();
  EXPECT_EQ(eager_replay.roadmap().uncheckedEdgeCount(), 0U);
  ASSERT_TRUE(replayed.tree);
  expectValid(scene, *replayed.tree);
  scene.planner.edge_evaluation = EdgeEvaluation::kLazy;
  Planner lazy_replay(Problem::create(scene));
  lazy_replay.startFrom(*snapshot, /*replay=*/true);
  const PlanResult lazy_replayed = lazy_replay.solve();
  EXPECT_GT(lazy_replay.roadmap().uncheckedEdgeCount(), 0U);
  ASSERT_TRUE(lazy_replayed.tree);
  expectValid(scene, *lazy_replayed.tree);
}

}  // namespace
}  // namespace pto::core
