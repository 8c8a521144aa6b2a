#pragma once

namespace pto::core {

/// A value of the dynamic programme, ordered lexicographically: first the probability mass that
/// is left unsolved (conditional on the belief), then the expected cost. A complete policy has
/// unsolved == 0, and then cost is its exact expected cost-to-go.
/// Ties in cost (within kCostTolerance) go to the policy with fewer expected observations, so
/// that a free observation that changes nothing is not taken.
struct Value {
  double unsolved = 1.0;
  double cost = 0.0;
  double observations = 0.0;  ///< expected number of observations taken

  static constexpr double kMassTolerance = 1e-12;
  static constexpr double kCostTolerance = 1e-9;
  bool operator<(const Value& o) const {
    if (unsolved < o.unsolved - kMassTolerance) return true;
    if (unsolved > o.unsolved + kMassTolerance) return false;
    if (cost < o.cost - kCostTolerance) return true;
    if (cost > o.cost + kCostTolerance) return false;
    return observations < o.observations;
  }
  /// Exactly the same numbers (no tolerance): how a queued copy of a value is told current.
  [[nodiscard]] bool identical(const Value& o) const {
    return unsolved == o.unsolved && cost == o.cost && observations == o.observations;
  }
};

}  // namespace pto::core
