#include "pto/core/world/hypothesis_space.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <unordered_set>

#include "pto/core/base/check.h"
#include "pto/core/base/errors.h"
#include "pto/core/base/field_path.h"
#include "pto/core/base/limits.h"

namespace pto::core {
namespace {

constexpr int kMaxGenerated = static_cast<int>(limits::kMaxGeneratedHypotheses);

std::string combinationName(const Scene& scene, const std::vector<int>& states) {
  std::string name;
  for (std::size_t o = 0; o < states.size(); ++o) {
    if (o > 0) name += ",";
    name += scene.objects[o].id + "=" + scene.objects[o].states[states[o]].name;
  }
  return name;
}

}  // namespace

HypothesisSpace::HypothesisSpace(const Scene& scene) {
  for (const auto& obj : scene.objects) {
    object_ids_.push_back(obj.id);
    std::vector<std::string> states;
    for (const auto& s : obj.states) states.push_back(s.name);
    state_names_.push_back(std::move(states));
  }
  switch (scene.hypotheses.generation) {
    case HypothesisGeneration::kExplicit:
      addExplicit(scene.hypotheses);
      break;
    case HypothesisGeneration::kAllCombinations:
    case HypothesisGeneration::kAllCombinationsExcept:
      addAllCombinations(scene);
      break;
    case HypothesisGeneration::kExactlyOnePresent:
      addExactlyOnePresent(scene.hypotheses);
      break;
  }
  checkAndNormalize();
  state_masks_.resize(objectCount());
  for (int o = 0; o < objectCount(); ++o) {
    state_masks_[o].assign(stateCount(o), HypothesisSet(size()));
    for (int h = 0; h < size(); ++h) state_masks_[o][states_[h][o]].set(h);
  }
  possible_ = all();
}

HypothesisSpace HypothesisSpace::narrowed(HypothesisSet possible, std::vector<double> priors) const {
  PTO_DEMAND(possible.size() == size() && !possible.empty());
  PTO_DEMAND(static_cast<int>(priors.size()) == size());
  double sum = 0.0;
  for (int h = 0; h < size(); ++h) {
    if (!possible.test(h)) priors[h] = 0.0;
    sum += priors[h];
  }
  PTO_DEMAND(sum > 0.0);
  for (double& p : priors) p /= sum;
  HypothesisSpace copy = *this;
  copy.possible_ = std::move(possible);
  copy.priors_ = std::move(priors);
  return copy;
}

HypothesisSet HypothesisSpace::withStates(const std::vector<StateAssignment>& states,
                                          const std::string& field) const {
  HypothesisSet mask = all();
  for (std::size_t i = 0; i < states.size(); ++i) {
    const std::string item = fieldItem(field, i);
    const int o = objectIndex(states[i].object);
    if (o < 0) {
      throw InvalidInputError(item + ".object", "unknown object '" + states[i].object + "'");
    }
    const int s = stateIndex(o, states[i].state);
    if (s < 0) {
      throw InvalidInputError(item + ".state", "object '" + states[i].object +
                                                   "' has no state '" + states[i].state + "'");
    }
    mask &= stateMask(o, s);
  }
  return mask;
}

std::vector<int> HypothesisSpace::assignmentToStates(const std::vector<StateAssignment>& assignment,
                                                     const std::string& field) const {
  const int n_objects = objectCount();
  std::vector<int> states(n_objects, -1);
  for (std::size_t i = 0; i < assignment.size(); ++i) {
    const int o = objectIndex(assignment[i].object);
    if (o < 0) {
      throw InvalidInputError(fieldItem(field, i) + ".object",
                              "unknown object '" + assignment[i].object + "'");
    }
    const int s = stateIndex(o, assignment[i].state);
    if (s < 0) {
      throw InvalidInputError(fieldItem(field, i) + ".state",
                              "object '" + assignment[i].object + "' has no state '" +
                                  assignment[i].state + "'");
    }
    states[o] = s;
  }
  for (int o = 0; o < n_objects; ++o) {
    if (states[o] < 0) {
      throw InvalidInputError(field, "no state given for object '" + object_ids_[o] + "'");
    }
  }
  return states;
}

void HypothesisSpace::addExplicit(const Hypotheses& spec) {
  bool any_prior = false;
  for (const auto& h : spec.explicit_hypotheses) any_prior |= h.probability > 0.0;
  for (std::size_t i = 0; i < spec.explicit_hypotheses.size(); ++i) {
    const auto& h = spec.explicit_hypotheses[i];
    const std::string field = fieldItem("hypotheses.explicit", i);
    add(h.name, assignmentToStates(h.states, field + ".states"), any_prior ? h.probability : 1.0);
  }
}

void HypothesisSpace::addAllCombinations(const Scene& scene) {
  const int n_objects = objectCount();
  double total = 1.0;
  for (int o = 0; o < n_objects; ++o) total *= stateCount(o);
  if (total > kMaxGenerated) {
    // Up to 64 objects with 64 states each: the product may not fit an integer.
    char count[32];
    std::snprintf(count, sizeof count, total < 1e15 ? "%.0f" : "%.3g", total);
    throw InvalidInputError("hypotheses", "all combinations of the objects' states give " +
                                              std::string(count) + " hypotheses, more than " +
                                              std::to_string(kMaxGenerated) + " " +
                                              limits::named("max_generated_hypotheses"));
  }
  const auto& spec = scene.hypotheses;
  std::set<std::vector<int>> excluded;
  for (std::size_t i = 0; i < spec.excluded.size(); ++i) {
    excluded.insert(assignmentToStates(spec.excluded[i], fieldItem("hypotheses.excluded", i)));
  }
  std::vector<int> states(n_objects, 0);
  while (true) {
    if (excluded.count(states) == 0) add(combinationName(scene, states), states, 1.0);
    int o = n_objects - 1;
    while (o >= 0 && ++states[o] == stateCount(o)) states[o--] = 0;
    if (o < 0) break;
  }
}

void HypothesisSpace::addExactlyOnePresent(const Hypotheses& spec) {
  const int n_objects = objectCount();
  std::vector<int> present(n_objects), absent(n_objects);
  for (int o = 0; o < n_objects; ++o) {
    present[o] = stateIndex(o, spec.present_state);
    absent[o] = stateIndex(o, spec.absent_state);
    if (present[o] < 0 || absent[o] < 0) {
      throw InvalidInputError(present[o] < 0 ? "hypotheses.present_state" : "hypotheses.absent_state",
                              "object '" + object_ids_[o] + "' has no state '" +
                                  (present[o] < 0 ? spec.present_state : spec.absent_state) + "'");
    }
  }
  for (int p = 0; p < n_objects; ++p) {
    std::vector<int> states = absent;
    states[p] = present[p];
    add(object_ids_[p] + "=" + spec.present_state, states, 1.0);
  }
}

void HypothesisSpace::checkAndNormalize() {
  if (names_.empty()) throw InvalidInputError("hypotheses", "the hypothesis set is empty");
  // Explicit lists are capped by the validator (max_explicit_hypotheses); generated ones here.
  if (size() > kMaxGenerated) {
    throw InvalidInputError("hypotheses", std::to_string(size()) + " hypotheses, more than " +
                                              std::to_string(kMaxGenerated) + " " +
                                              limits::named("max_generated_hypotheses"));
  }
  std::unordered_set<std::string> seen_names;
  for (int h = 0; h < size(); ++h) {
    if (!seen_names.insert(names_[h]).second) {
      throw InvalidInputError("hypotheses", "duplicate hypothesis name '" + names_[h] + "'");
    }
  }
  double sum = 0.0;
  for (double p : priors_) sum += p;
  for (auto& p : priors_) p /= sum;
}

void HypothesisSpace::add(std::string name, std::vector<int> states, double prior) {
  names_.push_back(std::move(name));
  states_.push_back(std::move(states));
  priors_.push_back(prior);
}

double HypothesisSpace::probability(const HypothesisSet& set) const {
  double p = 0.0;
  set.forEach([&](int h) { p += priors_[h]; });
  return p;
}

HypothesisSet HypothesisSpace::goalMask(const Scene& scene, int goal_index) const {
  const Goal& goal = scene.goals[goal_index];
  const std::string field = "goals[" + std::to_string(goal_index) + "]";
  HypothesisSet mask(size());
  if (goal.all_hypotheses) {
    mask = all();
  } else if (!goal.hypotheses.empty()) {
    for (std::size_t i = 0; i < goal.hypotheses.size(); ++i) {
      const int h = hypothesisIndex(goal.hypotheses[i]);
      if (h < 0) {
        throw InvalidInputError(field + ".hypotheses[" + std::to_string(i) + "]",
                                "unknown hypothesis '" + goal.hypotheses[i] + "'");
      }
      mask.set(h);
    }
  } else {
    mask = withStates(goal.when, field + ".when");
  }
  if (mask.empty()) {
    throw InvalidInputError(field, "the goal's tag selects no hypothesis");
  }
  return mask;
}

int HypothesisSpace::objectIndex(const std::string& id) const {
  for (int o = 0; o < objectCount(); ++o) {
    if (object_ids_[o] == id) return o;
  }
  return -1;
}

int HypothesisSpace::stateIndex(int o, const std::string& name) const {
  for (int s = 0; s < stateCount(o); ++s) {
    if (state_names_[o][s] == name) return s;
  }
  return -1;
}

int HypothesisSpace::hypothesisIndex(const std::string& name) const {
  for (int h = 0; h < size(); ++h) {
    if (names_[h] == name) return h;
  }
  return -1;
}

}  // namespace pto::core
