#pragma once

#include "pto/core/robot/robot_model.h"

namespace pto::core {

/// A rigid planar body (RobotKind kDisk or kSE2): R^2 with distance sqrt(wx dx^2 + wy dy^2), or
/// SE(2) with that plus wyaw |dyaw| (yaw the shorter way round); motions interpolate linearly
/// (yaw the shorter way). Its body is its footprint prism, one link at planarPose(x, y, yaw);
/// the camera rides on it. Weights: CostWeights::dimension_weights (x, y, yaw), default 1, 1,
/// 0.5. Also the base of CarModel, which shares its states (SE(2)) and body.
class PlanarBodyModel : public RobotModel {
 public:
  PlanarBodyModel(const Robot& robot, const CostWeights& weights);

  [[nodiscard]] std::string name() const override { return hasYaw() ? "se2" : "disk"; }
  void values(const State* s, double* out) const override;
  void setValues(const double* q, State* out) const override;
  void pose2(const State* s, double& x, double& y, double& yaw) const override;
  void setPose2(double x, double y, double yaw, State* out) const override;
  using RobotModel::sweepBound;
  [[nodiscard]] double sweepBound(const State* a, const State* b, double length) const override;
  [[nodiscard]] double unitBallVolume() const override;

 protected:
  /// For cars: SE(2) states in `space` (its bounds are set here).
  PlanarBodyModel(const Robot& robot, ompl::base::StateSpacePtr space);

 private:
  double wx_ = 1.0, wy_ = 1.0, wyaw_ = 0.5;
};

}  // namespace pto::core
