#pragma once

#include <memory>
#include <vector>

#include "pto/core/robot/kinematic_chain.h"
#include "pto/core/world/configuration.h"
#include "pto/core/world/hypothesis_space.h"
#include "pto/core/world/scene.h"

namespace pto::core {

class SelfCollision;

/// An independent collision oracle for one world (the solids of one hypothesis): plain FCL calls
/// on the robot's exact primitives (the footprint prism, or every link shape of an arm and the
/// arm against itself), one per solid, without broad phase, masks or the planner's bounds. It
/// shares nothing with CollisionWorld but the conversion of shapes to FCL primitives. For tests,
/// benchmarks and the tree checker; not part of the planner. Not thread safe (it keeps the
/// arm's pose): make one per thread. Construction builds one FCL object per solid (and, for an
/// arm, a SelfCollision: milliseconds).
class ReferenceCollision {
 public:
  /// `chain`: the arm of a kMobileManipulator (required for that kind, ignored otherwise).
  /// `self`: that arm's SelfCollision to use (kept by the caller) instead of building one.
  ReferenceCollision(const Robot& robot, std::shared_ptr<const KinematicChain> chain,
                     const std::vector<Solid>& solids, SelfCollision* self = nullptr);
  ~ReferenceCollision();
  ReferenceCollision(const ReferenceCollision&) = delete;
  ReferenceCollision& operator=(const ReferenceCollision&) = delete;

  /// True when the robot at `q` touches a solid (or, an arm, itself).
  [[nodiscard]] bool collides(const Configuration& q);

  /// At `q`: the distance from the robot to the nearest solid, and half the distance between the
  /// arm's checked link pairs (infinite for other kinds; two links close in by at most twice the
  /// displacement of any point), each measured up to `cap` (a result is at most `cap`). FCL's
  /// distances (libccd GJK); 0 or less where they touch.
  struct Clearance {
    double world = 0.0;
    double self = 0.0;
  };
  [[nodiscard]] Clearance clearance(const Configuration& q, double cap);

  /// clearance(q, cap) along a motion: the same bounds, with fewer FCL queries. Each (robot
  /// primitive, solid) pair keeps a lower bound on its distance from the previous call (its FCL
  /// distance then, less `moved`: how far any robot point can have moved since that call, in
  /// metres), and a pair whose bound is already no nearer than the running minimum is not asked
  /// again. So every solid is at least world - FCL's error away, as with clearance(). `moved` <
  /// 0 starts a new motion (no bounds kept). The arm's self distance is measured as in
  /// clearance().
  [[nodiscard]] Clearance clearanceAlong(const Configuration& q, double cap, double moved);

  /// One-off checks (build the world for the call): the robot at a pose (planar kinds), and at
  /// a configuration of any kind (an arm also against itself, with `self` when given: building
  /// one costs milliseconds, so callers that check many keep one).
  [[nodiscard]] static bool collides(const Robot& robot, const std::vector<Solid>& solids, double x,
                                     double y, double yaw);
  [[nodiscard]] static bool collides(const Robot& robot,
                                     const std::shared_ptr<const KinematicChain>& chain,
                                     const std::vector<Solid>& solids, const Configuration& q,
                                     SelfCollision* self = nullptr);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Hypothesis h's world: the static obstacles plus the solids of every object's state in h.
[[nodiscard]] std::vector<Solid> hypothesisWorld(const Scene& scene,
                                                 const HypothesisSpace& hypotheses, int h);

}  // namespace pto::core
