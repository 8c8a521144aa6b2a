#include "pto/core/planner.h"

#include <atomic>
#include <cmath>
#include <thread>

#include <gtest/gtest.h>

#include "pto/core/collision_world.h"
#include "pto/core/test_scenes.h"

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

/// Independent check of one hypothesis' trajectory: every motion between waypoints, sampled
/// densely by plain interpolation, is free of the static obstacles and of this hypothesis'
/// object geometry (no masks involved).
void expectTrajectoryFree(const Scene& scene, const HypothesisSpace& hyps,
                          const HypothesisTrajectory& t) {
  std::vector<Solid> world = scene.obstacles;
  for (int o = 0; o < hyps.objectCount(); ++o) {
    const auto& solids = scene.objects[o].states[hyps.stateOf(t.hypothesis, o)].solids;
    world.insert(world.end(), solids.begin(), solids.end());
  }
  ConfigurationSpace space(scene.robot, scene.planner.cost);
  auto* a = space.allocState();
  auto* b = space.allocState();
  auto* s = space.allocState();
  for (std::size_t k = 1; k < t.waypoints.size(); ++k) {
    space.fromConfiguration(t.waypoints[k - 1], a);
    space.fromConfiguration(t.waypoints[k], b);
    const int steps = 1 + static_cast<int>(space.sweepBound(a, b) / 0.005);
    ConfigurationSpace::Motion motion(space, a, b);
    for (int i = 0; i <= steps; ++i) {
      motion.at(static_cast<double>(i) / steps, s);
      double x, y, yaw;
      space.pose2(s, x, y, yaw);
      ASSERT_FALSE(CollisionWorld::collides(scene.robot, world, x, y, yaw))
          << "hypothesis " << t.name << " collides at (" << x << ", " << y << ", " << yaw
          << ") on motion " << k;
    }
  }
  space.freeState(a);
  space.freeState(b);
  space.freeState(s);
}

TEST(Planner, CorridorReachesHandComputedOptimum) {
  Scene scene = testing::corridorScene();
  const PlanResult r = plan(scene);
  ASSERT_EQ(r.status, PlanStatus::kComplete) << r.message;
  ASSERT_TRUE(r.tree);
  EXPECT_EQ(r.tree->observationCount(), 1);
  // Never below the optimum (up to the goal tolerance and the robot's radius), and close to it.
  EXPECT_GE(r.tree->expected_cost, kCorridorOptimum - 0.03);
  EXPECT_LE(r.tree->expected_cost, kCorridorOptimum * 1.03);
  const auto problem = Problem::create(scene);
  for (const auto& t : r.tree->trajectories) expectTrajectoryFree(scene, problem->hypotheses(), t);
  std::printf("corridor: expected cost %.4f (optimum %.4f), dp %.4f, %llu vertices\n",
              r.tree->expected_cost, kCorridorOptimum, r.dp_cost,
              static_cast<unsigned long long>(r.stats.vertices));
}

}  // namespace
}  // namespace pto::core
