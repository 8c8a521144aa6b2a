// Micro-benchmarks of the engine's hot paths (Google Benchmark), issue 6. The bare FCL and OSMesa
// costs they are compared with are in limits_benchmark.cc. Run (docs/benchmarks.md):
//   ./build/release/bench/pto-core-benchmark --benchmark_repetitions=5 --benchmark_report_aggregates_only=true

#include <limits>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>

#include "pto/core/collision/collision_world.h"
#include "pto/core/planning/belief_solver.h"
#include "pto/core/planning/path_tree_extractor.h"
#include "pto/core/planning/planner.h"
#include "pto/core/planning/problem.h"
#include "pto/core/planning/roadmap.h"
#include "pto/core/planning/sampler.h"
#include "pto/core/planning/shortcutter.h"
#include "pto/core/robot/configuration_space.h"
#include "pto/core/sensing/ray_cast_observation_model.h"
#include "pto/core/sensing/observation_model.h"
#include "pto/core/testing/test_scenes.h"
#include "pto/core/world/hypothesis_space.h"
#include "pto/io/scene_file.h"
#ifdef PTO_WITH_OSMESA
#include "pto/core/sensing/rendered_observation_model.h"
#endif

namespace pto::core {
namespace {

// ---------------------------------------------------------------------------------------------
// Shared fixtures. Google Benchmark calls a benchmark function several times (to size the run,
// then once per repetition), so expensive fixtures are built once and cached by key.

/// The scene files the issue names, by benchmark argument.
enum SceneId : int { kDoors = 0, kParking = 1, kDoorChain10 = 2 };

const char* sceneName(int id) {
  switch (id) {
    case kDoors:
      return "doors";
    case kParking:
      return "parking";
    case kDoorChain10:
      return "door_chain_10";
  }
  return "?";
}

std::shared_ptr<const Problem> sceneProblem(int id) {
  static std::map<int, std::shared_ptr<const Problem>> cache;
  auto& p = cache[id];
  if (!p) {
    p = Problem::create(
        io::loadSceneFile(std::string(PTO_SOURCE_DIR) + "/scenes/" + sceneName(id) + ".json"));
  }
  return p;
}

/// Poses free in at least one hypothesis, drawn by the scene's own sampler mix.
std::vector<Configuration> freePoses(const Problem& problem, std::size_t n, std::uint64_t seed) {
  ConfigurationSpace space(problem.scene().robot, problem.scene().planner.cost);
  CollisionWorld world(problem.scene(), problem.hypotheses());
  Sampler sampler(problem, space, seed);
  ConfigurationSpace::State* s = space.allocState();
  std::vector<Configuration> out;
  while (out.size() < n) {
    sampler.sample(s);
    if (!space.inBounds(s)) continue;
    double x, y, yaw;
    space.pose2(s, x, y, yaw);
    if (world.poseMask(x, y, yaw).empty()) continue;
    out.push_back({x, y, yaw});
  }
  space.freeState(s);
  return out;
}

/// A roadmap grown as the planner grows it (same sampler, vertex annotation and connection rule,
/// ray-cast observations), to a fixed number of vertices, then solved once.
struct SolvedRoadmap {
  SolvedRoadmap(std::shared_ptr<const Problem> p, int vertices)
      : problem(std::move(p)),
        space(problem->scene().robot, problem->scene().planner.cost),
        collision(problem->scene(), problem->hypotheses()),
        observation(problem->scene(), problem->hypotheses()),
        roadmap(space),
        solver(roadmap, problem->hypotheses(), problem->scene().planner.cost.observation) {
    const PlannerOptions& opt = problem->scene().planner;
    Planner rule(problem);  // for its connection radius and k only
    Sampler sampler(*problem, space, opt.seed);
    ConfigurationSpace::State* s = space.allocState();
    space.fromConfiguration(problem->scene().start, s);
    add(s, rule);
    while (roadmap.vertexCount() < vertices) {
      sampler.sample(s);
      if (space.inBounds(s)) add(s, rule);
    }
    space.freeState(s);
    solver.solve(0);
    for (const auto& b : solver.beliefs()) {
      for (int v : b.reach) {
        for (const auto& e : roadmap.inEdges(v)) {
          if (b.local(e.from) >= 0 && roadmap.validIn(e, b.hypotheses)) ++belief_edges;
        }
      }
    }
  }

  SolvedRoadmap(const SolvedRoadmap&) = delete;
  SolvedRoadmap& operator=(const SolvedRoadmap&) = delete;

  void add(const ConfigurationSpace::State* state, const Planner& rule) {
    double x, y, yaw;
    space.pose2(state, x, y, yaw);
    HypothesisSet valid = collision.poseMask(x, y, yaw);
    if (valid.empty()) return;
    HypothesisSet goal = problem->goalMaskAt(x, y, yaw) & valid;
    const auto n = static_cast<std::size_t>(roadmap.vertexCount()) + 1;
    const bool radius_rule = problem->scene().planner.connection == ConnectionRule::kRadius;
    const double r = radius_rule ? rule.connectionRadius(n) : 0.0;
    ConfigurationSpace::State* owned = space.allocState();
    space.copyState(owned, state);
    const std::vector<int> neighbours =
        radius_rule ? roadmap.near(owned, r) : roadmap.nearest(owned, rule.connectionK(n));
    const int v = roadmap.addVertex(owned, valid, std::move(goal), observation.observe(x, y, yaw));
    clearances.push_back(collision.poseClearance(x, y, yaw));
    const double limit = radius_rule ? r : std::numeric_limits<double>::infinity();
    for (int u : neighbours) connect(u, v, limit);
  }

  void connect(int u, int v, double limit) {
    const HypothesisSet endpoints = roadmap.vertex(u).valid & roadmap.vertex(v).valid;
    if (endpoints.empty()) return;
    auto edge = [&](int a, int b, bool both_ways) {
      const auto* sa = roadmap.vertex(a).state;
      const auto* sb = roadmap.vertex(b).state;
      ConfigurationSpace::Motion motion(space, sa, sb);
      if (motion.length() > limit) return;
      HypothesisSet mask = collision.motionMask(
          space, motion, space.sweepBound(sa, sb, motion.length()), endpoints,
          problem->scene().planner.collision_resolution, &clearances[a], &clearances[b]);
      if (!mask.empty()) roadmap.addEdge(a, b, motion.length(), std::move(mask), both_ways);
    };
    if (space.symmetric()) {
      edge(u, v, true);
    } else {
      edge(u, v, false);
      edge(v, u, false);
    }
  }

  std::shared_ptr<const Problem> problem;
  ConfigurationSpace space;
  CollisionWorld collision;
  RayCastObservationModel observation;
  Roadmap roadmap;
  BeliefSolver solver;
  std::vector<CollisionWorld::Clearance> clearances;
  /// Sum over belief nodes of the roadmap edges valid in the belief between reachable vertices:
  /// the edges its Dijkstra relaxes.
  std::size_t belief_edges = 0;
};

SolvedRoadmap& solvedRoadmap(int scene, int vertices) {
  static std::map<std::pair<int, int>, std::unique_ptr<SolvedRoadmap>> cache;
  auto& r = cache[{scene, vertices}];
  if (!r) r = std::make_unique<SolvedRoadmap>(sceneProblem(scene), vertices);
  return *r;
}

// ---------------------------------------------------------------------------------------------
// Collision: masks.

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

/// The world of one hypothesis as a scene of its own: the static obstacles plus every object's
/// solids in that hypothesis' state, no uncertain objects.
Scene hypothesisWorld(const Scene& scene, const HypothesisSpace& hypotheses, int h) {
  Scene world = scene;
  world.objects.clear();
  world.hypotheses = Hypotheses{};
  for (int o = 0; o < hypotheses.objectCount(); ++o) {
    for (const Solid& s : scene.objects[o].states[hypotheses.stateOf(h, o)].solids) {
      world.obstacles.push_back(s);
    }
  }
  for (Goal& g : world.goals) {
    g.all_hypotheses = true;
    g.hypotheses.clear();
    g.when.clear();
  }
  return world;
}

/// Edge validity: one motion mask over every hypothesis (mode 0) against the naive way, one
/// check per hypothesis in that hypothesis' own world (mode 1: a CollisionWorld per hypothesis,
/// same clearance stepping and end-state clearances). Roadmap-like motions: random free vertex
/// pairs of the scene's sampler within the connection radius at 1000 vertices.
void BM_EdgeValidity(benchmark::State& state) {
  const int scene_id = static_cast<int>(state.range(0));
  const bool per_hypothesis = state.range(1) != 0;
  const auto problem = sceneProblem(scene_id);
  const Scene& scene = problem->scene();
  const HypothesisSpace& hyps = problem->hypotheses();
  const int n_h = hyps.size();
  const double resolution = scene.planner.collision_resolution;
  ConfigurationSpace space(scene.robot, scene.planner.cost);
  CollisionWorld world(scene, hyps);

  struct World {
    std::shared_ptr<const Problem> problem;
    std::unique_ptr<CollisionWorld> collision;
  };
  std::vector<World> worlds;
  if (per_hypothesis) {
    for (int h = 0; h < n_h; ++h) {
      auto p = Problem::create(hypothesisWorld(scene, hyps, h));
      auto c = std::make_unique<CollisionWorld>(p->scene(), p->hypotheses());
      worlds.push_back({std::move(p), std::move(c)});
    }
  }

  struct Motion {
    ConfigurationSpace::State* a;
    ConfigurationSpace::State* b;
    HypothesisSet endpoints;
    CollisionWorld::Clearance ca, cb;
    std::vector<CollisionWorld::Clearance> ca_h, cb_h;  // per hypothesis (mode 1)
  };
  const double radius = Planner(problem).connectionRadius(1000);
  const auto poses = freePoses(*problem, 2048, 11);
  std::mt19937_64 rng(12);
  std::uniform_int_distribution<std::size_t> pick(0, poses.size() - 1);
  std::vector<Motion> motions;
  while (motions.size() < 128) {
    const Configuration& qa = poses[pick(rng)];
    const Configuration& qb = poses[pick(rng)];
    Motion mo{space.allocState(), space.allocState(), {}, {}, {}, {}, {}};
    space.fromConfiguration(qa, mo.a);
    space.fromConfiguration(qb, mo.b);
    const double length = space.distance(mo.a, mo.b);
    mo.endpoints = world.poseMask(qa[0], qa[1], qa[2]) & world.poseMask(qb[0], qb[1], qb[2]);
    if (length > radius || length == 0.0 || mo.endpoints.empty()) {
      space.freeState(mo.a);
      space.freeState(mo.b);
      continue;
    }
    mo.ca = world.poseClearance(qa[0], qa[1], qa[2]);
    mo.cb = world.poseClearance(qb[0], qb[1], qb[2]);
    for (auto& w : worlds) {
      mo.ca_h.push_back(w.collision->poseClearance(qa[0], qa[1], qa[2]));
      mo.cb_h.push_back(w.collision->poseClearance(qb[0], qb[1], qb[2]));
    }
    motions.push_back(std::move(mo));
  }

  auto distanceQueries = [&]() {
    std::uint64_t q = world.stats().distance_queries;
    for (auto& w : worlds) q += w.collision->stats().distance_queries;
    return q;
  };
  const std::uint64_t queries0 = distanceQueries();
  const HypothesisSet one(1, true);
  std::size_t i = 0;
  for (auto _ : state) {
    Motion& mo = motions[i++ % motions.size()];
    ConfigurationSpace::Motion motion(space, mo.a, mo.b);
    const double sweep = space.sweepBound(mo.a, mo.b, motion.length());
    if (!per_hypothesis) {
      benchmark::DoNotOptimize(
          world.motionMask(space, motion, sweep, mo.endpoints, resolution, &mo.ca, &mo.cb));
    } else {
      HypothesisSet mask(n_h);
      for (int h = 0; h < n_h; ++h) {
        if (!mo.endpoints.test(h)) continue;
        if (!worlds[h].collision->motionMask(space, motion, sweep, one, resolution, &mo.ca_h[h],
                                             &mo.cb_h[h])
                 .empty()) {
          mask.set(h);
        }
      }
      benchmark::DoNotOptimize(mask);
    }
  }
  state.counters["hypotheses"] = n_h;
  state.counters["fcl_distance_queries"] = benchmark::Counter(
      static_cast<double>(distanceQueries() - queries0), benchmark::Counter::kAvgIterations);
  state.SetLabel(std::string(sceneName(scene_id)) + (per_hypothesis ? " per-hypothesis" : " mask"));
  for (auto& mo : motions) {
    space.freeState(mo.a);
    space.freeState(mo.b);
  }
}
BENCHMARK(BM_EdgeValidity)
    ->ArgsProduct({{kDoors, kDoorChain10}, {0, 1}})
    ->ArgNames({"scene", "per_hyp"});

// ---------------------------------------------------------------------------------------------
// Observations: one query per roadmap vertex.

/// The ray-cast or (OSMesa builds only) the rendered model of the problem; null, with the
/// benchmark skipped, when the rendered one is not built.
std::unique_ptr<ObservationModel> observationModel(const Problem& problem, bool rendered,
                                                   [[maybe_unused]] benchmark::State& state) {
  if (!rendered) {
    return std::make_unique<RayCastObservationModel>(problem.scene(), problem.hypotheses());
  }
#ifdef PTO_WITH_OSMESA
  return std::make_unique<RenderedObservationModel>(problem.scene(), problem.hypotheses());
#else
  state.SkipWithError("built without OSMesa (PTO_WITH_OSMESA)");
  return nullptr;
#endif
}

/// One observation query at a free pose of the scene's sampler: ray-cast (model 0) or rendered
/// (model 1, OSMesa builds only). Counter renders: images rendered per query.
void BM_Observe(benchmark::State& state) {
  const int scene_id = static_cast<int>(state.range(0));
  const bool rendered = state.range(1) != 0;
  const auto problem = sceneProblem(scene_id);
  const auto poses = freePoses(*problem, 256, 21);
  const std::unique_ptr<ObservationModel> model = observationModel(*problem, rendered, state);
  if (!model) return;
  // The first query creates the GL context: not part of the per-query cost.
  benchmark::DoNotOptimize(model->observe(poses[0][0], poses[0][1], poses[0][2]));
  const std::uint64_t renders0 = model->renders();
  std::size_t i = 0;
  for (auto _ : state) {
    const Configuration& q = poses[i++ % poses.size()];
    benchmark::DoNotOptimize(model->observe(q[0], q[1], q[2]));
  }
  state.counters["hypotheses"] = problem->hypotheses().size();
  state.counters["renders"] = benchmark::Counter(static_cast<double>(model->renders() - renders0),
                                                 benchmark::Counter::kAvgIterations);
  state.SetLabel(std::string(sceneName(scene_id)) + (rendered ? " rendered" : " ray-cast"));
}
BENCHMARK(BM_Observe)
    ->ArgsProduct({{kDoors, kParking, kDoorChain10}, {0, 1}})
    ->ArgNames({"scene", "rendered"})
    ->UseRealTime()  // llvmpipe renders on its own threads
    ->Unit(benchmark::kMicrosecond);

/// The doors scene with its sensors replaced: 0 its one camera (45 degrees, 0.1-8 m), 1 one range
/// sensor of the same reach (max_range 8, same mount), 2 three sensors (that camera, a rear camera
/// and the range sensor). The same probe grid (3 per axis) for every sensor.
Scene doorsWithSensors(int variant) {
  Scene scene = sceneProblem(kDoors)->scene();
  const Camera front = scene.robot.camera;
  Sensor camera;
  camera.name = "front";
  camera.camera = front;
  Sensor rear = camera;
  rear.name = "rear";
  rear.camera.mount.yaw += M_PI;
  rear.camera.mount.position.x() = -front.mount.position.x();
  Sensor lidar;
  lidar.name = "lidar";
  lidar.type = SensorType::kRange;
  lidar.range.mount = front.mount;
  lidar.range.max_range = front.far;
  lidar.range.probe_resolution = front.probe_resolution;
  if (variant == 1) scene.robot.sensors = {lidar};
  if (variant == 2) scene.robot.sensors = {camera, rear, lidar};
  return scene;
}

/// Observation cost per vertex by sensor set (doorsWithSensors), on the same free poses: the
/// ray-cast model (model 0) or the rendered one (model 1: a range sensor as a cube map).
void BM_ObserveSensors(benchmark::State& state) {
  const int variant = static_cast<int>(state.range(0));
  const bool rendered = state.range(1) != 0;
  const auto problem = Problem::create(doorsWithSensors(variant));
  const auto poses = freePoses(*sceneProblem(kDoors), 256, 21);
  const std::unique_ptr<ObservationModel> model = observationModel(*problem, rendered, state);
  if (!model) return;
  benchmark::DoNotOptimize(model->observe(poses[0][0], poses[0][1], poses[0][2]));  // GL context
  const std::uint64_t renders0 = model->renders();
  std::size_t i = 0;
  std::size_t informative = 0;
  for (auto _ : state) {
    const Configuration& q = poses[i++ % poses.size()];
    const auto classes = model->observe(q[0], q[1], q[2]);
    informative += !classes.empty();
    benchmark::DoNotOptimize(classes);
  }
  state.counters["informative"] = benchmark::Counter(static_cast<double>(informative),
                                                     benchmark::Counter::kAvgIterations);
  state.counters["renders"] = benchmark::Counter(static_cast<double>(model->renders() - renders0),
                                                 benchmark::Counter::kAvgIterations);
  static const char* const kLabels[] = {"one camera", "one range sensor", "three sensors"};
  state.SetLabel(std::string("doors, ") + kLabels[variant] + (rendered ? ", rendered" : ", ray-cast"));
}
BENCHMARK(BM_ObserveSensors)
    ->ArgsProduct({{0, 1, 2}, {0, 1}})
    ->ArgNames({"sensors", "rendered"})
    ->UseRealTime()  // llvmpipe renders on its own threads
    ->Unit(benchmark::kMicrosecond);

// ---------------------------------------------------------------------------------------------
// Nearest neighbours: the roadmap's structure (OMPL GNAT over the proxy distance), SE(2).

struct NnFixture {
  NnFixture(const Problem& problem, int n)
      : space(problem.scene().robot, problem.scene().planner.cost), roadmap(space) {
    std::mt19937_64 rng(31);
    const int n_h = problem.hypotheses().size();
    for (int v = 0; v < n; ++v) {
      ConfigurationSpace::State* s = space.allocState();
      space.sampleUniform(rng, s);
      roadmap.addVertex(s, HypothesisSet(n_h, true), HypothesisSet(n_h), {});
    }
    for (int q = 0; q < 1024; ++q) {
      queries.push_back(space.allocState());
      space.sampleUniform(rng, queries.back());
    }
  }
  ~NnFixture() {
    for (auto* q : queries) space.freeState(q);
  }
  NnFixture(const NnFixture&) = delete;
  NnFixture& operator=(const NnFixture&) = delete;

  ConfigurationSpace space;
  Roadmap roadmap;
  std::vector<ConfigurationSpace::State*> queries;
};

NnFixture& nnFixture(int n) {
  static std::map<int, std::unique_ptr<NnFixture>> cache;
  auto& f = cache[n];
  if (!f) f = std::make_unique<NnFixture>(*sceneProblem(kDoors), n);
  return *f;
}

/// Roadmap::near with the planner's radius r(n) (mode 0) or Roadmap::nearest with its k(n)
/// (mode 1) among n uniform SE(2) vertices of the doors scene. Counter found: vertices returned.
void BM_NearestNeighbours(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const bool k_rule = state.range(1) != 0;
  NnFixture& f = nnFixture(n);
  const Planner rule(sceneProblem(kDoors));
  const double r = rule.connectionRadius(static_cast<std::size_t>(n));
  const std::size_t k = rule.connectionK(static_cast<std::size_t>(n));
  std::size_t i = 0, found = 0;
  for (auto _ : state) {
    const auto* q = f.queries[i++ % f.queries.size()];
    const std::vector<int> out = k_rule ? f.roadmap.nearest(q, k) : f.roadmap.near(q, r);
    found += out.size();
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["found"] =
      benchmark::Counter(static_cast<double>(found), benchmark::Counter::kAvgIterations);
  state.SetLabel(k_rule ? "k-nearest k(n)" : "radius r(n)");
}
BENCHMARK(BM_NearestNeighbours)
    ->ArgsProduct({{1000, 10000, 100000}, {0, 1}})
    ->ArgNames({"n", "k_rule"});

// ---------------------------------------------------------------------------------------------
// Dynamic programme, path-tree extraction, shortcutting, on roadmaps grown as the planner does.

/// BeliefSolver::solve on a fixed roadmap (belief graph rebuilt and solved), with the bounded
/// strategy (dp 0) and the exhaustive reference (dp 1). Counters: belief nodes created and
/// expanded, (belief, edge) pairs of the exhaustive graph, and the time per each (kInvert:
/// seconds per node / pair).
void BM_BeliefSolve(benchmark::State& state) {
  SolvedRoadmap& r = solvedRoadmap(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  r.solver.setStrategy(state.range(2) ? BeliefSolver::Strategy::kExhaustive
                                      : BeliefSolver::Strategy::kBounded);
  for (auto _ : state) benchmark::DoNotOptimize(r.solver.solve(0));
  state.counters["expanded"] = static_cast<double>(r.solver.expandedCount());
  state.counters["value"] = r.solver.value(0, 0).cost;
  const auto beliefs = static_cast<double>(r.solver.beliefs().size());
  const auto pairs = static_cast<double>(r.belief_edges);
  state.counters["beliefs"] = beliefs;
  state.counters["belief_edges"] = pairs;
  state.counters["edges"] = static_cast<double>(r.roadmap.edgeCount());
  state.counters["t_per_belief"] = benchmark::Counter(
      beliefs, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["t_per_belief_edge"] = benchmark::Counter(
      pairs, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.SetLabel(sceneName(static_cast<int>(state.range(0))));
}
BENCHMARK(BM_BeliefSolve)
    ->ArgsProduct({{kDoors}, {300, 1000, 3000}, {0, 1}})
    ->ArgsProduct({{kDoorChain10}, {80, 110}, {0, 1}})
    ->ArgNames({"scene", "vertices", "dp"})
    ->UseRealTime()  // the per-node counters then divide the wall time, as the table shows
    ->Unit(benchmark::kMillisecond);

/// PathTreeExtractor::extract from the solved roadmap. Counter nodes: tree nodes.
void BM_ExtractPathTree(benchmark::State& state) {
  SolvedRoadmap& r = solvedRoadmap(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  PathTreeExtractor extractor(r.roadmap, r.solver, r.problem->hypotheses());
  std::size_t nodes = 0;
  for (auto _ : state) {
    PathTree tree = extractor.extract(0);
    nodes = tree.nodes.size();
    benchmark::DoNotOptimize(tree);
  }
  state.counters["nodes"] = static_cast<double>(nodes);
  state.SetLabel(sceneName(static_cast<int>(state.range(0))));
}
BENCHMARK(BM_ExtractPathTree)
    ->Args({kDoors, 1000})
    ->Args({kDoors, 3000})
    ->Args({kDoorChain10, 110})
    ->ArgNames({"scene", "vertices"})
    ->Unit(benchmark::kMicrosecond);

/// Shortcutter::shorten with the scene's shortcut rounds plus PathTreeExtractor::finalize (as the
/// planner runs them) on a copy of the extracted tree. Counter waypoints: before shortcutting.
void BM_ShortcutPathTree(benchmark::State& state) {
  SolvedRoadmap& r = solvedRoadmap(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const Scene& scene = r.problem->scene();
  const HypothesisSpace& hyps = r.problem->hypotheses();
  const PathTree tree = PathTreeExtractor(r.roadmap, r.solver, hyps).extract(0);
  std::size_t waypoints = 0;
  for (const auto& node : tree.nodes) waypoints += node.path.size();
  CollisionWorld collision(scene, hyps);
  Shortcutter shortcutter(r.space, collision, hyps, scene.planner.collision_resolution);
  std::mt19937_64 rng(41);
  for (auto _ : state) {
    state.PauseTiming();
    PathTree copy = tree;
    state.ResumeTiming();
    benchmark::DoNotOptimize(shortcutter.shorten(copy, scene.planner.shortcut_rounds, rng));
    PathTreeExtractor::finalize(copy, r.space, hyps, scene.planner.cost.observation);
  }
  state.counters["nodes"] = static_cast<double>(tree.nodes.size());
  state.counters["waypoints"] = static_cast<double>(waypoints);
  state.SetLabel(sceneName(static_cast<int>(state.range(0))));
}
BENCHMARK(BM_ShortcutPathTree)
    ->Args({kDoors, 1000})
    ->Args({kDoorChain10, 110})
    ->ArgNames({"scene", "vertices"})
    ->Unit(benchmark::kMillisecond);

// ---------------------------------------------------------------------------------------------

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
