#pragma once

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "pto/core/collision/collision_checker.h"
#include "pto/core/collision/scratch_state.h"
#include "pto/core/collision/sphere_model.h"
#include "pto/core/collision/sphere_world.h"
#include "pto/core/robot/arm_model.h"

namespace pto::core {

/// The fast, conservative collision checker (planner option collision_checker = SPHERES): the
/// robot as spheres (SphereModel, each primitive covered completely), the world as flat arrays
/// with a grid broad phase (SphereWorld), distances in SIMD blocks of 16 spheres.
///
/// One pass, all hypotheses: a state is placed once, the solids near the robot are visited once
/// each (link bounds, then block bounds, then the kernel), and a touching state solid removes
/// its states' hypotheses from the mask; a touching static solid or a self-contact empties it.
///
/// Motions: bidirectional clearance stepping with no unchecked step, per link (default,
/// MotionStepping::kPerLink) or for the whole robot at once (kWholeRobot, the path before
/// per-link stepping, kept for comparison). Each link l has its own displacement bound: no
/// sphere centre of l moves more than rate_l per unit of the motion's parameter (linkRates:
/// base translation, plus the base turn times the reach of l's centres from the base origin,
/// plus per joint that moves l its turn times the reach of l's centres from its axis, by
/// KinematicChain::originDistanceBound; never above `sweep`). A link is checked alone: at a
/// checked state its gap g to every relevant geometry is a lower bound (kernel gap minus the
/// float margin), so the states within g / rate_l of it are free for that link; a checked link
/// pair (self-collision) steps the same way on its own, its gap closing at most at the rate of
/// the joints between the two links and their lowest common ancestor (in that ancestor's frame
/// the base and the joints above it move neither link), and never faster than rate_a + rate_b.
/// Each link steps forward from the start and backward from the end, each step exactly the
/// clearance it was decided on (times 1 - 1e-6), until its free intervals meet: the union covers
/// the motion for that link, and the motion is free where it is covered for every link. Links
/// whose next states lie close together are checked at one state (one forward kinematics).
/// kWholeRobot is the same with one group of all links at the global `sweep`. A geometry closer
/// than kMinClearance at a checked state counts as hit (its hypotheses are removed; for static
/// geometry or a self-contact the motion is not free at all): this may reject a free motion,
/// never accept a colliding one. Geometry whose end-state clearances add up to more than the
/// sweep is skipped (each state of the motion is nearer than its clearance to one of the two
/// ends).
///
/// Safety margin (PlannerOptions::safety_margin, metres, default 0), as in EXACT: every gap to a
/// static or state solid is measured less the margin (and the float error bound), so a state is
/// free only where each solid is farther than the margin, a motion steps on those reduced gaps
/// (every state of an accepted motion keeps the margin), and clearances are reduced gaps. The
/// arm's gaps to itself keep no margin (self-collision is contact, as in EXACT).
///
/// Not thread safe (scratch state): one per planner.
class SphereChecker final : public CollisionChecker {
 public:
  /// Geometry nearer than this at a checked state of a motion counts as hit (metres).
  static constexpr double kMinClearance = 1e-4;
  /// Clearances of states are measured up to this distance (metres).
  static constexpr double kClearanceCap = 1.0;
  /// A motion that needs more checked states than this is treated as hitting everything still
  /// relevant (conservative; never reached on the shipped scenes).
  static constexpr int kMaxMotionStates = 100000;

  /// How motions are stepped (both prove every accepted motion free; see the class comment).
  enum class MotionStepping { kPerLink, kWholeRobot };

  /// `chain`: the arm of a kMobileManipulator (required for that kind). `model`: the robot's
  /// spheres (default: generated from the chain's primitives or the footprint).
  SphereChecker(const Scene& scene, const HypothesisSpace& hypotheses,
                std::shared_ptr<const KinematicChain> chain = nullptr,
                const SphereModel* model = nullptr);
  ~SphereChecker() override;
  SphereChecker(const SphereChecker&) = delete;
  SphereChecker& operator=(const SphereChecker&) = delete;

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
  [[nodiscard]] double precision() const override { return world_.margin(); }

  void setMotionStepping(MotionStepping stepping) { stepping_ = stepping; }
  [[nodiscard]] MotionStepping motionStepping() const { return stepping_; }

  /// Per link of the model, an upper bound on how far any of its sphere centres moves per unit
  /// of the motion's parameter (metres; at most `sweep`, the bound for the whole robot; all
  /// equal to `sweep` for a planar robot). `out` gets linkCount() entries.
  /// Also sets pairRates(): per checked link pair (selfPairs()), a bound on how fast the
  /// distance between any sphere centre of one link and any of the other changes.
  void linkRates(const ConfigurationSpace& space, ConfigurationSpace::Motion& motion,
                 double sweep, std::vector<double>& out);
  [[nodiscard]] const std::vector<double>& pairRates() const { return pair_rate_; }
  [[nodiscard]] const std::vector<std::pair<int, int>>& selfPairs() const { return self_pairs_; }

  [[nodiscard]] const SphereModel& model() const { return model_; }
  [[nodiscard]] const SphereWorld& world() const { return world_; }

 private:
  /// What is stepped together in a motion check: links (against the world) and checked link
  /// pairs (indices into self_pairs_). Per link: one group per link and one per pair.
  struct Group {
    std::vector<int> links;
    std::vector<int> pairs;
  };
  /// One group's progress along a motion: the next forward and backward parameters to check
  /// ([0, lo] and [hi, 1] are proven free) and the last step taken on each side.
  struct Front {
    double lo = 0.0, hi = 1.0, step_lo = 0.0, step_hi = 0.0;
  };

  /// Places the robot's spheres at a state.
  void place(const ConfigurationSpace& space, const ConfigurationSpace::State* s);
  /// Link frames at a state (forward kinematics; the planar pose), no spheres yet.
  void placeFrames(const ConfigurationSpace& space, const ConfigurationSpace::State* s);
  /// Link l's spheres and bounds in the frames placed last (once per placeFrames).
  void placeLink(int l);
  void computeLevers();
  void buildGroups();
  /// The stepping loop of motionMask (rate_ and active_ set up), from `mask`.
  HypothesisSet stepMotion(ConfigurationSpace::Motion& motion, const ConfigurationSpace& space,
                           bool check_static, const Clearance* from, const Clearance* to,
                           HypothesisSet mask);
  /// The motion check's first step (parameter units) for group `g` from an end state's
  /// clearance `c` (null: 0), `solids` its least clearance to the active state solids.
  double endStep(const Group& g, const Clearance* c, double solids, bool check_static) const;
  /// Checks group `g` at the placed state; `span`: the parameter length still uncovered. Sets
  /// `step` (parameter units) to the group's clearance over its rates; false on a static or
  /// self contact. Removes the hypotheses of the active state solids it touches.
  bool checkGroup(const Group& g, double span, bool check_static, HypothesisSet& mask,
                  double& step);
  /// Link l's gap to the static world (if `check_static`; else cap) and to each active state
  /// solid (state_gaps_, reset to cap for the active ones first), each capped at `cap`. With
  /// `stop_on_contact`, returns as soon as the static gap is below kMinClearance.
  float linkGaps(int l, float cap, bool check_static, bool stop_on_contact);
  float linkSolidGap(int l, int s, float best, bool stop_on_contact) const;
  /// candidates_ = the solids whose floor-plan boxes meet the query box (SphereWorld::near).
  void findCandidates(float x_lo, float y_lo, float x_hi, float y_hi);
  float pairGap(int la, int lb, float best) const;
  /// The next group to step and its side (forward: from lo); -1 when every group is covered.
  int nextGroup(bool& forward) const;
  /// Gaps at the placed state, each capped at `cap`: static_gap_, self_gap_ (cap 2 cap) and
  /// state_gaps_ for the state solids whose hypotheses meet `relevant` (others: cap). With
  /// `stop_on_contact`, stops as soon as the static world or the arm itself is touched.
  void evaluate(float cap, const HypothesisSet* relevant, bool stop_on_contact);
  float solidGap(int s, float best, bool stop_on_contact) const;
  float selfGap(float best, bool stop_on_contact) const;
  [[nodiscard]] sphere_kernels::Block block(int b) const;
  [[nodiscard]] HypothesisSet maskHere();

  SphereModel model_;
  double body_reach_ = 0.0;  // how far the spheres reach from the reference point (base origin)
  SphereWorld world_;
  // Taken off every gap to a world solid (metres): world_.margin() (the floats' error) plus
  // the safety margin, rounded up. Self-collision gaps take off only world_.margin() (the
  // safety margin keeps the robot from the world, as in EXACT).
  float keep_ = 0.0F;
  double safety_margin_ = 0.0;  // PlannerOptions::safety_margin
  int hypothesis_count_ = 0;
  std::unique_ptr<ArmModel> arm_;                  // mobile manipulators only
  std::vector<std::pair<int, int>> self_pairs_;    // checked link pairs
  std::vector<double> values_;                     // scratch configuration

  // The placed robot: sphere blocks in SoA form (kBlock floats per block), block and link bounds.
  std::vector<float> x_, y_, z_, r_;
  std::vector<float> local_x_, local_y_, local_z_;  // the centres in their link's frame
  std::vector<Eigen::Vector3f> block_centre_, link_centre_;
  std::vector<float> block_radius_, link_radius_;
  Eigen::Vector2f lo_, hi_;  // the robot's bounding box in the floor plan
  Eigen::Isometry3d planar_ = Eigen::Isometry3d::Identity();  // planar robots: the pose

  // Scratch of evaluate().
  std::vector<int> candidates_;
  std::vector<std::uint32_t> stamp_;
  std::uint32_t epoch_ = 0;
  float static_gap_ = 0.0F;
  float self_gap_ = 0.0F;
  std::vector<float> state_gaps_;
  std::vector<int> active_;  // motion checks: state solids still relevant
  std::vector<char> is_active_;
  MotionStepping stepping_ = MotionStepping::kPerLink;
  std::vector<Group> per_link_groups_, whole_robot_group_;
  std::vector<Front> fronts_;
  std::vector<double> rate_;                   // per link, this motion
  std::vector<double> yaw_lever_;              // per link: centres' reach from the base origin
  std::vector<double> joint_lever_;            // link-major [l * dof + j]; 0: j does not move l
  std::vector<double> pair_lever_;             // pair-major [p * dof + j]: both links' levers
  std::vector<double> pair_rate_;              // per checked pair, this motion
  std::vector<std::uint32_t> link_placed_;     // placeLink's stamp per link
  std::uint32_t frames_epoch_ = 0;
  std::vector<double> from_values_, to_values_;

  ScratchState scratch_;  // the state motions are stepped in
  Stats stats_;
};

}  // namespace pto::core
