#pragma once

#include <vector>

#include <Eigen/Geometry>

#include "pto/core/world/hypothesis_space.h"
#include "pto/core/sensing/observation_model.h"
#include "pto/core/sensing/ray_caster.h"
#include "pto/core/world/scene.h"

namespace pto::core {

/// The ray-cast sensors (robotSensors: the scene's camera, or its list of cameras and range
/// sensors). An object is seen when any sensor sees at least one point of its probe region:
/// - a camera, when the point lies in its frustum (horizontal and vertical field of view, near
///   and far planes on the depth along the optical axis);
/// - a range sensor, when the point's Euclidean distance from the sensor's origin is in
///   [min_range, max_range], in any direction;
/// and the segment from the sensor to it crosses no occluding static solid and no occluding solid
/// of another object's state in that hypothesis (solids with occludes = false never block). The
/// object's own solids never hide it: a closed door is seen as closed, an open one as open, an
/// absent item as absent. The outcome is the union over the sensors.
///
/// Probe points (per sensor, from its probe_resolution): a probe_resolution^3 grid over the probe
/// solid's box (its bounding box for cylinders and spheres), inset by 10%; the centre alone when
/// probe_resolution is 1. Immutable after construction, so it is thread safe, but instances are
/// cheap: one per planner.
class RayCastObservationModel : public ObservationModel {
 public:
  RayCastObservationModel(const Scene& scene, const HypothesisSpace& hypotheses);

  [[nodiscard]] std::vector<OutcomeClass> observe(double x, double y, double yaw) override;
  [[nodiscard]] std::vector<OutcomeClass> observeFromSensors(
      const std::vector<Eigen::Isometry3d>& sensor_poses,
      const std::vector<std::vector<Solid>>& bodies) override;

  /// Per object, the hypotheses in which it is seen from the pose (exposed for tests).
  [[nodiscard]] std::vector<HypothesisSet> visibility(double x, double y, double yaw) const;
  /// The same from the pose of the robot's one sensor (requires exactly one), the robot's own
  /// `body` (world solids) blocking rays.
  [[nodiscard]] std::vector<HypothesisSet> visibilityFrom(const Eigen::Isometry3d& camera,
                                                          const std::vector<Solid>& body) const;
  /// The same from every sensor at its pose (one per sensor, robotSensors order), `bodies[s]`
  /// blocking sensor s's rays (`bodies` empty: no body).
  [[nodiscard]] std::vector<HypothesisSet> visibilityFromSensors(
      const std::vector<Eigen::Isometry3d>& sensor_poses,
      const std::vector<std::vector<Solid>>& bodies) const;
  /// The first sensor's pose in the world for a robot pose.
  [[nodiscard]] Eigen::Isometry3d cameraPose(double x, double y, double yaw) const;
  /// Probe points of object `o` in the world frame, for the first sensor.
  [[nodiscard]] const std::vector<Eigen::Vector3d>& probePoints(int o) const {
    return objects_[o].probes[0].points;
  }
  [[nodiscard]] int sensorCount() const { return static_cast<int>(sensors_.size()); }

 private:
  /// A sensor's reach: a camera's depth along the optical axis in [near, far] within tan_h and
  /// tan_v; a range sensor's distance in [near, far] = [min_range, max_range].
  struct SensorInfo {
    SensorType type = SensorType::kCamera;
    Eigen::Isometry3d mount = Eigen::Isometry3d::Identity();
    double near = 0.0;
    double far = 0.0;
    double tan_h = 0.0;
    double tan_v = 0.0;
    int probe_resolution = 1;
  };
  struct ProbeSet {
    std::vector<Eigen::Vector3d> points;
    Eigen::Vector3d centre;
    double radius = 0.0;
  };
  struct ObjectInfo {
    std::vector<ProbeSet> probes;  ///< one per sensor
  };

  /// Adds to `seen` the hypotheses in which sensor `s` (at `eye`, its inverse pose
  /// `world_to_sensor`) sees object `o`.
  void addSeen(int s, const Eigen::Isometry3d& world_to_sensor, const Eigen::Vector3d& eye, int o,
               const RayCaster& own, HypothesisSet& seen) const;
  /// Can sensor `s`, at `world_to_sensor`, reach the point (ignoring occlusion)?
  [[nodiscard]] bool inReach(const SensorInfo& sensor, const Eigen::Isometry3d& world_to_sensor,
                             const Eigen::Vector3d& p) const;

  const HypothesisSpace& hypotheses_;
  std::vector<SensorInfo> sensors_;
  RayCaster statics_;
  RayCaster state_solids_;
  std::vector<HypothesisSet> state_solid_masks_;
  std::vector<int> state_solid_owner_;
  std::vector<ObjectInfo> objects_;
};

}  // namespace pto::core
