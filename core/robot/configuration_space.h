#pragma once

#include <memory>
#include <random>
#include <vector>

#include <ompl/base/StateSpace.h>

#include "pto/core/robot/kinematic_chain.h"
#include "pto/core/world/configuration.h"
#include "pto/core/world/scene.h"

namespace pto::core {

/// The robot's configuration space on top of an OMPL state space (R^2, SE(2), Reeds-Shepp or
/// Dubins): the space's own distance and interpolation, seeded uniform sampling, and the bounds
/// the clearance-based motion checks need. A State is an OMPL state of `space()`.
/// Distance and interpolation are const and thread safe; sampling takes the caller's generator.
class ConfigurationSpace {
 public:
  using State = ompl::base::State;

  /// `chain`: the arm of a kMobileManipulator (required for that kind, ignored otherwise).
  ConfigurationSpace(const Robot& robot, const CostWeights& weights,
                     std::shared_ptr<const KinematicChain> chain = nullptr);
  ConfigurationSpace(const ConfigurationSpace&) = delete;
  ConfigurationSpace& operator=(const ConfigurationSpace&) = delete;

  [[nodiscard]] RobotKind kind() const { return kind_; }
  [[nodiscard]] int dimension() const { return dimension_; }
  [[nodiscard]] const ompl::base::StateSpacePtr& space() const { return space_; }
  /// True when distance(a, b) == distance(b, a) and the motion b -> a is the reverse of a -> b.
  [[nodiscard]] bool symmetric() const { return kind_ != RobotKind::kDubins; }

  [[nodiscard]] State* allocState() const { return space_->allocState(); }
  void freeState(State* s) const { space_->freeState(s); }
  void copyState(State* to, const State* from) const { space_->copyState(to, from); }
  void fromConfiguration(const Configuration& q, State* out) const;
  [[nodiscard]] Configuration toConfiguration(const State* s) const;
  /// x, y and yaw (0 for disk robots) of a state.
  void pose2(const State* s, double& x, double& y, double& yaw) const;
  void setPose2(double x, double y, double yaw, State* out) const;

  /// Cost of the motion from a to b: the (weighted) metric, or the car's curve length.
  [[nodiscard]] double distance(const State* a, const State* b) const;
  /// A symmetric metric that is never larger than distance(a, b) nor distance(b, a): used for
  /// nearest-neighbour queries, whose candidates are then filtered by the exact distance.
  [[nodiscard]] double proxyDistance(const State* a, const State* b) const;
  /// A cheap lower bound on distance(a, b) (for a car: the straight line, and the turning its
  /// curve must do, turning radius times the heading change).
  [[nodiscard]] double lowerBound(const State* a, const State* b) const;
  /// Upper bound on how far the robot's occupied set moves along the motion a -> b: the largest
  /// displacement of a footprint point, where a disk centred on the reference point that turns
  /// in place does not move at all.
  [[nodiscard]] double sweepBound(const State* a, const State* b) const;
  /// The same, given the motion's length (saves solving a car's curve again).
  [[nodiscard]] double sweepBound(const State* a, const State* b, double length) const;

  /// Interpolation along one motion; computes a car's curve once for many calls.
  class Motion {
   public:
    Motion(const ConfigurationSpace& space, const State* from, const State* to);
    ~Motion();
    Motion(const Motion&) = delete;
    Motion& operator=(const Motion&) = delete;
    /// The state at fraction t in [0, 1] of the motion.
    void at(double t, State* out);
    /// The motion's cost: distance(from, to), computed once (a car's curve is solved here).
    [[nodiscard]] double length() const { return length_; }

   private:
    const ConfigurationSpace& space_;
    const State* from_;
    const State* to_;
    void* curve_ = nullptr;  // ReedsSheppPath or DubinsPath for cars
    double length_ = 0.0;
  };

  void sampleUniform(std::mt19937_64& rng, State* out) const;
  [[nodiscard]] bool inBounds(const State* s) const;
  /// Lebesgue measure of the space (area times 2 pi where yaw is a coordinate).
  [[nodiscard]] double measure() const;
  /// Largest distance from the reference point to a point of the footprint (2-D; for a mobile
  /// manipulator: of any point of the robot in any configuration, 3-D).
  [[nodiscard]] double footprintRadius() const { return footprint_radius_; }

  /// Mobile manipulator: the arm (null for other kinds), and the metric weight of joint j.
  [[nodiscard]] const std::shared_ptr<const KinematicChain>& chain() const { return chain_; }
  [[nodiscard]] double jointWeight(int j) const { return joint_weights_[j]; }
  /// The configuration's coordinates (dimension() values) of a state, without allocating.
  void values(const State* s, double* out) const;

 private:
  RobotKind kind_;
  int dimension_;
  Bounds2 bounds_;
  double turning_radius_;
  double footprint_radius_;
  double rotation_radius_;
  ompl::base::StateSpacePtr space_;
  std::shared_ptr<const KinematicChain> chain_;
  std::vector<double> joint_weights_;
  std::vector<double> joint_reach_;  // KinematicChain::reachBeyond per joint
};

}  // namespace pto::core
