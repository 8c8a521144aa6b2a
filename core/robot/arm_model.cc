#include "pto/core/robot/arm_model.h"

namespace pto::core {

ArmModel::ArmModel(std::shared_ptr<const KinematicChain> chain, const Robot& robot)
    : model_(robot, CostWeights{}, std::move(chain)),
      link_poses_(static_cast<std::size_t>(model_.linkCount()), Eigen::Isometry3d::Identity()) {}

void ArmModel::place(const double* configuration) {
  model_.linkPoses(configuration, link_poses_.data());
}

}  // namespace pto::core
