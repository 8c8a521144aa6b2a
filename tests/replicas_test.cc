// Three pto-server processes on one PostgreSQL database (a throwaway cluster on a free loopback
// port, removed afterwards): scenes and jobs shared, any replica answering for any job, SIGKILL
// of the replica running a job, many tiny jobs through kills and restarts, and the database
// restarted under load. Skipped where postgresql-15 is not installed.

#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <google/protobuf/util/json_util.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "pto/client/pto_client.h"
#include "pto/core/testing/tree_checker.h"
#include "pto/io/path_tree_conversion.h"
#include "pto/io/scene_conversion.h"
#include "pto/io/scene_proto_file.h"
#include "pto/server/postgres_connection.h"
#include "pto/server/testing/postgres_cluster.h"
#include "pto/v1/planner_service.grpc.pb.h"
#include "pto/v1/scene_service.grpc.pb.h"
#include "server_process.h"

// After Eigen (the tree checker's headers): it brings resolv.h, whose `_res` macro breaks them.
#include <httplib.h>

namespace {

using pto::server::PostgresConnection;
using pto::server::testing::PostgresCluster;
using pto::testing::readFile;
using pto::testing::ServerProcess;
using std::chrono::milliseconds;

const std::string kScenes = std::string(PTO_SOURCE_DIR) + "/scenes/";

struct Replica {
  std::unique_ptr<ServerProcess> process;
  int port = 0;
  int metrics_port = 0;  ///< with --metrics-address
  int web_port = 0;  ///< with --web-address
  std::string replica_id;
  std::unique_ptr<pto::v1::PlannerService::Stub> planner;
  std::unique_ptr<pto::v1::SceneService::Stub> scenes;
};

void deadline(grpc::ClientContext& context, milliseconds timeout = milliseconds(20000)) {
  context.set_deadline(std::chrono::system_clock::now() + timeout);
}

class ReplicasTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { cluster_ = new PostgresCluster(); }
  static void TearDownTestSuite() {
    delete cluster_;
    cluster_ = nullptr;
  }

  void SetUp() override {
    if (!cluster_->available()) GTEST_SKIP() << "no PostgreSQL: " << cluster_->error();
    const std::string name =
        std::string("t_") + ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::string lower;
    for (const char c : name) lower += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    url_ = cluster_->freshDatabase(lower);
    ASSERT_FALSE(url_.empty());
    log_ = "/tmp/pto-replicas-" + std::to_string(::getpid()) + "-" + lower + ".log";
  }
  void TearDown() override {
    replicas_.clear();
    if (HasFailure()) std::cerr << "servers' log:\n" << readFile(log_);
    std::remove(log_.c_str());
    if (!log_.empty()) std::filesystem::remove_all(roadmapDir());
  }

  /// A --roadmap-dir of this test's own (removed after it).
  std::string roadmapDir() const { return log_ + ".roadmaps"; }

  /// A replica's flags: one worker, a 1 s lease, and `extra`.
  std::vector<std::string> flags(const std::vector<std::string>& extra) const {
    std::vector<std::string> flags = {"--listen",       "127.0.0.1:0", "--database-url", url_,
                                      "--workers",      "1",           "--lease-seconds", "1",
                                      "--shutdown-grace", "0.2",       "--log-level",    "warn",
                                      "--max-queued",   "1000"};
    flags.insert(flags.end(), extra.begin(), extra.end());
    return flags;
  }

  /// Starts replica `i` (again, after a kill) with flags(extra).
  void start(std::size_t i, std::vector<std::string> extra = {}) {
    if (replicas_.size() <= i) replicas_.resize(i + 1);
    Replica& r = replicas_[i];
    r.process = std::make_unique<ServerProcess>(flags(extra), log_);
    const int port = r.process->readPort();
    r.port = port;
    ASSERT_GT(port, 0) << "replica " << i << " did not start";
    if (std::find(extra.begin(), extra.end(), "--metrics-address") != extra.end()) {
      r.metrics_port = r.process->readMetricsPort();
      ASSERT_GT(r.metrics_port, 0) << "replica " << i << " has no metrics endpoint";
    }
    if (std::find(extra.begin(), extra.end(), "--web-address") != extra.end()) {
      r.web_port = r.process->readWebPort();
      ASSERT_GT(r.web_port, 0) << "replica " << i << " has no web view";
    }
    auto channel = grpc::CreateChannel("127.0.0.1:" + std::to_string(port),
                                       grpc::InsecureChannelCredentials());
    r.planner = pto::v1::PlannerService::NewStub(channel);
    r.scenes = pto::v1::SceneService::NewStub(channel);
    grpc::ClientContext context;
    deadline(context);
    pto::v1::ServerInfo info;
    ASSERT_TRUE(r.planner->GetServerInfo(&context, {}, &info).ok());
    ASSERT_TRUE(info.features().shared_jobs());
    r.replica_id = info.replica_id();
  }

  void kill(std::size_t i) {
    EXPECT_EQ(replicas_[i].process->stop(SIGKILL, milliseconds(5000)), 128 + SIGKILL);
    replicas_[i].process.reset();
  }

  pto::v1::PlannerService::Stub& planner(std::size_t i) { return *replicas_[i].planner; }

  void putDoors(std::size_t i) { putDoors(i, pto::io::loadSceneProtoFile(kScenes + "doors.json")); }
  void putDoors(std::size_t i, const pto::v1::Scene& scene) {
    grpc::ClientContext context;
    deadline(context);
    pto::v1::PutSceneRequest put;
    put.set_scene_id("doors");
    *put.mutable_scene() = scene;
    pto::v1::SceneInfo info;
    ASSERT_TRUE(replicas_[i].scenes->PutScene(&context, put, &info).ok());
  }

  /// A counter of replica `i`'s metrics endpoint (--metrics-address), -1 when absent.
  double metric(std::size_t i, const std::string& name) {
    const std::string text = pto::testing::httpGet(replicas_[i].metrics_port, "/metrics");
    const std::size_t at = text.find("\n" + name + " ");
    if (at == std::string::npos) return -1;
    return std::stod(text.substr(at + name.size() + 2));
  }

  /// Runs `request` as a Plan call on replica `i` (so `i` runs the job); the update with the
  /// final message (and the job id), if the call ended OK after one.
  std::optional<pto::v1::PlanUpdate> planOn(std::size_t i, const pto::v1::PlanRequest& request) {
    grpc::ClientContext context;
    deadline(context);
    auto reader = planner(i).Plan(&context, request);
    pto::v1::PlanUpdate update;
    std::optional<pto::v1::PlanUpdate> last;
    while (reader->Read(&update)) {
      if (update.has_final()) last = update;
    }
    const grpc::Status status = reader->Finish();
    EXPECT_TRUE(status.ok()) << status.error_message();
    if (!status.ok()) return std::nullopt;
    return last;
  }

  /// A request on the stored doors scene, capped by iterations (or planning until cancelled).
  static pto::v1::PlanRequest doors(std::uint64_t iterations, double seconds = 0) {
    pto::v1::PlanRequest request;
    request.mutable_stored()->set_scene_id("doors");
    request.mutable_overrides()->set_max_iterations(iterations);
    request.mutable_overrides()->set_time_budget(seconds);
    request.mutable_overrides()->set_seed(7);
    return request;
  }

  grpc::Status submit(std::size_t i, const pto::v1::PlanRequest& request, pto::v1::Job& job) {
    grpc::ClientContext context;
    deadline(context, milliseconds(5000));
    return planner(i).SubmitPlan(&context, request, &job);
  }

  pto::v1::Job get(std::size_t i, const std::string& id) {
    grpc::ClientContext context;
    deadline(context);
    pto::v1::JobRequest request;
    request.set_job_id(id);
    request.set_include_tree(false);
    pto::v1::Job job;
    const grpc::Status status = planner(i).GetJob(&context, request, &job);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return job;
  }

  /// The job's row: owner, attempt, finishes, state.
  std::map<std::string, std::string> row(const std::string& id) {
    PostgresConnection db(url_);
    auto rows = db.run(
        "SELECT coalesce(owner, ''), attempt, finishes, state FROM pto_jobs WHERE id = $1",
        {pto::server::PgParam::text(id)});
    if (!rows || rows->size() == 0) return {};
    return {{"owner", rows->text(0, 0)},
            {"attempt", rows->text(0, 1)},
            {"finishes", rows->text(0, 2)},
            {"state", rows->text(0, 3)}};
  }

  /// Polls the row until `state` (10 s at most).
  bool waitRow(const std::string& id, const std::string& state) {
    const auto end = std::chrono::steady_clock::now() + milliseconds(10000);
    while (std::chrono::steady_clock::now() < end) {
      if (row(id)["state"] == state) return true;
      std::this_thread::sleep_for(milliseconds(20));
    }
    return false;
  }

  std::size_t replicaRunning(const std::string& id) {
    const std::string owner = row(id)["owner"];
    for (std::size_t i = 0; i < replicas_.size(); ++i) {
      if (replicas_[i].process && replicas_[i].replica_id == owner) return i;
    }
    return replicas_.size();
  }

  static PostgresCluster* cluster_;
  std::string url_;
  std::string log_;
  std::vector<Replica> replicas_;
};

PostgresCluster* ReplicasTest::cluster_ = nullptr;

/// A WatchJob stream read on its own thread: every message, and the status at the end.
class Watch {
 public:
  Watch(pto::v1::PlannerService::Stub& stub, const std::string& id) {
    deadline(context_, milliseconds(30000));
    pto::v1::JobRequest request;
    request.set_job_id(id);
    reader_ = stub.WatchJob(&context_, request);
    thread_ = std::thread([this] {
      pto::v1::PlanUpdate update;
      while (reader_->Read(&update)) {
        const std::lock_guard<std::mutex> lock(mutex_);
        updates_.push_back(update);
      }
      status_ = reader_->Finish();
    });
  }
  ~Watch() {
    context_.TryCancel();
    if (thread_.joinable()) thread_.join();
  }
  /// Joins the stream; its status.
  grpc::Status finish() {
    thread_.join();
    return status_;
  }
  std::size_t count() {
    const std::lock_guard<std::mutex> lock(mutex_);
    return updates_.size();
  }
  /// The final message, if one came.
  std::optional<pto::v1::PlanFinal> final() {
    const std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& u : updates_) {
      if (u.has_final()) return u.final();
    }
    return std::nullopt;
  }
  std::size_t improvements() {
    const std::lock_guard<std::mutex> lock(mutex_);
    std::size_t n = 0;
    for (const auto& u : updates_) n += u.has_improvement() ? 1 : 0;
    return n;
  }

 private:
  grpc::ClientContext context_;
  std::unique_ptr<grpc::ClientReader<pto::v1::PlanUpdate>> reader_;
  std::thread thread_;
  std::mutex mutex_;
  std::vector<pto::v1::PlanUpdate> updates_;
  grpc::Status status_;
};

bool waitFor(const std::function<bool()>& condition, milliseconds timeout = milliseconds(10000)) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (condition()) return true;
    std::this_thread::sleep_for(milliseconds(20));
  }
  return condition();
}

TEST_F(ReplicasTest, ASceneStoredThroughOneReplicaIsPlannedThroughAnother) {
  start(0);
  start(1);
  putDoors(0);
  const std::optional<pto::v1::PlanUpdate> last = planOn(1, doors(300));
  ASSERT_TRUE(last.has_value());
  EXPECT_EQ(last->final().progress().iterations(), 300u);
  // The job is a row: replica 0 answers for it (once the owner's writer stored the final, which
  // follows the stream's final message by one write).
  ASSERT_TRUE(waitRow(last->job_id(), "done"));
  const pto::v1::Job job = get(0, last->job_id());
  EXPECT_EQ(job.state(), pto::v1::JOB_STATE_DONE);
  EXPECT_EQ(job.scene().version(), 1);
  EXPECT_EQ(row(last->job_id())["finishes"], "1");
}

TEST_F(ReplicasTest, AJobOnAVersionStoredThroughAnotherReplicaIsRebasedFromItsOwnRoadmap) {
  // B plans version 1 and holds its roadmap; version 2 (a wall moved) is stored through A.
  start(0, {"--metrics-address", "127.0.0.1:0"});  // B
  start(1);                                         // A
  putDoors(0);
  const std::optional<pto::v1::PlanUpdate> on_v1 = planOn(0, doors(500));
  ASSERT_TRUE(on_v1.has_value());
  const std::uint64_t built = on_v1->final().progress().vertices();
  ASSERT_GT(built, 100u);
  pto::v1::Scene moved = pto::io::loadSceneProtoFile(kScenes + "doors.json");
  moved.mutable_obstacles(0)->mutable_pose()->mutable_position()->set_x(2.0);
  putDoors(1, moved);
  // B's job on version 2 reads the diff from the database and starts from its own roadmap of
  // version 1, rebased: all of it, and 10 samples more at most (and the start and its views).
  const std::optional<pto::v1::PlanUpdate> last = planOn(0, doors(10));
  ASSERT_TRUE(last.has_value());
  const pto::v1::PlanFinal& on_v2 = last->final();
  EXPECT_EQ(on_v2.status(), pto::v1::PLAN_STATUS_COMPLETE) << on_v2.message();
  EXPECT_GE(on_v2.progress().vertices(), built + 1);
  EXPECT_LE(on_v2.progress().vertices(), built + 14);
  const auto problem = pto::core::Problem::create(pto::io::sceneFromProto(moved));
  const pto::core::PathTree tree = pto::io::pathTreeFromProto(on_v2.tree());
  for (const auto& p : pto::core::TreeChecker(problem).check(tree)) ADD_FAILURE() << p;
  EXPECT_EQ(metric(0, "pto_roadmap_cache_rebases_total"), 1.0);
  EXPECT_EQ(metric(0, "pto_roadmap_cache_misses_total"), 1.0);  // version 1's first job
}

/// The final message of a Plan call through `stub`.
pto::v1::PlanFinal planned(pto::v1::PlannerService::Stub& stub, const pto::v1::PlanRequest& request) {
  grpc::ClientContext context;
  deadline(context);
  auto reader = stub.Plan(&context, request);
  pto::v1::PlanUpdate update;
  pto::v1::PlanFinal final;
  while (reader->Read(&update)) {
    if (update.has_final()) final = update.final();
  }
  const grpc::Status status = reader->Finish();
  EXPECT_TRUE(status.ok()) << status.error_message();
  return final;
}

TEST_F(ReplicasTest, AReplicaIsWarmAfterARestartOnItsRoadmapDirNoOtherMayShare) {
  const std::string dir = roadmapDir();
  start(0, {"--roadmap-dir", dir});
  putDoors(0);
  const pto::v1::PlanFinal cold = planned(planner(0), doors(300));
  const std::uint64_t built = cold.progress().vertices();
  ASSERT_GT(built, 100u);
  // SIGTERM: the server waits for the roadmap file's writer before it exits.
  ASSERT_EQ(replicas_[0].process->stop(SIGTERM, milliseconds(10000)), 0);
  std::size_t files = 0;
  std::error_code error;
  for (const auto& e : std::filesystem::directory_iterator(dir, error)) {
    files += e.path().extension() == ".roadmap" ? 1 : 0;
  }
  ASSERT_EQ(files, 1u);

  start(0, {"--roadmap-dir", dir, "--metrics-address", "127.0.0.1:0"});
  // The restarted replica's first job on the stored version starts from the file's roadmap:
  // a hit holding all of it (the file names the digest the database has for the version).
  const pto::v1::PlanFinal warm = planned(planner(0), doors(10));
  EXPECT_EQ(warm.status(), pto::v1::PLAN_STATUS_COMPLETE) << warm.message();
  EXPECT_GE(warm.progress().vertices(), built + 1);
  EXPECT_EQ(metric(0, "pto_roadmap_cache_loads_total"), 1.0);
  EXPECT_EQ(metric(0, "pto_roadmap_cache_hits_total"), 1.0);

  // A second replica on the same directory is refused at start, naming the flag.
  ServerProcess second(flags({"--roadmap-dir", dir}), log_);  // killed when destroyed
  ASSERT_EQ(second.readPort(), 0) << "a second replica started on " << dir;
  EXPECT_EQ(second.wait(), 1);
  EXPECT_NE(readFile(log_).find("--roadmap-dir: directory " + dir + " is in use by another"),
            std::string::npos);
}

TEST_F(ReplicasTest, AJobSubmittedThroughAIsWatchedThroughBAndCAndCancelledThroughC) {

  for (std::size_t i = 0; i < 3; ++i) start(i);
  putDoors(0);
  pto::v1::Job job;
  ASSERT_TRUE(submit(0, doors(0, 60), job).ok());  // plans until cancelled
  ASSERT_TRUE(waitRow(job.job_id(), "running"));
  const std::size_t owner = replicaRunning(job.job_id());
  ASSERT_LT(owner, 3u);
  Watch b(planner(1), job.job_id());
  Watch c(planner(2), job.job_id());
  // Both see the job run (its state, then progress or trees through the database).
  ASSERT_TRUE(waitFor([&] { return b.count() >= 2 && c.count() >= 2; }))
      << b.count() << " and " << c.count() << " messages";
  grpc::ClientContext context;
  deadline(context);
  pto::v1::JobRequest cancel;
  cancel.set_job_id(job.job_id());
  pto::v1::Job cancelled;
  ASSERT_TRUE(planner(2).CancelJob(&context, cancel, &cancelled).ok());
  EXPECT_EQ(cancelled.state(), pto::v1::JOB_STATE_CANCELLED);
  for (Watch* w : {&b, &c}) {
    EXPECT_TRUE(w->finish().ok());
    ASSERT_TRUE(w->final().has_value());
    EXPECT_EQ(w->final()->status(), pto::v1::PLAN_STATUS_CANCELLED);
  }
  EXPECT_EQ(get(1, job.job_id()).state(), pto::v1::JOB_STATE_CANCELLED);
  EXPECT_EQ(row(job.job_id())["finishes"], "1");
  // ListJobs on any replica lists it.
  grpc::ClientContext list_context;
  deadline(list_context);
  pto::v1::ListJobsRequest list;
  list.set_state(pto::v1::JOB_STATE_CANCELLED);
  pto::v1::ListJobsResponse listed;
  ASSERT_TRUE(planner((owner + 1) % 3).ListJobs(&list_context, list, &listed).ok());
  ASSERT_EQ(listed.jobs_size(), 1);
  EXPECT_EQ(listed.jobs(0).job_id(), job.job_id());
}

// The web view of either replica is the cluster's: a job submitted through A's page is a row
// (listed, read, its tree and scene shown, and cancelled through B's page); only its live events
// stay with the replica that runs it.
TEST_F(ReplicasTest, EitherReplicasWebViewListsShowsAndCancelsTheClustersJobs) {
  for (std::size_t i = 0; i < 2; ++i) start(i, {"--web-address", "127.0.0.1:0"});
  putDoors(0);
  httplib::Client a("127.0.0.1", replicas_[0].web_port), b("127.0.0.1", replicas_[1].web_port);
  for (httplib::Client* web : {&a, &b}) web->set_read_timeout(10, 0);
  auto parsed = [](const std::string& json, google::protobuf::Message& m) {
    EXPECT_TRUE(google::protobuf::util::JsonStringToMessage(json, &m).ok()) << json;
  };
  auto posted = a.Post("/api/jobs",
                       R"({"stored": {"scene_id": "doors"}, "label": "from-the-web-a",)"
                       R"( "overrides": {"time_budget": 60, "seed": 7}})",
                       "application/json");
  ASSERT_TRUE(posted);
  ASSERT_EQ(posted->status, 201) << posted->body;
  pto::v1::Job job;
  parsed(posted->body, job);
  const std::string id = job.job_id();
  ASSERT_FALSE(row(id).empty()) << "the web view's job is no row";
  EXPECT_EQ(replicaRunning(id), 0u);  // submitted through A, run there
  // B lists it (the label filter matches a part of the label, as on a single server).
  auto listed = b.Get("/api/jobs?label=web-a");
  ASSERT_TRUE(listed);
  ASSERT_EQ(listed->status, 200) << listed->body;
  pto::v1::ListJobsResponse list;
  parsed(listed->body, list);
  ASSERT_EQ(list.jobs_size(), 1);
  EXPECT_EQ(list.jobs(0).job_id(), id);
  // B reads the job and, once A stored one, its tree; and the scene it plans on.
  ASSERT_TRUE(waitFor([&] {
    auto tree = b.Get("/api/jobs/" + id + "/tree");
    return tree && tree->status == 200;
  }));
  auto got = b.Get("/api/jobs/" + id);
  ASSERT_TRUE(got);
  ASSERT_EQ(got->status, 200) << got->body;
  pto::v1::Job read;
  parsed(got->body, read);
  EXPECT_EQ(read.job_id(), id);
  EXPECT_TRUE(read.has_best());
  auto scene = b.Get("/api/jobs/" + id + "/scene");
  ASSERT_TRUE(scene);
  ASSERT_EQ(scene->status, 200) << scene->body;
  pto::v1::GetSceneResponse shown;
  parsed(scene->body, shown);
  EXPECT_EQ(shown.info().scene_id(), "doors");
  EXPECT_EQ(shown.scene().objects_size(), 3);
  // The live events are A's to serve; B names why it does not.
  auto events = b.Get("/api/jobs/" + id + "/events");
  ASSERT_TRUE(events);
  EXPECT_EQ(events->status, 404);
  EXPECT_NE(events->body.find("on this replica"), std::string::npos) << events->body;
  // B cancels it: A's run stops and the row ends cancelled, once.
  auto cancelled = b.Post("/api/jobs/" + id + "/cancel", "", "application/json");
  ASSERT_TRUE(cancelled);
  EXPECT_EQ(cancelled->status, 200) << cancelled->body;
  ASSERT_TRUE(waitRow(id, "cancelled"));
  EXPECT_EQ(row(id)["finishes"], "1");
  // Unknown jobs are still 404 through the store, naming the field.
  auto unknown = b.Get("/api/jobs/no-such-job");
  ASSERT_TRUE(unknown);
  EXPECT_EQ(unknown->status, 404);
  EXPECT_NE(unknown->body.find("job_id"), std::string::npos) << unknown->body;
}

TEST_F(ReplicasTest, AKilledReplicasJobIsFinishedByAnotherAndItsWatchersGetTheFinal) {
  for (std::size_t i = 0; i < 3; ++i) start(i);
  putDoors(0);
  pto::v1::Job job;
  ASSERT_TRUE(submit(0, doors(0, 2.0), job).ok());  // two seconds of planning
  ASSERT_TRUE(waitRow(job.job_id(), "running"));
  const std::size_t owner = replicaRunning(job.job_id());
  ASSERT_LT(owner, 3u);
  const std::string dead = replicas_[owner].replica_id;
  Watch first(planner((owner + 1) % 3), job.job_id());
  Watch second(planner((owner + 2) % 3), job.job_id());
  ASSERT_TRUE(waitFor([&] { return first.count() >= 1 && second.count() >= 1; }));
  kill(owner);
  for (Watch* w : {&first, &second}) {
    EXPECT_TRUE(w->finish().ok());
    ASSERT_TRUE(w->final().has_value());
    EXPECT_NE(w->final()->status(), pto::v1::PLAN_STATUS_CANCELLED);
    EXPECT_NE(w->final()->status(), pto::v1::PLAN_STATUS_FAILED);
  }
  const auto finished = row(job.job_id());
  EXPECT_EQ(finished.at("state"), "done");
  EXPECT_EQ(finished.at("attempt"), "2");  // run again, once, by a survivor
  EXPECT_EQ(finished.at("finishes"), "1");
  EXPECT_NE(finished.at("owner"), dead);
}

TEST_F(ReplicasTest, APlanWhoseReplicaDiesIsFollowedToAnotherByTheClientLibrary) {
  start(0);
  start(1);
  putDoors(0);
  // Both replicas behind one channel, as a dns:/// target with round_robin gives them.
  grpc::ChannelArguments args;
  args.SetLoadBalancingPolicyName("round_robin");
  auto channel = grpc::CreateCustomChannel("ipv4:127.0.0.1:" + std::to_string(replicas_[0].port) +
                                               ",127.0.0.1:" + std::to_string(replicas_[1].port),
                                           grpc::InsecureChannelCredentials(), args);
  pto::client::PtoClient client(channel, pto::client::ConnectionOptions{});
  std::string id;
  std::mutex mutex;
  pto::v1::PlanFinal final;
  grpc::Status status;
  std::thread plan([&] {
    status = client.plan(
        doors(0, 2.0),
        [&](const pto::v1::PlanUpdate& update) {
          const std::lock_guard<std::mutex> lock(mutex);
          id = update.job_id();
          return true;
        },
        &final, milliseconds(30000));
  });
  ASSERT_TRUE(waitFor([&] {
    const std::lock_guard<std::mutex> lock(mutex);
    return !id.empty() && row(id)["state"] == "running";
  }));
  const std::string job_id = [&] {
    const std::lock_guard<std::mutex> lock(mutex);
    return id;
  }();
  const std::size_t owner = replicaRunning(job_id);
  ASSERT_LT(owner, 2u);
  kill(owner);  // the Plan stream ends UNAVAILABLE; plan() re-attaches through the other
  plan.join();
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_NE(final.status(), pto::v1::PLAN_STATUS_CANCELLED);
  EXPECT_NE(final.status(), pto::v1::PLAN_STATUS_FAILED);
  const auto finished = row(job_id);
  EXPECT_EQ(finished.at("state"), "done");
  EXPECT_EQ(finished.at("attempt"), "2");
  EXPECT_EQ(finished.at("finishes"), "1");
}

TEST_F(ReplicasTest, AReplicaStoppedBySigtermHandsItsJobOverAtOnce) {
  start(0);
  start(1);
  putDoors(0);
  pto::v1::Job job;
  ASSERT_TRUE(submit(0, doors(0, 3.0), job).ok());
  ASSERT_TRUE(waitRow(job.job_id(), "running"));
  const std::size_t owner = replicaRunning(job.job_id());
  ASSERT_LT(owner, 2u);
  Watch local(planner(owner), job.job_id());
  Watch other(planner(1 - owner), job.job_id());
  ASSERT_TRUE(waitFor([&] { return local.count() >= 1 && other.count() >= 1; }));
  // --shutdown-grace 0.2: the job is cancelled locally, then handed back, not ended.
  EXPECT_EQ(replicas_[owner].process->stop(SIGTERM, milliseconds(10000)), 0);
  replicas_[owner].process.reset();
  const grpc::Status ended = local.finish();
  EXPECT_EQ(ended.error_code(), grpc::StatusCode::UNAVAILABLE) << ended.error_message();
  EXPECT_FALSE(local.final().has_value());
  EXPECT_TRUE(other.finish().ok());
  ASSERT_TRUE(other.final().has_value());
  EXPECT_NE(other.final()->status(), pto::v1::PLAN_STATUS_CANCELLED);
  const auto finished = row(job.job_id());
  EXPECT_EQ(finished.at("state"), "done");
  EXPECT_EQ(finished.at("attempt"), "2");
  EXPECT_EQ(finished.at("finishes"), "1");
}

TEST_F(ReplicasTest, ManyTinyJobsThroughTwoKillsAndRestartsAreNoneLostAndEachFinishedOnce) {
  for (std::size_t i = 0; i < 3; ++i) start(i);
  putDoors(0);
  constexpr int kJobs = 200;
  std::set<std::string> ids;
  for (int n = 0; n < kJobs; ++n) {
    if (n == 60) kill(0);
    if (n == 100) start(0);
    if (n == 130) kill(1);
    if (n == 170) start(1);
    pto::v1::PlanRequest request = doors(20);
    request.set_request_id("tiny-" + std::to_string(n));
    // Each submission is retried on the next replica until one acknowledges it (the same
    // request_id: a retry never makes a second job).
    bool acknowledged = false;
    for (std::size_t attempt = 0; attempt < 6 && !acknowledged; ++attempt) {
      const std::size_t i = (n + attempt) % 3;
      if (!replicas_[i].process) continue;
      pto::v1::Job job;
      if (submit(i, request, job).ok()) {
        ids.insert(job.job_id());
        acknowledged = true;
      }
    }
    ASSERT_TRUE(acknowledged) << "job " << n;
  }
  ASSERT_EQ(ids.size(), static_cast<std::size_t>(kJobs));
  PostgresConnection db(url_);
  ASSERT_TRUE(waitFor(
      [&] {
        auto open = db.run("SELECT count(*) FROM pto_jobs WHERE state IN ('queued', 'running')");
        return open && open->integer(0, 0) == 0;
      },
      milliseconds(60000)));
  auto rows = db.run("SELECT id, state, finishes FROM pto_jobs");
  ASSERT_TRUE(rows);
  EXPECT_EQ(rows->size(), kJobs);
  int done = 0;
  for (int r = 0; r < rows->size(); ++r) {
    EXPECT_EQ(ids.count(rows->text(r, 0)), 1u);
    EXPECT_EQ(rows->text(r, 2), "1") << rows->text(r, 0) << " finished more than once";
    done += rows->text(r, 1) == "done" ? 1 : 0;
  }
  EXPECT_EQ(done, kJobs);
}

TEST_F(ReplicasTest, TheDatabaseRestartedUnderLoadLosesNoAcknowledgedSceneVersion) {
  start(0, {"--keep-versions", "0"});  // every version stays: all acknowledged ones are checked
  start(1, {"--keep-versions", "0"});
  const pto::v1::Scene scene = pto::io::loadSceneProtoFile(kScenes + "corridor.json");
  std::atomic<bool> stop{false};
  std::vector<std::int64_t> acknowledged;
  std::atomic<int> failures{0};
  std::thread writer([&] {
    for (int i = 0; !stop.load() && i < 100000; ++i) {
      grpc::ClientContext context;
      deadline(context, milliseconds(3000));
      pto::v1::PutSceneRequest put;
      put.set_scene_id("churn");
      *put.mutable_scene() = scene;
      pto::v1::SceneInfo info;
      if (replicas_[i % 2].scenes->PutScene(&context, put, &info).ok()) {
        acknowledged.push_back(info.version());
      } else {
        ++failures;
        std::this_thread::sleep_for(milliseconds(20));
      }
    }
  });
  std::this_thread::sleep_for(milliseconds(500));
  ASSERT_TRUE(cluster_->restart());
  std::this_thread::sleep_for(milliseconds(1000));
  stop = true;
  writer.join();
  std::cerr << acknowledged.size() << " versions acknowledged, " << failures.load()
            << " puts failed around the restart\n";
  ASSERT_GT(acknowledged.size(), 2u);
  // Writes went on after the restart (the replicas reconnected) ...
  const std::int64_t last = acknowledged.back();
  for (std::size_t i = 0; i < 2; ++i) {
    grpc::ClientContext context;
    deadline(context);
    pto::v1::GetSceneRequest get;
    get.set_scene_id("churn");
    pto::v1::GetSceneResponse latest;
    ASSERT_TRUE(replicas_[i].scenes->GetScene(&context, get, &latest).ok());
    EXPECT_EQ(latest.info().version(), last);
  }
  // ... and every acknowledged version is there.
  for (const std::int64_t version : acknowledged) {
    grpc::ClientContext context;
    deadline(context);
    pto::v1::GetSceneRequest get;
    get.set_scene_id("churn");
    get.set_version(version);
    pto::v1::GetSceneResponse stored;
    EXPECT_TRUE(replicas_[1].scenes->GetScene(&context, get, &stored).ok()) << version;
  }
  // Jobs run again after the restart too.
  putDoors(0);
  pto::v1::Job job;
  const grpc::Status submitted = submit(1, doors(20), job);
  ASSERT_TRUE(submitted.ok()) << submitted.error_message();
  EXPECT_TRUE(waitRow(job.job_id(), "done"));
}

}  // namespace
