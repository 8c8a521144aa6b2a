#include "pto/core/world/start_knowledge.h"

#include <cmath>
#include <unordered_map>

#include "pto/core/base/errors.h"
#include "pto/core/base/field_path.h"

namespace pto::core {
namespace {

// Names are looked up through one index: a re-plan may name thousands of hypotheses.
std::unordered_map<std::string, int> nameIndex(const HypothesisSpace& hypotheses) {
  std::unordered_map<std::string, int> index;
  index.reserve(static_cast<std::size_t>(hypotheses.size()));
  for (int h = 0; h < hypotheses.size(); ++h) index.emplace(hypotheses.name(h), h);
  return index;
}

HypothesisSet namedHypotheses(const std::vector<std::string>& names,
                              const std::unordered_map<std::string, int>& index, int size) {
  HypothesisSet set(size);
  for (std::size_t i = 0; i < names.size(); ++i) {
    const auto it = index.find(names[i]);
    if (it == index.end()) {
      throw InvalidInputError(fieldItem("possible_hypotheses", i),
                              "unknown hypothesis '" + names[i] + "'");
    }
    if (set.test(it->second)) {
      throw InvalidInputError(fieldItem("possible_hypotheses", i),
                              "hypothesis '" + names[i] + "' is named twice");
    }
    set.set(it->second);
  }
  return set;
}

std::vector<double> newPriors(const StartKnowledge& knowledge, const HypothesisSpace& hypotheses,
                              const std::unordered_map<std::string, int>& index) {
  std::vector<double> priors = hypotheses.priors();
  for (const auto& [name, prior] : knowledge.priors) {
    const std::string field = "priors[" + name + "]";
    const auto it = index.find(name);
    if (it == index.end()) throw InvalidInputError(field, "unknown hypothesis '" + name + "'");
    if (!std::isfinite(prior) || !(prior > 0.0)) {
      throw InvalidInputError(field, "must be a finite number > 0 (leave a hypothesis out of "
                                     "possible_hypotheses to rule it out), got " +
                                         std::to_string(prior));
    }
    priors[static_cast<std::size_t>(it->second)] = prior;
  }
  return priors;
}

}  // namespace

bool StartKnowledge::operator==(const StartKnowledge& o) const {
  auto same_states = [](const std::vector<StateAssignment>& a,
                        const std::vector<StateAssignment>& b) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (a[i].object != b[i].object || a[i].state != b[i].state) return false;
    }
    return true;
  };
  return start == o.start && possible_hypotheses == o.possible_hypotheses &&
         same_states(known_states, o.known_states) && priors == o.priors &&
         start_field == o.start_field;
}

HypothesisSpace applyKnowledge(const HypothesisSpace& hypotheses, const StartKnowledge& knowledge) {
  if (knowledge.possible_hypotheses.empty() && knowledge.known_states.empty() &&
      knowledge.priors.empty()) {
    return hypotheses;
  }
  const auto index = nameIndex(hypotheses);
  HypothesisSet possible = hypotheses.all();
  if (!knowledge.possible_hypotheses.empty()) {
    possible = namedHypotheses(knowledge.possible_hypotheses, index, hypotheses.size());
  }
  const HypothesisSet known = hypotheses.withStates(knowledge.known_states, "known_states");
  if ((possible & known).empty()) {
    const bool by_states = !knowledge.known_states.empty();
    throw InvalidInputError(by_states ? "known_states" : "possible_hypotheses",
                            by_states ? "no possible hypothesis has all of these states"
                                      : "no hypothesis is left");
  }
  possible &= known;
  std::vector<double> priors = newPriors(knowledge, hypotheses, index);
  double sum = 0.0;
  possible.forEach([&](int h) { sum += priors[static_cast<std::size_t>(h)]; });
  if (!std::isfinite(sum)) {
    throw InvalidInputError("priors", "the priors of the possible hypotheses sum to more than a "
                                      "double holds; scale them down");
  }
  return hypotheses.narrowed(std::move(possible), std::move(priors));
}

}  // namespace pto::core
