#include "pto/core/robot/configuration_space.h"

#include "pto/core/base/check.h"
#include "pto/core/robot/robot_model_factory.h"

namespace pto::core {

ConfigurationSpace::ConfigurationSpace(const Robot& robot, const CostWeights& weights,
                                       std::shared_ptr<const KinematicChain> chain)
    : ConfigurationSpace(makeRobotModel(robot, weights, std::move(chain))) {}

ConfigurationSpace::ConfigurationSpace(std::shared_ptr<const RobotModel> model)
    : model_(std::move(model)) {
  PTO_DEMAND(model_ != nullptr);
}

void ConfigurationSpace::fromConfiguration(const Configuration& q, State* out) const {
  PTO_DEMAND(static_cast<int>(q.size()) == dimension());
  model_->setValues(q.data(), out);
}

Configuration ConfigurationSpace::toConfiguration(const State* s) const {
  Configuration q(static_cast<std::size_t>(dimension()));
  model_->values(s, q.data());
  return q;
}

}  // namespace pto::core
