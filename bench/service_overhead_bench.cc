// pto-service-bench: what the planning service costs on top of the engine. The real PtoServer
// runs in this process on a loopback port and is called through the generated stub; the engine
// runs in-process on the same scene, seed and budget. Three measurements:
//
//   1. time to the first complete tree (stop_at_first_complete), in-process against a Plan call,
//      the two interleaved seed by seed (their order alternating), with the server's time split
//      into "before the planner" (request, conversion, Problem::create, queue), planner and
//      delivery;
//   2. improvement delivery latency on time-budgeted Plan calls: arrival (client wall clock)
//      minus found_unix_micros (server wall clock when the planner found the tree);
//   3. small-job throughput: K doors jobs with an iteration cap from 4 client threads against a
//      server with 1 and then 2 workers, and the same jobs in-process on 1 and 2 threads; two
//      passes of each in the order server, engine, engine, server, the faster pass counting;
//   4. cancel latency: a door_chain_10 Plan call is cancelled (CancelJob) --cancel-after seconds
//      into planning, mid-solve; the time from the CancelJob call to the final update's arrival.
//
// The machine may be shared: every measurement also reports the share of the machine's CPU that
// other processes used meanwhile (/proc/stat minus this process's own CPU time).
//
//   pto-service-bench [--scenes DIR] [--seeds 10] [--time 2] [--jobs 40] [--csv out.csv]
//                     [--only first,delivery,throughput,cancel] [--cancel-after 1.5]
//
// A benchmark, not a test: it reports and asserts nothing about the figures.

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <grpcpp/grpcpp.h>

#include "quantile.h"
#include "pto/core/base/errors.h"
#include "pto/core/base/log.h"
#include "pto/core/planning/planner.h"
#include "pto/core/planning/problem.h"
#include "pto/io/scene_file.h"
#include "pto/io/scene_proto_file.h"
#include "pto/server/pto_server.h"
#include "pto/v1/planner_service.grpc.pb.h"

namespace {

using Clock = std::chrono::steady_clock;
using pto::bench::quantile;

// A tree counts as complete when its solved prior mass is 1 up to rounding of the sum of priors.
constexpr double kCompleteTolerance = 1e-9;
// Added to a call's planning budget for its deadline, so that the deadline never shortens a job.
constexpr double kDeadlineSlackSeconds = 30.0;
// The small jobs of measurement 3 run on this scene.
constexpr const char* kThroughputScene = "doors";
// The scenes of measurements 1 and 2, files <name>.json in the scenes folder.
constexpr const char* kSceneNames[] = {"doors", "parking"};
// Measurement 4 cancels jobs on this scene (the belief graph of 1024 hypotheses).
constexpr const char* kCancelScene = "door_chain_10";

double secondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

std::int64_t unixMicrosNow() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

bool isComplete(double solved_probability) {
  return solved_probability >= 1.0 - kCompleteTolerance;
}

double largest(const std::vector<double>& values) {
  return values.empty() ? NAN : *std::max_element(values.begin(), values.end());
}

/// CPU time of the whole machine (every core, /proc/stat) and of this process, seconds: between
/// two samples it tells how much of the machine other processes used.
struct CpuSample {
  double machine_busy = 0.0;
  double machine_total = 0.0;  ///< idle included
  double self = 0.0;
};

CpuSample sampleCpu() {
  CpuSample sample;
  const double tick = 1.0 / static_cast<double>(sysconf(_SC_CLK_TCK));
  std::ifstream in("/proc/stat");
  std::string cpu;
  // user nice system idle iowait irq softirq steal
  double field[8] = {};
  if (in >> cpu && cpu == "cpu") {
    for (double& f : field) in >> f;
    sample.machine_total = tick * (field[0] + field[1] + field[2] + field[3] + field[4] +
                                   field[5] + field[6] + field[7]);
    sample.machine_busy = sample.machine_total - tick * (field[3] + field[4]);
  }
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const auto toSeconds = [](const timeval& t) {
    return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
  };
  sample.self = toSeconds(usage.ru_utime) + toSeconds(usage.ru_stime);
  return sample;
}

/// The share (0..1) of the machine's CPU time that other processes used between the samples;
/// NaN when /proc/stat could not be read.
double otherLoad(const CpuSample& from, const CpuSample& to) {
  const double total = to.machine_total - from.machine_total;
  if (!(total > 0.0)) return NAN;
  const double other = (to.machine_busy - from.machine_busy) - (to.self - from.self);
  return std::clamp(other / total, 0.0, 1.0);
}

/// What one run asks of the planner; applied alike to the in-process scene and the request.
struct RunSpec {
  std::uint64_t seed = 1;
  double time_budget = 2.0;
  std::uint64_t max_iterations = 0;
  bool stop_at_first_complete = false;
};

pto::core::Scene withSpec(pto::core::Scene scene, const RunSpec& spec) {
  scene.planner.seed = spec.seed;
  scene.planner.time_budget = spec.time_budget;
  scene.planner.max_iterations = spec.max_iterations;
  scene.planner.stop_at_first_complete = spec.stop_at_first_complete;
  return scene;
}

pto::v1::PlanRequest requestFor(const pto::v1::Scene& scene, const RunSpec& spec) {
  pto::v1::PlanRequest request;
  *request.mutable_inline_scene() = scene;
  pto::v1::PlanOverrides& o = *request.mutable_overrides();
  o.set_seed(spec.seed);
  o.set_time_budget(spec.time_budget);
  o.set_max_iterations(spec.max_iterations);
  o.set_stop_at_first_complete(spec.stop_at_first_complete);
  request.set_label("pto-service-bench");
  return request;
}

/// One scene in both forms: the engine's and the wire's.
struct BenchScene {
  std::string name;
  pto::core::Scene core;
  pto::v1::Scene wire;
};

// ---- In-process runs ----------------------------------------------------------------------------

struct EngineRun {
  double setup = 0.0;           ///< Problem::create and the Planner's constructor, seconds
  double first_complete = -1.0; ///< wall time from solve() to the first complete tree's callback
  double planner_elapsed = 0.0; ///< the planner's own elapsed time at the end
  std::uint64_t iterations = 0;
  bool complete = false;
};

EngineRun runEngine(const pto::core::Scene& base, const RunSpec& spec) {
  EngineRun run;
  const Clock::time_point setup_start = Clock::now();
  pto::core::Planner planner(pto::core::Problem::create(withSpec(base, spec)));
  run.setup = secondsSince(setup_start);
  Clock::time_point solve_start;
  planner.onImprovement([&](const pto::core::PathTree& tree, const pto::core::PlannerStats&) {
    if (run.first_complete < 0.0 && isComplete(tree.solved_probability)) {
      run.first_complete = secondsSince(solve_start);
    }
  });
  solve_start = Clock::now();
  const pto::core::PlanResult result = planner.solve();
  run.planner_elapsed = result.stats.elapsed;
  run.iterations = result.stats.iterations;
  run.complete = result.status == pto::core::PlanStatus::kComplete;
  return run;
}

// ---- Runs through the service -------------------------------------------------------------------

/// A PtoServer on a free loopback port and a connected stub.
class LocalService {
 public:
  LocalService(int workers, std::size_t max_queued) {
    pto::server::ServerOptions options;
    options.listen = "127.0.0.1:0";
    options.workers = workers;
    options.max_queued = max_queued;
    server_ = pto::server::PtoServer::start(options);
    channel_ = grpc::CreateChannel("127.0.0.1:" + std::to_string(server_->port()),
                                   grpc::InsecureChannelCredentials());
    if (!channel_->WaitForConnected(std::chrono::system_clock::now() + std::chrono::seconds(10))) {
      throw std::runtime_error("cannot connect to the in-process server");
    }
    stub_ = pto::v1::PlannerService::NewStub(channel_);
  }

  pto::v1::PlannerService::Stub& stub() { return *stub_; }

 private:
  std::unique_ptr<pto::server::PtoServer> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<pto::v1::PlannerService::Stub> stub_;
};

struct ServiceRun {
  bool ok = false;
  std::string error;
  double first_complete = -1.0;    ///< wall time from issuing the call to the first complete tree
  double first_planner = -1.0;     ///< its planner time (improvement.elapsed)
  double first_delivery = -1.0;    ///< its arrival minus found_unix_micros, seconds
  std::vector<double> deliveries;  ///< every improvement's arrival minus found, seconds
  double planner_elapsed = 0.0;    ///< final.progress.elapsed
  std::uint64_t iterations = 0;    ///< final.progress.iterations
  bool complete = false;
};

ServiceRun runService(pto::v1::PlannerService::Stub& stub, const pto::v1::Scene& scene,
                      const RunSpec& spec) {
  ServiceRun run;
  const pto::v1::PlanRequest request = requestFor(scene, spec);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::milliseconds(static_cast<std::int64_t>(
                           1000.0 * (spec.time_budget + kDeadlineSlackSeconds))));
  const Clock::time_point call_start = Clock::now();
  std::unique_ptr<grpc::ClientReader<pto::v1::PlanUpdate>> reader = stub.Plan(&context, request);
  pto::v1::PlanUpdate update;
  while (reader->Read(&update)) {
    if (update.has_improvement()) {
      const std::int64_t arrived = unixMicrosNow();
      const double wall = secondsSince(call_start);
      const pto::v1::PlanImprovement& improvement = update.improvement();
      const double delivery =
          1e-6 * static_cast<double>(arrived - improvement.found_unix_micros());
      run.deliveries.push_back(delivery);
      if (run.first_complete < 0.0 && isComplete(improvement.tree().solved_probability())) {
        run.first_complete = wall;
        run.first_planner = improvement.elapsed();
        run.first_delivery = delivery;
      }
    } else if (update.has_final()) {
      run.planner_elapsed = update.final().progress().elapsed();
      run.iterations = update.final().progress().iterations();
      run.complete = update.final().status() == pto::v1::PLAN_STATUS_COMPLETE;
    }
  }
  const grpc::Status status = reader->Finish();
  run.ok = status.ok();
  if (!run.ok) run.error = status.error_message();
  return run;
}

// ---- Output -------------------------------------------------------------------------------------

/// One value a row, long format: measurement, scene, configuration, index (the seed in
/// measurements 1 and 2, the pass in 3; 0: none), metric, value.
class CsvWriter {
 public:
  explicit CsvWriter(const std::string& path) {
    if (path.empty()) return;
    out_.open(path);
    if (!out_) throw std::runtime_error("--csv: cannot write '" + path + "'");
    out_ << "measurement,scene,config,index,metric,value\n";
  }

  void row(const std::string& measurement, const std::string& scene, const std::string& config,
           std::uint64_t index, const std::string& metric, double value) {
    if (!out_.is_open()) return;
    out_ << quoted(measurement) << ',' << quoted(scene) << ',' << quoted(config) << ',' << index
         << ',' << quoted(metric) << ',' << value << '\n';
  }

 private:
  /// The field as is, or in double quotes (inner ones doubled) when it holds a comma or quote.
  static std::string quoted(const std::string& field) {
    if (field.find_first_of(",\"") == std::string::npos) return field;
    std::string text = "\"";
    for (const char c : field) text += c == '"' ? std::string("\"\"") : std::string(1, c);
    return text + "\"";
  }

  std::ofstream out_;
};

/// `value` printed with the printf `format`, or "-" when it is NaN.
std::string shown(const char* format, double value) {
  if (std::isnan(value)) return "-";
  char text[32];
  std::snprintf(text, sizeof(text), format, value);
  return text;
}

/// Seconds; negative values (no such time) print as "-".
std::string seconds(double value) { return shown("%.3f", value >= 0.0 ? value : NAN); }
std::string millis(double value_seconds) { return shown("%.2f", 1e3 * value_seconds); }
std::string percent(double share) { return shown("%.0f%%", 100.0 * share); }

// ---- The measurements ---------------------------------------------------------------------------

struct Flags {
  std::string scenes_dir;
  int seeds = 10;
  double first_budget = 5.0;
  double time_budget = 2.0;
  int jobs = 40;
  std::uint64_t job_iterations = 300;
  double job_budget = 10.0;
  int client_threads = 4;
  std::string csv_path;
  std::vector<std::string> only;  ///< measurements to run; empty: all
  double cancel_after = 1.5;
  [[nodiscard]] bool runs(const std::string& m) const {
    return only.empty() || std::find(only.begin(), only.end(), m) != only.end();
  }
};

void measureFirstComplete(const BenchScene& scene, const Flags& flags,
                          pto::v1::PlannerService::Stub& stub, CsvWriter& csv) {
  std::printf("\n== 1. time to the first complete tree: %s, stop_at_first_complete, budget %.1f "
              "s\n",
              scene.name.c_str(), flags.first_budget);
  std::printf("%4s %10s %10s %9s | %11s %10s %11s | %12s %9s\n", "seed", "engine[s]", "server[s]",
              "diff[ms]", "srv pre[ms]", "srv plan[s]", "srv dlv[ms]", "engine setup", "iters");
  RunSpec spec;
  spec.time_budget = flags.first_budget;
  spec.stop_at_first_complete = true;
  // Warm both paths up (lazy initialisation, allocator, the connection) on a seed not reported.
  spec.seed = static_cast<std::uint64_t>(flags.seeds) + 1;
  (void)runEngine(scene.core, spec);
  (void)runService(stub, scene.wire, spec);

  std::vector<double> engine, service, diffs, pre, planner, delivery, setup;
  int same_iterations = 0;
  const CpuSample cpu_start = sampleCpu();
  for (int seed = 1; seed <= flags.seeds; ++seed) {
    spec.seed = static_cast<std::uint64_t>(seed);
    EngineRun e;
    ServiceRun s;
    if (seed % 2 == 1) {
      e = runEngine(scene.core, spec);
      s = runService(stub, scene.wire, spec);
    } else {
      s = runService(stub, scene.wire, spec);
      e = runEngine(scene.core, spec);
    }
    if (!s.ok) {
      std::printf("%4d server call failed: %s\n", seed, s.error.c_str());
      continue;
    }
    const bool both = e.first_complete >= 0.0 && s.first_complete >= 0.0;
    const double diff = both ? s.first_complete - e.first_complete : NAN;
    const double before = s.first_complete >= 0.0
                              ? s.first_complete - s.first_planner - s.first_delivery
                              : NAN;
    same_iterations += e.iterations == s.iterations;
    std::printf("%4d %10s %10s %9s | %11s %10s %11s | %9s ms %4llu/%llu\n", seed,
                seconds(e.first_complete).c_str(), seconds(s.first_complete).c_str(),
                millis(diff).c_str(), millis(before).c_str(), seconds(s.first_planner).c_str(),
                millis(s.first_delivery).c_str(), millis(e.setup).c_str(),
                static_cast<unsigned long long>(e.iterations),
                static_cast<unsigned long long>(s.iterations));
    std::fflush(stdout);
    if (e.first_complete >= 0.0) engine.push_back(e.first_complete);
    if (s.first_complete >= 0.0) {
      service.push_back(s.first_complete);
      pre.push_back(before);
      planner.push_back(s.first_planner);
      delivery.push_back(s.first_delivery);
    }
    if (both) diffs.push_back(diff);
    setup.push_back(e.setup);
    const auto row = [&](const char* config, const char* metric, double value) {
      csv.row("first_complete", scene.name, config, spec.seed, metric, value);
    };
    row("engine", "first_complete_s", e.first_complete);
    row("engine", "setup_s", e.setup);
    row("engine", "iterations", static_cast<double>(e.iterations));
    row("server", "first_complete_s", s.first_complete);
    row("server", "before_planner_s", before);
    row("server", "planner_s", s.first_planner);
    row("server", "delivery_s", s.first_delivery);
    row("server", "iterations", static_cast<double>(s.iterations));
  }
  const double other = otherLoad(cpu_start, sampleCpu());
  std::printf("summary %s: engine %zu/%d complete, median %s s, max %s s; server %zu/%d, median %s "
              "s, max %s s; per-seed difference median %s ms\n",
              scene.name.c_str(), engine.size(), flags.seeds,
              seconds(quantile(engine, 0.5)).c_str(), seconds(largest(engine)).c_str(),
              service.size(), flags.seeds, seconds(quantile(service, 0.5)).c_str(),
              seconds(largest(service)).c_str(),
              millis(quantile(diffs, 0.5)).c_str());
  std::printf("  server split (medians): before the planner %s ms, planner %s s, delivery %s ms; "
              "engine setup (Problem::create + Planner) %s ms; same iterations %d/%d; other "
              "processes' load %s\n",
              millis(quantile(pre, 0.5)).c_str(), seconds(quantile(planner, 0.5)).c_str(),
              millis(quantile(delivery, 0.5)).c_str(), millis(quantile(setup, 0.5)).c_str(),
              same_iterations, flags.seeds, percent(other).c_str());
  csv.row("first_complete", scene.name, "machine", 0, "other_load", other);
}

void measureDelivery(const BenchScene& scene, const Flags& flags,
                     pto::v1::PlannerService::Stub& stub, CsvWriter& csv) {
  std::printf("\n== 2. improvement delivery latency: %s, Plan calls of %.1f s\n",
              scene.name.c_str(), flags.time_budget);
  std::vector<double> all;
  RunSpec spec;
  spec.time_budget = flags.time_budget;
  const CpuSample cpu_start = sampleCpu();
  for (int seed = 1; seed <= flags.seeds; ++seed) {
    spec.seed = static_cast<std::uint64_t>(seed);
    const ServiceRun s = runService(stub, scene.wire, spec);
    if (!s.ok) {
      std::printf("%4d server call failed: %s\n", seed, s.error.c_str());
      continue;
    }
    for (const double d : s.deliveries) {
      all.push_back(d);
      csv.row("delivery", scene.name, "server", spec.seed, "latency_s", d);
    }
  }
  const double other = otherLoad(cpu_start, sampleCpu());
  std::printf("summary %s: %zu improvements over %d calls; latency median %s ms, p90 %s ms, max %s "
              "ms; other processes' load %s\n",
              scene.name.c_str(), all.size(), flags.seeds, millis(quantile(all, 0.5)).c_str(),
              millis(quantile(all, 0.9)).c_str(), millis(largest(all)).c_str(),
              percent(other).c_str());
  csv.row("delivery", scene.name, "machine", 0, "other_load", other);
}

/// Runs job(0) .. job(count - 1) on `threads` threads, each taking the next index until none is
/// left; returns the wall time in seconds.
double runPool(int threads, int count, const std::function<void(int)>& job) {
  std::atomic<int> next{0};
  const Clock::time_point start = Clock::now();
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&] {
      for (int i = next++; i < count; i = next++) job(i);
    });
  }
  for (std::thread& thread : pool) thread.join();
  return secondsSince(start);
}

struct JobTotals {
  std::atomic<int> complete{0};
  std::atomic<int> failed{0};
  std::atomic<std::int64_t> planner_micros{0};
};

/// One pass of the K jobs on one configuration.
struct Pass {
  double jobs_per_second = 0.0;
};

Pass reportPass(const std::string& scene, const std::string& config, int pass, int jobs,
                double wall, const JobTotals& totals, double other, CsvWriter& csv) {
  Pass result;
  result.jobs_per_second = static_cast<double>(jobs) / wall;
  const double mean_planner = 1e-6 * static_cast<double>(totals.planner_micros.load()) / jobs;
  std::printf("%-18s %4d %8.2f %8.2f %10.3f %6d/%d %6d %8s\n", config.c_str(), pass, wall,
              result.jobs_per_second, mean_planner, totals.complete.load(), jobs,
              totals.failed.load(), percent(other).c_str());
  std::fflush(stdout);
  const auto row = [&](const char* metric, double value) {
    csv.row("throughput", scene, config, static_cast<std::uint64_t>(pass), metric, value);
  };
  row("wall_s", wall);
  row("jobs_per_s", result.jobs_per_second);
  row("mean_planner_s", mean_planner);
  row("other_load", other);
  return result;
}

void measureThroughput(const BenchScene& scene, const Flags& flags, CsvWriter& csv) {
  std::printf("\n== 3. small-job throughput: %d %s jobs of %llu iterations (seeds 1..%d), server "
              "calls from %d client threads; two passes each, in the order server, engine, "
              "engine, server\n",
              flags.jobs, scene.name.c_str(), static_cast<unsigned long long>(flags.job_iterations),
              flags.jobs, flags.client_threads);
  std::printf("%-18s %4s %8s %8s %10s %8s %6s %8s\n", "config", "pass", "wall[s]", "jobs/s",
              "planner[s]", "complete", "failed", "other");
  const auto specFor = [&](int index) {
    RunSpec spec;
    spec.seed = static_cast<std::uint64_t>(index) + 1;
    spec.time_budget = flags.job_budget;
    spec.max_iterations = flags.job_iterations;
    return spec;
  };
  for (const int n : {1, 2}) {
    const std::string count = std::to_string(n);
    const std::string server_config = "server, " + count + (n == 1 ? " worker" : " workers");
    const std::string engine_config = "engine, " + count + (n == 1 ? " thread" : " threads");
    LocalService service(n, static_cast<std::size_t>(std::max(flags.jobs, 64)));
    const auto serverPass = [&](int pass) {
      JobTotals totals;
      const CpuSample from = sampleCpu();
      const double wall = runPool(flags.client_threads, flags.jobs, [&](int i) {
        const ServiceRun s = runService(service.stub(), scene.wire, specFor(i));
        if (!s.ok) ++totals.failed;
        if (s.complete) ++totals.complete;
        totals.planner_micros += static_cast<std::int64_t>(1e6 * s.planner_elapsed);
      });
      return reportPass(scene.name, server_config, pass, flags.jobs, wall, totals,
                        otherLoad(from, sampleCpu()), csv);
    };
    const auto enginePass = [&](int pass) {
      JobTotals totals;
      const CpuSample from = sampleCpu();
      const double wall = runPool(n, flags.jobs, [&](int i) {
        const EngineRun e = runEngine(scene.core, specFor(i));
        if (e.complete) ++totals.complete;
        totals.planner_micros += static_cast<std::int64_t>(1e6 * e.planner_elapsed);
      });
      return reportPass(scene.name, engine_config, pass, flags.jobs, wall, totals,
                        otherLoad(from, sampleCpu()), csv);
    };
    // Other load only ever slows a pass: each configuration's faster pass counts.
    const Pass server1 = serverPass(1);
    const Pass engine1 = enginePass(1);
    const Pass engine2 = enginePass(2);
    const Pass server2 = serverPass(2);
    const double server_best = std::max(server1.jobs_per_second, server2.jobs_per_second);
    const double engine_best = std::max(engine1.jobs_per_second, engine2.jobs_per_second);
    std::printf("summary %s / %s: %.2f / %.2f jobs/s (the faster pass of each), ratio %.2f\n",
                server_config.c_str(), engine_config.c_str(), server_best, engine_best,
                server_best / engine_best);
    csv.row("throughput", scene.name, server_config, 0, "best_jobs_per_s", server_best);
    csv.row("throughput", scene.name, engine_config, 0, "best_jobs_per_s", engine_best);
  }
}

/// Measurement 4: CancelJob on a running door_chain_10 job until its final update arrives.
void measureCancel(const BenchScene& scene, const Flags& flags, pto::v1::PlannerService::Stub& stub,
                   CsvWriter& csv) {
  std::printf("\n== 4. cancel latency: %s, CancelJob %.2f s into a 60 s Plan call\n",
              scene.name.c_str(), flags.cancel_after);
  std::printf("%4s %14s %12s %10s\n", "seed", "cancel->final", "iterations", "status");
  std::vector<double> latencies;
  for (int seed = 1; seed <= flags.seeds; ++seed) {
    RunSpec spec;
    spec.seed = static_cast<std::uint64_t>(seed);
    spec.time_budget = 60.0;
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(120));
    auto reader = stub.Plan(&context, requestFor(scene.wire, spec));
    pto::v1::PlanUpdate update;
    std::string job_id;
    std::atomic<bool> final_seen{false};
    Clock::time_point final_at;
    std::uint64_t iterations = 0;
    int status = 0;
    if (!reader->Read(&update)) throw std::runtime_error("the Plan stream ended at once");
    job_id = update.job_id();
    const Clock::time_point started = Clock::now();
    std::thread drain([&]() {
      pto::v1::PlanUpdate u;
      while (reader->Read(&u)) {
        if (u.has_final()) {
          final_at = Clock::now();
          iterations = u.final().progress().iterations();
          status = static_cast<int>(u.final().status());
          final_seen = true;
        }
      }
    });
    std::this_thread::sleep_until(started + std::chrono::milliseconds(
                                                static_cast<std::int64_t>(1e3 * flags.cancel_after)));
    grpc::ClientContext cancel_context;
    pto::v1::JobRequest request;
    request.set_job_id(job_id);
    pto::v1::Job job;
    const Clock::time_point cancel_at = Clock::now();
    const grpc::Status cancelled = stub.CancelJob(&cancel_context, request, &job);
    drain.join();
    (void)reader->Finish();
    if (!cancelled.ok() || !final_seen) {
      std::printf("%4d %14s\n", seed, cancelled.ok() ? "no final" : cancelled.error_message().c_str());
      continue;
    }
    const double latency = std::chrono::duration<double>(final_at - cancel_at).count();
    latencies.push_back(latency);
    std::printf("%4d %11s ms %12llu %10d\n", seed, millis(latency).c_str(),
                static_cast<unsigned long long>(iterations), status);
    csv.row("cancel", scene.name, "server", static_cast<std::uint64_t>(seed), "cancel_to_final_s",
            latency);
  }
  std::printf("summary %s: CancelJob -> final median %s ms, worst %s ms over %zu calls\n",
              scene.name.c_str(), millis(quantile(latencies, 0.5)).c_str(),
              millis(largest(latencies)).c_str(), latencies.size());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"The planning service's overhead against the engine in-process"};
  Flags flags;
#ifdef PTO_SOURCE_DIR
  flags.scenes_dir = std::string(PTO_SOURCE_DIR) + "/scenes";
#endif
  app.add_option("--scenes", flags.scenes_dir, "folder holding doors.json and parking.json");
  app.add_option("--seeds", flags.seeds, "seeds 1..N per scene (measurements 1 and 2)")
      ->check(CLI::Range(1, 1000));
  app.add_option("--first-budget", flags.first_budget,
                 "time budget of a stop-at-first-complete run, seconds")
      ->check(CLI::PositiveNumber);
  app.add_option("--time", flags.time_budget, "time budget of a delivery-latency call, seconds")
      ->check(CLI::PositiveNumber);
  app.add_option("--jobs", flags.jobs, "small jobs K of the throughput measurement")
      ->check(CLI::Range(1, 10000));
  app.add_option("--job-iterations", flags.job_iterations, "iteration cap of a small job")
      ->check(CLI::PositiveNumber);
  app.add_option("--job-budget", flags.job_budget, "time budget of a small job, seconds")
      ->check(CLI::PositiveNumber);
  app.add_option("--client-threads", flags.client_threads, "client threads calling Plan")
      ->check(CLI::Range(1, 64));
  app.add_option("--csv", flags.csv_path, "also write every figure to this CSV file");
  app.add_option("--only", flags.only, "measurements to run (default: all)")
      ->delimiter(',')
      ->check(CLI::IsMember({"first", "delivery", "throughput", "cancel"}));
  app.add_option("--cancel-after", flags.cancel_after,
                 "seconds into a door_chain_10 call at which measurement 4 cancels it")
      ->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  pto::core::log::setLevel(pto::core::log::Level::kWarn);

  std::vector<BenchScene> scenes;
  std::vector<std::string> names(std::begin(kSceneNames), std::end(kSceneNames));
  names.push_back(kCancelScene);
  for (const std::string& name : names) {
    const std::string path = flags.scenes_dir + "/" + name + ".json";
    try {
      scenes.push_back({name, pto::io::loadSceneFile(path),
                        pto::io::loadSceneProtoFile(path)});
    } catch (const pto::core::InvalidInputError& e) {
      std::fprintf(stderr, "%s: %s\n", path.c_str(), e.what());
      return 4;
    }
  }
  const BenchScene cancel_scene = scenes.back();
  scenes.pop_back();
  try {
    CsvWriter csv(flags.csv_path);
    std::printf("pto-service-bench: %u hardware threads\n", std::thread::hardware_concurrency());
    {
      // One job at a time: a single worker, like the single-threaded engine runs beside it.
      LocalService service(1, 64);
      for (const BenchScene& scene : scenes) {
        if (flags.runs("first")) measureFirstComplete(scene, flags, service.stub(), csv);
      }
      for (const BenchScene& scene : scenes) {
        if (flags.runs("delivery")) measureDelivery(scene, flags, service.stub(), csv);
      }
      if (flags.runs("cancel")) measureCancel(cancel_scene, flags, service.stub(), csv);
    }
    for (const BenchScene& scene : scenes) {
      if (scene.name == kThroughputScene && flags.runs("throughput")) {
        measureThroughput(scene, flags, csv);
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pto-service-bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
