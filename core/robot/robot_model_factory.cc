#include "pto/core/robot/robot_model_factory.h"

#include "pto/core/base/check.h"
#include "pto/core/robot/car_model.h"
#include "pto/core/robot/mobile_manipulator_model.h"
#include "pto/core/robot/planar_body_model.h"

namespace pto::core {

std::shared_ptr<const RobotModel> makeRobotModel(const Robot& robot, const CostWeights& weights,
                                                 std::shared_ptr<const KinematicChain> chain) {
  switch (robot.kind) {
    case RobotKind::kDisk:
    case RobotKind::kSE2:
      return std::make_shared<PlanarBodyModel>(robot, weights);
    case RobotKind::kReedsShepp:
    case RobotKind::kDubins:
      return std::make_shared<CarModel>(robot);
    case RobotKind::kMobileManipulator:
      return std::make_shared<MobileManipulatorModel>(robot, weights, std::move(chain));
  }
  PTO_DEMAND(false);  // every kind is handled above
  return nullptr;
}

}  // namespace pto::core
