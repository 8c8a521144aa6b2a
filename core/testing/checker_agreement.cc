#include "pto/core/testing/checker_agreement.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <vector>

#include "pto/core/collision/collision_world.h"
#include "pto/core/robot/configuration_space.h"
#include "pto/core/robot/self_collision.h"
#include "pto/core/testing/reference_collision.h"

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

/// Random motions s -> t: s uniform, t with every coordinate of s moved by up to the step.
class MotionDraw {
 public:
  MotionDraw(const ConfigurationSpace& space, double max_coordinate_step)
      : space_(space),
        step_(-max_coordinate_step, max_coordinate_step),
        v_(static_cast<std::size_t>(space.dimension())) {}

  /// Draws s and t: the hypotheses in which both are free for `checker` (empty: t out of
  /// bounds, or no such hypothesis).
  HypothesisSet next(CollisionChecker& checker, std::mt19937_64& rng, ConfigurationSpace::State* s,
                     ConfigurationSpace::State* t) {
    space_.sampleUniform(rng, s);
    space_.values(s, v_.data());
    for (auto& x : v_) x += step_(rng);
    space_.fromConfiguration(v_, t);
    if (!space_.inBounds(t)) return HypothesisSet();
    return checker.stateMask(space_, s) & checker.stateMask(space_, t);
  }

 private:
  const ConfigurationSpace& space_;
  std::uniform_real_distribution<double> step_;
  std::vector<double> v_;
};

/// The checker's mask of the motion s -> t as the planner asks for it (end masks and
/// clearances); `sweep` gets the motion's sweep bound.
HypothesisSet checkMotion(const ConfigurationSpace& space, CollisionChecker& checker,
                          ConfigurationSpace::Motion& motion, const ConfigurationSpace::State* s,
                          const ConfigurationSpace::State* t, const HypothesisSet& ends,
                          double resolution, double& sweep) {
  sweep = space.sweepBound(s, t, motion.length());
  const auto cs = checker.stateClearance(space, s);
  const auto ct = checker.stateClearance(space, t);
  return checker.motionMask(space, motion, sweep, ends, resolution, &cs, &ct);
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
  MotionDraw draw(space, max_coordinate_step);
  for (int tries = 0; a.motions < motions && tries < 1000 * motions; ++tries) {
    const HypothesisSet ends = draw.next(checker, rng, s, t);
    if (ends.empty()) continue;
    ++a.motions;
    ConfigurationSpace::Motion motion(space, s, t);
    double sweep = 0.0;
    const HypothesisSet mask =
        checkMotion(space, checker, motion, s, t, ends, scene.planner.collision_resolution, sweep);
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

std::string MarginCheck::summary() const {
  char text[192];
  std::snprintf(text, sizeof text,
                "%ld free (state, hypothesis) pairs (%d free motions): %ld nearer than the margin, "
                "closest %.4f m",
                free_pairs, motions_free, violations, closest);
  return text;
}

namespace {

/// Checks every hypothesis of `mask` at state `q` against its own world (`worlds[h]`).
void checkMargin(std::vector<std::unique_ptr<ReferenceCollision>>& worlds,
                 const HypothesisSet& mask, const Configuration& q, double margin,
                 MarginCheck& m) {
  mask.forEach([&](int h) {
    ++m.free_pairs;
    const double d = worlds[h]->clearance(q, 2.0 * margin).world;
    m.closest = std::min(m.closest, d);
    if (d < margin - 1e-6) ++m.violations;
  });
}

}  // namespace

HypothesisSet plannerMotionMask(CollisionChecker& checker, const ConfigurationSpace& space,
                                const ConfigurationSpace::State* a,
                                const ConfigurationSpace::State* b, double resolution) {
  const HypothesisSet ends = checker.stateMask(space, a) & checker.stateMask(space, b);
  if (ends.empty()) return ends;
  ConfigurationSpace::Motion motion(space, a, b);
  double sweep = 0.0;
  return checkMotion(space, checker, motion, a, b, ends, resolution, sweep);
}

MarginCheck checkSafetyMargin(const Problem& problem, CollisionChecker& checker,
                              int configurations, int motions, double max_coordinate_step,
                              double oracle_step, std::uint64_t seed) {
  const Scene& scene = problem.scene();
  const double margin = scene.planner.safety_margin;
  const ConfigurationSpace space(scene.robot, scene.planner.cost, problem.chain());
  std::unique_ptr<SelfCollision> self;
  if (problem.chain()) self = std::make_unique<SelfCollision>(*problem.chain());
  std::vector<std::unique_ptr<ReferenceCollision>> worlds;
  for (int h = 0; h < problem.hypotheses().size(); ++h) {
    worlds.push_back(std::make_unique<ReferenceCollision>(
        scene.robot, problem.chain(), hypothesisWorld(scene, problem.hypotheses(), h),
        self.get()));
  }
  std::mt19937_64 rng(seed);
  MarginCheck m;
  m.closest = 2.0 * margin;
  auto* s = space.allocState();
  auto* t = space.allocState();
  auto* u = space.allocState();
  for (int i = 0; i < configurations; ++i) {
    space.sampleUniform(rng, s);
    checkMargin(worlds, checker.stateMask(space, s), space.toConfiguration(s), margin, m);
  }
  MotionDraw draw(space, max_coordinate_step);
  for (int tries = 0, drawn = 0; drawn < motions && tries < 1000 * motions; ++tries) {
    const HypothesisSet ends = draw.next(checker, rng, s, t);
    if (ends.empty()) continue;
    ++drawn;
    ConfigurationSpace::Motion motion(space, s, t);
    double sweep = 0.0;
    const HypothesisSet mask =
        checkMotion(space, checker, motion, s, t, ends, scene.planner.collision_resolution, sweep);
    if (mask.empty()) continue;
    ++m.motions_free;
    const int n = std::max(1, static_cast<int>(std::ceil(sweep / oracle_step)));
    for (int k = 0; k <= n; ++k) {
      motion.at(static_cast<double>(k) / n, u);
      checkMargin(worlds, mask, space.toConfiguration(u), margin, m);
    }
  }
  space.freeState(s);
  space.freeState(t);
  space.freeState(u);
  return m;
}

}  // namespace pto::core::testing
