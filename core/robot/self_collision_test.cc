#include "pto/core/robot/self_collision.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "pto/core/testing/test_scenes.h"

namespace pto::core {
namespace {

constexpr double kPi = 3.14159265358979323846;

KinematicChain panda() { return KinematicChain::fromUrdf(testing::pandaUrdf(), "robot.urdf"); }

bool checked(const SelfCollision& sc, int a, int b) {
  const auto& pairs = sc.checkedPairs();
  return std::find(pairs.begin(), pairs.end(), std::make_pair(std::min(a, b), std::max(a, b))) !=
         pairs.end();
}

struct Fixture {
  KinematicChain chain = panda();
  SelfCollision sc{chain};
  std::vector<Eigen::Isometry3d> poses = std::vector<Eigen::Isometry3d>(chain.linkCount());

  bool collides(const std::vector<double>& q) {
    chain.forward(Eigen::Isometry3d::Identity(), q.data(), poses.data());
    return sc.collides(poses.data());
  }
  double distance(const std::vector<double>& q) {
    chain.forward(Eigen::Isometry3d::Identity(), q.data(), poses.data());
    return sc.distance(poses.data());
  }
};

TEST(SelfCollision, ExcludesAdjacentAndRigidlyAttachedPairs) {
  Fixture f;
  const KinematicChain& chain = f.chain;
  std::printf(
      "self-collision: %d bodies, %d checked body pairs, %d always-touching pairs left "
      "out, %zu checked link pairs\n",
      f.sc.bodyCount(), f.sc.checkedBodyPairCount(), f.sc.alwaysCollidingBodyPairCount(),
      f.sc.checkedPairs().size());
  // base_link + panda_link0 are one body, so are link7, link8, hand and camera.
  EXPECT_EQ(f.sc.bodyCount(), 8);
  EXPECT_FALSE(f.sc.checkedPairs().empty());
  for (const auto& [a, b] : f.sc.checkedPairs()) {
    EXPECT_LT(a, b);
    EXPECT_NE(chain.parentLink(b), a) << chain.linkName(a) << " - " << chain.linkName(b);
    EXPECT_FALSE(chain.collisionShapes(a).empty());
    EXPECT_FALSE(chain.collisionShapes(b).empty());
  }
  const auto link = [&](const char* name) { return chain.linkIndex(name); };
  EXPECT_FALSE(checked(f.sc, link("base_link"), link("panda_link0")));   // fixed
  EXPECT_FALSE(checked(f.sc, link("base_link"), link("panda_link1")));   // link0's child
  EXPECT_FALSE(checked(f.sc, link("panda_link7"), link("panda_hand")));  // fixed
  EXPECT_FALSE(checked(f.sc, link("panda_link6"), link("panda_hand")));  // link7 body's parent
  EXPECT_FALSE(checked(f.sc, link("panda_link3"), link("panda_link4")));
  // The hand can reach the base and the upper arm.
  EXPECT_TRUE(checked(f.sc, link("base_link"), link("panda_hand")));
  EXPECT_TRUE(checked(f.sc, link("panda_link2"), link("panda_hand")));
  EXPECT_TRUE(checked(f.sc, link("panda_link1"), link("camera_link")));
}

TEST(SelfCollision, CheckedPairsOfAChainEqualAConstructedOnes) {
  const auto chain = std::make_shared<const KinematicChain>(panda());
  const auto pairs = SelfCollision::checkedPairsOf(chain);
  EXPECT_EQ(pairs, SelfCollision(*chain).checkedPairs());
  EXPECT_FALSE(pairs.empty());
  EXPECT_EQ(SelfCollision::checkedPairsOf(chain), pairs);
  // Another chain object (of the same robot) gets its own, equal pairs.
  const auto other = std::make_shared<const KinematicChain>(panda());
  EXPECT_EQ(SelfCollision::checkedPairsOf(other), pairs);
}

TEST(SelfCollision, ReadyPoseIsFree) {
  Fixture f;
  const std::vector<double> ready = {0.0, -kPi / 4, 0.0, -3 * kPi / 4, 0.0, kPi / 2, kPi / 4};
  EXPECT_FALSE(f.collides(ready));
  EXPECT_GT(f.distance(ready), 0.01);
}

TEST(SelfCollision, ArmFoldedIntoTheBaseCollides) {
  Fixture f;
  // Shoulder tipped forward, elbow bent back, wrist bent: the hand goes into the base's top
  // (below 0.35 m).
  const std::vector<double> folded = {0.0, 1.3, 0.0, -2.5, 0.0, 3.5, 0.0};
  f.chain.forward(Eigen::Isometry3d::Identity(), folded.data(), f.poses.data());
  EXPECT_LT(f.poses[f.chain.linkIndex("panda_hand")].translation().z(), 0.35);
  EXPECT_TRUE(f.collides(folded));
  EXPECT_EQ(f.distance(folded), 0.0);
  // Elbow fully bent: the forearm and hand come down onto the upper arm.
  EXPECT_TRUE(f.collides({0.0, 1.0, 0.0, -3.0, 0.0, 0.5, 0.0}));
}

TEST(SelfCollision, DistanceIsALowerBound) {
  Fixture f;
  std::mt19937_64 rng(9);
  int free = 0;
  for (int i = 0; i < 300; ++i) {
    std::vector<double> q(7);
    for (int j = 0; j < 7; ++j) {
      q[j] =
          std::uniform_real_distribution<double>(f.chain.lowerLimit(j), f.chain.upperLimit(j))(rng);
    }
    const bool hit = f.collides(q);
    const double d = f.distance(q);
    if (hit) {
      EXPECT_EQ(d, 0.0);
    } else {
      ++free;
      EXPECT_GE(d, 0.0);
    }
  }
  EXPECT_GT(free, 0);
}

}  // namespace
}  // namespace pto::core
