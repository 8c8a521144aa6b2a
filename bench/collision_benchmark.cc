// The collision checkers side by side (issue 13): a configuration's mask over all hypotheses
// and the motion mask of a roadmap edge, on the shipped scenes, EXACT (FCL, CollisionWorld) and
// SPHERES (SphereChecker), and on planar scenes FOOTPRINT (FootprintChecker), in the same run. Run (docs/benchmarks.md):
//   ./build/release/bench/pto-core-benchmark --benchmark_filter=Checker
//     --benchmark_repetitions=5 --benchmark_report_aggregates_only=true

#include <time.h>

#include <algorithm>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "pto/core/collision/collision_world.h"
#include "pto/core/collision/footprint_checker.h"
#include "pto/core/collision/sphere_checker.h"
#include "pto/core/planning/problem.h"
#include "pto/core/planning/sampler.h"
#include "pto/core/robot/configuration_space.h"
#include "pto/io/scene_file.h"
#include "quantile.h"

namespace pto::core {
namespace {

const char* const kScenes[] = {"warehouse", "search_and_rescue", "doors", "parking"};
const char* const kCheckers[] = {" EXACT", " SPHERES", " SPHERES whole-robot stepping",
                                 " FOOTPRINT"};
constexpr int kConfigurations = 1000;
constexpr int kVertices = 1000;    // free vertices drawn by the scene's sampler
constexpr int kEdgeSources = 200;  // each joined to its kNeighbours nearest vertices
constexpr int kNeighbours = 5;

/// This thread's CPU time (the machine is shared: wall time counts other processes too).
double threadSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

struct Edge {
  int a, b;
};

/// One scene with both checkers, random configurations and roadmap-like edges.
struct CheckerFixture {
  explicit CheckerFixture(int scene_id) {
    problem = Problem::create(io::loadSceneFile(std::string(PTO_SOURCE_DIR) + "/scenes/" +
                                                    kScenes[scene_id] + ".json"));
    const Scene& scene = problem->scene();
    space = std::make_unique<ConfigurationSpace>(scene.robot, scene.planner.cost, problem->chain());
    checkers[0] = std::make_unique<CollisionWorld>(scene, problem->hypotheses(), problem->chain());
    checkers[1] = std::make_unique<SphereChecker>(scene, problem->hypotheses(), problem->chain());
    auto whole = std::make_unique<SphereChecker>(scene, problem->hypotheses(), problem->chain());
    whole->setMotionStepping(SphereChecker::MotionStepping::kWholeRobot);
    checkers[2] = std::move(whole);
    if (problem->chain() == nullptr) {
      checkers[3] = std::make_unique<FootprintChecker>(scene, problem->hypotheses());
    }
    std::mt19937_64 rng(1);
    for (int i = 0; i < kConfigurations; ++i) {
      configs.push_back(space->allocState());
      space->sampleUniform(rng, configs.back());
    }
    Sampler sampler(*problem, *space, 1);
    auto* s = space->allocState();
    while (static_cast<int>(vertices.size()) < kVertices) {
      sampler.sample(s);
      if (!space->inBounds(s) || checkers[0]->stateMask(*space, s).empty()) continue;
      vertices.push_back(space->allocState());
      space->copyState(vertices.back(), s);
    }
    space->freeState(s);
    for (int c = 0; c < 3; ++c) {
      CollisionChecker* checker = checkers[c == 2 ? 3 : c].get();
      if (checker == nullptr) continue;
      for (auto* v : vertices) {
        masks[c].push_back(checker->stateMask(*space, v));
        clearances[c].push_back(checker->stateClearance(*space, v));
      }
    }
    for (int a = 0; a < kEdgeSources; ++a) {
      std::vector<std::pair<double, int>> d;
      for (int b = 0; b < kVertices; ++b) {
        if (b != a) d.emplace_back(space->distance(vertices[a], vertices[b]), b);
      }
      std::partial_sort(d.begin(), d.begin() + kNeighbours, d.end());
      for (int k = 0; k < kNeighbours; ++k) edges.push_back({a, d[k].second});
    }
  }

  std::shared_ptr<const Problem> problem;
  std::unique_ptr<ConfigurationSpace> space;
  /// EXACT, SPHERES (per-link motion stepping, the default), SPHERES stepping the whole robot,
  /// FOOTPRINT (planar robots only; null for an arm).
  std::unique_ptr<CollisionChecker> checkers[4];
  std::vector<ConfigurationSpace::State*> configs;
  std::vector<ConfigurationSpace::State*> vertices;
  // End states' masks and clearances: EXACT, SPHERES, FOOTPRINT.
  std::vector<HypothesisSet> masks[3];
  std::vector<CollisionChecker::Clearance> clearances[3];
  std::vector<Edge> edges;
};

CheckerFixture& fixture(int scene_id) {
  static std::map<int, std::unique_ptr<CheckerFixture>> cache;
  auto& f = cache[scene_id];
  if (!f) f = std::make_unique<CheckerFixture>(scene_id);
  return *f;
}

/// A uniform random configuration's mask over all hypotheses. Args: scene, checker (0 EXACT,
/// 1 SPHERES, 3 FOOTPRINT).
void BM_CheckerConfigurationMask(benchmark::State& state) {
  auto& f = fixture(static_cast<int>(state.range(0)));
  if (f.checkers[state.range(1)] == nullptr) {
    state.SkipWithError("FOOTPRINT is for planar robots");
    return;
  }
  auto& checker = *f.checkers[state.range(1)];
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(checker.stateMask(*f.space, f.configs[i]));
    i = (i + 1) % f.configs.size();
  }
  state.SetLabel(std::string(kScenes[state.range(0)]) + kCheckers[state.range(1)]);
}
BENCHMARK(BM_CheckerConfigurationMask)
    ->ArgsProduct({{0, 1, 2, 3}, {0, 1, 3}})
    ->Unit(benchmark::kMicrosecond);

/// The motion mask of a roadmap edge (nearest neighbours among free sampled vertices), with the
/// end states' masks and clearances as the planner passes them. Args: scene, checker (0 EXACT,
/// 1 SPHERES, 2 SPHERES stepping the whole robot at one sweep bound, the path before per-link
/// stepping, 3 FOOTPRINT).
void BM_CheckerEdgeMotionMask(benchmark::State& state) {
  auto& f = fixture(static_cast<int>(state.range(0)));
  const int c = static_cast<int>(state.range(1));
  if (f.checkers[c] == nullptr) {
    state.SkipWithError("FOOTPRINT is for planar robots");
    return;
  }
  auto& checker = *f.checkers[c];
  const double resolution = f.problem->scene().planner.collision_resolution;
  std::size_t i = 0;
  std::vector<double> micros;  // CPU time per edge, for the median and the 90th percentile
  for (auto _ : state) {
    const double start = threadSeconds();
    const Edge& e = f.edges[i];
    const auto* a = f.vertices[e.a];
    const auto* b = f.vertices[e.b];
    ConfigurationSpace::Motion motion(*f.space, a, b);
    const int m = c == 3 ? 2 : std::min(c, 1);  // both sphere checkers: the same state masks
    const HypothesisSet ends = f.masks[m][e.a] & f.masks[m][e.b];
    benchmark::DoNotOptimize(checker.motionMask(*f.space, motion,
                                                f.space->sweepBound(a, b, motion.length()), ends,
                                                resolution, &f.clearances[m][e.a],
                                                &f.clearances[m][e.b]));
    micros.push_back(1e6 * (threadSeconds() - start));
    i = (i + 1) % f.edges.size();
  }
  state.counters["edge_median_us"] = bench::quantile(micros, 0.5);
  state.counters["edge_p90_us"] = bench::quantile(micros, 0.9);
  const auto& st = checker.stats();
  state.counters["states_per_motion"] =
      static_cast<double>(st.motion_states) / static_cast<double>(std::max<std::uint64_t>(1, st.motion_checks));
  state.SetLabel(std::string(kScenes[state.range(0)]) + kCheckers[c]);
}
BENCHMARK(BM_CheckerEdgeMotionMask)
    ->ArgsProduct({{0, 1, 2, 3}, {0, 1, 2, 3}})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace pto::core
