#include "pto/core/planning/sampler.h"

#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "pto/core/collision/collision_world.h"
#include "pto/core/sensing/ray_cast_observation_model.h"
#include "pto/core/testing/test_scenes.h"

namespace pto::core {
namespace {

TEST(Sampler, HonoursTheMix) {
  Scene scene = testing::twoDoorScene();
  scene.planner.sampler = SamplerMix{0.1, 0.6, 0.3, false};
  const auto problem = Problem::create(scene);
  ConfigurationSpace space(scene.robot, scene.planner.cost);
  Sampler sampler(*problem, space, 11);
  auto* s = space.allocState();
  const int n = 20000;
  int goal = 0, uniform = 0, camera = 0;
  for (int i = 0; i < n; ++i) {
    switch (sampler.sample(s)) {
      case Sampler::Kind::kGoal:
        ++goal;
        break;
      case Sampler::Kind::kUniform:
        ++uniform;
        break;
      case Sampler::Kind::kCamera:
        ++camera;
        break;
    }
  }
  space.freeState(s);
  EXPECT_NEAR(goal / static_cast<double>(n), 0.1, 0.015);
  EXPECT_NEAR(uniform / static_cast<double>(n), 0.6, 0.015);
  EXPECT_NEAR(camera / static_cast<double>(n), 0.3, 0.015);
}

TEST(Sampler, GoalSamplesLieInGoalRegions) {
  const auto problem = Problem::create(testing::twoDoorScene());
  const Scene& scene = problem->scene();
  ConfigurationSpace space(scene.robot, scene.planner.cost);
  Sampler sampler(*problem, space, 5);
  auto* s = space.allocState();
  for (int i = 0; i < 500; ++i) {
    sampler.sampleGoal(s);
    double x, y, yaw;
    space.pose2(s, x, y, yaw);
    EXPECT_TRUE(problem->inGoal(0, x, y, yaw)) << x << " " << y << " " << yaw;
  }
  space.freeState(s);
}

/// Fraction of free samples from which the camera sees the object aimed at (camera sampler) or a
/// randomly chosen object (uniform sampler), in at least one hypothesis.
struct Rates {
  double camera = 0.0;
  double uniform = 0.0;
};

Rates seenRates(const Scene& scene, int samples) {
  const auto problem = Problem::create(scene);
  ConfigurationSpace space(scene.robot, scene.planner.cost);
  CollisionWorld world(scene, problem->hypotheses());
  RayCastObservationModel camera(scene, problem->hypotheses());
  Sampler sampler(*problem, space, 21);
  std::mt19937_64 pick(4);
  std::uniform_int_distribution<int> object(0, static_cast<int>(scene.objects.size()) - 1);
  auto* s = space.allocState();
  int seen_camera = 0, free_camera = 0, seen_uniform = 0, free_uniform = 0;
  for (int i = 0; i < samples; ++i) {
    for (int kind = 0; kind < 2; ++kind) {
      const int target = kind == 0 ? sampler.sampleCamera(s) : object(pick);
      if (kind == 1) sampler.sampleUniform(s);
      double x, y, yaw;
      space.pose2(s, x, y, yaw);
      if (!space.inBounds(s) || world.poseMask(x, y, yaw).empty()) continue;
      const bool seen = !camera.visibility(x, y, yaw)[target].empty();
      (kind == 0 ? free_camera : free_uniform) += 1;
      (kind == 0 ? seen_camera : seen_uniform) += seen ? 1 : 0;
    }
  }
  space.freeState(s);
  return Rates{seen_camera / std::max(1.0, static_cast<double>(free_camera)),
               seen_uniform / std::max(1.0, static_cast<double>(free_uniform))};
}

TEST(Sampler, CameraSamplesSeeTheirTargetFarMoreOftenThanUniformOnes) {
  const Rates se2 = seenRates(testing::twoDoorScene(), 3000);
  std::printf("two doors (SE(2)): target seen from %.1f%% of camera samples, %.1f%% of uniform\n",
              100 * se2.camera, 100 * se2.uniform);
  EXPECT_GT(se2.camera, 0.5);
  EXPECT_GT(se2.camera, 2.0 * se2.uniform);

  const Rates disk = seenRates(testing::corridorScene(), 3000);
  std::printf("corridor (disk robot, fixed camera): %.1f%% camera, %.1f%% uniform\n",
              100 * disk.camera, 100 * disk.uniform);
  EXPECT_GT(disk.camera, 0.5);
  EXPECT_GT(disk.camera, 2.0 * disk.uniform);
}

TEST(Sampler, StartViewsFaceEachObjectFromTheStart) {
  Scene scene = testing::twoDoorScene();
  const auto problem = Problem::create(scene);
  ConfigurationSpace space(scene.robot, scene.planner.cost);
  RayCastObservationModel camera(scene, problem->hypotheses());
  Sampler sampler(*problem, space, 1);
  const auto views = sampler.startViews();
  ASSERT_EQ(views.size(), scene.objects.size());
  for (std::size_t o = 0; o < views.size(); ++o) {
    EXPECT_DOUBLE_EQ(views[o][0], scene.start[0]);
    EXPECT_DOUBLE_EQ(views[o][1], scene.start[1]);
    EXPECT_FALSE(camera.visibility(views[o][0], views[o][1], views[o][2])[o].empty()) << o;
    // The camera's optical axis points at the object's centre.
    const Eigen::Isometry3d pose = camera.cameraPose(views[o][0], views[o][1], views[o][2]);
    const Eigen::Vector3d to = (sampler.objectCentre(static_cast<int>(o)) - pose.translation());
    const Eigen::Vector3d axis = pose.linear().col(0);
    EXPECT_NEAR(std::atan2(to.y(), to.x()), std::atan2(axis.y(), axis.x()), 1e-6) << o;
  }
  // A disk robot cannot turn: no start views.
  const Scene corridor = testing::corridorScene();
  ConfigurationSpace disk_space(corridor.robot, corridor.planner.cost);
  EXPECT_TRUE(Sampler(*Problem::create(corridor), disk_space, 1).startViews().empty());
}

}  // namespace
}  // namespace pto::core
