// The `pto` CLI and `pto-server` binaries against each other: every command, the exit codes,
// bad files, an unreachable server, --detach with job watch and job cancel, pictures.

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "server_process.h"

namespace {

namespace fs = std::filesystem;
using pto::testing::CommandResult;
using pto::testing::readFile;
using pto::testing::runCommand;
using pto::testing::ServerProcess;
using std::chrono::milliseconds;

const std::string kScenes = std::string(PTO_SOURCE_DIR) + "/scenes/";

class CliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new fs::path(fs::temp_directory_path() /
                         ("pto-cli-" + std::to_string(getpid())));
    fs::create_directories(*root_);
    server_ = new ServerProcess({"--listen", "127.0.0.1:0", "--workers", "2", "--data-dir",
                                 (*root_ / "data").string(), "--shutdown-grace", "0.2"},
                                (*root_ / "server.log").string());
    port_ = server_->readPort();
  }
  static void TearDownTestSuite() {
    if (server_ != nullptr) server_->stop(SIGTERM, milliseconds(10000));
    delete server_;
    fs::remove_all(*root_);
    delete root_;
  }
  void SetUp() override { ASSERT_GT(port_, 0) << "pto-server did not start"; }

  // Runs pto with --server pointing at the test's server.
  static CommandResult pto(std::vector<std::string> args) {
    args.insert(args.begin(), {PTO_CLI_BINARY, "--server", "127.0.0.1:" + std::to_string(port_)});
    return runCommand(args);
  }
  static std::string path(const std::string& name) { return (*root_ / name).string(); }

  static fs::path* root_;
  static ServerProcess* server_;
  static int port_;
};

fs::path* CliTest::root_ = nullptr;
ServerProcess* CliTest::server_ = nullptr;
int CliTest::port_ = 0;

TEST_F(CliTest, SceneCommands) {
  CommandResult put = pto({"scene", "put", kScenes + "corridor.json"});
  ASSERT_EQ(put.exit_code, 0) << put.err;
  EXPECT_NE(put.out.find("stored corridor version 1"), std::string::npos) << put.out;
  put = pto({"scene", "put", kScenes + "corridor.json", "--id", "hall"});
  ASSERT_EQ(put.exit_code, 0) << put.err;

  const CommandResult ls = pto({"scene", "ls"});
  ASSERT_EQ(ls.exit_code, 0) << ls.err;
  EXPECT_NE(ls.out.find("corridor"), std::string::npos);
  EXPECT_NE(ls.out.find("hall"), std::string::npos);

  const CommandResult get = pto({"scene", "get", "hall", "-o", path("hall.json")});
  ASSERT_EQ(get.exit_code, 0) << get.err;
  EXPECT_NE(readFile(path("hall.json")).find("\"goals\""), std::string::npos);

  EXPECT_EQ(pto({"scene", "rm", "hall"}).exit_code, 0);
  const CommandResult gone = pto({"scene", "get", "hall"});
  EXPECT_EQ(gone.exit_code, 4);
  EXPECT_NE(gone.err.find("NOT_FOUND"), std::string::npos) << gone.err;
  EXPECT_NE(gone.err.find("scene_id"), std::string::npos) << gone.err;
}

TEST_F(CliTest, SceneWithAnArmSendsItsUrdfFile) {
  // warehouse.json names robots/panda_mobile.urdf; the CLI reads it (servers read no files
  // named in requests) and the stored scene carries the URDF itself.
  const CommandResult put = pto({"scene", "put", kScenes + "warehouse.json"});
  ASSERT_EQ(put.exit_code, 0) << put.err;
  const CommandResult get = pto({"scene", "get", "warehouse", "-o", path("warehouse.json")});
  ASSERT_EQ(get.exit_code, 0) << get.err;
  const std::string stored = readFile(path("warehouse.json"));
  EXPECT_NE(stored.find("panda_joint7"), std::string::npos);
  EXPECT_EQ(stored.find("urdf_file"), std::string::npos);

  // A scene whose URDF file is missing: exit 4, the field and the path named.
  std::string text = readFile(kScenes + "warehouse.json");
  const std::string named = "robots/panda_mobile.urdf";
  text.replace(text.find(named), named.size(), "robots/missing.urdf");
  {
    std::ofstream out(path("no_urdf.json"));
    out << text;
  }
  const CommandResult bad = pto({"scene", "put", path("no_urdf.json")});
  EXPECT_EQ(bad.exit_code, 4);
  EXPECT_NE(bad.err.find("robot.arm.urdf_file"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("missing.urdf"), std::string::npos) << bad.err;
}

TEST_F(CliTest, PlanAFileWritesTheTreeAndPictures) {
  const CommandResult plan = pto({"plan", kScenes + "doors.json", "--time", "1s", "--seed", "2",
                                  "--out", path("tree.json"), "--picture", path("doors.svg")});
  ASSERT_EQ(plan.exit_code, 0) << plan.out << plan.err;
  EXPECT_NE(plan.out.find("improvement"), std::string::npos) << plan.out;
  EXPECT_NE(plan.out.find("final  complete"), std::string::npos) << plan.out;
  EXPECT_EQ(plan.out.find("\r"), std::string::npos) << "no live line when not on a terminal";
  EXPECT_NE(readFile(path("tree.json")).find("\"trajectories\""), std::string::npos);
  EXPECT_GT(fs::file_size(path("doors.svg")), 10000u);

  const CommandResult render =
      pto({"render", kScenes + "doors.json", path("tree.json"), "-o", path("doors.png")});
  ASSERT_EQ(render.exit_code, 0) << render.err;
  const std::string png = readFile(path("doors.png"));
  ASSERT_GT(png.size(), 10000u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
}

TEST_F(CliTest, PlanJsonPrintsOneObjectPerLine) {
  const CommandResult plan =
      pto({"plan", kScenes + "doors.json", "--time", "0.5s", "--json", "--sampler", "uniform"});
  ASSERT_EQ(plan.exit_code, 0) << plan.err;
  int lines = 0, finals = 0;
  std::size_t start = 0;
  while (start < plan.out.size()) {
    const std::size_t end = plan.out.find('\n', start);
    const std::string line = plan.out.substr(start, end - start);
    EXPECT_EQ(line.front(), '{') << line;
    EXPECT_EQ(line.back(), '}') << line;
    finals += line.find("\"final\"") != std::string::npos;
    ++lines;
    if (end == std::string::npos) break;
    start = end + 1;
  }
  EXPECT_GE(lines, 2);
  EXPECT_EQ(finals, 1);
}

TEST_F(CliTest, DetachThenWatchAndCancel) {
  ASSERT_EQ(pto({"scene", "put", kScenes + "doors.json"}).exit_code, 0);
  const CommandResult submitted = pto({"plan", "--scene", "doors", "--time", "60s", "--detach"});
  ASSERT_EQ(submitted.exit_code, 0) << submitted.err;
  const std::string id = submitted.out.substr(0, submitted.out.find('\n'));
  ASSERT_EQ(id.rfind("job-", 0), 0u) << submitted.out;

  const CommandResult listed = pto({"job", "ls", "--state", "running"});
  ASSERT_EQ(listed.exit_code, 0) << listed.err;
  EXPECT_NE(listed.out.find(id), std::string::npos) << listed.out;

  // Watch in the background, cancel, and the watch ends with the cancelled final (exit 1).
  CommandResult watched;
  std::thread watcher([&] { watched = pto({"job", "watch", id}); });
  std::this_thread::sleep_for(milliseconds(500));
  const CommandResult cancelled = pto({"job", "cancel", id});
  watcher.join();
  EXPECT_EQ(cancelled.exit_code, 0) << cancelled.err;
  EXPECT_EQ(watched.exit_code, 1) << watched.out << watched.err;
  EXPECT_NE(watched.out.find("final  cancelled"), std::string::npos) << watched.out;

  const CommandResult got = pto({"job", "get", id, "--out", path("best.json")});
  ASSERT_EQ(got.exit_code, 0) << got.err;
  EXPECT_NE(got.out.find("cancelled"), std::string::npos) << got.out;
  EXPECT_NE(readFile(path("best.json")).find("\"nodes\""), std::string::npos);
}

TEST_F(CliTest, ServerInfoJobFiltersAndAJobWithoutItsTree) {
  const CommandResult info = pto({"server-info"});
  ASSERT_EQ(info.exit_code, 0) << info.err;
  EXPECT_NE(info.out.find("workers 2"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("scene versions kept 100"), std::string::npos) << info.out;
  const CommandResult info_json = pto({"server-info", "--json"});
  EXPECT_NE(info_json.out.find("\"keep_versions\": 100"), std::string::npos) << info_json.out;

  ASSERT_EQ(pto({"scene", "put", kScenes + "doors.json"}).exit_code, 0);
  const CommandResult planned =
      pto({"plan", "--scene", "doors", "--time", "0.5s", "--label", "cli-filter", "--detach"});
  ASSERT_EQ(planned.exit_code, 0) << planned.err;
  const std::string id = planned.out.substr(0, planned.out.find('\n'));
  const CommandResult mine = pto({"job", "ls", "--label", "cli-filter", "--scene", "doors"});
  ASSERT_EQ(mine.exit_code, 0) << mine.err;
  EXPECT_NE(mine.out.find(id), std::string::npos) << mine.out;
  const CommandResult others = pto({"job", "ls", "--label", "someone-else"});
  EXPECT_EQ(others.out.find(id), std::string::npos) << others.out;

  ASSERT_EQ(pto({"job", "watch", id}).exit_code, 0);
  const CommandResult bare = pto({"job", "get", id, "--no-tree", "--json"});
  ASSERT_EQ(bare.exit_code, 0) << bare.err;
  EXPECT_EQ(bare.out.find("\"nodes\""), std::string::npos) << bare.out;
  EXPECT_NE(bare.out.find("\"stopped_by\": \"time_budget\""), std::string::npos) << bare.out;
  const CommandResult full = pto({"job", "get", id, "--json"});
  EXPECT_NE(full.out.find("\"nodes\""), std::string::npos) << full.out;
}

TEST_F(CliTest, ReplanFromAConfigurationAndFromAJobsNode) {
  ASSERT_EQ(pto({"scene", "put", kScenes + "doors.json", "--id", "replan"}).exit_code, 0);
  const CommandResult first = pto({"plan", "--scene", "replan", "--time", "20s", "--set",
                                   "max_iterations=1000", "--out", path("replan.json")});
  ASSERT_EQ(first.exit_code, 0) << first.out << first.err;
  const CommandResult jobs = pto({"job", "ls", "--state", "done"});
  const auto at = jobs.out.find("job-");
  ASSERT_NE(at, std::string::npos) << jobs.out;
  const std::string id = jobs.out.substr(at, jobs.out.find_first_of(" \t", at) - at);
  // From the root of that job's tree, knowing door_a is open.
  const CommandResult from_job = pto({"plan", "--from-job", id, "--node", "0", "--known",
                                      "door_a=open", "--set", "max_iterations=800", "--out",
                                      path("replanned.json")});
  ASSERT_EQ(from_job.exit_code, 0) << from_job.out << from_job.err;
  EXPECT_NE(readFile(path("replanned.json")).find("\"trajectories\""), std::string::npos);
  // From a configuration, with one hypothesis and a prior.
  const CommandResult from_here = pto(
      {"plan", "--scene", "replan", "--from", "3.32,3.0,0", "--hypotheses",
       "door_a=open,door_b=open,door_c=open", "--prior",
       "door_a=open,door_b=open,door_c=open=2", "--set", "max_iterations=500"});
  EXPECT_EQ(from_here.exit_code, 0) << from_here.out << from_here.err;
  // Errors: a bad --from is a usage error (2), an unknown hypothesis invalid input (4).
  EXPECT_EQ(pto({"plan", "--scene", "replan", "--from", "1,x"}).exit_code, 2);
  EXPECT_EQ(pto({"plan", "--from-job", id}).exit_code, 2);  // without --node
  const CommandResult unknown = pto({"plan", "--scene", "replan", "--known", "door_q=open"});
  EXPECT_EQ(unknown.exit_code, 4);
  EXPECT_NE(unknown.err.find("overrides.known_states[0].object"), std::string::npos) << unknown.err;
}

TEST_F(CliTest, HealthAndExitCodes) {
  EXPECT_EQ(pto({"health"}).exit_code, 0);
  // Usage errors: 2.
  EXPECT_EQ(pto({}).exit_code, 2);
  EXPECT_EQ(pto({"plan"}).exit_code, 2);
  EXPECT_EQ(pto({"plan", kScenes + "doors.json", "--time", "soon"}).exit_code, 2);
  EXPECT_EQ(pto({"job", "ls", "--state", "sleeping"}).exit_code, 2);
  EXPECT_EQ(pto({"--help"}).exit_code, 0);

  // Bad files: 4, naming the field.
  std::ofstream(path("broken.json")) << "{ \"robot\": ";
  CommandResult bad = pto({"plan", path("broken.json")});
  EXPECT_EQ(bad.exit_code, 4);
  EXPECT_NE(bad.err.find("broken.json"), std::string::npos) << bad.err;
  std::ofstream(path("typo.json")) << "{ \"robott\": {} }";
  bad = pto({"scene", "put", path("typo.json")});
  EXPECT_EQ(bad.exit_code, 4);
  EXPECT_NE(bad.err.find("robott"), std::string::npos) << bad.err;
  // A scene the server rejects: 4 with the field.
  const std::string invalid = R"({"robot": {"bounds": {"x_min": 5, "x_max": 1, "y_min": 0, "y_max": 1}}, "start": [0, 0], "goals": [{"all_hypotheses": true, "pose": {"configuration": [0.5, 0.5]}}]})";
  std::ofstream(path("invalid.json")) << invalid;
  bad = pto({"plan", path("invalid.json")});
  EXPECT_EQ(bad.exit_code, 4);
  EXPECT_NE(bad.err.find("inline_scene.robot.bounds"), std::string::npos) << bad.err;
  bad = pto({"plan", kScenes + "doors.json", "--set", "gamma_factor=fast"});
  EXPECT_EQ(bad.exit_code, 4);
  EXPECT_NE(bad.err.find("parameters.gamma_factor"), std::string::npos) << bad.err;

  // An unreachable server: 3, within the deadline.
  const auto start = std::chrono::steady_clock::now();
  const CommandResult unreachable =
      runCommand({PTO_CLI_BINARY, "--server", "127.0.0.1:1", "--timeout", "2", "scene", "ls"});
  EXPECT_EQ(unreachable.exit_code, 3) << unreachable.err;
  EXPECT_NE(unreachable.err.find("UNAVAILABLE"), std::string::npos) << unreachable.err;
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 10.0);
  // PTO_SERVER is read when --server is absent.
  const CommandResult by_env = runCommand({PTO_CLI_BINARY, "health"},
                                          {"PTO_SERVER=127.0.0.1:" + std::to_string(port_)});
  EXPECT_EQ(by_env.exit_code, 0) << by_env.err;
}

// A second server with TLS and bearer tokens, and the CLI's flags for them.
TEST(CliSecurity, TlsAndTokenFlags) {
  const fs::path dir = fs::temp_directory_path() / ("pto-cli-tls-" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string d = dir.string();
  const std::string make_cert =
      "openssl req -x509 -newkey rsa:2048 -nodes -days 2 -subj /CN=localhost -addext "
      "subjectAltName=DNS:localhost,IP:127.0.0.1 -keyout " + d + "/server.key -out " + d +
      "/server.crt >/dev/null 2>&1";
  ASSERT_EQ(std::system(make_cert.c_str()), 0) << "openssl could not make a certificate";
  std::ofstream(d + "/tokens") << "robot-token\n";
  ServerProcess secure({"--listen", "127.0.0.1:0", "--tls-cert", d + "/server.crt", "--tls-key",
                        d + "/server.key", "--token-file", d + "/tokens", "--shutdown-grace", "0.2"},
                       d + "/server.log");
  const int port = secure.readPort();
  ASSERT_GT(port, 0);
  const std::string target = "localhost:" + std::to_string(port);
  auto run = [&](std::vector<std::string> flags) {
    std::vector<std::string> args = {PTO_CLI_BINARY, "--server", target, "--timeout", "5"};
    args.insert(args.end(), flags.begin(), flags.end());
    args.push_back("scene");
    args.push_back("ls");
    return runCommand(args);
  };
  const CommandResult ok = run({"--ca", d + "/server.crt", "--token", "robot-token"});
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  const CommandResult no_token = run({"--ca", d + "/server.crt"});
  EXPECT_EQ(no_token.exit_code, 3);
  EXPECT_NE(no_token.err.find("UNAUTHENTICATED: authorization: missing bearer token"),
            std::string::npos) << no_token.err;
  std::ofstream(d + "/my-token") << "robot-token\n";
  EXPECT_EQ(run({"--ca", d + "/server.crt", "--token-file", d + "/my-token"}).exit_code, 0);
  const CommandResult by_env = runCommand(
      {PTO_CLI_BINARY, "--server", target, "--ca", d + "/server.crt", "scene", "ls"},
      {"PTO_TOKEN=robot-token"});
  EXPECT_EQ(by_env.exit_code, 0) << by_env.err;
  const CommandResult plaintext = run({"--token", "robot-token"});
  EXPECT_EQ(plaintext.exit_code, 3) << "a plaintext client must not get through";
  const CommandResult missing_ca = run({"--ca", d + "/nowhere.crt", "--token", "robot-token"});
  EXPECT_EQ(missing_ca.exit_code, 4);
  EXPECT_NE(missing_ca.err.find("nowhere.crt"), std::string::npos) << missing_ca.err;
  EXPECT_EQ(secure.stop(SIGTERM, milliseconds(10000)), 0);
  fs::remove_all(dir);
}

}  // namespace
