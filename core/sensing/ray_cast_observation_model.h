#pragma once

#include <vector>

#include <Eigen/Geometry>

#include "pto/core/world/hypothesis_space.h"
#include "pto/core/sensing/observation_model.h"
#include "pto/core/sensing/ray_caster.h"
#include "pto/core/world/scene.h"

namespace pto::core {

/// The ray-cast camera: an object is seen when at least one point of its probe region lies in
/// the camera's frustum (horizontal and vertical field of view, near and far planes on the depth
/// along the optical axis) and the segment from the camera to it crosses no static solid and no
/// solid of another object's state in that hypothesis. The object's own solids never hide it: a
/// closed door is seen as closed, an open one as open, an absent item as absent.
///
/// Probe points: a probe_resolution^3 grid over the probe solid's box (its bounding box for
/// cylinders and spheres), inset by 10%; the centre alone when probe_resolution is 1.
/// Immutable after construction, so it is thread safe, but instances are cheap: one per planner.
class RayCastObservationModel : public ObservationModel {
 public:
  RayCastObservationModel(const Scene& scene, const HypothesisSpace& hypotheses);

  [[nodiscard]] std::vector<OutcomeClass> observe(double x, double y, double yaw) override;
  [[nodiscard]] std::vector<OutcomeClass> observeFrom(const Eigen::Isometry3d& camera,
                                                      const std::vector<Solid>& body) override;

  /// Per object, the hypotheses in which it is seen from the pose (exposed for tests).
  [[nodiscard]] std::vector<HypothesisSet> visibility(double x, double y, double yaw) const;
  /// The same from a camera pose, the robot's own `body` (world solids) blocking rays.
  [[nodiscard]] std::vector<HypothesisSet> visibilityFrom(const Eigen::Isometry3d& camera,
                                                          const std::vector<Solid>& body) const;
  /// The camera's pose in the world for a robot pose.
  [[nodiscard]] Eigen::Isometry3d cameraPose(double x, double y, double yaw) const;
  /// Probe points of object `o` in the world frame.
  [[nodiscard]] const std::vector<Eigen::Vector3d>& probePoints(int o) const {
    return objects_[o].probes;
  }

 private:
  struct ObjectInfo {
    std::vector<Eigen::Vector3d> probes;
    Eigen::Vector3d centre;
    double radius = 0.0;
    std::vector<int> solids;  ///< indices into state_solids_ of this object's state solids
  };

  const HypothesisSpace& hypotheses_;
  Camera camera_;
  Eigen::Isometry3d mount_;
  double tan_h_ = 0.0;
  double tan_v_ = 0.0;
  RayCaster statics_;
  RayCaster state_solids_;
  std::vector<HypothesisSet> state_solid_masks_;
  std::vector<int> state_solid_owner_;
  std::vector<ObjectInfo> objects_;
};

}  // namespace pto::core
