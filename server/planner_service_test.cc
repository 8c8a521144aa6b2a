// PlannerService (and the server around it) against a real PtoServer on a loopback port, driven
// with the generated C++ stubs.

#include "pto/server/planner_service.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <map>
#include <set>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <google/protobuf/util/json_util.h>
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "grpc/health/v1/health.grpc.pb.h"
#include "pto/core/base/check.h"
#include "pto/core/planning/planner.h"
#include "pto/core/testing/tree_checker.h"
#include "pto/io/path_tree_conversion.h"
#include "pto/io/scene_conversion.h"
#include "pto/io/scene_proto_file.h"
#include "pto/server/in_memory_scene_registry.h"
#include "pto/server/testing/postgres_cluster.h"
#include "pto/server/pto_server.h"
#include "pto/v1/planner_service.grpc.pb.h"
#include "pto/v1/scene_service.grpc.pb.h"

namespace pto::server {
namespace {

namespace fs = std::filesystem;
using std::chrono::milliseconds;
using std::chrono::seconds;

constexpr auto kRpcTimeout = seconds(20);

pto::v1::Scene loadSceneProto(const std::string& name) {
  return io::loadSceneProtoFile(std::string(PTO_SOURCE_DIR) + "/scenes/" + name);
}

const pto::v1::Scene& doors() {
  static const pto::v1::Scene scene = loadSceneProto("doors.json");
  return scene;
}

// A doors request: `budget` seconds of planning, at most `iterations` samples (0: no cap).
pto::v1::PlanRequest doorsRequest(double budget, std::uint64_t iterations) {
  pto::v1::PlanRequest request;
  *request.mutable_inline_scene() = doors();
  request.mutable_overrides()->set_time_budget(budget);
  request.mutable_overrides()->set_max_iterations(iterations);
  request.mutable_overrides()->set_seed(3);
  request.set_label("test-robot");
  return request;
}

std::string tempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       ("pto-" + name + "-" + std::to_string(::getpid()) + "-" +
                        std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
  fs::create_directories(dir);
  return dir.string();
}

void writeFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

ServerOptions localOptions() {
  ServerOptions o;
  o.listen = "127.0.0.1:0";
  o.workers = 2;
  o.max_queued = 16;
  o.max_job_seconds = 30;
  o.log_level = "warn";
  return o;
}

// A PtoServer on a free loopback port, with stubs on one channel.
class Fixture {
 public:
  explicit Fixture(const ServerOptions& options = localOptions(),
                   std::shared_ptr<grpc::ChannelCredentials> creds = grpc::InsecureChannelCredentials(),
                   const std::string& host = "127.0.0.1")
      : server_(PtoServer::start(options)) {
    channel_ = grpc::CreateChannel(host + ":" + std::to_string(server_->port()), creds);
    planner_ = pto::v1::PlannerService::NewStub(channel_);
    scenes_ = pto::v1::SceneService::NewStub(channel_);
  }

  PtoServer& server() { return *server_; }
  pto::v1::PlannerService::Stub& planner() { return *planner_; }
  pto::v1::SceneService::Stub& scenes() { return *scenes_; }
  std::shared_ptr<grpc::Channel> channel() { return channel_; }

  static void deadline(grpc::ClientContext& context, std::chrono::milliseconds timeout = kRpcTimeout) {
    context.set_deadline(std::chrono::system_clock::now() + timeout);
  }

  grpc::Status submit(const pto::v1::PlanRequest& request, pto::v1::Job& job) {
    grpc::ClientContext context;
    deadline(context);
    return planner_->SubmitPlan(&context, request, &job);
  }

  pto::v1::Job get(const std::string& id) {
    grpc::ClientContext context;
    deadline(context);
    pto::v1::JobRequest request;
    request.set_job_id(id);
    pto::v1::Job job;
    const grpc::Status status = planner_->GetJob(&context, request, &job);
    PTO_DEMAND(status.ok());
    return job;
  }

  // Polls GetJob until the job is in `state` or `timeout` passed; the last answer.
  pto::v1::Job waitState(const std::string& id, pto::v1::JobState state,
                         std::chrono::milliseconds timeout = milliseconds(20000)) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    pto::v1::Job job = get(id);
    while (job.state() != state && std::chrono::steady_clock::now() < end) {
      std::this_thread::sleep_for(milliseconds(10));
      job = get(id);
    }
    return job;
  }

 private:
  std::unique_ptr<PtoServer> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<pto::v1::PlannerService::Stub> planner_;
  std::unique_ptr<pto::v1::SceneService::Stub> scenes_;
};

// Everything a stream delivered.
struct StreamLog {
  std::vector<pto::v1::PlanUpdate> updates;
  grpc::Status status;
  int improvements = 0;
  int progress = 0;
  int finals = 0;
};

StreamLog readAll(grpc::ClientReaderInterface<pto::v1::PlanUpdate>& reader) {
  StreamLog log;
  pto::v1::PlanUpdate update;
  while (reader.Read(&update)) {
    log.improvements += update.has_improvement();
    log.progress += update.has_progress();
    log.finals += update.has_final();
    log.updates.push_back(update);
  }
  log.status = reader.Finish();
  return log;
}

TEST(PlannerService, PlanStreamsImprovementsThenTheFinalMessage) {
  Fixture f;
  grpc::ClientContext context;
  Fixture::deadline(context);
  auto reader = f.planner().Plan(&context, doorsRequest(60.0, 1500));
  const StreamLog log = readAll(*reader);
  ASSERT_TRUE(log.status.ok()) << log.status.error_message();
  EXPECT_GE(log.improvements, 2);
  ASSERT_EQ(log.finals, 1);
  const pto::v1::PlanUpdate& last = log.updates.back();
  ASSERT_TRUE(last.has_final()) << "the final message comes last";
  EXPECT_EQ(last.final().status(), pto::v1::PLAN_STATUS_COMPLETE);
  EXPECT_EQ(last.final().termination(), "iteration_limit");
  EXPECT_EQ(last.final().progress().iterations(), 1500u);
  EXPECT_GT(last.final().tree().nodes_size(), 1);
  // Strictly better trees, each with the per-hypothesis costs that make up its expected cost.
  double previous = std::numeric_limits<double>::infinity();
  double previous_solved = -1.0;
  for (const auto& u : log.updates) {
    EXPECT_EQ(u.job_id(), last.job_id());
    if (!u.has_improvement()) continue;
    const auto& imp = u.improvement();
    const double solved = imp.tree().solved_probability();
    EXPECT_TRUE(solved > previous_solved || (solved == previous_solved && imp.expected_cost() < previous));
    previous = imp.expected_cost();
    previous_solved = solved;
    ASSERT_EQ(imp.hypothesis_costs_size(), imp.tree().hypothesis_names_size());
    ASSERT_EQ(imp.tree().priors_size(), imp.tree().hypothesis_names_size());
    double weighted = 0.0;
    for (int h = 0; h < imp.hypothesis_costs_size(); ++h) {
      EXPECT_EQ(imp.hypothesis_costs(h).hypothesis(), imp.tree().hypothesis_names(h));
      weighted += imp.tree().priors(h) * imp.hypothesis_costs(h).cost();
    }
    EXPECT_NEAR(weighted, imp.expected_cost(), 1e-9);
    EXPECT_GT(imp.found_unix_micros(), 0);
  }
  EXPECT_DOUBLE_EQ(last.final().tree().expected_cost(), previous);
  const pto::v1::Job job = f.get(last.job_id());
  EXPECT_EQ(job.state(), pto::v1::JOB_STATE_DONE);
  EXPECT_EQ(job.label(), "test-robot");
  EXPECT_DOUBLE_EQ(job.best().expected_cost(), previous);
}

TEST(PlannerService, PlanOnAStoredSceneRecordsItsVersion) {
  Fixture f;
  {
    grpc::ClientContext context;
    Fixture::deadline(context);
    pto::v1::PutSceneRequest put;
    put.set_scene_id("doors");
    *put.mutable_scene() = doors();
    pto::v1::SceneInfo info;
    ASSERT_TRUE(f.scenes().PutScene(&context, put, &info).ok());
  }
  pto::v1::PlanRequest request;
  request.mutable_stored()->set_scene_id("doors");
  request.mutable_overrides()->set_max_iterations(400);
  pto::v1::Job submitted;
  ASSERT_TRUE(f.submit(request, submitted).ok());
  EXPECT_EQ(submitted.scene().scene_id(), "doors");
  EXPECT_EQ(submitted.scene().version(), 1);
  const pto::v1::Job done = f.waitState(submitted.job_id(), pto::v1::JOB_STATE_DONE);
  EXPECT_EQ(done.final().status(), pto::v1::PLAN_STATUS_COMPLETE);
}

TEST(PlannerService, ASceneUpdateOrDeleteDoesNotDisturbARunningJob) {
  Fixture f;
  auto put = [&](const pto::v1::Scene& scene) {
    grpc::ClientContext context;
    Fixture::deadline(context);
    pto::v1::PutSceneRequest request;
    request.set_scene_id("lab");
    *request.mutable_scene() = scene;
    pto::v1::SceneInfo info;
    EXPECT_TRUE(f.scenes().PutScene(&context, request, &info).ok());
    return info.version();
  };
  ASSERT_EQ(put(doors()), 1);
  pto::v1::PlanRequest request;
  request.mutable_stored()->set_scene_id("lab");
  request.mutable_overrides()->set_time_budget(1.5);
  pto::v1::Job submitted;
  ASSERT_TRUE(f.submit(request, submitted).ok());
  f.waitState(submitted.job_id(), pto::v1::JOB_STATE_RUNNING);
  // A new version with its goal elsewhere, then a delete, while the job runs on version 1.
  pto::v1::Scene changed = doors();
  changed.mutable_goals(0)->mutable_pose()->mutable_configuration()->Set(0, -3.5);
  EXPECT_EQ(put(changed), 2);
  {
    grpc::ClientContext context;
    Fixture::deadline(context);
    pto::v1::DeleteSceneRequest remove;
    remove.set_scene_id("lab");
    pto::v1::DeleteSceneResponse removed;
    EXPECT_TRUE(f.scenes().DeleteScene(&context, remove, &removed).ok());
  }
  const pto::v1::Job done = f.waitState(submitted.job_id(), pto::v1::JOB_STATE_DONE);
  EXPECT_EQ(done.scene().version(), 1);
  EXPECT_EQ(done.final().status(), pto::v1::PLAN_STATUS_COMPLETE);
  EXPECT_EQ(done.final().termination(), "time_budget");
  // Its goals are version 1's, at x = 1.8.
  const pto::v1::Job with_tree = f.get(submitted.job_id());
  const pto::v1::PathTree& tree = with_tree.best().tree();
  int goals = 0;
  for (const auto& node : tree.nodes()) {
    if (node.kind() != pto::v1::PathTreeNode::GOAL) continue;
    ++goals;
    EXPECT_NEAR(node.configuration().values(0), 1.8, 0.15);
  }
  EXPECT_GT(goals, 0);
}

TEST(PlannerService, TwoWatchersOneLeavesTheJobGoesOn) {
  Fixture f;
  pto::v1::Job submitted;
  ASSERT_TRUE(f.submit(doorsRequest(3.0, 0), submitted).ok());
  pto::v1::JobRequest watch;
  watch.set_job_id(submitted.job_id());

  // The first watcher leaves after its first message.
  std::thread leaver([&] {
    grpc::ClientContext context;
    Fixture::deadline(context);
    auto reader = f.planner().WatchJob(&context, watch);
    pto::v1::PlanUpdate update;
    EXPECT_TRUE(reader->Read(&update));
    context.TryCancel();
    while (reader->Read(&update)) {
    }
    EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::CANCELLED);
  });
  grpc::ClientContext context;
  Fixture::deadline(context);
  auto reader = f.planner().WatchJob(&context, watch);
  const StreamLog log = readAll(*reader);
  leaver.join();
  ASSERT_TRUE(log.status.ok()) << log.status.error_message();
  ASSERT_EQ(log.finals, 1);
  EXPECT_GE(log.improvements, 1);
  EXPECT_EQ(log.updates.back().final().status(), pto::v1::PLAN_STATUS_COMPLETE);
  EXPECT_EQ(log.updates.back().final().termination(), "time_budget");

  // A watcher that joins after the end gets the job's state, the best tree and the final.
  grpc::ClientContext late_context;
  Fixture::deadline(late_context);
  auto late = f.planner().WatchJob(&late_context, watch);
  const StreamLog late_log = readAll(*late);
  ASSERT_TRUE(late_log.status.ok());
  ASSERT_EQ(late_log.updates.size(), 3u);
  ASSERT_TRUE(late_log.updates[0].has_state());
  EXPECT_EQ(late_log.updates[0].state().state(), pto::v1::JOB_STATE_DONE);
  EXPECT_TRUE(late_log.updates[1].has_improvement());
  EXPECT_TRUE(late_log.updates[2].has_final());
}

TEST(PlannerService, CancelJobStopsTheJobPromptly) {
  Fixture f;
  pto::v1::Job submitted;
  ASSERT_TRUE(f.submit(doorsRequest(25.0, 0), submitted).ok());
  const pto::v1::Job running = f.waitState(submitted.job_id(), pto::v1::JOB_STATE_RUNNING);
  ASSERT_EQ(running.state(), pto::v1::JOB_STATE_RUNNING);
  std::this_thread::sleep_for(milliseconds(300));

  grpc::ClientContext context;
  Fixture::deadline(context);
  pto::v1::JobRequest request;
  request.set_job_id(submitted.job_id());
  pto::v1::Job answer;
  const auto cancel_at = std::chrono::system_clock::now();
  ASSERT_TRUE(f.planner().CancelJob(&context, request, &answer).ok());
  const pto::v1::Job cancelled = f.waitState(submitted.job_id(), pto::v1::JOB_STATE_CANCELLED);
  ASSERT_EQ(cancelled.state(), pto::v1::JOB_STATE_CANCELLED);
  EXPECT_EQ(cancelled.final().status(), pto::v1::PLAN_STATUS_CANCELLED);
  EXPECT_EQ(cancelled.final().message(), "cancelled by CancelJob");
  // The planner's own clock: it stopped soon after the cancel (the 25 s budget was far off).
  const double ran_before_cancel =
      std::chrono::duration<double>(cancel_at.time_since_epoch()).count() -
      static_cast<double>(cancelled.started_unix_ms()) / 1000.0;
  const double elapsed = cancelled.final().progress().elapsed();
  EXPECT_LT(elapsed, ran_before_cancel + 1.0) << "elapsed " << elapsed;
  const auto latency_ms =
      cancelled.finished_unix_ms() -
      std::chrono::duration_cast<milliseconds>(cancel_at.time_since_epoch()).count();
  std::cerr << "cancel latency (CancelJob sent to the job finished): " << latency_ms << " ms\n";
  EXPECT_LE(latency_ms, 1000);
  // Cancelling a finished job changes nothing.
  grpc::ClientContext again;
  Fixture::deadline(again);
  ASSERT_TRUE(f.planner().CancelJob(&again, request, &answer).ok());
  EXPECT_EQ(answer.state(), pto::v1::JOB_STATE_CANCELLED);
}

TEST(PlannerService, ClientCancellingAPlanCallCancelsItsJob) {
  Fixture f;
  grpc::ClientContext context;
  Fixture::deadline(context);
  auto reader = f.planner().Plan(&context, doorsRequest(25.0, 0));
  pto::v1::PlanUpdate update;
  ASSERT_TRUE(reader->Read(&update));
  const std::string id = update.job_id();
  context.TryCancel();
  while (reader->Read(&update)) {
  }
  EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::CANCELLED);
  const pto::v1::Job job = f.waitState(id, pto::v1::JOB_STATE_CANCELLED);
  ASSERT_EQ(job.state(), pto::v1::JOB_STATE_CANCELLED);
  EXPECT_EQ(job.final().message(), "the client cancelled the call");
  EXPECT_LT(job.final().progress().elapsed(), 5.0);
}

TEST(PlannerService, APlanCallsDeadlineBoundsItsJobAndTheFinalArrivesInTime) {
  Fixture f;
  grpc::ClientContext context;
  Fixture::deadline(context, milliseconds(3000));
  auto reader = f.planner().Plan(&context, doorsRequest(25.0, 0));
  const StreamLog log = readAll(*reader);
  ASSERT_TRUE(log.status.ok()) << log.status.error_message();
  ASSERT_EQ(log.finals, 1);
  const pto::v1::PlanFinal& final = log.updates.back().final();
  EXPECT_EQ(final.termination(), "time_budget");
  EXPECT_LT(final.progress().elapsed(), 3.0);
  EXPECT_EQ(final.status(), pto::v1::PLAN_STATUS_COMPLETE);  // doors is solved long before
  EXPECT_EQ(f.waitState(log.updates.back().job_id(), pto::v1::JOB_STATE_DONE).stopped_by(),
            "deadline");
}

TEST(PlannerService, TheQueueLimitRefusesWithResourceExhausted) {
  ServerOptions options = localOptions();
  options.workers = 1;
  options.max_queued = 1;
  Fixture f(options);
  pto::v1::Job running, queued, refused;
  ASSERT_TRUE(f.submit(doorsRequest(25.0, 0), running).ok());
  f.waitState(running.job_id(), pto::v1::JOB_STATE_RUNNING);
  ASSERT_TRUE(f.submit(doorsRequest(25.0, 0), queued).ok());
  EXPECT_EQ(queued.state(), pto::v1::JOB_STATE_QUEUED);
  const grpc::Status status = f.submit(doorsRequest(25.0, 0), refused);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << status.error_message();
  // A Plan call is refused the same way.
  grpc::ClientContext context;
  Fixture::deadline(context);
  auto reader = f.planner().Plan(&context, doorsRequest(1.0, 0));
  const StreamLog log = readAll(*reader);
  EXPECT_EQ(log.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(log.updates.empty());
  // Cancelling the queued job frees its place at once.
  grpc::ClientContext cancel;
  Fixture::deadline(cancel);
  pto::v1::JobRequest request;
  request.set_job_id(queued.job_id());
  pto::v1::Job answer;
  ASSERT_TRUE(f.planner().CancelJob(&cancel, request, &answer).ok());
  EXPECT_EQ(answer.state(), pto::v1::JOB_STATE_CANCELLED);
  EXPECT_TRUE(f.submit(doorsRequest(25.0, 0), refused).ok());
}

TEST(PlannerService, ListJobsFiltersAndPages) {
  Fixture f;
  std::vector<std::string> ids;
  for (int i = 0; i < 3; ++i) {
    pto::v1::Job job;
    ASSERT_TRUE(f.submit(doorsRequest(5.0, 150), job).ok());
    ids.push_back(job.job_id());
  }
  for (const auto& id : ids) f.waitState(id, pto::v1::JOB_STATE_DONE);
  pto::v1::ListJobsRequest request;
  request.set_state(pto::v1::JOB_STATE_DONE);
  request.set_page_size(2);
  std::vector<std::string> listed;
  for (int page = 0; page < 3; ++page) {
    grpc::ClientContext context;
    Fixture::deadline(context);
    pto::v1::ListJobsResponse response;
    ASSERT_TRUE(f.planner().ListJobs(&context, request, &response).ok());
    for (const auto& job : response.jobs()) {
      EXPECT_EQ(job.state(), pto::v1::JOB_STATE_DONE);
      EXPECT_FALSE(job.has_best());
      listed.push_back(job.job_id());
    }
    if (response.next_page_token().empty()) break;
    request.set_page_token(response.next_page_token());
  }
  EXPECT_EQ(listed, (std::vector<std::string>{ids[2], ids[1], ids[0]}));  // newest first
  request.set_state(pto::v1::JOB_STATE_RUNNING);
  request.clear_page_token();
  grpc::ClientContext context;
  Fixture::deadline(context);
  pto::v1::ListJobsResponse running;
  ASSERT_TRUE(f.planner().ListJobs(&context, request, &running).ok());
  EXPECT_EQ(running.jobs_size(), 0);
}

// One bad request and the field its error must name.
struct BadRequest {
  std::string name;
  pto::v1::PlanRequest request;
  grpc::StatusCode code;
  std::string field;
};

std::vector<BadRequest> badRequests() {
  std::vector<BadRequest> cases;
  auto add = [&](std::string name, pto::v1::PlanRequest r, std::string field,
                 grpc::StatusCode code = grpc::StatusCode::INVALID_ARGUMENT) {
    cases.push_back({std::move(name), std::move(r), code, std::move(field)});
  };
  add("no scene", pto::v1::PlanRequest{}, "scene_source");
  {
    pto::v1::PlanRequest r;
    r.mutable_stored();
    add("stored without id", r, "stored.scene_id");
    r.mutable_stored()->set_scene_id("nowhere");
    add("unknown stored scene", r, "stored.scene_id", grpc::StatusCode::NOT_FOUND);
    r.mutable_stored()->set_version(-2);
    add("negative version", r, "stored.version");
  }
  {
    auto r = doorsRequest(1.0, 10);
    r.mutable_inline_scene()->mutable_robot()->mutable_bounds()->set_x_min(100);
    add("inline scene with empty bounds", r, "inline_scene.robot.bounds.x_min");
  }
  {
    auto r = doorsRequest(1.0, 10);
    r.mutable_inline_scene()->clear_goals();
    add("inline scene without goals", r, "inline_scene.goals");
  }
  {
    auto r = doorsRequest(-1.0, 10);
    add("negative time budget", r, "overrides.time_budget");
    r.mutable_overrides()->set_time_budget(std::numeric_limits<double>::quiet_NaN());
    add("NaN time budget", r, "overrides.time_budget");
  }
  {
    auto r = doorsRequest(1.0, 10);
    r.mutable_overrides()->set_observation_model(static_cast<pto::v1::PlannerOptions::ObservationModel>(77));
    add("unknown observation model", r, "overrides.observation_model");
  }
  {
    auto r = doorsRequest(1.0, 10);
    r.mutable_overrides()->mutable_sampler()->set_goal(2.0);
    add("sampler fraction above 1", r, "overrides.sampler.goal");
  }
  auto parameter = [&](const std::string& key, const std::string& value, const std::string& field) {
    auto r = doorsRequest(1.0, 10);
    (*r.mutable_parameters())[key] = value;
    add("parameter " + key + "=" + value, r, field);
  };
  parameter("no_such_option", "1", "parameters.no_such_option");
  parameter("sampler.nothing", "1", "parameters.sampler.nothing");
  parameter("gamma_factor", "abc", "parameters.gamma_factor");
  parameter("gamma_factor", "0.5", "parameters.gamma_factor");
  parameter("gamma_factor", "inf", "parameters.gamma_factor");
  parameter("seed", "-3", "parameters.seed");
  parameter("seed", "99999999999999999999999", "parameters.seed");
  parameter("connection", "SIDEWAYS", "parameters.connection");
  parameter("stop_at_first_complete", "maybe", "parameters.stop_at_first_complete");
  parameter("sampler", "0.5", "parameters.sampler");
  parameter("cost.dimension_weights", "1,x", "parameters.cost.dimension_weights");
  parameter("shortcut_rounds", "-4", "parameters.shortcut_rounds");
  return cases;
}

TEST(PlannerService, EveryBadRequestIsInvalidArgumentNamingTheField) {
  Fixture f;
  for (const BadRequest& c : badRequests()) {
    SCOPED_TRACE(c.name);
    pto::v1::Job job;
    const grpc::Status submitted = f.submit(c.request, job);
    EXPECT_EQ(submitted.error_code(), c.code) << submitted.error_message();
    EXPECT_EQ(submitted.error_message().rfind(c.field, 0), 0u)
        << "'" << submitted.error_message() << "' should start with '" << c.field << "'";
    // Plan answers the same, with no update.
    grpc::ClientContext context;
    Fixture::deadline(context);
    auto reader = f.planner().Plan(&context, c.request);
    const StreamLog log = readAll(*reader);
    EXPECT_EQ(log.status.error_code(), c.code);
    EXPECT_EQ(log.status.error_message(), submitted.error_message());
    EXPECT_TRUE(log.updates.empty());
  }
  // Bad job requests.
  auto expectBad = [&](const grpc::Status& s, grpc::StatusCode code, const std::string& field) {
    EXPECT_EQ(s.error_code(), code) << s.error_message();
    EXPECT_EQ(s.error_message().rfind(field, 0), 0u) << s.error_message();
  };
  pto::v1::JobRequest missing;
  pto::v1::Job job;
  {
    grpc::ClientContext c;
    Fixture::deadline(c);
    expectBad(f.planner().GetJob(&c, missing, &job), grpc::StatusCode::INVALID_ARGUMENT, "job_id");
  }
  missing.set_job_id("job-0-none");
  {
    grpc::ClientContext c;
    Fixture::deadline(c);
    expectBad(f.planner().CancelJob(&c, missing, &job), grpc::StatusCode::NOT_FOUND, "job_id");
  }
  {
    grpc::ClientContext c;
    Fixture::deadline(c);
    const StreamLog log = readAll(*f.planner().WatchJob(&c, missing));
    expectBad(log.status, grpc::StatusCode::NOT_FOUND, "job_id");
  }
  pto::v1::ListJobsResponse list;
  for (const auto& [request, field] :
       std::vector<std::pair<pto::v1::ListJobsRequest, std::string>>{
           {[] { pto::v1::ListJobsRequest r; r.set_page_size(-1); return r; }(), "page_size"},
           {[] { pto::v1::ListJobsRequest r; r.set_page_size(5000); return r; }(), "page_size"},
           {[] { pto::v1::ListJobsRequest r; r.set_page_token("x9"); return r; }(), "page_token"},
           {[] { pto::v1::ListJobsRequest r; r.set_state(static_cast<pto::v1::JobState>(42)); return r; }(), "state"}}) {
    grpc::ClientContext c;
    Fixture::deadline(c);
    expectBad(f.planner().ListJobs(&c, request, &list), grpc::StatusCode::INVALID_ARGUMENT, field);
  }
}

TEST(PlannerService, ParametersAndOverridesReachThePlanner) {
  Fixture f;
  auto request = doorsRequest(5.0, 300);
  (*request.mutable_parameters())["connection"] = "k_nearest";
  (*request.mutable_parameters())["gamma_factor"] = "1.3";
  (*request.mutable_parameters())["max_iterations"] = "50";  // the override (300) wins
  (*request.mutable_parameters())["sampler.goal"] = "0.1";
  (*request.mutable_parameters())["sampler.uniform"] = "0.9";
  pto::v1::Job submitted;
  ASSERT_TRUE(f.submit(request, submitted).ok());
  const pto::v1::Job done = f.waitState(submitted.job_id(), pto::v1::JOB_STATE_DONE);
  EXPECT_EQ(done.final().termination(), "iteration_limit");
  EXPECT_EQ(done.final().progress().iterations(), 300u);
}

// Two servers on one PostgreSQL database share their scenes (--database-url): a scene put through
// one is planned on through the other, and version numbers continue across them.
TEST(PlannerService, TwoServersOnOneDatabaseShareTheirScenes) {
  const testing::PostgresCluster cluster;
  if (!cluster.available()) GTEST_SKIP() << cluster.error();
  ServerOptions options = localOptions();
  options.database_url = cluster.url();
  Fixture a(options);
  Fixture b(options);
  pto::v1::PutSceneRequest put;
  put.set_scene_id("shared-doors");
  *put.mutable_scene() = doors();
  for (Fixture* server : {&a, &b}) {
    grpc::ClientContext context;
    Fixture::deadline(context);
    pto::v1::SceneInfo info;
    ASSERT_TRUE(server->scenes().PutScene(&context, put, &info).ok());
  }
  pto::v1::PlanRequest request = doorsRequest(0.5, 50);
  request.mutable_stored()->set_scene_id("shared-doors");
  pto::v1::Job submitted;
  ASSERT_TRUE(a.submit(request, submitted).ok());
  const pto::v1::Job done = a.waitState(submitted.job_id(), pto::v1::JOB_STATE_DONE);
  EXPECT_EQ(done.scene().version(), 2);  // the second put went through the other server
  EXPECT_EQ(done.scene_digest(), sceneDigest(doors()));
  grpc::ClientContext context;
  Fixture::deadline(context);
  pto::v1::GetSceneRequest get;
  get.set_scene_id("shared-doors");
  get.set_version(1);
  pto::v1::GetSceneResponse got;
  ASSERT_TRUE(b.scenes().GetScene(&context, get, &got).ok());
  EXPECT_EQ(got.info().version(), 1);
}

TEST(PlannerService, ServerLimitsCapTheJobAndReportTimedOut) {
  ServerOptions options = localOptions();
  options.max_job_vertices = 3;
  Fixture f(options);
  pto::v1::Job submitted;
  ASSERT_TRUE(f.submit(doorsRequest(20.0, 0), submitted).ok());
  const pto::v1::Job done = f.waitState(submitted.job_id(), pto::v1::JOB_STATE_DONE);
  EXPECT_EQ(done.final().termination(), "graph_limit");
  EXPECT_EQ(done.final().status(), pto::v1::PLAN_STATUS_TIMED_OUT);
  EXPECT_LE(done.progress().vertices(), 3u);
  EXPECT_EQ(done.stopped_by(), "max_job_vertices");
  // An inline scene's digest is that of the scene as sent.
  EXPECT_EQ(done.scene_digest(), sceneDigest(doors()));
  // The request's own limit is named as such.
  Fixture unlimited;
  ASSERT_TRUE(unlimited.submit(doorsRequest(20.0, 5), submitted).ok());
  const pto::v1::Job own = unlimited.waitState(submitted.job_id(), pto::v1::JOB_STATE_DONE);
  EXPECT_EQ(own.stopped_by(), "max_iterations");
}

struct ReflectionAnswer {
  grpc::Status status;
  std::string text;  ///< the answer's wire bytes
};

// Reflection (grpc.reflection.v1alpha): list the services through a generic stream; the request
// is ServerReflectionRequest{list_services: ""} (field 7) on the wire.
ReflectionAnswer listServicesByReflection(const std::shared_ptr<grpc::Channel>& channel,
                                          const std::string& authorization = "") {
  grpc::GenericStub generic(channel);
  grpc::CompletionQueue cq;
  grpc::ClientContext context;
  Fixture::deadline(context);
  if (!authorization.empty()) context.AddMetadata("authorization", authorization);
  auto call = generic.PrepareCall(
      &context, "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", &cq);
  void* tag = nullptr;
  bool ok = false;
  ReflectionAnswer answer;
  call->StartCall(reinterpret_cast<void*>(1));
  cq.Next(&tag, &ok);
  const std::string wire("\x3a\x00", 2);
  grpc::Slice slice(wire);
  grpc::ByteBuffer out(&slice, 1);
  call->WriteLast(out, grpc::WriteOptions(), reinterpret_cast<void*>(2));
  cq.Next(&tag, &ok);
  grpc::ByteBuffer in;
  call->Read(&in, reinterpret_cast<void*>(3));
  if (cq.Next(&tag, &ok) && ok) {
    std::vector<grpc::Slice> slices;
    if (in.Dump(&slices).ok()) {
      for (const auto& s : slices) {
        answer.text += std::string(reinterpret_cast<const char*>(s.begin()), s.size());
      }
    }
  }
  call->Finish(&answer.status, reinterpret_cast<void*>(4));
  cq.Next(&tag, &ok);
  cq.Shutdown();
  while (cq.Next(&tag, &ok)) {
  }
  return answer;
}

TEST(PlannerService, HealthAndReflectionAreOn) {
  Fixture f;
  auto health = grpc::health::v1::Health::NewStub(f.channel());
  grpc::ClientContext context;
  Fixture::deadline(context);
  grpc::health::v1::HealthCheckRequest request;
  grpc::health::v1::HealthCheckResponse response;
  ASSERT_TRUE(health->Check(&context, request, &response).ok());
  EXPECT_EQ(response.status(), grpc::health::v1::HealthCheckResponse::SERVING);

  const ReflectionAnswer answer = listServicesByReflection(f.channel());
  ASSERT_TRUE(answer.status.ok()) << answer.status.error_message();
  EXPECT_NE(answer.text.find("pto.v1.PlannerService"), std::string::npos);
  EXPECT_NE(answer.text.find("pto.v1.SceneService"), std::string::npos);
  EXPECT_NE(answer.text.find("grpc.health.v1.Health"), std::string::npos);
}

TEST(PlannerService, ReflectionCanBeTurnedOffAndNeedsATokenWithTokensByDefault) {
  ServerOptions options = localOptions();
  options.reflection = "off";
  {
    Fixture f(options);
    EXPECT_EQ(listServicesByReflection(f.channel()).status.error_code(),
              grpc::StatusCode::UNIMPLEMENTED);
  }
  const std::string dir = tempDir("reflection");
  writeFile(dir + "/tokens", "secret-1\n");
  options.reflection.clear();  // with tokens: "token"
  options.token_file = dir + "/tokens";
  {
    Fixture f(options);
    EXPECT_EQ(listServicesByReflection(f.channel()).status.error_code(),
              grpc::StatusCode::CANCELLED);
    EXPECT_EQ(listServicesByReflection(f.channel(), "Bearer wrong").status.error_code(),
              grpc::StatusCode::CANCELLED);
    const ReflectionAnswer answer = listServicesByReflection(f.channel(), "Bearer secret-1");
    EXPECT_TRUE(answer.status.ok()) << answer.status.error_message();
    EXPECT_NE(answer.text.find("pto.v1.PlannerService"), std::string::npos);
    // The guard is on reflection only: the services answer with their own token check.
    grpc::ClientContext context;
    Fixture::deadline(context);
    pto::v1::ListJobsResponse jobs;
    EXPECT_EQ(f.planner().ListJobs(&context, pto::v1::ListJobsRequest{}, &jobs).error_code(),
              grpc::StatusCode::UNAUTHENTICATED);
  }
  options.reflection = "off";
  {
    Fixture f(options);
    EXPECT_EQ(listServicesByReflection(f.channel(), "Bearer secret-1").status.error_code(),
              grpc::StatusCode::UNIMPLEMENTED);
  }
  options.reflection = "open";
  {
    Fixture f(options);
    EXPECT_TRUE(listServicesByReflection(f.channel()).status.ok());
  }
  fs::remove_all(dir);
}

class WithToken {
 public:
  explicit WithToken(const std::string& token) : token_(token) {}
  void apply(grpc::ClientContext& context) const {
    if (!token_.empty()) context.AddMetadata("authorization", token_);
  }

 private:
  std::string token_;
};

TEST(PlannerService, BearerTokensGuardBothServicesButNotHealth) {
  const std::string dir = tempDir("tokens");
  writeFile(dir + "/tokens", "# robots\nsecret-one\n\nsecret-two\n");
  ServerOptions options = localOptions();
  options.token_file = dir + "/tokens";
  Fixture f(options);
  for (const auto& [header, code] : std::vector<std::pair<std::string, grpc::StatusCode>>{
           {"", grpc::StatusCode::UNAUTHENTICATED},
           {"Bearer wrong", grpc::StatusCode::UNAUTHENTICATED},
           {"secret-one", grpc::StatusCode::UNAUTHENTICATED},
           {"Bearer secret-two", grpc::StatusCode::OK}}) {
    SCOPED_TRACE(header);
    {
      grpc::ClientContext context;
      Fixture::deadline(context);
      WithToken(header).apply(context);
      pto::v1::ListJobsResponse response;
      const grpc::Status s = f.planner().ListJobs(&context, pto::v1::ListJobsRequest{}, &response);
      EXPECT_EQ(s.error_code(), code) << s.error_message();
      if (code != grpc::StatusCode::OK) {
        EXPECT_EQ(s.error_message().rfind("authorization", 0), 0u) << s.error_message();
      }
    }
    {
      grpc::ClientContext context;
      Fixture::deadline(context);
      WithToken(header).apply(context);
      pto::v1::ListScenesResponse response;
      EXPECT_EQ(f.scenes().ListScenes(&context, pto::v1::ListScenesRequest{}, &response).error_code(), code);
    }
    {
      grpc::ClientContext context;
      Fixture::deadline(context);
      WithToken(header).apply(context);
      const StreamLog log = readAll(*f.planner().Plan(&context, doorsRequest(1.0, 100)));
      EXPECT_EQ(log.status.error_code(), code);
    }
  }
  auto health = grpc::health::v1::Health::NewStub(f.channel());
  grpc::ClientContext context;
  Fixture::deadline(context);
  grpc::health::v1::HealthCheckResponse response;
  EXPECT_TRUE(health->Check(&context, grpc::health::v1::HealthCheckRequest{}, &response).ok());
  fs::remove_all(dir);
}

// Self-signed server certificate for localhost, a client CA and a client certificate it signed,
// made with the openssl command line.
struct Certificates {
  std::string dir;
  bool made = false;
};

Certificates makeCertificates() {
  Certificates c;
  c.dir = tempDir("tls");
  const std::string d = c.dir;
  const std::string quiet = " >/dev/null 2>&1";
  const std::vector<std::string> commands = {
      "openssl req -x509 -newkey rsa:2048 -nodes -days 2 -subj /CN=localhost -addext "
      "subjectAltName=DNS:localhost,IP:127.0.0.1 -keyout " + d + "/server.key -out " + d + "/server.crt",
      "openssl req -x509 -newkey rsa:2048 -nodes -days 2 -subj /CN=pto-test-ca -keyout " + d +
          "/ca.key -out " + d + "/ca.crt",
      "openssl req -newkey rsa:2048 -nodes -subj /CN=robot -keyout " + d + "/client.key -out " + d +
          "/client.csr",
      "openssl x509 -req -in " + d + "/client.csr -CA " + d + "/ca.crt -CAkey " + d +
          "/ca.key -CAcreateserial -days 2 -out " + d + "/client.crt",
  };
  for (const auto& command : commands) {
    if (std::system((command + quiet).c_str()) != 0) return c;
  }
  c.made = true;
  return c;
}

TEST(PlannerService, TlsAndMutualTls) {
  const Certificates certs = makeCertificates();
  ASSERT_TRUE(certs.made) << "openssl could not make test certificates in " << certs.dir;
  const std::string d = certs.dir;
  ServerOptions options = localOptions();
  options.tls_cert = d + "/server.crt";
  options.tls_key = d + "/server.key";
  auto listScenes = [](pto::v1::SceneService::Stub& stub) {
    grpc::ClientContext context;
    Fixture::deadline(context, milliseconds(5000));
    pto::v1::ListScenesResponse response;
    return stub.ListScenes(&context, pto::v1::ListScenesRequest{}, &response);
  };
  grpc::SslCredentialsOptions trusting;
  trusting.pem_root_certs = readFile(d + "/server.crt");
  {
    Fixture f(options, grpc::SslCredentials(trusting), "localhost");
    EXPECT_TRUE(listScenes(f.scenes()).ok());
    // A plaintext client cannot talk to it.
    auto plain = pto::v1::SceneService::NewStub(grpc::CreateChannel(
        "127.0.0.1:" + std::to_string(f.server().port()), grpc::InsecureChannelCredentials()));
    EXPECT_EQ(listScenes(*plain).error_code(), grpc::StatusCode::UNAVAILABLE);
  }
  options.tls_client_ca = d + "/ca.crt";
  {
    // Without a client certificate the handshake fails.
    Fixture f(options, grpc::SslCredentials(trusting), "localhost");
    EXPECT_EQ(listScenes(f.scenes()).error_code(), grpc::StatusCode::UNAVAILABLE);
    grpc::SslCredentialsOptions with_cert = trusting;
    with_cert.pem_private_key = readFile(d + "/client.key");
    with_cert.pem_cert_chain = readFile(d + "/client.crt");
    auto mutual = pto::v1::SceneService::NewStub(grpc::CreateChannel(
        "localhost:" + std::to_string(f.server().port()), grpc::SslCredentials(with_cert)));
    EXPECT_TRUE(listScenes(*mutual).ok());
  }
  fs::remove_all(d);
}

TEST(PlannerService, StartErrorsNameTheFlag) {
  ServerOptions options = localOptions();
  options.tls_cert = "/nonexistent/server.crt";
  options.tls_key = "/nonexistent/server.key";
  try {
    (void)PtoServer::start(options);
    ADD_FAILURE() << "started with missing TLS files";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("--tls-"), std::string::npos) << e.what();
  }
  options = localOptions();
  options.token_file = "/nonexistent/tokens";
  try {
    (void)PtoServer::start(options);
    ADD_FAILURE() << "started with a missing token file";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("--token-file"), std::string::npos) << e.what();
  }
  options = localOptions();
  options.database_url = "postgresql://nobody@127.0.0.1:1/none?connect_timeout=2";
  try {
    (void)PtoServer::start(options);
    ADD_FAILURE() << "started without its database";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("--database-url: cannot connect", 0), 0u) << e.what();
  }
  options = localOptions();
  options.listen = "256.1.1.1:1";
  try {
    (void)PtoServer::start(options);
    ADD_FAILURE() << "listened on an impossible address";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("--listen"), std::string::npos) << e.what();
  }
}

TEST(PlannerService, ShutdownSendsEveryStreamItsFinalMessage) {
  auto f = std::make_unique<Fixture>();
  pto::v1::Job submitted;
  ASSERT_TRUE(f->submit(doorsRequest(25.0, 0), submitted).ok());
  grpc::ClientContext plan_context;
  Fixture::deadline(plan_context);
  auto plan = f->planner().Plan(&plan_context, doorsRequest(25.0, 0));
  grpc::ClientContext watch_context;
  Fixture::deadline(watch_context);
  pto::v1::JobRequest watch;
  watch.set_job_id(submitted.job_id());
  auto watcher = f->planner().WatchJob(&watch_context, watch);
  pto::v1::PlanUpdate first;
  ASSERT_TRUE(plan->Read(&first));
  ASSERT_TRUE(watcher->Read(&first));
  std::thread stopper([&] { f->server().shutdown(milliseconds(200)); });
  const StreamLog plan_log = readAll(*plan);
  const StreamLog watch_log = readAll(*watcher);
  stopper.join();
  for (const StreamLog* log : {&plan_log, &watch_log}) {
    ASSERT_TRUE(log->status.ok()) << log->status.error_message();
    ASSERT_EQ(log->finals, 1);
    EXPECT_EQ(log->updates.back().final().status(), pto::v1::PLAN_STATUS_CANCELLED);
    EXPECT_EQ(log->updates.back().final().message(), "the server is shutting down");
  }
}

// Resident memory of this process, kiB (from /proc/self/status).
long residentKib() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

TEST(PlannerServiceLoad, FiftyConcurrentSmallJobsFinishWithTheEnginesResults) {
  constexpr int kThreads = 5;
  constexpr int kJobsPerThread = 10;
  constexpr std::uint64_t kIterations = 250;
  constexpr int kSeeds = 5;
  // The engine is deterministic for a seed and an iteration cap: in-process results to compare.
  std::vector<double> expected(kSeeds);
  std::vector<bool> expected_complete(kSeeds);
  for (int seed = 0; seed < kSeeds; ++seed) {
    core::Scene scene = io::sceneFromProto(doors());
    scene.planner.time_budget = 0.0;
    scene.planner.max_iterations = kIterations;
    scene.planner.seed = seed + 1;
    core::Planner planner(core::Problem::create(scene));
    const core::PlanResult result = planner.solve();
    ASSERT_TRUE(result.tree.has_value());
    expected[seed] = result.tree->expected_cost;
    expected_complete[seed] = result.status == core::PlanStatus::kComplete;
  }
  ServerOptions options = localOptions();
  options.max_queued = 64;
  Fixture f(options);
  const long rss_before = residentKib();
  // complete: the final status agrees with the engine's (complete or not).
  std::atomic<int> complete{0}, matching{0}, failures{0};
  std::vector<std::thread> clients;
  for (int t = 0; t < kThreads; ++t) {
    clients.emplace_back([&, t] {
      for (int j = 0; j < kJobsPerThread; ++j) {
        const int seed = (t * kJobsPerThread + j) % kSeeds;
        pto::v1::PlanRequest request = doorsRequest(60.0, kIterations);
        request.mutable_overrides()->set_seed(seed + 1);
        grpc::ClientContext context;
        Fixture::deadline(context, milliseconds(120000));
        const StreamLog log = readAll(*f.planner().Plan(&context, request));
        if (!log.status.ok() || log.updates.empty() || !log.updates.back().has_final()) {
          ++failures;
          continue;
        }
        const pto::v1::PlanFinal& final = log.updates.back().final();
        complete += (final.status() == pto::v1::PLAN_STATUS_COMPLETE) == expected_complete[seed];
        matching += final.tree().expected_cost() == expected[seed];
      }
    });
  }
  for (auto& c : clients) c.join();
  const long rss_after = residentKib();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(complete.load(), kThreads * kJobsPerThread);
  EXPECT_EQ(matching.load(), kThreads * kJobsPerThread) << "trees differ from the engine's";
  // Finished jobs keep their best tree (for GetJob), so memory grows with them, but boundedly:
  // 50 doors trees are far below this.
  std::cerr << "resident memory: " << rss_before / 1024 << " MiB before, " << rss_after / 1024
            << " MiB after 50 jobs\n";
  EXPECT_LT(rss_after - rss_before, 256 * 1024);
  pto::v1::ListJobsRequest list;
  list.set_state(pto::v1::JOB_STATE_DONE);
  grpc::ClientContext context;
  Fixture::deadline(context);
  pto::v1::ListJobsResponse response;
  ASSERT_TRUE(f.planner().ListJobs(&context, list, &response).ok());
  EXPECT_EQ(response.jobs_size(), kThreads * kJobsPerThread);
}

// ---- Issue 17: what an outside client found ----------------------------------------------------

// The status of SubmitPlan and of Plan for one request; they must agree.
grpc::Status submitAndPlan(Fixture& f, const pto::v1::PlanRequest& request) {
  pto::v1::Job job;
  const grpc::Status submitted = f.submit(request, job);
  grpc::ClientContext context;
  Fixture::deadline(context);
  const StreamLog log = readAll(*f.planner().Plan(&context, request));
  EXPECT_EQ(log.status.error_code(), submitted.error_code());
  EXPECT_EQ(log.status.error_message(), submitted.error_message());
  return submitted;
}

// A doors request that sets nothing but the scene: the scene's options stand.
pto::v1::PlanRequest plainDoors() {
  pto::v1::PlanRequest request;
  *request.mutable_inline_scene() = doors();
  return request;
}

TEST(PlannerService, EveryPlannerOptionIsValidatedTheSameWayThroughSceneParametersAndOverrides) {
  Fixture f;
  struct Way {
    const char* name;
    std::function<void(pto::v1::PlanRequest&)> set;
    std::string message;
  };
  struct Option {
    std::vector<Way> ways;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<Option> options = {
      {{{"scene", [](auto& r) { r.mutable_inline_scene()->mutable_planner()->set_time_budget(-5); },
         "inline_scene.planner.time_budget: must be >= 0, got -5"},
        {"parameters", [](auto& r) { (*r.mutable_parameters())["time_budget"] = "-5"; },
         "parameters.time_budget: must be >= 0, got -5"},
        {"overrides", [](auto& r) { r.mutable_overrides()->set_time_budget(-5); },
         "overrides.time_budget: must be >= 0, got -5"}}},
      {{{"scene", [&](auto& r) { r.mutable_inline_scene()->mutable_planner()->set_time_budget(nan); },
         "inline_scene.planner.time_budget: must be a finite number, got nan"},
        {"overrides", [&](auto& r) { r.mutable_overrides()->set_time_budget(nan); },
         "overrides.time_budget: must be a finite number, got nan"}}},
      {{{"scene",
         [](auto& r) { r.mutable_inline_scene()->mutable_planner()->mutable_sampler()->set_goal(2); },
         "inline_scene.planner.sampler.goal: must be in [0, 1], got 2"},
        {"parameters", [](auto& r) { (*r.mutable_parameters())["sampler.goal"] = "2"; },
         "parameters.sampler.goal: must be in [0, 1], got 2"},
        {"overrides", [](auto& r) { r.mutable_overrides()->mutable_sampler()->set_goal(2); },
         "overrides.sampler.goal: must be in [0, 1], got 2"}}},
      {{{"scene",
         [](auto& r) {
           r.mutable_inline_scene()->mutable_planner()->set_observation_model(
               static_cast<pto::v1::PlannerOptions::ObservationModel>(77));
         },
         "inline_scene.planner.observation_model: unknown enum value 77"},
        {"overrides",
         [](auto& r) {
           r.mutable_overrides()->set_observation_model(
               static_cast<pto::v1::PlannerOptions::ObservationModel>(77));
         },
         "overrides.observation_model: unknown enum value 77"}}},
      {{{"scene", [](auto& r) { r.mutable_inline_scene()->mutable_planner()->set_gamma_factor(0.5); },
         "inline_scene.planner.gamma_factor: must be >= 1, got 0.5"},
        {"parameters", [](auto& r) { (*r.mutable_parameters())["gamma_factor"] = "0.5"; },
         "parameters.gamma_factor: must be >= 1, got 0.5"}}},
  };
  for (const Option& option : options) {
    for (const Way& way : option.ways) {
      SCOPED_TRACE(way.message);
      pto::v1::PlanRequest request = plainDoors();
      way.set(request);
      const grpc::Status status = submitAndPlan(f, request);
      EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
      EXPECT_EQ(status.error_message(), way.message);
    }
  }
  // A budget of 0 ("no limit of its own") is valid every way, and becomes the server's limit.
  pto::v1::PlanRequest zero = plainDoors();
  zero.mutable_overrides()->set_time_budget(0.0);
  zero.mutable_overrides()->set_max_iterations(50);
  pto::v1::Job job;
  ASSERT_TRUE(f.submit(zero, job).ok());
  const pto::v1::Job done = f.waitState(job.job_id(), pto::v1::JOB_STATE_DONE);
  EXPECT_EQ(done.time_budget(), localOptions().max_job_seconds);
}

// One Plan call from a client thread: when its first message and its final came, and what.
struct TimedPlan {
  pto::v1::PlanUpdate first;
  pto::v1::PlanFinal final;
  grpc::Status status;
  int finals = 0;
  std::chrono::system_clock::time_point deadline, final_at;
};

TEST(PlannerService, QueuedPlanCallsGetTheirJobIdAtOnceAndEveryFinalBeforeTheirDeadline) {
  // One worker, four 1 s jobs, 2.5 s deadlines (the 2 s / 5 s, halved): the third job
  // starts with less than its budget left and is fitted to its deadline; the fourth, whose
  // deadline is 1.5 s, is still queued (behind the second and third) when its deadline comes
  // close and ends TIMED_OUT. Every call gets its final in time. (With 2.5 s for the fourth too,
  // it reached the worker within milliseconds of its queue expiry: a race under load.)
  ServerOptions options = localOptions();
  options.workers = 1;
  Fixture f(options);
  constexpr int kCalls = 4;
  std::vector<TimedPlan> calls(kCalls);
  std::vector<std::thread> threads;
  std::atomic<int> started{0};
  for (int i = 0; i < kCalls; ++i) {
    threads.emplace_back([&, i] {
      TimedPlan& call = calls[i];
      grpc::ClientContext context;
      call.deadline = std::chrono::system_clock::now() + milliseconds(i == 3 ? 1500 : 2500);
      context.set_deadline(call.deadline);
      auto reader = f.planner().Plan(&context, doorsRequest(1.0, 0));
      pto::v1::PlanUpdate update;
      bool first = true;
      while (reader->Read(&update)) {
        if (first) {
          call.first = update;
          ++started;
          first = false;
        }
        if (update.has_final()) {
          call.final = update.final();
          call.final_at = std::chrono::system_clock::now();
          ++call.finals;
        }
      }
      call.status = reader->Finish();
    });
    // One call after the other, each once the one before has its first message.
    while (started.load() < i + 1) std::this_thread::sleep_for(milliseconds(1));
  }
  for (auto& t : threads) t.join();
  for (int i = 0; i < kCalls; ++i) {
    SCOPED_TRACE("call " + std::to_string(i));
    const TimedPlan& call = calls[i];
    EXPECT_TRUE(call.status.ok()) << call.status.error_code() << " " << call.status.error_message();
    ASSERT_TRUE(call.first.has_state()) << "the first message is the job's state";
    EXPECT_FALSE(call.first.job_id().empty());
    ASSERT_EQ(call.finals, 1);
    EXPECT_LT(call.final_at, call.deadline) << "the final arrived after the deadline";
    const pto::v1::Job job = f.get(call.first.job_id());
    EXPECT_EQ(job.state(), pto::v1::JOB_STATE_DONE) << "no job is cancelled by its deadline";
    EXPECT_TRUE(call.final.status() == pto::v1::PLAN_STATUS_COMPLETE ||
                call.final.status() == pto::v1::PLAN_STATUS_TIMED_OUT)
        << call.final.status();
  }
  // The last call waited behind three jobs; it was queued, at a position, and ran out of time.
  EXPECT_EQ(calls[3].first.state().state(), pto::v1::JOB_STATE_QUEUED);
  EXPECT_GE(calls[3].first.state().queue_position(), 1u);
  EXPECT_EQ(calls[3].final.status(), pto::v1::PLAN_STATUS_TIMED_OUT);
  EXPECT_EQ(calls[3].final.termination(), "time_budget");
  EXPECT_EQ(calls[3].final.message(), "the call's deadline came while the job waited in the queue");
  // The third started with less than 1 s to its deadline: its budget was fitted to it.
  const pto::v1::Job third = f.get(calls[2].first.job_id());
  EXPECT_GT(third.time_budget(), 0.0);
  EXPECT_LT(third.time_budget(), 1.0);
}

TEST(PlannerService, ClientStringsHaveLimitsNamedInTheError) {
  Fixture f;
  const auto expectInvalid = [&](const pto::v1::PlanRequest& request, const std::string& message) {
    const grpc::Status status = submitAndPlan(f, request);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_EQ(status.error_message(), message);
  };
  pto::v1::PlanRequest r = doorsRequest(1.0, 10);
  r.set_label(std::string(300, 'l'));
  expectInvalid(r, "label: must be at most 256 bytes, got 300");
  r = doorsRequest(1.0, 10);
  (*r.mutable_parameters())[std::string(200, 'k')] = "1";
  expectInvalid(r, "parameters: must be at most 128 bytes, got 200");
  r = doorsRequest(1.0, 10);
  (*r.mutable_parameters())["gamma_factor"] = std::string(5000, '1');
  expectInvalid(r, "parameters.gamma_factor: must be at most 4096 bytes, got 5000");
  r = doorsRequest(1.0, 10);
  for (int i = 0; i < 65; ++i) (*r.mutable_parameters())["p" + std::to_string(i)] = "1";
  expectInvalid(r, "parameters: at most 64 entries, got 65");
  r = doorsRequest(1.0, 10);
  r.mutable_inline_scene()->set_description(std::string(5000, 'd'));
  expectInvalid(r, "inline_scene.description: must be at most 4096 bytes, got 5000");
  r = doorsRequest(1.0, 10);
  r.mutable_inline_scene()->mutable_objects(0)->set_id(std::string(200, 'o'));
  expectInvalid(r, "inline_scene.objects[0].id: must be at most 128 bytes, got 200");
  r = doorsRequest(1.0, 10);
  r.mutable_inline_scene()->mutable_goals(0)->set_name(std::string(200, 'g'));
  expectInvalid(r, "inline_scene.goals[0].name: must be at most 128 bytes, got 200");
  // A bad value is quoted by a short prefix only.
  r = doorsRequest(1.0, 10);
  (*r.mutable_parameters())["gamma_factor"] = std::string(4000, 'x');
  expectInvalid(r, "parameters.gamma_factor: not a number: '" + std::string(40, 'x') +
                       "...(4000 bytes)'");
}

TEST(PlannerService, ALongJobIdIsRefusedWithoutBeingEchoed) {
  Fixture f;
  pto::v1::JobRequest request;
  request.set_job_id(std::string(8000, 'j'));
  const std::string expected = "job_id: must be at most 64 bytes, got 8000";
  pto::v1::Job job;
  {
    grpc::ClientContext c;
    Fixture::deadline(c);
    const grpc::Status s = f.planner().GetJob(&c, request, &job);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_EQ(s.error_message(), expected);
  }
  {
    grpc::ClientContext c;
    Fixture::deadline(c);
    const grpc::Status s = f.planner().CancelJob(&c, request, &job);
    EXPECT_EQ(s.error_message(), expected);
  }
  {
    grpc::ClientContext c;
    Fixture::deadline(c);
    const StreamLog log = readAll(*f.planner().WatchJob(&c, request));
    EXPECT_EQ(log.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_EQ(log.status.error_message(), expected);
  }
  // An unknown id within the limit is quoted by a prefix; the channel still works after.
  request.set_job_id(std::string(60, 'k'));
  grpc::ClientContext c;
  Fixture::deadline(c);
  const grpc::Status s = f.planner().GetJob(&c, request, &job);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(s.error_message(), "job_id: no job '" + std::string(40, 'k') +
                                   "...(60 bytes)' (finished jobs are kept for a while)");
  pto::v1::Job submitted;
  EXPECT_TRUE(f.submit(doorsRequest(1.0, 20), submitted).ok());
}

TEST(PlannerService, ListJobsPagesStayWithinTheirByteBudgetAndFilter) {
  // The service on its own gRPC server, with a tiny page budget: 3000 bytes.
  JobManager::Options job_options;
  job_options.workers = 2;
  JobManager jobs(job_options);
  InMemorySceneRegistry registry;
  PlannerServiceImpl::Options service_options;
  service_options.max_page_bytes = 3000;
  PlannerServiceImpl service(jobs, registry, service_options);
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
  builder.RegisterService(&service);
  const std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  ASSERT_NE(server, nullptr);
  auto stub = pto::v1::PlannerService::NewStub(
      grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials()));
  constexpr int kJobs = 30;
  std::set<std::string> submitted, labelled;
  for (int i = 0; i < kJobs; ++i) {
    pto::v1::PlanRequest request = doorsRequest(1.0, 20);
    request.set_label((i % 3 == 0 ? "A" : "B") + std::string(250, 'x'));
    grpc::ClientContext c;
    Fixture::deadline(c);
    pto::v1::Job job;
    ASSERT_TRUE(stub->SubmitPlan(&c, request, &job).ok());
    submitted.insert(job.job_id());
    if (i % 3 == 0) labelled.insert(job.job_id());
  }
  const auto listAll = [&](pto::v1::ListJobsRequest request) {
    std::set<std::string> seen;
    int pages = 0;
    while (true) {
      grpc::ClientContext c;
      Fixture::deadline(c);
      pto::v1::ListJobsResponse response;
      EXPECT_TRUE(stub->ListJobs(&c, request, &response).ok());
      EXPECT_LE(response.ByteSizeLong(), 3000u);
      EXPECT_GE(response.jobs_size(), 1);
      for (const auto& job : response.jobs()) EXPECT_TRUE(seen.insert(job.job_id()).second);
      ++pages;
      if (response.next_page_token().empty() || pages > kJobs) break;
      request.set_page_token(response.next_page_token());
    }
    EXPECT_GT(pages, 1);
    return seen;
  };
  EXPECT_EQ(listAll({}), submitted);
  pto::v1::ListJobsRequest by_label;
  by_label.set_label("A" + std::string(250, 'x'));
  EXPECT_EQ(listAll(by_label), labelled);
  jobs.shutdown(milliseconds(0));
  server->Shutdown();
}

TEST(PlannerService, GetJobCanLeaveOutTheTreeAndCancelJobAnswersTheStateAfter) {
  Fixture f;
  pto::v1::Job submitted;
  ASSERT_TRUE(f.submit(doorsRequest(20.0, 0), submitted).ok());
  pto::v1::Job job = f.get(submitted.job_id());
  for (int i = 0; i < 2000 && !job.has_best(); ++i) {
    std::this_thread::sleep_for(milliseconds(5));
    job = f.get(submitted.job_id());
  }
  ASSERT_TRUE(job.has_best()) << "the default includes the tree";
  pto::v1::JobRequest request;
  request.set_job_id(submitted.job_id());
  request.set_include_tree(false);
  {
    grpc::ClientContext c;
    Fixture::deadline(c);
    pto::v1::Job small;
    ASSERT_TRUE(f.planner().GetJob(&c, request, &small).ok());
    EXPECT_FALSE(small.has_best());
    EXPECT_EQ(small.job_id(), submitted.job_id());
    EXPECT_LT(small.ByteSizeLong(), job.ByteSizeLong());
  }
  grpc::ClientContext c;
  Fixture::deadline(c);
  pto::v1::Job cancelled;
  ASSERT_TRUE(f.planner().CancelJob(&c, request, &cancelled).ok());
  EXPECT_EQ(cancelled.state(), pto::v1::JOB_STATE_CANCELLED) << "the state after the cancel";
  EXPECT_EQ(cancelled.final().status(), pto::v1::PLAN_STATUS_CANCELLED);
}

TEST(PlannerService, PutSceneStoresUnderItsSceneIdWhateverTheScenesOwnIdSays) {
  Fixture f;
  pto::v1::PutSceneRequest put;
  put.set_scene_id("doors");
  *put.mutable_scene() = doors();
  put.mutable_scene()->set_id("not-doors");
  pto::v1::SceneInfo info;
  {
    grpc::ClientContext c;
    Fixture::deadline(c);
    ASSERT_TRUE(f.scenes().PutScene(&c, put, &info).ok());
  }
  EXPECT_EQ(info.scene_id(), "doors");
  pto::v1::GetSceneRequest get;
  get.set_scene_id("not-doors");
  pto::v1::GetSceneResponse got;
  grpc::ClientContext c;
  Fixture::deadline(c);
  EXPECT_EQ(f.scenes().GetScene(&c, get, &got).error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST(PlannerService, GetServerInfoTellsTheVersionEveryLimitAndTheFeatures) {
  ServerOptions options = localOptions();
  options.max_message_mb = 8;
  Fixture f(options);
  grpc::ClientContext c;
  Fixture::deadline(c);
  pto::v1::ServerInfo info;
  ASSERT_TRUE(f.planner().GetServerInfo(&c, pto::v1::GetServerInfoRequest{}, &info).ok());
  EXPECT_FALSE(info.version().empty());
  const pto::v1::ServerLimits& l = info.limits();
  EXPECT_EQ(l.max_hypotheses(), 4096u);
  EXPECT_EQ(l.max_solids(), 10000u);
  EXPECT_EQ(l.max_goals(), 1000u);
  EXPECT_EQ(l.max_message_bytes(), 8u << 20);
  EXPECT_EQ(l.max_label_length(), 256u);
  EXPECT_EQ(l.max_job_id_length(), 64u);
  EXPECT_EQ(l.max_job_seconds(), 30.0);
  EXPECT_EQ(l.max_queued(), 16u);
  EXPECT_EQ(l.workers(), 2u);
  EXPECT_EQ(l.max_page_size(), 1000u);
  EXPECT_FALSE(info.features().bearer_tokens());
  EXPECT_FALSE(info.features().tls());
  EXPECT_TRUE(info.features().reflection());
  EXPECT_FALSE(info.features().persistent_scenes());
  // A label at the advertised limit passes, one byte more does not.
  pto::v1::PlanRequest request = doorsRequest(1.0, 10);
  request.set_label(std::string(l.max_label_length(), 'x'));
  pto::v1::Job job;
  EXPECT_TRUE(f.submit(request, job).ok());
  request.set_label(std::string(l.max_label_length() + 1, 'x'));
  EXPECT_EQ(f.submit(request, job).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
}

TEST(PlannerService, NoTreeWithinTheJobsOwnBudgetIsIncompleteNotNoSolution) {
  Fixture f;
  pto::v1::Job submitted;
  ASSERT_TRUE(f.submit(doorsRequest(20.0, 1), submitted).ok());  // one sample: no tree
  const pto::v1::Job done = f.waitState(submitted.job_id(), pto::v1::JOB_STATE_DONE);
  EXPECT_EQ(done.final().status(), pto::v1::PLAN_STATUS_INCOMPLETE);
  EXPECT_EQ(done.final().termination(), "iteration_limit");
  EXPECT_EQ(done.final().message(),
            "no hypothesis reaches a goal yet: the planner stopped (iteration_limit) before "
            "finding a path to one; this does not prove there is none");
  EXPECT_EQ(done.final().unsolved_hypotheses_size(), 8);
}

TEST(PlannerService, SubmitPlanWithARequestIdIsIdempotent) {
  Fixture f;
  pto::v1::PlanRequest request = doorsRequest(1.0, 50);
  request.set_request_id("robot-7-task-12");
  pto::v1::Job first, retry, other;
  ASSERT_TRUE(f.submit(request, first).ok());
  ASSERT_TRUE(f.submit(request, retry).ok());
  EXPECT_EQ(retry.job_id(), first.job_id()) << "a retry returns the same job";
  request.set_request_id("robot-7-task-13");
  ASSERT_TRUE(f.submit(request, other).ok());
  EXPECT_NE(other.job_id(), first.job_id());
  request.set_request_id(std::string(65, 'r'));
  const grpc::Status status = f.submit(request, other);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(status.error_message(), "request_id: must be at most 64 bytes, got 65");
}

// ----- Re-planning (overrides.start / possible_hypotheses / priors / known_states, from_job) -----

// Stores `scene` under "doors"; the new version.
std::int64_t putDoors(Fixture& f, const pto::v1::Scene& scene) {
  grpc::ClientContext context;
  Fixture::deadline(context);
  pto::v1::PutSceneRequest put;
  put.set_scene_id("doors");
  *put.mutable_scene() = scene;
  pto::v1::SceneInfo info;
  PTO_DEMAND(f.scenes().PutScene(&context, put, &info).ok());
  return info.version();
}

// Stores doors as "doors" and runs a 1500-iteration job on it to the end; the finished job.
pto::v1::Job finishedDoorsJob(Fixture& f) {
  (void)putDoors(f, doors());
  pto::v1::PlanRequest request;
  request.mutable_stored()->set_scene_id("doors");
  request.mutable_overrides()->set_max_iterations(1500);
  pto::v1::Job submitted;
  PTO_DEMAND(f.submit(request, submitted).ok());
  return f.waitState(submitted.job_id(), pto::v1::JOB_STATE_DONE);
}

// Submits `request` and waits for the job to finish (done or failed).
pto::v1::Job runToEnd(Fixture& f, const pto::v1::PlanRequest& request) {
  pto::v1::Job submitted;
  const grpc::Status status = f.submit(request, submitted);
  PTO_DEMAND(status.ok());
  pto::v1::Job job = f.get(submitted.job_id());
  for (int i = 0; i < 2000 && job.state() != pto::v1::JOB_STATE_DONE &&
                  job.state() != pto::v1::JOB_STATE_FAILED; ++i) {
    std::this_thread::sleep_for(milliseconds(10));
    job = f.get(submitted.job_id());
  }
  return job;
}

TEST(PlannerService, ReplansFromAJobsObservationWithTheOutcomeItSaw) {
  Fixture f;
  const pto::v1::Job first = finishedDoorsJob(f);
  ASSERT_EQ(first.final().status(), pto::v1::PLAN_STATUS_COMPLETE);
  const pto::v1::PathTree& tree = first.final().tree();
  // The task layer "executes" to the first observation and sees its first child's outcome.
  int look = -1;
  for (int n = 0; n < tree.nodes_size() && look < 0; ++n) {
    if (tree.nodes(n).kind() == pto::v1::PathTreeNode::OBSERVATION) look = n;
  }
  ASSERT_GE(look, 0);
  const pto::v1::PathTreeNode& seen = tree.nodes(tree.nodes(look).children(0));
  pto::v1::PlanRequest request;
  request.mutable_from_job()->set_job_id(first.job_id());
  request.mutable_from_job()->set_node(look);
  request.mutable_overrides()->set_max_iterations(1500);
  for (const auto& o : seen.outcome()) *request.mutable_overrides()->add_known_states() = o;
  const pto::v1::Job again = runToEnd(f, request);
  ASSERT_EQ(again.final().status(), pto::v1::PLAN_STATUS_COMPLETE) << again.final().message();
  EXPECT_EQ(again.scene().scene_id(), "doors");  // the job's own stored scene and version
  EXPECT_EQ(again.scene().version(), first.scene().version());
  const pto::v1::PathTree& replanned = again.final().tree();
  const pto::v1::PathTreeNode& root = replanned.nodes(0);
  for (int k = 0; k < root.configuration().values_size(); ++k) {
    EXPECT_EQ(root.configuration().values(k), tree.nodes(look).configuration().values(k));
  }
  ASSERT_EQ(root.belief_size(), seen.belief_size());
  for (int k = 0; k < root.belief_size(); ++k) EXPECT_EQ(root.belief(k), seen.belief(k));
  EXPECT_EQ(replanned.trajectories_size(), seen.belief_size());
  EXPECT_EQ(replanned.priors_size(), 8);  // every hypothesis, 0 for the ruled-out ones
  double possible_mass = 0.0;
  for (int h : root.belief()) possible_mass += replanned.priors(h);
  EXPECT_NEAR(possible_mass, 1.0, 1e-9);
  EXPECT_EQ(again.best().hypothesis_costs_size(), seen.belief_size());
}

TEST(PlannerService, ReplanOverridesPlanFromTheGivenStartAndHypotheses) {
  Fixture f;
  pto::v1::PlanRequest request = doorsRequest(60.0, 1000);
  pto::v1::PlanOverrides& o = *request.mutable_overrides();
  o.mutable_start()->add_values(3.32);
  o.mutable_start()->add_values(3.0);
  o.mutable_start()->add_values(0.0);
  o.add_possible_hypotheses("door_a=open,door_b=open,door_c=open");
  o.add_possible_hypotheses("door_a=closed,door_b=open,door_c=open");
  (*o.mutable_priors())["door_a=closed,door_b=open,door_c=open"] = 3.0;
  const pto::v1::Job job = runToEnd(f, request);
  ASSERT_EQ(job.final().status(), pto::v1::PLAN_STATUS_COMPLETE) << job.final().message();
  const pto::v1::PathTree& tree = job.final().tree();
  EXPECT_EQ(tree.nodes(0).configuration().values(1), 3.0);
  EXPECT_EQ(tree.trajectories_size(), 2);
  int closed = -1;
  for (int h = 0; h < tree.hypothesis_names_size(); ++h) {
    if (tree.hypothesis_names(h) == "door_a=closed,door_b=open,door_c=open") closed = h;
  }
  ASSERT_GE(closed, 0);
  EXPECT_NEAR(tree.priors(closed), 3.0 / 3.125, 1e-12);  // 3 against the scene's 1/8, renormalised
}

TEST(PlannerService, ReplanErrorsNameTheField) {
  Fixture f;
  const pto::v1::Job first = finishedDoorsJob(f);
  auto error = [&](const pto::v1::PlanRequest& request) {
    pto::v1::Job job;
    const grpc::Status status = f.submit(request, job);
    return std::to_string(status.error_code()) + " " + status.error_message();
  };
  pto::v1::PlanRequest from;
  from.mutable_from_job()->set_job_id(first.job_id());
  from.mutable_from_job()->set_node(first.final().tree().nodes_size());
  EXPECT_EQ(error(from), "3 from_job.node: must be in [0, " +
                             std::to_string(first.final().tree().nodes_size()) + ") for job '" +
                             first.job_id() + "''s tree, got " +
                             std::to_string(first.final().tree().nodes_size()));
  from.mutable_from_job()->set_job_id("no-such-job");
  EXPECT_EQ(error(from).rfind("5 from_job.job_id: no job 'no-such-job'", 0), 0u) << error(from);
  from.mutable_from_job()->set_job_id(std::string(65, 'j'));
  EXPECT_EQ(error(from), "3 from_job.job_id: must be at most 64 bytes, got 65");

  pto::v1::PlanRequest r = doorsRequest(1.0, 10);
  r.mutable_overrides()->add_possible_hypotheses("door_a=ajar,door_b=open,door_c=open");
  EXPECT_EQ(error(r), "3 overrides.possible_hypotheses[0]: unknown hypothesis "
                      "'door_a=ajar,door_b=open,door_c=open'");
  r = doorsRequest(1.0, 10);
  r.mutable_overrides()->add_possible_hypotheses(std::string(129, 'h'));
  EXPECT_EQ(error(r), "3 overrides.possible_hypotheses[0]: must be at most 128 bytes, got 129");
  r = doorsRequest(1.0, 10);
  for (int i = 0; i < 65; ++i) {
    auto* k = r.mutable_overrides()->add_known_states();
    k->set_object("door_a");
    k->set_state("open");
  }
  EXPECT_EQ(error(r), "3 overrides.known_states: at most 64 entries (limit max_objects), got 65");
  r = doorsRequest(1.0, 10);
  auto* k = r.mutable_overrides()->add_known_states();
  k->set_object("door_z");
  k->set_state("open");
  EXPECT_EQ(error(r), "3 overrides.known_states[0].object: unknown object 'door_z'");
  r = doorsRequest(1.0, 10);
  (*r.mutable_overrides()->mutable_priors())[std::string(200, 'p')] = 1.0;
  EXPECT_EQ(error(r), "3 overrides.priors: must be at most 128 bytes, got 200");
  r = doorsRequest(1.0, 10);
  (*r.mutable_overrides()->mutable_priors())["door_a=open,door_b=open,door_c=open"] = 0.0;
  EXPECT_EQ(error(r).rfind("3 overrides.priors[door_a=open,door_b=open,door_c=open]: must be a "
                           "finite number > 0", 0), 0u) << error(r);
  r = doorsRequest(1.0, 10);
  for (double v : {9.0, 0.0, 0.0}) r.mutable_overrides()->mutable_start()->add_values(v);
  EXPECT_EQ(error(r), "3 overrides.start[0]: x 9 is outside robot.bounds [-4, 4]");
}

TEST(PlannerService, AReplanStartInCollisionFailsTheJobNamingTheField) {
  Fixture f;
  pto::v1::PlanRequest r = doorsRequest(5.0, 100);
  // On the room's north wall: in collision in every hypothesis of doors.
  for (double v : {2.1, 1.5, 0.0}) r.mutable_overrides()->mutable_start()->add_values(v);
  const pto::v1::Job job = runToEnd(f, r);
  EXPECT_EQ(job.final().status(), pto::v1::PLAN_STATUS_FAILED);
  EXPECT_EQ(job.final().message().rfind("overrides.start is in collision in 8 of the 8 possible "
                                        "hypotheses", 0), 0u) << job.final().message();
}

TEST(PlannerService, AGoalInCollisionInAllItsHypothesesFailsTheJobNamingIt) {
  Fixture f;
  pto::v1::PlanRequest r = doorsRequest(30.0, 100000);
  // The goal's centre on the room's north wall, its tolerance under the footprint's radius.
  auto* pose = r.mutable_inline_scene()->mutable_goals(0)->mutable_pose();
  pose->set_configuration(0, 2.1);
  pose->set_configuration(1, 1.5);
  pose->set_position_tolerance(0.05);
  const pto::v1::Job job = runToEnd(f, r);
  EXPECT_EQ(job.final().status(), pto::v1::PLAN_STATUS_FAILED);
  EXPECT_EQ(job.final().message().rfind("goals[0] (\"goal\") is in collision in each of its 8 "
                                        "possible hypotheses", 0), 0u) << job.final().message();
  EXPECT_EQ(job.final().termination(), "not_started");
  EXPECT_EQ(job.final().progress().iterations(), 0u) << "rejected before sampling";
}

// ----- The roadmap cache ----------------------------------------------------------------------------

// A job on stored doors of `iterations` samples, with `parameters`; the finished job.
pto::v1::Job storedDoorsJob(Fixture& f, std::int64_t version, std::uint64_t iterations,
                            const std::map<std::string, std::string>& parameters = {}) {
  pto::v1::PlanRequest request;
  request.mutable_stored()->set_scene_id("doors");
  request.mutable_stored()->set_version(version);
  request.mutable_overrides()->set_max_iterations(iterations);
  for (const auto& [key, value] : parameters) (*request.mutable_parameters())[key] = value;
  return runToEnd(f, request);
}

void expectTreeValid(const pto::v1::PathTree& tree, const pto::v1::Scene& scene = doors()) {
  const auto problem = core::Problem::create(io::sceneFromProto(scene));
  for (const auto& p : core::TreeChecker(problem).check(io::pathTreeFromProto(tree))) {
    ADD_FAILURE() << p;
  }
}

TEST(PlannerService, JobsOnAStoredSceneVersionStartFromItsCachedRoadmap) {
  Fixture f;
  const pto::v1::Job first = finishedDoorsJob(f);  // version 1, 1500 samples
  const std::uint64_t built = first.final().progress().vertices();
  ASSERT_GT(built, 100u);
  // A 10-sample job has the first one's roadmap and at most 10 samples, the start and its views
  // more.
  const pto::v1::Job warm = storedDoorsJob(f, 1, 10);
  EXPECT_GE(warm.final().progress().vertices(), built + 1);
  EXPECT_LE(warm.final().progress().vertices(), built + 14);
  EXPECT_EQ(warm.final().status(), pto::v1::PLAN_STATUS_COMPLETE) << warm.final().message();
  expectTreeValid(warm.final().tree());
  // roadmap_cache off: cold, reproducible.
  const pto::v1::Job cold = storedDoorsJob(f, 1, 10, {{"roadmap_cache", "off"}});
  EXPECT_LE(cold.final().progress().vertices(), 14u);
  // Other roadmap options (a different collision resolution): another key, cold.
  const pto::v1::Job other = storedDoorsJob(f, 1, 10, {{"collision_resolution", "0.02"}});
  EXPECT_LE(other.final().progress().vertices(), 14u);
}

// A finished 1500-sample job on version 1 of doors (returned), then version 2 of it, `moved`:
// its first obstacle moved.
pto::v1::Job doorsThenAMovedWall(Fixture& f, pto::v1::Scene& moved) {
  const pto::v1::Job first = finishedDoorsJob(f);
  moved = doors();
  moved.mutable_obstacles(0)->mutable_pose()->mutable_position()->set_x(2.0);
  PTO_DEMAND(putDoors(f, moved) == 2);
  return first;
}

TEST(PlannerService, ANewSceneVersionStartsFromTheOldVersionsRoadmapOnlyRebased) {
  Fixture f;
  // An obstacle moved: version 2 starts from version 1's roadmap rebased onto it (the same
  // vertices, what the moved wall can reach checked again), and its tree is valid in version 2.
  pto::v1::Scene moved;
  const pto::v1::Job first = doorsThenAMovedWall(f, moved);
  const std::uint64_t built = first.final().progress().vertices();
  const pto::v1::Job on_v2 = storedDoorsJob(f, 0, 10);  // the latest: version 2
  EXPECT_EQ(on_v2.scene().version(), 2);
  EXPECT_GE(on_v2.final().progress().vertices(), built + 1);
  ASSERT_EQ(on_v2.final().status(), pto::v1::PLAN_STATUS_COMPLETE) << on_v2.final().message();
  expectTreeValid(on_v2.final().tree(), moved);
  // Another robot: no roadmap of an earlier version is any base; version 3 starts cold.
  pto::v1::Scene wider = moved;
  wider.mutable_robot()->mutable_footprint()->mutable_disk()->set_radius(0.21);
  ASSERT_EQ(putDoors(f, wider), 3);
  const pto::v1::Job on_v3 = storedDoorsJob(f, 0, 10);
  EXPECT_EQ(on_v3.scene().version(), 3);
  EXPECT_LE(on_v3.final().progress().vertices(), 14u);
  // Version 1's entry is still there for version 1.
  const pto::v1::Job on_v1 = storedDoorsJob(f, 1, 10);
  EXPECT_GT(on_v1.final().progress().vertices(), first.final().progress().vertices());
}

// The value of an unlabelled metric in Prometheus text (0 when absent).
std::uint64_t metricValue(const std::string& text, const std::string& name) {
  const std::size_t at = text.find("\n" + name + " ");
  if (at == std::string::npos) return 0;
  return std::stoull(text.substr(at + name.size() + 2));
}

// A job on stored doors version 1 of `iterations` samples with time to replay the cached
// roadmap even under TSan; the finished job.
pto::v1::Job warmDoorsJob(Fixture& f, std::uint64_t iterations,
                          const std::map<std::string, std::string>& parameters = {}) {
  pto::v1::PlanRequest request;
  request.mutable_stored()->set_scene_id("doors");
  request.mutable_stored()->set_version(1);
  request.mutable_overrides()->set_max_iterations(iterations);
  request.mutable_overrides()->set_time_budget(25.0);
  for (const auto& [key, value] : parameters) (*request.mutable_parameters())[key] = value;
  return runToEnd(f, request);
}

// A counter of the server's metrics (0 when absent).
double metric(Fixture& f, const std::string& name) {
  return static_cast<double>(metricValue(f.server().metrics().renderPrometheus(), name));
}

TEST(PlannerService, AJobThatStopsBeforeReplayingARebasedRoadmapRebasesTheRestAfterItsFinal) {
  Fixture f;
  pto::v1::Scene moved;
  const std::uint64_t built = doorsThenAMovedWall(f, moved).final().progress().vertices();
  // The rebase's motions are counted once all of version 1's roadmap is rebased.
  const auto motions = [&] {
    return metric(f, "pto_roadmap_cache_motions_rechecked_total") +
           metric(f, "pto_roadmap_cache_motions_reused_total");
  };
  const double motions_before = motions();
  pto::v1::PlanRequest request;
  request.mutable_stored()->set_scene_id("doors");
  request.mutable_overrides()->set_stop_at_first_complete(true);
  const pto::v1::Job quick = runToEnd(f, request);
  ASSERT_EQ(quick.final().status(), pto::v1::PLAN_STATUS_COMPLETE) << quick.final().message();
  // Its first complete tree came from a prefix of the roadmap, rebased as it was replayed.
  ASSERT_LT(quick.final().progress().vertices(), built);
  expectTreeValid(quick.final().tree(), moved);
  for (int i = 0; i < 2000 && motions() == motions_before; ++i) {
    std::this_thread::sleep_for(milliseconds(10));
  }
  ASSERT_GT(motions(), motions_before);
  // The rest was rebased after the final and offered: the next job on version 2 is a hit on
  // all of it and the quick job's own vertices (no second rebase).
  const double rebases = metric(f, "pto_roadmap_cache_rebases_total");
  const double hits = metric(f, "pto_roadmap_cache_hits_total");
  const pto::v1::Job next = storedDoorsJob(f, 2, 10);
  EXPECT_EQ(metric(f, "pto_roadmap_cache_rebases_total"), rebases);
  EXPECT_EQ(metric(f, "pto_roadmap_cache_hits_total"), hits + 1);
  EXPECT_GT(next.final().progress().vertices(), built + 1);
  ASSERT_EQ(next.final().status(), pto::v1::PLAN_STATUS_COMPLETE) << next.final().message();
  expectTreeValid(next.final().tree(), moved);
}

TEST(PlannerService, TwoConcurrentJobsOnOneSceneBothExtendItsRoadmap) {
  Fixture f;
  const pto::v1::Job first = finishedDoorsJob(f);
  const std::uint64_t built = first.final().progress().vertices();
  pto::v1::PlanRequest request;
  request.mutable_stored()->set_scene_id("doors");
  request.mutable_overrides()->set_max_iterations(300);
  request.mutable_overrides()->set_time_budget(25.0);
  pto::v1::Job a, b;
  ASSERT_TRUE(f.submit(request, a).ok());
  request.mutable_overrides()->set_seed(11);
  ASSERT_TRUE(f.submit(request, b).ok());
  a = f.waitState(a.job_id(), pto::v1::JOB_STATE_DONE);
  b = f.waitState(b.job_id(), pto::v1::JOB_STATE_DONE);
  for (const pto::v1::Job* job : {&a, &b}) {
    ASSERT_EQ(job->final().status(), pto::v1::PLAN_STATUS_COMPLETE) << job->final().message();
    EXPECT_GT(job->final().progress().vertices(), built);
    expectTreeValid(job->final().tree());
  }
  // Both started from the first job's roadmap (`built` vertices) and added their own; the one
  // that ended second could not replace the entry and merged its own vertices into it. A next
  // job replays the entry and inserts those (checked): it holds what both added.
  // Not merged again: what the entry holds already, i.e. the second's start and start views,
  // the same configurations as the first's (at most 1 + 3 doors).
  constexpr std::uint64_t kRepeats = 4;
  const std::uint64_t own_a = a.final().progress().vertices() - built;
  const std::uint64_t own_b = b.final().progress().vertices() - built;
  const std::uint64_t merged =
      metricValue(f.server().metrics().renderPrometheus(), "pto_roadmap_cache_vertices_merged_total");
  EXPECT_GE(merged + kRepeats, std::min(own_a, own_b));
  EXPECT_LE(merged, std::max(own_a, own_b));
  EXPECT_GT(merged, 100u);  // 300 samples' worth
  const pto::v1::Job next = warmDoorsJob(f, 10);
  ASSERT_EQ(next.final().status(), pto::v1::PLAN_STATUS_COMPLETE) << next.final().message();
  EXPECT_GE(next.final().progress().vertices() + kRepeats, built + own_a + own_b + 1);
  EXPECT_LE(next.final().progress().vertices(), built + own_a + own_b + 14);
  expectTreeValid(next.final().tree());
  // It replaced the entry (it started from it and added all of it): a fourth job holds all that.
  const pto::v1::Job fourth = warmDoorsJob(f, 10);
  EXPECT_GE(fourth.final().progress().vertices(), next.final().progress().vertices());
}

TEST(PlannerService, AServerKeepingOneVersionRebasesTheNextFromTheOldVersionsRoadmap) {
  // --keep-versions 1: storing version 2 drops version 1 from the registry, but PutScene read it
  // first, so version 2 still starts from version 1's cached roadmap, rebased.
  ServerOptions o = localOptions();
  o.keep_versions = 1;
  Fixture f(o);
  pto::v1::Scene moved;
  const std::uint64_t built = doorsThenAMovedWall(f, moved).final().progress().vertices();
  const pto::v1::Job on_v2 = storedDoorsJob(f, 0, 10);
  EXPECT_EQ(on_v2.scene().version(), 2);
  ASSERT_EQ(on_v2.final().status(), pto::v1::PLAN_STATUS_COMPLETE) << on_v2.final().message();
  EXPECT_GE(on_v2.final().progress().vertices(), built + 1);
  expectTreeValid(on_v2.final().tree(), moved);
  EXPECT_EQ(metric(f, "pto_roadmap_cache_rebases_total"), 1.0);
}

TEST(PlannerService, ARestartedServerRebasesANewVersionFromTheOldVersionsPersistedRoadmap) {
  // Version 1's roadmap is persisted; version 2 (a moved wall) is stored, and has no roadmap.
  ServerOptions o = localOptions();
  o.data_dir = tempDir("derive");
  pto::v1::Scene moved;
  std::uint64_t built = 0;
  {
    Fixture f(o);
    built = doorsThenAMovedWall(f, moved).final().progress().vertices();
    ASSERT_GT(built, 100u);
  }
  // After the restart the cache knows no diff: the job on version 2 reads it from the registry,
  // loads version 1's file and starts from it rebased; its tree is valid in version 2.
  {
    Fixture f(o);
    const pto::v1::Job on_v2 = storedDoorsJob(f, 2, 10);
    ASSERT_EQ(on_v2.final().status(), pto::v1::PLAN_STATUS_COMPLETE) << on_v2.final().message();
    EXPECT_GE(on_v2.final().progress().vertices(), built + 1);
    expectTreeValid(on_v2.final().tree(), moved);
    EXPECT_EQ(metric(f, "pto_roadmap_cache_rebases_total"), 1.0);
    EXPECT_EQ(metric(f, "pto_roadmap_cache_loads_total"), 1.0);
    EXPECT_EQ(metric(f, "pto_roadmap_cache_misses_total"), 0.0);
  }  // shut down first: the job's rebased roadmap is still being written after its final
  fs::remove_all(o.data_dir);
}

TEST(PlannerService, ARestartedServerOnTheSameDataDirStartsWarm) {
  ServerOptions o = localOptions();
  o.data_dir = tempDir("roadmaps");
  std::uint64_t built = 0;
  {
    Fixture f(o);
    built = finishedDoorsJob(f).final().progress().vertices();
    ASSERT_GT(built, 100u);
  }  // shut down: the entry is written before the server stops
  const std::string files = o.data_dir + "/roadmaps";
  const auto roadmapFiles = [&files] {
    std::vector<fs::path> found;  // the store's .lock aside
    for (const auto& e : fs::directory_iterator(files)) {
      if (e.path().extension() == ".roadmap") found.push_back(e.path());
    }
    return found;
  };
  ASSERT_EQ(roadmapFiles().size(), 1u);
  {
    Fixture f(o);
    // The first job on the stored version after the restart is a cache hit: the whole roadmap,
    // and its tree is valid.
    const pto::v1::Job warm = warmDoorsJob(f, 10);
    ASSERT_EQ(warm.final().status(), pto::v1::PLAN_STATUS_COMPLETE) << warm.final().message();
    EXPECT_GE(warm.final().progress().vertices(), built + 1);
    EXPECT_LE(warm.final().progress().vertices(), built + 14);
    expectTreeValid(warm.final().tree());
    // Other roadmap options: another key, no file: cold.
    EXPECT_LE(warmDoorsJob(f, 10, {{"collision_resolution", "0.02"}}).final().progress().vertices(),
              14u);
    const std::string metrics = f.server().metrics().renderPrometheus();
    EXPECT_EQ(metricValue(metrics, "pto_roadmap_cache_loads_total"), 1u) << metrics;
    EXPECT_EQ(metricValue(metrics, "pto_roadmap_cache_hits_total"), 1u) << metrics;
  }
  // Every file corrupted in its content (its header intact): refused at the first miss, removed,
  // and the job runs cold; the server keeps serving.
  for (const fs::path& file : roadmapFiles()) {
    std::string bytes = readFile(file.string());
    bytes[bytes.size() - 100] = static_cast<char>(bytes[bytes.size() - 100] ^ 0x04);
    writeFile(file.string(), bytes);
  }
  {
    Fixture f(o);
    EXPECT_LE(warmDoorsJob(f, 10).final().progress().vertices(), 14u);
    EXPECT_EQ(metricValue(f.server().metrics().renderPrometheus(),
                          "pto_roadmap_cache_load_failures_total"), 1u);
  }
  // --roadmap-cache-persist=false: nothing is read (the file the last run left stays unused).
  o.roadmap_cache_persist = false;
  Fixture off(o);
  EXPECT_LE(warmDoorsJob(off, 10).final().progress().vertices(), 14u);
}

}  // namespace
}  // namespace pto::server
