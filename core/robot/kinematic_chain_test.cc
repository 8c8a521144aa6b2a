#include "pto/core/robot/kinematic_chain.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "pto/core/base/errors.h"
#include "pto/core/testing/test_scenes.h"

namespace pto::core {
namespace {

constexpr double kPi = 3.14159265358979323846;

KinematicChain panda() { return KinematicChain::fromUrdf(testing::pandaUrdf(), "robot.urdf"); }

std::vector<double> randomJoints(const KinematicChain& chain, std::mt19937_64& rng) {
  std::vector<double> q(chain.dof());
  for (int j = 0; j < chain.dof(); ++j) {
    q[j] = std::uniform_real_distribution<double>(chain.lowerLimit(j), chain.upperLimit(j))(rng);
  }
  return q;
}

// The field and a substring of the message of the InvalidInputError that parsing `xml` throws.
void expectRejected(const std::string& xml, const std::string& message_part) {
  try {
    (void)KinematicChain::fromUrdf(xml, "robot.urdf");
    ADD_FAILURE() << "accepted; expected an error containing '" << message_part << "'";
  } catch (const InvalidInputError& e) {
    EXPECT_EQ(e.field(), "robot.urdf");
    EXPECT_NE(std::string(e.what()).find(message_part), std::string::npos) << e.what();
  }
}

const char* const kTwoLinks = R"(<?xml version="1.0"?>
<robot name="r">
  <link name="a"><collision><geometry><box size="1 1 1"/></geometry></collision></link>
  <link name="b">GEOMETRY</link>
  <joint name="j" type="TYPE">
    <parent link="a"/><child link="b"/>
    <origin xyz="1 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>LIMIT
  </joint>
</robot>
)";

std::string twoLinks(const std::string& type, const std::string& limit,
                     const std::string& geometry = "") {
  std::string s = kTwoLinks;
  s.replace(s.find("TYPE"), 4, type);
  s.replace(s.find("LIMIT"), 5, limit);
  s.replace(s.find("GEOMETRY"), 8, geometry);
  return s;
}

TEST(KinematicChain, LoadsThePanda) {
  const KinematicChain chain = panda();
  EXPECT_EQ(chain.dof(), 7);
  EXPECT_EQ(chain.linkCount(), 12);  // base, link0..link8, hand, camera
  EXPECT_EQ(chain.linkName(0), "base_link");
  EXPECT_EQ(chain.linkIndex("no_such_link"), -1);
  ASSERT_GE(chain.linkIndex("camera_link"), 0);
  for (int l = 1; l < chain.linkCount(); ++l) EXPECT_LT(chain.parentLink(l), l);
  const std::vector<std::string> names = chain.jointNames();
  const double lower[7] = {-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973};
  const double upper[7] = {2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973};
  for (int j = 0; j < 7; ++j) {
    EXPECT_EQ(names[j], "panda_joint" + std::to_string(j + 1));
    EXPECT_DOUBLE_EQ(chain.lowerLimit(j), lower[j]);
    EXPECT_DOUBLE_EQ(chain.upperLimit(j), upper[j]);
    EXPECT_EQ(chain.jointType(j), KinematicChain::JointType::kRevolute);
  }
  // Capsules are several collision elements of one link.
  EXPECT_EQ(chain.collisionShapes(chain.linkIndex("panda_link2")).size(), 6U);
  EXPECT_EQ(chain.collisionShapes(chain.linkIndex("panda_link8")).size(), 0U);
  const auto& base = chain.collisionShapes(0);
  ASSERT_EQ(base.size(), 1U);
  EXPECT_EQ(base[0].shape.type, ShapeType::kBox);
  EXPECT_TRUE(base[0].shape.size.isApprox(Eigen::Vector3d(0.6, 0.5, 0.35)));
}

TEST(KinematicChain, ForwardKinematicsMatchesFrankasParameters) {
  const KinematicChain chain = panda();
  std::vector<Eigen::Isometry3d> poses(chain.linkCount());
  const int flange = chain.linkIndex("panda_link8");
  const int link0 = chain.linkIndex("panda_link0");
  const Eigen::Vector3d mount(0.1, 0.0, 0.35);  // panda_link0 on the base's top

  // Zero joints: the arm is straight up; flange x = a4 + a5 + a7, z = d1 + d3 + d5 - d_flange,
  // flange z axis down.
  const double a4 = 0.0825, a5 = -0.0825, a7 = 0.088;
  const double d1 = 0.333, d3 = 0.316, d5 = 0.384, df = 0.107;
  std::vector<double> q(7, 0.0);
  chain.forward(Eigen::Isometry3d::Identity(), q.data(), poses.data());
  EXPECT_TRUE(poses[link0].translation().isApprox(mount));
  const Eigen::Vector3d zero(a4 + a5 + a7, 0.0, d1 + d3 + d5 - df);
  EXPECT_NEAR((poses[flange].translation() - (mount + zero)).norm(), 0.0, 1e-9);
  EXPECT_NEAR((poses[flange].linear().col(2) - Eigen::Vector3d(0, 0, -1)).norm(), 0.0, 1e-9);

  // q1 = pi/2 turns it all about the vertical.
  q[0] = kPi / 2;
  chain.forward(Eigen::Isometry3d::Identity(), q.data(), poses.data());
  EXPECT_NEAR(
      (poses[flange].translation() - (mount + Eigen::Vector3d(0, zero.x(), zero.z()))).norm(), 0.0,
      1e-9);

  // q2 = pi/2 tips the arm forward about the shoulder (axis +y, at height d1).
  q[0] = 0.0;
  q[1] = kPi / 2;
  chain.forward(Eigen::Isometry3d::Identity(), q.data(), poses.data());
  const Eigen::Vector3d tipped(zero.z() - d1, 0.0, d1 - zero.x());
  EXPECT_NEAR((poses[flange].translation() - (mount + tipped)).norm(), 0.0, 1e-9);

  // The base pose is applied below the root.
  const Eigen::Isometry3d base(Eigen::Translation3d(1, 2, 0) *
                               Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()));
  std::vector<Eigen::Isometry3d> moved(chain.linkCount());
  chain.forward(base, q.data(), moved.data());
  for (int l = 0; l < chain.linkCount(); ++l) {
    EXPECT_TRUE(moved[l].isApprox(base * poses[l], 1e-12));
  }

  // The camera looks along the hand's approach axis and is level when the hand points forward.
  const int hand = chain.linkIndex("panda_hand");
  const int camera = chain.linkIndex("camera_link");
  EXPECT_NEAR((poses[camera].linear().col(0) - poses[hand].linear().col(2)).norm(), 0.0, 1e-9);
}

TEST(KinematicChain, JacobianMatchesNumericDifferences) {
  const KinematicChain chain = panda();
  std::mt19937_64 rng(3);
  const int hand = chain.linkIndex("panda_hand");
  const Eigen::Vector3d local(0.02, -0.01, 0.1);  // a point fixed on the hand
  std::vector<Eigen::Isometry3d> poses(chain.linkCount()), shifted(chain.linkCount());
  Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian(6, chain.dof());
  const double h = 1e-6;
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<double> q = randomJoints(chain, rng);
    chain.forward(Eigen::Isometry3d::Identity(), q.data(), poses.data());
    const Eigen::Vector3d point = poses[hand] * local;
    chain.jacobian(poses.data(), hand, point, jacobian);
    for (int j = 0; j < chain.dof(); ++j) {
      std::vector<double> qh = q;
      qh[j] += h;
      chain.forward(Eigen::Isometry3d::Identity(), qh.data(), shifted.data());
      const Eigen::Vector3d v = (shifted[hand] * local - point) / h;
      const Eigen::AngleAxisd turn(shifted[hand].linear() * poses[hand].linear().transpose());
      const Eigen::Vector3d w = turn.angle() * turn.axis() / h;
      EXPECT_NEAR((jacobian.col(j).head<3>() - v).norm(), 0.0, 1e-5) << "joint " << j;
      EXPECT_NEAR((jacobian.col(j).tail<3>() - w).norm(), 0.0, 1e-5) << "joint " << j;
    }
  }
  // Joints that do not move a link have zero columns: the base moves with none.
  chain.jacobian(poses.data(), 0, Eigen::Vector3d::Zero(), jacobian);
  EXPECT_EQ(jacobian.norm(), 0.0);
}

TEST(KinematicChain, MotionBoundsHold) {
  const KinematicChain chain = panda();
  std::mt19937_64 rng(5);
  std::vector<Eigen::Isometry3d> a(chain.linkCount()), b(chain.linkCount());
  for (int trial = 0; trial < 200; ++trial) {
    const std::vector<double> q = randomJoints(chain, rng);
    chain.forward(Eigen::Isometry3d::Identity(), q.data(), a.data());
    const int j = trial % chain.dof();
    std::vector<double> q2 = q;
    const double dq = 0.05;
    q2[j] += dq;
    chain.forward(Eigen::Isometry3d::Identity(), q2.data(), b.data());
    for (int l = 0; l < chain.linkCount(); ++l) {
      for (const auto& s : chain.collisionShapes(l)) {
        const double r = boundingRadius(s.shape);
        // Points of the shape: its centre and the ends of its bounding box's axes.
        for (int k = 0; k < 7; ++k) {
          Eigen::Vector3d p = Eigen::Vector3d::Zero();
          if (k > 0)
            p[(k - 1) / 2] = ((k % 2) != 0 ? 1.0 : -1.0) * halfExtents(s.shape)[(k - 1) / 2];
          const Eigen::Vector3d pa = a[l] * s.origin * p;
          const Eigen::Vector3d pb = b[l] * s.origin * p;
          EXPECT_LE(pa.norm(), chain.maxRadius() + 1e-9);
          EXPECT_LE((pb - pa).norm(), chain.reachBeyond(j) * dq + 1e-9);
        }
        EXPECT_LE((a[l] * s.origin).translation().norm() + r, chain.maxRadius() + 1e-9);
      }
    }
  }
  // The bounds are bounds, not wild over-estimates.
  EXPECT_LT(chain.maxRadius(), 2.0);
  EXPECT_GT(chain.reachBeyond(0), chain.reachBeyond(6));
}

TEST(KinematicChain, OriginDistanceBoundsHold) {
  const KinematicChain chain = panda();
  std::mt19937_64 rng(9);
  std::vector<Eigen::Isometry3d> poses(chain.linkCount());
  for (int trial = 0; trial < 200; ++trial) {
    const std::vector<double> q = randomJoints(chain, rng);
    chain.forward(Eigen::Isometry3d::Identity(), q.data(), poses.data());
    for (int l = 0; l < chain.linkCount(); ++l) {
      EXPECT_EQ(chain.originDistanceBound(l, l), 0.0);
      for (int a = chain.parentLink(l); a >= 0; a = chain.parentLink(a)) {
        EXPECT_LE((poses[l].translation() - poses[a].translation()).norm(),
                  chain.originDistanceBound(a, l) + 1e-9);
        EXPECT_LE(chain.originDistanceBound(a, l), chain.originDistanceBound(0, l));
      }
    }
  }
}

TEST(KinematicChain, SupportsPrismaticContinuousAndFixedJoints) {
  const auto prismatic = KinematicChain::fromUrdf(
      twoLinks("prismatic", R"(<limit lower="-0.5" upper="0.5" effort="1" velocity="1"/>)"), "u");
  ASSERT_EQ(prismatic.dof(), 1);
  EXPECT_DOUBLE_EQ(prismatic.reachBeyond(0), 1.0);
  std::vector<Eigen::Isometry3d> poses(2);
  const double q = 0.3;
  prismatic.forward(Eigen::Isometry3d::Identity(), &q, poses.data());
  EXPECT_TRUE(poses[1].translation().isApprox(Eigen::Vector3d(1, 0, 0.3)));
  // The origin offset (1 m) plus the prismatic travel (0.5 m).
  EXPECT_DOUBLE_EQ(prismatic.originDistanceBound(0, 1), 1.5);

  const auto continuous = KinematicChain::fromUrdf(twoLinks("continuous", ""), "u");
  ASSERT_EQ(continuous.dof(), 1);
  EXPECT_DOUBLE_EQ(continuous.lowerLimit(0), -kPi);
  EXPECT_DOUBLE_EQ(continuous.upperLimit(0), kPi);

  const auto fixed = KinematicChain::fromUrdf(
      twoLinks("fixed", "",
               R"(<collision><geometry><sphere radius="0.5"/></geometry></collision>)"),
      "u");
  EXPECT_EQ(fixed.dof(), 0);
  EXPECT_EQ(fixed.jointOfLink(1), -1);
  EXPECT_DOUBLE_EQ(fixed.maxRadius(), 1.5);
}

TEST(KinematicChain, SharedParsesEachDocumentOnceAndThrowsForABadOneEachTime) {
  const std::string urdf = testing::pandaUrdf();
  const auto a = KinematicChain::shared(urdf, "robot.arm.urdf");
  const auto b = KinematicChain::shared(urdf, "robot.arm.urdf");
  EXPECT_EQ(a.get(), b.get());  // the same parse
  EXPECT_EQ(a->linkNames(), panda().linkNames());
  // Another document (here: one more space) is another chain.
  const auto c = KinematicChain::shared(urdf + " ", "robot.arm.urdf");
  EXPECT_NE(c.get(), a.get());
  EXPECT_EQ(c->linkNames(), a->linkNames());
  // A bad document throws, naming the caller's field, every time (errors are not kept).
  const std::string bad = twoLinks("revolute", R"(<limit effort="1" velocity="1"/>)");
  for (const char* field : {"robot.arm.urdf", "scene.robot.arm.urdf"}) {
    try {
      (void)KinematicChain::shared(bad, field);
      ADD_FAILURE() << "accepted";
    } catch (const InvalidInputError& e) {
      EXPECT_EQ(e.field(), field);
    }
  }
  // Bounded: after kSharedDocuments other documents the first one is parsed again.
  for (std::size_t k = 0; k < KinematicChain::kSharedDocuments; ++k) {
    (void)KinematicChain::shared(twoLinks("continuous", "", std::string(k + 1, ' ')), "u");
  }
  EXPECT_NE(KinematicChain::shared(urdf, "robot.arm.urdf").get(), a.get());
  // A document longer than kMaxSharedDocumentBytes is not kept (a comment makes it long).
  const std::string longer =
      urdf + "<!--" + std::string(KinematicChain::kMaxSharedDocumentBytes, 'x') + "-->";
  EXPECT_NE(KinematicChain::shared(longer, "u").get(), KinematicChain::shared(longer, "u").get());
}

TEST(KinematicChain, RejectsBadUrdf) {
  expectRejected("<robot name='r'><link name='a'>", "malformed XML");
  expectRejected("<notarobot/>", "no <robot>");
  expectRejected(twoLinks("revolute", ""), "joint 'j'");
  expectRejected(twoLinks("revolute", ""), "<limit");
  expectRejected(twoLinks("prismatic", ""), "<limit");
  expectRejected(twoLinks("revolute", R"(<limit effort="1" velocity="1"/>)"), "<limit lower=");
  expectRejected(twoLinks("floating", ""), "floating joints are not supported");
  expectRejected(twoLinks("planar", ""), "planar joints are not supported");
  expectRejected(
      twoLinks(
          "fixed", "",
          R"(<collision><geometry><mesh filename="package://x/b.stl"/></geometry></collision>)"),
      "link 'b': mesh collision geometry is not supported");
  expectRejected(twoLinks("revolute", R"(<limit lower="1" upper="-1" effort="1" velocity="1"/>)"),
                 "lower <= upper");
  // A loop: b is also a's parent.
  std::string loop = twoLinks("fixed", "");
  loop.replace(
      loop.find("</robot>"), 8,
      R"(<joint name="k" type="fixed"><parent link="b"/><child link="a"/></joint></robot>)");
  expectRejected(loop, "loop");
  // A link with two parents.
  std::string two = twoLinks("fixed", "");
  two.replace(
      two.find("</robot>"), 8,
      R"(<link name="c"/><joint name="k" type="fixed"><parent link="c"/><child link="b"/></joint></robot>)");
  expectRejected(two, "kinematic loops are not supported");
  // Something urdfdom itself rejects: a joint to an unknown link.
  std::string unknown = twoLinks("fixed", "");
  unknown.replace(unknown.find("<child link=\"b\"/>"), 17, "<child link=\"zz\"/>");
  expectRejected(unknown, "invalid URDF");
}

}  // namespace
}  // namespace pto::core
