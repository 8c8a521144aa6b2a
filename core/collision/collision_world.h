#pragma once

#include <memory>
#include <vector>

#include "pto/core/collision/collision_checker.h"
#include "pto/core/robot/configuration_space.h"
#include "pto/core/world/hypothesis_set.h"
#include "pto/core/world/hypothesis_space.h"
#include "pto/core/robot/kinematic_chain.h"
#include "pto/core/world/scene.h"

namespace pto::core {

class SelfCollision;

/// Collision checking with hypothesis masks. The static geometry is checked once, and each
/// uncertain object's state geometry once; a colliding state geometry removes the hypotheses in
/// which the object is in that state. So a check costs one query per geometry, never one full
/// check per hypothesis, and any number of hypotheses is handled.
///
/// Motions are checked by clearance stepping: at each visited state the distance to every
/// geometry still relevant bounds how far the robot can move before it could touch it, and the
/// next state is that far along (never less than `resolution`).
///
/// FCL stays behind this interface. Not thread safe (it owns the robot's collision object):
/// make one per planner. Construction is cheap.
class CollisionWorld final : public CollisionChecker {
 public:
  /// `chain`: the arm of a kMobileManipulator (required for that kind; its links are the
  /// robot's body, and they are checked against each other too).
  CollisionWorld(const Scene& scene, const HypothesisSpace& hypotheses,
                 std::shared_ptr<const KinematicChain> chain = nullptr);
  ~CollisionWorld() override;
  CollisionWorld(const CollisionWorld&) = delete;
  CollisionWorld& operator=(const CollisionWorld&) = delete;

  /// Hypotheses in which the robot at pose (x, y, yaw) touches nothing (empty if it touches a
  /// static obstacle). Mobile robots and cars only (an arm needs its joints: stateMask).
  [[nodiscard]] HypothesisSet poseMask(double x, double y, double yaw);
  /// The same for any state of `space` (an arm's links at its joints; empty when the arm
  /// touches itself).
  [[nodiscard]] HypothesisSet stateMask(const ConfigurationSpace& space,
                                        const ConfigurationSpace::State* s) override;

  /// Lower bounds on the distance from the robot at a pose to the static world and to each
  /// uncertain object's state solid (0 where it touches). A motion whose sweep is shorter than
  /// the sum of its end states' clearances to a geometry cannot touch that geometry.
  using Clearance = CollisionClearance;
  [[nodiscard]] Clearance poseClearance(double x, double y, double yaw);
  /// The same for any state; for an arm the static clearance also holds half the distance
  /// between its links (two links close in by at most twice any point's displacement).
  [[nodiscard]] Clearance stateClearance(const ConfigurationSpace& space,
                                         const ConfigurationSpace::State* s) override;

  /// Hypotheses in which the whole motion is free, given `endpoints`, the hypotheses in which
  /// both end states are free (the end states themselves are not checked again). `sweep` bounds
  /// the displacement of any robot point over the whole motion. With the end states'
  /// clearances, geometries that the motion provably cannot reach are skipped.
  [[nodiscard]] HypothesisSet motionMask(const ConfigurationSpace& space,
                                         ConfigurationSpace::Motion& motion, double sweep,
                                         const HypothesisSet& endpoints, double resolution,
                                         const Clearance* from = nullptr,
                                         const Clearance* to = nullptr) override;

  using Stats = CollisionStats;
  [[nodiscard]] const Stats& stats() const override { return stats_; }

  /// True when the robot at the pose collides with a solid of `solids` (an independent check:
  /// used by tests and the trajectory checker, not by the planner).
  [[nodiscard]] static bool collides(const Robot& robot, const std::vector<Solid>& solids, double x,
                                     double y, double yaw);
  /// The same at a configuration of any robot kind (an arm also against itself, with `self`
  /// when given: building one costs milliseconds, so callers that check many keep one).
  [[nodiscard]] static bool collides(const Robot& robot,
                                     const std::shared_ptr<const KinematicChain>& chain,
                                     const std::vector<Solid>& solids, const Configuration& q,
                                     SelfCollision* self = nullptr);

 private:
  HypothesisSet maskHere();      // the mask where the robot was last placed
  Clearance clearanceHere();     // the clearance there

  struct Impl;
  std::unique_ptr<Impl> impl_;
  // Scratch state for motion checks, of the OMPL space last passed to motionMask (held, so that
  // the state can be freed whatever outlives what).
  ompl::base::StateSpacePtr scratch_space_;
  ConfigurationSpace::State* scratch_ = nullptr;
  Stats stats_;
};

}  // namespace pto::core
