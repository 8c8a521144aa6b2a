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

}  // namespace pto::core::testing
