#pragma once

#include <memory>
#include <vector>

#include <Eigen/Geometry>

#include "pto/core/robot/kinematic_chain.h"
#include "pto/core/world/scene.h"

namespace pto::core {

/// A mobile manipulator placed at one configuration (x, y, yaw, q_1 .. q_n): the poses of its
/// links (forward kinematics of the shared, immutable KinematicChain on the base pose), the
/// camera's world pose, and its body as world-placed solids. Scratch for one thread: every
/// planner component that needs the arm's pose keeps its own (construction allocates, place()
/// does not).
class ArmModel {
 public:
  /// `chain` is the scene's arm; the camera is the robot's one sensor (robotSensors: `camera`
  /// or `sensors[0]`), its mount in its link's frame (`arm.camera_link` unless it names one).
  ArmModel(std::shared_ptr<const KinematicChain> chain, const Robot& robot);

  /// Forward kinematics for the configuration (3 + dof values).
  void place(const double* configuration);

  [[nodiscard]] const KinematicChain& chain() const { return *chain_; }
  [[nodiscard]] const std::shared_ptr<const KinematicChain>& sharedChain() const { return chain_; }
  [[nodiscard]] const Eigen::Isometry3d& linkPose(int link) const { return link_poses_[link]; }
  [[nodiscard]] const Eigen::Isometry3d* linkPoses() const { return link_poses_.data(); }
  [[nodiscard]] int cameraLink() const { return camera_link_; }
  [[nodiscard]] const Eigen::Isometry3d& mount() const { return mount_; }
  /// The camera frame in the world at the last place(): optical axis +x, image up +z.
  [[nodiscard]] Eigen::Isometry3d cameraPose() const { return link_poses_[camera_link_] * mount_; }
  /// The collision shapes of every link in the world at the last place(). With
  /// `without_camera_body`, the links rigidly attached to the camera's link are left out (the
  /// camera looks out of them, so they cannot hide anything from it).
  [[nodiscard]] std::vector<Solid> bodySolids(bool without_camera_body) const;
  /// True when `link` is rigidly attached (through fixed joints only) to the camera's link.
  [[nodiscard]] bool inCameraBody(int link) const { return camera_body_[link] != 0; }

 private:
  std::shared_ptr<const KinematicChain> chain_;
  int camera_link_ = 0;
  Eigen::Isometry3d mount_ = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Isometry3d> link_poses_;
  std::vector<char> camera_body_;
};

}  // namespace pto::core
