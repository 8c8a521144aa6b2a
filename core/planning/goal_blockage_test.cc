#include "pto/core/planning/goal_blockage.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "pto/core/collision/collision_world.h"
#include "pto/core/planning/planner.h"
#include "pto/core/testing/test_scenes.h"

namespace pto::core {
namespace {

// twoDoorScene: a disc robot of radius 0.15; a wall along y = 0 (0.1 thick) with doors at
// x = -1.5 ("west") and x = 1.5 ("east").
Goal goalAt(double x, double y, double tolerance, const std::string& name) {
  Goal g;
  g.name = name;
  g.configuration = {x, y, 0.0};
  g.position_tolerance = tolerance;
  g.yaw_tolerance = M_PI;
  g.all_hypotheses = true;
  return g;
}

std::optional<std::string> blockedGoal(const Scene& scene) {
  const auto problem = Problem::create(scene);
  return GoalBlockage(*problem).firstBlockedGoal();
}

// Every pose of goal g's region, sampled, touches something in each of its hypotheses (the
// property the blockage claims), checked with the exact checker on the real footprint.
void expectRegionInCollision(const Scene& scene, int g) {
  const auto problem = Problem::create(scene);
  CollisionWorld world(scene, problem->hypotheses());
  const Goal& goal = scene.goals[static_cast<std::size_t>(g)];
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int i = 0; i < 2000; ++i) {
    const double r = goal.position_tolerance * std::sqrt(unit(rng));
    const double a = 2.0 * M_PI * unit(rng);
    const double x = goal.configuration[0] + r * std::cos(a);
    const double y = goal.configuration[1] + r * std::sin(a);
    HypothesisSet free_there = world.poseMask(x, y, 2.0 * M_PI * unit(rng));
    free_there &= problem->goalMasks()[static_cast<std::size_t>(g)];
    ASSERT_TRUE(free_there.empty()) << "free at " << x << ", " << y;
  }
}

TEST(GoalBlockage, FindsNoBlockedGoalInTheTestScenes) {
  EXPECT_FALSE(blockedGoal(testing::twoDoorScene()));
  EXPECT_FALSE(blockedGoal(testing::corridorScene()));
}

TEST(GoalBlockage, AGoalOnAStaticWallIsBlockedAndNamed) {
  Scene scene = testing::twoDoorScene();
  scene.goals.push_back(goalAt(0.0, 0.02, 0.05, "on_the_wall"));
  const auto message = blockedGoal(scene);
  ASSERT_TRUE(message);
  EXPECT_NE(message->find("goals[1] (\"on_the_wall\")"), std::string::npos) << *message;
  EXPECT_NE(message->find("each of its 4 possible hypotheses"), std::string::npos) << *message;
  expectRegionInCollision(scene, 1);
}

TEST(GoalBlockage, AGoalInADoorIsBlockedOnlyWhereItIsAGoalOfTheClosedDoor) {
  Scene scene = testing::twoDoorScene();
  scene.goals.push_back(goalAt(-1.5, 0.0, 0.05, "in_the_west_door"));
  EXPECT_FALSE(blockedGoal(scene)) << "free where the west door is open";

  scene.goals.back().all_hypotheses = false;
  scene.goals.back().when = {StateAssignment{"west", "closed"}};
  const auto message = blockedGoal(scene);
  ASSERT_TRUE(message);
  EXPECT_NE(message->find("goals[1]"), std::string::npos) << *message;
  EXPECT_NE(message->find("each of its 2 possible hypotheses"), std::string::npos) << *message;
  expectRegionInCollision(scene, 1);
}

TEST(GoalBlockage, ARegionWiderThanTheFootprintIsNotClaimed) {
  Scene scene = testing::twoDoorScene();
  // Its centre is on the wall, but with a tolerance of 0.2 > 0.15 part of it is free.
  scene.goals.push_back(goalAt(0.0, 0.0, 0.2, "wide"));
  EXPECT_FALSE(blockedGoal(scene));
}

TEST(GoalBlockage, ABoxFootprintUsesItsInnerRadiusAboutTheReferencePoint) {
  Scene scene = testing::twoDoorScene();
  scene.robot.footprint.type = FootprintType::kBox;
  scene.robot.footprint.size = Eigen::Vector2d(0.6, 0.3);
  scene.robot.footprint.offset = Eigen::Vector2d(0.1, 0.0);  // inner radius min(0.2, 0.15)
  scene.start = {0.0, -2.0, 0.0};
  scene.goals.push_back(goalAt(0.0, 0.15, 0.04, "near_the_wall"));  // 0.1 from the wall's face
  const auto message = blockedGoal(scene);
  ASSERT_TRUE(message);
  expectRegionInCollision(scene, 1);

  scene.goals.back().configuration[1] = 0.2;  // 0.15 from the face: 0.15 - 0.04 does not reach
  EXPECT_FALSE(blockedGoal(scene));
}

TEST(GoalBlockage, ABoxRegionCountsItsHalfDiagonal) {
  Scene scene = testing::twoDoorScene();
  Goal g;
  g.type = GoalRegionType::kBox;
  g.box_min = {-0.03, -0.04, -M_PI};
  g.box_max = {0.03, 0.04, M_PI};  // half diagonal 0.05 about the wall's middle
  g.all_hypotheses = true;
  scene.goals.push_back(g);
  const auto message = blockedGoal(scene);
  ASSERT_TRUE(message);
  EXPECT_NE(message->find("goals[1] is in collision"), std::string::npos) << *message;
}

TEST(GoalBlockage, ThePlannerStopsBeforeSamplingNamingTheGoal) {
  Scene scene = testing::twoDoorScene();
  scene.goals[0] = goalAt(0.0, 0.0, 0.05, "on_the_wall");
  const PlanResult r = Planner(Problem::create(scene)).solve();
  EXPECT_EQ(r.status, PlanStatus::kInvalidGoal);
  EXPECT_EQ(r.termination, Termination::kNotStarted);
  EXPECT_EQ(r.stats.iterations, 0U);
  EXPECT_NE(r.message.find("goals[0] (\"on_the_wall\")"), std::string::npos) << r.message;
  EXPECT_FALSE(r.tree);
}

}  // namespace
}  // namespace pto::core
