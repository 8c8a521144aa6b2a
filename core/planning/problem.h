#pragma once

#include <memory>
#include <vector>

#include "pto/core/world/hypothesis_set.h"
#include "pto/core/world/hypothesis_space.h"
#include "pto/core/robot/kinematic_chain.h"
#include "pto/core/world/scene.h"
#include "pto/core/world/start_knowledge.h"

namespace pto::core {

/// A validated scene compiled for planning: hypotheses generated, goal tags resolved. Immutable
/// and shared (std::shared_ptr<const Problem>) by any number of concurrent planners.
class Problem {
 public:
  /// Validates the scene (throws InvalidInputError naming the field) and compiles it. With
  /// `knowledge` (a re-plan), its start replaces the scene's before validation (errors name
  /// "start..." as for the scene's own), and the hypotheses are narrowed by it (applyKnowledge;
  /// its errors name "possible_hypotheses[i]", "known_states[i]...", "priors[<name>]").
  explicit Problem(Scene scene, StartKnowledge knowledge = {});
  static std::shared_ptr<const Problem> create(Scene scene, StartKnowledge knowledge = {});

  /// The scene, with the knowledge's start as its start.
  [[nodiscard]] const Scene& scene() const { return scene_; }
  /// The scene's hypotheses, narrowed by the knowledge: possible() is the initial belief.
  [[nodiscard]] const HypothesisSpace& hypotheses() const { return hypotheses_; }
  /// What the plan starts from beyond the scene (empty for a plain plan).
  [[nodiscard]] const StartKnowledge& knowledge() const { return knowledge_; }
  /// The arm of a kMobileManipulator (parsed once, shared by every planner); null otherwise.
  [[nodiscard]] const std::shared_ptr<const KinematicChain>& chain() const { return chain_; }
  /// Per goal of the scene, the hypotheses in which it is a goal.
  [[nodiscard]] const std::vector<HypothesisSet>& goalMasks() const { return goal_masks_; }
  /// Hypotheses for which the pose (x, y, yaw) lies in one of their goal regions.
  [[nodiscard]] HypothesisSet goalMaskAt(double x, double y, double yaw) const;
  /// True when the pose lies in goal region `g`.
  [[nodiscard]] bool inGoal(int g, double x, double y, double yaw) const;

 private:
  Scene scene_;
  StartKnowledge knowledge_;
  HypothesisSpace hypotheses_;
  std::vector<HypothesisSet> goal_masks_;
  std::shared_ptr<const KinematicChain> chain_;
};

}  // namespace pto::core
