#include "pto/core/collision/fcl_geometry.h"

#include <cmath>

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>

namespace pto::core {

std::shared_ptr<fcl::CollisionGeometryd> makeFclGeometry(const Shape& shape) {
  switch (shape.type) {
    case ShapeType::kBox:
      return std::make_shared<fcl::Boxd>(shape.size.x(), shape.size.y(), shape.size.z());
    case ShapeType::kCylinder:
      return std::make_shared<fcl::Cylinderd>(shape.radius, shape.length);
    case ShapeType::kSphere:
      return std::make_shared<fcl::Sphered>(shape.radius);
  }
  return nullptr;
}

std::shared_ptr<fcl::CollisionGeometryd> makeFootprintGeometry(const Footprint& f) {
  if (f.type == FootprintType::kDisk) return std::make_shared<fcl::Cylinderd>(f.radius, f.height);
  return std::make_shared<fcl::Boxd>(f.size.x(), f.size.y(), f.height);
}

Eigen::Isometry3d footprintPose(const Footprint& f, double x, double y, double yaw) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  const double c = std::cos(yaw), s = std::sin(yaw);
  t.translation() = Eigen::Vector3d(x + c * f.offset.x() - s * f.offset.y(),
                                    y + s * f.offset.x() + c * f.offset.y(), 0.5 * f.height);
  t.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return t;
}

std::vector<RobotPrimitive> robotPrimitives(const Footprint& footprint,
                                            const KinematicChain* chain) {
  std::vector<RobotPrimitive> out;
  if (chain == nullptr) {
    out.push_back({makeFootprintGeometry(footprint), -1, Eigen::Isometry3d::Identity(),
                   footprintBoundingRadius(footprint)});
    return out;
  }
  for (int l = 0; l < chain->linkCount(); ++l) {
    for (const auto& cs : chain->collisionShapes(l)) {
      out.push_back({makeFclGeometry(cs.shape), l, cs.origin, boundingRadius(cs.shape)});
    }
  }
  return out;
}

double footprintBoundingRadius(const Footprint& f) {
  const double half_h = 0.5 * f.height;
  if (f.type == FootprintType::kDisk) return std::hypot(f.radius, half_h);
  return std::hypot(0.5 * f.size.norm(), half_h);
}

}  // namespace pto::core
