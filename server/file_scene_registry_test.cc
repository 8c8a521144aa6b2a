#include "pto/server/file_scene_registry.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "pto/server/in_memory_scene_registry.h"
#include "pto/server/postgres_scene_registry.h"
#include "pto/server/testing/postgres_cluster.h"

namespace pto::server {
namespace {

namespace fs = std::filesystem;

pto::v1::Scene sceneWith(const std::string& description) {
  pto::v1::Scene scene;
  scene.set_id("s");
  scene.set_description(description);
  scene.add_start(1.0);
  scene.add_start(2.0);
  return scene;
}

// A fresh directory per test, removed with everything in it.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "pto_registry_test_XXXXXX").string();
    PTO_DEMAND(::mkdtemp(pattern.data()) != nullptr);
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    fs::permissions(path_, fs::perms::owner_all, fs::perm_options::add, ec);
    for (const auto& entry : fs::recursive_directory_iterator(path_, ec)) {
      fs::permissions(entry.path(), fs::perms::owner_all, fs::perm_options::add, ec);
    }
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  [[nodiscard]] const fs::path& path() const { return path_; }
  [[nodiscard]] std::string str() const { return path_.string(); }

 private:
  fs::path path_;
};

std::unique_ptr<FileSceneRegistry> openOrDie(const std::string& dir) {
  auto result = FileSceneRegistry::open(dir);
  if (!result.ok()) ADD_FAILURE() << result.error().toString();
  PTO_DEMAND(result.ok());
  return std::move(result).value();
}

SceneRecord putOrDie(SceneRegistry& registry, const std::string& id,
                     const pto::v1::Scene& scene) {
  auto result = registry.put(id, scene);
  if (!result.ok()) ADD_FAILURE() << result.error().toString();
  PTO_DEMAND(result.ok());
  return result.value();
}

std::vector<std::string> allIds(const SceneRegistry& registry, int page_size) {
  std::vector<std::string> ids;
  std::string token;
  do {
    const auto page = registry.list(page_size, token);
    PTO_DEMAND(page.ok());
    for (const auto& record : page.value().records) ids.push_back(record.id);
    token = page.value().next_page_token;
  } while (!token.empty());
  return ids;
}

// ---- The interface's contract, for both embedded registries ------------------------------------

enum class Store { kInMemory, kFile, kPostgres };

// One cluster for the whole test program, started on first use (stopped at exit); each test
// gets a database of its own.
const testing::PostgresCluster& postgresCluster() {
  static const testing::PostgresCluster cluster;
  return cluster;
}

class SceneRegistryContract : public ::testing::TestWithParam<Store> {
 protected:
  void SetUp() override {
    switch (GetParam()) {
      case Store::kInMemory:
        registry_ = std::make_unique<InMemorySceneRegistry>();
        break;
      case Store::kFile:
        registry_ = openOrDie(dir_.str() + "/data");
        break;
      case Store::kPostgres:
        registry_ = openPostgres();
        break;
    }
  }
  static std::unique_ptr<SceneRegistry> openPostgres() {
    const testing::PostgresCluster& cluster = postgresCluster();
    // CI installs postgresql-15 (scripts/install-deps.sh); elsewhere the case says why it skips.
    if (!cluster.available()) return nullptr;
    static int databases = 0;
    const std::string url = cluster.freshDatabase("contract_" + std::to_string(++databases));
    auto opened = PostgresSceneRegistry::open(url);
    EXPECT_TRUE(opened.ok()) << (opened.ok() ? "" : opened.error().toString());
    return opened.ok() ? std::move(opened).value() : nullptr;
  }
  SceneRegistry& registry() { return *registry_; }

  TempDir dir_;
  std::unique_ptr<SceneRegistry> registry_;
};

#define PTO_NEEDS_REGISTRY()                                                         \
  if (registry_ == nullptr) GTEST_SKIP() << postgresCluster().error()

TEST_P(SceneRegistryContract, PutGetListRemove) {
  PTO_NEEDS_REGISTRY();
  const SceneRecord a = putOrDie(registry(), "a", sceneWith("one"));
  EXPECT_EQ(a.id, "a");
  EXPECT_EQ(a.version, 1);
  EXPECT_EQ(a.digest, sceneDigest(sceneWith("one")));
  EXPECT_EQ(a.digest.size(), 64u);
  const auto got = registry().get("a");
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(got.value().record.version, 1);
  EXPECT_EQ(got.value().record.created, a.created);
  EXPECT_EQ(got.value().scene->description(), "one");

  (void)putOrDie(registry(), "b", sceneWith("two"));
  EXPECT_EQ(allIds(registry(), 0), (std::vector<std::string>{"a", "b"}));

  const auto removed = registry().remove("a");
  ASSERT_TRUE(removed.ok());
  EXPECT_TRUE(removed.value());
  const auto again = registry().remove("a");
  ASSERT_TRUE(again.ok());
  EXPECT_FALSE(again.value());
  const auto gone = registry().get("a");
  ASSERT_FALSE(gone.ok());
  EXPECT_EQ(gone.error().code, RegistryErrorCode::kNotFound);
  EXPECT_EQ(gone.error().field, "scene_id");
  EXPECT_EQ(allIds(registry(), 0), (std::vector<std::string>{"b"}));
  // The removed scene a job still holds is untouched.
  EXPECT_EQ(got.value().scene->description(), "one");
}

TEST_P(SceneRegistryContract, VersionsIncreaseAndOldOnesStayReadable) {
  PTO_NEEDS_REGISTRY();
  for (int i = 1; i <= 3; ++i) {
    EXPECT_EQ(putOrDie(registry(), "a", sceneWith("v" + std::to_string(i))).version, i);
  }
  EXPECT_EQ(putOrDie(registry(), "other", sceneWith("x")).version, 1);
  EXPECT_EQ(registry().get("a").value().scene->description(), "v3");
  EXPECT_EQ(registry().get("a", 1).value().scene->description(), "v1");
  EXPECT_EQ(registry().get("a", 2).value().record.version, 2);
  const auto missing = registry().get("a", 4);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().code, RegistryErrorCode::kNotFound);
  EXPECT_EQ(missing.error().field, "version");
  const auto bad = registry().get("a", 0);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().code, RegistryErrorCode::kInvalidArgument);
  EXPECT_EQ(bad.error().field, "version");
  // list shows the latest version.
  EXPECT_EQ(registry().list(0, "").value().records[0].version, 3);
  // Versions continue after a remove, so (id, version) never names two scenes.
  ASSERT_TRUE(registry().remove("a").ok());
  EXPECT_EQ(putOrDie(registry(), "a", sceneWith("new")).version, 4);
  EXPECT_FALSE(registry().get("a", 3).ok());
}

TEST_P(SceneRegistryContract, RetentionKeepsTheLatestVersionsAndPinnedOnesAndNumbersGoOn) {
  PTO_NEEDS_REGISTRY();
  VersionRetention retention;
  retention.keep_versions = 2;
  retention.pinned = [](const std::string& id, std::int64_t version) {
    return id == "a" && version == 1;
  };
  registry().setRetention(retention);
  for (int i = 1; i <= 5; ++i) putOrDie(registry(), "a", sceneWith("v" + std::to_string(i)));
  EXPECT_EQ(registry().get("a", 1).value().scene->description(), "v1");  // pinned
  for (const std::int64_t dropped : {2, 3}) {
    const auto gone = registry().get("a", dropped);
    ASSERT_FALSE(gone.ok()) << dropped;
    EXPECT_EQ(gone.error().code, RegistryErrorCode::kNotFound);
    EXPECT_EQ(gone.error().field, "version");
  }
  EXPECT_EQ(registry().get("a", 4).value().scene->description(), "v4");
  EXPECT_EQ(registry().get("a").value().record.version, 5);
  // Version numbers are never reused, and the latest is always kept.
  retention.keep_versions = 1;
  retention.pinned = nullptr;
  registry().setRetention(retention);
  EXPECT_EQ(putOrDie(registry(), "a", sceneWith("v6")).version, 6);
  EXPECT_FALSE(registry().get("a", 1).ok());
  EXPECT_FALSE(registry().get("a", 5).ok());
  EXPECT_EQ(registry().get("a").value().scene->description(), "v6");
  // keep_versions 0 keeps everything.
  registry().setRetention(VersionRetention{});
  for (int i = 7; i <= 9; ++i) putOrDie(registry(), "a", sceneWith("v" + std::to_string(i)));
  EXPECT_TRUE(registry().get("a", 6).ok());
}

TEST_P(SceneRegistryContract, DigestIsStableAndFollowsContent) {
  PTO_NEEDS_REGISTRY();
  const SceneRecord one = putOrDie(registry(), "a", sceneWith("same"));
  const SceneRecord two = putOrDie(registry(), "b", sceneWith("same"));
  const SceneRecord three = putOrDie(registry(), "a", sceneWith("different"));
  EXPECT_EQ(one.digest, two.digest);
  EXPECT_NE(one.digest, three.digest);
  EXPECT_EQ(sceneDigest(sceneWith("same")), sceneDigest(sceneWith("same")));
  // SHA-256 of the empty message.
  EXPECT_EQ(sceneDigest(pto::v1::Scene()),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
}

TEST_P(SceneRegistryContract, PagesAcrossSeveralPages) {
  PTO_NEEDS_REGISTRY();
  std::vector<std::string> expected;
  for (int i = 0; i < 23; ++i) {
    const std::string id = "scene-" + std::string(i < 10 ? "0" : "") + std::to_string(i);
    expected.push_back(id);
  }
  for (auto it = expected.rbegin(); it != expected.rend(); ++it) {
    (void)putOrDie(registry(), *it, sceneWith(*it));  // put out of order; listed by id
  }
  const auto first = registry().list(5, "");
  ASSERT_TRUE(first.ok());
  EXPECT_EQ(first.value().records.size(), 5u);
  EXPECT_FALSE(first.value().next_page_token.empty());
  EXPECT_EQ(allIds(registry(), 5), expected);
  EXPECT_EQ(allIds(registry(), 23), expected);
  EXPECT_EQ(allIds(registry(), 1000000), expected);  // clamped

  // Removing and adding ids between pages neither repeats nor skips the others.
  const auto page = registry().list(10, "");
  ASSERT_TRUE(page.ok());
  ASSERT_TRUE(registry().remove("scene-10").ok());
  (void)putOrDie(registry(), "scene-00a", sceneWith("early"));  // before the token: not seen
  const auto next = registry().list(10, page.value().next_page_token);
  ASSERT_TRUE(next.ok());
  EXPECT_EQ(next.value().records.front().id, "scene-11");

  const auto negative = registry().list(-1, "");
  ASSERT_FALSE(negative.ok());
  EXPECT_EQ(negative.error().field, "page_size");
  const auto token = registry().list(5, "not a token!");
  ASSERT_FALSE(token.ok());
  EXPECT_EQ(token.error().field, "page_token");
}

TEST_P(SceneRegistryContract, RejectsBadIdsNamingTheField) {
  PTO_NEEDS_REGISTRY();
  for (const std::string& id : {std::string(), std::string(129, 'a'), std::string("a/b"),
                                std::string("a b"), std::string(".."), std::string("."),
                                std::string("caf\xc3\xa9"), std::string("a\0b", 3)}) {
    const auto put = registry().put(id, sceneWith("x"));
    ASSERT_FALSE(put.ok()) << id;
    EXPECT_EQ(put.error().code, RegistryErrorCode::kInvalidArgument);
    EXPECT_EQ(put.error().field, "scene_id");
    EXPECT_EQ(registry().get(id).error().field, "scene_id");
    EXPECT_EQ(registry().remove(id).error().field, "scene_id");
  }
  EXPECT_TRUE(registry().put(std::string(128, 'a'), sceneWith("x")).ok());
  EXPECT_TRUE(registry().put("A-z_0.9", sceneWith("x")).ok());
  EXPECT_EQ(allIds(registry(), 0).size(), 2u);
}

TEST_P(SceneRegistryContract, ConcurrentPutsAllLandWithDistinctVersions) {
  PTO_NEEDS_REGISTRY();
  constexpr int kThreads = 4;
  constexpr int kPerThread = 10;
  std::vector<std::vector<std::int64_t>> versions(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < kPerThread; ++i) {
        const auto result = registry().put("shared", sceneWith(std::to_string(t * 100 + i)));
        if (result.ok()) versions[t].push_back(result.value().version);
        (void)registry().list(0, "");
        (void)registry().get("shared");
      }
    });
  }
  for (auto& thread : threads) thread.join();
  std::set<std::int64_t> all;
  for (const auto& v : versions) all.insert(v.begin(), v.end());
  EXPECT_EQ(all.size(), static_cast<std::size_t>(kThreads * kPerThread));
  EXPECT_EQ(*all.begin(), 1);
  EXPECT_EQ(*all.rbegin(), kThreads * kPerThread);
  for (std::int64_t v = 1; v <= kThreads * kPerThread; ++v) {
    EXPECT_TRUE(registry().get("shared", v).ok());
  }
}

INSTANTIATE_TEST_SUITE_P(Registry, SceneRegistryContract,
                         ::testing::Values(Store::kInMemory, Store::kFile, Store::kPostgres),
                         [](const auto& param_info) {
                           switch (param_info.param) {
                             case Store::kInMemory:
                               return "InMemory";
                             case Store::kFile:
                               return "File";
                             case Store::kPostgres:
                               return "Postgres";
                           }
                           return "Unknown";
                         });

// ---- FileSceneRegistry -------------------------------------------------------------------------

TEST(FileSceneRegistry, PersistsAcrossRestart) {
  const TempDir dir;
  SceneRecord a2, b1;
  {
    auto registry = openOrDie(dir.str());
    (void)putOrDie(*registry, "a", sceneWith("a1"));
    a2 = putOrDie(*registry, "a", sceneWith("a2"));
    b1 = putOrDie(*registry, "b", sceneWith("b1"));
    (void)putOrDie(*registry, "c", sceneWith("c1"));
    ASSERT_TRUE(registry->remove("c").ok());
  }
  EXPECT_TRUE(fs::exists(dir.path() / "scenes" / "a" / "2.pb"));
  auto registry = openOrDie(dir.str());
  EXPECT_EQ(registry->loadReport().versions_loaded, 3);
  EXPECT_EQ(registry->loadReport().ids_loaded, 2);
  EXPECT_TRUE(registry->loadReport().skipped.empty());
  EXPECT_EQ(allIds(*registry, 0), (std::vector<std::string>{"a", "b"}));
  const auto a = registry->get("a");
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a.value().record.version, 2);
  EXPECT_EQ(a.value().record.digest, a2.digest);
  EXPECT_EQ(a.value().record.created, a2.created);
  EXPECT_EQ(a.value().scene->SerializeAsString(), sceneWith("a2").SerializeAsString());
  EXPECT_EQ(registry->get("a", 1).value().scene->description(), "a1");
  EXPECT_EQ(registry->get("b").value().record.created, b1.created);
  EXPECT_FALSE(registry->get("c").ok());
  // Numbering continues where it stopped, removed versions included.
  EXPECT_EQ(putOrDie(*registry, "a", sceneWith("a3")).version, 3);
  EXPECT_EQ(putOrDie(*registry, "c", sceneWith("c2")).version, 2);
}

TEST(FileSceneRegistry, DroppedVersionsLeaveTheDiskAndStayGoneAfterARestart) {
  const TempDir dir;
  {
    auto registry = openOrDie(dir.str());
    VersionRetention retention;
    retention.keep_versions = 2;
    registry->setRetention(retention);
    for (int i = 1; i <= 4; ++i) putOrDie(*registry, "a", sceneWith("a" + std::to_string(i)));
  }
  EXPECT_FALSE(fs::exists(dir.path() / "scenes" / "a" / "1.pb"));
  EXPECT_FALSE(fs::exists(dir.path() / "scenes" / "a" / "2.pb"));
  EXPECT_TRUE(fs::exists(dir.path() / "scenes" / "a" / "3.pb"));
  auto registry = openOrDie(dir.str());
  EXPECT_EQ(registry->loadReport().versions_loaded, 2);
  EXPECT_FALSE(registry->get("a", 2).ok());
  EXPECT_EQ(putOrDie(*registry, "a", sceneWith("a5")).version, 5);
}

TEST(FileSceneRegistry, IgnoresTempFilesAndCorruptVersionsAtLoad) {
  const TempDir dir;
  {
    auto registry = openOrDie(dir.str());
    (void)putOrDie(*registry, "a", sceneWith("a1"));
    (void)putOrDie(*registry, "a", sceneWith(std::string(200, 'x')));
    (void)putOrDie(*registry, "b", sceneWith("b1"));
  }
  const fs::path a = dir.path() / "scenes" / "a";
  // A crash mid-write leaves a temporary file; a torn write leaves a truncated version.
  std::ofstream(a / ".3.pb.tmp-abc123") << "partial";
  fs::resize_file(a / "2.pb", fs::file_size(a / "2.pb") / 2);
  std::ofstream(dir.path() / "scenes" / "b" / "7.pb") << "garbage that is no envelope";

  auto registry = openOrDie(dir.str());
  EXPECT_EQ(registry->loadReport().versions_loaded, 2);
  EXPECT_EQ(registry->loadReport().skipped.size(), 3u);
  EXPECT_FALSE(fs::exists(a / ".3.pb.tmp-abc123"));  // stray temp files are deleted
  const auto latest = registry->get("a");
  ASSERT_TRUE(latest.ok());
  EXPECT_EQ(latest.value().record.version, 1);  // the torn version 2 is never served
  EXPECT_FALSE(registry->get("a", 2).ok());
  EXPECT_EQ(registry->get("b").value().record.version, 1);
  // The numbers of skipped files are not reused.
  EXPECT_EQ(putOrDie(*registry, "a", sceneWith("a3")).version, 3);
  EXPECT_EQ(putOrDie(*registry, "b", sceneWith("b8")).version, 8);
}

TEST(FileSceneRegistry, ChecksumCatchesACorruptedSceneThatStillParses) {
  const TempDir dir;
  {
    auto registry = openOrDie(dir.str());
    (void)putOrDie(*registry, "a", sceneWith("a1"));
  }
  // Flip one byte inside the scene: it still parses, but the checksum no longer matches.
  const fs::path file = dir.path() / "scenes" / "a" / "1.pb";
  std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(8);
  f.put('Z');
  f.close();
  auto registry = openOrDie(dir.str());
  EXPECT_FALSE(registry->get("a").ok());
  ASSERT_EQ(registry->loadReport().skipped.size(), 1u);
  EXPECT_NE(registry->loadReport().skipped[0].find("1.pb: checksum mismatch"), std::string::npos)
      << registry->loadReport().skipped[0];
}

TEST(FileSceneRegistry, UnwritableDirectoryGivesAnErrorNamingThePath) {
  const TempDir dir;
  auto registry = openOrDie(dir.str());
  (void)putOrDie(*registry, "a", sceneWith("a1"));
  const fs::path scenes = dir.path() / "scenes";
  const bool root = ::geteuid() == 0;  // chmod does not stop root: replace scenes/ by a file
  if (root) {
    fs::rename(scenes, dir.path() / "moved");
    std::ofstream(scenes) << "not a directory";
  } else {
    fs::permissions(scenes / "a", fs::perms::owner_read | fs::perms::owner_exec);
    fs::permissions(scenes, fs::perms::owner_read | fs::perms::owner_exec);
  }
  for (const char* id : {"a", "new"}) {
    const auto put = registry->put(id, sceneWith("fails"));
    ASSERT_FALSE(put.ok()) << id;
    EXPECT_EQ(put.error().code, RegistryErrorCode::kStorage);
    EXPECT_EQ(put.error().field, "data_dir");
    EXPECT_NE(put.error().message.find(scenes.string()), std::string::npos) << put.error().message;
  }
  if (!root) {
    const auto remove = registry->remove("a");
    ASSERT_FALSE(remove.ok());
    EXPECT_EQ(remove.error().code, RegistryErrorCode::kStorage);
  }
  // Nothing changed in memory.
  EXPECT_EQ(registry->get("a").value().record.version, 1);
  EXPECT_FALSE(registry->get("new").ok());
  EXPECT_EQ(allIds(*registry, 0), (std::vector<std::string>{"a"}));
}

TEST(FileSceneRegistry, DataDirUnderARegularFileFailsToOpen) {
  const TempDir dir;
  std::ofstream(dir.path() / "file") << "x";
  const auto result = FileSceneRegistry::open((dir.path() / "file" / "data").string());
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.error().code, RegistryErrorCode::kStorage);
  EXPECT_EQ(result.error().field, "data_dir");
  EXPECT_NE(result.error().message.find((dir.path() / "file").string()), std::string::npos)
      << result.error().message;
  const auto is_file = FileSceneRegistry::open((dir.path() / "file").string());
  ASSERT_FALSE(is_file.ok());
  EXPECT_EQ(is_file.error().code, RegistryErrorCode::kStorage);
}

TEST(FileSceneRegistry, InterruptedRemoveIsCompletedAtLoad) {
  const TempDir dir;
  {
    auto registry = openOrDie(dir.str());
    (void)putOrDie(*registry, "a", sceneWith("a1"));
    (void)putOrDie(*registry, "a", sceneWith("a2"));
  }
  // The tombstone is written but the version files are still there (a crash in remove()).
  std::ofstream(dir.path() / "scenes" / "a" / "removed") << "2\n";
  auto registry = openOrDie(dir.str());
  EXPECT_FALSE(registry->get("a").ok());
  EXPECT_FALSE(fs::exists(dir.path() / "scenes" / "a" / "1.pb"));
  EXPECT_EQ(putOrDie(*registry, "a", sceneWith("a3")).version, 3);
}

}  // namespace
}  // namespace pto::server
