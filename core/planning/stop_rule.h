#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>

#include "pto/core/world/scene.h"

namespace pto::core {

enum class Termination {
  kTimeBudget,
  kIterationLimit,
  kCancelled,       ///< the caller's termination condition fired
  kGraphLimit,
  kMemoryLimit,
  kFirstComplete,   ///< stop_at_first_complete
  kNotStarted,      ///< invalid start
};

[[nodiscard]] const char* toString(Termination termination);

/// When a planner run stops, and which limit made it stop: the caller's condition, the time
/// budget (keeping time for a final solve), the iteration cap, the graph limit, the memory limit
/// (measured every kMemoryCheckInterval iterations). One per run; not thread safe.
class StopRule {
 public:
  using Clock = std::chrono::steady_clock;
  /// What the rule is asked about before each sample.
  struct State {
    std::uint64_t iterations = 0;
    std::uint64_t vertices = 0;
    /// Seconds the final solve is expected to take (it must end within the budget).
    double final_solve_seconds = 0.0;
    /// Bytes of the roadmap and belief graph; called only when memory is due to be measured.
    std::function<std::size_t()> memory_bytes;
  };
  static constexpr std::uint64_t kMemoryCheckInterval = 64;

  StopRule(const PlannerOptions& options, std::function<bool()> cancelled,
           Clock::time_point start = Clock::now());

  /// The limit that ends sampling now, in the order cancel, time, iterations, graph, memory.
  [[nodiscard]] std::optional<Termination> check(const State& state) const;
  /// Does a running solve have to stop (cancelled, or the time budget spent)?
  [[nodiscard]] bool interrupted() const { return cancelled() || outOfTime(); }
  [[nodiscard]] bool cancelled() const { return cancelled_ && cancelled_(); }
  [[nodiscard]] bool outOfTime() const;
  [[nodiscard]] double elapsed() const;

 private:
  std::uint64_t max_iterations_;
  std::uint64_t max_vertices_;
  std::uint64_t max_memory_bytes_;
  double time_budget_;
  std::function<bool()> cancelled_;
  Clock::time_point start_;
};

}  // namespace pto::core
