#pragma once

#include <vector>

#include "pto/core/collision/collision_checker.h"
#include "pto/core/collision/scratch_state.h"
#include "pto/core/world/hypothesis_set.h"
#include "pto/core/world/hypothesis_space.h"
#include "pto/core/world/scene.h"

namespace pto::core {

/// The exact collision checker of planar robots (planner option collision_checker = FOOTPRINT):
/// the robot's footprint prism (a disk or a box turned by the robot's yaw, from z = 0 to its
/// height) against each solid, with closed-form distances in double precision.
///
/// Both the prism and every solid that is turned about the vertical only (roll = pitch = 0: a
/// box, an upright cylinder) are products of a convex floor-plan shape (a rectangle or a disk)
/// and a height interval, so their distance is exactly sqrt(d_plan^2 + d_height^2): d_plan the
/// distance between the floor-plan shapes (rectangle-rectangle: 0 when no separating axis of the
/// two exists, else the least distance of a corner of one to the other; a disk's centre to a
/// rectangle or disk, less its radius), d_height the gap between the height intervals. A sphere
/// is exact too (its centre's distance to the prism, less its radius). Any other solid (a tilted
/// box or cylinder) is replaced by its axis-aligned bounding box, which contains it: a lower
/// bound, so conservative, and loose only for such solids.
///
/// States: free where every distance exceeds the safety margin (PlannerOptions::safety_margin)
/// by kStateSlack. Motions: clearance stepping as CollisionWorld (EXACT) does it, with no
/// unchecked step: at each visited state the next is (distance - margin - kKeep) along the
/// motion's sweep bound, so every state of an accepted motion keeps margin + kKeep from every
/// solid of its hypotheses; a solid that leaves less than kMinStep is hit (its hypotheses are
/// removed; a static solid: the motion is not free).
///
/// Not thread safe (scratch state): one per planner.
class FootprintChecker final : public CollisionChecker {
 public:
  /// How much a state's distances must exceed the margin (metres; covers rounding).
  static constexpr double kStateSlack = 1e-6;
  /// Kept beyond the margin along motions (metres): an independent checker with its own small
  /// error (the tree checker's FCL) still proves an accepted motion free.
  static constexpr double kKeep = 1e-4;
  /// The shortest step (metres of sweep): less room than this is a hit.
  static constexpr double kMinStep = 1e-4;
  /// End-state clearances are measured up to this distance (metres).
  static constexpr double kClearanceCap = 3.0;

  /// `scene.robot` must be a planar kind (not kMobileManipulator).
  FootprintChecker(const Scene& scene, const HypothesisSpace& hypotheses);
  ~FootprintChecker() override;
  FootprintChecker(const FootprintChecker&) = delete;
  FootprintChecker& operator=(const FootprintChecker&) = delete;

  [[nodiscard]] HypothesisSet stateMask(const ConfigurationSpace& space,
                                        const ConfigurationSpace::State* s) override;
  [[nodiscard]] Clearance stateClearance(const ConfigurationSpace& space,
                                         const ConfigurationSpace::State* s) override;
  [[nodiscard]] HypothesisSet motionMask(const ConfigurationSpace& space,
                                         ConfigurationSpace::Motion& motion, double sweep,
                                         const HypothesisSet& endpoints, double resolution,
                                         const Clearance* from = nullptr,
                                         const Clearance* to = nullptr) override;
  [[nodiscard]] const Stats& stats() const override { return stats_; }
  [[nodiscard]] double reach(const ConfigurationSpace& space, double sweep) const override;
  /// 0: the answers are in double precision with fixed allowances (kKeep, kStateSlack), which
  /// do not depend on the world.
  [[nodiscard]] double precision() const override { return 0.0; }

  /// The distance from the footprint prism at pose (x, y, yaw) to solid `solid` of the scene
  /// (obstacles first, then the objects' state solids in order), metres, 0 when they touch; a
  /// lower bound (exact for upright solids), for tests.
  [[nodiscard]] double distance(double x, double y, double yaw, int solid);

 private:
  /// A solid as the checker sees it: a floor-plan rectangle (centre, unit x axis, half sizes)
  /// or disk (centre, radius; hx = hy = 0), and a height interval.
  struct Plan {
    double cx = 0.0, cy = 0.0;
    double ux = 1.0, uy = 0.0;  // rectangle's x axis
    double hx = 0.0, hy = 0.0;  // rectangle half sizes
    double radius = 0.0;        // disk (and sphere) radius
    double z_lo = 0.0, z_hi = 0.0;
    double cz = 0.0;            // sphere centre height
    double bound = 0.0;         // floor-plan bounding radius about (cx, cy)
    bool rectangle = false;
    bool sphere = false;        // a ball: exact point-to-prism distance
  };
  struct Target {
    Plan plan;
    HypothesisSet hypotheses;  // state solids; static: unused
  };

  static Plan planOf(const Solid& solid);
  void place(const ConfigurationSpace& space, const ConfigurationSpace::State* s);
  void placePose(double x, double y, double yaw);
  /// min(best, distance to `t`) at the placed pose (a cheap bound decides first).
  [[nodiscard]] double distanceTo(const Plan& t, double best) const;
  [[nodiscard]] double planDistance(const Plan& t) const;
  [[nodiscard]] double staticDistance(double cap) const;

  Footprint footprint_;
  double margin_ = 0.0;
  int hypothesis_count_ = 0;
  std::vector<Target> statics_;
  std::vector<Target> states_;
  std::vector<int> active_;  // scratch: state solids still relevant in a motion check
  // The placed footprint: floor-plan centre, x axis, half sizes (box) or radius (disk), and its
  // floor-plan bounding radius.
  Plan robot_;

  ScratchState scratch_;  // the state motions are stepped in
  Stats stats_;
};

}  // namespace pto::core
