// pto-bench: runs scenes x seeds through the engine and reports, per run, the time to the first
// complete path tree, the expected cost at fixed times, graph sizes and peak memory. Each run is
// a forked child process, so its peak resident memory (ru_maxrss) is its own.
//
//   pto-bench [--seeds 10] [--time 5] [--connection radius|knearest] [--gamma 1.0]
//             [--sampler-camera 0.0] [--csv out.csv] scenes/doors.json scenes/parking.json

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "pto/core/errors.h"
#include "pto/core/log.h"
#include "pto/core/planner.h"
#include "pto/core/problem.h"
#include "pto/server/scene_file.h"

namespace {

// Times (seconds) at which the best expected cost is sampled.
const std::vector<double> kSampleTimes = {0.1, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 60.0};

struct RunRecord {
  double first_complete = -1.0;
  double final_cost = 0.0;
  int complete = 0;
  double elapsed = 0.0;
  unsigned long long iterations = 0, vertices = 0, edges = 0, beliefs = 0, observation_edges = 0;
  double time_sampling = 0, time_collision = 0, time_observation = 0, time_dp = 0,
         time_extraction = 0;
  double cost_at[16] = {};  // NaN-free: -1 means no complete tree yet
  unsigned long long observation_queries = 0, renders = 0;
  long peak_rss_kb = 0;
};

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

RunRecord runChild(const pto::core::Scene& scene) {
  RunRecord rec;
  for (auto& c : rec.cost_at) c = -1.0;
  auto problem = pto::core::Problem::create(scene);
  pto::core::Planner planner(problem);
  std::vector<std::pair<double, double>> improvements;  // (time, cost) of complete trees
  planner.onImprovement([&](const pto::core::PathTree& tree, const pto::core::PlannerStats& s) {
    if (tree.complete()) improvements.emplace_back(s.elapsed, tree.expected_cost);
  });
  const auto r = planner.solve();
  const auto& s = r.stats;
  rec.first_complete = s.first_complete;
  rec.complete = r.status == pto::core::PlanStatus::kComplete;
  rec.final_cost = r.tree ? r.tree->expected_cost : 0.0;
  rec.elapsed = s.elapsed;
  rec.iterations = s.iterations;
  rec.vertices = s.vertices;
  rec.edges = s.edges;
  rec.beliefs = s.belief_nodes;
  rec.observation_edges = s.observation_edges;
  rec.time_sampling = s.time_sampling;
  rec.time_collision = s.time_collision;
  rec.time_observation = s.time_observation;
  rec.time_dp = s.time_dp;
  rec.time_extraction = s.time_extraction;
  rec.observation_queries = s.observation_queries;
  rec.renders = s.renders;
  for (std::size_t k = 0; k < kSampleTimes.size(); ++k) {
    for (const auto& [t, c] : improvements) {
      if (t <= kSampleTimes[k]) rec.cost_at[k] = c;
    }
  }
  return rec;
}

/// Runs one planner in a forked child and returns its record with the child's peak RSS.
bool runForked(const pto::core::Scene& scene, RunRecord& out) {
  int fds[2];
  if (pipe(fds) != 0) return false;
  const pid_t pid = fork();
  if (pid < 0) return false;
  if (pid == 0) {
    close(fds[0]);
    RunRecord rec = runChild(scene);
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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Benchmark the PTO engine over scenes and seeds"};
  std::vector<std::string> scenes;
  int seeds = 10;
  double time_budget = -1.0;
  std::string connection;
  double gamma = -1.0;
  double camera = -1.0;
  std::string csv_path;
  std::string observation;
  bool start_views = false;
  app.add_option("scenes", scenes, "scene files")->required();
  app.add_option("--observation", observation, "raycast or rendered (default: the scene's)");
  app.add_flag("--start-views", start_views, "add the camera views from the start position");
  app.add_option("--seeds", seeds, "seeds per scene (1..N)");
  app.add_option("--time", time_budget, "time budget per run, seconds (default: the scene's)");
  app.add_option("--connection", connection, "radius or knearest (default: the scene's)");
  app.add_option("--gamma", gamma, "gamma_factor (default: the scene's)");
  app.add_option("--sampler-camera", camera,
                 "fraction of camera samples (goal stays, uniform takes the rest)");
  app.add_option("--csv", csv_path, "write one row per run to this CSV file");
  CLI11_PARSE(app, argc, argv);
  pto::core::log::setLevel(pto::core::log::Level::kWarn);

  std::ofstream csv;
  if (!csv_path.empty()) {
    csv.open(csv_path);
    csv << "scene,seed,complete,first_complete_s,final_cost,elapsed_s,iterations,vertices,edges,"
           "belief_nodes,observation_edges,peak_rss_kb";
    for (double t : kSampleTimes) csv << ",cost_at_" << t;
    csv << "\n";
  }
  for (const auto& path : scenes) {
    pto::core::Scene base;
    try {
      base = pto::server::loadSceneFile(path);
    } catch (const pto::core::InvalidInputError& e) {
      std::fprintf(stderr, "%s: %s\n", path.c_str(), e.what());
      return 4;
    }
    if (time_budget >= 0.0) base.planner.time_budget = time_budget;
    if (connection == "radius") base.planner.connection = pto::core::ConnectionRule::kRadius;
    if (connection == "knearest") base.planner.connection = pto::core::ConnectionRule::kKNearest;
    if (gamma > 0.0) base.planner.gamma_factor = gamma;
    if (observation == "raycast") base.planner.observation_model = pto::core::ObservationModelKind::kRayCast;
    if (observation == "rendered") base.planner.observation_model = pto::core::ObservationModelKind::kRendered;
    if (start_views) base.planner.sampler.start_views = true;
    if (camera >= 0.0) {
      base.planner.sampler.camera = camera;
      base.planner.sampler.uniform = 1.0 - base.planner.sampler.goal - camera;
    }
    std::printf("== %s: %d seeds, %.1f s budget, %s, gamma %.2f, camera %.2f%s, %s camera\n",
                base.id.c_str(), seeds, base.planner.time_budget,
                base.planner.connection == pto::core::ConnectionRule::kRadius ? "radius" : "knearest",
                base.planner.gamma_factor, base.planner.sampler.camera,
                base.planner.sampler.start_views ? " + start views" : "",
                base.planner.observation_model == pto::core::ObservationModelKind::kRendered
                    ? "rendered"
                    : "ray-cast");
    std::printf("%4s %8s %9s %9s %8s %8s %8s %9s %7s %8s %8s\n", "seed", "complete", "first[s]",
                "cost", "end[s]", "iters", "verts", "edges", "beliefs", "obsedges", "rss[MB]");
    std::vector<double> firsts, costs, rss;
    std::vector<std::vector<double>> cost_at(kSampleTimes.size());
    int completes = 0;
    RunRecord sum{};
    for (int seed = 1; seed <= seeds; ++seed) {
      pto::core::Scene scene = base;
      scene.planner.seed = static_cast<std::uint64_t>(seed);
      RunRecord rec;
      if (!runForked(scene, rec)) {
        std::printf("%4d run failed\n", seed);
        continue;
      }
      std::printf("%4d %8s %9.3f %9.3f %8.3f %8llu %8llu %9llu %7llu %8llu %8.1f\n", seed,
                  rec.complete ? "yes" : "no", rec.first_complete, rec.final_cost, rec.elapsed,
                  rec.iterations,
                  rec.vertices, rec.edges, rec.beliefs, rec.observation_edges,
                  static_cast<double>(rec.peak_rss_kb) / 1024.0);
      std::fflush(stdout);
      completes += rec.complete;
      if (rec.first_complete >= 0.0) firsts.push_back(rec.first_complete);
      if (rec.complete) costs.push_back(rec.final_cost);
      rss.push_back(static_cast<double>(rec.peak_rss_kb) / 1024.0);
      for (std::size_t k = 0; k < kSampleTimes.size(); ++k) {
        if (rec.cost_at[k] >= 0.0) cost_at[k].push_back(rec.cost_at[k]);
      }
      sum.time_sampling += rec.time_sampling;
      sum.time_collision += rec.time_collision;
      sum.time_observation += rec.time_observation;
      sum.time_dp += rec.time_dp;
      sum.time_extraction += rec.time_extraction;
      sum.observation_queries += rec.observation_queries;
      sum.renders += rec.renders;
      sum.vertices += rec.vertices;
      sum.elapsed += rec.elapsed;
      if (csv.is_open()) {
        csv << base.id << "," << seed << "," << rec.complete << "," << rec.first_complete << ","
            << rec.final_cost << "," << rec.elapsed << "," << rec.iterations << "," << rec.vertices
            << "," << rec.edges << "," << rec.beliefs << "," << rec.observation_edges << ","
            << rec.peak_rss_kb;
        for (std::size_t k = 0; k < kSampleTimes.size(); ++k) csv << "," << rec.cost_at[k];
        csv << "\n";
      }
    }
    const double worst_first = firsts.empty() ? NAN : *std::max_element(firsts.begin(), firsts.end());
    std::printf("summary %s: %d/%d complete; first complete tree median %.3f s, worst %.3f s; "
                "final cost median %.3f; peak RSS median %.1f MB\n",
                base.id.c_str(), completes, seeds, median(firsts), worst_first, median(costs),
                median(rss));
    std::printf("  median expected cost at t:");
    for (std::size_t k = 0; k < kSampleTimes.size(); ++k) {
      if (kSampleTimes[k] > base.planner.time_budget + 1e-9) break;
      std::printf("  %.2gs=%.3f(%zu/%d)", kSampleTimes[k], median(cost_at[k]), cost_at[k].size(),
                  seeds);
    }
    const double total = std::max(sum.elapsed, 1e-9);
    std::printf("\n  time split: sampling+nn %.0f%%, collision %.0f%%, observation %.0f%%, "
                "dp %.0f%%, extraction %.0f%%\n",
                100 * sum.time_sampling / total, 100 * sum.time_collision / total,
                100 * sum.time_observation / total, 100 * sum.time_dp / total,
                100 * sum.time_extraction / total);
    std::printf("  observation: %llu queries, %.2f renders per query, %.0f queries per second of "
                "observation time\n",
                sum.observation_queries,
                static_cast<double>(sum.renders) / std::max(1ULL, sum.observation_queries),
                static_cast<double>(sum.observation_queries) / std::max(1e-9, sum.time_observation));
  }
  return 0;
}
