#include "pto/core/robot/planar_body_model.h"

#include <cmath>

#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/SE2StateSpace.h>

namespace pto::core {
namespace ob = ompl::base;
namespace {

constexpr double kDefaultYawWeight = 0.5;

/// R^2 with distance sqrt(wx dx^2 + wy dy^2).
class WeightedPlaneSpace : public ob::RealVectorStateSpace {
 public:
  WeightedPlaneSpace(double wx, double wy) : ob::RealVectorStateSpace(2), wx_(wx), wy_(wy) {}
  double distance(const ob::State* a, const ob::State* b) const override {
    const auto* p = a->as<StateType>()->values;
    const auto* q = b->as<StateType>()->values;
    const double dx = p[0] - q[0], dy = p[1] - q[1];
    return std::sqrt(wx_ * dx * dx + wy_ * dy * dy);
  }

 private:
  double wx_, wy_;
};

/// SE(2) with distance sqrt(wx dx^2 + wy dy^2) + wyaw |dyaw|.
class WeightedSE2Space : public ob::SE2StateSpace {
 public:
  WeightedSE2Space(double wx, double wy, double wyaw) : wx_(wx), wy_(wy), wyaw_(wyaw) {}
  double distance(const ob::State* a, const ob::State* b) const override {
    const auto* p = a->as<StateType>();
    const auto* q = b->as<StateType>();
    const double dx = p->getX() - q->getX(), dy = p->getY() - q->getY();
    double dyaw = std::fabs(p->getYaw() - q->getYaw());
    if (dyaw > M_PI) dyaw = 2.0 * M_PI - dyaw;
    return std::sqrt(wx_ * dx * dx + wy_ * dy * dy) + wyaw_ * dyaw;
  }

 private:
  double wx_, wy_, wyaw_;
};

ob::RealVectorBounds planeBounds(const Bounds2& bounds) {
  ob::RealVectorBounds b(2);
  b.setLow(0, bounds.x_min);
  b.setHigh(0, bounds.x_max);
  b.setLow(1, bounds.y_min);
  b.setHigh(1, bounds.y_max);
  return b;
}

double weight(const CostWeights& w, std::size_t i, double fallback) {
  return w.dimension_weights.size() > i ? w.dimension_weights[i] : fallback;
}

}  // namespace

PlanarBodyModel::PlanarBodyModel(const Robot& robot, const CostWeights& weights)
    : RobotModel(robot, configurationDimension(robot.kind), robot.kind != RobotKind::kDisk),
      wx_(weight(weights, 0, 1.0)),
      wy_(weight(weights, 1, 1.0)),
      wyaw_(weight(weights, 2, kDefaultYawWeight)) {
  setReach(robot.footprint);
  if (hasYaw()) {
    auto s = std::make_shared<WeightedSE2Space>(wx_, wy_, wyaw_);
    s->setBounds(planeBounds(robot.bounds));
    setSpace(s);
  } else {
    auto s = std::make_shared<WeightedPlaneSpace>(wx_, wy_);
    s->setBounds(planeBounds(robot.bounds));
    setSpace(s);
  }
}

PlanarBodyModel::PlanarBodyModel(const Robot& robot, ob::StateSpacePtr space)
    : RobotModel(robot, 3, true) {
  setReach(robot.footprint);
  space->as<ob::SE2StateSpace>()->setBounds(planeBounds(robot.bounds));
  setSpace(std::move(space));
}

void PlanarBodyModel::values(const State* s, double* out) const {
  double yaw;
  pose2(s, out[0], out[1], yaw);
  if (hasYaw()) out[2] = yaw;
}

void PlanarBodyModel::setValues(const double* q, State* out) const {
  setPose2(q[0], q[1], hasYaw() ? q[2] : 0.0, out);
}

void PlanarBodyModel::pose2(const State* s, double& x, double& y, double& yaw) const {
  if (!hasYaw()) {
    const auto* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
    x = v[0];
    y = v[1];
    yaw = 0.0;
    return;
  }
  const auto* se2 = s->as<ob::SE2StateSpace::StateType>();
  x = se2->getX();
  y = se2->getY();
  yaw = se2->getYaw();
}

void PlanarBodyModel::setPose2(double x, double y, double yaw, State* out) const {
  if (!hasYaw()) {
    auto* v = out->as<ob::RealVectorStateSpace::StateType>()->values;
    v[0] = x;
    v[1] = y;
    return;
  }
  auto* se2 = out->as<ob::SE2StateSpace::StateType>();
  se2->setXY(x, y);
  se2->setYaw(wrapYaw(yaw));
}

double PlanarBodyModel::sweepBound(const State* a, const State* b, double /*length*/) const {
  // Linear interpolation of x, y and the shorter way round in yaw: a point at distance r from
  // the reference point moves at most the translation plus r times the turn.
  double ax, ay, ayaw, bx, by, byaw;
  pose2(a, ax, ay, ayaw);
  pose2(b, bx, by, byaw);
  if (!hasYaw()) return std::hypot(ax - bx, ay - by);
  return std::hypot(ax - bx, ay - by) + rotationRadius() * angleDistance(ayaw, byaw);
}

double PlanarBodyModel::unitBallVolume() const {
  if (!hasYaw()) return M_PI / std::sqrt(wx_ * wy_);
  // {sqrt(wx dx^2 + wy dy^2) + wyaw |dyaw| <= 1}, yaw range capped at pi.
  const double a = std::min(1.0 / wyaw_, M_PI);
  const double v = 2.0 * M_PI * (1.0 - std::pow(1.0 - wyaw_ * a, 3)) / (3.0 * wyaw_);
  return v / std::sqrt(wx_ * wy_);
}

}  // namespace pto::core
