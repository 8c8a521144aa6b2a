#pragma once

// One benchmark run of the engine: a scene with its seed planned in a forked child process, so
// the child's peak resident memory is the run's own. The record is plain data (it crosses a
// pipe), with the best complete tree's expected cost sampled on a time grid.

#include <cstddef>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "pto/core/planning/planner.h"
#include "pto/core/world/scene.h"

namespace pto::bench {

/// Capacity of the time grid on which each run's progress is sampled.
inline constexpr std::size_t kGridPoints = 64;

/// Times (seconds) reported in tables and CSV files, those within the budget.
inline constexpr double kReportTimes[] = {0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 50, 100, 200, 500, 1000};

/// The progress grid for a budget, sorted: 40 log-spaced times from budget / 1000 (at most
/// 0.01 s) to the budget, and the report times within the budget.
[[nodiscard]] std::vector<double> progressGrid(double time_budget);

/// The index of time `t` in the grid (the last grid time not after t), -1 if before the first.
[[nodiscard]] int gridIndex(const std::vector<double>& grid, double t);

/// Plain data: copied byte for byte from the child to the parent.
struct RunRecord {
  int status = 0;                 ///< pto::core::PlanStatus as an integer
  int hypotheses = 0;
  bool complete = false;          ///< the final tree reaches a goal in every hypothesis
  double final_cost = 0.0;        ///< expected cost of the final tree (0 if none)
  double dp_cost = 0.0;           ///< the DP value behind the final tree (unshortened)
  core::PlannerStats stats;       ///< the planner's statistics at the end of the run
  /// Expected cost of the best complete tree found by grid time k; -1 while there is none.
  double cost_at[kGridPoints] = {};
  long peak_rss_kb = 0;           ///< the child's ru_maxrss
};
static_assert(std::is_trivially_copyable_v<RunRecord>, "RunRecord crosses a pipe as bytes");

/// A planner configuration compared in a suite: a name and the sampler's camera fraction.
struct Config {
  std::string name;
  double camera = 0.0;  ///< fraction of camera samples; goal keeps its share, uniform the rest
  /// The belief solver (kExhaustive: the unpruned reference solve).
  core::BeliefSolver::Strategy strategy = core::BeliefSolver::Strategy::kAuto;
  /// Edge evaluation (planner option edge_evaluation); absent: the scene's.
  std::optional<core::EdgeEvaluation> edges;
};

/// The scene with the configuration's sampler mix.
[[nodiscard]] core::Scene configured(core::Scene scene, const Config& config);

/// Plans `scene` in a forked child with the given belief solver; false when the child failed.
[[nodiscard]] bool runForked(const core::Scene& scene, core::BeliefSolver::Strategy strategy,
                             RunRecord& out);

}  // namespace pto::bench
