#pragma once

// From a pto.v1.PlanRequest to a validated core::Problem ready to run: the scene (stored or
// inline), the request's overrides and `parameters`, the server's per-job limits and the call's
// deadline.
//
// Order: the scene's own planner options, then `parameters`, then `overrides` (so an override
// wins over a parameter of the same name). The options are then validated with the scene by
// core's one set of rules, however they were set (a negative time budget is INVALID_ARGUMENT
// naming inline_scene.planner.time_budget, parameters.time_budget or overrides.time_budget).
// Then the server's limits, which only ever lower a budget: a time budget of 0 ("no limit") or
// above the limit becomes the limit, and the same for the vertex and memory limits. A deadline
// on the call is recorded with the job; its worker fits the time budget to it when the job
// starts (plannableSeconds), leaving a margin for the final message to reach the client.
//
// `parameters` keys are PlannerOptions field names in the scene schema (proto/pto/v1/scene.proto),
// nested ones with a dot ("sampler.camera", "cost.observation"); values are text: numbers,
// true/false, enum value names (case-insensitive, e.g. "k_nearest", "RENDERED"), and repeated
// numbers comma-separated ("cost.dimension_weights": "1,1,0.3").
//
// Every error names the request field at fault: "stored.scene_id", "inline_scene.robot.bounds.x_min",
// "overrides.time_budget", "parameters.gamma_factor", "parameters.foo" (unknown option).
//
// Re-planning (docs/service.md, "Re-planning"): overrides.start / possible_hypotheses / priors /
// known_states become the problem's core::StartKnowledge (io/start_knowledge_conversion.h);
// from_job fills the first three from a node of a finished job's tree where the request leaves
// them unset (errors then name "from_job.node"), and supplies the job's stored scene and version
// when the request has no scene_source.

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include <grpcpp/support/status.h>

#include "pto/core/planning/problem.h"
#include "pto/server/job_manager.h"
#include "pto/server/scene_registry.h"
#include "pto/v1/planner_service.pb.h"

namespace pto::server {

/// The server's per-job limits; 0 means none.
struct JobLimits {
  double max_seconds = 0.0;
  std::uint64_t max_vertices = 0;
  std::uint64_t max_memory_mb = 0;
};

struct ResolvedPlan {
  std::shared_ptr<const core::Problem> problem;
  JobMetadata meta;
};

/// OK and `out` filled, or INVALID_ARGUMENT / NOT_FOUND naming the field. Never throws for bad
/// input. `deadline` is the call's deadline, if it has one.
/// `jobs` answers from_job (null: from_job is INVALID_ARGUMENT, not served here).
[[nodiscard]] grpc::Status resolvePlanRequest(
    const pto::v1::PlanRequest& request, const SceneRegistry& registry, const JobLimits& limits,
    std::optional<std::chrono::system_clock::time_point> deadline, ResolvedPlan& out,
    const JobManager* jobs = nullptr);

/// Sets one planner option of `options` from text, by its field path (see above). Throws
/// core::InvalidInputError with the field "parameters.<key>".
void applyPlannerParameter(const std::string& key, const std::string& value,
                           pto::v1::PlannerOptions& options);

}  // namespace pto::server
