// pto-warm-bench: the roadmap cache and re-planning through the service (issue 15). The real
// PtoServer runs in this process on a loopback port; every figure is the server side's planner
// time at the first complete tree (PlanImprovement.elapsed), with the client's wall time from the
// call to that tree beside it, and cold and warm runs alternate in the same process, repetition
// by repetition:
//
//   1. warehouse: a stored scene, a first plan (cold: the cache has nothing for it) and a second
//      plan on the same version (warm: it starts from the first plan's roadmap), each stopping
//      at its first complete tree; each repetition stores the scene under a new id;
//   2. doors re-plan: a job on stored doors, then re-plans from its first observation node with
//      2 of the 8 hypotheses ruled out (possible_hypotheses = 6 names), cold (roadmap_cache off)
//      and warm (from the job's cached roadmap), each stopping at its first complete tree;
//   3. doors diff: a 1500-sample job on stored doors, then a new version with one obstacle moved
//      (by 0.2 m in x; obstacle r mod n in repetition r) and a job on it, cold (roadmap_cache off)
//      and warm (from version 1's roadmap rebased onto version 2 as the job replays it:
//      Planner::rebaseFrom with replay), each stopping at its first complete tree. Reported too:
//      the fraction of motions the rebase checked again (the server's metrics, counted once the
//      job has rebased the whole roadmap: the part its replay did not reach is rebased after its
//      final; the bench waits for that before the next job, so it does not delay it).
//
//   pto-warm-bench [--scenes DIR] [--reps 10] [--time 30]
//
// A benchmark, not a test: it reports and asserts nothing about the figures.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <thread>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <grpcpp/grpcpp.h>

#include "quantile.h"
#include "pto/core/base/log.h"
#include "pto/io/scene_proto_file.h"
#include "pto/server/pto_server.h"
#include "pto/v1/planner_service.grpc.pb.h"
#include "pto/v1/scene_service.grpc.pb.h"

namespace {

namespace v1 = pto::v1;

struct Stubs {
  std::unique_ptr<pto::server::PtoServer> server;
  std::unique_ptr<v1::PlannerService::Stub> planner;
  std::unique_ptr<v1::SceneService::Stub> scenes;
};

Stubs startServer() {
  pto::server::ServerOptions options;
  options.listen = "127.0.0.1:0";
  options.workers = 1;
  options.log_level = "warn";
  Stubs s;
  s.server = pto::server::PtoServer::start(options);
  auto channel = grpc::CreateChannel("127.0.0.1:" + std::to_string(s.server->port()),
                                     grpc::InsecureChannelCredentials());
  s.planner = v1::PlannerService::NewStub(channel);
  s.scenes = v1::SceneService::NewStub(channel);
  return s;
}

void putScene(Stubs& s, const std::string& id, const v1::Scene& scene) {
  grpc::ClientContext context;
  v1::PutSceneRequest put;
  put.set_scene_id(id);
  *put.mutable_scene() = scene;
  v1::SceneInfo info;
  const grpc::Status status = s.scenes->PutScene(&context, put, &info);
  if (!status.ok()) throw std::runtime_error("PutScene: " + status.error_message());
}

struct Run {
  double first_complete = -1.0;  ///< planner seconds (server side) at the first complete tree
  double wall_first_complete = -1.0;  ///< client seconds from the call to that tree
  std::string job_id;
  v1::PathTree tree;  ///< the final tree
  std::uint64_t vertices = 0;
};

Run plan(Stubs& s, const v1::PlanRequest& request) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::minutes(5));
  const auto called = std::chrono::steady_clock::now();
  auto reader = s.planner->Plan(&context, request);
  Run run;
  v1::PlanUpdate update;
  while (reader->Read(&update)) {
    run.job_id = update.job_id();
    if (update.has_improvement() && run.first_complete < 0.0 &&
        update.improvement().tree().solved_probability() >= 1.0 - 1e-9) {
      run.first_complete = update.improvement().elapsed();
      run.wall_first_complete =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - called).count();
    }
    if (update.has_final()) {
      run.tree = update.final().tree();
      run.vertices = update.final().progress().vertices();
    }
  }
  const grpc::Status status = reader->Finish();
  if (!status.ok()) throw std::runtime_error("Plan: " + status.error_message());
  return run;
}

v1::PlanRequest storedRequest(const std::string& id, std::uint64_t seed, double budget) {
  v1::PlanRequest r;
  r.mutable_stored()->set_scene_id(id);
  r.mutable_overrides()->set_seed(seed);
  r.mutable_overrides()->set_time_budget(budget);
  r.mutable_overrides()->set_stop_at_first_complete(true);
  return r;
}

void report(const char* what, std::vector<double> cold, std::vector<double> warm) {
  std::vector<double> ratios;
  for (std::size_t i = 0; i < cold.size() && i < warm.size(); ++i) {
    if (cold[i] > 0.0 && warm[i] > 0.0) ratios.push_back(cold[i] / warm[i]);
  }
  std::printf("%s: cold median %.1f ms (worst %.1f), warm median %.2f ms (worst %.2f), "
              "cold/warm median %.1fx (smallest %.1fx), %zu of %zu pairs complete\n",
              what, 1e3 * pto::bench::quantile(cold, 0.5), 1e3 * *std::max_element(cold.begin(), cold.end()),
              1e3 * pto::bench::quantile(warm, 0.5), 1e3 * *std::max_element(warm.begin(), warm.end()),
              ratios.empty() ? 0.0 : pto::bench::quantile(ratios, 0.5),
              ratios.empty() ? 0.0 : *std::min_element(ratios.begin(), ratios.end()),
              ratios.size(), cold.size());
}

/// Each repetition's cold and warm first complete trees, in planner and in client wall time.
struct Pairs {
  std::vector<double> cold, warm, cold_wall, warm_wall;
  void add(const Run& c, const Run& w) {
    cold.push_back(c.first_complete);
    warm.push_back(w.first_complete);
    cold_wall.push_back(c.wall_first_complete);
    warm_wall.push_back(w.wall_first_complete);
  }
  void report(const char* planner_time, const char* wall_time) const {
    ::report(planner_time, cold, warm);
    ::report(wall_time, cold_wall, warm_wall);
  }
};

void warehouse(Stubs& s, const v1::Scene& scene, int reps, double budget) {
  Pairs pairs;
  for (int r = 1; r <= reps; ++r) {
    const std::string id = "warehouse-" + std::to_string(r);
    putScene(s, id, scene);
    const Run first = plan(s, storedRequest(id, static_cast<std::uint64_t>(r), budget));
    const Run second = plan(s, storedRequest(id, static_cast<std::uint64_t>(r) + 1000, budget));
    std::printf("warehouse rep %d: first %.3f s (%llu vertices), second %.4f s (%llu vertices)\n",
                r, first.first_complete, static_cast<unsigned long long>(first.vertices),
                second.first_complete, static_cast<unsigned long long>(second.vertices));
    pairs.add(first, second);
  }
  pairs.report("warehouse, first plan (cold) / second plan (warm)",
               "warehouse, first plan (cold) / second plan (warm), client wall time");
}

/// `request` cold (roadmap_cache off) and as it is (warm), in repetition r's order: odd
/// repetitions cold first, even ones warm first.
/// `after_warm` runs after the warm one.
std::pair<Run, Run> coldAndWarm(Stubs& s, const v1::PlanRequest& request, int r,
                                const std::function<void()>& after_warm = [] {}) {
  v1::PlanRequest cold_request = request;
  (*cold_request.mutable_parameters())["roadmap_cache"] = "off";
  Run c, w;
  if (r % 2 == 1) {
    c = plan(s, cold_request);
    w = plan(s, request);
    after_warm();
  } else {
    w = plan(s, request);
    after_warm();
    c = plan(s, cold_request);
  }
  return {c, w};
}

int firstObservation(const v1::PathTree& tree) {
  for (int n = 0; n < tree.nodes_size(); ++n) {
    if (tree.nodes(n).kind() == v1::PathTreeNode::OBSERVATION) return n;
  }
  return 0;
}

void doorsReplan(Stubs& s, const v1::Scene& scene, int reps, double budget) {
  Pairs pairs;
  for (int r = 1; r <= reps; ++r) {
    const std::string id = "doors-" + std::to_string(r);
    putScene(s, id, scene);
    v1::PlanRequest first = storedRequest(id, static_cast<std::uint64_t>(r), budget);
    first.mutable_overrides()->set_stop_at_first_complete(false);
    first.mutable_overrides()->set_max_iterations(1500);
    const Run job = plan(s, first);
    const int node = firstObservation(job.tree);
    const v1::PathTreeNode& at = job.tree.nodes(node);
    v1::PlanRequest again;
    again.mutable_from_job()->set_job_id(job.job_id);
    again.mutable_from_job()->set_node(node);
    again.mutable_overrides()->set_seed(static_cast<std::uint64_t>(r) + 1000);
    again.mutable_overrides()->set_time_budget(budget);
    again.mutable_overrides()->set_stop_at_first_complete(true);
    // The node's belief less its first two hypotheses: 6 of 8 still possible.
    for (int k = 2; k < at.belief_size(); ++k) {
      again.mutable_overrides()->add_possible_hypotheses(job.tree.hypothesis_names(at.belief(k)));
    }
    const auto [c, w] = coldAndWarm(s, again, r);
    std::printf("doors rep %d: node %d (%d possible), cold %.4f s (%llu vertices), warm %.4f s "
                "(%llu vertices)\n",
                r, node, again.overrides().possible_hypotheses_size(), c.first_complete,
                static_cast<unsigned long long>(c.vertices), w.first_complete,
                static_cast<unsigned long long>(w.vertices));
    pairs.add(c, w);
  }
  pairs.report("doors re-plan from the first observation, 6 of 8 possible, cold / warm",
               "doors re-plan, client wall time");
}

/// A counter of the server's metrics (0 when absent).
double metric(Stubs& s, const std::string& name) {
  const std::string text = s.server->metrics().renderPrometheus();
  const std::size_t at = text.find("\n" + name + " ");
  return at == std::string::npos ? 0.0 : std::stod(text.substr(at + name.size() + 2));
}

void doorsDiff(Stubs& s, const v1::Scene& scene, int reps, double budget) {
  Pairs pairs;
  double rechecked = 0.0, reused = 0.0;
  for (int r = 1; r <= reps; ++r) {
    const std::string id = "doors-diff-" + std::to_string(r);
    putScene(s, id, scene);
    v1::PlanRequest first = storedRequest(id, static_cast<std::uint64_t>(r), budget);
    first.mutable_overrides()->set_stop_at_first_complete(false);
    first.mutable_overrides()->set_max_iterations(1500);
    (void)plan(s, first);
    v1::Scene moved = scene;
    const int k = r % moved.obstacles_size();
    auto* position = moved.mutable_obstacles(k)->mutable_pose()->mutable_position();
    position->set_x(position->x() + 0.2);
    putScene(s, id, moved);
    const v1::PlanRequest again = storedRequest(id, static_cast<std::uint64_t>(r) + 1000, budget);
    const double rechecked_before = metric(s, "pto_roadmap_cache_motions_rechecked_total");
    const double reused_before = metric(s, "pto_roadmap_cache_motions_reused_total");
    // The warm job's rebase is counted once it has rebased all of the roadmap (after its
    // final when the job stopped first): wait for it (at most 30 s).
    const auto rebased = [&] {
      for (int wait = 0; wait < 6000; ++wait) {
        if (metric(s, "pto_roadmap_cache_motions_rechecked_total") +
                metric(s, "pto_roadmap_cache_motions_reused_total") >
            rechecked_before + reused_before) {
          return;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    };
    const auto [c, w] = coldAndWarm(s, again, r, rebased);
    const double dr = metric(s, "pto_roadmap_cache_motions_rechecked_total") - rechecked_before;
    const double du = metric(s, "pto_roadmap_cache_motions_reused_total") - reused_before;
    rechecked += dr;
    reused += du;
    std::printf("doors diff rep %d: moved %s, cold %.4f s (wall %.4f s), warm %.4f s (wall %.4f s, "
                "%llu vertices), motions rechecked %.0f of %.0f\n",
                r, moved.obstacles(k).name().c_str(), c.first_complete, c.wall_first_complete,
                w.first_complete, w.wall_first_complete,
                static_cast<unsigned long long>(w.vertices), dr, dr + du);
    pairs.add(c, w);
  }
  pairs.report("doors diff, one obstacle moved, cold / warm (rebased), planner time",
               "doors diff, one obstacle moved, cold / warm (rebased), client wall time");
  std::printf("doors diff: the rebases checked %.0f of %.0f motions again (%.1f %%)\n", rechecked,
              rechecked + reused, 100.0 * rechecked / std::max(1.0, rechecked + reused));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"pto-warm-bench: the roadmap cache and re-planning through the service"};
  std::string scenes_dir = std::string(PTO_SOURCE_DIR) + "/scenes";
  int reps = 10;
  double budget = 30.0;
  std::vector<std::string> only;
  app.add_option("--scenes", scenes_dir, "the scenes folder");
  app.add_option("--reps", reps, "repetitions")->check(CLI::PositiveNumber);
  app.add_option("--time", budget, "time budget of each plan, seconds");
  app.add_option("--only", only, "warehouse, doors, doors-diff (default: all)");
  CLI11_PARSE(app, argc, argv);
  pto::core::log::setLevel(pto::core::log::Level::kWarn);
  Stubs s = startServer();
  auto runs = [&](const std::string& m) {
    return only.empty() || std::find(only.begin(), only.end(), m) != only.end();
  };
  if (runs("warehouse")) warehouse(s, pto::io::loadSceneProtoFile(scenes_dir + "/warehouse.json"), reps, budget);
  if (runs("doors")) doorsReplan(s, pto::io::loadSceneProtoFile(scenes_dir + "/doors.json"), reps, budget);
  if (runs("doors-diff")) {
    doorsDiff(s, pto::io::loadSceneProtoFile(scenes_dir + "/doors.json"), reps, budget);
  }
  return 0;
}
