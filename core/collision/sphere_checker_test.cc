// The sphere checker against FCL on the exact primitives (CollisionWorld): never free where FCL
// collides (configurations and motions, all hypotheses), tight, and the same masks almost always.
// The full counts of issue 13 (10^5 configurations, 10^4 motions on the shipped scenes) run in
// tests/sphere_agreement_test.cc; these are smaller and on core's own scenes.

#include "pto/core/collision/sphere_checker.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "pto/core/collision/collision_world.h"
#include "pto/core/planning/problem.h"
#include "pto/core/robot/arm_model.h"
#include "pto/core/testing/checker_agreement.h"
#include "pto/core/testing/test_scenes.h"

namespace pto::core {
namespace {

const std::vector<double> kForward = {0.0, -0.3, 0.0, -2.2, 0.0, 3.4708, -2.3562};

/// A tight 3 x 3 m room for the Panda on its base: a shelf board, a pole, a ball, a tilted box,
/// and a crate that may be present.
Scene clutteredArmScene() {
  Scene scene = testing::emptyScene(RobotKind::kSE2);
  scene.robot.kind = RobotKind::kMobileManipulator;
  scene.robot.arm.urdf = testing::pandaUrdf();
  scene.robot.arm.camera_link = "camera_link";
  scene.robot.camera.mount = Pose{};
  scene.robot.bounds = Bounds2{-1.2, 1.2, -1.2, 1.2};
  scene.obstacles = {testing::box(1.1, 0.0, 0.7, 0.5, 1.4, 0.04),
                     testing::cylinder(-0.9, 0.8, 0.75, 0.08, 1.5),
                     testing::sphere(0.0, -1.1, 0.9, 0.2),
                     testing::box(-1.0, -0.9, 0.5, 0.4, 0.3, 1.0, 0.6)};
  UncertainObject crate;
  crate.id = "crate";
  crate.states = {{"absent", {}}, {"present", {testing::box(0.2, 0.9, 0.45, 0.5, 0.4, 0.9, 0.3)}}};
  scene.objects.push_back(crate);
  Configuration q = {0.0, 0.0, 0.0};
  q.insert(q.end(), kForward.begin(), kForward.end());
  scene.start = q;
  scene.goals[0].configuration = q;
  return scene;
}

/// An SE(2) box robot among the two doors.
Scene boxRobotScene(RobotKind kind) {
  Scene scene = testing::twoDoorScene();
  scene.robot.kind = kind;
  scene.robot.footprint.type = FootprintType::kBox;
  scene.robot.footprint.size = Eigen::Vector2d(0.6, 0.3);
  scene.robot.footprint.offset = Eigen::Vector2d(0.15, 0.0);
  return scene;
}

testing::CheckerAgreement measure(const Scene& scene, int configurations, int motions,
                                   double max_coordinate_step, double oracle_step,
                                   SphereChecker::MotionStepping stepping =
                                       SphereChecker::MotionStepping::kPerLink) {
  const auto problem = Problem::create(scene);
  SphereChecker spheres(problem->scene(), problem->hypotheses(), problem->chain());
  spheres.setMotionStepping(stepping);
  const auto a = testing::compareWithExact(*problem, spheres, configurations, motions,
                                           max_coordinate_step, oracle_step, 11);
  std::printf("%s: %s\n", scene.id.c_str(), a.summary().c_str());
  return a;
}

void expectAgreement(const testing::CheckerAgreement& a) {
  EXPECT_EQ(a.violations, 0);
  EXPECT_EQ(a.motion_violations, 0);
  EXPECT_GE(a.equalShare(), 0.95);
  EXPECT_GT(a.motions_free, 0);  // the motion check was exercised on free motions too
}

TEST(SphereChecker, ArmAmongClutterIsNeverFreeWhereFclCollides) {
  Scene scene = clutteredArmScene();
  scene.id = "arm clutter";
  expectAgreement(measure(scene, 3000, 150, 0.25, 0.005));
}

TEST(SphereChecker, LongArmMotionsAreNeverFreeWhereFclCollidesWithEitherStepping) {
  // Roadmap-length motions (every coordinate up to 1.0 away; FCL every 1 cm of sweep), where the links' own displacement
  // bounds differ most from the whole robot's.
  Scene scene = clutteredArmScene();
  scene.id = "arm clutter, long motions, per link";
  const auto per_link = measure(scene, 0, 60, 1.0, 0.01);
  EXPECT_EQ(per_link.motion_violations, 0);
  EXPECT_GT(per_link.motions_free, 0);
  scene.id = "arm clutter, long motions, whole robot";
  const auto whole = measure(scene, 0, 60, 1.0, 0.01,
                             SphereChecker::MotionStepping::kWholeRobot);
  EXPECT_EQ(whole.motion_violations, 0);
  EXPECT_GT(whole.motions_free, 0);
}

TEST(SphereChecker, LinkAndPairRatesBoundHowFarSphereCentresMove) {
  // Each link's rate against the centres' real displacement between states 1/400 apart, each
  // checked pair's rate against the change of the distances between its links' centres.
  const auto problem = Problem::create(clutteredArmScene());
  const Scene& scene = problem->scene();
  const ConfigurationSpace space(scene.robot, scene.planner.cost, problem->chain());
  SphereChecker spheres(scene, problem->hypotheses(), problem->chain());
  ArmModel arm(problem->chain(), scene.robot);
  const SphereModel& model = spheres.model();
  std::mt19937_64 rng(5);
  auto* a = space.allocState();
  auto* b = space.allocState();
  auto* u = space.allocState();
  std::vector<double> rates, v(static_cast<std::size_t>(space.dimension()));
  std::vector<std::vector<Eigen::Vector3d>> before(model.linkCount());
  int tighter = 0;  // links whose rate is under half the whole robot's sweep
  int links = 0;
  constexpr int kSteps = 400;
  for (int m = 0; m < 40; ++m) {
    space.sampleUniform(rng, a);
    space.sampleUniform(rng, b);
    ConfigurationSpace::Motion motion(space, a, b);
    const double sweep = space.sweepBound(a, b, motion.length());
    spheres.linkRates(space, motion, sweep, rates);
    ASSERT_EQ(static_cast<int>(rates.size()), model.linkCount());
    for (int k = 0; k <= kSteps; ++k) {
      motion.at(static_cast<double>(k) / kSteps, u);
      space.values(u, v.data());
      arm.place(v.data());
      for (int l = 0; l < model.linkCount(); ++l) {
        const auto centres = model.linkSpheres(l);
        before[l].resize(centres.size());
        for (std::size_t i = 0; i < centres.size(); ++i) {
          const Eigen::Vector3d c = arm.linkPose(l) * centres[i].centre;
          if (k > 0) {
            EXPECT_LE((c - before[l][i]).norm(), rates[l] / kSteps + 1e-12)
                << "link " << l << ", motion " << m;
          }
          before[l][i] = c;
        }
      }
    }
    // Pair rates against the change of every centre-to-centre distance of the pair's links.
    const auto& pairs = spheres.selfPairs();
    ASSERT_EQ(spheres.pairRates().size(), pairs.size());
    std::vector<std::vector<double>> distances(pairs.size());
    for (int k = 0; m < 6 && k <= kSteps; k += 8) {  // six motions: many centre pairs
      motion.at(static_cast<double>(k) / kSteps, u);
      space.values(u, v.data());
      arm.place(v.data());
      for (std::size_t p = 0; p < pairs.size(); ++p) {
        std::size_t i = 0;
        for (const Sphere& x : model.linkSpheres(pairs[p].first)) {
          for (const Sphere& y : model.linkSpheres(pairs[p].second)) {
            const double d = (arm.linkPose(pairs[p].first) * x.centre -
                              arm.linkPose(pairs[p].second) * y.centre)
                                 .norm();
            if (k > 0) {
              EXPECT_LE(std::fabs(d - distances[p][i]), spheres.pairRates()[p] * 8 / kSteps + 1e-12)
                  << "pair " << p << ", motion " << m;
            }
            if (distances[p].size() <= i) distances[p].resize(i + 1);
            distances[p][i++] = d;
          }
        }
      }
    }
    for (int l = 0; l < model.linkCount(); ++l) {
      EXPECT_LE(rates[l], sweep);
      if (model.link(l).block_count == 0) continue;
      ++links;
      tighter += rates[l] < 0.5 * sweep;
    }
  }
  std::printf("link rates under half the sweep: %d of %d\n", tighter, links);
  EXPECT_GT(tighter, 0);
  space.freeState(a);
  space.freeState(b);
  space.freeState(u);
}

TEST(SphereChecker, PlanarRobotsAreNeverFreeWhereFclCollides) {
  for (RobotKind kind : {RobotKind::kSE2, RobotKind::kReedsShepp}) {
    Scene scene = boxRobotScene(kind);
    scene.id = kind == RobotKind::kSE2 ? "two doors, SE2 box" : "two doors, Reeds-Shepp box";
    expectAgreement(measure(scene, 5000, 300, 0.5, 0.002));
  }
  Scene disk = testing::twoDoorScene();
  disk.id = "two doors, disk";
  expectAgreement(measure(disk, 5000, 300, 0.5, 0.002));
}

TEST(SphereChecker, AMotionThroughAClosedDoorIsFreeOnlyWhereItIsOpen) {
  const auto problem = Problem::create(testing::twoDoorScene());
  const ConfigurationSpace space(problem->scene().robot, problem->scene().planner.cost);
  SphereChecker spheres(problem->scene(), problem->hypotheses());
  CollisionWorld exact(problem->scene(), problem->hypotheses());
  std::mt19937_64 rng(2);
  auto* a = space.allocState();
  auto* b = space.allocState();
  int crossing = 0;
  for (int i = 0; i < 2000; ++i) {
    space.sampleUniform(rng, a);
    space.sampleUniform(rng, b);
    const HypothesisSet ends = spheres.stateMask(space, a) & spheres.stateMask(space, b);
    if (ends.empty()) continue;
    ConfigurationSpace::Motion m(space, a, b);
    const HypothesisSet s = spheres.motionMask(space, m, space.sweepBound(a, b), ends, 0.02);
    const HypothesisSet e = exact.motionMask(space, m, space.sweepBound(a, b), ends, 0.02);
    EXPECT_TRUE(s.isSubsetOf(e));
    if (!s.empty() && s != ends) ++crossing;  // free in some hypotheses only: through a door
  }
  EXPECT_GT(crossing, 0);
  space.freeState(a);
  space.freeState(b);
}

TEST(SphereChecker, ClearancesAreTheGapsLessTheSafetyMargin) {
  // (States and motions keeping the margin: CollisionCheckers.SafetyMarginIsKeptByStatesAndMotions
  // in collision_world_test.cc, and tests/sphere_agreement_test.cc against FCL.)
  Scene scene = testing::wallAndDoorScene();
  const HypothesisSpace hyps(scene);
  const ConfigurationSpace space(scene.robot, scene.planner.cost);
  SphereChecker bare(scene, hyps);
  scene.planner.safety_margin = 0.02;
  SphereChecker kept(scene, hyps);
  auto* a = space.allocState();
  space.setPose2(-0.25, 0.0, 0.0, a);  // 5 cm from the wall, 0.525 m from the door
  const auto cb = bare.stateClearance(space, a);
  const auto ck = kept.stateClearance(space, a);
  EXPECT_NEAR(cb.static_distance - ck.static_distance, 0.02, 1e-5);
  ASSERT_EQ(ck.solids.size(), 1U);
  EXPECT_NEAR(cb.solids[0] - ck.solids[0], 0.02, 1e-5);
  EXPECT_GT(ck.static_distance, 0.0F);
  space.freeState(a);
}

TEST(SphereChecker, ArmStatesKeepTheSafetyMargin) {
  // The arm at its start in the cluttered room: free with no or a 1 cm margin, within every
  // margin wider than the room (5 m); a subset of EXACT's mask with the same margin each time.
  Scene scene = clutteredArmScene();
  const auto problem = Problem::create(scene);
  const ConfigurationSpace space(scene.robot, scene.planner.cost, problem->chain());
  auto* s = space.allocState();
  space.fromConfiguration(scene.start, s);
  for (const double margin : {0.0, 0.01, 5.0}) {
    scene.planner.safety_margin = margin;
    SphereChecker spheres(scene, problem->hypotheses(), problem->chain());
    CollisionWorld exact(scene, problem->hypotheses(), problem->chain());
    const HypothesisSet mask = spheres.stateMask(space, s);
    EXPECT_TRUE(mask.isSubsetOf(exact.stateMask(space, s))) << margin;
    EXPECT_EQ(mask.empty(), margin > 1.0) << margin;
  }
  space.freeState(s);
}

}  // namespace
}  // namespace pto::core
