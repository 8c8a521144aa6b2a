#include "pto/core/planning/planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "pto/core/robot/arm_model.h"
#include "pto/core/planning/belief_solver.h"
#include "pto/core/base/check.h"
#include "pto/core/collision/collision_world.h"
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
// Memory is measured every this many iterations.
constexpr std::uint64_t kMemoryCheckInterval = 64;

/// Volume of the unit ball of the configuration metric.
double unitBallVolume(const ConfigurationSpace& space, const CostWeights& weights) {
  const auto& w = weights.dimension_weights;
  const double wx = w.size() > 0 ? w[0] : 1.0, wy = w.size() > 1 ? w[1] : 1.0;
  const double wyaw = w.size() > 2 ? w[2] : 0.5;
  switch (space.kind()) {
    case RobotKind::kDisk:
      return M_PI / std::sqrt(wx * wy);
    case RobotKind::kSE2: {
      // {sqrt(wx dx^2 + wy dy^2) + wyaw |dyaw| <= 1}, yaw range capped at pi.
      const double a = std::min(1.0 / wyaw, M_PI);
      const double v = 2.0 * M_PI * (1.0 - std::pow(1.0 - wyaw * a, 3)) / (3.0 * wyaw);
      return v / std::sqrt(wx * wy);
    }
    case RobotKind::kReedsShepp:
    case RobotKind::kDubins:
      return M_PI * M_PI / 2.0;  // unit 4-ball (see connectionDimension)
    case RobotKind::kMobileManipulator: {
      // {||p||_w + wyaw |dyaw| + sum_j w_j |dq_j| <= 1}: for a sum of norms over components of
      // dimensions d_i with unit balls of volume V_i, the volume is prod(V_i d_i!) / D!.
      const int dof = space.dimension() - 3;
      double v = (M_PI / std::sqrt(wx * wy)) * 2.0;  // plane: V = pi / sqrt(wx wy), 2! = 2
      v *= std::min(2.0 / wyaw, 2.0 * M_PI);         // yaw: a segment, capped at the full turn
      for (int j = 0; j < dof; ++j) v *= 2.0 / space.jointWeight(j);
      return v / std::tgamma(static_cast<double>(space.dimension()) + 1.0);
    }
  }
  return 1.0;
}

/// The exponent's dimension: the space's dimension, or 4 for cars, whose small-time reachable
/// sets scale like a ball-box of dimension 4 in SE(2) (one lateral direction is second order).
double connectionDimension(const ConfigurationSpace& space) {
  if (space.kind() == RobotKind::kReedsShepp || space.kind() == RobotKind::kDubins) return 4.0;
  return space.dimension();
}

}  // namespace

struct Planner::Impl {
  Impl(const Problem& p)
      : problem(p),
        options(p.scene().planner),
        space(p.scene().robot, options.cost, p.chain()),
        collision(p.scene(), p.hypotheses(), p.chain()),
        roadmap(space),
        solver(roadmap, p.hypotheses(), options.cost.observation),
        sampler(p, space, options.seed) {
    observation = makeObservationModel(p.scene(), p.hypotheses());
    if (p.chain()) {
      arm = std::make_unique<ArmModel>(p.chain(), p.scene().robot);
      arm_values.resize(static_cast<std::size_t>(space.dimension()));
    }
    const double d = connectionDimension(space);
    gamma = options.gamma_factor * 2.0 * std::pow(1.0 + 1.0 / d, 1.0 / d) *
            std::pow(space.measure() / unitBallVolume(space, options.cost), 1.0 / d);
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
      valid = collision.stateMask(space, state);
    }
    if (valid.empty()) return -1;
    HypothesisSet goal = problem.goalMaskAt(x, y, yaw) & valid;
    std::vector<OutcomeClass> partition;
    {
      ScopedTimer t(stats.time_observation);
      if (arm) {
        // The camera rides on the arm, and the arm's own links can hide the view.
        space.values(state, arm_values.data());
        arm->place(arm_values.data());
        partition = observation->observeFrom(arm->cameraPose(), arm->bodySolids(true));
      } else {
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
    clearances.push_back(collision.stateClearance(space, owned));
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
    auto check = [&](ConfigurationSpace::Motion& motion, const ConfigurationSpace::State* a,
                     const ConfigurationSpace::State* b) {
      return collision.motionMask(space, motion, space.sweepBound(a, b, motion.length()),
                                  endpoints, options.collision_resolution, &clearances[u],
                                  &clearances[v]);
    };
    if (space.lowerBound(su, sv) > limit) return;
    if (space.symmetric()) {
      ConfigurationSpace::Motion motion(space, su, sv);
      const double c = motion.length();
      if (c > limit) return;
      HypothesisSet mask = check(motion, su, sv);
      if (!mask.empty()) roadmap.addEdge(u, v, c, std::move(mask), true);
      return;
    }
    ConfigurationSpace::Motion forward(space, su, sv);
    if (forward.length() <= limit) {
      HypothesisSet mask = check(forward, su, sv);
      if (!mask.empty()) roadmap.addEdge(u, v, forward.length(), std::move(mask), false);
    }
    ConfigurationSpace::Motion backward(space, sv, su);
    if (backward.length() <= limit) {
      HypothesisSet mask = check(backward, sv, su);
      if (!mask.empty()) roadmap.addEdge(v, u, backward.length(), std::move(mask), false);
    }
  }

  const Problem& problem;
  const PlannerOptions& options;
  ConfigurationSpace space;
  CollisionWorld collision;
  Roadmap roadmap;
  BeliefSolver solver;
  Sampler sampler;
  std::unique_ptr<ObservationModel> observation;
  std::vector<CollisionWorld::Clearance> clearances;  ///< per roadmap vertex
  std::unique_ptr<ArmModel> arm;                      ///< mobile manipulators: camera and body
  std::vector<double> arm_values;                     ///< scratch configuration
  double gamma = 1.0;
  double dimension = 2.0;
};

Planner::Planner(std::shared_ptr<const Problem> problem)
    : problem_(std::move(problem)), impl_(std::make_unique<Impl>(*problem_)) {}

Planner::~Planner() = default;

double Planner::connectionRadius(std::size_t n) const { return impl_->radius(n); }
std::size_t Planner::connectionK(std::size_t n) const { return impl_->k(n); }

PlanResult Planner::solve(const ompl::base::PlannerTerminationCondition& stop) {
  auto& m = *impl_;
  const auto start_time = Clock::now();
  const PlannerOptions& opt = m.options;
  const HypothesisSpace& hyps = problem_->hypotheses();
  PlanResult result;
  PlannerStats& stats = result.stats;

  auto refreshStats = [&]() {
    stats.vertices = static_cast<std::uint64_t>(m.roadmap.vertexCount());
    stats.edges = m.roadmap.edgeCount();
    stats.belief_nodes = m.solver.beliefs().size();
    stats.observation_edges = m.solver.observationEdgeCount();
    stats.pose_checks = m.collision.stats().pose_checks;
    stats.motion_checks = m.collision.stats().motion_checks;
    stats.distance_queries = m.collision.stats().distance_queries;
    stats.motions_skipped = m.collision.stats().motions_skipped;
    stats.renders = m.observation->renders();
    stats.memory_bytes = m.roadmap.memoryBytes() + m.solver.memoryBytes();
    stats.elapsed = seconds(start_time);
  };

  // The start: free in every hypothesis, or the problem is ill-posed.
  ConfigurationSpace::State* scratch = m.space.allocState();
  m.space.fromConfiguration(problem_->scene().start, scratch);
  {
    const HypothesisSet free = m.collision.stateMask(m.space, scratch);
    if (free.count() != hyps.size()) {
      std::string names;
      int listed = 0;
      for (int h = 0; h < hyps.size() && listed < 5; ++h) {
        if (!free.test(h)) {
          names += (listed++ ? "; " : "") + hyps.name(h);
        }
      }
      m.space.freeState(scratch);
      result.status = PlanStatus::kInvalidStart;
      result.termination = Termination::kNotStarted;
      result.message = "the start is in collision in " +
                       std::to_string(hyps.size() - free.count()) + " hypotheses (" + names + ")";
      refreshStats();
      return result;
    }
  }
  const int start = m.addVertex(scratch, stats);
  PTO_DEMAND(start == 0);
  if (opt.sampler.start_views) {
    for (const auto& q : m.sampler.startViews()) {
      m.space.fromConfiguration(q, scratch);
      m.addVertex(scratch, stats);
    }
  }

  Shortcutter shortcutter(m.space, m.collision, hyps, opt.collision_resolution);
  std::mt19937_64 shortcut_rng(opt.seed ^ 0x9e3779b97f4a7c15ULL);
  PathTreeExtractor extractor(m.roadmap, m.solver, hyps);
  Value best_dp{1.0, 0.0};
  Value best_tree{1.0, 0.0};
  std::size_t next_dp = 1;
  int solved_vertices = -1;  // roadmap size at the last completed solve
  double last_dp_seconds = 0.0;
  // A solve stops early on the caller's condition, or when the time budget is spent (the best
  // tree of the last complete solve stands).
  auto out_of_time = [&]() {
    return opt.time_budget > 0.0 && seconds(start_time) >= opt.time_budget;
  };
  auto interrupted = [&]() { return stop() || out_of_time(); };

  auto solveAndReport = [&]() {
    if (m.roadmap.vertexCount() == solved_vertices) return;
    bool complete_solve = false;
    {
      const auto dp_start = Clock::now();
      ScopedTimer t(stats.time_dp);
      complete_solve = m.solver.solve(start, interrupted);
      ++stats.dp_runs;
      last_dp_seconds = seconds(dp_start);
    }
    if (!complete_solve) return;
    solved_vertices = m.roadmap.vertexCount();
    const Value v = m.solver.value(BeliefSolver::initialBelief(), start);
    refreshStats();
    if (v.unsolved < 1.0 - Value::kMassTolerance && v < best_dp) {
      best_dp = v;
      PathTree tree;
      {
        ScopedTimer t(stats.time_extraction);
        tree = extractor.extract(start);
        if (opt.shortcut_rounds > 0) {
          shortcutter.shorten(tree, opt.shortcut_rounds, shortcut_rng);
          PathTreeExtractor::finalize(tree, m.space, hyps, opt.cost.observation);
        }
      }
      const Value tv{1.0 - tree.solved_probability, tree.expected_cost};
      if (tv < best_tree) {
        best_tree = tv;
        result.dp_cost = v.cost;
        stats.best_cost = tree.expected_cost;
        stats.best_solved_probability = tree.solved_probability;
        if (tree.complete() && stats.first_complete < 0.0) stats.first_complete = seconds(start_time);
        result.tree = std::move(tree);
        stats.elapsed = seconds(start_time);
        if (on_improvement_) on_improvement_(*result.tree, stats);
      }
    }
    if (on_progress_) on_progress_(stats);
  };

  result.termination = Termination::kCancelled;
  while (true) {
    if (stop()) {
      result.termination = Termination::kCancelled;
      break;
    }
    // Sampling stops early enough for the final solve (estimated by the last one, scaled by the
    // growth since) to end within the budget.
    const double final_solve =
        solved_vertices > 0 ? last_dp_seconds * 1.2 * m.roadmap.vertexCount() / solved_vertices : 0.0;
    if (opt.time_budget > 0.0 && seconds(start_time) + final_solve >= opt.time_budget) {
      result.termination = Termination::kTimeBudget;
      break;
    }
    if (opt.max_iterations > 0 && stats.iterations >= opt.max_iterations) {
      result.termination = Termination::kIterationLimit;
      break;
    }
    if (opt.max_vertices > 0 && static_cast<std::uint64_t>(m.roadmap.vertexCount()) >= opt.max_vertices) {
      result.termination = Termination::kGraphLimit;
      break;
    }
    if (opt.max_memory_mb > 0 && stats.iterations % kMemoryCheckInterval == 0 &&
        m.roadmap.memoryBytes() + m.solver.memoryBytes() > opt.max_memory_mb * 1024 * 1024) {
      result.termination = Termination::kMemoryLimit;
      break;
    }
    ++stats.iterations;
    {
      ScopedTimer t(stats.time_sampling);
      m.sampler.sample(scratch);
    }
    if (!m.space.inBounds(scratch)) continue;
    m.addVertex(scratch, stats);
    if (static_cast<std::size_t>(m.roadmap.vertexCount()) >= next_dp) {
      solveAndReport();
      const auto n = static_cast<std::size_t>(m.roadmap.vertexCount());
      next_dp = n + std::max(kMinDpGrowth, static_cast<std::size_t>(kDpGrowth * static_cast<double>(n)));
      if (opt.stop_at_first_complete && result.tree && result.tree->complete()) {
        result.termination = Termination::kFirstComplete;
        break;
      }
    }
  }
  m.space.freeState(scratch);
  if (!out_of_time()) solveAndReport();  // the samples since the last run count too

  refreshStats();
  if (!result.tree) {
    result.status = PlanStatus::kNoSolution;
    result.message = "no hypothesis reaches a goal yet";
    for (int h = 0; h < hyps.size(); ++h) result.unsolved.push_back(hyps.name(h));
  } else if (result.tree->complete()) {
    result.status = PlanStatus::kComplete;
  } else {
    result.status = PlanStatus::kIncomplete;
    result.unsolved = result.tree->unsolvedHypotheses();
    result.message = std::to_string(result.unsolved.size()) + " hypotheses unsolved";
  }
  return result;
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

const char* toString(Termination termination) {
  switch (termination) {
    case Termination::kTimeBudget:
      return "time_budget";
    case Termination::kIterationLimit:
      return "iteration_limit";
    case Termination::kCancelled:
      return "cancelled";
    case Termination::kGraphLimit:
      return "graph_limit";
    case Termination::kMemoryLimit:
      return "memory_limit";
    case Termination::kFirstComplete:
      return "first_complete";
    case Termination::kNotStarted:
      return "not_started";
  }
  return "unknown";
}

}  // namespace pto::core
