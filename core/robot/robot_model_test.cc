// The per-kind robot models (robot_model.h) against the values the configuration space gave
// before the models existed (stored below), and against properties every model must have:
// symmetric distances where the model says so, the triangle inequality, proxy and lower bounds
// below the distance, motions from end to end, and sweep bounds that hold the displacement of
// body points sampled along the motion (footprint corners; an arm's link-shape corners).

#include "pto/core/robot/robot_model.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pto/core/robot/configuration_space.h"
#include "pto/core/robot/kinematic_chain.h"
#include "pto/core/robot/robot_model_factory.h"
#include "pto/core/testing/test_scenes.h"

namespace pto::core {
namespace {

constexpr RobotKind kAllKinds[] = {RobotKind::kDisk, RobotKind::kSE2, RobotKind::kReedsShepp,
                                   RobotKind::kDubins, RobotKind::kMobileManipulator};

/// A robot of each kind with an off-centre box footprint and non-default weights.
struct Fixture {
  Robot robot;
  CostWeights weights;
  std::shared_ptr<const KinematicChain> chain;
};

Fixture fixture(RobotKind kind) {
  Fixture f;
  f.robot.kind = kind;
  f.robot.footprint.type = FootprintType::kBox;
  f.robot.footprint.size = Eigen::Vector2d(0.6, 0.3);
  f.robot.footprint.offset = Eigen::Vector2d(0.15, -0.05);
  f.robot.turning_radius = 0.8;
  f.robot.bounds = Bounds2{-3.0, 4.0, -2.0, 1.0};
  f.weights.dimension_weights = {1.5, 0.75, 0.4};
  if (kind == RobotKind::kMobileManipulator) {
    f.robot.arm.urdf = testing::pandaUrdf();
    f.robot.arm.camera_link = "camera_link";
    f.chain = std::make_shared<const KinematicChain>(
        KinematicChain::fromUrdf(f.robot.arm.urdf, "robot.arm.urdf"));
  }
  return f;
}

/// What the space answers on seeded random pairs (seed 2024, 6 pairs): per pair distance both
/// ways, proxyDistance, lowerBound, sweepBound, the motion's length and every coordinate at
/// t = 0.3 and 0.7; then the measure and the footprint radius.
std::vector<double> answers(const ConfigurationSpace& space) {
  std::mt19937_64 rng(2024);
  std::vector<double> out;
  auto* a = space.allocState();
  auto* b = space.allocState();
  auto* c = space.allocState();
  std::vector<double> v(static_cast<std::size_t>(space.dimension()));
  for (int i = 0; i < 6; ++i) {
    space.sampleUniform(rng, a);
    space.sampleUniform(rng, b);
    out.push_back(space.distance(a, b));
    out.push_back(space.distance(b, a));
    out.push_back(space.proxyDistance(a, b));
    out.push_back(space.lowerBound(a, b));
    out.push_back(space.sweepBound(a, b));
    ConfigurationSpace::Motion motion(space, a, b);
    out.push_back(motion.length());
    for (double t : {0.3, 0.7}) {
      motion.at(t, c);
      space.values(c, v.data());
      out.insert(out.end(), v.begin(), v.end());
    }
  }
  out.push_back(space.measure());
  out.push_back(space.footprintRadius());
  space.freeState(a);
  space.freeState(b);
  space.freeState(c);
  return out;
}

// Printed by the disabled test below from the configuration space before the robot models
// (commit 5d5712d), one list per kind in kAllKinds' order.
const std::vector<std::vector<double>> kStored = {
#include "robot_model_test_values.inc"  // NOLINT(build/include): beside this file
};

TEST(RobotModel, DISABLED_PrintStoredValues) {
  for (RobotKind kind : kAllKinds) {
    const Fixture f = fixture(kind);
    const ConfigurationSpace space(f.robot, f.weights, f.chain);
    std::printf("{");
    for (double x : answers(space)) std::printf("%.17g, ", x);
    std::printf("},\n");
  }
}

TEST(RobotModel, SameAnswersAsBeforeTheModels) {
  ASSERT_EQ(kStored.size(), std::size(kAllKinds));
  for (std::size_t k = 0; k < kStored.size(); ++k) {
    SCOPED_TRACE("kind " + std::to_string(k));
    const Fixture f = fixture(kAllKinds[k]);
    const ConfigurationSpace space(f.robot, f.weights, f.chain);
    const std::vector<double> now = answers(space);
    ASSERT_EQ(now.size(), kStored[k].size());
    for (std::size_t i = 0; i < now.size(); ++i) {
      EXPECT_NEAR(now[i], kStored[k][i], 1e-9 * (1.0 + std::fabs(kStored[k][i]))) << "value " << i;
    }
  }
}

/// Body points whose displacement bounds the body's: the footprint box's corners at floor level
/// in the robot frame, or for an arm the corners of every link shape's bounding box (in the
/// link's frame), with their links.
struct BodyPoint {
  int link;
  Eigen::Vector3d p;
};

std::vector<BodyPoint> bodyPoints(const Fixture& f) {
  std::vector<BodyPoint> out;
  if (f.chain == nullptr) {
    for (int sx : {-1, 1}) {
      for (int sy : {-1, 1}) {
        const Eigen::Vector2d c = f.robot.footprint.offset +
                                  0.5 * Eigen::Vector2d(sx * f.robot.footprint.size.x(),
                                                        sy * f.robot.footprint.size.y());
        out.push_back({0, Eigen::Vector3d(c.x(), c.y(), 0.0)});
      }
    }
    return out;
  }
  for (int l = 0; l < f.chain->linkCount(); ++l) {
    for (const auto& cs : f.chain->collisionShapes(l)) {
      const Eigen::Vector3d h = halfExtents(cs.shape);
      for (int k = 0; k < 8; ++k) {
        const Eigen::Vector3d corner((k & 1) ? h.x() : -h.x(), (k & 2) ? h.y() : -h.y(),
                                     (k & 4) ? h.z() : -h.z());
        out.push_back({l, cs.origin * corner});
      }
    }
  }
  return out;
}

TEST(RobotModel, Properties) {
  constexpr int kPairs = 60;
  constexpr int kSteps = 100;
  for (RobotKind kind : kAllKinds) {
    const Fixture f = fixture(kind);
    const auto model = makeRobotModel(f.robot, f.weights, f.chain);
    SCOPED_TRACE(model->name());
    const ConfigurationSpace space(f.robot, f.weights, f.chain);
    EXPECT_EQ(model->dimension(), space.dimension());
    EXPECT_EQ(model->symmetric(), space.symmetric());
    const auto points = bodyPoints(f);
    std::vector<Eigen::Isometry3d> start_poses(static_cast<std::size_t>(model->linkCount()));
    std::vector<Eigen::Isometry3d> poses(start_poses.size());
    std::vector<double> v(static_cast<std::size_t>(model->dimension()));
    std::mt19937_64 rng(77);
    auto* a = model->allocState();
    auto* b = model->allocState();
    auto* c = model->allocState();
    auto* m = model->allocState();
    double tightest = 0.0;
    for (int i = 0; i < kPairs; ++i) {
      model->sampleUniform(rng, a);
      model->sampleUniform(rng, b);
      model->sampleUniform(rng, c);
      const double ab = model->distance(a, b);
      if (model->symmetric()) {
        EXPECT_NEAR(ab, model->distance(b, a), 1e-9 * (1.0 + ab));
      }
      EXPECT_LE(ab, model->distance(a, c) + model->distance(c, b) + 1e-9) << "triangle " << i;
      EXPECT_LE(model->proxyDistance(a, b), ab + 1e-12);
      EXPECT_LE(model->proxyDistance(a, b), model->distance(b, a) + 1e-12);
      EXPECT_LE(model->lowerBound(a, b), ab + 1e-9);
      // A short motion (as the planner makes): b moved towards a.
      const auto towards = model->motion(a, b);
      towards->at(0.1, m);
      const auto motion = model->motion(a, m);
      EXPECT_NEAR(motion->length(), model->distance(a, m), 1e-9);
      const double bound = model->sweepBound(a, m);
      EXPECT_NEAR(bound, model->sweepBound(a, m, motion->length()), 1e-12);
      model->values(a, v.data());
      model->linkPoses(v.data(), start_poses.data());
      double worst = 0.0;
      for (int k = 0; k <= kSteps; ++k) {
        motion->at(static_cast<double>(k) / kSteps, c);
        model->values(c, v.data());
        model->linkPoses(v.data(), poses.data());
        for (const auto& bp : points) {
          worst = std::max(worst, (poses[bp.link] * bp.p - start_poses[bp.link] * bp.p).norm());
        }
      }
      EXPECT_LE(worst, bound + 1e-9) << "motion " << i;
      if (bound > 0.0) tightest = std::max(tightest, worst / bound);
      motion->at(1.0, c);
      EXPECT_LE(model->distance(c, m), 1e-6);
    }
    EXPECT_GT(tightest, 0.1) << "the sweep bound is not vacuous";
    for (auto* s : {a, b, c, m}) model->freeState(s);
  }
}

TEST(RobotModel, CameraPoseIsTheMountOnTheCameraLink) {
  for (RobotKind kind : kAllKinds) {
    Fixture f = fixture(kind);
    f.robot.camera.mount.position = Eigen::Vector3d(0.1, 0.2, 0.4);
    f.robot.camera.mount.yaw = 0.3;
    const auto model = makeRobotModel(f.robot, f.weights, f.chain);
    SCOPED_TRACE(model->name());
    std::vector<Eigen::Isometry3d> poses(static_cast<std::size_t>(model->linkCount()));
    ASSERT_LE(model->dimension(), 16);
    std::array<double, 16> v{};
    v[0] = 1.0;
    v[1] = -0.5;
    if (model->dimension() > 2) v[2] = 0.7;
    model->linkPoses(v.data(), poses.data());
    const Eigen::Isometry3d expected =
        poses[model->cameraLink()] * f.robot.camera.mount.isometry();
    EXPECT_TRUE(model->cameraPose(poses.data()).isApprox(expected, 1e-12));
    if (f.chain == nullptr) {
      // A planar robot's camera rides on its base: planarPose(x, y, yaw) * mount.
      const double yaw = model->dimension() > 2 ? 0.7 : 0.0;
      EXPECT_TRUE(model->cameraPose(poses.data())
                      .isApprox(planarPose(1.0, -0.5, yaw) * f.robot.camera.mount.isometry(),
                                1e-12));
    }
  }
}

}  // namespace
}  // namespace pto::core
