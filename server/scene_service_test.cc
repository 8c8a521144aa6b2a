#include "pto/server/scene_service.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/message_differencer.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "pto/core/planning/problem.h"
#include "pto/io/scene_conversion.h"
#include "pto/io/scene_proto_file.h"
#include "pto/server/file_scene_registry.h"
#include "pto/server/in_memory_scene_registry.h"

namespace pto::server {
namespace {

namespace fs = std::filesystem;
using google::protobuf::util::MessageDifferencer;

constexpr auto kRpcTimeout = std::chrono::seconds(5);

pto::v1::Scene loadSceneProto(const std::string& name) {
  return io::loadSceneProtoFile(std::string(PTO_SOURCE_DIR) + "/scenes/" + name);
}

const pto::v1::Scene& doors() {
  static const pto::v1::Scene scene = loadSceneProto("doors.json");
  return scene;
}

// A real gRPC server on a free local port with a SceneServiceImpl over `registry`, and a stub.
// Every call carries a deadline.
class SceneServer {
 public:
  explicit SceneServer(SceneRegistry& registry) : service_(registry) {
    grpc::ServerBuilder builder;
    int port = 0;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
    builder.RegisterService(&service_);
    server_ = builder.BuildAndStart();
    PTO_DEMAND(server_ != nullptr);
    PTO_DEMAND(port > 0);
    stub_ = pto::v1::SceneService::NewStub(grpc::CreateChannel(
        "127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials()));
  }
  ~SceneServer() { server_->Shutdown(std::chrono::system_clock::now() + kRpcTimeout); }
  SceneServer(const SceneServer&) = delete;
  SceneServer& operator=(const SceneServer&) = delete;

  grpc::Status put(const pto::v1::PutSceneRequest& request, pto::v1::SceneInfo* info) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + kRpcTimeout);
    return stub_->PutScene(&context, request, info);
  }
  grpc::Status put(const std::string& id, const pto::v1::Scene& scene, pto::v1::SceneInfo* info) {
    pto::v1::PutSceneRequest request;
    request.set_scene_id(id);
    *request.mutable_scene() = scene;
    return put(request, info);
  }
  grpc::Status put(const std::string& id, const pto::v1::Scene& scene) {
    pto::v1::SceneInfo info;
    return put(id, scene, &info);
  }
  grpc::Status get(const std::string& id, std::int64_t version,
                   pto::v1::GetSceneResponse* response) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + kRpcTimeout);
    pto::v1::GetSceneRequest request;
    request.set_scene_id(id);
    request.set_version(version);
    return stub_->GetScene(&context, request, response);
  }
  grpc::Status list(int page_size, const std::string& token,
                    pto::v1::ListScenesResponse* response) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + kRpcTimeout);
    pto::v1::ListScenesRequest request;
    request.set_page_size(page_size);
    request.set_page_token(token);
    return stub_->ListScenes(&context, request, response);
  }
  grpc::Status remove(const std::string& id, pto::v1::DeleteSceneResponse* response) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + kRpcTimeout);
    pto::v1::DeleteSceneRequest request;
    request.set_scene_id(id);
    return stub_->DeleteScene(&context, request, response);
  }

 private:
  SceneServiceImpl service_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<pto::v1::SceneService::Stub> stub_;
};

std::int64_t nowMillis() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

int expectedHypotheses(const pto::v1::Scene& scene) {
  return core::Problem::create(io::sceneFromProto(scene))->hypotheses().size();
}

bool mentions(const grpc::Status& status, const std::string& text) {
  return status.error_message().find(text) != std::string::npos;
}

class SceneServiceTest : public ::testing::Test {
 protected:
  InMemorySceneRegistry registry_;
  SceneServer server_{registry_};
};

TEST_F(SceneServiceTest, PutGetListDeleteDoors) {
  const std::int64_t before = nowMillis();
  pto::v1::SceneInfo info;
  const grpc::Status put = server_.put("doors", doors(), &info);
  ASSERT_TRUE(put.ok()) << put.error_message();
  EXPECT_EQ(info.scene_id(), "doors");
  EXPECT_EQ(info.version(), 1);
  EXPECT_EQ(info.digest(), sceneDigest(doors()));
  EXPECT_EQ(info.digest().size(), 64U);
  EXPECT_GE(info.created_unix_ms(), before);
  EXPECT_LE(info.created_unix_ms(), nowMillis());
  EXPECT_EQ(info.hypothesis_count(), expectedHypotheses(doors()));
  EXPECT_GT(info.hypothesis_count(), 1);

  pto::v1::GetSceneResponse got;
  const grpc::Status get = server_.get("doors", 0, &got);
  ASSERT_TRUE(get.ok()) << get.error_message();
  EXPECT_TRUE(MessageDifferencer::Equals(got.info(), info)) << got.info().DebugString();
  EXPECT_TRUE(MessageDifferencer::Equals(got.scene(), doors()));

  pto::v1::ListScenesResponse listed;
  ASSERT_TRUE(server_.list(0, "", &listed).ok());
  ASSERT_EQ(listed.scenes_size(), 1);
  EXPECT_TRUE(MessageDifferencer::Equals(listed.scenes(0), info));
  EXPECT_TRUE(listed.next_page_token().empty());

  pto::v1::DeleteSceneResponse deleted;
  const grpc::Status remove = server_.remove("doors", &deleted);
  ASSERT_TRUE(remove.ok()) << remove.error_message();
  EXPECT_EQ(deleted.versions(), 1);

  const grpc::Status gone = server_.get("doors", 0, &got);
  EXPECT_EQ(gone.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_TRUE(mentions(gone, "scene_id")) << gone.error_message();
  const grpc::Status again = server_.remove("doors", &deleted);
  EXPECT_EQ(again.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_TRUE(mentions(again, "scene_id")) << again.error_message();
  listed.Clear();
  ASSERT_TRUE(server_.list(0, "", &listed).ok());
  EXPECT_EQ(listed.scenes_size(), 0);
}

TEST_F(SceneServiceTest, VersionsGrowAndOldVersionsStayReadable) {
  pto::v1::SceneInfo first;
  pto::v1::SceneInfo second;
  pto::v1::SceneInfo third;
  ASSERT_TRUE(server_.put("d", doors(), &first).ok());
  ASSERT_TRUE(server_.put("d", doors(), &second).ok());
  pto::v1::Scene changed = doors();
  changed.set_description("changed");
  ASSERT_TRUE(server_.put("d", changed, &third).ok());
  EXPECT_EQ(first.version(), 1);
  EXPECT_EQ(second.version(), 2);
  EXPECT_EQ(third.version(), 3);
  EXPECT_EQ(first.digest(), second.digest());  // equal content, equal digest
  EXPECT_NE(first.digest(), third.digest());

  pto::v1::GetSceneResponse got;
  ASSERT_TRUE(server_.get("d", 1, &got).ok());
  EXPECT_EQ(got.info().version(), 1);
  EXPECT_TRUE(MessageDifferencer::Equals(got.scene(), doors()));
  ASSERT_TRUE(server_.get("d", 0, &got).ok());
  EXPECT_EQ(got.info().version(), 3);
  EXPECT_EQ(got.scene().description(), "changed");

  const grpc::Status missing = server_.get("d", 99, &got);
  EXPECT_EQ(missing.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_TRUE(mentions(missing, "version")) << missing.error_message();
  const grpc::Status negative = server_.get("d", -1, &got);
  EXPECT_EQ(negative.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(mentions(negative, "version")) << negative.error_message();

  pto::v1::DeleteSceneResponse deleted;
  ASSERT_TRUE(server_.remove("d", &deleted).ok());
  EXPECT_EQ(deleted.versions(), 3);
  // Versions never repeat, also across a delete.
  pto::v1::SceneInfo fourth;
  ASSERT_TRUE(server_.put("d", doors(), &fourth).ok());
  EXPECT_EQ(fourth.version(), 4);
  ASSERT_TRUE(server_.remove("d", &deleted).ok());
  EXPECT_EQ(deleted.versions(), 1);
}

TEST_F(SceneServiceTest, InvalidSceneIsRejectedWithItsField) {
  pto::v1::Scene bad = doors();
  bad.mutable_robot()->mutable_bounds()->set_x_min(5.0);  // x_max is 4
  const grpc::Status status = server_.put("bad", bad);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(mentions(status, "scene.robot.bounds.x_min")) << status.error_message();
  pto::v1::GetSceneResponse got;
  EXPECT_EQ(server_.get("bad", 0, &got).error_code(), grpc::StatusCode::NOT_FOUND);

  pto::v1::PutSceneRequest no_scene;
  no_scene.set_scene_id("empty");
  pto::v1::SceneInfo info;
  const grpc::Status missing = server_.put(no_scene, &info);
  EXPECT_EQ(missing.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(missing.error_message().rfind("scene", 0), 0U) << missing.error_message();
  EXPECT_EQ(server_.get("empty", 0, &got).error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST_F(SceneServiceTest, BadIdsAreRejected) {
  const std::vector<std::string> bad_ids = {"", ".", "..", "a/b", "has space",
                                            std::string(kMaxSceneIdLength + 1, 'x')};
  for (const std::string& id : bad_ids) {
    const grpc::Status put = server_.put(id, doors());
    EXPECT_EQ(put.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << "'" << id << "'";
    EXPECT_TRUE(mentions(put, "scene_id")) << put.error_message();
    pto::v1::GetSceneResponse got;
    const grpc::Status get = server_.get(id, 0, &got);
    EXPECT_EQ(get.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << "'" << id << "'";
    EXPECT_TRUE(mentions(get, "scene_id")) << get.error_message();
    pto::v1::DeleteSceneResponse deleted;
    const grpc::Status remove = server_.remove(id, &deleted);
    EXPECT_EQ(remove.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << "'" << id << "'";
  }
  // The id is checked before the scene: a bad id with a bad scene names the id.
  pto::v1::Scene bad = doors();
  bad.mutable_robot()->mutable_bounds()->set_x_min(5.0);
  const grpc::Status both = server_.put("a/b", bad);
  EXPECT_TRUE(mentions(both, "scene_id")) << both.error_message();
  EXPECT_TRUE(server_.put(std::string(kMaxSceneIdLength, 'x'), doors()).ok());
}

TEST_F(SceneServiceTest, PagesOverSevenScenes) {
  std::vector<std::string> ids;
  for (int i = 0; i < 7; ++i) {
    ids.push_back("scene-" + std::to_string(i));
    ASSERT_TRUE(server_.put(ids.back(), doors()).ok());
  }
  ASSERT_TRUE(server_.put("scene-3", doors()).ok());  // a second version: listed once, latest

  std::vector<std::string> seen;
  std::vector<int> page_sizes;
  std::string token;
  for (int pages = 0; pages < 10; ++pages) {
    pto::v1::ListScenesResponse page;
    const grpc::Status status = server_.list(3, token, &page);
    ASSERT_TRUE(status.ok()) << status.error_message();
    page_sizes.push_back(page.scenes_size());
    for (const auto& info : page.scenes()) {
      seen.push_back(info.scene_id());
      EXPECT_EQ(info.version(), info.scene_id() == "scene-3" ? 2 : 1);
      EXPECT_EQ(info.hypothesis_count(), expectedHypotheses(doors()));
    }
    token = page.next_page_token();
    if (token.empty()) break;
  }
  EXPECT_EQ(seen, ids);
  EXPECT_EQ(page_sizes, (std::vector<int>{3, 3, 1}));

  pto::v1::ListScenesResponse page;
  const grpc::Status bad_token = server_.list(3, "not a token", &page);
  EXPECT_EQ(bad_token.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(mentions(bad_token, "page_token")) << bad_token.error_message();
  const grpc::Status bad_size = server_.list(-1, "", &page);
  EXPECT_EQ(bad_size.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(mentions(bad_size, "page_size")) << bad_size.error_message();
}

TEST_F(SceneServiceTest, ConcurrentPutsFromFourClients) {
  constexpr int kThreads = 4;
  constexpr int kPutsPerThread = 8;
  std::vector<std::vector<std::int64_t>> shared_versions(kThreads);
  std::atomic<int> failures{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < kPutsPerThread; ++i) {
        pto::v1::SceneInfo info;
        if (!server_.put("shared", doors(), &info).ok()) ++failures;
        shared_versions[static_cast<std::size_t>(t)].push_back(info.version());
        if (!server_.put("own-" + std::to_string(t), doors()).ok()) ++failures;
      }
    });
  }
  for (auto& thread : threads) thread.join();
  EXPECT_EQ(failures.load(), 0);

  std::set<std::int64_t> all;
  for (const auto& versions : shared_versions) {
    for (std::size_t i = 1; i < versions.size(); ++i) EXPECT_LT(versions[i - 1], versions[i]);
    all.insert(versions.begin(), versions.end());
  }
  ASSERT_EQ(all.size(), static_cast<std::size_t>(kThreads * kPutsPerThread));
  EXPECT_EQ(*all.begin(), 1);
  EXPECT_EQ(*all.rbegin(), kThreads * kPutsPerThread);

  pto::v1::ListScenesResponse page;
  ASSERT_TRUE(server_.list(0, "", &page).ok());
  ASSERT_EQ(page.scenes_size(), kThreads + 1);
  for (const auto& info : page.scenes()) {
    EXPECT_EQ(info.version(),
              info.scene_id() == "shared" ? kThreads * kPutsPerThread : kPutsPerThread);
  }
}

// A fresh directory, removed with everything in it.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "pto_scene_service_test_XXXXXX").string();
    PTO_DEMAND(::mkdtemp(pattern.data()) != nullptr);
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] std::string str() const { return path_.string(); }

 private:
  fs::path path_;
};

std::unique_ptr<FileSceneRegistry> openOrDie(const std::string& dir) {
  auto result = FileSceneRegistry::open(dir);
  PTO_DEMAND(result.ok());
  return std::move(result).value();
}

TEST(SceneServicePersistenceTest, ScenesSurviveARestart) {
  const TempDir dir;
  pto::v1::SceneInfo first;
  pto::v1::SceneInfo second;
  {
    const auto registry = openOrDie(dir.str());
    SceneServer server(*registry);
    ASSERT_TRUE(server.put("doors", doors(), &first).ok());
    pto::v1::Scene changed = doors();
    changed.set_description("second");
    ASSERT_TRUE(server.put("doors", changed, &second).ok());
  }  // the server shuts down, then the registry closes
  const auto registry = openOrDie(dir.str());
  SceneServer server(*registry);
  pto::v1::GetSceneResponse got;
  const grpc::Status latest = server.get("doors", 0, &got);
  ASSERT_TRUE(latest.ok()) << latest.error_message();
  // The hypothesis count is recomputed after the restart; created is kept to the millisecond.
  EXPECT_TRUE(MessageDifferencer::Equals(got.info(), second)) << got.info().DebugString();
  EXPECT_EQ(got.scene().description(), "second");
  ASSERT_TRUE(server.get("doors", 1, &got).ok());
  EXPECT_TRUE(MessageDifferencer::Equals(got.info(), first)) << got.info().DebugString();
  EXPECT_TRUE(MessageDifferencer::Equals(got.scene(), doors()));

  pto::v1::SceneInfo third;
  ASSERT_TRUE(server.put("doors", doors(), &third).ok());
  EXPECT_EQ(third.version(), 3);
  EXPECT_EQ(third.digest(), first.digest());
}

}  // namespace
}  // namespace pto::server
