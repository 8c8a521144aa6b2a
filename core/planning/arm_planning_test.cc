// The mobile manipulator (kMobileManipulator) through the planner's components: configuration
// space, collision with hypothesis masks and self-collision, the camera on the hand, and a whole
// plan with the shipped Panda URDF.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "pto/core/robot/arm_model.h"
#include "pto/core/collision/collision_world.h"
#include "pto/core/robot/configuration_space.h"
#include "pto/core/sensing/ray_cast_observation_model.h"
#include "pto/core/planning/belief_solver.h"
#include "pto/core/planning/planner.h"
#include "pto/core/planning/problem.h"
#include "pto/core/robot/self_collision.h"
#include "pto/core/testing/reference_collision.h"
#include "pto/core/testing/test_scenes.h"
#include "pto/core/testing/tree_checker.h"

namespace pto::core {
namespace {

/// A travelling posture with the camera looking forward, level, about 1 m up.
const std::vector<double> kForward = {0.0, -0.3, 0.0, -2.2, 0.0, 3.4708, -2.3562};

Configuration at(double x, double y, double yaw, const std::vector<double>& joints = kForward) {
  Configuration q = {x, y, yaw};
  q.insert(q.end(), joints.begin(), joints.end());
  return q;
}

/// Empty 10 x 10 m world, the Panda on its base, camera on the hand.
Scene armScene() {
  Scene scene = testing::emptyScene(RobotKind::kSE2);
  scene.robot.kind = RobotKind::kMobileManipulator;
  scene.robot.arm.urdf = testing::pandaUrdf();
  scene.robot.arm.camera_link = "camera_link";
  scene.robot.camera.mount = Pose{};
  scene.robot.camera.horizontal_fov_deg = 60.0;
  scene.robot.camera.far = 6.0;
  scene.start = at(-4.0, 0.0, 0.0);
  scene.goals[0].configuration = at(4.0, 0.0, 0.0);
  scene.goals[0].yaw_tolerance = M_PI;
  scene.goals[0].position_tolerance = 0.4;
  return scene;
}

TEST(ArmConfigurationSpace, HasTheBaseAndEveryJoint) {
  const auto problem = Problem::create(armScene());
  ASSERT_NE(problem->chain(), nullptr);
  const ConfigurationSpace space(problem->scene().robot, problem->scene().planner.cost,
                                 problem->chain());
  EXPECT_EQ(space.dimension(), 10);
  auto* s = space.allocState();
  const Configuration q = at(1.0, -2.0, 0.5);
  space.fromConfiguration(q, s);
  EXPECT_EQ(space.toConfiguration(s), q);
  EXPECT_TRUE(space.inBounds(s));
  Configuration outside = q;
  outside[6] = 0.5;  // joint 4 must stay below -0.0698
  space.fromConfiguration(outside, s);
  EXPECT_FALSE(space.inBounds(s));
  space.freeState(s);
}

TEST(ArmConfigurationSpace, SweepBoundHoldsForEveryShapeOfEveryLink) {
  const auto problem = Problem::create(armScene());
  const ConfigurationSpace space(problem->scene().robot, problem->scene().planner.cost,
                                 problem->chain());
  ArmModel arm(problem->chain(), problem->scene().robot);
  const auto& chain = *problem->chain();
  std::mt19937_64 rng(5);
  auto* a = space.allocState();
  auto* b = space.allocState();
  auto* s = space.allocState();
  double worst_ratio = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    space.sampleUniform(rng, a);
    space.sampleUniform(rng, b);
    const double bound = space.sweepBound(a, b);
    std::vector<Eigen::Vector3d> first;
    ConfigurationSpace::Motion motion(space, a, b);
    for (int i = 0; i <= 40; ++i) {
      motion.at(i / 40.0, s);
      const Configuration q = space.toConfiguration(s);
      arm.place(q.data());
      int k = 0;
      for (int l = 0; l < chain.linkCount(); ++l) {
        for (const auto& cs : chain.collisionShapes(l)) {
          // The shape's farthest points move at most as far as its centre plus its turn times
          // its radius; the centre alone must obey the bound.
          const Eigen::Vector3d c = (arm.linkPose(l) * cs.origin).translation();
          if (i == 0) {
            first.push_back(c);
          } else {
            const double moved = (c - first[k]).norm();
            ASSERT_LE(moved, bound + 1e-9) << "trial " << trial << " link " << chain.linkName(l);
            worst_ratio = std::max(worst_ratio, moved / bound);
          }
          ++k;
        }
      }
    }
  }
  std::printf("largest shape displacement / sweep bound over 200 random motions: %.2f\n",
              worst_ratio);
  space.freeState(a);
  space.freeState(b);
  space.freeState(s);
}

TEST(ArmCollision, SelfContactObstaclesAndObjectsGiveTheirMasks) {
  Scene scene = armScene();
  scene.objects.push_back(testing::item("box", 0.0, 2.0, 1.0));
  scene.hypotheses.generation = HypothesisGeneration::kAllCombinations;
  scene.obstacles.push_back(testing::box(0.0, -2.0, 0.5, 1.0, 1.0, 1.0));
  const auto problem = Problem::create(scene);
  const ConfigurationSpace space(problem->scene().robot, problem->scene().planner.cost,
                                 problem->chain());
  CollisionWorld world(problem->scene(), problem->hypotheses(), problem->chain());
  auto* s = space.allocState();
  auto maskAt = [&](const Configuration& q) {
    space.fromConfiguration(q, s);
    return world.stateMask(space, s);
  };
  // Free in open space, in both hypotheses.
  EXPECT_EQ(maskAt(at(-3.0, 0.0, 0.0)).count(), 2);
  // Folded into its own base: no hypothesis.
  EXPECT_TRUE(maskAt(at(-3.0, 0.0, 0.0, {0.0, 1.3, 0.0, -2.5, 0.0, 3.5, 0.0})).empty());
  // The base inside the static box: none.
  EXPECT_TRUE(maskAt(at(0.0, -2.0, 0.0)).empty());
  // Reaching forward into the uncertain item (present in hypothesis 1) from 0.6 m away: the hand
  // is about 0.5 m ahead of the base centre.
  const HypothesisSet reach = maskAt(at(0.0, 1.4, M_PI / 2));
  EXPECT_TRUE(reach.test(0));
  EXPECT_FALSE(reach.test(1));
  space.freeState(s);
}

TEST(ArmCollision, MotionMasksNeverMissAContactThatDenseChecksFind) {
  Scene scene = armScene();
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 3; ++j) {
      scene.obstacles.push_back(testing::box(-3.0 + 2.0 * i, -1.5 + 1.5 * j, 0.5, 0.3, 0.3, 1.0));
    }
  }
  const auto problem = Problem::create(scene);
  const ConfigurationSpace space(problem->scene().robot, problem->scene().planner.cost,
                                 problem->chain());
  CollisionWorld world(problem->scene(), problem->hypotheses(), problem->chain());
  SelfCollision self(*problem->chain());
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> ux(-4.0, 4.0), uy(-2.0, 2.0), step(-0.8, 0.8);
  auto* a = space.allocState();
  auto* b = space.allocState();
  auto* s = space.allocState();
  int free_motions = 0, blocked = 0;
  for (int trial = 0; trial < 120; ++trial) {
    space.sampleUniform(rng, a);
    Configuration qa = space.toConfiguration(a);
    qa[0] = ux(rng);
    qa[1] = uy(rng);
    Configuration qb = qa;
    for (std::size_t i = 0; i < qb.size(); ++i) qb[i] += step(rng);
    space.fromConfiguration(qa, a);
    space.fromConfiguration(qb, b);
    if (!space.inBounds(b)) continue;
    const HypothesisSet ea = world.stateMask(space, a), eb = world.stateMask(space, b);
    const HypothesisSet ends = ea & eb;
    if (ends.empty()) continue;
    const auto ca = world.stateClearance(space, a), cb = world.stateClearance(space, b);
    ConfigurationSpace::Motion motion(space, a, b);
    const HypothesisSet mask =
        world.motionMask(space, motion, space.sweepBound(a, b), ends, 0.005, &ca, &cb);
    // Dense independent check: steps of 5 mm of the largest displacement.
    const int steps = 1 + static_cast<int>(space.sweepBound(a, b) / 0.005);
    bool contact = false;
    for (int i = 0; i <= steps && !contact; ++i) {
      motion.at(static_cast<double>(i) / steps, s);
      contact = ReferenceCollision::collides(problem->scene().robot, problem->chain(),
                                             problem->scene().obstacles,
                                             space.toConfiguration(s), &self);
    }
    if (!mask.empty()) {
      ++free_motions;
      EXPECT_FALSE(contact) << "trial " << trial << ": the mask says free, a dense check collides";
    } else {
      ++blocked;
    }
  }
  std::printf("motions: %d free, %d blocked\n", free_motions, blocked);
  EXPECT_GE(free_motions, 10);
  EXPECT_GE(blocked, 5);
  space.freeState(a);
  space.freeState(b);
  space.freeState(s);
}

TEST(ArmCamera, LooksForwardFromTheHandAndTheBodyHidesWhatIsBehindIt) {
  Scene scene = armScene();
  scene.objects.push_back(testing::item("ahead", 2.0, 0.0, 1.0));
  const auto problem = Problem::create(scene);
  ArmModel arm(problem->chain(), problem->scene().robot);
  const Configuration q = at(0.0, 0.0, 0.0);
  arm.place(q.data());
  const Eigen::Isometry3d cam = arm.cameraPose();
  std::printf("camera at (%.3f, %.3f, %.3f), axis (%.3f, %.3f, %.3f)\n", cam.translation().x(),
              cam.translation().y(), cam.translation().z(), cam.linear()(0, 0), cam.linear()(1, 0),
              cam.linear()(2, 0));
  // The forward posture: camera about 1 m up, looking along +x, level.
  EXPECT_GT(cam.linear()(0, 0), 0.95);
  EXPECT_NEAR(cam.linear()(2, 1), 0.0, 0.05);
  EXPECT_GT(cam.translation().z(), 0.6);
  RayCastObservationModel model(problem->scene(), problem->hypotheses());
  const auto body = arm.bodySolids(true);
  EXPECT_FALSE(body.empty());
  EXPECT_EQ(model.observeFrom(cam, body).size(), 2U) << "the item ahead is seen";
  // Turned away, it is not.
  arm.place(at(0.0, 0.0, M_PI).data());
  EXPECT_TRUE(model.observeFrom(arm.cameraPose(), arm.bodySolids(true)).empty());
  // A body solid in front of the lens hides it.
  std::vector<Solid> blocking = body;
  blocking.push_back(testing::box(cam.translation().x() + 0.3, cam.translation().y(),
                                  cam.translation().z(), 0.05, 0.5, 0.5));
  EXPECT_TRUE(model.observeFrom(cam, blocking).empty());
}

/// The hand camera of armScene as sensor "hand" and a 360-degree lidar on the base's top ("base").
std::vector<Sensor> handCameraAndBaseLidar(const Scene& scene, double max_range) {
  Sensor hand = testing::cameraSensor("hand", scene.robot.camera);
  Sensor lidar = testing::rangeSensor("base", max_range);
  lidar.link = "base_link";
  lidar.range.mount.position = Eigen::Vector3d(0.0, 0.0, 0.2);
  lidar.range.probe_resolution = 3;
  return {hand, lidar};
}

// Two sensors on the arm robot: an observation is what both see together. The lidar on the base
// sees the item behind the robot, the hand camera the one ahead; each sensor's body leaves out
// only the links rigidly attached to its own link.
TEST(ArmSensors, AHandCameraAndABaseLidarSeeTogether) {
  Scene scene = armScene();
  scene.robot.sensors = handCameraAndBaseLidar(scene, 2.0);
  scene.objects.push_back(testing::item("ahead", 2.5, 0.0, 1.0));
  scene.objects.push_back(testing::item("behind", -1.5, 0.0, 0.4));
  const auto problem = Problem::create(scene);
  ArmModel arm(problem->chain(), problem->scene().robot);
  arm.place(at(0.0, 0.0, 0.0).data());
  const RobotModel& robot = arm.model();
  ASSERT_EQ(robot.sensorCount(), 2);
  const int base = arm.chain().linkIndex("base_link");
  EXPECT_EQ(robot.sensorLink(1), base);
  EXPECT_EQ(robot.sensorLink(0), arm.chain().linkIndex("camera_link"));
  const auto poses = robot.sensorPoses(arm.linkPoses());
  EXPECT_TRUE(poses[0].isApprox(arm.cameraPose()));
  EXPECT_TRUE(poses[1].translation().isApprox(
      arm.linkPose(base) * Eigen::Vector3d(0.0, 0.0, 0.2)));
  const auto bodies = robot.sensorBodies(arm.linkPoses());
  auto named = [](const std::vector<Solid>& body, const std::string& link) {
    for (const Solid& s : body) {
      if (s.name == link) return true;
    }
    return false;
  };
  EXPECT_TRUE(named(bodies[0], "base_link")) << "the base can hide things from the hand camera";
  EXPECT_FALSE(named(bodies[1], "base_link")) << "but not from the lidar riding on it";
  EXPECT_TRUE(named(bodies[1], "panda_link4")) << "the arm can hide things from the lidar";
  RayCastObservationModel model(problem->scene(), problem->hypotheses());
  const auto vis = model.visibilityFromSensors(poses, bodies);
  EXPECT_EQ(vis[0], problem->hypotheses().all());
  EXPECT_EQ(vis[1], problem->hypotheses().all());
  EXPECT_EQ(model.observeFromSensors(poses, bodies).size(), 4U);
  // The hand camera alone sees only the item ahead.
  const auto hand_only = model.visibilityFromSensors(
      poses, {bodies[0], {testing::box(-0.5, 0.0, 0.3, 0.1, 2.0, 1.0)}});
  EXPECT_TRUE(hand_only[1].empty()) << "a solid in the lidar's body hides the item behind";
}

/// A wall at x = 0 with passages at both ends; a crate blocks one passage or the other, seen
/// from the start side (stops at the first complete tree, seed 3, 600 iterations at most).
Scene crateWallScene() {
  Scene scene = armScene();
  scene.robot.bounds = Bounds2{-4.0, 4.0, -3.0, 3.0};
  scene.obstacles.push_back(testing::box(0.0, 0.0, 0.75, 0.2, 3.6, 1.5));
  UncertainObject north = testing::item("crate_north", 0.0, 2.4, 0.6);
  north.states[1].solids[0].shape.size = Eigen::Vector3d(0.4, 1.2, 1.2);
  north.probe = north.states[1].solids[0];
  UncertainObject south = testing::item("crate_south", 0.0, -2.4, 0.6);
  south.states[1].solids[0].shape.size = Eigen::Vector3d(0.4, 1.2, 1.2);
  south.probe = south.states[1].solids[0];
  scene.objects = {north, south};
  scene.hypotheses.generation = HypothesisGeneration::kExactlyOnePresent;
  scene.start = at(-3.0, 0.0, 0.0);
  scene.goals[0].configuration = at(3.0, 0.0, 0.0);
  scene.planner.seed = 3;
  scene.planner.time_budget = 0.0;
  scene.planner.max_iterations = 600;
  scene.planner.connection = ConnectionRule::kKNearest;
  scene.planner.sampler = SamplerMix{0.05, 0.45, 0.5, false};
  scene.planner.stop_at_first_complete = true;
  return scene;
}

TEST(ArmPlanning, LooksBeforeItDrivesAndEveryTrajectoryIsFree) {
  Scene scene = crateWallScene();
  // Both edge evaluations: LAZY checks only the edges the optimal policy takes.
  for (const EdgeEvaluation evaluation : {EdgeEvaluation::kEager, EdgeEvaluation::kLazy}) {
    scene.planner.edge_evaluation = evaluation;
    const auto problem = Problem::create(scene);
    Planner planner(problem);
    const PlanResult result = planner.solve();
    std::printf("arm plan (%s): %s after %llu iterations, %d vertices, %llu motion checks, %.2f s\n",
                evaluation == EdgeEvaluation::kLazy ? "lazy" : "eager", result.message.c_str(),
                static_cast<unsigned long long>(result.stats.iterations),
                static_cast<int>(result.stats.vertices),
                static_cast<unsigned long long>(result.stats.motion_checks), result.stats.elapsed);
    ASSERT_TRUE(result.tree.has_value()) << result.message;
    EXPECT_EQ(result.status, PlanStatus::kComplete) << result.message;
    const TreeChecker checker(problem);
    const auto problems = checker.check(*result.tree);
    EXPECT_TRUE(problems.empty()) << problems.front();
  }
}

TEST(ArmPlanning, LazyEdgesGiveTheEagerValueOnTheSameRoadmap) {
  Scene scene = armScene();
  scene.obstacles.push_back(testing::box(0.0, 0.0, 0.75, 0.2, 6.0, 1.5));  // wall to go round
  scene.planner.time_budget = 0.0;
  scene.planner.max_iterations = 150;
  scene.planner.connection = ConnectionRule::kKNearest;
  scene.planner.shortcut_rounds = 0;
  Value values[2];
  std::uint64_t checks[2];
  for (int lazy = 0; lazy < 2; ++lazy) {
    scene.planner.edge_evaluation = lazy ? EdgeEvaluation::kLazy : EdgeEvaluation::kEager;
    const auto problem = Problem::create(scene);
    Planner planner(problem);
    const PlanResult result = planner.solve();
    checks[lazy] = result.stats.motion_checks;
    BeliefSolver reference(planner.roadmap(), problem->hypotheses(), 0.0,
                           BeliefSolver::Strategy::kExhaustive);
    ASSERT_TRUE(reference.solve(0));
    values[lazy] = reference.value(BeliefSolver::initialBelief(), 0);
    if (result.tree) {
      EXPECT_NEAR(result.tree->expected_cost, values[lazy].cost, 1e-9);
      const auto problems = TreeChecker(problem).check(*result.tree);
      EXPECT_TRUE(problems.empty()) << problems.front();
    }
  }
  EXPECT_NEAR(values[1].unsolved, values[0].unsolved, 1e-9);
  EXPECT_NEAR(values[1].cost, values[0].cost, 1e-9);
  EXPECT_LT(checks[1], checks[0]);
  std::printf("arm: value %.6f (unsolved %.3f), motion checks eager %llu lazy %llu\n",
              values[0].cost, values[0].unsolved, static_cast<unsigned long long>(checks[0]),
              static_cast<unsigned long long>(checks[1]));
}

// The same problem with a hand camera and a range sensor on the base: the planner's observations
// are the union of both sensors'.
TEST(ArmPlanning, WithAHandCameraAndABaseLidarEveryTrajectoryIsFree) {
  Scene scene = crateWallScene();
  scene.robot.sensors = handCameraAndBaseLidar(scene, 2.5);
  const auto problem = Problem::create(scene);
  const PlanResult result = Planner(problem).solve();
  std::printf("arm plan, hand camera and base lidar: %s after %llu iterations, %d vertices, "
              "%d observations\n",
              result.message.c_str(), static_cast<unsigned long long>(result.stats.iterations),
              static_cast<int>(result.stats.vertices),
              result.tree ? result.tree->observationCount() : 0);
  ASSERT_TRUE(result.tree.has_value()) << result.message;
  EXPECT_EQ(result.status, PlanStatus::kComplete) << result.message;
  EXPECT_GE(result.tree->observationCount(), 1);
  // The checker recomputes each observation from both sensors at their links.
  for (const auto& p : TreeChecker(problem).check(*result.tree)) ADD_FAILURE() << p;
}

}  // namespace
}  // namespace pto::core
