#include "pto/io/start_knowledge_conversion.h"

#include <algorithm>

#include "pto/io/repeated_fields.h"

namespace pto::io {

core::StartKnowledge startKnowledgeFromProto(const pto::v1::PlanOverrides& overrides) {
  core::StartKnowledge knowledge;
  if (overrides.has_start()) knowledge.start = internal::doubles(overrides.start().values());
  knowledge.possible_hypotheses.assign(overrides.possible_hypotheses().begin(),
                                       overrides.possible_hypotheses().end());
  for (const pto::v1::ObservedState& s : overrides.known_states()) {
    knowledge.known_states.push_back({s.object(), s.state()});
  }
  knowledge.priors.assign(overrides.priors().begin(), overrides.priors().end());
  std::sort(knowledge.priors.begin(), knowledge.priors.end());
  return knowledge;
}

void startKnowledgeToProto(const core::StartKnowledge& knowledge,
                           pto::v1::PlanOverrides& overrides) {
  overrides.clear_start();
  if (knowledge.start) internal::setDoubles(*knowledge.start, overrides.mutable_start()->mutable_values());
  overrides.clear_possible_hypotheses();
  for (const auto& name : knowledge.possible_hypotheses) overrides.add_possible_hypotheses(name);
  overrides.clear_known_states();
  for (const auto& s : knowledge.known_states) {
    pto::v1::ObservedState* out = overrides.add_known_states();
    out->set_object(s.object);
    out->set_state(s.state);
  }
  overrides.clear_priors();
  for (const auto& [name, prior] : knowledge.priors) (*overrides.mutable_priors())[name] = prior;
}

}  // namespace pto::io
