#pragma once

#include <memory>
#include <vector>

#include "pto/core/robot/kinematic_chain.h"
#include "pto/core/robot/robot_model.h"

namespace pto::core {

/// A mobile base with an arm (RobotKind kMobileManipulator): coordinates (x, y, yaw, q_1 .. q_n)
/// in one real vector bounded by the robot's bounds and the joint limits, distance
/// sqrt(wx dx^2 + wy dy^2) + wyaw |dyaw| + sum_j w_j |dq_j|, and motions linear in every
/// coordinate but yaw, which turns the shorter way. Its body is the arm's links (the chain's
/// root on the base pose planarPose(x, y, yaw)); each sensor rides on its link (Sensor::link,
/// default Arm::camera_link).
/// Weights: CostWeights::dimension_weights (x, y, yaw) and Arm::joint_weights (default 0.5).
class MobileManipulatorModel final : public RobotModel {
 public:
  /// `chain`: the arm parsed from Arm::urdf (required); Arm::camera_link must name one of its
  /// links (the scene validator checked both).
  MobileManipulatorModel(const Robot& robot, const CostWeights& weights,
                         std::shared_ptr<const KinematicChain> chain);

  [[nodiscard]] std::string name() const override { return "mobile_manipulator"; }
  void values(const State* s, double* out) const override;
  void setValues(const double* q, State* out) const override;
  void pose2(const State* s, double& x, double& y, double& yaw) const override;
  void setPose2(double x, double y, double yaw, State* out) const override;
  /// Every coordinate moves linearly (yaw the shorter way): a point moves at most the base's
  /// translation, plus its distance from the base origin times the turn, plus per joint its
  /// distance from that joint's axis times the joint's turn (KinematicChain::reachBeyond).
  using RobotModel::sweepBound;
  [[nodiscard]] double sweepBound(const State* a, const State* b, double length) const override;
  [[nodiscard]] bool inBounds(const State* s) const override;
  [[nodiscard]] double measure() const override;
  [[nodiscard]] double unitBallVolume() const override;
  [[nodiscard]] const std::shared_ptr<const KinematicChain>& chain() const override {
    return chain_;
  }
  [[nodiscard]] double jointWeight(int joint) const override { return joint_weights_[joint]; }
  [[nodiscard]] int linkCount() const override { return chain_->linkCount(); }
  [[nodiscard]] const std::vector<KinematicChain::CollisionShape>& linkShapes(
      int link) const override {
    return chain_->collisionShapes(link);
  }
  [[nodiscard]] const std::string& linkName(int link) const override {
    return chain_->linkName(link);
  }
  void linkPoses(const double* q, Eigen::Isometry3d* out) const override;

 protected:
  void sampleJoints(std::mt19937_64& rng, State* out) const override;

 private:
  /// Puts sensor `sensor` on chain link `link`, with the links rigidly attached to it.
  void setSensorBody(int sensor, int link);

  std::shared_ptr<const KinematicChain> chain_;
  double wx_, wy_, wyaw_;
  std::vector<double> joint_weights_;
  std::vector<double> joint_reach_;  // KinematicChain::reachBeyond per joint
};

}  // namespace pto::core
