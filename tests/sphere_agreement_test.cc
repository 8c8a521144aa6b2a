// The sphere checker against FCL on every shipped scene (issue 13): no configuration or motion it
// calls free collides for FCL on the exact primitives, its masks are subsets of FCL's and equal
// in at least 95% of the configurations; the share of FCL-free configurations it rejects is
// printed. The suite runs 2000 configurations and 100 motions per scene; PTO_AGREEMENT_SCALE=50
// runs the full counts: 10^5 configurations and 5000 motions per scene (10^4 motions
// over the two arm scenes). The footprint checker (FOOTPRINT) runs the same on the planar
// scenes, and the Panda's shipped sphere file on warehouse; SPHERES again with a 5 cm safety
// margin (kept against plain FCL per hypothesis, masks against EXACT with the same margin).

#include <cstdio>
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "pto/core/collision/footprint_checker.h"
#include "pto/core/collision/sphere_checker.h"
#include "pto/core/planning/problem.h"
#include "pto/core/testing/checker_agreement.h"
#include "pto/io/scene_conversion.h"
#include "pto/io/scene_file.h"
#include "pto/io/scene_proto_file.h"
#include "pto/io/sphere_file.h"

namespace pto {
namespace {

int scale() {
  const char* s = std::getenv("PTO_AGREEMENT_SCALE");
  return s != nullptr && std::atoi(s) > 0 ? std::atoi(s) : 1;
}

class SphereAgreement : public ::testing::TestWithParam<const char*> {};

TEST_P(SphereAgreement, IsConservativeAndTightAgainstFcl) {
  const auto problem = core::Problem::create(
      io::loadSceneFile(std::string(PTO_SOURCE_DIR) + "/scenes/" + GetParam() + ".json"));
  core::SphereChecker spheres(problem->scene(), problem->hypotheses(), problem->chain());
  const bool arm = problem->chain() != nullptr;
  const auto a = core::testing::compareWithExact(*problem, spheres, 2000 * scale(), 100 * scale(),
                                                 arm ? 0.2 : 1.0, arm ? 0.005 : 0.002, 13);
  std::printf("%s: %s\n", GetParam(), a.summary().c_str());
  EXPECT_EQ(a.violations, 0);
  EXPECT_EQ(a.motion_violations, 0);
  EXPECT_GE(a.equalShare(), 0.95);
}

// The footprint checker (FOOTPRINT) on the shipped planar scenes, the same counts.
class FootprintAgreement : public ::testing::TestWithParam<const char*> {};

TEST_P(FootprintAgreement, IsConservativeAndTightAgainstFcl) {
  const auto problem = core::Problem::create(
      io::loadSceneFile(std::string(PTO_SOURCE_DIR) + "/scenes/" + GetParam() + ".json"));
  core::FootprintChecker footprint(problem->scene(), problem->hypotheses());
  const auto a = core::testing::compareWithExact(*problem, footprint, 2000 * scale(),
                                                 100 * scale(), 1.0, 0.002, 13);
  std::printf("%s (footprint): %s\n", GetParam(), a.summary().c_str());
  EXPECT_EQ(a.violations, 0);
  EXPECT_EQ(a.motion_violations, 0);
  EXPECT_GE(a.equalShare(), 0.95);
  EXPECT_LE(a.tightness(), 0.05);
}

INSTANTIATE_TEST_SUITE_P(Scenes, FootprintAgreement,
                         ::testing::Values("doors", "parking", "corridor", "door_chain_10",
                                           "doors_narrow_camera"));

/// Warehouse with the Panda's shipped sphere file (scenes/robots/panda_spheres.json) instead of
/// the generated cover, its radii scaled by `scale_radii`.
std::shared_ptr<const core::Problem> warehouseWithSphereFile(double scale_radii) {
  const std::string path = std::string(PTO_SOURCE_DIR) + "/scenes/warehouse.json";
  v1::Scene proto = io::loadSceneProtoFile(path);
  proto.mutable_robot()->mutable_spheres()->set_file("robots/panda_spheres.json");
  io::inlineSphereFile(path, &proto);
  core::Scene scene = io::sceneFromProto(proto);
  for (auto& link : scene.robot.spheres) {
    for (auto& s : link.spheres) s.radius *= scale_radii;
  }
  return core::Problem::create(scene);
}

TEST(SphereFile, ThePandasShippedFileIsConservativeAgainstFcl) {
  const auto problem = warehouseWithSphereFile(1.0);
  ASSERT_FALSE(problem->scene().robot.spheres.empty());
  core::SphereChecker spheres(problem->scene(), problem->hypotheses(), problem->chain());
  const auto a = core::testing::compareWithExact(*problem, spheres, 2000 * scale(), 100 * scale(),
                                                 0.2, 0.005, 13);
  std::printf("warehouse, panda_spheres.json: %s\n", a.summary().c_str());
  EXPECT_EQ(a.violations, 0);
  EXPECT_EQ(a.motion_violations, 0);
}

TEST(SphereFile, TheAgreementHarnessCatchesAFileThatDoesNotCoverThePrimitives) {
  // The same file with every radius at 60%: the primitives stick out of the spheres.
  const auto problem = warehouseWithSphereFile(0.6);
  core::SphereChecker spheres(problem->scene(), problem->hypotheses(), problem->chain());
  const auto a = core::testing::compareWithExact(*problem, spheres, 2000, 0, 0.2, 0.005, 13);
  std::printf("warehouse, panda_spheres.json at 60%% radii: %s\n", a.summary().c_str());
  EXPECT_GT(a.violations, 0);
}

// With a safety margin (PlannerOptions::safety_margin, 5 cm) SPHERES keeps it: no configuration,
// and no state along a motion, that it calls free in a hypothesis is nearer than the margin to a
// solid of that hypothesis for plain FCL (ReferenceCollision); against EXACT with the same margin
// its masks are subsets of EXACT's (motions by dense FCL states) and equal in >= 95% of the
// configurations. (Not door_chain_10: its 1024 hypotheses make the per-hypothesis FCL check take
// minutes.)
class SphereMargin : public ::testing::TestWithParam<const char*> {};

constexpr double kMargin = 0.05;

std::shared_ptr<const core::Problem> withMargin(const char* name, double margin) {
  core::Scene scene =
      io::loadSceneFile(std::string(PTO_SOURCE_DIR) + "/scenes/" + name + ".json");
  scene.planner.safety_margin = margin;
  return core::Problem::create(scene);
}

TEST_P(SphereMargin, KeepsTheSafetyMarginAgainstFcl) {
  const auto problem = withMargin(GetParam(), kMargin);
  core::SphereChecker spheres(problem->scene(), problem->hypotheses(), problem->chain());
  const bool arm = problem->chain() != nullptr;
  const double step = arm ? 0.2 : 1.0, oracle = arm ? 0.005 : 0.002;
  const auto a = core::testing::compareWithExact(*problem, spheres, 2000 * scale(), 100 * scale(),
                                                 step, oracle, 13);
  std::printf("%s, margin %.2f: %s\n", GetParam(), kMargin, a.summary().c_str());
  EXPECT_EQ(a.violations, 0);
  EXPECT_EQ(a.motion_violations, 0);
  EXPECT_GE(a.equalShare(), 0.95);
  EXPECT_GT(a.motions_free, 0);
  const auto m = core::testing::checkSafetyMargin(*problem, spheres, 500 * scale(),
                                                  (arm ? 20 : 50) * scale(), step, oracle, 17);
  std::printf("%s, margin %.2f, FCL per hypothesis: %s\n", GetParam(), kMargin,
              m.summary().c_str());
  EXPECT_EQ(m.violations, 0);
  EXPECT_GT(m.motions_free, 0);
  EXPECT_GE(m.closest, kMargin - 1e-6);
}

TEST(SphereMarginHarness, CatchesACheckerThatIgnoresTheMargin) {
  // The checker built without the margin, checked against the scene with it.
  const auto problem = withMargin("doors", kMargin);
  const auto bare = withMargin("doors", 0.0);
  core::SphereChecker spheres(bare->scene(), bare->hypotheses());
  const auto m = core::testing::checkSafetyMargin(*problem, spheres, 2000, 20, 1.0, 0.002, 17);
  std::printf("doors, checker without the margin: %s\n", m.summary().c_str());
  EXPECT_GT(m.violations, 0);
}

INSTANTIATE_TEST_SUITE_P(Scenes, SphereMargin,
                         ::testing::Values("doors", "parking", "warehouse", "search_and_rescue"));

INSTANTIATE_TEST_SUITE_P(Scenes, SphereAgreement,
                         ::testing::Values("doors", "parking", "corridor", "door_chain_10",
                                           "doors_narrow_camera", "warehouse",
                                           "search_and_rescue"));

}  // namespace
}  // namespace pto
