// The sphere checker against FCL on every shipped scene (issue 13): no configuration or motion it
// calls free collides for FCL on the exact primitives, its masks are subsets of FCL's and equal
// in at least 95% of the configurations; the share of FCL-free configurations it rejects is
// printed. The suite runs 2000 configurations and 100 motions per scene; PTO_AGREEMENT_SCALE=50
// runs the full counts: 10^5 configurations and 5000 motions per scene (10^4 motions
// over the two arm scenes).

#include <cstdio>
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "pto/core/collision/sphere_checker.h"
#include "pto/core/planning/problem.h"
#include "pto/core/testing/checker_agreement.h"
#include "pto/io/scene_file.h"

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

INSTANTIATE_TEST_SUITE_P(Scenes, SphereAgreement,
                         ::testing::Values("doors", "parking", "corridor", "door_chain_10",
                                           "doors_narrow_camera", "warehouse",
                                           "search_and_rescue"));

}  // namespace
}  // namespace pto
