// pto-bench: runs scenes x configurations x seeds through the engine and reports, per run, the
// time to the first complete path tree, the expected cost and success on a time grid, graph
// sizes, observation queries and renders, the time split and peak memory. Each run is a forked
// child process, so its peak resident memory (ru_maxrss) is its own.
//
//   pto-bench [--seeds 10] [--time 5] [--iterations 0] [--connection radius|k_nearest] [--gamma 1.0]
//             [--sampler-camera 0,0.5] [--sampler-tree 0.3]
//             [--dp bounded,incremental,exhaustive] [--csv out.csv] [--ompl-log out.log]
//             [--plot out/bench]
//             scenes/doors.json scenes/parking.json
//
// Every value of --sampler-camera is one configuration ("uniform" for 0, "camera_F" otherwise);
// with --dp, each is run with each belief solver (the name gets "+exhaustive" for the unpruned
// reference solve).

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "bench_run.h"
#include "ompl_log.h"
#include "plot.h"
#include "quantile.h"
#include "pto/core/base/errors.h"
#include "pto/core/base/log.h"
#include "pto/io/scene_file.h"

namespace {

using pto::bench::Config;
using pto::bench::ConfigRuns;
using pto::bench::RunRecord;
using pto::bench::quantile;


std::string configName(double camera) {
  if (camera <= 0.0) return "uniform";
  std::ostringstream name;
  name << "camera_" << camera;
  return name.str();
}

/// A file name for one scene out of a user's path: the path itself with one scene, else the
/// scene id before the extension ("out.log" -> "out_doors.log").
std::string perScenePath(const std::string& path, const std::string& scene_id, bool several) {
  if (!several) return path;
  const auto dot = path.find_last_of('.');
  const auto slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) {
    return path + "_" + scene_id;
  }
  return path.substr(0, dot) + "_" + scene_id + path.substr(dot);
}

const char* collisionName(pto::core::CollisionCheckerKind k) {
  switch (k) {
    case pto::core::CollisionCheckerKind::kExact:
      return "exact";
    case pto::core::CollisionCheckerKind::kFootprint:
      return "footprint";
    case pto::core::CollisionCheckerKind::kSpheres:
      break;
  }
  return "spheres";
}

std::vector<std::string> settings(const pto::core::Scene& s) {
  const auto& p = s.planner;
  std::ostringstream gamma;
  gamma << p.gamma_factor;
  return {"sampler.goal = " + std::to_string(p.sampler.goal),
          "sampler.uniform = " + std::to_string(p.sampler.uniform),
          "sampler.camera = " + std::to_string(p.sampler.camera),
          "sampler.tree = " + std::to_string(p.sampler.tree),
          std::string("sampler.start_views = ") + (p.sampler.start_views ? "1" : "0"),
          std::string("connection = ") +
              (p.connection == pto::core::ConnectionRule::kRadius ? "radius" : "k_nearest"),
          "gamma_factor = " + gamma.str(),
          std::string("observation_model = ") +
              (p.observation_model == pto::core::ObservationModelKind::kRendered ? "rendered"
                                                                                  : "ray_cast"),
          std::string("collision_checker = ") +
              collisionName(p.collision_checker),
          std::string("edge_evaluation = ") +
              (p.edge_evaluation == pto::core::EdgeEvaluation::kLazy ? "lazy" : "eager")};
}

/// Per-run costs at grid time k, +inf for runs without a complete tree by then.
std::vector<double> costsAt(const std::vector<RunRecord>& runs, std::size_t k) {
  std::vector<double> costs;
  for (const auto& r : runs) costs.push_back(r.cost_at[k] >= 0.0 ? r.cost_at[k] : INFINITY);
  return costs;
}

void writePlots(const std::string& prefix, const pto::bench::Experiment& e) {
  pto::bench::Figure fig;
  std::ostringstream title;
  title << e.name << ": " << e.run_count << " seeds per configuration, " << e.time_limit
        << " s budget";
  fig.title = title.str();
  fig.x_label = "time [s] (log scale)";
  fig.x_min = e.grid.front();
  fig.x_max = e.grid.back();
  fig.note = "Cost: median over all seeds, band 25-75%; a run without a complete tree counts as "
             "infinite\n(band up to the top: 75th percentile unsolved). " +
             pto::bench::hostName() + ", " + e.start_date + " UTC";
  pto::bench::Panel success{"success rate", 0.0, 1.02, true, {}};
  pto::bench::Panel cost{"expected cost of the tree", NAN, NAN, false, {}};
  for (const auto& c : e.configs) {
    // Success steps up at each run's first complete tree, exactly (not on the grid).
    pto::bench::Curve s{c.config.name, {e.grid.front()}, {0.0}, {}, {}};
    std::vector<double> firsts;
    for (const auto& r : c.runs) {
      if (r.stats.first_complete >= 0.0) firsts.push_back(r.stats.first_complete);
    }
    std::sort(firsts.begin(), firsts.end());
    for (std::size_t i = 0; i < firsts.size(); ++i) {
      s.x.push_back(std::max(firsts[i], e.grid.front()));
      s.y.push_back(static_cast<double>(i + 1) / static_cast<double>(c.runs.size()));
    }
    s.x.push_back(e.grid.back());
    s.y.push_back(s.y.back());
    pto::bench::Curve m{c.config.name, e.grid, {}, {}, {}};
    for (std::size_t k = 0; k < e.grid.size(); ++k) {
      const auto costs = costsAt(c.runs, k);
      const double med = quantile(costs, 0.5), lo = quantile(costs, 0.25),
                   hi = quantile(costs, 0.75);
      m.y.push_back(std::isfinite(med) ? med : NAN);
      m.lo.push_back(std::isfinite(lo) ? lo : NAN);
      m.hi.push_back(std::isfinite(lo) ? hi : NAN);
    }
    success.curves.push_back(s);
    cost.curves.push_back(m);
  }
  fig.panels = {success, cost};
  const std::string path = prefix + "_" + e.name;
  if (pto::bench::writeFigure(fig, path)) {
    std::printf("  plots: %s.svg, %s.png\n", path.c_str(), path.c_str());
  } else {
    std::fprintf(stderr, "cannot write %s.svg/.png\n", path.c_str());
  }
}

void printSummary(const std::string& scene_id, const ConfigRuns& c, double budget,
                  const std::vector<double>& grid) {
  std::vector<double> firsts, rss;
  int completes = 0;
  pto::core::PlannerStats sum;  // time and observation counters summed over the runs
  for (const auto& r : c.runs) {
    completes += r.complete;
    if (r.stats.first_complete >= 0.0) firsts.push_back(r.stats.first_complete);
    rss.push_back(static_cast<double>(r.peak_rss_kb) / 1024.0);
    sum.time_sampling += r.stats.time_sampling;
    sum.time_collision += r.stats.time_collision;
    sum.time_observation += r.stats.time_observation;
    sum.time_dp += r.stats.time_dp;
    sum.time_extraction += r.stats.time_extraction;
    sum.observation_queries += r.stats.observation_queries;
    sum.renders += r.stats.renders;
    sum.elapsed += r.stats.elapsed;
  }
  const double worst = firsts.empty() ? NAN : *std::max_element(firsts.begin(), firsts.end());
  std::printf("summary %s %s: %d/%zu complete; first complete tree median %.3f s, worst %.3f s; "
              "peak RSS median %.1f MB\n",
              scene_id.c_str(), c.config.name.c_str(), completes, c.runs.size(),
              quantile(firsts, 0.5), worst, quantile(rss, 0.5));
  std::printf("  success and median expected cost at t:");
  for (double t : pto::bench::kReportTimes) {
    if (t > budget * (1 + 1e-9)) break;
    const int k = pto::bench::gridIndex(grid, t);
    if (k < 0) continue;
    const auto costs = costsAt(c.runs, static_cast<std::size_t>(k));
    const auto solved = std::count_if(costs.begin(), costs.end(),
                                      [](double v) { return std::isfinite(v); });
    std::printf("  %gs %ld/%zu %.3f", t, static_cast<long>(solved), costs.size(),
                quantile(costs, 0.5));
  }
  const double total = std::max(sum.elapsed, 1e-9);
  std::printf("\n  time split: sampling+nn %.0f%%, collision %.0f%%, observation %.0f%%, "
              "dp %.0f%%, extraction %.0f%%\n",
              100 * sum.time_sampling / total, 100 * sum.time_collision / total,
              100 * sum.time_observation / total, 100 * sum.time_dp / total,
              100 * sum.time_extraction / total);
  std::printf("  observation: %llu queries, %.2f renders per query\n",
              static_cast<unsigned long long>(sum.observation_queries),
              static_cast<double>(sum.renders) /
                  static_cast<double>(std::max<std::uint64_t>(1, sum.observation_queries)));
}

void writeCsvHeader(std::ofstream& csv) {
  csv << "scene,config,seed,hypotheses,status,complete,first_complete_s,final_cost,elapsed_s,"
         "iterations,vertices,edges,belief_nodes,observation_edges,observation_queries,renders,"
         "time_sampling_s,time_collision_s,time_observation_s,time_dp_s,time_extraction_s,"
         "peak_rss_kb,beliefs_expanded,dp_cost,dp_runs,peak_graph_bytes";
  for (double t : pto::bench::kReportTimes) csv << ",cost_at_" << t << ",success_at_" << t;
  csv << "\n";
}

void writeCsvRow(std::ofstream& csv, const std::string& scene_id, const std::string& config,
                 int seed, const RunRecord& r, const std::vector<double>& grid, double budget) {
  const auto& st = r.stats;
  csv << scene_id << "," << config << "," << seed << "," << r.hypotheses << "," << r.status << ","
      << r.complete << "," << st.first_complete << "," << r.final_cost << "," << st.elapsed << ","
      << st.iterations << "," << st.vertices << "," << st.edges << "," << st.belief_nodes << ","
      << st.observation_edges << "," << st.observation_queries << "," << st.renders << ","
      << st.time_sampling << "," << st.time_collision << "," << st.time_observation << ","
      << st.time_dp << "," << st.time_extraction << "," << r.peak_rss_kb << ","
      << st.beliefs_expanded << "," << std::setprecision(12) << r.dp_cost << std::setprecision(6)
      << "," << st.dp_runs << "," << st.peak_memory_bytes;
  for (double t : pto::bench::kReportTimes) {
    const int k = t <= budget * (1 + 1e-9) ? pto::bench::gridIndex(grid, t) : -1;
    if (k < 0) {
      csv << ",,";  // beyond the budget, or before the grid
    } else {
      const double c = r.cost_at[k];
      csv << "," << (c >= 0.0 ? std::to_string(c) : "") << "," << (c >= 0.0 ? 1 : 0);
    }
  }
  csv << "\n";
}


/// The command line: which scenes, and what each run changes in them.
struct BenchOptions {
  std::vector<std::string> scenes;
  int seeds = 10;
  double time_budget = -1.0;
  std::uint64_t iterations = 0;
  std::string connection;
  double gamma = -1.0;
  std::vector<double> cameras;
  double tree = -1.0;
  std::string csv_path, ompl_path, plot_prefix;
  std::string observation;
  std::string collision;
  bool start_views = false;
  bool stop_at_first = false;
  std::vector<std::string> solvers;
  std::vector<std::string> edges;
};

void declareOptions(CLI::App& app, BenchOptions& o) {
  app.add_option("scenes", o.scenes, "scene files")->required();
  app.add_option("--observation", o.observation, "ray_cast or rendered (default: the scene's)")
      ->check(CLI::IsMember({"ray_cast", "raycast", "rendered"}));
  app.add_option("--collision", o.collision,
                 "collision_checker: spheres, exact or footprint (planar robots); default: "
                 "the scene's")
      ->check(CLI::IsMember({"spheres", "exact", "footprint"}));
  app.add_flag("--start-views", o.start_views, "add the camera views from the start position");
  app.add_flag("--stop-at-first-complete", o.stop_at_first,
               "end each run at its first complete tree (the scaling study)");
  app.add_option("--seeds", o.seeds, "seeds per scene and configuration (1..N)");
  app.add_option("--time", o.time_budget, "time budget per run, seconds (default: the scene's)");
  app.add_option("--iterations", o.iterations,
                 "iteration cap per run (0: the scene's); with --time 0, runs of equal iterations");
  app.add_option("--connection", o.connection, "radius or k_nearest (default: the scene's)")
      ->check(CLI::IsMember({"radius", "k_nearest", "knearest"}));
  app.add_option("--gamma", o.gamma, "gamma_factor (default: the scene's)");
  app.add_option("--sampler-camera", o.cameras,
                 "fractions of camera samples, one configuration each, comma separated "
                 "(goal keeps its share, uniform takes the rest; default: the scene's)")
      ->delimiter(',');
  app.add_option("--sampler-tree", o.tree,
                 "fraction of samples near the best tree (sampler.tree; uniform gives it up; "
                 "default: the scene's)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--dp", o.solvers,
                 "belief solvers, comma separated: auto (default: bounded above 16 hypotheses, "
                 "incremental up to 16), bounded, incremental (the whole graph, kept between "
                 "solves), exhaustive (the unpruned reference, rebuilt at every solve); one "
                 "configuration each")
      ->delimiter(',')
      ->check(CLI::IsMember({"auto", "bounded", "incremental", "exhaustive"}));
  app.add_option("--edges", o.edges,
                 "edge_evaluation, comma separated: eager, lazy; one configuration each "
                 "(default: the scene's)")
      ->delimiter(',')
      ->check(CLI::IsMember({"eager", "lazy"}));
  app.add_option("--csv", o.csv_path, "write one row per run to this CSV file");
  app.add_option("--ompl-log", o.ompl_path,
                 "write an OMPL benchmark log (one per scene: FILE, or FILE_<scene> for several)");
  app.add_option("--plot", o.plot_prefix,
                 "write PREFIX_<scene>.svg and .png: success and expected cost against time");
}

/// The command line's planner options over the scene's own.
void applyOptions(const BenchOptions& o, pto::core::PlannerOptions& planner) {
  if (o.time_budget >= 0.0) planner.time_budget = o.time_budget;
  if (o.iterations > 0) planner.max_iterations = o.iterations;
  if (o.connection == "radius") planner.connection = pto::core::ConnectionRule::kRadius;
  // "knearest" is the spelling before k_nearest (the proto's K_NEAREST), still accepted.
  if (o.connection == "k_nearest" || o.connection == "knearest") {
    planner.connection = pto::core::ConnectionRule::kKNearest;
  }
  if (o.gamma > 0.0) planner.gamma_factor = o.gamma;
  using pto::core::ObservationModelKind;
  // "raycast" is the spelling before ray_cast (the proto's RAY_CAST), still accepted.
  if (o.observation == "ray_cast" || o.observation == "raycast") {
    planner.observation_model = ObservationModelKind::kRayCast;
  }
  if (o.observation == "rendered") planner.observation_model = ObservationModelKind::kRendered;
  using pto::core::CollisionCheckerKind;
  if (o.collision == "spheres") planner.collision_checker = CollisionCheckerKind::kSpheres;
  if (o.collision == "exact") planner.collision_checker = CollisionCheckerKind::kExact;
  if (o.collision == "footprint") planner.collision_checker = CollisionCheckerKind::kFootprint;
  if (o.tree >= 0.0) {
    planner.sampler.uniform += planner.sampler.tree - o.tree;
    planner.sampler.tree = o.tree;
  }
  if (o.start_views) planner.sampler.start_views = true;
  if (o.stop_at_first) planner.stop_at_first_complete = true;
}

/// One configuration per camera fraction and belief solver.
std::vector<Config> makeConfigs(const BenchOptions& o, const pto::core::PlannerOptions& planner) {
  std::vector<Config> configs;
  std::vector<double> mixes = o.cameras;
  if (mixes.empty()) mixes.push_back(planner.sampler.camera);
  std::vector<std::string> solvers = o.solvers;
  if (solvers.empty()) solvers.push_back("auto");
  std::vector<std::string> edges = o.edges;
  if (edges.empty()) edges.push_back("");
  for (double c : mixes) {
    for (const auto& solver : solvers) {
      using Strategy = pto::core::BeliefSolver::Strategy;
      const Strategy strategy = solver == "exhaustive" ? Strategy::kExhaustive
                                : solver == "bounded"  ? Strategy::kBounded
                                : solver == "incremental" ? Strategy::kIncremental
                                                          : Strategy::kAuto;
      for (const auto& e : edges) {
        std::optional<pto::core::EdgeEvaluation> evaluation;
        if (e == "eager") evaluation = pto::core::EdgeEvaluation::kEager;
        if (e == "lazy") evaluation = pto::core::EdgeEvaluation::kLazy;
        configs.push_back({configName(c) + (solver == "auto" ? "" : "+" + solver) +
                               (e.empty() ? "" : "+" + e),
                           c, strategy, evaluation});
      }
    }
  }
  return configs;
}

/// Where a scene's runs stand, for the progress line on a terminal.
struct Progress {
  bool terminal = false;
  std::chrono::steady_clock::time_point started;
  int done = 0;
  int total = 0;
  double budget = 0.0;
};

void printRunHeader(const std::string& scene_id, const ConfigRuns& runs, int seeds, double budget) {
  std::printf("== %s %s: %d seeds, %.1f s budget\n", scene_id.c_str(), runs.config.name.c_str(),
              seeds, budget);
  for (const auto& s : runs.settings) std::printf("   %s\n", s.c_str());
  std::printf("%4s %8s %9s %9s %12s %8s %8s %8s %9s %7s %8s %8s %8s\n", "seed", "complete",
              "first[s]", "cost", "dp", "end[s]", "iters", "verts", "edges", "beliefs",
              "expanded", "obsedges", "rss[MB]");
}

void printRun(int seed, const RunRecord& rec) {
  const auto& st = rec.stats;
  std::printf("%4d %8s %9.3f %9.3f %12.9f %8.3f %8" PRIu64 " %8" PRIu64 " %9" PRIu64
              " %7" PRIu64 " %8" PRIu64 " %8" PRIu64 " %8.1f\n",
              seed, rec.complete ? "yes" : "no", st.first_complete, rec.final_cost, rec.dp_cost,
              st.elapsed, st.iterations, st.vertices, st.edges, st.belief_nodes,
              st.beliefs_expanded, st.observation_edges,
              static_cast<double>(rec.peak_rss_kb) / 1024.0);
  std::fflush(stdout);
}

/// Every seed of one configuration, each in a forked child.
ConfigRuns runConfig(const pto::core::Scene& base, const Config& config, int seeds,
                     const pto::bench::Experiment& experiment, Progress& progress,
                     std::ofstream& csv) {
  const pto::core::Scene scene_config = pto::bench::configured(base, config);
  ConfigRuns runs{config, settings(scene_config), {}};
  printRunHeader(base.id, runs, seeds, progress.budget);
  for (int seed = 1; seed <= seeds; ++seed) {
    if (progress.terminal) {
      const double spent = std::chrono::duration<double>(std::chrono::steady_clock::now() -
                                                         progress.started).count();
      std::fprintf(stderr, "\r\033[K[%d/%d] %s %s seed %d, %.0f s elapsed, about %.0f s left",
                   progress.done + 1, progress.total, base.id.c_str(), config.name.c_str(), seed,
                   spent, (progress.total - progress.done) * progress.budget);
    }
    pto::core::Scene scene = scene_config;
    scene.planner.seed = static_cast<std::uint64_t>(seed);
    RunRecord rec;
    const bool ok = pto::bench::runForked(scene, config.strategy, rec);
    ++progress.done;
    if (progress.terminal) std::fprintf(stderr, "\r\033[K");
    if (!ok) {
      std::printf("%4d run failed\n", seed);
      continue;
    }
    printRun(seed, rec);
    runs.runs.push_back(rec);
    if (csv.is_open()) {
      writeCsvRow(csv, base.id, config.name, seed, rec, experiment.grid, progress.budget);
    }
  }
  printSummary(base.id, runs, progress.budget, experiment.grid);
  return runs;
}

/// Every configuration and seed of one scene, then its OMPL log and plots.
void runScene(const std::string& path, pto::core::Scene base, const BenchOptions& o,
              std::ofstream& csv) {
  applyOptions(o, base.planner);
  const std::vector<Config> configs = makeConfigs(o, base.planner);
  const double budget = base.planner.time_budget;
  pto::bench::Experiment experiment;
  experiment.name = base.id;
  experiment.start_date = pto::bench::utcNow();
  experiment.time_limit = budget;
  experiment.memory_limit = static_cast<double>(base.planner.max_memory_mb);
  experiment.run_count = o.seeds;
  experiment.grid = pto::bench::progressGrid(budget);
  experiment.setup = "scene " + path + " (" + base.id + "), seeds 1.." + std::to_string(o.seeds);
  Progress progress;
  progress.terminal = isatty(STDERR_FILENO) != 0;
  progress.started = std::chrono::steady_clock::now();
  progress.total = o.seeds * static_cast<int>(configs.size());
  progress.budget = budget;
  for (const auto& config : configs) {
    experiment.configs.push_back(runConfig(base, config, o.seeds, experiment, progress, csv));
  }
  experiment.total_time =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - progress.started).count();
  if (!o.ompl_path.empty()) {
    const std::string log = perScenePath(o.ompl_path, base.id, o.scenes.size() > 1);
    if (pto::bench::writeOmplLog(log, experiment)) {
      std::printf("  OMPL log: %s\n", log.c_str());
    } else {
      std::fprintf(stderr, "cannot write %s\n", log.c_str());
    }
  }
  if (!o.plot_prefix.empty()) writePlots(o.plot_prefix, experiment);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Benchmark the PTO engine over scenes, configurations and seeds"};
  BenchOptions options;
  declareOptions(app, options);
  CLI11_PARSE(app, argc, argv);
  pto::core::log::setLevel(pto::core::log::Level::kWarn);
  std::ofstream csv;
  if (!options.csv_path.empty()) {
    csv.open(options.csv_path);
    writeCsvHeader(csv);
  }
  for (const auto& path : options.scenes) {
    pto::core::Scene base;
    try {
      base = pto::io::loadSceneFile(path);
    } catch (const pto::core::InvalidInputError& e) {
      std::fprintf(stderr, "%s: %s\n", path.c_str(), e.what());
      return 4;
    }
    runScene(path, std::move(base), options, csv);
  }
  return 0;
}
