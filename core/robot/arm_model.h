#pragma once

#include <memory>
#include <vector>

#include <Eigen/Geometry>

#include "pto/core/robot/kinematic_chain.h"
#include "pto/core/robot/mobile_manipulator_model.h"
#include "pto/core/world/scene.h"

namespace pto::core {

/// A mobile manipulator placed at one configuration (x, y, yaw, q_1 .. q_n): the poses of its
/// links (its MobileManipulatorModel's forward kinematics), the camera's world pose, and its body
/// as world-placed solids, all answered by the model; this holds the link poses. Scratch for one
/// thread: every component that needs the arm's pose keeps its own (construction allocates,
/// place() does not).
class ArmModel {
 public:
  /// `chain` is the scene's arm; the camera is the robot's one sensor (robotSensors: `camera`
  /// or `sensors[0]`), its mount in its link's frame (`arm.camera_link` unless it names one).
  ArmModel(std::shared_ptr<const KinematicChain> chain, const Robot& robot);

  /// Forward kinematics for the configuration (3 + dof values).
  void place(const double* configuration);

  [[nodiscard]] const KinematicChain& chain() const { return *model_.chain(); }
  [[nodiscard]] const std::shared_ptr<const KinematicChain>& sharedChain() const {
    return model_.chain();
  }
  [[nodiscard]] const MobileManipulatorModel& model() const { return model_; }
  [[nodiscard]] const Eigen::Isometry3d& linkPose(int link) const { return link_poses_[link]; }
  [[nodiscard]] const Eigen::Isometry3d* linkPoses() const { return link_poses_.data(); }
  [[nodiscard]] int cameraLink() const { return model_.cameraLink(); }
  [[nodiscard]] const Eigen::Isometry3d& mount() const { return model_.cameraMount(); }
  /// The camera frame in the world at the last place(): optical axis +x, image up +z.
  [[nodiscard]] Eigen::Isometry3d cameraPose() const { return model_.cameraPose(linkPoses()); }
  /// RobotModel::bodySolids at the last place().
  [[nodiscard]] std::vector<Solid> bodySolids(bool without_camera_body) const {
    return model_.bodySolids(linkPoses(), without_camera_body);
  }
  /// True when `link` is rigidly attached (through fixed joints only) to the camera's link.
  [[nodiscard]] bool inCameraBody(int link) const { return model_.inCameraBody(link); }

 private:
  MobileManipulatorModel model_;
  std::vector<Eigen::Isometry3d> link_poses_;
};

}  // namespace pto::core
