#pragma once

// Conversion between a plan request's re-planning overrides (pto.v1.PlanOverrides fields start,
// possible_hypotheses, priors, known_states; proto/pto/v1/planner_service.proto) and core's
// StartKnowledge. Only the wire-to-core direction is used by the server; the other is for
// round-trip tests and C++ clients.

#include "pto/core/world/start_knowledge.h"
#include "pto/v1/planner_service.pb.h"

namespace pto::io {

/// The overrides' knowledge. Priors come sorted by name (a proto map has no order), so equal
/// requests give equal problems. `start_field` is left empty (the caller names the start's
/// origin).
[[nodiscard]] core::StartKnowledge startKnowledgeFromProto(const pto::v1::PlanOverrides& overrides);
/// Sets the four knowledge fields of `overrides` (others untouched).
void startKnowledgeToProto(const core::StartKnowledge& knowledge, pto::v1::PlanOverrides& overrides);

}  // namespace pto::io
