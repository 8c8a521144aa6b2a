#include "bench_run.h"

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "pto/core/planning/problem.h"

namespace pto::bench {

std::vector<double> progressGrid(double time_budget) {
  const double end = time_budget > 0.0 ? time_budget : 10.0;
  const double start = std::min(0.01, end / 1000.0);
  constexpr int kLogPoints = 40;
  std::vector<double> grid;
  for (int k = 0; k < kLogPoints; ++k) {
    grid.push_back(start * std::pow(end / start, static_cast<double>(k) / (kLogPoints - 1)));
  }
  for (double t : kReportTimes) {
    if (t <= end * (1 + 1e-9)) grid.push_back(t);
  }
  std::sort(grid.begin(), grid.end());
  // Merge times closer than 0.1% (the budget appears twice).
  std::vector<double> merged;
  for (double t : grid) {
    if (merged.empty() || t > merged.back() * 1.001) merged.push_back(t);
  }
  merged.resize(std::min(merged.size(), kGridPoints));
  return merged;
}

int gridIndex(const std::vector<double>& grid, double t) {
  int index = -1;
  for (std::size_t k = 0; k < grid.size(); ++k) {
    if (grid[k] <= t * (1 + 1e-9)) index = static_cast<int>(k);
  }
  return index;
}

core::Scene configured(core::Scene scene, const Config& config) {
  scene.planner.sampler.camera = config.camera;
  scene.planner.sampler.uniform =
      1.0 - scene.planner.sampler.goal - config.camera - scene.planner.sampler.tree;
  if (config.edges) scene.planner.edge_evaluation = *config.edges;
  return scene;
}

namespace {

RunRecord runChild(const core::Scene& scene, core::BeliefSolver::Strategy strategy) {
  RunRecord rec;
  for (auto& c : rec.cost_at) c = -1.0;
  auto problem = core::Problem::create(scene);
  core::Planner planner(problem);
  planner.setBeliefStrategy(strategy);
  std::vector<std::pair<double, double>> improvements;  // (time, cost) of complete trees
  planner.onImprovement([&](const core::PathTree& tree, const core::PlannerStats& s) {
    if (tree.complete()) improvements.emplace_back(s.elapsed, tree.expected_cost);
  });
  const auto r = planner.solve();
  rec.status = static_cast<int>(r.status);
  rec.hypotheses = problem->hypotheses().size();
  rec.complete = r.status == core::PlanStatus::kComplete;
  rec.final_cost = r.tree ? r.tree->expected_cost : 0.0;
  rec.dp_cost = r.dp_cost;
  rec.stats = r.stats;
  const auto grid = progressGrid(scene.planner.time_budget);
  for (std::size_t k = 0; k < grid.size(); ++k) {
    for (const auto& [t, c] : improvements) {
      if (t <= grid[k]) rec.cost_at[k] = c;
    }
  }
  return rec;
}

}  // namespace

bool runForked(const core::Scene& scene, core::BeliefSolver::Strategy strategy, RunRecord& out) {
  int fds[2];
  if (pipe(fds) != 0) return false;
  const pid_t pid = fork();
  if (pid < 0) return false;
  if (pid == 0) {
    close(fds[0]);
    RunRecord rec = runChild(scene, strategy);
    const ssize_t n = write(fds[1], &rec, sizeof(rec));
    _exit(n == static_cast<ssize_t>(sizeof(rec)) ? 0 : 1);
  }
  close(fds[1]);
  ssize_t got = 0;
  while (got < static_cast<ssize_t>(sizeof(out))) {
    const ssize_t n = read(fds[0], reinterpret_cast<char*>(&out) + got, sizeof(out) - got);
    if (n <= 0) break;
    got += n;
  }
  close(fds[0]);
  int status = 0;
  struct rusage usage {};
  wait4(pid, &status, 0, &usage);
  out.peak_rss_kb = usage.ru_maxrss;
  return got == static_cast<ssize_t>(sizeof(out)) && WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

}  // namespace pto::bench
