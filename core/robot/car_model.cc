#include "pto/core/robot/car_model.h"

#include <cmath>

#include <ompl/base/spaces/DubinsStateSpace.h>
#include <ompl/base/spaces/ReedsSheppStateSpace.h>

namespace pto::core {
namespace ob = ompl::base;
namespace {

ob::StateSpacePtr carSpace(const Robot& robot) {
  if (robot.kind == RobotKind::kReedsShepp) {
    return std::make_shared<ob::ReedsSheppStateSpace>(robot.turning_radius);
  }
  return std::make_shared<ob::DubinsStateSpace>(robot.turning_radius, false);
}

/// One car curve (OMPL's Reeds-Shepp or Dubins path), solved before construction; its length
/// is the turning radius times the path's (unit-radius) length.
template <class Space, class Path>
class CurveMotion final : public RobotModel::MotionPath {
 public:
  CurveMotion(const Space& space, Path path, double turning_radius, const RobotModel::State* from,
              const RobotModel::State* to)
      : MotionPath(turning_radius * path.length()), space_(space), path_(std::move(path)),
        from_(from), to_(to) {}
  void at(double t, RobotModel::State* out) const override {
    bool first = false;  // the curve was solved already
    space_.interpolate(from_, to_, t, first, path_, out);
  }

 private:
  const Space& space_;
  mutable Path path_;  // OMPL's interpolate takes it by non-const reference
  const RobotModel::State* from_;
  const RobotModel::State* to_;
};

using ReedsSheppMotion =
    CurveMotion<ob::ReedsSheppStateSpace, ob::ReedsSheppStateSpace::ReedsSheppPath>;
using DubinsMotion = CurveMotion<ob::DubinsStateSpace, ob::DubinsStateSpace::DubinsPath>;

}  // namespace

CarModel::CarModel(const Robot& robot)
    : PlanarBodyModel(robot, carSpace(robot)),
      reverses_(robot.kind == RobotKind::kReedsShepp),
      turning_radius_(robot.turning_radius) {}

double CarModel::proxyDistance(const State* a, const State* b) const {
  double ax, ay, ayaw, bx, by, byaw;
  pose2(a, ax, ay, ayaw);
  pose2(b, bx, by, byaw);
  return std::hypot(ax - bx, ay - by);
}

double CarModel::lowerBound(const State* a, const State* b) const {
  double ax, ay, ayaw, bx, by, byaw;
  pose2(a, ax, ay, ayaw);
  pose2(b, bx, by, byaw);
  return std::max(std::hypot(ax - bx, ay - by), turning_radius_ * angleDistance(ayaw, byaw));
}

double CarModel::sweepBound(const State* a, const State* b) const {
  return sweepBound(a, b, distance(a, b));
}

double CarModel::sweepBound(const State* /*a*/, const State* /*b*/, double length) const {
  return length * (1.0 + rotationRadius() / turning_radius_);
}

std::unique_ptr<RobotModel::MotionPath> CarModel::motion(const State* from,
                                                         const State* to) const {
  if (reverses_) {
    const auto& rs = *space()->as<ob::ReedsSheppStateSpace>();
    return std::make_unique<ReedsSheppMotion>(rs, rs.reedsShepp(from, to), turning_radius_, from,
                                              to);
  }
  const auto& du = *space()->as<ob::DubinsStateSpace>();
  return std::make_unique<DubinsMotion>(du, du.dubins(from, to), turning_radius_, from, to);
}

}  // namespace pto::core
