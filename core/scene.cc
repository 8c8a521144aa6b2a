#include "pto/core/scene.h"

#include <cmath>

#include "pto/core/kinematic_chain.h"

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

int configurationDimension(RobotKind kind) { return kind == RobotKind::kDisk ? 2 : 3; }

int configurationDimension(const Robot& robot) {
  if (robot.kind != RobotKind::kMobileManipulator) return configurationDimension(robot.kind);
  return 3 + KinematicChain::fromUrdf(robot.arm.urdf, "robot.arm.urdf").dof();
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
