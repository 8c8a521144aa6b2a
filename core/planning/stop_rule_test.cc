#include "pto/core/planning/stop_rule.h"

#include <gtest/gtest.h>

namespace pto::core {
namespace {

TEST(StopRule, ReportsWhichLimitFired) {
  PlannerOptions o;
  o.time_budget = 0.0;
  o.max_iterations = 10;
  o.max_vertices = 5;
  o.max_memory_mb = 1;
  bool cancel = false;
  const StopRule rule(o, [&]() { return cancel; });
  StopRule::State s;
  s.iterations = 3;
  s.vertices = 2;
  EXPECT_EQ(rule.check(s), std::nullopt);
  s.vertices = 5;
  EXPECT_EQ(rule.check(s), Termination::kGraphLimit);
  s.vertices = 2;
  s.iterations = 10;
  EXPECT_EQ(rule.check(s), Termination::kIterationLimit);
  // Memory is measured every kMemoryCheckInterval iterations only.
  o.max_iterations = 0;
  const StopRule memory(o, {});
  s.memory_bytes = []() { return std::size_t{2} << 20; };
  s.iterations = StopRule::kMemoryCheckInterval + 1;
  EXPECT_EQ(memory.check(s), std::nullopt);
  s.iterations = StopRule::kMemoryCheckInterval;
  EXPECT_EQ(memory.check(s), Termination::kMemoryLimit);
  cancel = true;
  EXPECT_EQ(rule.check(s), Termination::kCancelled);
  EXPECT_TRUE(rule.interrupted());
  EXPECT_STREQ(toString(Termination::kMemoryLimit), "memory_limit");
}

TEST(StopRule, TimeBudgetKeepsTimeForTheFinalSolve) {
  PlannerOptions o;
  o.time_budget = 100.0;
  const auto start = StopRule::Clock::now() - std::chrono::seconds(50);
  const StopRule rule(o, {}, start);
  StopRule::State s;
  EXPECT_EQ(rule.check(s), std::nullopt);
  EXPECT_FALSE(rule.outOfTime());
  s.final_solve_seconds = 60.0;
  EXPECT_EQ(rule.check(s), Termination::kTimeBudget);
  const StopRule spent(o, {}, start - std::chrono::seconds(60));
  EXPECT_TRUE(spent.outOfTime());
  EXPECT_TRUE(spent.interrupted());
}

}  // namespace
}  // namespace pto::core
