#pragma once

// What the robot is and knows when a plan starts, for re-planning on the same scene: where it is
// (instead of the scene's start) and which hypotheses are still possible, with their priors. The
// wire form is PlanOverrides.start / possible_hypotheses / known_states / priors
// (proto/pto/v1/planner_service.proto); io/ converts it.

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "pto/core/world/configuration.h"
#include "pto/core/world/hypothesis_space.h"
#include "pto/core/world/scene.h"

namespace pto::core {

struct StartKnowledge {
  /// Plans from here instead of the scene's start; validated like it (coordinates, bounds, joint
  /// limits; Problem) and it must be free in every possible hypothesis (Planner).
  std::optional<Configuration> start;
  /// Names of the hypotheses still possible; empty: every hypothesis.
  std::vector<std::string> possible_hypotheses;
  /// Object states the robot knows: only hypotheses with all of them stay possible.
  std::vector<StateAssignment> known_states;
  /// A new prior per hypothesis name (finite, > 0); the hypotheses not named keep the scene's.
  /// Renormalised over the possible hypotheses.
  std::vector<std::pair<std::string, double>> priors;
  /// How the start is named in the planner's message when it is in collision (e.g. the request
  /// field it came from); "start" when empty.
  std::string start_field;

  [[nodiscard]] bool empty() const {
    return !start && possible_hypotheses.empty() && known_states.empty() && priors.empty();
  }
  bool operator==(const StartKnowledge& o) const;
};

/// `hypotheses` narrowed by `knowledge` (HypothesisSpace::narrowed). Throws InvalidInputError
/// naming the field: "possible_hypotheses[i]" (unknown or repeated name), "known_states[i].object"
/// or ".state" (unknown), "priors[<name>]" (unknown name, not finite or not > 0), and
/// "possible_hypotheses" or "known_states" when no hypothesis is left.
[[nodiscard]] HypothesisSpace applyKnowledge(const HypothesisSpace& hypotheses,
                                             const StartKnowledge& knowledge);

}  // namespace pto::core
