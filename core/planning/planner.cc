#include "pto/core/planning/planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "pto/core/planning/belief_solver.h"
#include "pto/core/base/check.h"
#include "pto/core/collision/collision_checker.h"
#include "pto/core/robot/configuration_space.h"
#include "pto/core/base/errors.h"
#include "pto/core/sensing/observation_model_factory.h"
#include "pto/core/planning/path_tree_extractor.h"
#include "pto/core/planning/roadmap.h"
#include "pto/core/planning/sampler.h"
#include "pto/core/planning/shortcutter.h"

namespace pto::core {
namespace {

using Clock = std::chrono::steady_clock;

double seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

/// Adds the elapsed time of a scope to a counter.
class ScopedTimer {
 public:
  explicit ScopedTimer(double& sink) : sink_(sink), start_(Clock::now()) {}
  ~ScopedTimer() { sink_ += seconds(start_); }
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

 private:
  double& sink_;
  Clock::time_point start_;
};

// The roadmap is solved again once it has grown by this fraction (and at least kMinDpGrowth
// vertices): the dynamic programme's amortised cost stays a small multiple of the sampling cost.
constexpr double kDpGrowth = 0.2;
constexpr std::size_t kMinDpGrowth = 20;

}  // namespace

struct Planner::Impl {
  Impl(const Problem& p)
      : problem(p),
        options(p.scene().planner),
        space(p.scene().robot, options.cost, p.chain()),
        collision(makeCollisionChecker(p.scene(), p.hypotheses(), p.chain())),
        roadmap(space),
        solver(roadmap, p.hypotheses(), options.cost.observation),
        sampler(p, space, options.seed) {
    // The belief graph may not outgrow the memory limit during a solve either (the roadmap's
    // share is checked between samples).
    solver.setMemoryLimit(static_cast<std::size_t>(options.max_memory_mb) * 1024 * 1024);
    observation = makeObservationModel(p.scene(), p.hypotheses());
    body_values.resize(static_cast<std::size_t>(space.dimension()));
    link_poses.resize(static_cast<std::size_t>(space.model().linkCount()));
    // The rewiring constant of the space's measure and the metric's unit ball (RobotModel).
    const double d = space.model().connectionDimension();
    gamma = options.gamma_factor * 2.0 * std::pow(1.0 + 1.0 / d, 1.0 / d) *
            std::pow(space.measure() / space.model().unitBallVolume(), 1.0 / d);
    dimension = d;
  }

  double radius(std::size_t n) const {
    if (n < 2) n = 2;
    const double nn = static_cast<double>(n);
    double r = gamma * std::pow(std::log(nn) / nn, 1.0 / dimension);
    if (options.max_connection_radius > 0.0) r = std::min(r, options.max_connection_radius);
    return r;
  }

  std::size_t k(std::size_t n) const {
    if (n < 2) n = 2;
    const double kk = options.gamma_factor * M_E * (1.0 + 1.0 / dimension) *
                      std::log(static_cast<double>(n));
    return static_cast<std::size_t>(std::ceil(kk));
  }

  /// Adds a vertex for `state` (owned by the caller until then). Returns -1 when it is free in no
  /// hypothesis.
  int addVertex(ConfigurationSpace::State* state, PlannerStats& stats) {
    double x, y, yaw;
    space.pose2(state, x, y, yaw);
    HypothesisSet valid;
    {
      ScopedTimer t(stats.time_collision);
      valid = collision->stateMask(space, state);
    }
    if (valid.empty()) return -1;
    HypothesisSet goal = problem.goalMaskAt(x, y, yaw) & valid;
    std::vector<OutcomeClass> partition;
    {
      ScopedTimer t(stats.time_observation);
      const RobotModel& model = space.model();
      if (model.chain()) {
        // Each sensor rides on its link, and the robot's other links can hide its view.
        space.values(state, body_values.data());
        model.linkPoses(body_values.data(), link_poses.data());
        partition = observation->observeFromSensors(model.sensorPoses(link_poses.data()),
                                                    model.sensorBodies(link_poses.data()));
      } else {
        // A base robot: every sensor of the robot, each at its mount (sensor_pose.h).
        partition = observation->observe(x, y, yaw);
      }
      ++stats.observation_queries;
    }
    if (!partition.empty()) ++stats.informative_vertices;
    ConfigurationSpace::State* owned = space.allocState();
    space.copyState(owned, state);
    const int v = roadmap.vertexCount();
    std::vector<int> neighbours;
    {
      ScopedTimer t(stats.time_sampling);
      if (options.connection == ConnectionRule::kRadius) {
        stats.connection_radius = radius(static_cast<std::size_t>(v) + 1);
        neighbours = roadmap.near(owned, stats.connection_radius);
      } else {
        stats.connection_k = k(static_cast<std::size_t>(v) + 1);
        neighbours = roadmap.nearest(owned, stats.connection_k);
      }
    }
    const int id = roadmap.addVertex(owned, valid, std::move(goal), std::move(partition));
    PTO_ASSERT(id == v);
    ScopedTimer t(stats.time_collision);
    clearances.push_back(collision->stateClearance(space, owned));
    for (int u : neighbours) connect(u, id);
    return id;
  }

  void connect(int u, int v) {
    const auto* su = roadmap.vertex(u).state;
    const auto* sv = roadmap.vertex(v).state;
    const HypothesisSet endpoints = roadmap.vertex(u).valid & roadmap.vertex(v).valid;
    if (endpoints.empty()) return;
    const bool radius_rule = options.connection == ConnectionRule::kRadius;
    const double limit = radius_rule ? radius(roadmap.vertexCount()) :
                                       std::numeric_limits<double>::infinity();
    // The motion from vertex a to vertex b, with each end's clearance on its own side.
    auto check = [&](ConfigurationSpace::Motion& motion, int a, int b) {
      const auto* sa = roadmap.vertex(a).state;
      const auto* sb = roadmap.vertex(b).state;
      return collision->motionMask(space, motion, space.sweepBound(sa, sb, motion.length()),
                                   endpoints, options.collision_resolution, &clearances[a],
                                   &clearances[b]);
    };
    if (space.lowerBound(su, sv) > limit) return;
    if (space.symmetric()) {
      ConfigurationSpace::Motion motion(space, su, sv);
      const double c = motion.length();
      if (c > limit) return;
      HypothesisSet mask = check(motion, u, v);
      if (!mask.empty()) roadmap.addEdge(u, v, c, std::move(mask), true);
      return;
    }
    ConfigurationSpace::Motion forward(space, su, sv);
    if (forward.length() <= limit) {
      HypothesisSet mask = check(forward, u, v);
      if (!mask.empty()) roadmap.addEdge(u, v, forward.length(), std::move(mask), false);
    }
    ConfigurationSpace::Motion backward(space, sv, su);
    if (backward.length() <= limit) {
      HypothesisSet mask = check(backward, v, u);
      if (!mask.empty()) roadmap.addEdge(v, u, backward.length(), std::move(mask), false);
    }
  }

  const Problem& problem;
  const PlannerOptions& options;
  ConfigurationSpace space;
  std::unique_ptr<CollisionChecker> collision;  ///< planner option collision_checker
  Roadmap roadmap;
  BeliefSolver solver;
  Sampler sampler;
  std::unique_ptr<ObservationModel> observation;
  std::vector<CollisionChecker::Clearance> clearances;  ///< per roadmap vertex
  std::vector<double> body_values;                    ///< scratch: one configuration
  std::vector<Eigen::Isometry3d> link_poses;          ///< scratch: the robot's link poses
  double gamma = 1.0;
  double dimension = 2.0;
};

Planner::Planner(std::shared_ptr<const Problem> problem)
    : problem_(std::move(problem)), impl_(std::make_unique<Impl>(*problem_)) {}

Planner::~Planner() = default;

double Planner::connectionRadius(std::size_t n) const { return impl_->radius(n); }
std::size_t Planner::connectionK(std::size_t n) const { return impl_->k(n); }

/// One run of Planner::solve, in named steps: check the start, add the start vertices, sample
/// until the stop rule fires (solving the belief graph every kDpGrowth of growth), solve once
/// more, and conclude.
class Planner::Run {
 public:
  Run(Planner& planner, const ompl::base::PlannerTerminationCondition& stop)
      : planner_(planner),
        m_(*planner.impl_),
        opt_(withTimeLimit(m_.options, planner.time_limit_)),
        hyps_(planner.problem_->hypotheses()),
        rule_(opt_, [&stop]() { return static_cast<bool>(stop()); }, Clock::now()),
        shortcutter_(m_.space, *m_.collision, hyps_, opt_.collision_resolution),
        shortcut_rng_(opt_.seed ^ 0x9e3779b97f4a7c15ULL),
        extractor_(m_.roadmap, m_.solver, hyps_) {}

  PlanResult run() {
    stats().warm_vertices = planner_.warm_vertices_;
    scratch_ = m_.space.allocState();
    if (startIsFree()) {
      addStartVertices();
      sample();
      // The samples since the last solve count too, unless the budget is spent or the caller
      // cancelled (that solve would stop at once; skipping it keeps the cancel prompt).
      if (result_.termination != Termination::kCancelled && !rule_.outOfTime()) solveAndReport();
      conclude();
    }
    m_.space.freeState(scratch_);
    refreshStats();
    return std::move(result_);
  }

 private:
  /// The scene's options with the time budget lowered to `limit` (> 0) where it is unlimited or
  /// longer; `limit` 0 leaves them as they are.
  static PlannerOptions withTimeLimit(PlannerOptions options, double limit) {
    if (limit > 0.0 && (options.time_budget <= 0.0 || options.time_budget > limit)) {
      options.time_budget = limit;
    }
    return options;
  }

  /// The start must be free in every possible hypothesis, or the problem is ill-posed.
  bool startIsFree() {
    m_.space.fromConfiguration(planner_.problem_->scene().start, scratch_);
    const HypothesisSet& possible = hyps_.possible();
    HypothesisSet blocked = possible;
    blocked.subtract(m_.collision->stateMask(m_.space, scratch_));
    if (blocked.empty()) return true;
    std::string names;
    int listed = 0;
    blocked.forEach([&](int h) {
      if (listed < 5) names += (listed++ ? "; " : "") + hyps_.name(h);
    });
    const std::string& field = planner_.problem_->knowledge().start_field;
    result_.status = PlanStatus::kInvalidStart;
    result_.termination = Termination::kNotStarted;
    result_.message = (field.empty() ? std::string("the start") : field) + " is in collision in " +
                      std::to_string(blocked.count()) + " of the " +
                      std::to_string(possible.count()) + " possible hypotheses (" + names + ")";
    return false;
  }

  void addStartVertices() {
    // The start is free in every possible hypothesis (startIsFree), so it becomes a vertex; on a
    // roadmap started from a snapshot it is just the newest one.
    start_ = m_.addVertex(scratch_, stats());
    PTO_DEMAND(start_ >= 0);
    if (!opt_.sampler.start_views) return;
    for (const auto& q : m_.sampler.startViews()) {
      m_.space.fromConfiguration(q, scratch_);
      m_.addVertex(scratch_, stats());
    }
  }

  /// Draws samples until the stop rule fires; sets the termination.
  void sample() {
    while (true) {
      // Sampling stops early enough for the final solve (estimated by the last one, scaled by
      // the growth since) to end within the budget.
      StopRule::State state;
      state.iterations = stats().iterations;
      state.vertices = static_cast<std::uint64_t>(m_.roadmap.vertexCount());
      state.final_solve_seconds =
          solved_vertices_ > 0 ? last_dp_seconds_ * 1.2 * m_.roadmap.vertexCount() / solved_vertices_
                               : 0.0;
      state.memory_bytes = [this]() { return m_.roadmap.memoryBytes() + m_.solver.memoryBytes(); };
      if (const auto fired = rule_.check(state)) {
        result_.termination = *fired;
        return;
      }
      ++stats().iterations;
      {
        ScopedTimer t(stats().time_sampling);
        m_.sampler.sample(scratch_);
      }
      if (!m_.space.inBounds(scratch_)) continue;
      m_.addVertex(scratch_, stats());
      const auto n = static_cast<std::size_t>(m_.roadmap.vertexCount());
      if (n < next_dp_) continue;
      solveAndReport();
      next_dp_ = n + std::max(kMinDpGrowth, static_cast<std::size_t>(kDpGrowth * static_cast<double>(n)));
      if (opt_.stop_at_first_complete && result_.tree && result_.tree->complete()) {
        result_.termination = Termination::kFirstComplete;
        return;
      }
    }
  }

  /// Solves the belief graph (unless the roadmap is unchanged) and reports a better tree. A solve
  /// stopped by the rule leaves the best tree of the last complete solve standing.
  void solveAndReport() {
    if (m_.roadmap.vertexCount() == solved_vertices_) return;
    bool complete_solve = false;
    {
      const auto dp_start = Clock::now();
      ScopedTimer t(stats().time_dp);
      complete_solve = m_.solver.solve(start_, [this]() { return rule_.interrupted(); });
      ++stats().dp_runs;
      last_dp_seconds_ = seconds(dp_start);
    }
    if (!complete_solve) return;
    solved_vertices_ = m_.roadmap.vertexCount();
    const Value v = m_.solver.value(BeliefSolver::initialBelief(), start_);
    refreshStats();
    if (v.unsolved < 1.0 - Value::kMassTolerance && v < best_dp_) {
      best_dp_ = v;
      report(extractTree(), v);
    }
    if (planner_.on_progress_) planner_.on_progress_(stats());
  }

  PathTree extractTree() {
    ScopedTimer t(stats().time_extraction);
    PathTree tree = extractor_.extract(start_);
    if (opt_.shortcut_rounds > 0) {
      shortcutter_.shorten(tree, opt_.shortcut_rounds, shortcut_rng_);
      PathTreeExtractor::finalize(tree, m_.space, hyps_, opt_.cost.observation);
    }
    return tree;
  }

  /// Keeps `tree` when it is strictly better than the best so far and tells the callback.
  void report(PathTree tree, const Value& dp) {
    const Value tv{1.0 - tree.solved_probability, tree.expected_cost};
    if (!(tv < best_tree_)) return;
    best_tree_ = tv;
    result_.dp_cost = dp.cost;
    stats().best_cost = tree.expected_cost;
    stats().best_solved_probability = tree.solved_probability;
    if (tree.complete() && stats().first_complete < 0.0) stats().first_complete = rule_.elapsed();
    result_.tree = std::move(tree);
    stats().elapsed = rule_.elapsed();
    if (planner_.on_improvement_) planner_.on_improvement_(*result_.tree, stats());
  }

  void refreshStats() {
    auto& s = stats();
    s.vertices = static_cast<std::uint64_t>(m_.roadmap.vertexCount());
    s.edges = m_.roadmap.edgeCount();
    s.belief_nodes = m_.solver.beliefs().size();
    s.beliefs_expanded = m_.solver.expandedCount();
    s.observation_edges = m_.solver.observationEdgeCount();
    s.pose_checks = m_.collision->stats().pose_checks;
    s.motion_checks = m_.collision->stats().motion_checks;
    s.distance_queries = m_.collision->stats().distance_queries;
    s.motions_skipped = m_.collision->stats().motions_skipped;
    s.renders = m_.observation->renders();
    s.memory_bytes = m_.roadmap.memoryBytes() + m_.solver.memoryBytes();
    s.peak_memory_bytes =
        std::max(s.peak_memory_bytes, m_.roadmap.memoryBytes() + m_.solver.solveBytes());
    s.elapsed = rule_.elapsed();
  }

  void conclude() {
    if (!result_.tree) {
      result_.status = PlanStatus::kNoSolution;
      result_.message = "no hypothesis reaches a goal yet";
      hyps_.possible().forEach([&](int h) { result_.unsolved.push_back(hyps_.name(h)); });
    } else if (result_.tree->complete()) {
      result_.status = PlanStatus::kComplete;
    } else {
      result_.status = PlanStatus::kIncomplete;
      result_.unsolved = result_.tree->unsolvedHypotheses();
      result_.message = std::to_string(result_.unsolved.size()) + " hypotheses unsolved";
    }
  }

  PlannerStats& stats() { return result_.stats; }

  Planner& planner_;
  Impl& m_;
  const PlannerOptions opt_;  ///< the scene's, with the caller's time limit (limitTimeBudget)
  const HypothesisSpace& hyps_;
  StopRule rule_;
  Shortcutter shortcutter_;
  std::mt19937_64 shortcut_rng_;
  PathTreeExtractor extractor_;
  PlanResult result_;
  ConfigurationSpace::State* scratch_ = nullptr;
  int start_ = -1;
  Value best_dp_{1.0, 0.0};
  Value best_tree_{1.0, 0.0};
  std::size_t next_dp_ = 1;
  int solved_vertices_ = -1;  // roadmap size at the last completed solve
  double last_dp_seconds_ = 0.0;
};

PlanResult Planner::solve(const ompl::base::PlannerTerminationCondition& stop) {
  return Run(*this, stop).run();
}

void Planner::startFrom(const RoadmapSnapshot& snapshot) {
  PTO_DEMAND(impl_->roadmap.vertexCount() == 0);
  PTO_DEMAND(snapshot.hypothesis_count == 0 || snapshot.hypothesis_count == problem_->hypotheses().size());
  snapshot.restore(impl_->roadmap, impl_->clearances);
  warm_vertices_ = snapshot.vertices.size();
  // A different sample stream from the one that built the snapshot (same seed, same samples).
  impl_->sampler.rng().seed(impl_->options.seed + 0x9e3779b97f4a7c15ULL * (warm_vertices_ + 1));
}

std::shared_ptr<const RoadmapSnapshot> Planner::roadmapSnapshot() const {
  return std::make_shared<const RoadmapSnapshot>(
      RoadmapSnapshot::of(impl_->roadmap, impl_->clearances));
}

const Roadmap& Planner::roadmap() const { return impl_->roadmap; }

void Planner::setBeliefStrategy(BeliefSolver::Strategy strategy) {
  impl_->solver.setStrategy(strategy);
}

const char* toString(PlanStatus status) {
  switch (status) {
    case PlanStatus::kComplete:
      return "complete";
    case PlanStatus::kIncomplete:
      return "incomplete";
    case PlanStatus::kNoSolution:
      return "no_solution";
    case PlanStatus::kInvalidStart:
      return "invalid_start";
  }
  return "unknown";
}

}  // namespace pto::core
