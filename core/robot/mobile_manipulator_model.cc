#include "pto/core/robot/mobile_manipulator_model.h"

#include <cmath>

#include <ompl/base/spaces/RealVectorStateSpace.h>

#include "pto/core/base/check.h"

namespace pto::core {
namespace ob = ompl::base;
namespace {

constexpr double kDefaultYawWeight = 0.5;
constexpr double kDefaultJointWeight = 0.5;

/// (x, y, yaw, q_1 .. q_n) in one real vector, with the arm's metric and interpolation.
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

const double* coordinates(const ob::State* s) {
  return s->as<ob::RealVectorStateSpace::StateType>()->values;
}
double* coordinates(ob::State* s) { return s->as<ob::RealVectorStateSpace::StateType>()->values; }

double weight(const CostWeights& w, std::size_t i, double fallback) {
  return w.dimension_weights.size() > i ? w.dimension_weights[i] : fallback;
}

int dimensionOf(const std::shared_ptr<const KinematicChain>& chain) {
  PTO_DEMAND(chain != nullptr);
  return configurationDimension(RobotKind::kMobileManipulator) + chain->dof();
}

}  // namespace

MobileManipulatorModel::MobileManipulatorModel(const Robot& robot, const CostWeights& weights,
                                               std::shared_ptr<const KinematicChain> chain)
    : RobotModel(robot, dimensionOf(chain), true),
      chain_(std::move(chain)),
      wx_(weight(weights, 0, 1.0)),
      wy_(weight(weights, 1, 1.0)),
      wyaw_(weight(weights, 2, kDefaultYawWeight)),
      joint_weights_(robot.arm.joint_weights) {
  const int dof = chain_->dof();
  if (joint_weights_.empty()) {
    joint_weights_.assign(static_cast<std::size_t>(dof), kDefaultJointWeight);
  }
  PTO_DEMAND(static_cast<int>(joint_weights_.size()) == dof);
  for (int j = 0; j < dof; ++j) joint_reach_.push_back(chain_->reachBeyond(j));
  setReach(chain_->maxRadius(), chain_->maxRadius());
  const std::vector<Sensor> sensors = robotSensors(robot);
  for (std::size_t k = 0; k < sensors.size(); ++k) {
    setSensorBody(static_cast<int>(k), chain_->linkIndex(sensors[k].link));
  }
  ob::RealVectorBounds b(static_cast<unsigned int>(dimension()));
  b.setLow(0, bounds().x_min);
  b.setHigh(0, bounds().x_max);
  b.setLow(1, bounds().y_min);
  b.setHigh(1, bounds().y_max);
  b.setLow(2, -M_PI);
  b.setHigh(2, M_PI);
  for (int j = 0; j < dof; ++j) {
    b.setLow(3 + j, chain_->lowerLimit(j));
    b.setHigh(3 + j, chain_->upperLimit(j));
  }
  auto s = std::make_shared<MobileArmSpace>(wx_, wy_, wyaw_, joint_weights_);
  s->setBounds(b);
  setSpace(s);
}

void MobileManipulatorModel::setSensorBody(int sensor, int link) {
  PTO_DEMAND(link >= 0);  // the validator checked the name
  // The sensor's rigid body: up from its link while the joint above is fixed, then every
  // link hanging below that root through fixed joints only (parents precede children).
  const KinematicChain& c = *chain_;
  int root = link;
  while (c.parentLink(root) >= 0 && c.jointTypeOfLink(root) == KinematicChain::JointType::kFixed) {
    root = c.parentLink(root);
  }
  std::vector<char> body(static_cast<std::size_t>(c.linkCount()), 0);
  body[root] = 1;
  for (int l = 0; l < c.linkCount(); ++l) {
    const int p = c.parentLink(l);
    if (p >= 0 && body[p] && c.jointTypeOfLink(l) == KinematicChain::JointType::kFixed) body[l] = 1;
  }
  setSensorLink(sensor, link, std::move(body));
}

void MobileManipulatorModel::values(const State* s, double* out) const {
  const double* v = coordinates(s);
  for (int i = 0; i < dimension(); ++i) out[i] = v[i];
}

void MobileManipulatorModel::setValues(const double* q, State* out) const {
  double* v = coordinates(out);
  for (int i = 3; i < dimension(); ++i) v[i] = q[i];
  setPose2(q[0], q[1], q[2], out);
}

void MobileManipulatorModel::pose2(const State* s, double& x, double& y, double& yaw) const {
  const double* v = coordinates(s);
  x = v[0];
  y = v[1];
  yaw = v[2];
}

void MobileManipulatorModel::setPose2(double x, double y, double yaw, State* out) const {
  double* v = coordinates(out);
  v[0] = x;
  v[1] = y;
  v[2] = wrapYaw(yaw);
}

double MobileManipulatorModel::sweepBound(const State* a, const State* b,
                                          double /*length*/) const {
  const double* p = coordinates(a);
  const double* q = coordinates(b);
  double d = std::hypot(p[0] - q[0], p[1] - q[1]) + rotationRadius() * angleDistance(p[2], q[2]);
  for (std::size_t j = 0; j < joint_reach_.size(); ++j) {
    d += joint_reach_[j] * std::fabs(p[3 + j] - q[3 + j]);
  }
  return d;
}

void MobileManipulatorModel::sampleJoints(std::mt19937_64& rng, State* out) const {
  double* v = coordinates(out);
  for (int j = 0; j < chain_->dof(); ++j) {
    std::uniform_real_distribution<double> uq(chain_->lowerLimit(j), chain_->upperLimit(j));
    v[3 + j] = uq(rng);
  }
}

bool MobileManipulatorModel::inBounds(const State* s) const {
  if (!RobotModel::inBounds(s)) return false;
  const double* v = coordinates(s);
  for (int j = 0; j < chain_->dof(); ++j) {
    if (!(v[3 + j] >= chain_->lowerLimit(j) && v[3 + j] <= chain_->upperLimit(j))) return false;
  }
  return true;
}

double MobileManipulatorModel::measure() const {
  double m = RobotModel::measure();
  for (int j = 0; j < chain_->dof(); ++j) m *= chain_->upperLimit(j) - chain_->lowerLimit(j);
  return m;
}

double MobileManipulatorModel::unitBallVolume() const {
  // {||p||_w + wyaw |dyaw| + sum_j w_j |dq_j| <= 1}: for a sum of norms over components of
  // dimensions d_i with unit balls of volume V_i, the volume is prod(V_i d_i!) / D!.
  double v = (M_PI / std::sqrt(wx_ * wy_)) * 2.0;  // plane: V = pi / sqrt(wx wy), 2! = 2
  v *= std::min(2.0 / wyaw_, 2.0 * M_PI);          // yaw: a segment, capped at the full turn
  for (double w : joint_weights_) v *= 2.0 / w;
  return v / std::tgamma(static_cast<double>(dimension()) + 1.0);
}

void MobileManipulatorModel::linkPoses(const double* q, Eigen::Isometry3d* out) const {
  chain_->forward(planarPose(q[0], q[1], q[2]), q + 3, out);
}

}  // namespace pto::core
