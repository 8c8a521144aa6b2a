// RoadmapStore on real files: an entry written is loaded back; a file for another key, build or
// scene content, a corrupt or truncated file are refused (logged, removed), never thrown; open
// cleans temporaries and the files of gone versions; the disk bound deletes the oldest written; a
// second store on a directory in use is refused.

#include "pto/server/roadmap_store.h"

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <gtest/gtest.h>

namespace pto::server {
namespace {

namespace fs = std::filesystem;

std::string tempDir() {
  const fs::path dir =
      fs::temp_directory_path() /
      ("pto-roadmaps-" + std::to_string(::getpid()) + "-" +
       std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
  fs::create_directories(dir);
  return dir.string();
}

RoadmapStore::Entry entryOf(std::size_t n) {
  auto s = std::make_shared<core::RoadmapSnapshot>();
  s->hypothesis_count = 3;
  s->dimension = 2;
  for (std::size_t i = 0; i < n; ++i) {
    core::RoadmapSnapshot::Vertex v;
    v.configuration = {static_cast<double>(i), 0.5};
    v.valid = core::HypothesisSet(3, true);
    v.goal = core::HypothesisSet(3);
    s->vertices.push_back(v);
  }
  s->masks.push_back(core::HypothesisSet(3, true));
  if (n > 1) s->edges.push_back({0, 1, 1.0, 0, true});
  auto extra = std::make_shared<const std::vector<core::Configuration>>(
      std::vector<core::Configuration>{{9.0, 9.5}});
  return {s, extra};
}

// Stored versions and their digests, as the registry would answer.
struct Scenes {
  std::map<std::pair<std::string, std::int64_t>, std::string> digests;
  RoadmapStore::Options options(const std::string& dir, std::size_t max_bytes = 0) {
    RoadmapStore::Options o;
    o.dir = dir;
    o.max_bytes = max_bytes;
    o.build = "test-build";
    o.digest = [this](const std::string& id, std::int64_t version) -> std::optional<std::string> {
      const auto it = digests.find({id, version});
      if (it == digests.end()) return std::nullopt;
      return it->second;
    };
    return o;
  }
};

const std::string kKey = "doors\n1\nopts";
const std::string kOther = "doors\n1\nother-opts";

std::string readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void writeBytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

TEST(RoadmapStore, AnEntryWrittenIsLoadedBackAfterAReopen) {
  Scenes scenes;
  scenes.digests[{"doors", 1}] = "d1";
  const std::string dir = tempDir();
  {
    auto store = RoadmapStore::open(scenes.options(dir));
    EXPECT_FALSE(store->load(kKey));  // no file yet: not a failure
    store->save(kKey, entryOf(5));
    store->flush();
    EXPECT_EQ(store->stats().writes, 1u);
    EXPECT_GT(store->stats().bytes_written, 0u);
    EXPECT_TRUE(fs::exists(store->pathOf(kKey)));
  }
  auto store = RoadmapStore::open(scenes.options(dir));
  EXPECT_EQ(store->stats().files, 1u);
  const auto loaded = store->load(kKey);
  ASSERT_TRUE(loaded);
  EXPECT_EQ(loaded->snapshot->vertices.size(), 5u);
  EXPECT_EQ(loaded->snapshot->edges.size(), 1u);
  ASSERT_EQ(loaded->extra->size(), 1u);
  EXPECT_EQ((*loaded->extra)[0], (core::Configuration{9.0, 9.5}));
  EXPECT_EQ(store->stats().loads, 1u);
  EXPECT_FALSE(store->load(kOther));  // other options: its own file, none
  EXPECT_EQ(store->stats().load_failures, 0u);
}

TEST(RoadmapStore, CorruptTruncatedAndForeignFilesAreRefusedAndRemoved) {
  Scenes scenes;
  scenes.digests[{"doors", 1}] = "d1";
  const std::string dir = tempDir();
  auto store = RoadmapStore::open(scenes.options(dir));
  store->save(kKey, entryOf(40));
  store->flush();
  const std::string path = store->pathOf(kKey);
  const std::string good = readBytes(path);
  std::uint64_t failures = 0;
  const auto refused = [&](const std::string& bytes, const std::string& key) {
    writeBytes(store->pathOf(key), bytes);
    const bool loaded = store->load(key).has_value();
    EXPECT_FALSE(fs::exists(store->pathOf(key))) << "a refused file is removed";
    EXPECT_EQ(store->stats().load_failures, ++failures);
    return !loaded;
  };
  EXPECT_TRUE(refused(good.substr(0, good.size() / 2), kKey));  // truncated
  std::string flipped = good;
  flipped[good.size() / 3] = static_cast<char>(flipped[good.size() / 3] ^ 0x10);
  EXPECT_TRUE(refused(flipped, kKey));                 // a bit flipped
  EXPECT_TRUE(refused(good, kOther));                  // another key's file under this name
  EXPECT_TRUE(refused("not a roadmap at all", kKey));  // foreign
  scenes.digests[{"doors", 1}] = "d1-changed";
  EXPECT_TRUE(refused(good, kKey));  // the version's content is not the one it was built on
  scenes.digests.clear();
  EXPECT_TRUE(refused(good, kKey));  // the version is gone
  // And a good file is still used.
  scenes.digests[{"doors", 1}] = "d1";
  writeBytes(path, good);
  EXPECT_TRUE(store->load(kKey));
}

TEST(RoadmapStore, OpenRemovesTemporariesAndFilesOfGoneVersionsOrOtherBuilds) {
  Scenes scenes;
  scenes.digests[{"doors", 1}] = "d1";
  scenes.digests[{"doors", 2}] = "d2";
  const std::string dir = tempDir();
  const std::string v2 = "doors\n2\nopts";
  {
    auto store = RoadmapStore::open(scenes.options(dir));
    store->save(kKey, entryOf(3));
    store->save(v2, entryOf(3));
  }
  writeBytes(dir + "/.x.roadmap.tmp-123456", "half a write");
  writeBytes(dir + "/notes.txt", "not ours");
  scenes.digests.erase({"doors", 2});
  auto store = RoadmapStore::open(scenes.options(dir));
  EXPECT_FALSE(fs::exists(dir + "/.x.roadmap.tmp-123456"));
  EXPECT_TRUE(fs::exists(dir + "/notes.txt"));
  EXPECT_TRUE(fs::exists(store->pathOf(kKey)));
  EXPECT_FALSE(fs::exists(store->pathOf(v2)));
  EXPECT_EQ(store->stats().files, 1u);
  RoadmapStore::Options other = scenes.options(dir);
  other.build = "another-build";
  store.reset();
  auto rebuilt = RoadmapStore::open(other);
  EXPECT_EQ(rebuilt->stats().files, 0u);
  EXPECT_FALSE(fs::exists(rebuilt->pathOf(kKey)));
}

TEST(RoadmapStore, TheDiskBoundDeletesTheOldestWrittenFirst) {
  Scenes scenes;
  for (std::int64_t v = 1; v <= 3; ++v) scenes.digests[{"s", v}] = "d";
  const std::string dir = tempDir();
  std::size_t one = 0;
  {
    auto probe = RoadmapStore::open(scenes.options(tempDir()));
    probe->save("s\n1\no", entryOf(200));
    probe->flush();
    one = probe->stats().disk_bytes;
  }
  auto store = RoadmapStore::open(scenes.options(dir, one * 2 + one / 2));  // room for two
  for (std::int64_t v = 1; v <= 3; ++v) {
    store->save("s\n" + std::to_string(v) + "\no", entryOf(200));
    store->flush();
  }
  EXPECT_FALSE(fs::exists(store->pathOf("s\n1\no")));
  EXPECT_TRUE(fs::exists(store->pathOf("s\n2\no")));
  EXPECT_TRUE(fs::exists(store->pathOf("s\n3\no")));
  EXPECT_EQ(store->stats().files, 2u);
  EXPECT_LE(store->stats().disk_bytes, one * 2 + one / 2);
  EXPECT_EQ(store->stats().files_removed, 1u);
  // A file larger than the whole bound is not kept.
  store->save("s\n1\no", entryOf(2000));
  store->flush();
  EXPECT_FALSE(fs::exists(store->pathOf("s\n1\no")));
  EXPECT_TRUE(fs::exists(store->pathOf("s\n3\no")));
}

TEST(RoadmapStore, OneStoreUsesADirectoryAtATime) {
  Scenes scenes;
  scenes.digests[{"doors", 1}] = "d1";
  const std::string dir = tempDir();
  auto store = RoadmapStore::open(scenes.options(dir));
  try {
    (void)RoadmapStore::open(scenes.options(dir));
    ADD_FAILURE() << "a second store opened " << dir;
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "directory " + dir + " is in use by another pto-server (process " +
                  std::to_string(::getpid()) + "): each server needs a roadmap directory of its own");
  }
  // The refused one touched nothing: the first writes on, and its lock is no roadmap file.
  store->save(kKey, entryOf(3));
  store->flush();
  EXPECT_TRUE(fs::exists(store->pathOf(kKey)));
  EXPECT_EQ(store->stats().files, 1u);
  EXPECT_EQ(store->stats().load_failures, 0u);
  store.reset();  // releases the directory
  auto next = RoadmapStore::open(scenes.options(dir));
  EXPECT_EQ(next->stats().files, 1u);
  EXPECT_TRUE(next->load(kKey).has_value());
}

}  // namespace
}  // namespace pto::server
