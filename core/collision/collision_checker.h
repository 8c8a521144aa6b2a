#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "pto/core/robot/configuration_space.h"
#include "pto/core/robot/kinematic_chain.h"
#include "pto/core/world/hypothesis_set.h"
#include "pto/core/world/hypothesis_space.h"
#include "pto/core/world/scene.h"

namespace pto::core {

/// Lower bounds on the distance from the robot at a state to the static world and to each
/// uncertain object's state solid (0 where it touches), in the order of the scene's objects,
/// their states and their solids. A motion whose sweep is shorter than the sum of its end states'
/// clearances to a geometry cannot touch that geometry. Values are capped (a checker measures
/// up to some distance).
struct CollisionClearance {
  float static_distance = 0.0F;
  std::vector<float> solids;
  /// Optional, for checkers that step the robot's parts separately (SPHERES on an arm): per
  /// part its own lower bound (SphereChecker: per link its distance to the static world, then
  /// per checked link pair the pair's gap). Empty when not measured.
  std::vector<float> parts;
};

/// Counters for benchmarks and tests.
struct CollisionStats {
  std::uint64_t pose_checks = 0;
  std::uint64_t distance_queries = 0;
  std::uint64_t motion_checks = 0;
  std::uint64_t motion_states = 0;
  std::uint64_t motions_skipped = 0;  ///< decided by the end states' clearances alone
};

/// The collision queries of the planner, the shortcutter and the benchmarks, with hypothesis
/// masks: a state's or motion's answer is the set of hypotheses in which it is free. Two
/// implementations: CollisionWorld (FCL on the exact primitives, planner option
/// collision_checker = EXACT) and SphereChecker (conservative sphere models, SIMD; SPHERES).
/// Both are conservative where it matters: a state or motion called free in a hypothesis is free
/// there on the exact primitives.
///
/// Not thread safe (implementations keep scratch state): one per planner.
class CollisionChecker {
 public:
  using Clearance = CollisionClearance;
  using Stats = CollisionStats;

  virtual ~CollisionChecker() = default;

  /// Hypotheses in which the robot at state `s` of `space` touches nothing (empty when it touches
  /// a static obstacle or itself).
  [[nodiscard]] virtual HypothesisSet stateMask(const ConfigurationSpace& space,
                                                const ConfigurationSpace::State* s) = 0;
  /// Clearances at a state (see CollisionClearance; for an arm the static clearance also holds
  /// half the distance between its checked link pairs).
  [[nodiscard]] virtual Clearance stateClearance(const ConfigurationSpace& space,
                                                 const ConfigurationSpace::State* s) = 0;
  /// Hypotheses in which the whole motion is free, given `endpoints`, the hypotheses in which
  /// both end states are free (the end states are not checked again). `sweep` bounds the
  /// displacement of any robot point over the motion; `resolution` is the planner's
  /// collision_resolution; `from`/`to` are the end states' clearances from stateClearance of
  /// the same checker, when known.
  [[nodiscard]] virtual HypothesisSet motionMask(const ConfigurationSpace& space,
                                                 ConfigurationSpace::Motion& motion, double sweep,
                                                 const HypothesisSet& endpoints, double resolution,
                                                 const Clearance* from = nullptr,
                                                 const Clearance* to = nullptr) = 0;
  [[nodiscard]] virtual const Stats& stats() const = 0;
  /// How far (metres, horizontally) from a state's reference point (its x, y) geometry can be
  /// and still change an answer of this checker: stateMask and stateClearance at the state
  /// (`sweep` 0), or motionMask over a motion of sweep `sweep` (its bound on any robot point's
  /// displacement) that starts or ends there, whose robot is within `sweep` of those ends. The
  /// checker's model of the body, the clearance cap and how far the motion's steps look, all
  /// included. Planner::rebaseFrom checks again only what geometry that changed could reach.
  [[nodiscard]] virtual double reach(const ConfigurationSpace& space, double sweep) const = 0;
  /// The error allowance every answer takes off (metres; 0 for a checker that needs none). It
  /// may depend on the whole world (SphereChecker: on its extent), so answers made with another
  /// precision are not reused (Planner::rebaseFrom checks everything again).
  [[nodiscard]] virtual double precision() const = 0;
};

/// The start of a motion check, one rule for the checkers that use it: whether the static world
/// must be checked, and into `active` the state solids k < `count` whose hypotheses
/// (`hypotheses(k)`) meet `mask` and that the end states' clearances (`from`, `to`; null: not
/// known) do not prove out of reach. A state at fraction t of a motion is within t * sweep of
/// `from` and (1 - t) * sweep of `to`, so a geometry whose two end clearances add up to more than
/// `reach` (the sweep, plus twice what the checker keeps from geometry, plus the clearances'
/// rounding) keeps more than that from every state of the motion.
template <class Hypotheses>
bool motionReach(const CollisionClearance* from, const CollisionClearance* to, double reach,
                 const HypothesisSet& mask, int count, const Hypotheses& hypotheses,
                 std::vector<int>& active) {
  const bool have = from != nullptr && to != nullptr;
  active.clear();
  for (int k = 0; k < count; ++k) {
    if (!hypotheses(k).intersects(mask)) continue;
    if (have && static_cast<double>(from->solids[k]) + to->solids[k] > reach) continue;
    active.push_back(k);
  }
  return !have || static_cast<double>(from->static_distance) + to->static_distance <= reach;
}

/// The checker the scene's planner options select (PlannerOptions::collision_checker).
/// `chain`: the arm of a kMobileManipulator (required for that kind).
[[nodiscard]] std::unique_ptr<CollisionChecker> makeCollisionChecker(
    const Scene& scene, const HypothesisSpace& hypotheses,
    std::shared_ptr<const KinematicChain> chain = nullptr);

}  // namespace pto::core
