#include "pto/core/sensing/observation_model.h"

#include <map>

namespace pto::core {

std::vector<OutcomeClass> partitionByOutcome(const HypothesisSpace& hypotheses,
                                             const std::vector<HypothesisSet>& seen) {
  bool any = false;
  for (const auto& s : seen) any |= !s.empty();
  if (!any) return {};
  const int n_h = hypotheses.size();
  const int n_o = static_cast<int>(seen.size());
  // Group hypotheses by their outcome: per object, its state if seen, else -1.
  std::map<std::vector<int>, int> class_of;
  std::vector<OutcomeClass> classes;
  std::vector<int> signature(n_o);
  for (int h = 0; h < n_h; ++h) {
    for (int o = 0; o < n_o; ++o) signature[o] = seen[o].test(h) ? hypotheses.stateOf(h, o) : -1;
    auto it = class_of.find(signature);
    if (it == class_of.end()) {
      it = class_of.emplace(signature, static_cast<int>(classes.size())).first;
      OutcomeClass oc;
      oc.hypotheses = HypothesisSet(n_h);
      for (int o = 0; o < n_o; ++o) {
        if (signature[o] >= 0) oc.seen.emplace_back(o, signature[o]);
      }
      classes.push_back(std::move(oc));
    }
    classes[it->second].hypotheses.set(h);
  }
  if (classes.size() < 2) return {};
  return classes;
}

}  // namespace pto::core
