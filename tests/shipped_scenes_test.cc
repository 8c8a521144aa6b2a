// The shipped scenes, loaded from their files, are solved with a fixed seed: complete trees that
// pass the independent checker.

#include <chrono>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "pto/core/planning/belief_solver.h"
#include "pto/core/planning/planner.h"
#include "pto/core/planning/problem.h"
#include "pto/core/collision/collision_world.h"
#include "pto/core/robot/configuration_space.h"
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
                                           Case{"warehouse.json", 3000, 1, true},
                                           Case{"search_and_rescue.json", 3000, 2, true}),
                         [](const auto& param_info) {
                           std::string name = param_info.param.file;
                           return name.substr(0, name.find('.'));
                         });

// Issue 13: with the sphere checker, the arm scenes' first complete trees pass the exact tree
// checker (FCL on the URDF primitives) for 10 seeds each. Iterations are capped; a seed whose
// roadmap has no complete tree by then still has its best tree checked.
TEST(ShippedScene, ArmScenesWithSpheresGiveTreesTheExactCheckerAcceptsForTenSeeds) {
  for (const char* file : {"warehouse.json", "search_and_rescue.json"}) {
    int complete = 0;
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      core::Scene scene = io::loadSceneFile(std::string(PTO_SOURCE_DIR) + "/scenes/" + file);
      scene.planner.collision_checker = core::CollisionCheckerKind::kSpheres;
      scene.planner.time_budget = 0.0;
      scene.planner.max_iterations = 1500;
      scene.planner.seed = seed;
      scene.planner.stop_at_first_complete = true;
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

TEST(ShippedScene, BoundedSolveEqualsTheExhaustiveOneOnFixedRoadmaps) {
  // The planner grows a roadmap (deterministic: seed and iterations); on it, the bounded
  // best-first solve and the unpruned solve of every reachable belief give the same value.
  struct Fixed {
    const char* file;
    std::uint64_t iterations;
  };
  for (const Fixed f : {Fixed{"doors.json", 600}, Fixed{"doors_narrow_camera.json", 600},
                        Fixed{"parking.json", 1000}, Fixed{"corridor.json", 1000},
                        Fixed{"door_chain_10.json", 300}}) {
    core::Scene scene = io::loadSceneFile(std::string(PTO_SOURCE_DIR) + "/scenes/" + f.file);
    scene.planner.time_budget = 0.0;
    scene.planner.max_iterations = f.iterations;
    scene.planner.seed = 1;
    scene.planner.shortcut_rounds = 0;
    const auto problem = core::Problem::create(scene);
    core::Planner planner(problem);
    (void)planner.solve();
    const double obs = scene.planner.cost.observation;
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
