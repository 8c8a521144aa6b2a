#include "pto/core/robot/arm_model.h"

#include "pto/core/base/check.h"

namespace pto::core {

ArmModel::ArmModel(std::shared_ptr<const KinematicChain> chain, const Robot& robot)
    : chain_(std::move(chain)) {
  PTO_DEMAND(chain_ != nullptr);
  // The robot's one sensor (an arm takes one): the camera, or the sensor listed in its place.
  const Sensor sensor = robotSensors(robot).front();
  mount_ = sensor.mount().isometry();
  camera_link_ = chain_->linkIndex(sensor.link);
  PTO_DEMAND(camera_link_ >= 0);  // the validator checked the name
  const int n = chain_->linkCount();
  link_poses_.assign(static_cast<std::size_t>(n), Eigen::Isometry3d::Identity());
  // The camera's rigid body: up from the camera link while the joint above is fixed, then every
  // link hanging below that root through fixed joints only (parents precede children).
  int root = camera_link_;
  while (chain_->parentLink(root) >= 0 &&
         chain_->jointTypeOfLink(root) == KinematicChain::JointType::kFixed) {
    root = chain_->parentLink(root);
  }
  camera_body_.assign(static_cast<std::size_t>(n), 0);
  camera_body_[root] = 1;
  for (int l = 0; l < n; ++l) {
    const int p = chain_->parentLink(l);
    if (p >= 0 && camera_body_[p] && chain_->jointTypeOfLink(l) == KinematicChain::JointType::kFixed) {
      camera_body_[l] = 1;
    }
  }
}

void ArmModel::place(const double* configuration) {
  chain_->forward(planarPose(configuration[0], configuration[1], configuration[2]),
                  configuration + 3, link_poses_.data());
}

std::vector<Solid> ArmModel::bodySolids(bool without_camera_body) const {
  std::vector<Solid> solids;
  for (int l = 0; l < chain_->linkCount(); ++l) {
    if (without_camera_body && camera_body_[l]) continue;
    for (const auto& cs : chain_->collisionShapes(l)) {
      Solid s;
      s.name = chain_->linkName(l);
      s.shape = cs.shape;
      const Eigen::Isometry3d pose = link_poses_[l] * cs.origin;
      s.pose.position = pose.translation();
      // Pose stores R = Rz(yaw) Ry(pitch) Rx(roll).
      const Eigen::Vector3d ypr = pose.rotation().eulerAngles(2, 1, 0);
      s.pose.yaw = ypr[0];
      s.pose.pitch = ypr[1];
      s.pose.roll = ypr[2];
      solids.push_back(std::move(s));
    }
  }
  return solids;
}

}  // namespace pto::core
