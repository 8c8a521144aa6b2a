#pragma once

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "pto/core/collision/collision_checker.h"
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
/// Motions: bidirectional clearance stepping with no unchecked step. At a checked state every
/// relevant geometry is at least g away (a lower bound: kernel gap minus the float margin; for
/// the arm's checked link pairs half their gap, as two links close in by at most twice any
/// point's displacement), every sphere centre moves at most `sweep` per unit of the motion's
/// parameter (centres lie inside the primitives, whose points sweepBound bounds), so the states
/// within g / sweep of it are free. Steps go forward from the start and backward from the end,
/// each exactly the clearance it was decided on (times 1 - 1e-6), until the free intervals meet:
/// the union covers the motion. A geometry closer than kMinClearance at a checked state counts
/// as hit (its hypotheses are removed; for static geometry the motion is not free at all): this
/// may reject a free motion, never accept a colliding one. Geometry whose end-state clearances
/// add up to more than the sweep is skipped (each state of the motion is nearer than its
/// clearance to one of the two ends).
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

  [[nodiscard]] const SphereModel& model() const { return model_; }
  [[nodiscard]] const SphereWorld& world() const { return world_; }

 private:
  /// Places the robot's spheres at a state.
  void place(const ConfigurationSpace& space, const ConfigurationSpace::State* s);
  /// Gaps at the placed state, each capped at `cap`: static_gap_, self_gap_ (cap 2 cap) and
  /// state_gaps_ for the state solids whose hypotheses meet `relevant` (others: cap). With
  /// `stop_on_contact`, stops as soon as the static world or the arm itself is touched.
  /// Without `with_static`, the static world and the self-contacts are not measured.
  void evaluate(float cap, const HypothesisSet* relevant, bool stop_on_contact,
                bool with_static = true);
  /// One checked state of a motion: measures, removes the hypotheses of the active state solids
  /// it hits, and sets `clearance` to the least gap of what is still relevant. False when the
  /// static world (or the arm itself) is hit.
  bool checkMotionState(float cap, bool check_static, HypothesisSet& mask, double& clearance);
  float solidGap(int s, float best, bool stop_on_contact) const;
  float selfGap(float best, bool stop_on_contact) const;
  [[nodiscard]] sphere_kernels::Block block(int b) const;
  [[nodiscard]] HypothesisSet maskHere();

  SphereModel model_;
  SphereWorld world_;
  int hypothesis_count_ = 0;
  std::unique_ptr<ArmModel> arm_;                  // mobile manipulators only
  std::vector<std::pair<int, int>> self_pairs_;    // checked link pairs
  std::vector<double> values_;                     // scratch configuration

  // The placed robot: sphere blocks in SoA form (kBlock floats per block), block and link bounds.
  std::vector<float> x_, y_, z_, r_;
  std::vector<Eigen::Vector3f> block_centre_, link_centre_;
  std::vector<float> block_radius_, link_radius_;
  Eigen::Vector2f lo_, hi_;  // the robot's bounding box in the floor plan

  // Scratch of evaluate().
  std::vector<int> candidates_;
  std::vector<std::uint32_t> stamp_;
  std::uint32_t epoch_ = 0;
  float static_gap_ = 0.0F;
  float self_gap_ = 0.0F;
  std::vector<float> state_gaps_;
  std::vector<int> active_;  // motion checks: state solids still relevant

  ompl::base::StateSpacePtr scratch_space_;
  ConfigurationSpace::State* scratch_ = nullptr;
  Stats stats_;
};

}  // namespace pto::core
