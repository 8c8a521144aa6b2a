#pragma once

#include <memory>
#include <vector>

#include "pto/core/collision/collision_checker.h"
#include "pto/core/collision/scratch_state.h"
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
/// Motions are checked by clearance stepping, a proof rather than a sample: at each visited
/// state the distance to every geometry still relevant bounds how far the robot can move before
/// it could come closer than the safety margin (PlannerOptions::safety_margin, 0 by default), and
/// the next state is that far along the motion's sweep bound, so the balls about the visited
/// states cover the whole motion. A step is never longer than the clearance it was decided on
/// (less an allowance of 1e-4 m for FCL's distance error, twice); where a geometry leaves less
/// than 1e-4 m to step, the motion is not provably free of it and is rejected in its hypotheses.
/// So an accepted motion keeps at least the margin (plus 1e-4 m, given FCL's error below that)
/// from everything in its mask's hypotheses; states keep the margin (touch nothing, with none).
/// The margin is kept from obstacles and object solids; an arm's links keep off each other.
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
  /// the displacement of any robot point over the whole motion, and the displacement between
  /// fractions t and t' of it by |t - t'| times `sweep` (ConfigurationSpace::sweepBound). With
  /// the end states' clearances, geometries that the motion provably cannot reach are skipped.
  /// `resolution` is not used by this checker (clearance stepping needs none); it is kept for
  /// checkers that step at a fixed resolution.
  [[nodiscard]] HypothesisSet motionMask(const ConfigurationSpace& space,
                                         ConfigurationSpace::Motion& motion, double sweep,
                                         const HypothesisSet& endpoints, double resolution,
                                         const Clearance* from = nullptr,
                                         const Clearance* to = nullptr) override;

  using Stats = CollisionStats;
  [[nodiscard]] const Stats& stats() const override { return stats_; }
  [[nodiscard]] double reach(const ConfigurationSpace& space, double sweep) const override;
  [[nodiscard]] double precision() const override { return 0.0; }

 private:
  HypothesisSet maskHere();      // the mask where the robot was last placed
  Clearance clearanceHere();     // the clearance there

  struct Impl;
  std::unique_ptr<Impl> impl_;
  // Scratch state for motion checks, of the OMPL space last passed to motionMask (held, so that
  // the state can be freed whatever outlives what).
  ScratchState scratch_;  // the state motions are stepped in
  Stats stats_;
};

}  // namespace pto::core
