#pragma once

// FCL collision geometry of core's shapes. Internal to core's .cc files: FCL types never appear
// in core's public headers.

#include <memory>
#include <vector>

#include <fcl/geometry/collision_geometry.h>

#include "pto/core/robot/kinematic_chain.h"
#include "pto/core/world/scene.h"

namespace pto::core {

/// The FCL primitive of a shape (box: full extents; cylinder along its z axis; sphere), centred
/// on the origin of the shape's frame.
[[nodiscard]] std::shared_ptr<fcl::CollisionGeometryd> makeFclGeometry(const Shape& shape);

/// The FCL prism of a planar robot's footprint (a cylinder or a box, `height` tall), centred on
/// the origin of its own frame.
[[nodiscard]] std::shared_ptr<fcl::CollisionGeometryd> makeFootprintGeometry(const Footprint& f);
/// Where that prism is when the robot's reference point is at (x, y), turned by yaw (it stands
/// on the floor, z from 0 to `height`).
[[nodiscard]] Eigen::Isometry3d footprintPose(const Footprint& f, double x, double y, double yaw);
/// Radius of the smallest sphere about the prism's centre that holds it.
[[nodiscard]] double footprintBoundingRadius(const Footprint& f);

/// One collision primitive of a robot's body.
struct RobotPrimitive {
  std::shared_ptr<fcl::CollisionGeometryd> geometry;
  int link = -1;  ///< the arm link it rides on; -1: the footprint prism (placed by footprintPose)
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  ///< in the link's frame
  double radius = 0.0;  ///< bounding sphere about its origin
};
/// The robot's body: every collision shape of every link of `chain` (a mobile manipulator), or
/// else the footprint prism.
[[nodiscard]] std::vector<RobotPrimitive> robotPrimitives(const Footprint& footprint,
                                                          const KinematicChain* chain);

}  // namespace pto::core
