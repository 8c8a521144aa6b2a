#pragma once

// Order statistics shared by the benchmark programs.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace pto::bench {

/// The q-quantile (0..1) by linear interpolation between order statistics; NaN when empty.
/// Infinite values (e.g. the cost of an unsolved run) are not interpolated: the nearer order
/// statistic is returned.
[[nodiscard]] inline double quantile(std::vector<double> values, double q) {
  if (values.empty()) return NAN;
  std::sort(values.begin(), values.end());
  const double position = q * static_cast<double>(values.size() - 1);
  const auto below = static_cast<std::size_t>(std::floor(position));
  const std::size_t above = std::min(below + 1, values.size() - 1);
  const double fraction = position - static_cast<double>(below);
  if (std::isinf(values[below]) || std::isinf(values[above])) {
    return fraction < 0.5 ? values[below] : values[above];
  }
  return values[below] + fraction * (values[above] - values[below]);
}

}  // namespace pto::bench
