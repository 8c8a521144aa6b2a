#pragma once

// An oracle for fast collision checkers: compares one with FCL on the exact primitives
// (CollisionWorld) on random configurations and motions of a problem.

#include <cstdint>
#include <string>

#include "pto/core/collision/collision_checker.h"
#include "pto/core/planning/problem.h"

namespace pto::core::testing {

struct CheckerAgreement {
  int configurations = 0;
  int violations = 0;         ///< free for the checker in a hypothesis where FCL collides
  long exact_free = 0;        ///< (configuration, hypothesis) pairs free for FCL
  long rejected = 0;          ///< ... of which the checker rejects
  int equal_masks = 0;        ///< configurations whose masks are the same
  int motions = 0;
  int motion_violations = 0;  ///< free for the checker where a dense FCL check collides
  int motions_free = 0;       ///< motions free in some hypothesis for the checker

  /// Share of FCL-free (configuration, hypothesis) pairs the checker rejects.
  [[nodiscard]] double tightness() const;
  [[nodiscard]] double equalShare() const;
  [[nodiscard]] std::string summary() const;
};

/// `configurations` uniform random states, then `motions` random motions between states free in
/// some hypothesis for `checker` (the second end: every coordinate moved by up to
/// `max_coordinate_step` from the first). A motion's oracle mask is FCL's at states at most
/// `oracle_step` (metres of sweep) apart: sampling, so it can only miss a collision of the
/// checker's, never invent one. Deterministic in `seed`.
[[nodiscard]] CheckerAgreement compareWithExact(const Problem& problem, CollisionChecker& checker,
                                                int configurations, int motions,
                                                double max_coordinate_step, double oracle_step,
                                                std::uint64_t seed);

/// The checker's mask of the motion a -> b of `space` as the planner asks for it: given the
/// hypotheses in which both ends are free for the checker, their clearances and the sweep bound.
[[nodiscard]] HypothesisSet plannerMotionMask(CollisionChecker& checker,
                                              const ConfigurationSpace& space,
                                              const ConfigurationSpace::State* a,
                                              const ConfigurationSpace::State* b,
                                              double resolution);

/// The safety margin kept (PlannerOptions::safety_margin), checked against plain FCL per
/// hypothesis (ReferenceCollision on that hypothesis' world, sharing nothing with CollisionWorld's
/// masks): every (state, hypothesis) pair the checker calls free, at random configurations and at
/// states at most `oracle_step` (metres of sweep) apart along random motions it calls free,
/// must be at least the margin from every solid of that hypothesis.
struct MarginCheck {
  long free_pairs = 0;  ///< (state, hypothesis) pairs the checker calls free, all checked
  long violations = 0;  ///< ... of which FCL measures nearer than the margin (less 1e-6 m)
  int motions_free = 0;
  double closest = 0.0;  ///< the least FCL distance over the free pairs (capped at twice the margin)
  [[nodiscard]] std::string summary() const;
};

/// `configurations` uniform random states and `motions` random motions drawn as in
/// compareWithExact (their ends free in some hypothesis for `checker`). Deterministic in `seed`.
[[nodiscard]] MarginCheck checkSafetyMargin(const Problem& problem, CollisionChecker& checker,
                                            int configurations, int motions,
                                            double max_coordinate_step, double oracle_step,
                                            std::uint64_t seed);

}  // namespace pto::core::testing
