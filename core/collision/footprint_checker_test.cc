// The footprint checker: its closed-form distances against FCL's on random poses (exact for
// upright solids, a lower bound for tilted ones), and its masks against FCL's on random
// configurations and motions (never free where FCL collides, equal almost always). The shipped
// scenes' counts of issue 13 run in tests/sphere_agreement_test.cc.

#include "pto/core/collision/footprint_checker.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include "pto/core/collision/fcl_geometry.h"
#include "pto/core/planning/problem.h"
#include "pto/core/testing/checker_agreement.h"
#include "pto/core/testing/test_scenes.h"

namespace pto::core {
namespace {

/// FCL's distance (0 when colliding) between the footprint at (x, y, yaw) and `solid`.
double fclDistance(const Footprint& f, double x, double y, double yaw, const Solid& solid) {
  fcl::CollisionObjectd robot(makeFootprintGeometry(f), footprintPose(f, x, y, yaw));
  fcl::CollisionObjectd other(makeFclGeometry(solid.shape), solid.pose.isometry());
  fcl::CollisionRequestd creq;
  fcl::CollisionResultd cres;
  if (fcl::collide(&robot, &other, creq, cres) > 0) return 0.0;
  fcl::DistanceRequestd dreq;
  dreq.gjk_solver_type = fcl::GST_INDEP;
  fcl::DistanceResultd dres;
  return fcl::distance(&robot, &other, dreq, dres);
}

/// Random solids near the origin: upright boxes (turned), upright cylinders, spheres, at heights
/// from below the floor to above the robot, and (`tilted`) boxes and cylinders with roll/pitch.
Solid randomSolid(std::mt19937_64& rng, bool tilted) {
  std::uniform_real_distribution<double> pos(-1.5, 1.5), size(0.05, 1.0), z(-0.3, 1.0),
      angle(-3.14, 3.14);
  std::uniform_int_distribution<int> kind(0, 2);
  Solid s;
  switch (kind(rng)) {
    case 0:
      s = testing::box(pos(rng), pos(rng), z(rng), size(rng), size(rng), size(rng), angle(rng));
      break;
    case 1:
      s = testing::cylinder(pos(rng), pos(rng), z(rng), 0.5 * size(rng), size(rng));
      break;
    default:
      s = testing::sphere(pos(rng), pos(rng), z(rng), 0.5 * size(rng));
      break;
  }
  if (tilted && s.shape.type != ShapeType::kSphere) {
    s.pose.roll = angle(rng);
    s.pose.pitch = angle(rng);
  }
  return s;
}

Scene sceneWith(const Footprint& f, const Solid& solid) {
  Scene scene = testing::emptyScene(RobotKind::kSE2);
  scene.robot.footprint = f;
  scene.obstacles = {solid};
  return scene;
}

std::vector<Footprint> footprints() {
  Footprint disk;
  disk.type = FootprintType::kDisk;
  disk.radius = 0.25;
  disk.offset = Eigen::Vector2d(0.1, -0.05);
  disk.height = 0.5;
  Footprint box;
  box.type = FootprintType::kBox;
  box.size = Eigen::Vector2d(1.0, 0.5);
  box.offset = Eigen::Vector2d(0.3, 0.0);
  box.height = 0.6;
  return {disk, box};
}

TEST(FootprintChecker, DistancesAreFclsForUprightSolidsAndLowerBoundsForTiltedOnes) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> pos(-1.0, 1.0), yaw(-3.2, 3.2);
  for (const Footprint& f : footprints()) {
    for (const bool tilted : {false, true}) {
      double worst = 0.0;
      int touching = 0, near = 0;
      for (int i = 0; i < 3000; ++i) {
        const Solid solid = randomSolid(rng, tilted);
        const Scene scene = sceneWith(f, solid);
        const auto problem = Problem::create(scene);
        FootprintChecker checker(problem->scene(), problem->hypotheses());
        const double x = pos(rng), y = pos(rng), t = yaw(rng);
        const double mine = checker.distance(x, y, t, 0);
        const double fcl = fclDistance(f, x, y, t, solid);
        // FCL's GJK distance may exceed the true one by up to 1e-4 m; a lower bound never
        // exceeds it.
        ASSERT_LE(mine, fcl + 1e-4) << "solid " << i << (tilted ? " (tilted)" : "");
        if (fcl == 0.0) {
          ++touching;
          EXPECT_EQ(mine, 0.0) << "solid " << i;
        }
        if (fcl > 0.0 && fcl < 0.3) ++near;
        if (!tilted) worst = std::max(worst, std::fabs(mine - fcl));
      }
      std::printf("%s footprint, %s: %d touching, %d within 0.3 m, worst |mine - FCL| %.2g m\n",
                  f.type == FootprintType::kBox ? "box" : "disk", tilted ? "tilted" : "upright",
                  touching, near, worst);
      EXPECT_GT(touching, 100);  // both branches are exercised
      EXPECT_GT(near, 100);
      if (!tilted) {
        EXPECT_LT(worst, 1e-4);  // exact up to FCL's own error
      }
    }
  }
}

TEST(FootprintChecker, IsNeverFreeWhereFclCollidesAndAgreesAlmostAlways) {
  // An SE(2) and a Reeds-Shepp box, and the scene's own disk.
  for (const int variant : {0, 1, 2}) {
    Scene scene = testing::twoDoorScene();
    if (variant < 2) {
      scene.robot.kind = variant == 0 ? RobotKind::kSE2 : RobotKind::kReedsShepp;
      scene.robot.footprint = footprints()[1];
      scene.robot.footprint.size = Eigen::Vector2d(0.6, 0.3);
    }
    const auto problem = Problem::create(scene);
    FootprintChecker checker(problem->scene(), problem->hypotheses());
    const auto a = testing::compareWithExact(*problem, checker, 3000, 150, 1.0, 0.002, 17);
    std::printf("two doors, variant %d: %s\n", variant, a.summary().c_str());
    EXPECT_EQ(a.violations, 0);
    EXPECT_EQ(a.motion_violations, 0);
    EXPECT_GE(a.equalShare(), 0.99);
    EXPECT_LE(a.tightness(), 0.01);
    EXPECT_GT(a.motions_free, 0);
  }
}

TEST(FootprintChecker, KeepsTheSafetyMargin) {
  // A wall 0.5 m from the robot's side: free with margin 0.4, not with 0.6.
  Footprint f = footprints()[1];
  const Solid wall = testing::box(0.3, 0.75 + 0.25, 0.5, 4.0, 0.5, 1.0);
  for (const double margin : {0.4, 0.6}) {
    Scene scene = sceneWith(f, wall);
    scene.planner.safety_margin = margin;
    const auto problem = Problem::create(scene);
    const ConfigurationSpace space(scene.robot, scene.planner.cost, nullptr);
    FootprintChecker checker(problem->scene(), problem->hypotheses());
    auto* s = space.allocState();
    space.setPose2(0.0, 0.0, 0.0, s);
    EXPECT_EQ(checker.stateMask(space, s).empty(), margin > 0.5) << margin;
    space.freeState(s);
  }
}

}  // namespace
}  // namespace pto::core
