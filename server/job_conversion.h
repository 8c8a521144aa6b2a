#pragma once

// Job snapshots (job_manager.h) on the wire (proto/pto/v1/planner_service.proto): the one place
// that maps a job's state, statistics, trees and final status onto pto.v1 messages.
//
// Final status: a finished job whose planner reported a complete tree is COMPLETE; an invalid
// start is FAILED with the planner's message; a job stopped before a complete tree by a limit
// the server imposed (its per-job limits or the call's deadline, JobMetadata) is TIMED_OUT;
// otherwise INCOMPLETE, also when no hypothesis is solved (with a message saying that this
// proves nothing): NO_SOLUTION is kept for a proven impossibility, which the planner does not
// establish today. Cancelled
// and failed jobs are CANCELLED and FAILED with the reason.

#include "pto/core/planning/path_tree.h"
#include "pto/core/planning/planner.h"
#include "pto/server/job_manager.h"
#include "pto/v1/planner_service.pb.h"

namespace pto::server {

[[nodiscard]] pto::v1::JobState jobStateToProto(JobState state);
/// nullopt for JOB_STATE_UNSPECIFIED; throws core::InvalidInputError("state") on an unknown value.
[[nodiscard]] std::optional<JobState> jobStateFromProto(pto::v1::JobState state);

[[nodiscard]] pto::v1::PlanProgress progressToProto(const core::PlannerStats& stats);
/// The snapshot's best tree; only when it has one.
[[nodiscard]] pto::v1::PlanImprovement improvementToProto(const JobSnapshot& snapshot);
/// Only for a finished snapshot.
[[nodiscard]] pto::v1::PlanFinal finalToProto(const JobSnapshot& snapshot);
/// The job's listing; with `with_best`, its best tree too (GetJob).
[[nodiscard]] pto::v1::Job jobToProto(const JobSnapshot& snapshot, bool with_best);

}  // namespace pto::server
