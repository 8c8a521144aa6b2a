#include "pto/core/sensing/sensor_pose.h"

namespace pto::core {

Eigen::Isometry3d sensorPose(double x, double y, double yaw, const Eigen::Isometry3d& mount) {
  return planarPose(x, y, yaw) * mount;
}

std::vector<Eigen::Isometry3d> sensorPoses(const std::vector<Sensor>& sensors, double x, double y,
                                           double yaw) {
  std::vector<Eigen::Isometry3d> poses;
  poses.reserve(sensors.size());
  for (const Sensor& sensor : sensors) {
    poses.push_back(sensorPose(x, y, yaw, sensor.mount().isometry()));
  }
  return poses;
}

}  // namespace pto::core
