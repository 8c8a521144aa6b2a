#include "pto/core/robot/configuration_space.h"

#include <cmath>

#include <ompl/base/spaces/DubinsStateSpace.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/ReedsSheppStateSpace.h>
#include <ompl/base/spaces/SE2StateSpace.h>

#include "pto/core/base/check.h"

namespace pto::core {
namespace ob = ompl::base;
namespace {

constexpr double kDefaultYawWeight = 0.5;
constexpr double kDefaultJointWeight = 0.5;

/// The angle wrapped into [-pi, pi): the yaw of every state.
double wrapYaw(double yaw) {
  yaw = std::remainder(yaw, 2.0 * M_PI);
  return yaw >= M_PI ? yaw - 2.0 * M_PI : yaw;
}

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

/// A mobile base with an arm: coordinates (x, y, yaw, q_1 .. q_n) in one real vector, distance
/// sqrt(wx dx^2 + wy dy^2) + wyaw |dyaw| + sum_j w_j |dq_j| (yaw the shorter way round), and
/// interpolation that is linear in every coordinate except yaw, which turns the shorter way.
class MobileArmSpace : public ob::RealVectorStateSpace {
 public:
  MobileArmSpace(double wx, double wy, double wyaw, std::vector<double> joint_weights)
      : ob::RealVectorStateSpace(static_cast<unsigned int>(3 + joint_weights.size())),
        wx_(wx), wy_(wy), wyaw_(wyaw), wj_(std::move(joint_weights)) {}
  double distance(const ob::State* a, const ob::State* b) const override {
    const auto* p = a->as<StateType>()->values;
    const auto* q = b->as<StateType>()->values;
    const double dx = p[0] - q[0], dy = p[1] - q[1];
    double d = std::sqrt(wx_ * dx * dx + wy_ * dy * dy) + wyaw_ * angleDistance(p[2], q[2]);
    for (std::size_t j = 0; j < wj_.size(); ++j) d += wj_[j] * std::fabs(p[3 + j] - q[3 + j]);
    return d;
  }
  void interpolate(const ob::State* from, const ob::State* to, double t,
                   ob::State* out) const override {
    const auto* p = from->as<StateType>()->values;
    const auto* q = to->as<StateType>()->values;
    auto* r = out->as<StateType>()->values;
    const unsigned int n = getDimension();
    for (unsigned int i = 0; i < n; ++i) r[i] = p[i] + t * (q[i] - p[i]);
    const double dyaw = std::remainder(q[2] - p[2], 2.0 * M_PI);
    r[2] = wrapYaw(p[2] + t * dyaw);
  }
  bool isMetricSpace() const override { return true; }

 private:
  double wx_, wy_, wyaw_;
  std::vector<double> wj_;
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

ConfigurationSpace::ConfigurationSpace(const Robot& robot, const CostWeights& weights,
                                       std::shared_ptr<const KinematicChain> chain)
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
    case RobotKind::kMobileManipulator: {
      PTO_DEMAND(chain != nullptr);
      chain_ = std::move(chain);
      const int dof = chain_->dof();
      dimension_ = 3 + dof;
      joint_weights_ = robot.arm.joint_weights;
      if (joint_weights_.empty()) joint_weights_.assign(static_cast<std::size_t>(dof), kDefaultJointWeight);
      PTO_DEMAND(static_cast<int>(joint_weights_.size()) == dof);
      for (int j = 0; j < dof; ++j) joint_reach_.push_back(chain_->reachBeyond(j));
      footprint_radius_ = chain_->maxRadius();
      rotation_radius_ = chain_->maxRadius();
      ob::RealVectorBounds ab(static_cast<unsigned int>(dimension_));
      ab.setLow(0, bounds_.x_min);
      ab.setHigh(0, bounds_.x_max);
      ab.setLow(1, bounds_.y_min);
      ab.setHigh(1, bounds_.y_max);
      ab.setLow(2, -M_PI);
      ab.setHigh(2, M_PI);
      for (int j = 0; j < dof; ++j) {
        ab.setLow(3 + j, chain_->lowerLimit(j));
        ab.setHigh(3 + j, chain_->upperLimit(j));
      }
      auto s = std::make_shared<MobileArmSpace>(wx, wy, wyaw, joint_weights_);
      s->setBounds(ab);
      space_ = s;
      break;
    }
  }
  space_->setup();
}

void ConfigurationSpace::values(const State* s, double* out) const {
  if (kind_ == RobotKind::kMobileManipulator) {
    const auto* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
    for (int i = 0; i < dimension_; ++i) out[i] = v[i];
    return;
  }
  double x, y, yaw;
  pose2(s, x, y, yaw);
  out[0] = x;
  out[1] = y;
  if (dimension_ > 2) out[2] = yaw;
}

void ConfigurationSpace::fromConfiguration(const Configuration& q, State* out) const {
  PTO_DEMAND(static_cast<int>(q.size()) == dimension_);
  if (kind_ == RobotKind::kMobileManipulator) {
    auto* v = out->as<ob::RealVectorStateSpace::StateType>()->values;
    for (int i = 3; i < dimension_; ++i) v[i] = q[i];
  }
  setPose2(q[0], q[1], dimension_ > 2 ? q[2] : 0.0, out);
}

Configuration ConfigurationSpace::toConfiguration(const State* s) const {
  if (kind_ == RobotKind::kMobileManipulator) {
    Configuration q(static_cast<std::size_t>(dimension_));
    values(s, q.data());
    return q;
  }
  double x, y, yaw;
  pose2(s, x, y, yaw);
  if (dimension_ == 2) return {x, y};
  return {x, y, yaw};
}

void ConfigurationSpace::pose2(const State* s, double& x, double& y, double& yaw) const {
  if (kind_ == RobotKind::kMobileManipulator) {
    const auto* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
    x = v[0];
    y = v[1];
    yaw = v[2];
  } else if (kind_ == RobotKind::kDisk) {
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
  } else if (kind_ == RobotKind::kMobileManipulator) {
    auto* v = out->as<ob::RealVectorStateSpace::StateType>()->values;
    v[0] = x;
    v[1] = y;
    v[2] = wrapYaw(yaw);
  } else {
    auto* se2 = out->as<ob::SE2StateSpace::StateType>();
    se2->setXY(x, y);
    se2->setYaw(wrapYaw(yaw));
  }
}

double ConfigurationSpace::distance(const State* a, const State* b) const {
  return space_->distance(a, b);
}

double ConfigurationSpace::proxyDistance(const State* a, const State* b) const {
  if (kind_ == RobotKind::kDisk || kind_ == RobotKind::kSE2 ||
      kind_ == RobotKind::kMobileManipulator) {
    return space_->distance(a, b);
  }
  // A car's curve is at least as long as the straight line between its end points.
  double ax, ay, ayaw, bx, by, byaw;
  pose2(a, ax, ay, ayaw);
  pose2(b, bx, by, byaw);
  return std::hypot(ax - bx, ay - by);
}

double ConfigurationSpace::lowerBound(const State* a, const State* b) const {
  if (kind_ == RobotKind::kDisk || kind_ == RobotKind::kSE2 ||
      kind_ == RobotKind::kMobileManipulator) {
    return space_->distance(a, b);
  }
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
    case RobotKind::kMobileManipulator: {
      // Every coordinate moves linearly (yaw the shorter way): a point moves at most the base's
      // translation, plus its distance from the base origin times the turn, plus per joint its
      // distance from that joint's axis times the joint's turn (KinematicChain::reachBeyond).
      const auto* p = a->as<ob::RealVectorStateSpace::StateType>()->values;
      const auto* q = b->as<ob::RealVectorStateSpace::StateType>()->values;
      double d = std::hypot(ax - bx, ay - by) + rotation_radius_ * angleDistance(ayaw, byaw);
      for (std::size_t j = 0; j < joint_reach_.size(); ++j) {
        d += joint_reach_[j] * std::fabs(p[3 + j] - q[3 + j]);
      }
      return d;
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
  if (kind_ == RobotKind::kMobileManipulator) {
    auto* v = out->as<ob::RealVectorStateSpace::StateType>()->values;
    for (int j = 0; j < chain_->dof(); ++j) {
      std::uniform_real_distribution<double> uq(chain_->lowerLimit(j), chain_->upperLimit(j));
      v[3 + j] = uq(rng);
    }
  }
  setPose2(x, y, yaw, out);
}

bool ConfigurationSpace::inBounds(const State* s) const {
  double x, y, yaw;
  pose2(s, x, y, yaw);
  if (!(x >= bounds_.x_min && x <= bounds_.x_max && y >= bounds_.y_min && y <= bounds_.y_max)) {
    return false;
  }
  if (kind_ == RobotKind::kMobileManipulator) {
    const auto* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
    for (int j = 0; j < chain_->dof(); ++j) {
      if (!(v[3 + j] >= chain_->lowerLimit(j) && v[3 + j] <= chain_->upperLimit(j))) return false;
    }
  }
  return true;
}

double ConfigurationSpace::measure() const {
  const double area = (bounds_.x_max - bounds_.x_min) * (bounds_.y_max - bounds_.y_min);
  double m = dimension_ > 2 ? area * 2.0 * M_PI : area;
  if (kind_ == RobotKind::kMobileManipulator) {
    for (int j = 0; j < chain_->dof(); ++j) m *= chain_->upperLimit(j) - chain_->lowerLimit(j);
  }
  return m;
}

}  // namespace pto::core
