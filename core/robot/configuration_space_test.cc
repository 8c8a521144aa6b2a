#include "pto/core/robot/configuration_space.h"

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace pto::core {
namespace {

const RobotKind kKinds[] = {RobotKind::kDisk, RobotKind::kSE2, RobotKind::kReedsShepp,
                            RobotKind::kDubins};

std::string kindName(RobotKind k) {
  switch (k) {
    case RobotKind::kDisk:
      return "disk";
    case RobotKind::kSE2:
      return "se2";
    case RobotKind::kReedsShepp:
      return "reeds_shepp";
    case RobotKind::kDubins:
      return "dubins";
    case RobotKind::kMobileManipulator:
      return "mobile_manipulator";
  }
  return "?";
}

Robot makeRobot(RobotKind kind, FootprintType footprint) {
  Robot r;
  r.kind = kind;
  r.footprint.type = footprint;
  r.footprint.radius = 0.25;
  r.footprint.size = Eigen::Vector2d(0.6, 0.3);
  r.footprint.offset = Eigen::Vector2d(0.15, -0.05);
  r.turning_radius = 0.8;
  r.bounds = Bounds2{-3.0, 4.0, -2.0, 1.0};
  return r;
}

double wrapAngle(double a) { return std::remainder(a, 2.0 * M_PI); }

/// RAII for a few OMPL states.
struct States {
  const ConfigurationSpace& space;
  std::vector<ConfigurationSpace::State*> s;
  States(const ConfigurationSpace& sp, int n) : space(sp) {
    for (int i = 0; i < n; ++i) s.push_back(sp.allocState());
  }
  ~States() {
    for (auto* p : s) space.freeState(p);
  }
  ConfigurationSpace::State* operator[](int i) const { return s[i]; }
};

/// Points of the footprint whose displacement bounds that of every footprint point (or, for a
/// disk footprint, of the occupied set): the box's corners, or the disk's centre. The footprint's
/// displacement is affine in the point, so its maximum over a box is at a corner.
std::vector<Eigen::Vector2d> extremePoints(const Footprint& f) {
  if (f.type == FootprintType::kDisk) return {f.offset};
  std::vector<Eigen::Vector2d> out;
  for (int sx : {-1, 1}) {
    for (int sy : {-1, 1}) {
      out.push_back(f.offset + 0.5 * Eigen::Vector2d(sx * f.size.x(), sy * f.size.y()));
    }
  }
  return out;
}

Eigen::Vector2d worldPoint(const Eigen::Vector2d& p, double x, double y, double yaw) {
  return Eigen::Rotation2Dd(yaw) * p + Eigen::Vector2d(x, y);
}

TEST(ConfigurationSpace, DimensionSymmetryAndMeasure) {
  for (RobotKind kind : kKinds) {
    SCOPED_TRACE(kindName(kind));
    const ConfigurationSpace space(makeRobot(kind, FootprintType::kBox), CostWeights{});
    EXPECT_EQ(space.kind(), kind);
    EXPECT_EQ(space.dimension(), kind == RobotKind::kDisk ? 2 : 3);
    EXPECT_EQ(space.symmetric(), kind != RobotKind::kDubins);
    EXPECT_NEAR(space.measure(), kind == RobotKind::kDisk ? 21.0 : 21.0 * 2.0 * M_PI, 1e-12);
  }
}

TEST(ConfigurationSpace, FootprintRadius) {
  const Robot box = makeRobot(RobotKind::kSE2, FootprintType::kBox);
  const Robot disk = makeRobot(RobotKind::kSE2, FootprintType::kDisk);
  EXPECT_NEAR(ConfigurationSpace(box, {}).footprintRadius(),
              box.footprint.offset.norm() + 0.5 * box.footprint.size.norm(), 1e-12);
  EXPECT_NEAR(ConfigurationSpace(disk, {}).footprintRadius(),
              disk.footprint.offset.norm() + disk.footprint.radius, 1e-12);
  // Every corner lies within the footprint radius.
  const ConfigurationSpace space(box, {});
  for (const auto& c : extremePoints(box.footprint)) {
    EXPECT_LE(c.norm(), space.footprintRadius() + 1e-12);
  }
}

TEST(ConfigurationSpace, ConfigurationRoundTripAndYawWrap) {
  for (RobotKind kind : kKinds) {
    SCOPED_TRACE(kindName(kind));
    const ConfigurationSpace space(makeRobot(kind, FootprintType::kBox), CostWeights{});
    States st(space, 1);
    if (space.dimension() == 2) {
      space.fromConfiguration({1.5, -0.5}, st[0]);
      EXPECT_EQ(space.toConfiguration(st[0]), (Configuration{1.5, -0.5}));
      double x, y, yaw;
      space.pose2(st[0], x, y, yaw);
      EXPECT_EQ(yaw, 0.0);
    } else {
      space.fromConfiguration({1.5, -0.5, 0.25}, st[0]);
      const Configuration q = space.toConfiguration(st[0]);
      ASSERT_EQ(q.size(), 3U);
      EXPECT_DOUBLE_EQ(q[0], 1.5);
      EXPECT_DOUBLE_EQ(q[1], -0.5);
      EXPECT_NEAR(q[2], 0.25, 1e-15);
      // Yaw is normalised into [-pi, pi).
      for (double yaw : {3.0 * M_PI, M_PI, -M_PI, 7.0, -7.0, 100.0}) {
        space.setPose2(0.0, 0.0, yaw, st[0]);
        double x, y, out;
        space.pose2(st[0], x, y, out);
        EXPECT_GE(out, -M_PI);
        EXPECT_LT(out, M_PI);
        EXPECT_NEAR(std::cos(out), std::cos(yaw), 1e-9);
        EXPECT_NEAR(std::sin(out), std::sin(yaw), 1e-9);
      }
    }
  }
}

TEST(ConfigurationSpace, DistanceAndProxyOnRandomPairs) {
  std::mt19937_64 rng(3);
  for (RobotKind kind : kKinds) {
    SCOPED_TRACE(kindName(kind));
    const ConfigurationSpace space(makeRobot(kind, FootprintType::kBox), CostWeights{});
    States st(space, 2);
    for (int i = 0; i < 300; ++i) {
      space.sampleUniform(rng, st[0]);
      space.sampleUniform(rng, st[1]);
      const double ab = space.distance(st[0], st[1]);
      const double ba = space.distance(st[1], st[0]);
      EXPECT_GE(ab, 0.0);
      EXPECT_GE(ba, 0.0);
      EXPECT_NEAR(space.distance(st[0], st[0]), 0.0, 1e-9);
      if (space.symmetric()) {
        EXPECT_NEAR(ab, ba, 1e-9 * (1.0 + ab));
      }
      const double p_ab = space.proxyDistance(st[0], st[1]);
      const double p_ba = space.proxyDistance(st[1], st[0]);
      EXPECT_NEAR(p_ab, p_ba, 1e-12);
      EXPECT_GE(p_ab, 0.0);
      EXPECT_LE(p_ab, ab + 1e-9);
      EXPECT_LE(p_ab, ba + 1e-9);
      // Cars: the curve is never shorter than the straight line between the positions.
      double ax, ay, ayaw, bx, by, byaw;
      space.pose2(st[0], ax, ay, ayaw);
      space.pose2(st[1], bx, by, byaw);
      EXPECT_GE(ab + 1e-9, std::hypot(ax - bx, ay - by));
      // lowerBound (straight line and heading change for cars) never exceeds the distance.
      EXPECT_LE(space.lowerBound(st[0], st[1]), ab + 1e-9);
      EXPECT_LE(space.lowerBound(st[1], st[0]), ba + 1e-9);
      // Motion::length is the distance.
      ConfigurationSpace::Motion motion(space, st[0], st[1]);
      EXPECT_NEAR(motion.length(), ab, 1e-9 * (1.0 + ab));
    }
  }
}

TEST(ConfigurationSpace, DubinsIsAsymmetric) {
  const ConfigurationSpace space(makeRobot(RobotKind::kDubins, FootprintType::kBox), CostWeights{});
  States st(space, 2);
  // b is 1 m straight behind a: b -> a drives straight ahead, a -> b must turn round.
  space.setPose2(0.0, 0.0, 0.0, st[0]);
  space.setPose2(-1.0, 0.0, 0.0, st[1]);
  const double ab = space.distance(st[0], st[1]);
  const double ba = space.distance(st[1], st[0]);
  EXPECT_NEAR(ba, 1.0, 1e-9);
  EXPECT_GT(ab, 1.0 + 2.0 * 0.8);  // at least a half turn of radius 0.8 plus a bit
  EXPECT_LE(space.proxyDistance(st[0], st[1]), ba + 1e-9);

  // Reeds-Shepp reverses instead: 1 m either way.
  const ConfigurationSpace rs(makeRobot(RobotKind::kReedsShepp, FootprintType::kBox), {});
  States r(rs, 2);
  rs.setPose2(0.0, 0.0, 0.0, r[0]);
  rs.setPose2(-1.0, 0.0, 0.0, r[1]);
  EXPECT_NEAR(rs.distance(r[0], r[1]), 1.0, 1e-9);
  EXPECT_NEAR(rs.distance(r[1], r[0]), 1.0, 1e-9);
}

TEST(ConfigurationSpace, WeightsChangeDistanceAsDocumented) {
  // Disk: sqrt(wx dx^2 + wy dy^2).
  {
    CostWeights w;
    w.dimension_weights = {4.0, 0.25};
    const ConfigurationSpace space(makeRobot(RobotKind::kDisk, FootprintType::kDisk), w);
    const ConfigurationSpace plain(makeRobot(RobotKind::kDisk, FootprintType::kDisk), {});
    States st(space, 2);
    space.fromConfiguration({0.0, 0.0}, st[0]);
    space.fromConfiguration({1.0, 0.0}, st[1]);
    EXPECT_NEAR(space.distance(st[0], st[1]), 2.0, 1e-12);
    EXPECT_NEAR(plain.distance(st[0], st[1]), 1.0, 1e-12);
    space.fromConfiguration({0.0, 2.0}, st[1]);
    EXPECT_NEAR(space.distance(st[0], st[1]), 1.0, 1e-12);
    space.fromConfiguration({1.0, 2.0}, st[1]);
    EXPECT_NEAR(space.distance(st[0], st[1]), std::sqrt(4.0 + 1.0), 1e-12);
    EXPECT_NEAR(plain.distance(st[0], st[1]), std::sqrt(5.0), 1e-12);
  }
  // SE(2): sqrt(wx dx^2 + wy dy^2) + wyaw |dyaw| (shorter way round); default yaw weight 0.5.
  {
    CostWeights w;
    w.dimension_weights = {1.0, 9.0, 2.0};
    const ConfigurationSpace space(makeRobot(RobotKind::kSE2, FootprintType::kBox), w);
    const ConfigurationSpace plain(makeRobot(RobotKind::kSE2, FootprintType::kBox), {});
    States st(space, 2);
    space.fromConfiguration({0.0, 0.0, 0.0}, st[0]);
    space.fromConfiguration({0.0, 0.0, 1.0}, st[1]);
    EXPECT_NEAR(space.distance(st[0], st[1]), 2.0, 1e-12);
    EXPECT_NEAR(plain.distance(st[0], st[1]), 0.5, 1e-12);
    space.fromConfiguration({0.0, 0.0, 3.0}, st[0]);
    space.fromConfiguration({0.0, 0.0, -3.0}, st[1]);
    EXPECT_NEAR(plain.distance(st[0], st[1]), 0.5 * (2.0 * M_PI - 6.0), 1e-12);
    space.fromConfiguration({0.0, 0.0, 0.5}, st[0]);
    space.fromConfiguration({1.0, 1.0, 0.5}, st[1]);
    EXPECT_NEAR(space.distance(st[0], st[1]), std::sqrt(10.0), 1e-12);
    EXPECT_NEAR(plain.distance(st[0], st[1]), std::sqrt(2.0), 1e-12);
    // A partial list keeps the defaults for the rest.
    CostWeights xy;
    xy.dimension_weights = {4.0};
    const ConfigurationSpace partial(makeRobot(RobotKind::kSE2, FootprintType::kBox), xy);
    space.fromConfiguration({1.0, 1.0, 0.0}, st[0]);
    space.fromConfiguration({0.0, 0.0, 1.0}, st[1]);
    EXPECT_NEAR(partial.distance(st[0], st[1]), std::sqrt(5.0) + 0.5, 1e-12);
  }
  // Cars take no weights: the curve length is unchanged.
  for (RobotKind kind : {RobotKind::kReedsShepp, RobotKind::kDubins}) {
    CostWeights w;
    w.dimension_weights = {5.0, 5.0, 5.0};
    const ConfigurationSpace weighted(makeRobot(kind, FootprintType::kBox), w);
    const ConfigurationSpace plain(makeRobot(kind, FootprintType::kBox), {});
    States st(plain, 2);
    plain.fromConfiguration({0.0, 0.0, 0.0}, st[0]);
    plain.fromConfiguration({2.0, 1.0, 1.0}, st[1]);
    EXPECT_DOUBLE_EQ(weighted.distance(st[0], st[1]), plain.distance(st[0], st[1]));
  }
}

TEST(ConfigurationSpace, MotionEndPoints) {
  std::mt19937_64 rng(11);
  for (RobotKind kind : kKinds) {
    SCOPED_TRACE(kindName(kind));
    const ConfigurationSpace space(makeRobot(kind, FootprintType::kBox), CostWeights{});
    States st(space, 3);
    for (int i = 0; i < 50; ++i) {
      space.sampleUniform(rng, st[0]);
      space.sampleUniform(rng, st[1]);
      ConfigurationSpace::Motion motion(space, st[0], st[1]);
      for (int end = 0; end < 2; ++end) {
        motion.at(static_cast<double>(end), st[2]);
        double x, y, yaw, ex, ey, eyaw;
        space.pose2(st[2], x, y, yaw);
        space.pose2(st[end], ex, ey, eyaw);
        EXPECT_NEAR(x, ex, 1e-6) << "t=" << end;
        EXPECT_NEAR(y, ey, 1e-6) << "t=" << end;
        EXPECT_NEAR(wrapAngle(yaw - eyaw), 0.0, 1e-6) << "t=" << end;
      }
    }
  }
}

TEST(ConfigurationSpace, SweepBoundBoundsFootprintDisplacement) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  constexpr int kSteps = 400;
  for (RobotKind kind : kKinds) {
    for (FootprintType fp : {FootprintType::kBox, FootprintType::kDisk}) {
      SCOPED_TRACE(kindName(kind) + (fp == FootprintType::kBox ? " box" : " disk"));
      const Robot robot = makeRobot(kind, fp);
      const ConfigurationSpace space(robot, CostWeights{});
      const auto points = extremePoints(robot.footprint);
      States st(space, 3);
      double tightest = 0.0;  // largest ratio displacement / bound seen: the bound is not vacuous
      for (int i = 0; i < 150; ++i) {
        // Short motions mostly (as the planner makes), some long ones.
        space.sampleUniform(rng, st[0]);
        double x0, y0, yaw0;
        space.pose2(st[0], x0, y0, yaw0);
        const double scale = i % 5 == 0 ? 3.0 : 0.6;
        space.setPose2(x0 + scale * unit(rng), y0 + scale * unit(rng), yaw0 + M_PI * unit(rng),
                       st[1]);
        const double bound = space.sweepBound(st[0], st[1]);
        EXPECT_GE(bound, 0.0);
        ConfigurationSpace::Motion motion(space, st[0], st[1]);
        double worst = 0.0;
        for (int k = 0; k <= kSteps; ++k) {
          motion.at(static_cast<double>(k) / kSteps, st[2]);
          double x, y, yaw;
          space.pose2(st[2], x, y, yaw);
          for (const auto& p : points) {
            const double d = (worldPoint(p, x, y, yaw) - worldPoint(p, x0, y0, yaw0)).norm();
            worst = std::max(worst, d);
          }
        }
        EXPECT_LE(worst, bound + 1e-9) << "motion " << i;
        if (bound > 0.0) tightest = std::max(tightest, worst / bound);
      }
      EXPECT_GT(tightest, 0.3);
    }
  }
}

TEST(ConfigurationSpace, SweepBoundOfPureRotation) {
  // SE(2) turning in place: the box's corners move, a centred disk does not.
  Robot box = makeRobot(RobotKind::kSE2, FootprintType::kBox);
  box.footprint.offset = Eigen::Vector2d::Zero();
  const ConfigurationSpace bs(box, {});
  States st(bs, 2);
  bs.setPose2(0.0, 0.0, 0.0, st[0]);
  bs.setPose2(0.0, 0.0, 1.0, st[1]);
  EXPECT_NEAR(bs.sweepBound(st[0], st[1]), 0.5 * box.footprint.size.norm(), 1e-12);
  Robot disk = makeRobot(RobotKind::kSE2, FootprintType::kDisk);
  disk.footprint.offset = Eigen::Vector2d::Zero();
  const ConfigurationSpace ds(disk, {});
  EXPECT_NEAR(ds.sweepBound(st[0], st[1]), 0.0, 1e-12);
  // The shorter way round: from 3 to -3 rad is 2 pi - 6.
  bs.setPose2(0.0, 0.0, 3.0, st[0]);
  bs.setPose2(0.0, 0.0, -3.0, st[1]);
  EXPECT_NEAR(bs.sweepBound(st[0], st[1]), 0.5 * box.footprint.size.norm() * (2 * M_PI - 6.0),
              1e-12);
}

TEST(ConfigurationSpace, SampleUniformInBoundsAndDeterministic) {
  for (RobotKind kind : kKinds) {
    SCOPED_TRACE(kindName(kind));
    const Robot robot = makeRobot(kind, FootprintType::kBox);
    const ConfigurationSpace space(robot, CostWeights{});
    States st(space, 1);
    std::mt19937_64 a(99), b(99), c(100);
    double min_x = 1e9, max_x = -1e9, min_yaw = 1e9, max_yaw = -1e9;
    int differ = 0;
    for (int i = 0; i < 2000; ++i) {
      space.sampleUniform(a, st[0]);
      const Configuration qa = space.toConfiguration(st[0]);
      EXPECT_TRUE(space.inBounds(st[0]));
      EXPECT_GE(qa[0], robot.bounds.x_min);
      EXPECT_LE(qa[0], robot.bounds.x_max);
      EXPECT_GE(qa[1], robot.bounds.y_min);
      EXPECT_LE(qa[1], robot.bounds.y_max);
      min_x = std::min(min_x, qa[0]);
      max_x = std::max(max_x, qa[0]);
      if (qa.size() == 3) {
        EXPECT_GE(qa[2], -M_PI);
        EXPECT_LT(qa[2], M_PI);
        min_yaw = std::min(min_yaw, qa[2]);
        max_yaw = std::max(max_yaw, qa[2]);
      }
      space.sampleUniform(b, st[0]);
      EXPECT_EQ(space.toConfiguration(st[0]), qa);
      space.sampleUniform(c, st[0]);
      differ += space.toConfiguration(st[0]) != qa;
    }
    EXPECT_GT(differ, 1990);
    // Samples cover the range (not stuck in a corner).
    EXPECT_LT(min_x, robot.bounds.x_min + 0.1);
    EXPECT_GT(max_x, robot.bounds.x_max - 0.1);
    if (space.dimension() == 3) {
      EXPECT_LT(min_yaw, -M_PI + 0.1);
      EXPECT_GT(max_yaw, M_PI - 0.1);
    }
    // Out of bounds is detected.
    space.setPose2(robot.bounds.x_max + 0.01, 0.0, 0.0, st[0]);
    EXPECT_FALSE(space.inBounds(st[0]));
    space.setPose2(0.0, robot.bounds.y_min - 0.01, 0.0, st[0]);
    EXPECT_FALSE(space.inBounds(st[0]));
  }
}

}  // namespace
}  // namespace pto::core
