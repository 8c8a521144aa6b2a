#include "pto/core/testing/checker_agreement.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "pto/core/collision/collision_world.h"
#include "pto/core/robot/configuration_space.h"

namespace pto::core::testing {

double CheckerAgreement::tightness() const {
  return exact_free == 0 ? 0.0 : static_cast<double>(rejected) / static_cast<double>(exact_free);
}

double CheckerAgreement::equalShare() const {
  return configurations == 0 ? 1.0 : static_cast<double>(equal_masks) / configurations;
}

std::string CheckerAgreement::summary() const {
  char text[256];
  std::snprintf(text, sizeof text,
                "%d configurations: %d violations, %.2f%% of FCL-free rejected, %.1f%% equal "
                "masks; %d motions (%d free somewhere): %d violations",
                configurations, violations, 100.0 * tightness(), 100.0 * equalShare(), motions,
                motions_free, motion_violations);
  return text;
}

namespace {

void compareConfigurations(const ConfigurationSpace& space, CollisionChecker& checker,
                           CollisionWorld& exact, int n, std::mt19937_64& rng,
                           CheckerAgreement& a) {
  auto* s = space.allocState();
  for (int i = 0; i < n; ++i) {
    space.sampleUniform(rng, s);
    const HypothesisSet fast = checker.stateMask(space, s);
    const HypothesisSet truth = exact.stateMask(space, s);
    ++a.configurations;
    if (!fast.isSubsetOf(truth)) ++a.violations;
    a.exact_free += truth.count();
    a.rejected += truth.count() - (fast & truth).count();
    if (fast == truth) ++a.equal_masks;
  }
  space.freeState(s);
}

}  // namespace

CheckerAgreement compareWithExact(const Problem& problem, CollisionChecker& checker,
                                  int configurations, int motions, double max_coordinate_step,
                                  double oracle_step, std::uint64_t seed) {
  const Scene& scene = problem.scene();
  const ConfigurationSpace space(scene.robot, scene.planner.cost, problem.chain());
  CollisionWorld exact(scene, problem.hypotheses(), problem.chain());
  std::mt19937_64 rng(seed);
  CheckerAgreement a;
  compareConfigurations(space, checker, exact, configurations, rng, a);
  auto* s = space.allocState();
  auto* t = space.allocState();
  auto* u = space.allocState();
  std::uniform_real_distribution<double> step(-max_coordinate_step, max_coordinate_step);
  std::vector<double> v(static_cast<std::size_t>(space.dimension()));
  for (int tries = 0; a.motions < motions && tries < 1000 * motions; ++tries) {
    space.sampleUniform(rng, s);
    space.values(s, v.data());
    for (auto& x : v) x += step(rng);
    space.fromConfiguration(v, t);
    if (!space.inBounds(t)) continue;
    const HypothesisSet ends = checker.stateMask(space, s) & checker.stateMask(space, t);
    if (ends.empty()) continue;
    ++a.motions;
    ConfigurationSpace::Motion motion(space, s, t);
    const double sweep = space.sweepBound(s, t, motion.length());
    const auto cs = checker.stateClearance(space, s);
    const auto ct = checker.stateClearance(space, t);
    const HypothesisSet mask = checker.motionMask(space, motion, sweep, ends,
                                                  scene.planner.collision_resolution, &cs, &ct);
    if (!mask.empty()) ++a.motions_free;
    HypothesisSet dense = mask;
    const int n = std::max(1, static_cast<int>(std::ceil(sweep / oracle_step)));
    for (int k = 0; k <= n && !dense.empty(); ++k) {
      motion.at(static_cast<double>(k) / n, u);
      dense &= exact.stateMask(space, u);
    }
    if (dense != mask) ++a.motion_violations;
  }
  space.freeState(s);
  space.freeState(t);
  space.freeState(u);
  return a;
}

}  // namespace pto::core::testing
