// Faults around a pto-server process: clients killed mid-stream, the server killed with SIGKILL
// while scenes are being written, and many streams plus a burst of submissions beyond the queue.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "pto/io/scene_proto_file.h"
#include "pto/v1/planner_service.grpc.pb.h"
#include "pto/v1/scene_service.grpc.pb.h"
#include "server_process.h"

namespace {

namespace fs = std::filesystem;
using pto::testing::readFile;
using pto::testing::ServerProcess;
using std::chrono::milliseconds;

const std::string kScenes = std::string(PTO_SOURCE_DIR) + "/scenes/";

// A child process that is not waited for: started, then killed.
class Child {
 public:
  explicit Child(std::vector<std::string> args) {
    pid_ = fork();
    if (pid_ == 0) {
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
  }
  ~Child() { kill(SIGKILL); }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  void kill(int signal) {
    if (pid_ <= 0) return;
    ::kill(pid_, signal);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }

 private:
  pid_t pid_ = -1;
};

long residentKibOf(int pid) {
  const std::string status = readFile("/proc/" + std::to_string(pid) + "/status");
  const auto at = status.find("VmRSS:");
  return at == std::string::npos ? -1 : std::stol(status.substr(at + 6));
}

class FaultTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("pto-fault-" + std::to_string(getpid()) + "-" +
             std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
    fs::create_directories(root_);
  }
  void TearDown() override {
    if (HasFailure()) std::cerr << "server log:\n" << readFile(log());
    fs::remove_all(root_);
  }
  std::string log() const { return (root_ / "server.log").string(); }
  std::string data() const { return (root_ / "data").string(); }

  std::unique_ptr<ServerProcess> start(std::vector<std::string> extra = {}) {
    std::vector<std::string> flags = {"--listen", "127.0.0.1:0", "--data-dir", data(),
                                      "--shutdown-grace", "0.2", "--log-level", "warn"};
    flags.insert(flags.end(), extra.begin(), extra.end());
    auto server = std::make_unique<ServerProcess>(flags, log());
    port_ = server->readPort();
    channel_ = grpc::CreateChannel("127.0.0.1:" + std::to_string(port_),
                                   grpc::InsecureChannelCredentials());
    planner_ = pto::v1::PlannerService::NewStub(channel_);
    scenes_ = pto::v1::SceneService::NewStub(channel_);
    return server;
  }

  static void deadline(grpc::ClientContext& context, milliseconds timeout = milliseconds(20000)) {
    context.set_deadline(std::chrono::system_clock::now() + timeout);
  }

  std::vector<pto::v1::Job> jobs(pto::v1::JobState state = pto::v1::JOB_STATE_UNSPECIFIED) {
    grpc::ClientContext context;
    deadline(context);
    pto::v1::ListJobsRequest request;
    request.set_state(state);
    pto::v1::ListJobsResponse response;
    EXPECT_TRUE(planner_->ListJobs(&context, request, &response).ok());
    return {response.jobs().begin(), response.jobs().end()};
  }

  // Polls until exactly `count` jobs are in `state` (or 10 s passed).
  bool waitJobs(pto::v1::JobState state, std::size_t count) {
    const auto end = std::chrono::steady_clock::now() + milliseconds(10000);
    while (std::chrono::steady_clock::now() < end) {
      if (jobs(state).size() == count) return true;
      std::this_thread::sleep_for(milliseconds(20));
    }
    return false;
  }

  // GetScene of `id` (version 0: the latest) on the current server.
  grpc::Status getScene(const std::string& id, std::int64_t version,
                        pto::v1::GetSceneResponse& response) {
    grpc::ClientContext context;
    deadline(context);
    pto::v1::GetSceneRequest get;
    get.set_scene_id(id);
    get.set_version(version);
    return scenes_->GetScene(&context, get, &response);
  }

  std::string cli() const { return PTO_CLI_BINARY; }
  std::string server() const { return "127.0.0.1:" + std::to_string(port_); }

  fs::path root_;
  int port_ = 0;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<pto::v1::PlannerService::Stub> planner_;
  std::unique_ptr<pto::v1::SceneService::Stub> scenes_;
};

TEST_F(FaultTest, AClientKilledMidStreamStopsItsPlanButNotASubmittedJob) {
  auto s = start();
  ASSERT_GT(port_, 0);
  // A Plan call from the CLI, killed: its job is cancelled.
  {
    Child plan({cli(), "--server", server(), "plan", kScenes + "doors.json", "--time", "60s"});
    ASSERT_TRUE(waitJobs(pto::v1::JOB_STATE_RUNNING, 1));
    plan.kill(SIGKILL);
  }
  ASSERT_TRUE(waitJobs(pto::v1::JOB_STATE_CANCELLED, 1)) << "the killed client's job still runs";
  EXPECT_EQ(jobs(pto::v1::JOB_STATE_CANCELLED)[0].final().message(), "the client cancelled the call");

  // A submitted job whose watcher is killed goes on.
  const pto::testing::CommandResult submitted = pto::testing::runCommand(
      {cli(), "--server", server(), "plan", kScenes + "doors.json", "--time", "60s", "--detach"});
  ASSERT_EQ(submitted.exit_code, 0) << submitted.err;
  const std::string id = submitted.out.substr(0, submitted.out.find('\n'));
  {
    Child watch({cli(), "--server", server(), "job", "watch", id});
    std::this_thread::sleep_for(milliseconds(500));
    watch.kill(SIGKILL);
  }
  std::this_thread::sleep_for(milliseconds(500));
  const auto running = jobs(pto::v1::JOB_STATE_RUNNING);
  ASSERT_EQ(running.size(), 1u);
  EXPECT_EQ(running[0].job_id(), id);
  EXPECT_EQ(s->stop(SIGTERM, milliseconds(10000)), 0);
}

TEST_F(FaultTest, ServerKilledDuringSceneWritesKeepsAnIntactStore) {
  const pto::v1::Scene big = pto::io::loadSceneProtoFile(kScenes + "door_chain_10.json");
  const pto::v1::Scene small = pto::io::loadSceneProtoFile(kScenes + "corridor.json");
  std::int64_t acknowledged = 0;
  for (int round = 0; round < 3; ++round) {
    auto s = start();
    ASSERT_GT(port_, 0);
    // Writers put versions as fast as they can; the server is killed in the middle.
    std::atomic<bool> stop{false};
    std::atomic<std::int64_t> last_ok{0};
    std::thread writer([&] {
      for (int i = 0; !stop.load() && i < 10000; ++i) {
        grpc::ClientContext context;
        deadline(context, milliseconds(2000));
        pto::v1::PutSceneRequest request;
        request.set_scene_id("churn");
        *request.mutable_scene() = i % 2 == 0 ? big : small;
        pto::v1::SceneInfo info;
        if (scenes_->PutScene(&context, request, &info).ok()) {
          last_ok = std::max(last_ok.load(), info.version());
        } else {
          break;  // the server is gone
        }
      }
    });
    std::this_thread::sleep_for(milliseconds(300 + 170 * round));
    EXPECT_EQ(s->stop(SIGKILL, milliseconds(5000)), 128 + SIGKILL);
    stop = true;
    writer.join();
    ASSERT_GT(last_ok.load(), acknowledged) << "no write was acknowledged in round " << round;
    std::cerr << "round " << round << ": killed after version " << last_ok.load() << "\n";
    acknowledged = last_ok.load();

    // After a restart: every acknowledged version is there, and the latest reads and validates.
    auto again = start();
    ASSERT_GT(port_, 0);
    pto::v1::GetSceneResponse latest;
    const grpc::Status status = getScene("churn", 0, latest);
    ASSERT_TRUE(status.ok()) << status.error_message();
    EXPECT_GE(latest.info().version(), acknowledged) << "an acknowledged write was lost";
    EXPECT_GT(latest.info().hypothesis_count(), 0) << "the latest version does not validate";
    pto::v1::GetSceneResponse old;
    EXPECT_TRUE(getScene("churn", acknowledged, old).ok());
    EXPECT_EQ(again->stop(SIGTERM, milliseconds(10000)), 0);
    // No temporary file is left behind once the restarted server has loaded the store.
    for (const auto& entry : fs::recursive_directory_iterator(data())) {
      EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
    }
  }
}

TEST_F(FaultTest, ManyStreamsAndABurstBeyondTheQueue) {
  auto s = start({"--workers", "1", "--max-queued", "4"});
  ASSERT_GT(port_, 0);
  pto::v1::PlanRequest request;
  *request.mutable_inline_scene() = pto::io::loadSceneProtoFile(kScenes + "doors.json");
  request.mutable_overrides()->set_time_budget(8.0);
  pto::v1::Job job;
  {
    grpc::ClientContext context;
    deadline(context);
    ASSERT_TRUE(planner_->SubmitPlan(&context, request, &job).ok());
  }
  const long rss_before = residentKibOf(s->pid());
  // 200 watchers of the running job, each on its own stream.
  constexpr int kWatchers = 200;
  std::atomic<int> finals{0}, failures{0};
  std::vector<std::thread> watchers;
  for (int w = 0; w < kWatchers; ++w) {
    watchers.emplace_back([&] {
      grpc::ClientContext context;
      deadline(context, milliseconds(60000));
      pto::v1::JobRequest watch;
      watch.set_job_id(job.job_id());
      auto reader = planner_->WatchJob(&context, watch);
      pto::v1::PlanUpdate update;
      bool final = false;
      while (reader->Read(&update)) final = final || update.has_final();
      if (reader->Finish().ok() && final) {
        ++finals;
      } else {
        ++failures;
      }
    });
  }
  // A burst of 40 submissions: 4 queue, the rest are refused.
  int accepted = 0, exhausted = 0, other = 0;
  request.mutable_overrides()->set_time_budget(0.5);
  for (int i = 0; i < 40; ++i) {
    grpc::ClientContext context;
    deadline(context);
    pto::v1::Job queued;
    const grpc::Status status = planner_->SubmitPlan(&context, request, &queued);
    if (status.ok()) {
      ++accepted;
    } else if (status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED) {
      ++exhausted;
    } else {
      ++other;
    }
  }
  EXPECT_EQ(accepted, 4);
  EXPECT_EQ(exhausted, 36);
  EXPECT_EQ(other, 0);
  const long rss_loaded = residentKibOf(s->pid());
  for (auto& w : watchers) w.join();
  std::cerr << "server resident memory: " << rss_before / 1024 << " MiB before, "
            << rss_loaded / 1024 << " MiB with 200 streams and the burst\n";
  EXPECT_LT(rss_loaded - rss_before, 512 * 1024);
  EXPECT_EQ(finals.load(), kWatchers);
  EXPECT_EQ(failures.load(), 0);
  EXPECT_TRUE(waitJobs(pto::v1::JOB_STATE_DONE, 5));
  EXPECT_EQ(s->stop(SIGTERM, milliseconds(10000)), 0);
}

TEST_F(FaultTest, AFullDiskGivesAClearErrorAndLosesNothing) {
  // A 512 KiB tmpfs as the data directory (needs root; skipped otherwise).
  fs::create_directories(data());
  const std::string mount = "mount -t tmpfs -o size=512k tmpfs " + data() + " 2>/dev/null";
  if (std::system(mount.c_str()) != 0) GTEST_SKIP() << "cannot mount a small tmpfs here (not root?)";
  struct Unmount {
    std::string dir;
    ~Unmount() { (void)std::system(("umount " + dir + " 2>/dev/null").c_str()); }
  } unmount{data()};
  const pto::v1::Scene big = pto::io::loadSceneProtoFile(kScenes + "door_chain_10.json");
  std::int64_t acknowledged = 0;
  grpc::Status failure;
  {
    // Every version kept (--keep-versions 0), so that the versions fill the disk.
    auto s = start({"--keep-versions", "0"});
    ASSERT_GT(port_, 0);
    for (int i = 0; i < 200; ++i) {
      grpc::ClientContext context;
      deadline(context);
      pto::v1::PutSceneRequest request;
      request.set_scene_id("chain");
      *request.mutable_scene() = big;
      pto::v1::SceneInfo info;
      const grpc::Status status = scenes_->PutScene(&context, request, &info);
      if (!status.ok()) {
        failure = status;
        break;
      }
      acknowledged = info.version();
    }
    ASSERT_FALSE(failure.ok()) << "512 KiB never filled up";
    EXPECT_EQ(failure.error_code(), grpc::StatusCode::INTERNAL) << failure.error_message();
    EXPECT_NE(failure.error_message().find(data()), std::string::npos)
        << "the error should name the path: " << failure.error_message();
    std::cerr << "disk full after " << acknowledged << " versions: " << failure.error_message() << "\n";
    // The server still serves what it had.
    pto::v1::GetSceneResponse latest;
    ASSERT_TRUE(getScene("chain", 0, latest).ok());
    EXPECT_EQ(latest.info().version(), acknowledged);
    EXPECT_EQ(s->stop(SIGTERM, milliseconds(10000)), 0);
  }
  // After a restart on the full disk: every acknowledged version is there.
  auto again = start({"--keep-versions", "0"});
  ASSERT_GT(port_, 0);
  pto::v1::GetSceneResponse latest;
  ASSERT_TRUE(getScene("chain", 0, latest).ok());
  EXPECT_EQ(latest.info().version(), acknowledged);
  EXPECT_GT(latest.info().hypothesis_count(), 0);
  EXPECT_EQ(again->stop(SIGTERM, milliseconds(10000)), 0);
}

TEST_F(FaultTest, AJobAtItsMemoryOrGraphLimitStopsWithThatStatusAndItsBestTree) {
  pto::v1::PlanRequest request;
  *request.mutable_inline_scene() = pto::io::loadSceneProtoFile(kScenes + "doors.json");
  request.mutable_overrides()->set_time_budget(30.0);
  request.mutable_overrides()->set_seed(2);
  for (const bool memory : {false, true}) {
    SCOPED_TRACE(memory ? "memory limit" : "graph limit");
    // The server's own per-job limits.
    auto s = start(memory ? std::vector<std::string>{"--max-job-memory-mb", "1"}
                          : std::vector<std::string>{"--max-job-vertices", "400"});
    ASSERT_GT(port_, 0);
    pto::v1::Job job;
    {
      grpc::ClientContext context;
      deadline(context);
      ASSERT_TRUE(planner_->SubmitPlan(&context, request, &job).ok());
    }
    pto::v1::Job done;
    const auto end = std::chrono::steady_clock::now() + milliseconds(30000);
    do {
      std::this_thread::sleep_for(milliseconds(20));
      grpc::ClientContext context;
      deadline(context);
      pto::v1::JobRequest get;
      get.set_job_id(job.job_id());
      ASSERT_TRUE(planner_->GetJob(&context, get, &done).ok());
    } while (done.state() != pto::v1::JOB_STATE_DONE && std::chrono::steady_clock::now() < end);
    ASSERT_EQ(done.state(), pto::v1::JOB_STATE_DONE);
    EXPECT_EQ(done.final().termination(), memory ? "memory_limit" : "graph_limit");
    ASSERT_TRUE(done.has_best()) << "the best tree found before the limit";
    EXPECT_GT(done.best().tree().nodes_size(), 1);
    // A server limit that stops a job before a complete tree is TIMED_OUT.
    if (done.final().status() != pto::v1::PLAN_STATUS_COMPLETE) {
      EXPECT_EQ(done.final().status(), pto::v1::PLAN_STATUS_TIMED_OUT);
    }
    std::cerr << (memory ? "memory" : "graph") << " limit: " << done.progress().vertices()
              << " vertices, status " << pto::v1::PlanStatus_Name(done.final().status()) << "\n";
    EXPECT_EQ(s->stop(SIGTERM, milliseconds(10000)), 0);
  }
}

}  // namespace
