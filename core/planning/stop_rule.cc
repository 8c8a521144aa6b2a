#include "pto/core/planning/stop_rule.h"

#include <utility>

namespace pto::core {

StopRule::StopRule(const PlannerOptions& options, std::function<bool()> cancelled,
                   Clock::time_point start)
    : max_iterations_(options.max_iterations),
      max_vertices_(options.max_vertices),
      max_memory_bytes_(options.max_memory_mb * 1024 * 1024),
      time_budget_(options.time_budget),
      cancelled_(std::move(cancelled)),
      start_(start) {}

double StopRule::elapsed() const {
  return std::chrono::duration<double>(Clock::now() - start_).count();
}

bool StopRule::outOfTime() const { return time_budget_ > 0.0 && elapsed() >= time_budget_; }

std::optional<Termination> StopRule::check(const State& state) const {
  if (cancelled()) return Termination::kCancelled;
  if (time_budget_ > 0.0 && elapsed() + state.final_solve_seconds >= time_budget_) {
    return Termination::kTimeBudget;
  }
  if (max_iterations_ > 0 && state.iterations >= max_iterations_) {
    return Termination::kIterationLimit;
  }
  if (max_vertices_ > 0 && state.vertices >= max_vertices_) return Termination::kGraphLimit;
  if (max_memory_bytes_ > 0 && state.iterations % kMemoryCheckInterval == 0 && state.memory_bytes &&
      state.memory_bytes() > max_memory_bytes_) {
    return Termination::kMemoryLimit;
  }
  return std::nullopt;
}

const char* toString(Termination termination) {
  switch (termination) {
    case Termination::kTimeBudget:
      return "time_budget";
    case Termination::kIterationLimit:
      return "iteration_limit";
    case Termination::kCancelled:
      return "cancelled";
    case Termination::kGraphLimit:
      return "graph_limit";
    case Termination::kMemoryLimit:
      return "memory_limit";
    case Termination::kFirstComplete:
      return "first_complete";
    case Termination::kNotStarted:
      return "not_started";
  }
  return "unknown";
}

}  // namespace pto::core
