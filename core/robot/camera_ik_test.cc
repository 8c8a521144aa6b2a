#include "pto/core/robot/camera_ik.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "pto/core/robot/self_collision.h"

#include "pto/core/testing/test_scenes.h"

namespace pto::core {
namespace {

constexpr double kPi = 3.14159265358979323846;

KinematicChain panda() { return KinematicChain::fromUrdf(testing::pandaUrdf(), "robot.urdf"); }

CameraIkOptions options() {
  CameraIkOptions o;
  o.base_bounds = Bounds2{-2.0, 2.0, -2.0, 2.0};
  return o;
}

// A random configuration (x, y, yaw, q) within the base bounds and joint limits.
std::vector<double> randomConfiguration(const KinematicChain& chain, const Bounds2& b,
                                        std::mt19937_64& rng) {
  auto uniform = [&](double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
  };
  std::vector<double> c = {uniform(b.x_min, b.x_max), uniform(b.y_min, b.y_max),
                           uniform(-kPi, kPi)};
  for (int j = 0; j < chain.dof(); ++j)
    c.push_back(uniform(chain.lowerLimit(j), chain.upperLimit(j)));
  return c;
}

// Measured with the default options: 196 of these 200 targets solved (98%), 0.24 ms and 97
// iterations per target on average (RelWithDebInfo). The 4 failures are targets 1.33-1.52 m high
// whose generating configuration held the camera upside down; with the camera upright they are
// out of reach (50000 iterations do not solve them either). The threshold leaves a margin.
constexpr double kMinSolvedRate = 0.95;

TEST(CameraIk, SolvesReachableTargets) {
  const KinematicChain chain = panda();
  const int camera = chain.linkIndex("camera_link");
  CameraIk ik(chain, camera, Eigen::Isometry3d::Identity(), options());
  const CameraIkOptions& o = ik.options();
  std::mt19937_64 targets(17), solver(18);
  const int n = 200;
  int solved = 0;
  long iterations = 0;
  double seconds = 0.0;
  for (int i = 0; i < n; ++i) {
    const std::vector<double> c = randomConfiguration(chain, o.base_bounds, targets);
    const Eigen::Isometry3d pose = ik.cameraPose(c.data());
    const Eigen::Vector3d p = pose.translation();
    const Eigen::Vector3d look_at = p + 1.5 * pose.linear().col(0);
    const auto start = std::chrono::steady_clock::now();
    const CameraIkResult r = ik.solve(p, look_at, solver);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    iterations += r.iterations;
    EXPECT_LE(r.iterations, o.max_iterations);
    if (r.status != CameraIkResult::Status::kSolved) continue;
    ++solved;
    ASSERT_EQ(static_cast<int>(r.configuration.size()), 3 + chain.dof());
    const Eigen::Isometry3d got = ik.cameraPose(r.configuration.data());
    const Eigen::Vector3d d = (look_at - p).normalized();
    EXPECT_LE((got.translation() - p).norm(), o.position_tolerance + 1e-12);
    EXPECT_LE(std::acos(std::min(1.0, got.linear().col(0).dot(d))), o.angle_tolerance + 1e-12);
    EXPECT_LE(std::abs(got.linear().col(1).z()), std::sin(o.level_tolerance) + 1e-12);
    EXPECT_GE(got.linear().col(2).z(), -std::sin(o.level_tolerance));
    EXPECT_NEAR(r.position_error, (got.translation() - p).norm(), 1e-9);
    EXPECT_GE(r.configuration[0], o.base_bounds.x_min);
    EXPECT_LE(r.configuration[0], o.base_bounds.x_max);
    EXPECT_GE(r.configuration[1], o.base_bounds.y_min);
    EXPECT_LE(r.configuration[1], o.base_bounds.y_max);
    EXPECT_GT(r.configuration[2], -kPi - 1e-12);
    EXPECT_LE(r.configuration[2], kPi + 1e-12);
    for (int j = 0; j < chain.dof(); ++j) {
      EXPECT_GE(r.configuration[3 + j], chain.lowerLimit(j));
      EXPECT_LE(r.configuration[3 + j], chain.upperLimit(j));
    }
  }
  const double rate = solved / static_cast<double>(n);
  std::printf("CameraIk: solved %d/%d (%.1f%%), mean %.3f ms and %.1f iterations per target\n",
              solved, n, 100.0 * rate, 1e3 * seconds / n, iterations / static_cast<double>(n));
  EXPECT_GE(rate, kMinSolvedRate);
}

TEST(CameraIk, UnreachableTargetFailsWithinTheBudget) {
  const KinematicChain chain = panda();
  CameraIk ik(chain, chain.linkIndex("camera_link"), Eigen::Isometry3d::Identity(), options());
  std::mt19937_64 rng(1);
  // The budget is counted in iterations (no wall-clock assertion in a unit test).
  const CameraIkResult r =
      ik.solve(Eigen::Vector3d(0.0, 0.0, 10.0), Eigen::Vector3d(1.0, 0.0, 10.0), rng);
  EXPECT_EQ(r.status, CameraIkResult::Status::kFailed);
  EXPECT_TRUE(r.configuration.empty());
  EXPECT_LE(r.iterations, ik.options().max_iterations);
  EXPECT_GT(r.restarts, 0);
}

TEST(CameraIk, BaseBoundsAndAcceptPredicateAreHonoured) {
  const KinematicChain chain = panda();
  CameraIkOptions o = options();
  o.base_bounds = Bounds2{0.0, 0.2, -0.1, 0.1};
  CameraIk ik(chain, chain.linkIndex("camera_link"), Eigen::Isometry3d::Identity(), o);
  std::mt19937_64 rng(2);
  // A camera 1 m ahead at 1.1 m, looking further ahead and down.
  const Eigen::Vector3d p(0.8, 0.0, 1.1), look_at(2.0, 0.5, 0.6);

  SelfCollision self(chain);
  std::vector<Eigen::Isometry3d> poses(chain.linkCount());
  int calls = 0;
  const CameraIk::Accept free = [&](const std::vector<double>& c) {
    ++calls;
    chain.forward(planarPose(c[0], c[1], c[2]), c.data() + 3, poses.data());
    return !self.collides(poses.data());
  };
  const CameraIkResult r = ik.solve(p, look_at, rng, free);
  ASSERT_EQ(r.status, CameraIkResult::Status::kSolved);
  EXPECT_GE(calls, 1);
  EXPECT_GE(r.configuration[0], 0.0);
  EXPECT_LE(r.configuration[0], 0.2);
  EXPECT_LE(std::abs(r.configuration[1]), 0.1);
  chain.forward(planarPose(r.configuration[0], r.configuration[1], r.configuration[2]),
                r.configuration.data() + 3, poses.data());
  EXPECT_FALSE(self.collides(poses.data()));

  const CameraIkResult none =
      ik.solve(p, look_at, rng, [](const std::vector<double>&) { return false; });
  EXPECT_EQ(none.status, CameraIkResult::Status::kFailed);
}

}  // namespace
}  // namespace pto::core
