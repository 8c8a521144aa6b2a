#pragma once

#include <memory>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <ompl/base/StateSpace.h>

#include "pto/core/robot/kinematic_chain.h"
#include "pto/core/world/configuration.h"
#include "pto/core/world/scene.h"

namespace pto::core {

/// One kind of robot, everything the planner's components need to know about it in one place:
/// its configuration space (an OMPL state space, dimension, bounds, seeded sampling), the metric
/// and its bounds (distance, proxyDistance, lowerBound), motions (interpolation, per motion
/// object), how far its body moves along a motion (sweepBound), forward kinematics from a
/// configuration to the world poses of its links (what the collision checkers place their
/// geometry on), and its camera's pose.
///
/// Implementations: PlanarBodyModel (disk and SE(2) robots), CarModel (Reeds-Shepp and Dubins
/// cars), MobileManipulatorModel (a planar base with an arm); makeRobotModel (robot_model_factory.h)
/// picks one for a Robot. docs/architecture.md says how to add a kind.
///
/// A State is an OMPL state of space(). Configurations are dimension() values: x, y (metres),
/// yaw (radians, in [-pi, pi); absent for a disk), then an arm's joints. Immutable after
/// construction; every method is const and thread safe (sampling takes the caller's generator);
/// shared by std::shared_ptr<const RobotModel>.
class RobotModel {
 public:
  using State = ompl::base::State;

  /// Interpolation along one motion from -> to, computed once for many calls (a car solves its
  /// curve here). Holds pointers to both states: they must outlive it.
  class MotionPath {
   public:
    virtual ~MotionPath() = default;
    /// The state at fraction t in [0, 1] of the motion.
    virtual void at(double t, State* out) const = 0;
    /// The motion's cost: distance(from, to).
    [[nodiscard]] double length() const { return length_; }

   protected:
    explicit MotionPath(double length) : length_(length) {}

   private:
    double length_;
  };

  virtual ~RobotModel() = default;
  RobotModel(const RobotModel&) = delete;
  RobotModel& operator=(const RobotModel&) = delete;

  /// For messages and test traces ("disk", "se2", "reeds_shepp", "dubins", "mobile_manipulator").
  [[nodiscard]] virtual std::string name() const = 0;
  [[nodiscard]] RobotKind kind() const { return kind_; }
  [[nodiscard]] int dimension() const { return dimension_; }
  [[nodiscard]] const ompl::base::StateSpacePtr& space() const { return space_; }
  /// True when distance(a, b) == distance(b, a) and the motion b -> a is the reverse of a -> b.
  [[nodiscard]] virtual bool symmetric() const { return true; }
  /// True when yaw is a coordinate (every kind but the disk).
  [[nodiscard]] bool hasYaw() const { return has_yaw_; }

  [[nodiscard]] State* allocState() const { return space_->allocState(); }
  void freeState(State* s) const { space_->freeState(s); }
  /// The configuration's dimension() coordinates of a state, without allocating.
  virtual void values(const State* s, double* out) const = 0;
  /// The state of dimension() coordinates (yaw wrapped into [-pi, pi)).
  virtual void setValues(const double* q, State* out) const = 0;
  /// x, y and yaw (0 for a disk) of a state.
  virtual void pose2(const State* s, double& x, double& y, double& yaw) const = 0;
  /// Sets x, y and yaw (ignored for a disk) and leaves the other coordinates.
  virtual void setPose2(double x, double y, double yaw, State* out) const = 0;

  /// Cost of the motion from a to b: the (weighted) metric, or the car's curve length.
  [[nodiscard]] double distance(const State* a, const State* b) const {
    return space_->distance(a, b);
  }
  /// A symmetric metric that is never larger than distance(a, b) nor distance(b, a): used for
  /// nearest-neighbour queries, whose candidates are then filtered by the exact distance.
  [[nodiscard]] virtual double proxyDistance(const State* a, const State* b) const {
    return distance(a, b);
  }
  /// A cheap lower bound on distance(a, b).
  [[nodiscard]] virtual double lowerBound(const State* a, const State* b) const {
    return distance(a, b);
  }
  /// Upper bound on how far any point of the robot's body moves along the motion a -> b (and
  /// between fractions t and t' of it: |t - t'| times that), where a disk centred on the
  /// reference point that turns in place does not move at all.
  [[nodiscard]] virtual double sweepBound(const State* a, const State* b) const {
    return sweepBound(a, b, 0.0);
  }
  /// The same, given the motion's length (saves solving a car's curve again).
  [[nodiscard]] virtual double sweepBound(const State* a, const State* b,
                                          double length) const = 0;
  /// The motion from -> to (the space's interpolation unless the kind has its own).
  [[nodiscard]] virtual std::unique_ptr<MotionPath> motion(const State* from,
                                                           const State* to) const;

  /// A uniform state within the bounds (x, y, then yaw, then the joints, drawn in that order).
  virtual void sampleUniform(std::mt19937_64& rng, State* out) const;
  [[nodiscard]] virtual bool inBounds(const State* s) const;
  /// Lebesgue measure of the space (area, times 2 pi where yaw is a coordinate, times each
  /// joint's range).
  [[nodiscard]] virtual double measure() const;
  /// Volume of the unit ball of the metric, and the dimension its connection radius scales with
  /// (the planner's rewiring constant, PRM*-style: gamma ~ (measure / unitBallVolume)^(1/d)).
  [[nodiscard]] virtual double unitBallVolume() const = 0;
  [[nodiscard]] virtual double connectionDimension() const { return dimension_; }
  /// Largest distance from the reference point to a point of the body (2-D for planar bodies;
  /// for a mobile manipulator: of any point of the robot in any configuration, 3-D).
  [[nodiscard]] double footprintRadius() const { return footprint_radius_; }

  /// The arm of a mobile manipulator, null for bodies without joints.
  [[nodiscard]] virtual const std::shared_ptr<const KinematicChain>& chain() const;
  /// Metric weight of joint j (arms only).
  [[nodiscard]] virtual double jointWeight(int joint) const;

  /// Forward kinematics: the body's links (1 for planar bodies, whose link frame is
  /// planarPose(x, y, yaw); an arm's links, root on the base pose) and their world poses at
  /// configuration `q` (dimension() values). `out` has linkCount() entries; does not allocate.
  [[nodiscard]] virtual int linkCount() const { return 1; }
  virtual void linkPoses(const double* q, Eigen::Isometry3d* out) const;
  /// The collision primitives of a link, in its frame (a planar body's: its footprint prism,
  /// z from 0 to Footprint::height; an arm's: its URDF collision shapes), and its name.
  [[nodiscard]] virtual const std::vector<KinematicChain::CollisionShape>& linkShapes(
      int link) const;
  [[nodiscard]] virtual const std::string& linkName(int link) const;
  /// The body as world solids at the link poses. With `without_camera_body`, the links rigidly
  /// attached to the camera's link are left out (the camera looks out of them, so they cannot
  /// hide anything from it; a planar body is all camera body, so nothing is left).
  [[nodiscard]] std::vector<Solid> bodySolids(const Eigen::Isometry3d* link_poses,
                                              bool without_camera_body) const;
  /// True when `link` is rigidly attached (through fixed joints only) to the camera's link.
  [[nodiscard]] bool inCameraBody(int link) const { return sensors_[0].body[link] != 0; }

  /// The robot's sensors (robotSensors order), each riding on a link (0: the base).
  [[nodiscard]] int sensorCount() const { return static_cast<int>(sensors_.size()); }
  [[nodiscard]] int sensorLink(int s) const { return sensors_[s].link; }
  /// Sensor s's world pose given the link poses: its link's pose times its mount (a camera's
  /// optical axis +x, image up +z). The one place a sensor pose is made from a configuration.
  [[nodiscard]] Eigen::Isometry3d sensorPose(int s, const Eigen::Isometry3d* link_poses) const {
    return link_poses[sensors_[s].link] * sensors_[s].mount;
  }
  /// Every sensor's pose, and per sensor the body that can hide things from it: bodySolids
  /// without the links rigidly attached to that sensor's link.
  [[nodiscard]] std::vector<Eigen::Isometry3d> sensorPoses(const Eigen::Isometry3d* link_poses) const;
  [[nodiscard]] std::vector<std::vector<Solid>> sensorBodies(
      const Eigen::Isometry3d* link_poses) const;

  /// The first sensor (the camera of a one-camera robot): its link, mount and world pose.
  [[nodiscard]] int cameraLink() const { return sensors_[0].link; }
  [[nodiscard]] const Eigen::Isometry3d& cameraMount() const { return sensors_[0].mount; }
  [[nodiscard]] Eigen::Isometry3d cameraPose(const Eigen::Isometry3d* link_poses) const {
    return sensorPose(0, link_poses);
  }

 protected:
  /// `dimension` coordinates; the footprint gives the reach for the sweep bounds.
  RobotModel(const Robot& robot, int dimension, bool has_yaw);
  /// Sets the OMPL space (bounds set) and calls its setup().
  void setSpace(ompl::base::StateSpacePtr space);
  /// The x, y bounds of the robot (and yaw's [-pi, pi) where it is a coordinate).
  [[nodiscard]] const Bounds2& bounds() const { return bounds_; }
  /// Largest distance from the yaw axis of a body point that moves when the robot turns.
  [[nodiscard]] double rotationRadius() const { return rotation_radius_; }
  /// The reach for footprintRadius() and the sweep bounds: of a planar footprint (a disk
  /// centred on the reference point does not move when turning in place), or given.
  void setReach(const Footprint& footprint);
  void setReach(double footprint_radius, double rotation_radius);
  /// Sensor s's link, and per link whether it is in that link's rigid body (1 link: yes).
  void setSensorLink(int s, int link, std::vector<char> rigid_body) {
    sensors_[s].link = link;
    sensors_[s].body = std::move(rigid_body);
  }
  /// sampleUniform's draws after x, y and yaw: the coordinates beyond the pose (none here).
  virtual void sampleJoints(std::mt19937_64& rng, State* out) const;

 private:
  RobotKind kind_;
  int dimension_;
  bool has_yaw_;
  Bounds2 bounds_;
  double footprint_radius_;
  double rotation_radius_;
  struct SensorMount {
    int link = 0;
    Eigen::Isometry3d mount = Eigen::Isometry3d::Identity();  ///< in the link's frame
    std::vector<char> body = {1};  ///< per link: rigidly attached to `link`
  };
  /// The body as world solids, without the links marked in `skip` (null: none skipped).
  [[nodiscard]] std::vector<Solid> bodySolidsSkipping(const Eigen::Isometry3d* link_poses,
                                                      const std::vector<char>* skip) const;

  std::vector<SensorMount> sensors_;
  std::vector<KinematicChain::CollisionShape> footprint_shapes_;  // planar bodies: the prism
  ompl::base::StateSpacePtr space_;
};

/// The angle wrapped into [-pi, pi): the yaw of every state.
[[nodiscard]] double wrapYaw(double yaw);

}  // namespace pto::core
