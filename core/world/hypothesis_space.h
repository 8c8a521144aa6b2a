#pragma once

#include <string>
#include <vector>

#include "pto/core/world/hypothesis_set.h"
#include "pto/core/world/scene.h"

namespace pto::core {

/// The world hypotheses of a scene, generated or explicit, with their priors and the masks that
/// the planner combines: for every (object, state) the set of hypotheses with the object in it.
/// Immutable after construction, so one instance serves any number of planner threads.
class HypothesisSpace {
 public:
  /// Builds the hypotheses of a validated scene. Throws InvalidInputError (field "hypotheses...")
  /// for sets that are empty or too large once generated.
  explicit HypothesisSpace(const Scene& scene);

  [[nodiscard]] int size() const { return static_cast<int>(names_.size()); }
  [[nodiscard]] int objectCount() const { return static_cast<int>(object_ids_.size()); }
  [[nodiscard]] const std::string& name(int h) const { return names_[h]; }
  [[nodiscard]] const std::vector<std::string>& names() const { return names_; }
  [[nodiscard]] double prior(int h) const { return priors_[h]; }
  [[nodiscard]] const std::vector<double>& priors() const { return priors_; }
  /// State index of object `o` in hypothesis `h`.
  [[nodiscard]] int stateOf(int h, int o) const { return states_[h][o]; }
  [[nodiscard]] const std::string& objectId(int o) const { return object_ids_[o]; }
  [[nodiscard]] const std::string& stateName(int o, int s) const { return state_names_[o][s]; }
  [[nodiscard]] int stateCount(int o) const { return static_cast<int>(state_names_[o].size()); }
  /// Hypotheses in which object `o` is in state `s`.
  [[nodiscard]] const HypothesisSet& stateMask(int o, int s) const { return state_masks_[o][s]; }
  [[nodiscard]] HypothesisSet all() const { return HypothesisSet(size(), true); }
  /// The hypotheses still possible when a plan starts (the initial belief): all of them, unless
  /// this space was narrowed(). The priors sum to 1 over them; the others' priors are 0.
  [[nodiscard]] const HypothesisSet& possible() const { return possible_; }
  [[nodiscard]] double probability(const HypothesisSet& set) const;

  /// A copy in which only `possible` (non-empty) is still possible, with the priors `priors` (one
  /// per hypothesis, >= 0, > 0 somewhere in `possible`) renormalised over `possible`; the others'
  /// priors become 0. Hypothesis indices, names and masks stay as they are, so roadmap masks built
  /// for this space hold for the copy too.
  [[nodiscard]] HypothesisSpace narrowed(HypothesisSet possible, std::vector<double> priors) const;

  /// The hypotheses in which every object of `states` is in the given state (all of them when
  /// `states` is empty). Throws InvalidInputError naming "<field>[i].object" or "<field>[i].state"
  /// for an unknown object or state.
  [[nodiscard]] HypothesisSet withStates(const std::vector<StateAssignment>& states,
                                         const std::string& field) const;

  /// The hypotheses in which goal `goal_index` of the scene is a goal. Throws InvalidInputError
  /// ("goals[i]...") when the tag names unknown hypotheses or selects none.
  [[nodiscard]] HypothesisSet goalMask(const Scene& scene, int goal_index) const;

  [[nodiscard]] int objectIndex(const std::string& id) const;            ///< -1 if unknown
  [[nodiscard]] int stateIndex(int o, const std::string& name) const;    ///< -1 if unknown
  [[nodiscard]] int hypothesisIndex(const std::string& name) const;      ///< -1 if unknown

 private:
  // The constructor's steps: the hypotheses of each generation rule, then the checks on the
  // whole set and the priors normalised.
  [[nodiscard]] std::vector<int> assignmentToStates(const std::vector<StateAssignment>& assignment,
                                                    const std::string& field) const;
  void addExplicit(const Hypotheses& spec);
  void addAllCombinations(const Scene& scene);
  void addExactlyOnePresent(const Hypotheses& spec);
  void checkAndNormalize();
  void add(std::string name, std::vector<int> states, double prior);

  std::vector<std::string> object_ids_;
  std::vector<std::vector<std::string>> state_names_;
  std::vector<std::string> names_;
  std::vector<double> priors_;
  std::vector<std::vector<int>> states_;
  std::vector<std::vector<HypothesisSet>> state_masks_;
  HypothesisSet possible_;
};

}  // namespace pto::core
