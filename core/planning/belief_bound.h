#pragma once

#include <cstddef>
#include <functional>
#include <vector>

#include "pto/core/planning/belief_value.h"
#include "pto/core/planning/roadmap.h"
#include "pto/core/world/hypothesis_set.h"
#include "pto/core/world/hypothesis_space.h"

namespace pto::core {

/// A lower bound on the belief graph's value at (vertex, belief): the value the robot would
/// reach if it knew the true hypothesis, the fully observable cost-to-go.
///
/// For each hypothesis h, d_h(v) is the shortest roadmap path from v to a goal of h over edges
/// valid in h (one backward Dijkstra per group of hypotheses that every edge mask and goal mask
/// treats alike). Any policy from (v, b) follows, in each hypothesis h of b, edges valid in all
/// of b, so it costs at least d_h(v) in h if it solves h, and leaves h unsolved if d_h(v) is
/// infinite. Hence, with P(.|b) the conditional prior,
///   unsolved >= P({h in b: d_h(v) = inf} | b),
///   and a policy that leaves no more unsolved (within Value::kMassTolerance) solves every h
///   with P(h | b) > 2 kMassTolerance, so cost >= sum of P(h | b) d_h(v) over those h.
/// Distances are stored as floats rounded down, so the bound stays a bound.
///
/// Not thread safe (one per solver); reads the roadmap it was built on.
class BeliefBound {
 public:
  BeliefBound(const Roadmap& roadmap, const HypothesisSpace& hypotheses);

  /// Recomputes the distances for the roadmap's current state. Returns false when `interrupted`
  /// (polled once per group) returns true; the bound is then unusable until the next compute().
  bool compute(const std::function<bool()>& interrupted);

  /// The bound at `vertex` for `belief` (of prior mass `probability`); observations = 0.
  [[nodiscard]] Value at(const HypothesisSet& belief, double probability, int vertex) const;

  /// Distinct groups of hypotheses (each group one backward search).
  [[nodiscard]] std::size_t groupCount() const { return representative_.size(); }
  [[nodiscard]] std::size_t memoryBytes() const;

 private:
  void group();
  void search(int group_index, std::vector<std::pair<double, int>>& heap);

  const Roadmap& roadmap_;
  const HypothesisSpace& hypotheses_;
  int vertices_ = 0;
  std::vector<int> group_of_;       // by hypothesis
  std::vector<int> representative_;  // by group: one of its hypotheses
  std::vector<float> distance_;      // group * vertices_ + vertex; +inf: no goal reachable
};

}  // namespace pto::core
