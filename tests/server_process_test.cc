// The pto-server binary as a process: started on port 0 with a data directory, driven over gRPC,
// stopped with SIGTERM while a job streams to a watcher, restarted on the same data directory.

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "grpc/health/v1/health.grpc.pb.h"
#include "pto/core/testing/tree_checker.h"
#include "pto/io/path_tree_conversion.h"
#include "pto/io/scene_conversion.h"
#include "pto/io/scene_proto_file.h"
#include "pto/v1/planner_service.grpc.pb.h"
#include "pto/v1/scene_service.grpc.pb.h"
#include "server_process.h"

namespace {

namespace fs = std::filesystem;
using pto::testing::ServerProcess;
using pto::testing::httpGet;
using pto::testing::readFile;
using std::chrono::milliseconds;


pto::v1::Scene doors() {
  return pto::io::loadSceneProtoFile(std::string(PTO_SOURCE_DIR) + "/scenes/doors.json");
}

template <typename Context>
void deadline(Context& context, milliseconds timeout = milliseconds(20000)) {
  context.set_deadline(std::chrono::system_clock::now() + timeout);
}

class ServerProcessTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("pto-process-" + std::to_string(getpid()) + "-" +
             std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
    fs::create_directories(root_);
    data_ = (root_ / "data").string();
    log_ = (root_ / "server.log").string();
  }
  void TearDown() override {
    if (HasFailure() || std::getenv("PTO_SHOW_LOG") != nullptr) std::cerr << "server log:\n" << readFile(log_);
    fs::remove_all(root_);
  }

  std::vector<std::string> flags() const {
    return {"--listen", "127.0.0.1:0", "--data-dir", data_, "--workers", "2",
            "--shutdown-grace", "0.3", "--log-format", "json"};
  }

  fs::path root_;
  std::string data_;
  std::string log_;
};

TEST_F(ServerProcessTest, ServesStopsCleanlyOnSigtermAndKeepsItsScenes) {
  std::vector<std::string> with_metrics = flags();
  with_metrics.insert(with_metrics.end(), {"--metrics-address", "127.0.0.1:0"});
  ServerProcess server(with_metrics, log_);
  const int port = server.readPort();
  ASSERT_GT(port, 0) << "pto-server did not print its port";
  const int metrics_port = server.readMetricsPort();
  ASSERT_GT(metrics_port, 0) << "pto-server did not print its metrics port";
  auto channel = grpc::CreateChannel("127.0.0.1:" + std::to_string(port),
                                     grpc::InsecureChannelCredentials());
  auto scenes = pto::v1::SceneService::NewStub(channel);
  auto planner = pto::v1::PlannerService::NewStub(channel);

  {
    grpc::ClientContext context;
    deadline(context);
    pto::v1::PutSceneRequest put;
    put.set_scene_id("doors");
    *put.mutable_scene() = doors();
    pto::v1::SceneInfo info;
    const grpc::Status status = scenes->PutScene(&context, put, &info);
    ASSERT_TRUE(status.ok()) << status.error_message();
    EXPECT_EQ(info.version(), 1);
  }
  {
    // A short plan on the stored scene runs to the end.
    grpc::ClientContext context;
    deadline(context);
    pto::v1::PlanRequest request;
    request.mutable_stored()->set_scene_id("doors");
    request.mutable_overrides()->set_max_iterations(300);
    auto reader = planner->Plan(&context, request);
    pto::v1::PlanUpdate update, last;
    int improvements = 0;
    while (reader->Read(&update)) {
      improvements += update.has_improvement();
      last = update;
    }
    ASSERT_TRUE(reader->Finish().ok());
    EXPECT_GE(improvements, 1);
    EXPECT_EQ(last.final().status(), pto::v1::PLAN_STATUS_COMPLETE);
  }

  // A long job with a watcher, then SIGTERM: the watcher gets the final message, exit 0.
  pto::v1::PlanRequest endless;
  endless.mutable_stored()->set_scene_id("doors");
  endless.mutable_overrides()->set_time_budget(60.0);
  pto::v1::Job job;
  {
    grpc::ClientContext context;
    deadline(context);
    ASSERT_TRUE(planner->SubmitPlan(&context, endless, &job).ok());
  }
  grpc::ClientContext watch_context;
  deadline(watch_context);
  pto::v1::JobRequest watch;
  watch.set_job_id(job.job_id());
  auto watcher = planner->WatchJob(&watch_context, watch);
  pto::v1::PlanUpdate update;
  ASSERT_TRUE(watcher->Read(&update));

  // The metrics endpoint counts what happened so far. The finished Plan stream leaves the
  // active-streams gauge when gRPC calls its OnDone, which may come a moment after the client
  // saw Finish(), and a loaded machine may show the watched job as queued for a moment, so the
  // gauges are read until they settle (at most 5 s).
  auto settled = [](const std::string& m) {
    return m.find("pto_active_streams 1\n") != std::string::npos &&
           m.find("pto_jobs{state=\"running\"} 1\n") != std::string::npos &&
           m.find("pto_jobs_finished_total{state=\"done\"} 1\n") != std::string::npos;
  };
  std::string metrics = httpGet(metrics_port, "/metrics");
  for (int i = 0; i < 100 && !settled(metrics); ++i) {
    usleep(50 * 1000);
    metrics = httpGet(metrics_port, "/metrics");
  }
  EXPECT_NE(metrics.find("200 OK"), std::string::npos) << metrics;
  EXPECT_NE(metrics.find("pto_scenes_stored 1"), std::string::npos) << metrics;
  EXPECT_NE(metrics.find("pto_jobs_submitted_total 2"), std::string::npos) << metrics;
  EXPECT_NE(metrics.find("pto_jobs{state=\"running\"} 1"), std::string::npos) << metrics;
  EXPECT_NE(metrics.find("pto_jobs_finished_total{state=\"done\"} 1"), std::string::npos) << metrics;
  EXPECT_NE(metrics.find("pto_active_streams 1"), std::string::npos) << metrics;

  const auto sent = std::chrono::steady_clock::now();
  const int code = server.stop(SIGTERM, milliseconds(10000));
  pto::v1::PlanUpdate last;
  while (watcher->Read(&update)) last = update;
  EXPECT_TRUE(watcher->Finish().ok());
  EXPECT_EQ(code, 0) << "pto-server's exit status after SIGTERM";
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - sent).count(), 5.0);
  ASSERT_TRUE(last.has_final());
  EXPECT_EQ(last.final().status(), pto::v1::PLAN_STATUS_CANCELLED);
  EXPECT_EQ(last.final().message(), "the server is shutting down");

  // The log is JSON lines with the job's events.
  const std::string log = readFile(log_);
  EXPECT_NE(log.find("\"msg\":\"event=job_submitted job=" + job.job_id()), std::string::npos);
  EXPECT_NE(log.find("\"msg\":\"event=job_finished job=" + job.job_id() + " state=cancelled"),
            std::string::npos);
  EXPECT_NE(log.find("event=server_stopped"), std::string::npos);

  // The data directory holds the scene; a restarted server serves it.
  bool stored = false;
  for (const auto& entry : fs::recursive_directory_iterator(data_)) {
    stored = stored || entry.path().filename().string().find("doors") != std::string::npos;
  }
  EXPECT_TRUE(stored) << "no file for scene 'doors' under " << data_;
  ServerProcess again(flags(), log_);
  const int port2 = again.readPort();
  ASSERT_GT(port2, 0);
  auto scenes2 = pto::v1::SceneService::NewStub(grpc::CreateChannel(
      "127.0.0.1:" + std::to_string(port2), grpc::InsecureChannelCredentials()));
  grpc::ClientContext context;
  deadline(context);
  pto::v1::GetSceneRequest get;
  get.set_scene_id("doors");
  pto::v1::GetSceneResponse got;
  ASSERT_TRUE(scenes2->GetScene(&context, get, &got).ok());
  EXPECT_EQ(got.info().version(), 1);
  auto health = grpc::health::v1::Health::NewStub(grpc::CreateChannel(
      "127.0.0.1:" + std::to_string(port2), grpc::InsecureChannelCredentials()));
  grpc::ClientContext hc;
  deadline(hc);
  grpc::health::v1::HealthCheckResponse hr;
  ASSERT_TRUE(health->Check(&hc, grpc::health::v1::HealthCheckRequest{}, &hr).ok());
  EXPECT_EQ(hr.status(), grpc::health::v1::HealthCheckResponse::SERVING);
  EXPECT_EQ(again.stop(SIGINT, milliseconds(10000)), 0);
}

// The final message of a Plan call on stored doors version 1 with `iterations` samples.
pto::v1::PlanUpdate planStoredDoors(pto::v1::PlannerService::Stub& planner, std::uint64_t iterations) {
  grpc::ClientContext context;
  deadline(context, milliseconds(60000));
  pto::v1::PlanRequest request;
  request.mutable_stored()->set_scene_id("doors");
  request.mutable_stored()->set_version(1);
  request.mutable_overrides()->set_max_iterations(iterations);
  request.mutable_overrides()->set_time_budget(25.0);
  auto reader = planner.Plan(&context, request);
  pto::v1::PlanUpdate update, last;
  while (reader->Read(&update)) last = update;
  EXPECT_TRUE(reader->Finish().ok());
  return last;
}

TEST_F(ServerProcessTest, ARestartedProcessStartsTheFirstJobFromItsPersistedRoadmap) {
  std::uint64_t built = 0;
  {
    ServerProcess server(flags(), log_);
    const int port = server.readPort();
    ASSERT_GT(port, 0);
    auto channel = grpc::CreateChannel("127.0.0.1:" + std::to_string(port),
                                       grpc::InsecureChannelCredentials());
    grpc::ClientContext context;
    deadline(context);
    pto::v1::PutSceneRequest put;
    put.set_scene_id("doors");
    *put.mutable_scene() = doors();
    pto::v1::SceneInfo info;
    ASSERT_TRUE(pto::v1::SceneService::NewStub(channel)->PutScene(&context, put, &info).ok());
    const pto::v1::PlanUpdate first = planStoredDoors(*pto::v1::PlannerService::NewStub(channel), 1500);
    ASSERT_TRUE(first.has_final());
    built = first.final().progress().vertices();
    ASSERT_GT(built, 100u);
    EXPECT_EQ(server.stop(SIGTERM, milliseconds(10000)), 0);
  }
  std::size_t roadmap_files = 0;  // the store's .lock aside
  for (const auto& e : fs::directory_iterator(data_ + "/roadmaps")) {
    roadmap_files += e.path().extension() == ".roadmap" ? 1 : 0;
  }
  ASSERT_EQ(roadmap_files, 1u);
  ServerProcess again(flags(), log_);
  const int port = again.readPort();
  ASSERT_GT(port, 0);
  auto planner = pto::v1::PlannerService::NewStub(grpc::CreateChannel(
      "127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials()));
  // The first job after the restart starts from the whole roadmap the last run left (a hit),
  // and its tree is accepted by the exact tree checker.
  const pto::v1::PlanUpdate warm = planStoredDoors(*planner, 10);
  ASSERT_TRUE(warm.has_final());
  ASSERT_EQ(warm.final().status(), pto::v1::PLAN_STATUS_COMPLETE) << warm.final().message();
  EXPECT_GE(warm.final().progress().vertices(), built + 1);
  EXPECT_LE(warm.final().progress().vertices(), built + 14);
  const auto problem = pto::core::Problem::create(pto::io::sceneFromProto(doors()));
  for (const auto& p : pto::core::TreeChecker(problem).check(pto::io::pathTreeFromProto(warm.final().tree()))) {
    ADD_FAILURE() << p;
  }
  EXPECT_EQ(again.stop(SIGTERM, milliseconds(10000)), 0);
  EXPECT_NE(readFile(log_).find("event=roadmap_cache_hit"), std::string::npos);
}

TEST_F(ServerProcessTest, BadFlagsExitWithUsageErrorsNamingTheFlag) {
  for (const auto& [flag, value] : std::vector<std::pair<std::string, std::string>>{
           {"--workers", "-3"}, {"--max-message-mb", "0"}, {"--log-format", "xml"}}) {
    SCOPED_TRACE(flag);
    fs::remove(log_);
    ServerProcess server({"--listen", "127.0.0.1:0", flag, value}, log_);
    EXPECT_EQ(server.wait(), 2);
    EXPECT_NE(readFile(log_).find(flag), std::string::npos) << readFile(log_);
  }
  // --roadmap-dir without a scene store that outlives a restart: exit 2 naming it.
  fs::remove(log_);
  ServerProcess alone({"--listen", "127.0.0.1:0", "--roadmap-dir", data_ + "/r"}, log_);
  EXPECT_EQ(alone.wait(), 2);
  EXPECT_NE(readFile(log_).find("--roadmap-dir: requires --data-dir or --database-url"),
            std::string::npos) << readFile(log_);
  EXPECT_FALSE(fs::exists(data_ + "/r"));
  // An address it cannot listen on: exit 1 naming --listen.
  fs::remove(log_);
  ServerProcess server({"--listen", "256.0.0.1:1"}, log_);
  EXPECT_EQ(server.wait(), 1);
  EXPECT_NE(readFile(log_).find("--listen"), std::string::npos) << readFile(log_);
  // A roadmap directory it cannot use (a file is in the way): exit 1 naming --roadmap-dir.
  fs::create_directories(data_);
  std::ofstream(data_ + "/a-file") << "not a directory";
  fs::remove(log_);
  ServerProcess blocked(
      {"--listen", "127.0.0.1:0", "--data-dir", data_, "--roadmap-dir", data_ + "/a-file"}, log_);
  EXPECT_EQ(blocked.wait(), 1);
  EXPECT_NE(readFile(log_).find("--roadmap-dir: cannot create directory " + data_ + "/a-file"),
            std::string::npos) << readFile(log_);
}

// Sends `wire` as the request of `method` (no parsing on the client), with an "authorization"
// header unless `authorization` is empty, and reads the reply or stream to its end; the status.
grpc::Status rawCall(const std::shared_ptr<grpc::Channel>& channel, const std::string& method,
                     const std::string& wire, const std::string& authorization) {
  grpc::GenericStub generic(channel);
  grpc::ClientContext context;
  deadline(context);
  if (!authorization.empty()) context.AddMetadata("authorization", authorization);
  grpc::CompletionQueue cq;
  std::unique_ptr<grpc::GenericClientAsyncReaderWriter> call =
      generic.PrepareCall(&context, method, &cq);
  void* tag = nullptr;
  bool ok = false;
  const auto step = [&] { return cq.Next(&tag, &ok) && ok; };
  call->StartCall(nullptr);
  step();
  grpc::Slice slice(wire);
  grpc::ByteBuffer request(&slice, 1);
  call->WriteLast(request, grpc::WriteOptions(), nullptr);
  step();
  grpc::ByteBuffer reply;
  do {
    call->Read(&reply, nullptr);
  } while (step());
  grpc::Status status;
  call->Finish(&status, nullptr);
  step();
  return status;
}

TEST_F(ServerProcessTest, AnUnparseableRequestIsAnsweredAndProtobufsComplaintIsInTheLogFormat) {
  ServerProcess server(flags(), log_);
  const int port = server.readPort();
  ASSERT_GT(port, 0);
  auto channel = grpc::CreateChannel("127.0.0.1:" + std::to_string(port),
                                     grpc::InsecureChannelCredentials());
  // PlanRequest{label: "\xff\xfe"}: field 5, length 2, not UTF-8.
  const grpc::Status status =
      rawCall(channel, "/pto.v1.PlannerService/SubmitPlan", std::string("\x2a\x02\xff\xfe", 4), "");
  std::cerr << "unparseable request: " << status.error_code() << " '" << status.error_message()
            << "'\n";
  // The services parse their requests themselves (server/wire_call.h): INVALID_ARGUMENT.
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(status.error_message().rfind("request: not a valid pto.v1.PlanRequest", 0), 0u)
      << status.error_message();
  // The server goes on.
  auto health = grpc::health::v1::Health::NewStub(channel);
  grpc::ClientContext context;
  deadline(context);
  grpc::health::v1::HealthCheckRequest hq;
  grpc::health::v1::HealthCheckResponse hr;
  EXPECT_TRUE(health->Check(&context, hq, &hr).ok());
  EXPECT_EQ(server.stop(SIGTERM, milliseconds(10000)), 0);
  const std::string log = readFile(log_);
  EXPECT_EQ(log.find("[libprotobuf"), std::string::npos) << log;
  EXPECT_NE(log.find("event=protobuf_log"), std::string::npos) << log;
  // protobuf's lines are JSON objects like the server's own (--log-format json).
  std::size_t start = 0;
  while (start < log.size()) {
    const std::size_t end = log.find('\n', start);
    const std::string line = log.substr(start, end - start);
    if (line.find("protobuf") != std::string::npos) {
      EXPECT_EQ(line.front(), '{') << line;
    }
    if (end == std::string::npos) break;
    start = end + 1;
  }
}

}  // namespace

// With bearer tokens, the token is checked before the request is parsed: 30 MB that are no
// protobuf message at all are refused UNAUTHENTICATED without a token (had the server parsed them
// first, the answer would be the parse error), and only with a valid token does the parse fail.
TEST_F(ServerProcessTest, WithTokensAnUnauthenticatedRequestIsRefusedBeforeItIsParsed) {
  std::ofstream(root_ / "tokens") << "robot-token\n";
  std::vector<std::string> with_tokens = flags();
  with_tokens.insert(with_tokens.end(), {"--token-file", (root_ / "tokens").string()});
  ServerProcess server(with_tokens, log_);
  const int port = server.readPort();
  ASSERT_GT(port, 0);
  auto channel = grpc::CreateChannel("127.0.0.1:" + std::to_string(port),
                                     grpc::InsecureChannelCredentials());
  // Tag 0 is invalid in every protobuf message: these bytes parse as no message.
  const std::string garbage(std::size_t{30} << 20, '\0');
  for (const char* method : {"/pto.v1.PlannerService/SubmitPlan", "/pto.v1.PlannerService/Plan",
                             "/pto.v1.SceneService/PutScene", "/pto.v1.PlannerService/GetJob"}) {
    SCOPED_TRACE(method);
    const grpc::Status refused = rawCall(channel, method, garbage, "");
    EXPECT_EQ(refused.error_code(), grpc::StatusCode::UNAUTHENTICATED) << refused.error_message();
    const grpc::Status parsed = rawCall(channel, method, garbage, "Bearer robot-token");
    EXPECT_EQ(parsed.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << parsed.error_message();
    EXPECT_EQ(parsed.error_message().rfind("request: not a valid pto.v1.", 0), 0u)
        << parsed.error_message();
  }
  EXPECT_EQ(server.stop(SIGTERM, milliseconds(10000)), 0);
}
