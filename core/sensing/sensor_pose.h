#pragma once

// Where a robot's sensors are in the world: the one rule from a robot configuration and a sensor
// mount to the sensor's pose, shared by the observation models, the sampler and the pictures'
// oracles. (For a mobile manipulator the sensor rides on a link: ArmModel places the link, and
// the pose is that link's pose times the mount, ArmModel::cameraPose.)

#include <vector>

#include <Eigen/Geometry>

#include "pto/core/world/scene.h"

namespace pto::core {

/// The world pose of a sensor mounted at `mount` (sensor frame in the robot frame) on a base
/// robot at (x, y, yaw): planarPose(x, y, yaw) * mount. A disk robot passes yaw 0.
[[nodiscard]] Eigen::Isometry3d sensorPose(double x, double y, double yaw,
                                           const Eigen::Isometry3d& mount);

/// The world poses of every sensor in `sensors` (robotSensors order) for a base robot pose.
[[nodiscard]] std::vector<Eigen::Isometry3d> sensorPoses(const std::vector<Sensor>& sensors,
                                                         double x, double y, double yaw);

}  // namespace pto::core
