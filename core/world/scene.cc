#include "pto/core/world/scene.h"

#include <cmath>

namespace pto::core {

Eigen::Isometry3d Pose::isometry() const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = position;
  t.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return t;
}

std::vector<Sensor> robotSensors(const Robot& robot) {
  std::vector<Sensor> sensors = robot.sensors;
  if (sensors.empty()) {
    Sensor camera;
    camera.name = "camera";
    camera.type = SensorType::kCamera;
    camera.camera = robot.camera;
    sensors.push_back(std::move(camera));
  }
  if (robot.kind == RobotKind::kMobileManipulator) {
    for (Sensor& sensor : sensors) {
      if (sensor.link.empty()) sensor.link = robot.arm.camera_link;
    }
  }
  return sensors;
}

int configurationDimension(RobotKind kind) { return kind == RobotKind::kDisk ? 2 : 3; }

Eigen::Isometry3d planarPose(double x, double y, double yaw) {
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  base.translation() = Eigen::Vector3d(x, y, 0.0);
  base.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return base;
}

double boundingRadius(const Shape& shape) {
  switch (shape.type) {
    case ShapeType::kBox:
      return 0.5 * shape.size.norm();
    case ShapeType::kCylinder:
      return std::hypot(shape.radius, 0.5 * shape.length);
    case ShapeType::kSphere:
      return shape.radius;
  }
  return 0.0;
}

Eigen::Vector3d halfExtents(const Shape& shape) {
  switch (shape.type) {
    case ShapeType::kBox:
      return 0.5 * shape.size;
    case ShapeType::kCylinder:
      return Eigen::Vector3d(shape.radius, shape.radius, 0.5 * shape.length);
    case ShapeType::kSphere:
      return Eigen::Vector3d::Constant(shape.radius);
  }
  return Eigen::Vector3d::Zero();
}

double angleDistance(double a, double b) {
  double d = std::fmod(std::fabs(a - b), 2.0 * M_PI);
  return d > M_PI ? 2.0 * M_PI - d : d;
}

}  // namespace pto::core
