#include "pto/server/job_conversion.h"

#include <chrono>
#include <string>

#include "pto/core/base/check.h"
#include "pto/core/base/errors.h"
#include "pto/io/path_tree_conversion.h"

namespace pto::server {
namespace {

std::int64_t unixMillis(std::chrono::system_clock::time_point time) {
  if (time.time_since_epoch().count() == 0) return 0;
  return std::chrono::duration_cast<std::chrono::milliseconds>(time.time_since_epoch()).count();
}

bool stoppedByServerLimit(const JobSnapshot& s) {
  using core::Termination;
  switch (s.result->termination) {
    case Termination::kTimeBudget:
      return s.meta.server_limited_time;
    case Termination::kGraphLimit:
      return s.meta.server_limited_graph;
    case Termination::kMemoryLimit:
      return s.meta.server_limited_memory;
    default:
      return false;
  }
}

// Job.stopped_by: the limit that stopped a finished job, named where it was set.
std::string stoppedBy(const JobSnapshot& s) {
  using core::Termination;
  if (!isFinal(s.state)) return "";
  if (!s.result) return s.state == JobState::kCancelled ? "cancelled" : "";
  switch (s.result->termination) {
    case Termination::kTimeBudget:
      if (s.meta.deadline_limited_time) return "deadline";
      return s.meta.server_limited_time ? "max_job_seconds" : "time_budget";
    case Termination::kIterationLimit:
      return "max_iterations";
    case Termination::kGraphLimit:
      return s.meta.server_limited_graph ? "max_job_vertices" : "max_vertices";
    case Termination::kMemoryLimit:
      return s.meta.server_limited_memory ? "max_job_memory_mb" : "max_memory_mb";
    case Termination::kCancelled:
      return "cancelled";
    case Termination::kFirstComplete:
      return "stop_at_first_complete";
    case Termination::kNotStarted:
      return "";
  }
  return "";
}

}  // namespace

pto::v1::JobState jobStateToProto(JobState state) {
  switch (state) {
    case JobState::kQueued:
      return pto::v1::JOB_STATE_QUEUED;
    case JobState::kRunning:
      return pto::v1::JOB_STATE_RUNNING;
    case JobState::kDone:
      return pto::v1::JOB_STATE_DONE;
    case JobState::kCancelled:
      return pto::v1::JOB_STATE_CANCELLED;
    case JobState::kFailed:
      return pto::v1::JOB_STATE_FAILED;
  }
  return pto::v1::JOB_STATE_UNSPECIFIED;
}

std::optional<JobState> jobStateFromProto(pto::v1::JobState state) {
  switch (state) {
    case pto::v1::JOB_STATE_UNSPECIFIED:
      return std::nullopt;
    case pto::v1::JOB_STATE_QUEUED:
      return JobState::kQueued;
    case pto::v1::JOB_STATE_RUNNING:
      return JobState::kRunning;
    case pto::v1::JOB_STATE_DONE:
      return JobState::kDone;
    case pto::v1::JOB_STATE_CANCELLED:
      return JobState::kCancelled;
    case pto::v1::JOB_STATE_FAILED:
      return JobState::kFailed;
    default:
      throw core::InvalidInputError("state", "unknown job state " + std::to_string(state));
  }
}

pto::v1::PlanProgress progressToProto(const core::PlannerStats& stats) {
  pto::v1::PlanProgress p;
  p.set_elapsed(stats.elapsed);
  p.set_iterations(stats.iterations);
  p.set_vertices(stats.vertices);
  p.set_edges(stats.edges);
  p.set_belief_nodes(stats.belief_nodes);
  p.set_observation_edges(stats.observation_edges);
  p.set_best_expected_cost(stats.best_cost);
  p.set_best_solved_probability(stats.best_solved_probability);
  return p;
}

pto::v1::PlanImprovement improvementToProto(const JobSnapshot& snapshot) {
  PTO_DEMAND(snapshot.best != nullptr);
  const core::PathTree& tree = *snapshot.best;
  pto::v1::PlanImprovement m;
  *m.mutable_tree() = io::pathTreeToProto(tree);
  m.set_elapsed(snapshot.best_elapsed);
  m.set_found_unix_micros(std::chrono::duration_cast<std::chrono::microseconds>(
                              snapshot.best_found.time_since_epoch())
                              .count());
  m.set_expected_cost(tree.expected_cost);
  for (const core::HypothesisTrajectory& t : tree.trajectories) {
    pto::v1::HypothesisCost* c = m.add_hypothesis_costs();
    c->set_hypothesis(t.name);
    c->set_solved(t.solved);
    c->set_cost(t.cost);
  }
  return m;
}

pto::v1::PlanFinal finalToProto(const JobSnapshot& s) {
  pto::v1::PlanFinal f;
  *f.mutable_progress() = progressToProto(s.progress);
  if (s.best) *f.mutable_tree() = io::pathTreeToProto(*s.best);
  f.set_message(s.message);
  switch (s.state) {
    case JobState::kCancelled:
      f.set_status(pto::v1::PLAN_STATUS_CANCELLED);
      f.set_termination(s.result ? core::toString(s.result->termination) : "cancelled");
      if (f.message().empty()) f.set_message("cancelled");
      break;
    case JobState::kFailed:
      f.set_status(pto::v1::PLAN_STATUS_FAILED);
      f.set_termination("not_started");
      break;
    case JobState::kDone: {
      const core::PlanResult& r = *s.result;
      f.set_termination(core::toString(r.termination));
      for (const std::string& h : r.unsolved) f.add_unsolved_hypotheses(h);
      if (!r.message.empty()) f.set_message(r.message);
      if (r.status == core::PlanStatus::kComplete) {
        f.set_status(pto::v1::PLAN_STATUS_COMPLETE);
      } else if (r.status == core::PlanStatus::kInvalidStart ||
                 r.status == core::PlanStatus::kInvalidGoal) {
        f.set_status(pto::v1::PLAN_STATUS_FAILED);
      } else if (stoppedByServerLimit(s)) {
        f.set_status(pto::v1::PLAN_STATUS_TIMED_OUT);
        if (f.message().empty()) {
          f.set_message(std::string("stopped by the server's ") + core::toString(r.termination) +
                        " limit before a complete tree");
        }
      } else {
        // No tree at all is not a proof that none exists (the planner proves no impossibility):
        // INCOMPLETE, saying so. NO_SOLUTION stays for a proven impossibility.
        f.set_status(pto::v1::PLAN_STATUS_INCOMPLETE);
        if (r.status == core::PlanStatus::kNoSolution) {
          f.set_message(std::string("no hypothesis reaches a goal yet: the planner stopped (") +
                        core::toString(r.termination) +
                        ") before finding a path to one; this does not prove there is none");
        }
      }
      break;
    }
    case JobState::kQueued:
    case JobState::kRunning:
      f.set_status(pto::v1::PLAN_STATUS_UNSPECIFIED);
      break;
  }
  return f;
}

pto::v1::Job jobToProto(const JobSnapshot& s, bool with_best) {
  pto::v1::Job job;
  job.set_job_id(s.id);
  job.set_state(jobStateToProto(s.state));
  if (!s.meta.scene_id.empty()) {
    job.mutable_scene()->set_scene_id(s.meta.scene_id);
    job.mutable_scene()->set_version(s.meta.scene_version);
  }
  job.set_label(s.meta.label);
  job.set_submitted_unix_ms(unixMillis(s.submitted));
  job.set_started_unix_ms(unixMillis(s.started));
  job.set_finished_unix_ms(unixMillis(s.finished));
  job.set_time_budget(s.time_budget);
  job.set_tree_dropped(s.tree_dropped);
  job.set_stopped_by(stoppedBy(s));
  job.set_scene_digest(s.meta.scene_digest);
  *job.mutable_progress() = progressToProto(s.progress);
  if (with_best && s.best) *job.mutable_best() = improvementToProto(s);
  if (isFinal(s.state)) {
    pto::v1::PlanFinal final = finalToProto(s);
    if (!with_best) final.clear_tree();
    *job.mutable_final() = std::move(final);
  }
  return job;
}

}  // namespace pto::server
