// The shipped scenes, loaded from their files, are solved with a fixed seed: complete trees that
// pass the independent checker.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pto/core/planning/belief_solver.h"
#include "pto/core/planning/planner.h"
#include "pto/core/planning/path_tree_extractor.h"
#include "pto/core/planning/problem.h"
#include "pto/core/planning/shortcutter.h"
#include "pto/core/collision/collision_checker.h"
#include "pto/core/collision/collision_world.h"
#include "pto/core/robot/configuration_space.h"
#include "pto/core/sensing/ray_cast_observation_model.h"
#include "pto/core/testing/reference_collision.h"
#include "pto/core/testing/tree_checker.h"
#include "pto/io/path_tree_conversion.h"
#include "pto/io/scene_file.h"

namespace pto {
namespace {

struct Case {
  const char* file;
  std::uint64_t iterations;  ///< the sample budget (a cap when stopping at the first tree)
  int min_observations;
  bool stop_at_first_complete = false;  ///< the 10-DoF arm scenes: the first complete tree
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.file; }

class ShippedScene : public ::testing::TestWithParam<Case> {};

TEST_P(ShippedScene, IsSolvedCompletelyWithAValidTree) {
  const Case c = GetParam();
  core::Scene scene = io::loadSceneFile(std::string(PTO_SOURCE_DIR) + "/scenes/" + c.file);
  scene.planner.time_budget = 0.0;  // deterministic: iterations only
  scene.planner.max_iterations = c.iterations;
  scene.planner.seed = 1;
  scene.planner.stop_at_first_complete = c.stop_at_first_complete;
  const auto problem = core::Problem::create(scene);
  const core::PlanResult r = core::Planner(problem).solve();
  ASSERT_EQ(r.status, core::PlanStatus::kComplete) << c.file << ": " << r.message;
  ASSERT_TRUE(r.tree);
  EXPECT_GE(r.tree->observationCount(), c.min_observations);
  EXPECT_LE(r.tree->expected_cost, r.dp_cost + 1e-9);
  // Every hypothesis' trajectory is collision-free in its own world (for the arm: every link,
  // and the links against each other), the observations tell the branches apart.
  for (const auto& p : core::TreeChecker(problem).check(*r.tree)) {
    ADD_FAILURE() << c.file << ": " << p;
  }
  std::printf("%s: expected cost %.3f, %d observations, %llu vertices, first complete %.3f s\n",
              c.file, r.tree->expected_cost, r.tree->observationCount(),
              static_cast<unsigned long long>(r.stats.vertices), r.stats.first_complete);
}

INSTANTIATE_TEST_SUITE_P(Scenes, ShippedScene,
                         ::testing::Values(Case{"doors.json", 600, 2}, Case{"parking.json", 1500, 2},
                                           Case{"corridor.json", 1500, 1},
                                           Case{"corridor_range.json", 1500, 1},
                                           Case{"glass_office.json", 1500, 1},
                                           Case{"blocked_zones.json", 2000, 1},
                                           Case{"warehouse.json", 3000, 1, true},
                                           Case{"search_and_rescue.json", 3000, 2, true}),
                         [](const auto& param_info) {
                           std::string name = param_info.param.file;
                           return name.substr(0, name.find('.'));
                         });

/// A shipped scene planned for a fixed number of iterations (deterministic: seed 1, no time
/// budget, no shortcutting), whose roadmap the solver tests below solve again.
struct FixedRoadmap {
  std::shared_ptr<const core::Problem> problem;
  std::unique_ptr<core::Planner> planner;
  double observation_cost = 0.0;
};

FixedRoadmap planFixed(const char* file, std::uint64_t iterations) {
  core::Scene scene = io::loadSceneFile(std::string(PTO_SOURCE_DIR) + "/scenes/" + file);
  scene.planner.time_budget = 0.0;
  scene.planner.max_iterations = iterations;
  scene.planner.seed = 1;
  scene.planner.shortcut_rounds = 0;
  FixedRoadmap fixed;
  fixed.problem = core::Problem::create(scene);
  fixed.planner = std::make_unique<core::Planner>(fixed.problem);
  fixed.observation_cost = scene.planner.cost.observation;
  (void)fixed.planner->solve();
  return fixed;
}

struct Fixed {
  const char* file;
  std::uint64_t iterations;
};

/// A shipped arm scene with SPHERES, to its first complete tree within 1500 iterations.
core::Scene armFirstTreeScene(const char* file, std::uint64_t seed) {
  core::Scene scene = io::loadSceneFile(std::string(PTO_SOURCE_DIR) + "/scenes/" + file);
  scene.planner.collision_checker = core::CollisionCheckerKind::kSpheres;
  scene.planner.time_budget = 0.0;
  scene.planner.max_iterations = 1500;
  scene.planner.seed = seed;
  scene.planner.stop_at_first_complete = true;
  return scene;
}

// Issue 13: with the sphere checker, the arm scenes' first complete trees pass the exact tree
// checker (FCL on the URDF primitives) for 10 seeds each. Iterations are capped; a seed whose
// roadmap has no complete tree by then still has its best tree checked.
TEST(ShippedScene, ArmScenesWithSpheresGiveTreesTheExactCheckerAcceptsForTenSeeds) {
  for (const char* file : {"warehouse.json", "search_and_rescue.json"}) {
    int complete = 0;
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      core::Scene scene = armFirstTreeScene(file, seed);
      const auto problem = core::Problem::create(scene);
      const core::PlanResult r = core::Planner(problem).solve();
      ASSERT_TRUE(r.tree) << file << " seed " << seed << ": " << r.message;
      complete += r.status == core::PlanStatus::kComplete;
      const auto start = std::chrono::steady_clock::now();
      for (const auto& p : core::TreeChecker(problem).check(*r.tree)) {
        ADD_FAILURE() << file << " seed " << seed << ": " << p;
      }
      std::printf("%s seed %d: %llu iterations, %d vertices, plan %.2f s (collision %.2f, "
                  "observation %.2f, dp %.2f, sampling %.2f, extraction %.2f), tree check %.2f s\n",
                  file, static_cast<int>(seed),
                  static_cast<unsigned long long>(r.stats.iterations),
                  static_cast<int>(r.stats.vertices), r.stats.elapsed, r.stats.time_collision,
                  r.stats.time_observation, r.stats.time_dp, r.stats.time_sampling,
                  r.stats.time_extraction,
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
    std::printf("%s with SPHERES: %d of 10 seeds complete within 1500 iterations\n", file,
                complete);
    EXPECT_GE(complete, 8) << file;
  }
}

// Issue 13: the shortcutter remembers a node's blocked waypoint pairs instead of checking them
// again. On the arm scenes' raw first trees (no shortcutting in the planner), both modes give
// the same paths from the same random numbers, the remembered one with fewer motion checks, and
// the exact tree checker accepts the result.
TEST(ShippedScene, ShortcutterRemembersBlockedPairsWithTheSameTrees) {
  using Mode = core::Shortcutter::BlockedPairs;
  for (const char* file : {"warehouse.json", "search_and_rescue.json"}) {
    std::uint64_t checks[2] = {0, 0};
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      core::Scene scene = armFirstTreeScene(file, seed);
      const int rounds = scene.planner.shortcut_rounds;
      scene.planner.shortcut_rounds = 0;
      const auto problem = core::Problem::create(scene);
      const core::PlanResult r = core::Planner(problem).solve();
      ASSERT_TRUE(r.tree) << file << " seed " << seed;
      const core::ConfigurationSpace space(scene.robot, scene.planner.cost, problem->chain());
      // [mode][call]: twice from the same generator, as the planner does at each improvement.
      std::vector<core::PathTree> shortened[2];
      for (const Mode mode : {Mode::kCheckedAgain, Mode::kRemembered}) {
        const int m = mode == Mode::kRemembered ? 1 : 0;
        const auto collision = core::makeCollisionChecker(scene, problem->hypotheses(),
                                                          problem->chain());
        core::Shortcutter shortcutter(space, *collision, problem->hypotheses(),
                                      scene.planner.collision_resolution, mode);
        std::mt19937_64 rng(seed);
        shortened[m] = {*r.tree, *r.tree};
        for (auto& tree : shortened[m]) shortcutter.shorten(tree, rounds, rng);
        checks[m] += collision->stats().motion_checks;
      }
      for (std::size_t call = 0; call < 2; ++call) {
        const auto& a = shortened[0][call].nodes;
        const auto& b = shortened[1][call].nodes;
        ASSERT_EQ(a.size(), b.size());
        for (std::size_t k = 0; k < a.size(); ++k) {
          EXPECT_EQ(a[k].path, b[k].path) << file << " seed " << seed << " node " << k;
        }
      }
      core::PathTree& tree = shortened[1][0];
      core::PathTreeExtractor::finalize(tree, space, problem->hypotheses(),
                                        scene.planner.cost.observation);
      for (const auto& p : core::TreeChecker(problem).check(tree)) {
        ADD_FAILURE() << file << " seed " << seed << ": " << p;
      }
    }
    std::printf("%s, 3 seeds: %llu motion checks checking blocked pairs again, %llu remembering\n",
                file, static_cast<unsigned long long>(checks[0]),
                static_cast<unsigned long long>(checks[1]));
    EXPECT_LT(checks[1], checks[0]) << file;
  }
}

TEST(ShippedScene, BoundedSolveEqualsTheExhaustiveOneOnFixedRoadmaps) {
  // The planner grows a roadmap (deterministic: seed and iterations); on it, the bounded
  // best-first solve and the unpruned solve of every reachable belief give the same value.
  for (const Fixed f : {Fixed{"doors.json", 600}, Fixed{"doors_narrow_camera.json", 600},
                        Fixed{"parking.json", 1000}, Fixed{"corridor.json", 1000},
                        Fixed{"door_chain_10.json", 300}}) {
    const FixedRoadmap fixed = planFixed(f.file, f.iterations);
    const auto& problem = fixed.problem;
    const core::Planner& planner = *fixed.planner;
    const double obs = fixed.observation_cost;
    core::BeliefSolver bounded(planner.roadmap(), problem->hypotheses(), obs,
                               core::BeliefSolver::Strategy::kBounded);
    core::BeliefSolver exhaustive(planner.roadmap(), problem->hypotheses(), obs,
                                  core::BeliefSolver::Strategy::kExhaustive);
    ASSERT_TRUE(bounded.solve(0)) << f.file;
    ASSERT_TRUE(exhaustive.solve(0)) << f.file;
    const core::Value a = bounded.value(core::BeliefSolver::initialBelief(), 0);
    const core::Value b = exhaustive.value(core::BeliefSolver::initialBelief(), 0);
    EXPECT_NEAR(a.unsolved, b.unsolved, 1e-9) << f.file;
    EXPECT_NEAR(a.cost, b.cost, 1e-9) << f.file;
    EXPECT_LT(a.unsolved, 1.0) << f.file << ": the roadmap should solve something";
    EXPECT_LE(bounded.expandedCount(), exhaustive.expandedCount()) << f.file;
    std::printf("%s: %d vertices, value (%.3g, %.9f); beliefs expanded %zu (bounded) vs %zu\n",
                f.file, planner.roadmap().vertexCount(), a.unsolved, a.cost,
                bounded.expandedCount(), exhaustive.expandedCount());
  }
}

TEST(ShippedScene, IncrementalSolveEqualsTheSolveFromScratchAsTheRoadmapGrows) {
  // The planner's roadmap is replayed vertex by vertex (each with its edges to older vertices)
  // into a second roadmap; at every 20% of growth the kept, incremental solve and a solve from
  // scratch give the same value.
  for (const Fixed f : {Fixed{"doors.json", 600}, Fixed{"doors_narrow_camera.json", 600},
                        Fixed{"parking.json", 1000}, Fixed{"corridor.json", 1000},
                        Fixed{"door_chain_10.json", 150}}) {
    const FixedRoadmap fixed = planFixed(f.file, f.iterations);
    const auto& problem = fixed.problem;
    const core::Roadmap& full = fixed.planner->roadmap();
    const core::ConfigurationSpace& space = full.space();
    core::Roadmap grown(space);
    const double obs = fixed.observation_cost;
    core::BeliefSolver incremental(grown, problem->hypotheses(), obs,
                                   core::BeliefSolver::Strategy::kIncremental);
    int checks = 0;
    std::size_t next_check = 20;
    for (int v = 0; v < full.vertexCount(); ++v) {
      auto* state = space.allocState();
      space.copyState(state, full.vertex(v).state);
      const auto& vertex = full.vertex(v);
      grown.addVertex(state, vertex.valid, vertex.goal,
                      vertex.partition >= 0 ? full.partition(vertex.partition)
                                            : std::vector<core::OutcomeClass>{});
      for (const auto& e : full.outEdges(v)) {
        if (e.to < v) grown.addEdge(v, e.to, e.cost, full.mask(e.mask), false);
      }
      for (const auto& e : full.inEdges(v)) {
        if (e.from < v) grown.addEdge(e.from, v, e.cost, full.mask(e.mask), false);
      }
      const auto n = static_cast<std::size_t>(grown.vertexCount());
      if (n < next_check && v + 1 < full.vertexCount()) continue;
      next_check = n + std::max<std::size_t>(20, n / 5);
      ASSERT_TRUE(incremental.solve(0)) << f.file;
      core::BeliefSolver scratch(grown, problem->hypotheses(), obs,
                                 core::BeliefSolver::Strategy::kExhaustive);
      ASSERT_TRUE(scratch.solve(0)) << f.file;
      const core::Value a = incremental.value(core::BeliefSolver::initialBelief(), 0);
      const core::Value b = scratch.value(core::BeliefSolver::initialBelief(), 0);
      EXPECT_NEAR(a.unsolved, b.unsolved, 1e-9) << f.file << " at " << n << " vertices";
      EXPECT_NEAR(a.cost, b.cost, 1e-9) << f.file << " at " << n << " vertices";
      ++checks;
    }
    const core::Value last = incremental.value(core::BeliefSolver::initialBelief(), 0);
    EXPECT_LT(last.unsolved, 1.0) << f.file << ": the roadmap should solve something";
    EXPECT_GE(checks, 5) << f.file;
    std::printf("%s: %d vertices, %d growth steps, value (%.3g, %.9f), %zu beliefs\n", f.file,
                grown.vertexCount(), checks, last.unsolved, last.cost,
                incremental.beliefs().size());
  }
}

// The doors defect of issue 13. Planned with seed 2 and 8000 samples, the code before the fix put
// this roadmap edge into the trajectories of door_a=open,door_b=closed,door_c=closed and
// door_a=closed,door_b=closed,door_c=closed: the disk (r = 0.2) swings round the west end of the
// static wall `west_wall_west_of_door_b` and cuts its south-west corner (-3.3, -0.65), over
// 6.5 mm of the motion, between two states that clearance stepping (from b to a) visited 2 cm
// apart. The configurations are the ones the tree checker reported.
TEST(ShippedScene, DoorsEdgeThatCutTheWallCornerIsRejected) {
  core::Scene scene = io::loadSceneFile(std::string(PTO_SOURCE_DIR) + "/scenes/doors.json");
  const auto problem = core::Problem::create(scene);
  const core::HypothesisSpace& hyps = problem->hypotheses();
  core::CollisionWorld world(problem->scene(), hyps);
  const core::ConfigurationSpace space(scene.robot, scene.planner.cost);
  const core::Configuration qa{-3.5984182018067239, -0.54969329256291921, -2.7874853342471995};
  const core::Configuration qb{-3.4040483926215033, -0.86090518451272757, 3.0792973031187048};
  auto* a = space.allocState();
  auto* b = space.allocState();
  auto* s = space.allocState();
  space.fromConfiguration(qa, a);
  space.fromConfiguration(qb, b);
  const core::HypothesisSet ends = world.stateMask(space, a) & world.stateMask(space, b);
  EXPECT_EQ(ends, hyps.all());
  const auto ca = world.stateClearance(space, a), cb = world.stateClearance(space, b);
  core::ConfigurationSpace::Motion motion(space, a, b);
  const double sweep = space.sweepBound(a, b, motion.length());
  // Both ways (the roadmap checks an edge from its older vertex), with the end states'
  // clearances as the planner has them and without, as the shortcutter checks.
  core::ConfigurationSpace::Motion back(space, b, a);
  const double res = scene.planner.collision_resolution;
  EXPECT_TRUE(world.motionMask(space, motion, sweep, ends, res, &ca, &cb).empty());
  EXPECT_TRUE(world.motionMask(space, back, sweep, ends, res, &cb, &ca).empty());
  EXPECT_TRUE(world.motionMask(space, motion, sweep, ends, res).empty());
  EXPECT_TRUE(world.motionMask(space, back, sweep, ends, res).empty());
  // It really collides: FCL finds the disk in the wall at 10 um steps along it.
  core::ReferenceCollision exact(scene.robot, nullptr, scene.obstacles);
  int colliding = 0;
  const int steps = static_cast<int>(sweep / 1e-5);
  for (int i = 0; i <= steps; ++i) {
    motion.at(static_cast<double>(i) / steps, s);
    colliding += exact.collides(space.toConfiguration(s));
  }
  EXPECT_GT(colliding, 0);
  std::printf("doors edge: sweep %.4f m, %d of %d states 10 um apart in the wall\n", sweep,
              colliding, steps + 1);
  space.freeState(a);
  space.freeState(b);
  space.freeState(s);
}

TEST(ShippedScene, WarehouseTreeLooksThroughTheWindowFirst) {
  // The window: x in [3.4, 4.6] in the wall y = 3 (sill 0.6 m, lintel 1.4 m). The tree's first
  // observation is taken in front of it, before the robot drives round the wall.
  core::Scene scene = io::loadSceneFile(std::string(PTO_SOURCE_DIR) + "/scenes/warehouse.json");
  scene.planner.time_budget = 0.0;
  scene.planner.max_iterations = 3000;
  scene.planner.seed = 1;
  scene.planner.stop_at_first_complete = true;
  const core::PlanResult r = core::Planner(core::Problem::create(scene)).solve();
  ASSERT_EQ(r.status, core::PlanStatus::kComplete) << r.message;
  int first = -1;
  for (int n = 0; n < static_cast<int>(r.tree->nodes.size()) && first < 0; ++n) {
    if (r.tree->nodes[n].kind == core::PathTreeNodeKind::kObservation) first = n;
  }
  ASSERT_GE(first, 0);
  const auto& q = r.tree->nodes[first].configuration;
  EXPECT_GT(q[0], 3.0);
  EXPECT_LT(q[0], 5.0);
  EXPECT_LT(q[1], 3.0) << "the first look is from the robot's side of the wall";
  EXPECT_EQ(r.tree->nodes[first].parent, 0) << "nothing is observed before it";
}

/// A shipped scene set to run `iterations` samples with seed 1 and no time limit.
core::Scene deterministic(const std::string& file, std::uint64_t iterations) {
  core::Scene scene = io::loadSceneFile(std::string(PTO_SOURCE_DIR) + "/scenes/" + file);
  scene.planner.time_budget = 0.0;
  scene.planner.max_iterations = iterations;
  scene.planner.seed = 1;
  return scene;
}

// Glass blocks motion: a pose on a glass front is in collision with every checker, and a pose
// in the corridor in front of it is free.
TEST(ShippedScene, GlassOfficeGlassBlocksTheRobot) {
  for (const auto checker : {core::CollisionCheckerKind::kSpheres, core::CollisionCheckerKind::kExact,
                             core::CollisionCheckerKind::kFootprint}) {
    core::Scene scene = deterministic("glass_office.json", 1);
    scene.planner.collision_checker = checker;
    const auto problem = core::Problem::create(scene);
    const auto collision = core::makeCollisionChecker(problem->scene(), problem->hypotheses());
    core::ConfigurationSpace space(problem->scene().robot, problem->scene().planner.cost);
    core::ConfigurationSpace::State* state = space.allocState();
    space.fromConfiguration({5.5, 2.0}, state);  // on glass_b (y = 2, x in [4.05, 7])
    EXPECT_TRUE(collision->stateMask(space, state).empty());
    space.fromConfiguration({5.5, 1.5}, state);
    EXPECT_EQ(collision->stateMask(space, state), problem->hypotheses().all());
    space.freeState(state);
  }
}

// docs/scene-format.md: observing the door from the circle of radius 2 about it, at
// O* = (2.0672, 0.5142), gives E* = 8.5627 (the robot's 0.02 m radius ignored).
TEST(ShippedScene, CorridorRangeReachesItsHandComputedOptimumWithinOnePercent) {
  constexpr double kOptimum = 8.5627;
  const core::Scene scene = deterministic("corridor_range.json", 3000);
  const auto problem = core::Problem::create(scene);
  const core::PlanResult r = core::Planner(problem).solve();
  ASSERT_EQ(r.status, core::PlanStatus::kComplete) << r.message;
  EXPECT_EQ(r.tree->observationCount(), 1);
  EXPECT_GE(r.tree->expected_cost, kOptimum - 0.03);
  EXPECT_LE(r.tree->expected_cost, kOptimum * 1.01);
  for (const auto& node : r.tree->nodes) {
    if (node.kind != core::PathTreeNodeKind::kObservation) continue;
    const Eigen::Vector2d o(node.configuration[0], node.configuration[1]);
    EXPECT_LE((o - Eigen::Vector2d(4.0, 0.0)).norm(), 2.0 + 1e-9) << "observed out of range";
    EXPECT_NEAR(o.x(), 2.0672, 0.25);
    EXPECT_NEAR(o.y(), 0.5142, 0.25);
  }
  for (const auto& p : core::TreeChecker(problem).check(*r.tree)) ADD_FAILURE() << p;
  std::printf("corridor_range: expected cost %.4f (optimum %.4f), %llu vertices\n",
              r.tree->expected_cost, kOptimum, static_cast<unsigned long long>(r.stats.vertices));
}

// The glass office's best tree observes through glass: at some observation node the partition
// splits hypotheses that it could not split were the glass opaque.
TEST(ShippedScene, GlassOfficeTreeObservesThroughTheGlass) {
  const core::Scene scene = deterministic("glass_office.json", 1500);
  const auto problem = core::Problem::create(scene);
  const core::PlanResult r = core::Planner(problem).solve();
  ASSERT_EQ(r.status, core::PlanStatus::kComplete) << r.message;
  core::Scene opaque = scene;
  for (core::Solid& solid : opaque.obstacles) solid.occludes = true;
  const auto opaque_problem = core::Problem::create(opaque);
  core::RayCastObservationModel glass_model(scene, problem->hypotheses());
  core::RayCastObservationModel opaque_model(opaque, opaque_problem->hypotheses());
  int through_glass = 0;
  for (const auto& node : r.tree->nodes) {
    if (node.kind != core::PathTreeNodeKind::kObservation) continue;
    const auto& q = node.configuration;
    const auto with_glass = glass_model.visibility(q[0], q[1], 0.0);
    const auto without = opaque_model.visibility(q[0], q[1], 0.0);
    for (std::size_t o = 0; o < with_glass.size(); ++o) {
      if (with_glass[o] != without[o] && without[o].isSubsetOf(with_glass[o])) ++through_glass;
    }
  }
  EXPECT_GE(through_glass, 1) << "no observation node sees an object only through the glass";
  std::printf("glass_office: expected cost %.3f, %d observations, %d objects seen through glass\n",
              r.tree->expected_cost, r.tree->observationCount(), through_glass);
}

// The predecessor's kind of map: every trajectory that crosses the wall at x = 5 through zone k
// has seen zone k open at an observation on its way there (the tree observes before it commits
// to a zone), and observing pays: the expected cost is below never observing, which must go round
// the wall's end (at least 2 sqrt(4^2 + 4^2) = 11.31 from (1, 4) to (9, 4)).
TEST(ShippedScene, BlockedZonesTreeSeesAZoneOpenBeforeCrossingIt) {
  const core::Scene scene = deterministic("blocked_zones.json", 2000);
  const auto problem = core::Problem::create(scene);
  const core::PlanResult r = core::Planner(problem).solve();
  ASSERT_EQ(r.status, core::PlanStatus::kComplete) << r.message;
  for (const auto& p : core::TreeChecker(problem).check(*r.tree)) ADD_FAILURE() << p;
  EXPECT_LT(r.tree->expected_cost, 2.0 * std::sqrt(32.0));
  const double zones[] = {1.0, 3.0, 5.0, 7.0};
  int crossings = 0;
  for (int n = 0; n < static_cast<int>(r.tree->nodes.size()); ++n) {
    const auto& path = r.tree->nodes[n].path;
    for (std::size_t i = 1; i < path.size(); ++i) {
      if ((path[i - 1][0] - 5.0) * (path[i][0] - 5.0) > 0.0) continue;  // not across x = 5
      const double t = (5.0 - path[i - 1][0]) / (path[i][0] - path[i - 1][0]);
      const double y = path[i - 1][1] + t * (path[i][1] - path[i - 1][1]);
      if (y > 8.0) continue;  // round the wall's end: always open
      int zone = -1;
      for (int k = 0; k < 4; ++k) {
        if (std::fabs(y - zones[k]) < 0.3) zone = k;
      }
      ASSERT_GE(zone, 0) << "node " << n << " crosses the wall at y = " << y;
      ++crossings;
      const std::string id = "zone_" + std::to_string(zone + 1);
      bool seen_open = false;
      for (int a = n; a > 0 && !seen_open; a = r.tree->nodes[a].parent) {
        for (const auto& o : r.tree->nodes[a].outcome) seen_open |= o.object == id && o.state == "open";
      }
      EXPECT_TRUE(seen_open) << "node " << n << " crosses " << id << " before seeing it open";
    }
  }
  EXPECT_GE(crossings, 1);
  std::printf("blocked_zones: expected cost %.3f, %d observations, %d zone crossings\n",
              r.tree->expected_cost, r.tree->observationCount(), crossings);
}

TEST(ShippedScene, PathTreeJsonNamesEveryHypothesis) {
  core::Scene scene = io::loadSceneFile(std::string(PTO_SOURCE_DIR) + "/scenes/doors.json");
  scene.planner.time_budget = 0.0;
  scene.planner.max_iterations = 300;
  const core::PlanResult r = core::Planner(core::Problem::create(scene)).solve();
  ASSERT_TRUE(r.tree);
  const std::string json = io::pathTreeToJson(*r.tree);
  for (const auto& name : r.tree->hypothesis_names) {
    EXPECT_NE(json.find("\"" + name + "\""), std::string::npos) << name;
  }
  EXPECT_NE(json.find("\"expected_cost\""), std::string::npos);
}

}  // namespace
}  // namespace pto
