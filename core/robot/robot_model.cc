#include "pto/core/robot/robot_model.h"

#include <cmath>

#include "pto/core/base/check.h"

namespace pto::core {
namespace {

/// A motion along the OMPL space's own interpolation.
class SpaceMotion final : public RobotModel::MotionPath {
 public:
  SpaceMotion(const ompl::base::StateSpace& space, const RobotModel::State* from,
              const RobotModel::State* to)
      : MotionPath(space.distance(from, to)), space_(space), from_(from), to_(to) {}
  void at(double t, RobotModel::State* out) const override {
    space_.interpolate(from_, to_, t, out);
  }

 private:
  const ompl::base::StateSpace& space_;
  const RobotModel::State* from_;
  const RobotModel::State* to_;
};

/// A footprint's prism (z from 0 to its height) in the robot frame.
KinematicChain::CollisionShape footprintShape(const Footprint& f) {
  KinematicChain::CollisionShape cs;
  if (f.type == FootprintType::kDisk) {
    cs.shape.type = ShapeType::kCylinder;
    cs.shape.radius = f.radius;
    cs.shape.length = f.height;
  } else {
    cs.shape.type = ShapeType::kBox;
    cs.shape.size = Eigen::Vector3d(f.size.x(), f.size.y(), f.height);
  }
  cs.origin.translation() = Eigen::Vector3d(f.offset.x(), f.offset.y(), 0.5 * f.height);
  return cs;
}

}  // namespace

double wrapYaw(double yaw) {
  yaw = std::remainder(yaw, 2.0 * M_PI);
  return yaw >= M_PI ? yaw - 2.0 * M_PI : yaw;
}

RobotModel::RobotModel(const Robot& robot, int dimension, bool has_yaw)
    : kind_(robot.kind),
      dimension_(dimension),
      has_yaw_(has_yaw),
      bounds_(robot.bounds),
      footprint_radius_(0.0),
      rotation_radius_(0.0),
      footprint_shapes_({footprintShape(robot.footprint)}) {
  // Every sensor on the base until a model with links places them (setSensorLink).
  for (const Sensor& sensor : robotSensors(robot)) {
    SensorMount mount;
    mount.mount = sensor.mount().isometry();
    sensors_.push_back(std::move(mount));
  }
}

void RobotModel::setSpace(ompl::base::StateSpacePtr space) {
  space_ = std::move(space);
  space_->setup();
}

void RobotModel::setReach(const Footprint& f) {
  const double reach = f.type == FootprintType::kDisk ? f.offset.norm() + f.radius
                                                      : f.offset.norm() + 0.5 * f.size.norm();
  // Turning in place, a disk moves only as far as its centre does.
  const double turning = f.type == FootprintType::kDisk ? f.offset.norm() : reach;
  setReach(reach, turning);
}

void RobotModel::setReach(double footprint_radius, double rotation_radius) {
  footprint_radius_ = footprint_radius;
  rotation_radius_ = rotation_radius;
}

std::unique_ptr<RobotModel::MotionPath> RobotModel::motion(const State* from,
                                                           const State* to) const {
  return std::make_unique<SpaceMotion>(*space_, from, to);
}

void RobotModel::sampleUniform(std::mt19937_64& rng, State* out) const {
  std::uniform_real_distribution<double> ux(bounds_.x_min, bounds_.x_max);
  std::uniform_real_distribution<double> uy(bounds_.y_min, bounds_.y_max);
  std::uniform_real_distribution<double> uyaw(-M_PI, M_PI);
  const double x = ux(rng);
  const double y = uy(rng);
  const double yaw = has_yaw_ ? uyaw(rng) : 0.0;
  sampleJoints(rng, out);
  setPose2(x, y, yaw, out);
}

void RobotModel::sampleJoints(std::mt19937_64& /*rng*/, State* /*out*/) const {}

bool RobotModel::inBounds(const State* s) const {
  double x, y, yaw;
  pose2(s, x, y, yaw);
  return x >= bounds_.x_min && x <= bounds_.x_max && y >= bounds_.y_min && y <= bounds_.y_max;
}

double RobotModel::measure() const {
  const double area = (bounds_.x_max - bounds_.x_min) * (bounds_.y_max - bounds_.y_min);
  return has_yaw_ ? area * 2.0 * M_PI : area;
}

const std::shared_ptr<const KinematicChain>& RobotModel::chain() const {
  static const std::shared_ptr<const KinematicChain> kNone;
  return kNone;
}

double RobotModel::jointWeight(int /*joint*/) const {
  PTO_DEMAND(chain() != nullptr);  // only arms have joints
  return 0.0;
}

void RobotModel::linkPoses(const double* q, Eigen::Isometry3d* out) const {
  out[0] = planarPose(q[0], q[1], has_yaw_ ? q[2] : 0.0);
}

const std::vector<KinematicChain::CollisionShape>& RobotModel::linkShapes(int /*link*/) const {
  return footprint_shapes_;
}

const std::string& RobotModel::linkName(int /*link*/) const {
  static const std::string kBase = "base";
  return kBase;
}

std::vector<Solid> RobotModel::bodySolids(const Eigen::Isometry3d* link_poses,
                                          bool without_camera_body) const {
  return bodySolidsSkipping(link_poses, without_camera_body ? &sensors_[0].body : nullptr);
}

std::vector<Eigen::Isometry3d> RobotModel::sensorPoses(const Eigen::Isometry3d* link_poses) const {
  std::vector<Eigen::Isometry3d> poses;
  poses.reserve(sensors_.size());
  for (int s = 0; s < sensorCount(); ++s) poses.push_back(sensorPose(s, link_poses));
  return poses;
}

std::vector<std::vector<Solid>> RobotModel::sensorBodies(const Eigen::Isometry3d* link_poses) const {
  std::vector<std::vector<Solid>> bodies;
  bodies.reserve(sensors_.size());
  for (const SensorMount& sensor : sensors_) {
    bodies.push_back(bodySolidsSkipping(link_poses, &sensor.body));
  }
  return bodies;
}

std::vector<Solid> RobotModel::bodySolidsSkipping(const Eigen::Isometry3d* link_poses,
                                                  const std::vector<char>* skip) const {
  std::vector<Solid> solids;
  for (int l = 0; l < linkCount(); ++l) {
    if (skip && (*skip)[l]) continue;
    for (const auto& cs : linkShapes(l)) {
      Solid s;
      s.name = linkName(l);
      s.shape = cs.shape;
      const Eigen::Isometry3d pose = link_poses[l] * cs.origin;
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
