#include "pto/core/configuration_space.h"

#include <cmath>

#include <ompl/base/spaces/DubinsStateSpace.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/ReedsSheppStateSpace.h>
#include <ompl/base/spaces/SE2StateSpace.h>

#include "pto/core/check.h"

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

double footprintRadiusOf(const Footprint& f) {
  if (f.type == FootprintType::kDisk) return f.offset.norm() + f.radius;
  return f.offset.norm() + 0.5 * f.size.norm();
}

// How far a footprint point can be from the reference point, as far as turning in place moves
// the occupied set: a disk centred on the reference point does not move at all.
double rotationRadiusOf(const Footprint& f) {
  if (f.type == FootprintType::kDisk) return f.offset.norm();
  return f.offset.norm() + 0.5 * f.size.norm();
}

}  // namespace

ConfigurationSpace::ConfigurationSpace(const Robot& robot, const CostWeights& weights)
    : kind_(robot.kind),
      dimension_(configurationDimension(robot.kind)),
      bounds_(robot.bounds),
      turning_radius_(robot.turning_radius),
      footprint_radius_(footprintRadiusOf(robot.footprint)),
      rotation_radius_(rotationRadiusOf(robot.footprint)) {
  const auto& w = weights.dimension_weights;
  const double wx = w.size() > 0 ? w[0] : 1.0;
  const double wy = w.size() > 1 ? w[1] : 1.0;
  const double wyaw = w.size() > 2 ? w[2] : kDefaultYawWeight;
  ob::RealVectorBounds b(2);
  b.setLow(0, bounds_.x_min);
  b.setHigh(0, bounds_.x_max);
  b.setLow(1, bounds_.y_min);
  b.setHigh(1, bounds_.y_max);
  switch (kind_) {
    case RobotKind::kDisk: {
      auto s = std::make_shared<WeightedPlaneSpace>(wx, wy);
      s->setBounds(b);
      space_ = s;
      break;
    }
    case RobotKind::kSE2: {
      auto s = std::make_shared<WeightedSE2Space>(wx, wy, wyaw);
      s->setBounds(b);
      space_ = s;
      break;
    }
    case RobotKind::kReedsShepp: {
      auto s = std::make_shared<ob::ReedsSheppStateSpace>(turning_radius_);
      s->setBounds(b);
      space_ = s;
      break;
    }
    case RobotKind::kDubins: {
      auto s = std::make_shared<ob::DubinsStateSpace>(turning_radius_, false);
      s->setBounds(b);
      space_ = s;
      break;
    }
  }
  space_->setup();
}

void ConfigurationSpace::fromConfiguration(const Configuration& q, State* out) const {
  PTO_DEMAND(static_cast<int>(q.size()) == dimension_);
  setPose2(q[0], q[1], dimension_ > 2 ? q[2] : 0.0, out);
}

Configuration ConfigurationSpace::toConfiguration(const State* s) const {
  double x, y, yaw;
  pose2(s, x, y, yaw);
  if (dimension_ == 2) return {x, y};
  return {x, y, yaw};
}

void ConfigurationSpace::pose2(const State* s, double& x, double& y, double& yaw) const {
  if (kind_ == RobotKind::kDisk) {
    const auto* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
    x = v[0];
    y = v[1];
    yaw = 0.0;
  } else {
    const auto* se2 = s->as<ob::SE2StateSpace::StateType>();
    x = se2->getX();
    y = se2->getY();
    yaw = se2->getYaw();
  }
}

void ConfigurationSpace::setPose2(double x, double y, double yaw, State* out) const {
  if (kind_ == RobotKind::kDisk) {
    auto* v = out->as<ob::RealVectorStateSpace::StateType>()->values;
    v[0] = x;
    v[1] = y;
  } else {
    auto* se2 = out->as<ob::SE2StateSpace::StateType>();
    se2->setXY(x, y);
    // Normalise into [-pi, pi).
    yaw = std::remainder(yaw, 2.0 * M_PI);
    if (yaw >= M_PI) yaw -= 2.0 * M_PI;
    se2->setYaw(yaw);
  }
}

double ConfigurationSpace::distance(const State* a, const State* b) const {
  return space_->distance(a, b);
}

double ConfigurationSpace::proxyDistance(const State* a, const State* b) const {
  if (kind_ == RobotKind::kDisk || kind_ == RobotKind::kSE2) return space_->distance(a, b);
  // A car's curve is at least as long as the straight line between its end points.
  double ax, ay, ayaw, bx, by, byaw;
  pose2(a, ax, ay, ayaw);
  pose2(b, bx, by, byaw);
  return std::hypot(ax - bx, ay - by);
}

double ConfigurationSpace::lowerBound(const State* a, const State* b) const {
  if (kind_ == RobotKind::kDisk || kind_ == RobotKind::kSE2) return space_->distance(a, b);
  double ax, ay, ayaw, bx, by, byaw;
  pose2(a, ax, ay, ayaw);
  pose2(b, bx, by, byaw);
  return std::max(std::hypot(ax - bx, ay - by), turning_radius_ * angleDistance(ayaw, byaw));
}

double ConfigurationSpace::sweepBound(const State* a, const State* b) const {
  return sweepBound(a, b, kind_ == RobotKind::kReedsShepp || kind_ == RobotKind::kDubins
                              ? space_->distance(a, b)
                              : 0.0);
}

double ConfigurationSpace::sweepBound(const State* a, const State* b, double length) const {
  double ax, ay, ayaw, bx, by, byaw;
  pose2(a, ax, ay, ayaw);
  pose2(b, bx, by, byaw);
  switch (kind_) {
    case RobotKind::kDisk:
      return std::hypot(ax - bx, ay - by);
    case RobotKind::kSE2:
      // Linear interpolation of x, y and the shorter way round in yaw.
      return std::hypot(ax - bx, ay - by) + rotation_radius_ * angleDistance(ayaw, byaw);
    case RobotKind::kReedsShepp:
    case RobotKind::kDubins: {
      // Along a curve of length L the reference point moves at most L and turns at most L / rho.
      return length * (1.0 + rotation_radius_ / turning_radius_);
    }
  }
  return 0.0;
}

ConfigurationSpace::Motion::Motion(const ConfigurationSpace& space, const State* from,
                                   const State* to)
    : space_(space), from_(from), to_(to) {
  if (space.kind_ == RobotKind::kReedsShepp) {
    auto* rs = space.space_->as<ob::ReedsSheppStateSpace>();
    auto* path = new ob::ReedsSheppStateSpace::ReedsSheppPath(rs->reedsShepp(from, to));
    curve_ = path;
    length_ = space.turning_radius_ * path->length();
  } else if (space.kind_ == RobotKind::kDubins) {
    auto* du = space.space_->as<ob::DubinsStateSpace>();
    auto* path = new ob::DubinsStateSpace::DubinsPath(du->dubins(from, to));
    curve_ = path;
    length_ = space.turning_radius_ * path->length();
  } else {
    length_ = space.distance(from, to);
  }
}

ConfigurationSpace::Motion::~Motion() {
  if (space_.kind_ == RobotKind::kReedsShepp) {
    delete static_cast<ob::ReedsSheppStateSpace::ReedsSheppPath*>(curve_);
  } else if (space_.kind_ == RobotKind::kDubins) {
    delete static_cast<ob::DubinsStateSpace::DubinsPath*>(curve_);
  }
}

void ConfigurationSpace::Motion::at(double t, State* out) {
  switch (space_.kind_) {
    case RobotKind::kReedsShepp: {
      auto* rs = space_.space_->as<ob::ReedsSheppStateSpace>();
      bool first = false;  // the curve was solved in the constructor
      rs->interpolate(from_, to_, t, first,
                      *static_cast<ob::ReedsSheppStateSpace::ReedsSheppPath*>(curve_), out);
      break;
    }
    case RobotKind::kDubins: {
      auto* du = space_.space_->as<ob::DubinsStateSpace>();
      bool first = false;
      du->interpolate(from_, to_, t, first, *static_cast<ob::DubinsStateSpace::DubinsPath*>(curve_),
                      out);
      break;
    }
    default:
      space_.space_->interpolate(from_, to_, t, out);
  }
}

void ConfigurationSpace::sampleUniform(std::mt19937_64& rng, State* out) const {
  std::uniform_real_distribution<double> ux(bounds_.x_min, bounds_.x_max);
  std::uniform_real_distribution<double> uy(bounds_.y_min, bounds_.y_max);
  std::uniform_real_distribution<double> uyaw(-M_PI, M_PI);
  const double x = ux(rng);
  const double y = uy(rng);
  const double yaw = dimension_ > 2 ? uyaw(rng) : 0.0;
  setPose2(x, y, yaw, out);
}

bool ConfigurationSpace::inBounds(const State* s) const {
  double x, y, yaw;
  pose2(s, x, y, yaw);
  return x >= bounds_.x_min && x <= bounds_.x_max && y >= bounds_.y_min && y <= bounds_.y_max;
}

double ConfigurationSpace::measure() const {
  const double area = (bounds_.x_max - bounds_.x_min) * (bounds_.y_max - bounds_.y_min);
  return dimension_ > 2 ? area * 2.0 * M_PI : area;
}

}  // namespace pto::core
