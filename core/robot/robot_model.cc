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
      camera_mount_(robot.camera.mount.isometry()) {}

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

const std::shared_ptr<const KinematicChain>& RobotModel::arm() const {
  static const std::shared_ptr<const KinematicChain> kNone;
  return kNone;
}

double RobotModel::jointWeight(int /*joint*/) const {
  PTO_DEMAND(arm() != nullptr);  // only arms have joints
  return 0.0;
}

void RobotModel::linkPoses(const double* q, Eigen::Isometry3d* out) const {
  out[0] = planarPose(q[0], q[1], has_yaw_ ? q[2] : 0.0);
}

}  // namespace pto::core
