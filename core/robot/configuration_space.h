#pragma once

#include <memory>
#include <random>
#include <vector>

#include <ompl/base/StateSpace.h>

#include "pto/core/robot/kinematic_chain.h"
#include "pto/core/robot/robot_model.h"
#include "pto/core/world/configuration.h"
#include "pto/core/world/scene.h"

namespace pto::core {

/// The robot's configuration space, as the planner's components use it: a thin handle on the
/// robot's RobotModel (robot_model.h, which answers everything per kind: OMPL space, metric,
/// motions, sweep bounds, forward kinematics, camera pose) plus the conversions to and from
/// Configuration. A State is an OMPL state of `space()`. Distance and interpolation are const and
/// thread safe; sampling takes the caller's generator.
class ConfigurationSpace {
 public:
  using State = ompl::base::State;

  /// `chain`: the arm of a kMobileManipulator (required for that kind, ignored otherwise).
  ConfigurationSpace(const Robot& robot, const CostWeights& weights,
                     std::shared_ptr<const KinematicChain> chain = nullptr);
  explicit ConfigurationSpace(std::shared_ptr<const RobotModel> model);
  ConfigurationSpace(const ConfigurationSpace&) = delete;
  ConfigurationSpace& operator=(const ConfigurationSpace&) = delete;

  /// The robot model behind the space (shared, immutable).
  [[nodiscard]] const RobotModel& model() const { return *model_; }
  [[nodiscard]] const std::shared_ptr<const RobotModel>& sharedModel() const { return model_; }

  [[nodiscard]] RobotKind kind() const { return model_->kind(); }
  [[nodiscard]] int dimension() const { return model_->dimension(); }
  [[nodiscard]] const ompl::base::StateSpacePtr& space() const { return model_->space(); }
  /// True when distance(a, b) == distance(b, a) and the motion b -> a is the reverse of a -> b.
  [[nodiscard]] bool symmetric() const { return model_->symmetric(); }

  [[nodiscard]] State* allocState() const { return model_->allocState(); }
  void freeState(State* s) const { model_->freeState(s); }
  void copyState(State* to, const State* from) const { space()->copyState(to, from); }
  void fromConfiguration(const Configuration& q, State* out) const;
  [[nodiscard]] Configuration toConfiguration(const State* s) const;
  /// x, y and yaw (0 for disk robots) of a state.
  void pose2(const State* s, double& x, double& y, double& yaw) const {
    model_->pose2(s, x, y, yaw);
  }
  void setPose2(double x, double y, double yaw, State* out) const {
    model_->setPose2(x, y, yaw, out);
  }

  /// RobotModel::distance, proxyDistance, lowerBound and sweepBound.
  [[nodiscard]] double distance(const State* a, const State* b) const {
    return model_->distance(a, b);
  }
  [[nodiscard]] double proxyDistance(const State* a, const State* b) const {
    return model_->proxyDistance(a, b);
  }
  [[nodiscard]] double lowerBound(const State* a, const State* b) const {
    return model_->lowerBound(a, b);
  }
  [[nodiscard]] double sweepBound(const State* a, const State* b) const {
    return model_->sweepBound(a, b);
  }
  [[nodiscard]] double sweepBound(const State* a, const State* b, double length) const {
    return model_->sweepBound(a, b, length);
  }

  /// Interpolation along one motion (RobotModel::motion: a car's curve is solved once here).
  class Motion {
   public:
    Motion(const ConfigurationSpace& space, const State* from, const State* to)
        : path_(space.model().motion(from, to)) {}
    /// The state at fraction t in [0, 1] of the motion.
    void at(double t, State* out) { path_->at(t, out); }
    /// The motion's cost: distance(from, to), computed once.
    [[nodiscard]] double length() const { return path_->length(); }

   private:
    std::unique_ptr<RobotModel::MotionPath> path_;
  };

  void sampleUniform(std::mt19937_64& rng, State* out) const { model_->sampleUniform(rng, out); }
  [[nodiscard]] bool inBounds(const State* s) const { return model_->inBounds(s); }
  /// Lebesgue measure of the space (area times 2 pi where yaw is a coordinate).
  [[nodiscard]] double measure() const { return model_->measure(); }
  /// RobotModel::footprintRadius.
  [[nodiscard]] double footprintRadius() const { return model_->footprintRadius(); }

  /// Mobile manipulator: the arm (null for other kinds), and the metric weight of joint j.
  [[nodiscard]] const std::shared_ptr<const KinematicChain>& chain() const {
    return model_->chain();
  }
  [[nodiscard]] double jointWeight(int j) const { return model_->jointWeight(j); }
  /// The configuration's coordinates (dimension() values) of a state, without allocating.
  void values(const State* s, double* out) const { model_->values(s, out); }

 private:
  std::shared_ptr<const RobotModel> model_;
};

}  // namespace pto::core
