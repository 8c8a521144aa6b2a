#pragma once

#include <memory>

#include "pto/core/robot/kinematic_chain.h"
#include "pto/core/robot/robot_model.h"
#include "pto/core/world/scene.h"

namespace pto::core {

/// The model of the robot's kind: PlanarBodyModel (kDisk, kSE2), CarModel (kReedsShepp,
/// kDubins) or MobileManipulatorModel (kMobileManipulator, which needs `chain`: the arm parsed
/// from Arm::urdf; ignored for other kinds). `weights`: the metric's weights (cars take none).
/// The only place that switches on RobotKind to build a robot.
[[nodiscard]] std::shared_ptr<const RobotModel> makeRobotModel(
    const Robot& robot, const CostWeights& weights,
    std::shared_ptr<const KinematicChain> chain = nullptr);

}  // namespace pto::core
