// pto-soak-bench: memory and latency of one server under a long mixed load (issue 17).
//
// The real PtoServer runs in this process on a loopback port (2 workers unless --workers) and
// client threads drive it through the generated stubs, each picking its next operation in turn
// from: a Plan stream (doors, 1 s budget), SubmitPlan then WatchJob to the end, SubmitPlan then
// CancelJob, GetJob polls, a bad scene, a scene update (PutScene of a new version), ListJobs.
// The process's resident memory (VmRSS; the clients are in it too, a constant few MiB) is sampled
// every --sample seconds; at the end it prints the samples, the growth over the last half of the
// run (the target: under 5 % over the last 5 of 10 minutes), and the p50/p99 of GetJob
// latency and of improvement delivery (arrival minus found_unix_micros).
//
//   pto-soak-bench [--seconds 600] [--sample 10] [--threads 6] [--workers 2]
//                  [--job-history 1000] [--job-history-mb 256]
//
// A benchmark, not a test: it reports and asserts nothing about the figures.

#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <grpcpp/grpcpp.h>

#include "quantile.h"
#include "pto/core/base/log.h"
#include "pto/server/pto_server.h"
#include "pto/io/scene_proto_file.h"
#include "pto/v1/planner_service.grpc.pb.h"
#include "pto/v1/scene_service.grpc.pb.h"

namespace {

using Clock = std::chrono::steady_clock;
using pto::bench::quantile;
using std::chrono::milliseconds;

long residentKib() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

double millisSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

std::int64_t unixMicros() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

template <typename Context>
void deadline(Context& context, milliseconds timeout = milliseconds(30000)) {
  context.set_deadline(std::chrono::system_clock::now() + timeout);
}

// What the client threads measured, under one lock.
struct Measurements {
  std::mutex mutex;
  std::vector<double> get_job_ms, delivery_ms;
  std::vector<std::string> job_ids;  ///< recent jobs, for GetJob and CancelJob
  std::atomic<long> operations{0}, errors{0};

  void add(std::vector<double>& list, double v) {
    const std::lock_guard<std::mutex> lock(mutex);
    list.push_back(v);
  }
  void addJob(const std::string& id) {
    const std::lock_guard<std::mutex> lock(mutex);
    job_ids.push_back(id);
    if (job_ids.size() > 100) job_ids.erase(job_ids.begin());
  }
  std::string recentJob(std::size_t salt) {
    const std::lock_guard<std::mutex> lock(mutex);
    return job_ids.empty() ? std::string() : job_ids[salt % job_ids.size()];
  }
};

class Client {
 public:
  Client(const std::shared_ptr<grpc::Channel>& channel, const pto::v1::Scene& doors,
         Measurements& m)
      : planner_(pto::v1::PlannerService::NewStub(channel)),
        scenes_(pto::v1::SceneService::NewStub(channel)),
        doors_(doors),
        m_(m) {}

  void operation(int k) {
    switch (k % 7) {
      case 0: return plan();
      case 1: return submitAndWatch();
      case 2: return submitAndCancel();
      case 3: return getJob(k);
      case 4: return badScene();
      case 5: return putScene(k);
      default: return listJobs();
    }
  }

 private:
  pto::v1::PlanRequest request(double budget) const {
    pto::v1::PlanRequest r;
    *r.mutable_inline_scene() = doors_;
    r.mutable_overrides()->set_time_budget(budget);
    r.set_label("soak");
    return r;
  }

  void readStream(grpc::ClientReaderInterface<pto::v1::PlanUpdate>& reader) {
    pto::v1::PlanUpdate update;
    while (reader.Read(&update)) {
      if (update.has_improvement()) {
        m_.add(m_.delivery_ms, (unixMicros() - update.improvement().found_unix_micros()) / 1000.0);
      }
    }
    if (!reader.Finish().ok()) ++m_.errors;
  }

  void plan() {
    grpc::ClientContext context;
    deadline(context);
    auto reader = planner_->Plan(&context, request(1.0));
    readStream(*reader);
  }

  bool submit(double budget, pto::v1::Job& job) {
    grpc::ClientContext context;
    deadline(context);
    const grpc::Status s = planner_->SubmitPlan(&context, request(budget), &job);
    if (s.ok()) m_.addJob(job.job_id());
    return s.ok();
  }

  void submitAndWatch() {
    pto::v1::Job job;
    if (!submit(1.0, job)) return;
    pto::v1::JobRequest watch;
    watch.set_job_id(job.job_id());
    grpc::ClientContext context;
    deadline(context);
    auto reader = planner_->WatchJob(&context, watch);
    readStream(*reader);
  }

  void submitAndCancel() {
    pto::v1::Job job;
    if (!submit(5.0, job)) return;
    std::this_thread::sleep_for(milliseconds(100));
    pto::v1::JobRequest cancel;
    cancel.set_job_id(job.job_id());
    grpc::ClientContext context;
    deadline(context);
    pto::v1::Job answer;
    if (!planner_->CancelJob(&context, cancel, &answer).ok()) ++m_.errors;
  }

  void getJob(int k) {
    const std::string id = m_.recentJob(static_cast<std::size_t>(k));
    if (id.empty()) return;
    for (int i = 0; i < 10; ++i) {
      pto::v1::JobRequest get;
      get.set_job_id(id);
      grpc::ClientContext context;
      deadline(context);
      pto::v1::Job job;
      const auto start = Clock::now();
      const grpc::Status s = planner_->GetJob(&context, get, &job);
      m_.add(m_.get_job_ms, millisSince(start));
      if (!s.ok() && s.error_code() != grpc::StatusCode::NOT_FOUND) ++m_.errors;
      std::this_thread::sleep_for(milliseconds(20));
    }
  }

  void badScene() {
    pto::v1::PlanRequest r = request(1.0);
    r.mutable_inline_scene()->mutable_robot()->mutable_bounds()->set_x_min(1e9);
    pto::v1::Job job;
    grpc::ClientContext context;
    deadline(context);
    if (planner_->SubmitPlan(&context, r, &job).error_code() != grpc::StatusCode::INVALID_ARGUMENT) {
      ++m_.errors;
    }
  }

  void putScene(int k) {
    pto::v1::PutSceneRequest put;
    put.set_scene_id("soak-" + std::to_string(k % 5));
    *put.mutable_scene() = doors_;
    put.mutable_scene()->set_id(put.scene_id());
    put.mutable_scene()->set_description("version " + std::to_string(k));
    grpc::ClientContext context;
    deadline(context);
    pto::v1::SceneInfo info;
    if (!scenes_->PutScene(&context, put, &info).ok()) ++m_.errors;
  }

  void listJobs() {
    pto::v1::ListJobsRequest list;
    grpc::ClientContext context;
    deadline(context);
    pto::v1::ListJobsResponse response;
    if (!planner_->ListJobs(&context, list, &response).ok()) ++m_.errors;
  }

  std::unique_ptr<pto::v1::PlannerService::Stub> planner_;
  std::unique_ptr<pto::v1::SceneService::Stub> scenes_;
  const pto::v1::Scene& doors_;
  Measurements& m_;
};

}  // namespace

int main(int argc, char** argv) {
  double seconds = 600, sample = 10;
  int threads = 6, workers = 2;
  std::size_t history = 1000, history_mb = 256;
  CLI::App app{"pto-soak-bench: server memory and latency under a long mixed load"};
  app.add_option("--seconds", seconds, "duration of the load");
  app.add_option("--sample", sample, "seconds between resident-memory samples");
  app.add_option("--threads", threads, "client threads");
  app.add_option("--workers", workers, "the server's planning threads");
  app.add_option("--job-history", history, "the server's --job-history");
  app.add_option("--job-history-mb", history_mb, "the server's --job-history-mb");
  CLI11_PARSE(app, argc, argv);

  pto::core::log::setLevel(pto::core::log::Level::kWarn);
  const pto::v1::Scene doors =
      pto::io::loadSceneProtoFile(std::string(PTO_SOURCE_DIR) + "/scenes/doors.json");
  pto::server::ServerOptions options;
  options.listen = "127.0.0.1:0";
  options.workers = workers;
  options.max_queued = 1000;
  options.job_history = history;
  options.job_history_mb = history_mb;
  const auto server = pto::server::PtoServer::start(options);
  const auto channel = grpc::CreateChannel("127.0.0.1:" + std::to_string(server->port()),
                                           grpc::InsecureChannelCredentials());
  Measurements m;
  std::atomic<bool> stop{false};
  std::vector<std::thread> clients;
  for (int t = 0; t < threads; ++t) {
    clients.emplace_back([&, t] {
      Client client(channel, doors, m);
      for (int k = t; !stop.load(); k += 1) {
        client.operation(k);
        ++m.operations;
      }
    });
  }
  const auto start = Clock::now();
  std::vector<std::pair<double, long>> samples{{0.0, residentKib()}};
  while (millisSince(start) < seconds * 1000.0) {
    std::this_thread::sleep_for(std::chrono::duration<double>(sample));
    samples.emplace_back(millisSince(start) / 1000.0, residentKib());
    std::printf("t=%6.0f s  rss=%6.1f MiB  operations=%ld errors=%ld\n", samples.back().first,
                samples.back().second / 1024.0, m.operations.load(), m.errors.load());
    std::fflush(stdout);
  }
  stop = true;
  for (auto& c : clients) c.join();

  // Growth over the second half: the last sample against the first one at or after half time.
  const double half = samples.back().first / 2.0;
  long at_half = samples.back().second;
  for (const auto& [t, kib] : samples) {
    if (t >= half) {
      at_half = kib;
      break;
    }
  }
  std::printf("\nresident memory: %.1f MiB at start, %.1f MiB at %.0f s, %.1f MiB at the end "
              "(%.0f s): %+.1f %% over the second half\n",
              samples.front().second / 1024.0, at_half / 1024.0, half,
              samples.back().second / 1024.0, samples.back().first,
              100.0 * (samples.back().second - at_half) / static_cast<double>(at_half));
  std::printf("operations %ld, errors %ld\n", m.operations.load(), m.errors.load());
  std::printf("GetJob latency: p50 %.2f ms, p99 %.2f ms (%zu calls)\n", quantile(m.get_job_ms, 0.5),
              quantile(m.get_job_ms, 0.99), m.get_job_ms.size());
  std::printf("improvement delivery: p50 %.2f ms, p99 %.2f ms (%zu trees)\n",
              quantile(m.delivery_ms, 0.5), quantile(m.delivery_ms, 0.99), m.delivery_ms.size());
  server->shutdown(milliseconds(0));
  return 0;
}
