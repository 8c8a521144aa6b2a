// Roadmap files (roadmap_snapshot_file.h): a planner's roadmap and merged configurations survive
// the round trip field for field; truncated, bit-flipped, foreign and out-of-range files throw
// InvalidInputError naming the field, never crash.

#include "pto/io/roadmap_snapshot_file.h"

#include <random>

#include <gtest/gtest.h>

#include "pto/core/base/errors.h"
#include "pto/core/planning/planner.h"
#include "pto/core/testing/test_scenes.h"

namespace pto::io {
namespace {

core::RoadmapSnapshot plannerSnapshot() {
  core::Scene scene = core::testing::twoDoorScene();
  scene.planner.max_iterations = 120;
  core::Planner planner(core::Problem::create(std::move(scene)));
  (void)planner.solve();
  core::RoadmapSnapshot s = *planner.roadmapSnapshot();
  // Fields a doors roadmap leaves at their defaults.
  s.edges.front().checked = false;
  s.vertices.front().clearance.parts = {0.25F, 0.5F};
  return s;
}

RoadmapFileHeader header() { return {"1.2.3", "doors\n1\noptions", std::string(64, 'a')}; }

const std::vector<core::Configuration> kExtra = {{0.5, -1.0, 0.25}, {1.5, 2.0, -3.0}};

void expectEqual(const core::RoadmapSnapshot& a, const core::RoadmapSnapshot& b) {
  EXPECT_EQ(a.hypothesis_count, b.hypothesis_count);
  EXPECT_EQ(a.dimension, b.dimension);
  EXPECT_EQ(a.symmetric, b.symmetric);
  EXPECT_EQ(a.collision_precision, b.collision_precision);
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  for (std::size_t i = 0; i < a.vertices.size(); ++i) {
    const auto& u = a.vertices[i];
    const auto& v = b.vertices[i];
    EXPECT_EQ(u.configuration, v.configuration) << i;
    EXPECT_TRUE(u.valid == v.valid && u.goal == v.goal) << i;
    EXPECT_EQ(u.partition, v.partition) << i;
    EXPECT_EQ(u.clearance.static_distance, v.clearance.static_distance) << i;
    EXPECT_EQ(u.clearance.solids, v.clearance.solids) << i;
    EXPECT_EQ(u.clearance.parts, v.clearance.parts) << i;
  }
  ASSERT_EQ(a.edges.size(), b.edges.size());
  for (std::size_t i = 0; i < a.edges.size(); ++i) {
    const auto& e = a.edges[i];
    const auto& f = b.edges[i];
    EXPECT_TRUE(e.from == f.from && e.to == f.to && e.cost == f.cost && e.mask == f.mask &&
                e.checked == f.checked) << i;
  }
  EXPECT_EQ(a.tree_vertices, b.tree_vertices);
  ASSERT_EQ(a.masks.size(), b.masks.size());
  for (std::size_t i = 0; i < a.masks.size(); ++i) EXPECT_TRUE(a.masks[i] == b.masks[i]) << i;
  ASSERT_EQ(a.partitions.size(), b.partitions.size());
  for (std::size_t p = 0; p < a.partitions.size(); ++p) {
    ASSERT_EQ(a.partitions[p].size(), b.partitions[p].size());
    for (std::size_t c = 0; c < a.partitions[p].size(); ++c) {
      EXPECT_TRUE(a.partitions[p][c].hypotheses == b.partitions[p][c].hypotheses);
      EXPECT_EQ(a.partitions[p][c].seen, b.partitions[p][c].seen);
    }
  }
}

// The field a decode failure names, or "" when it decoded.
std::string failure(std::string_view bytes) {
  try {
    (void)decodeRoadmapFile(bytes);
  } catch (const core::InvalidInputError& e) {
    return e.field();
  }
  return "";
}

TEST(RoadmapFile, RoundTripsAPlannersRoadmapAndMergedConfigurations) {
  const core::RoadmapSnapshot s = plannerSnapshot();
  ASSERT_GT(s.vertices.size(), 50u);
  ASSERT_FALSE(s.partitions.empty());
  ASSERT_GT(s.tree_vertices.size(), 2u);  // the planner's best tree
  const std::string bytes = encodeRoadmapFile(header(), s, kExtra);
  const RoadmapFile file = decodeRoadmapFile(bytes);
  EXPECT_EQ(file.header.build, "1.2.3");
  EXPECT_EQ(file.header.key, header().key);
  EXPECT_EQ(file.header.scene_digest, header().scene_digest);
  expectEqual(s, file.snapshot);
  EXPECT_EQ(file.extra, kExtra);
  const RoadmapFileHeader h = decodeRoadmapFileHeader(std::string_view(bytes).substr(0, 200));
  EXPECT_EQ(h.key, header().key);
  // Encoding is a function of the content: the same bytes again.
  EXPECT_EQ(encodeRoadmapFile(header(), file.snapshot, file.extra), bytes);
}

TEST(RoadmapFile, EveryTruncationAndEveryBitFlipIsRefused) {
  const std::string bytes = encodeRoadmapFile(header(), plannerSnapshot(), kExtra);
  std::mt19937_64 rng(7);
  // Truncated: 300 lengths spread over the file, and the last 16.
  for (int i = 0; i < 316; ++i) {
    const std::size_t n = i < 300 ? bytes.size() * static_cast<std::size_t>(i) / 300
                                  : bytes.size() - static_cast<std::size_t>(i - 299);
    EXPECT_NE(failure(std::string_view(bytes).substr(0, n)), "") << "length " << n;
  }
  // One bit flipped anywhere (header, content or checksum): FNV-1a changes with any one byte.
  for (int i = 0; i < 400; ++i) {
    std::string flipped = bytes;
    const std::size_t at = rng() % flipped.size();
    flipped[at] = static_cast<char>(flipped[at] ^ (1 << (rng() % 8)));
    EXPECT_NE(failure(flipped), "") << "byte " << at;
  }
  // Bytes appended, and a foreign file.
  EXPECT_EQ(failure(bytes + "x"), "roadmap_file.checksum");
  EXPECT_EQ(failure(std::string(1000, 'z')), "roadmap_file.magic");
  EXPECT_EQ(failure(""), "roadmap_file");
}

TEST(RoadmapFile, OutOfRangeContentIsRefusedEvenWithAGoodChecksum) {
  core::RoadmapSnapshot s = plannerSnapshot();
  s.edges[3].to = static_cast<int>(s.vertices.size());
  EXPECT_EQ(failure(encodeRoadmapFile(header(), s, {})), "roadmap_file.edges[3].to");
  s = plannerSnapshot();
  s.edges[2].mask = static_cast<int>(s.masks.size());
  EXPECT_EQ(failure(encodeRoadmapFile(header(), s, {})), "roadmap_file.edges[2].mask");
  s = plannerSnapshot();
  s.vertices[4].partition = static_cast<int>(s.partitions.size());
  EXPECT_EQ(failure(encodeRoadmapFile(header(), s, {})), "roadmap_file.vertices[4].partition");
  s = plannerSnapshot();
  s.vertices[1].configuration[0] = std::nan("");
  EXPECT_EQ(failure(encodeRoadmapFile(header(), s, {})),
            "roadmap_file.vertices[1].configuration");
  s = plannerSnapshot();
  s.tree_vertices.back() = static_cast<int>(s.vertices.size());
  EXPECT_EQ(failure(encodeRoadmapFile(header(), s, {})),
            "roadmap_file.tree_vertices[" + std::to_string(s.tree_vertices.size() - 1) + "]");
  s = plannerSnapshot();
  s.tree_vertices[1] = s.tree_vertices[0];  // not increasing
  EXPECT_EQ(failure(encodeRoadmapFile(header(), s, {})), "roadmap_file.tree_vertices[1]");
  s = plannerSnapshot();
  s.dimension = 0;
  EXPECT_EQ(failure(encodeRoadmapFile(header(), s, {})), "roadmap_file.dimension");
  RoadmapFileHeader long_key = header();
  long_key.key = std::string(kMaxRoadmapFileString + 1, 'k');
  EXPECT_EQ(failure(encodeRoadmapFile(long_key, plannerSnapshot(), {})), "roadmap_file.key");
}

}  // namespace
}  // namespace pto::io
