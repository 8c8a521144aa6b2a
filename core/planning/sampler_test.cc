#include "pto/core/planning/sampler.h"

#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "pto/core/collision/collision_world.h"
#include "pto/core/sensing/ray_cast_observation_model.h"
#include "pto/core/sensing/ray_caster.h"
#include "pto/core/testing/test_scenes.h"

namespace pto::core {
namespace {

TEST(Sampler, HonoursTheMix) {
  Scene scene = testing::twoDoorScene();
  scene.planner.sampler = SamplerMix{0.1, 0.4, 0.3, false, 0.2};
  const auto problem = Problem::create(scene);
  ConfigurationSpace space(scene.robot, scene.planner.cost);
  Sampler sampler(*problem, space, 11);
  auto* s = space.allocState();
  const int n = 20000;
  int goal = 0, uniform = 0, camera = 0, tree = 0;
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
      case Sampler::Kind::kTree:
        ++tree;
        break;
    }
  }
  space.freeState(s);
  EXPECT_NEAR(goal / static_cast<double>(n), 0.1, 0.015);
  EXPECT_NEAR(uniform / static_cast<double>(n), 0.4, 0.015);
  EXPECT_NEAR(camera / static_cast<double>(n), 0.3, 0.015);
  EXPECT_NEAR(tree / static_cast<double>(n), 0.2, 0.015);
}

TEST(Sampler, TreeSamplesLieWithinTheSpreadOfTheFocusedTreesPaths) {
  Scene scene = testing::emptyScene(RobotKind::kSE2);
  const auto problem = Problem::create(scene);
  ConfigurationSpace space(scene.robot, scene.planner.cost);
  Sampler sampler(*problem, space, 3);
  auto* s = space.allocState();
  // No tree yet: uniform samples, spread over the whole [-5, 5]^2.
  double far = 0.0;
  for (int i = 0; i < 200; ++i) {
    sampler.sampleTree(s);
    double x, y, yaw;
    space.pose2(s, x, y, yaw);
    far = std::max(far, std::hypot(x, y - 2.0));
  }
  EXPECT_GT(far, 3.0);
  // A tree of one path (-2, 2, 3.0) -> (2, 2, -3.0) (the yaw's shorter turn passes pi) and an
  // observation node at (0, -3, 0.5) (a single waypoint).
  PathTree tree;
  tree.nodes.resize(2);
  tree.nodes[0].path = {{-2.0, 2.0, 3.0}, {2.0, 2.0, -3.0}};
  tree.nodes[1].path = {{0.0, -3.0, 0.5}};
  const double spread = 0.3;
  sampler.focusOn(tree, spread);
  int on_path = 0, at_point = 0;
  double x_min = 10.0, x_max = -10.0;
  for (int i = 0; i < 4000; ++i) {
    sampler.sampleTree(s);
    double x, y, yaw;
    space.pose2(s, x, y, yaw);
    if (std::abs(y - 2.0) <= spread + 1e-12 && std::abs(x) <= 2.0 + spread + 1e-12) {
      ++on_path;
      x_min = std::min(x_min, x);
      x_max = std::max(x_max, x);
      // Along the turn through pi: the yaw stays within the spread of [3.0, pi] u [-pi, -3.0].
      EXPECT_LE(angleDistance(yaw, M_PI), M_PI - 3.0 + spread + 1e-9) << x << " " << yaw;
    } else {
      ++at_point;
      EXPECT_LE(std::hypot(x, y + 3.0), spread + 1e-12) << x << " " << y;
      EXPECT_LE(angleDistance(yaw, 0.5), spread + 1e-9) << yaw;
    }
  }
  space.freeState(s);
  // Segments are picked uniformly: half the samples each; the path is covered end to end.
  EXPECT_NEAR(on_path / 4000.0, 0.5, 0.04);
  EXPECT_NEAR(at_point / 4000.0, 0.5, 0.04);
  EXPECT_LT(x_min, -2.0 + spread);
  EXPECT_GT(x_max, 2.0 - spread);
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

// ----- Range sensors and several sensors -------------------------------------------------------

Sensor rangeSensor(const std::string& name, double max_range, double min_range) {
  Sensor sensor;
  sensor.name = name;
  sensor.type = SensorType::kRange;
  sensor.range.mount.position = Eigen::Vector3d(0.1, 0.05, 0.4);
  sensor.range.max_range = max_range;
  sensor.range.min_range = min_range;
  return sensor;
}

// Range-sensor samples put the sensor within [min_range, max_range] of the object's centre (3-D
// distance), for SE(2) robots (any yaw, the mount off-centre) and disk robots alike; nearly all
// free ones then see it, far more than uniform samples do.
TEST(Sampler, RangeSamplesPutTheSensorWithinRangeOfTheirTarget) {
  for (Scene scene : {testing::twoDoorScene(), testing::corridorScene()}) {
    scene.robot.sensors = {rangeSensor("lidar", 1.5, 0.5)};
    const auto problem = Problem::create(scene);
    ConfigurationSpace space(scene.robot, scene.planner.cost);
    Sampler sampler(*problem, space, 3);
    RayCastObservationModel model(scene, problem->hypotheses());
    auto* s = space.allocState();
    for (int i = 0; i < 300; ++i) {
      const int o = sampler.sampleCamera(s);
      double x, y, yaw;
      space.pose2(s, x, y, yaw);
      const Eigen::Vector3d eye = model.cameraPose(x, y, yaw).translation();
      const double distance = (eye - sampler.objectCentre(o)).norm();
      EXPECT_GE(distance, 0.5 - 1e-9) << scene.id;
      EXPECT_LE(distance, 1.5 + 1e-9) << scene.id;
    }
    space.freeState(s);
    const Rates rates = seenRates(scene, 2000);
    std::printf("%s, range sensor: target seen from %.1f%% of range samples, %.1f%% of uniform\n",
                scene.id.c_str(), 100 * rates.camera, 100 * rates.uniform);
    EXPECT_GT(rates.camera, 0.5) << scene.id;
    EXPECT_GT(rates.camera, 2.0 * rates.uniform) << scene.id;
  }
}

// A range sample has a line of sight to its target past the static walls when one exists within
// the attempts: behind a long wall, hardly any sample is blocked.
TEST(Sampler, RangeSamplesAvoidWallsBetweenSensorAndTarget) {
  Scene scene = testing::emptyScene(RobotKind::kDisk);
  scene.robot.sensors = {rangeSensor("lidar", 2.0, 0.0)};
  scene.objects.push_back(testing::item("cup", 0.0, 0.0));
  scene.hypotheses.generation = HypothesisGeneration::kAllCombinations;
  // A wall through the cup's neighbourhood, x = -0.5, y in [-3, 3]: half the annulus is behind it.
  scene.obstacles.push_back(testing::box(-0.5, 0.0, 0.5, 0.05, 6.0, 1.0));
  const auto problem = Problem::create(scene);
  ConfigurationSpace space(scene.robot, scene.planner.cost);
  Sampler sampler(*problem, space, 9);
  RayCaster walls(scene.obstacles);
  auto* s = space.allocState();
  int blocked = 0;
  for (int i = 0; i < 500; ++i) {
    sampler.sampleCamera(s);
    double x, y, yaw;
    space.pose2(s, x, y, yaw);
    blocked += walls.anyBlocks(Eigen::Vector3d(x + 0.1, y + 0.05, 0.4), sampler.objectCentre(0));
  }
  space.freeState(s);
  // Without the check about a third would be blocked (a 1/2^8 chance that all 8 tries are).
  EXPECT_LT(blocked, 10);
}

// Several sensors: each sample aims one of them, and each is chosen.
TEST(Sampler, SeveralSensorsAreEachAimed) {
  Scene scene = testing::twoDoorScene();
  Sensor front;
  front.name = "front";
  front.camera = scene.robot.camera;
  scene.robot.sensors = {front, rangeSensor("lidar", 1.0, 0.0)};
  const auto problem = Problem::create(scene);
  ConfigurationSpace space(scene.robot, scene.planner.cost);
  Sampler sampler(*problem, space, 17);
  RayCastObservationModel model(scene, problem->hypotheses());
  auto* s = space.allocState();
  int within_lidar = 0;
  for (int i = 0; i < 400; ++i) {
    const int o = sampler.sampleCamera(s);
    double x, y, yaw;
    space.pose2(s, x, y, yaw);
    const Eigen::Vector3d lidar = planarPose(x, y, yaw) * Eigen::Vector3d(0.1, 0.05, 0.4);
    within_lidar += (lidar - sampler.objectCentre(o)).norm() <= 1.0 + 1e-9;
  }
  space.freeState(s);
  // About half aim the 1 m range sensor; the camera's samples are mostly farther (up to its far).
  EXPECT_GT(within_lidar, 150);
  EXPECT_LT(within_lidar, 350);
}

}  // namespace
}  // namespace pto::core
