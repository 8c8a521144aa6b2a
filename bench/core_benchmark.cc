// Micro-benchmarks of the engine's hot paths (Google Benchmark). Run:
//   ./build/release/bench/pto-core-benchmark --benchmark_repetitions=5 --benchmark_report_aggregates_only=true

#include <random>

#include <benchmark/benchmark.h>

#include "pto/core/collision_world.h"
#include "pto/core/configuration_space.h"
#include "pto/core/geometric_observation_model.h"
#include "pto/core/planner.h"
#include "pto/core/problem.h"
#include "pto/core/test_scenes.h"

namespace pto::core {
namespace {

/// A mask check of one pose: one FCL query for the static world and one per nearby state solid.
void BM_PoseMask(benchmark::State& state) {
  const auto problem = Problem::create(testing::twoDoorScene());
  CollisionWorld world(problem->scene(), problem->hypotheses());
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-3.0, 3.0), yaw(-M_PI, M_PI);
  for (auto _ : state) benchmark::DoNotOptimize(world.poseMask(u(rng), u(rng), yaw(rng)));
}
BENCHMARK(BM_PoseMask);

/// Motion masks of random motions of length <= 1 m, with or without the end states' clearances.
void BM_MotionMask(benchmark::State& state) {
  const bool with_clearance = state.range(0) != 0;
  const auto problem = Problem::create(testing::twoDoorScene());
  const Scene& scene = problem->scene();
  CollisionWorld world(scene, problem->hypotheses());
  ConfigurationSpace space(scene.robot, scene.planner.cost);
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-2.5, 2.5), d(-0.7, 0.7), yaw(-M_PI, M_PI);
  struct Motion {
    ConfigurationSpace::State* a;
    ConfigurationSpace::State* b;
    HypothesisSet endpoints;
    CollisionWorld::Clearance ca, cb;
  };
  std::vector<Motion> motions;
  while (motions.size() < 256) {
    const double x = u(rng), y = u(rng), t = yaw(rng);
    const double x2 = x + d(rng), y2 = y + d(rng), t2 = yaw(rng);
    HypothesisSet m = world.poseMask(x, y, t) & world.poseMask(x2, y2, t2);
    if (m.empty()) continue;
    Motion mo{space.allocState(), space.allocState(), m, world.poseClearance(x, y, t),
              world.poseClearance(x2, y2, t2)};
    space.setPose2(x, y, t, mo.a);
    space.setPose2(x2, y2, t2, mo.b);
    motions.push_back(std::move(mo));
  }
  std::size_t i = 0;
  for (auto _ : state) {
    Motion& mo = motions[i++ % motions.size()];
    ConfigurationSpace::Motion motion(space, mo.a, mo.b);
    benchmark::DoNotOptimize(world.motionMask(space, motion, space.sweepBound(mo.a, mo.b),
                                              mo.endpoints, scene.planner.collision_resolution,
                                              with_clearance ? &mo.ca : nullptr,
                                              with_clearance ? &mo.cb : nullptr));
  }
  for (auto& mo : motions) {
    space.freeState(mo.a);
    space.freeState(mo.b);
  }
}
BENCHMARK(BM_MotionMask)->Arg(0)->Arg(1);

/// One geometric observation query (frustum, ray casts, partition).
void BM_GeometricObserve(benchmark::State& state) {
  const auto problem = Problem::create(testing::twoDoorScene());
  GeometricObservationModel camera(problem->scene(), problem->hypotheses());
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-3.0, 3.0), yaw(-M_PI, M_PI);
  for (auto _ : state) benchmark::DoNotOptimize(camera.observe(u(rng), u(rng), yaw(rng)));
}
BENCHMARK(BM_GeometricObserve);

/// The whole planner for a fixed number of iterations (deterministic work).
void BM_PlanTwoDoors(benchmark::State& state) {
  Scene scene = testing::twoDoorScene();
  scene.planner.max_iterations = static_cast<std::uint64_t>(state.range(0));
  const auto problem = Problem::create(scene);
  for (auto _ : state) {
    Planner planner(problem);
    benchmark::DoNotOptimize(planner.solve());
  }
}
BENCHMARK(BM_PlanTwoDoors)->Arg(250)->Arg(1000)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace pto::core

BENCHMARK_MAIN();
