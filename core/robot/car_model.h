#pragma once

#include "pto/core/robot/planar_body_model.h"

namespace pto::core {

/// A car (RobotKind kReedsShepp or kDubins): SE(2) states, motions along the shortest
/// Reeds-Shepp curve (forward and reverse; symmetric) or Dubins curve (forward only; not
/// symmetric) of Robot::turning_radius, whose length is the distance. Cost weights do not apply.
/// Body and camera as PlanarBodyModel.
class CarModel final : public PlanarBodyModel {
 public:
  explicit CarModel(const Robot& robot);

  [[nodiscard]] std::string name() const override { return reverses_ ? "reeds_shepp" : "dubins"; }
  [[nodiscard]] bool symmetric() const override { return reverses_; }
  /// The straight line between the end points: a car's curve is at least as long.
  [[nodiscard]] double proxyDistance(const State* a, const State* b) const override;
  /// The straight line, and the turning the curve must do (turning radius times the heading
  /// change), whichever is longer.
  [[nodiscard]] double lowerBound(const State* a, const State* b) const override;
  /// Along a curve of length L the reference point moves at most L and turns at most L / rho.
  [[nodiscard]] double sweepBound(const State* a, const State* b) const override;
  [[nodiscard]] double sweepBound(const State* a, const State* b, double length) const override;
  /// The curve, solved once (a per-motion object holding its OMPL Reeds-Shepp or Dubins path).
  [[nodiscard]] std::unique_ptr<MotionPath> motion(const State* from,
                                                   const State* to) const override;
  /// The unit 4-ball: small-time reachable sets scale like a ball-box of dimension 4 in SE(2)
  /// (the lateral direction is second order).
  [[nodiscard]] double unitBallVolume() const override { return M_PI * M_PI / 2.0; }
  [[nodiscard]] double connectionDimension() const override { return 4.0; }

 private:
  bool reverses_;
  double turning_radius_;
};

}  // namespace pto::core
