// pto-replicas-bench: what sharing jobs through PostgreSQL costs and gives (issue 18). It starts
// a throwaway PostgreSQL 15 cluster (server/testing/postgres_cluster.h) and measures:
//
//   1. first: the time from a Plan call to its first complete tree (an improvement solving every
//      hypothesis) on doors, stop_at_first_complete, seed by seed, through an in-process server
//      with the file registry (--data-dir) and one with --database-url, the two interleaved
//      (their order alternating); the added latency is the per-seed difference;
//   2. throughput: K small doors jobs (an iteration cap) submitted with SubmitPlan round-robin
//      to 1 and then 2 in-process replicas (1 worker each) on one database, until every row is
//      done; passes in the order 1, 2, 2, 1, the faster of each counting;
//   3. takeover: two pto-server processes (--lease-seconds 1); a long job's owner is SIGKILLed;
//      the time from its lease's expiry (the row's lease_until, which nobody renews after the
//      kill) to the row being claimed again (attempt 2), polled every 5 ms.
//
//   pto-replicas-bench [--scenes DIR] [--seeds 10] [--jobs 40] [--iterations 300]
//                      [--kills 3] [--only first,throughput,takeover]
//
// A benchmark, not a test: it reports and asserts nothing about the figures.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <grpcpp/grpcpp.h>

#include "quantile.h"
#include "pto/core/base/log.h"
#include "pto/io/scene_proto_file.h"
#include "pto/server/postgres_connection.h"
#include "pto/server/pto_server.h"
#include "pto/server/testing/postgres_cluster.h"
#include "pto/v1/planner_service.grpc.pb.h"
#include "pto/v1/scene_service.grpc.pb.h"

namespace {

using Clock = std::chrono::steady_clock;
using pto::bench::quantile;
using pto::server::PgParam;
using pto::server::PostgresConnection;

double secondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

void deadline(grpc::ClientContext& context, int seconds = 60) {
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(seconds));
}

/// A server (in-process or a process) reached through its stubs.
struct Stubs {
  std::unique_ptr<pto::v1::PlannerService::Stub> planner;
  std::unique_ptr<pto::v1::SceneService::Stub> scenes;

  void connect(int port) {
    auto channel = grpc::CreateChannel("127.0.0.1:" + std::to_string(port),
                                       grpc::InsecureChannelCredentials());
    if (!channel->WaitForConnected(std::chrono::system_clock::now() + std::chrono::seconds(20))) {
      throw std::runtime_error("cannot connect to port " + std::to_string(port));
    }
    planner = pto::v1::PlannerService::NewStub(channel);
    scenes = pto::v1::SceneService::NewStub(channel);
  }
  void put(const pto::v1::Scene& scene) {
    grpc::ClientContext context;
    deadline(context);
    pto::v1::PutSceneRequest put;
    put.set_scene_id("doors");
    *put.mutable_scene() = scene;
    pto::v1::SceneInfo info;
    if (!scenes->PutScene(&context, put, &info).ok()) throw std::runtime_error("PutScene failed");
  }
};

struct InProcess {
  std::unique_ptr<pto::server::PtoServer> server;
  Stubs stubs;
  explicit InProcess(pto::server::ServerOptions options) {
    options.listen = "127.0.0.1:0";
    options.workers = 1;
    options.max_queued = 10000;
    options.log_level = "warn";
    server = pto::server::PtoServer::start(options);
    stubs.connect(server->port());
  }
};

pto::v1::PlanRequest doors(std::uint64_t seed) {
  pto::v1::PlanRequest request;
  request.mutable_stored()->set_scene_id("doors");
  request.mutable_overrides()->set_seed(seed);
  return request;
}

/// Seconds from the call to the first improvement that solves every hypothesis; -1 if none.
double firstComplete(Stubs& stubs, std::uint64_t seed) {
  pto::v1::PlanRequest request = doors(seed);
  request.mutable_overrides()->set_stop_at_first_complete(true);
  request.mutable_overrides()->set_time_budget(20);
  grpc::ClientContext context;
  deadline(context);
  const auto start = Clock::now();
  auto reader = stubs.planner->Plan(&context, request);
  pto::v1::PlanUpdate update;
  double seconds = -1;
  while (reader->Read(&update)) {
    if (seconds >= 0 || !update.has_improvement()) continue;
    bool all = update.improvement().hypothesis_costs_size() > 0;
    for (const auto& h : update.improvement().hypothesis_costs()) all = all && h.solved();
    if (all) seconds = secondsSince(start);
  }
  (void)reader->Finish();
  return seconds;
}

void measureFirst(const pto::server::testing::PostgresCluster& cluster,
                  const pto::v1::Scene& scene, int seeds) {
  const std::string dir = "/tmp/pto-replicas-bench-" + std::to_string(::getpid());
  pto::server::ServerOptions files;
  files.data_dir = dir;
  pto::server::ServerOptions database;
  database.database_url = cluster.freshDatabase("first");
  InProcess with_files(files);
  InProcess with_database(database);
  with_files.stubs.put(scene);
  with_database.stubs.put(scene);
  std::vector<double> file_s, db_s, added;
  for (int seed = 1; seed <= seeds; ++seed) {
    double f = 0, d = 0;
    if (seed % 2 == 0) {
      f = firstComplete(with_files.stubs, seed);
      d = firstComplete(with_database.stubs, seed);
    } else {
      d = firstComplete(with_database.stubs, seed);
      f = firstComplete(with_files.stubs, seed);
    }
    if (f < 0 || d < 0) continue;
    file_s.push_back(f * 1e3);
    db_s.push_back(d * 1e3);
    added.push_back((d - f) * 1e3);
  }
  std::printf("first complete tree, doors, %zu seeds: file registry median %.2f ms, database "
              "median %.2f ms; added per seed: median %.2f ms (p25 %.2f, p75 %.2f)\n",
              added.size(), quantile(file_s, 0.5), quantile(db_s, 0.5), quantile(added, 0.5),
              quantile(added, 0.25), quantile(added, 0.75));
  std::filesystem::remove_all(dir);
}

/// K jobs round-robin over `replicas`, until every row is done; jobs per second.
double throughputPass(std::vector<std::unique_ptr<InProcess>>& replicas, const std::string& url,
                      int jobs, std::uint64_t iterations) {
  PostgresConnection db(url);
  (void)db.run("DELETE FROM pto_jobs");
  const auto start = Clock::now();
  for (int n = 0; n < jobs; ++n) {
    pto::v1::PlanRequest request = doors(static_cast<std::uint64_t>(n + 1));
    request.mutable_overrides()->set_max_iterations(iterations);
    grpc::ClientContext context;
    deadline(context);
    pto::v1::Job job;
    if (!replicas[n % replicas.size()]->stubs.planner->SubmitPlan(&context, request, &job).ok()) {
      throw std::runtime_error("SubmitPlan failed");
    }
  }
  while (true) {
    auto open = db.run("SELECT count(*) FROM pto_jobs WHERE state IN ('queued', 'running')");
    if (open && open->integer(0, 0) == 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return jobs / secondsSince(start);
}

void measureThroughput(const pto::server::testing::PostgresCluster& cluster, int jobs,
                       std::uint64_t iterations, const pto::v1::Scene& scene) {
  double best[3] = {0, 0, 0};
  for (const int n : {1, 2, 2, 1}) {
    const std::string url = cluster.freshDatabase("throughput_" + std::to_string(n) + "_" +
                                                  std::to_string(best[n] > 0 ? 2 : 1));
    pto::server::ServerOptions options;
    options.database_url = url;
    std::vector<std::unique_ptr<InProcess>> replicas;
    for (int i = 0; i < n; ++i) replicas.push_back(std::make_unique<InProcess>(options));
    replicas[0]->stubs.put(scene);
    const double rate = throughputPass(replicas, url, jobs, iterations);
    std::printf("  %d replica(s): %.2f jobs/s\n", n, rate);
    best[n] = std::max(best[n], rate);
  }
  std::printf("throughput, %d doors jobs of %llu iterations, 1 worker per replica: 1 replica "
              "%.2f jobs/s, 2 replicas %.2f jobs/s: %.2fx\n",
              jobs, static_cast<unsigned long long>(iterations), best[1], best[2],
              best[2] / best[1]);
}

/// pto-server as a process; its port from its "listening on" line.
struct Process {
  pid_t pid = -1;
  int port = 0;
  Process(const std::string& url) {
    int out[2];
    if (::pipe(out) != 0) throw std::runtime_error("pipe");
    pid = ::fork();
    if (pid == 0) {
      ::dup2(out[1], 1);
      ::close(out[0]);
      ::execl(PTO_SERVER_BINARY, PTO_SERVER_BINARY, "--listen", "127.0.0.1:0", "--database-url",
              url.c_str(), "--workers", "1", "--lease-seconds", "1", "--log-level", "error",
              static_cast<char*>(nullptr));
      ::_exit(127);
    }
    ::close(out[1]);
    FILE* lines = ::fdopen(out[0], "r");
    char line[512];
    while (port == 0 && std::fgets(line, sizeof(line), lines) != nullptr) {
      const char* at = std::strstr(line, "listening on ");
      if (at != nullptr) port = std::atoi(std::strrchr(line, ':') + 1);
    }
    // The pipe stays open (the server may print more); closed when this process exits.
    if (port == 0) throw std::runtime_error("pto-server did not start");
  }
  void kill() {
    if (pid <= 0) return;
    ::kill(pid, SIGKILL);
    ::waitpid(pid, nullptr, 0);
    pid = -1;
  }
  ~Process() { kill(); }
};

void measureTakeover(const pto::server::testing::PostgresCluster& cluster,
                     const pto::v1::Scene& scene, int kills) {
  const std::string url = cluster.freshDatabase("takeover");
  std::vector<std::unique_ptr<Process>> processes(2);
  std::vector<Stubs> stubs(2);
  std::vector<std::string> ids(2);
  auto start = [&](std::size_t i) {
    processes[i] = std::make_unique<Process>(url);
    stubs[i].connect(processes[i]->port);
    grpc::ClientContext context;
    deadline(context);
    pto::v1::ServerInfo info;
    (void)stubs[i].planner->GetServerInfo(&context, {}, &info);
    ids[i] = info.replica_id();
  };
  start(0);
  start(1);
  stubs[0].put(scene);
  PostgresConnection db(url);
  std::vector<double> delays;
  for (int k = 0; k < kills; ++k) {
    pto::v1::PlanRequest request = doors(static_cast<std::uint64_t>(k + 1));
    request.mutable_overrides()->set_time_budget(30);
    grpc::ClientContext context;
    deadline(context);
    pto::v1::Job job;
    if (!stubs[0].planner->SubmitPlan(&context, request, &job).ok()) {
      throw std::runtime_error("SubmitPlan failed");
    }
    const PgParam id = PgParam::text(job.job_id());
    std::string owner;
    while (owner.empty()) {
      auto row = db.run("SELECT coalesce(owner, '') FROM pto_jobs WHERE id = $1 AND "
                        "state = 'running'", {id});
      if (row && row->size() > 0) owner = row->text(0, 0);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    const std::size_t victim = owner == ids[0] ? 0 : 1;
    processes[victim]->kill();
    auto lease = db.run("SELECT extract(epoch FROM lease_until) FROM pto_jobs WHERE id = $1", {id});
    const double expiry = std::stod(lease->text(0, 0));
    double claimed = 0;
    while (claimed == 0) {
      auto row = db.run("SELECT extract(epoch FROM clock_timestamp()) FROM pto_jobs WHERE id = $1 "
                        "AND attempt = 2", {id});
      if (row && row->size() > 0) claimed = std::stod(row->text(0, 0));
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    delays.push_back(claimed - expiry);
    std::printf("  kill %d: claimed again %.3f s after the lease expired\n", k + 1,
                claimed - expiry);
    grpc::ClientContext cancel_context;
    deadline(cancel_context);
    pto::v1::JobRequest cancel;
    cancel.set_job_id(job.job_id());
    (void)stubs[1 - victim].planner->CancelJob(&cancel_context, cancel, &job);
    start(victim);
  }
  std::printf("takeover after SIGKILL (lease 1 s), %d kills: median %.3f s, max %.3f s after "
              "the lease expired\n",
              kills, quantile(delays, 0.5), quantile(delays, 1.0));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"pto-replicas-bench: replicas sharing jobs through PostgreSQL"};
  std::string scenes = std::string(PTO_SOURCE_DIR) + "/scenes";
  int seeds = 10;
  int jobs = 40;
  std::uint64_t iterations = 300;
  int kills = 3;
  std::string only = "first,throughput,takeover";
  app.add_option("--scenes", scenes, "scenes folder");
  app.add_option("--seeds", seeds, "seeds of the first-tree measurement");
  app.add_option("--jobs", jobs, "jobs of the throughput measurement");
  app.add_option("--iterations", iterations, "iteration cap of those jobs");
  app.add_option("--kills", kills, "SIGKILLs of the takeover measurement");
  app.add_option("--only", only, "first,throughput,takeover");
  CLI11_PARSE(app, argc, argv);
  pto::core::log::setLevel(pto::core::log::Level::kWarn);
  pto::server::testing::PostgresCluster cluster;
  if (!cluster.available()) {
    std::fprintf(stderr, "no PostgreSQL: %s\n", cluster.error().c_str());
    return 1;
  }
  const pto::v1::Scene scene = pto::io::loadSceneProtoFile(scenes + "/doors.json");
  if (only.find("first") != std::string::npos) measureFirst(cluster, scene, seeds);
  if (only.find("throughput") != std::string::npos) {
    measureThroughput(cluster, jobs, iterations, scene);
  }
  if (only.find("takeover") != std::string::npos) measureTakeover(cluster, scene, kills);
  return 0;
}
