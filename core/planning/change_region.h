#pragma once

#include <vector>

#include <Eigen/Core>

#include "pto/core/world/scene.h"

namespace pto::core {

/// Where a scene changed: the solids of a new scene version that differ from the version before
/// (each moved solid both where it was and where it is, added and removed ones once), as
/// horizontal bounding boxes. Answers, for a robot state, conservative questions that let
/// Planner::rebaseFrom keep what the change cannot reach: how near the change is (a lower
/// bound), and whether it may enter a sensor's view. Immutable; thread safe.
class ChangeRegion {
 public:
  /// `changed`: world solids (obstacles or objects' state solids or probes); `robot`: the
  /// scene's robot (its sensors); `body_reach`: how far, horizontally, any robot point can be
  /// from the reference point (RobotModel::footprintRadius).
  ChangeRegion(const std::vector<Solid>& changed, const Robot& robot, double body_reach);

  [[nodiscard]] bool empty() const { return boxes_.empty(); }
  /// A lower bound on the horizontal distance from (x, y) to any changed solid (0 inside one;
  /// infinity when nothing changed).
  [[nodiscard]] double distance(double x, double y) const;
  /// May a changed solid be inside the view of a sensor of the robot at (x, y, yaw)? Within a
  /// sensor's range (a camera's frustum corner, a range sensor's max_range) and, for a camera
  /// with a level mount on a base robot, within its horizontal field of view; an arm's camera
  /// (on a link) by range alone, from anywhere the arm reaches.
  [[nodiscard]] bool mayEnterView(double x, double y, double yaw) const;

 private:
  struct Box {
    Eigen::Vector2d lo;
    Eigen::Vector2d hi;
  };
  struct View {
    Eigen::Vector2d mount;  ///< in the robot frame (an arm: unknown, within body_reach)
    double mount_yaw = 0.0;
    double range = 0.0;         ///< farthest point of the view from the sensor
    double half_angle = -1.0;   ///< horizontal half field of view; < 0: any direction
  };
  [[nodiscard]] static bool boxInWedge(const Box& b, const Eigen::Vector2d& apex, double heading,
                                       double half_angle);

  std::vector<Box> boxes_;
  std::vector<View> views_;
  double body_reach_ = 0.0;
  bool arm_ = false;
};

}  // namespace pto::core
