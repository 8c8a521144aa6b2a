#include "pto/core/planning/planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iterator>
#include <optional>

#include "pto/core/planning/belief_solver.h"
#include "pto/core/planning/change_region.h"
#include "pto/core/base/check.h"
#include "pto/core/collision/collision_checker.h"
#include "pto/core/robot/configuration_space.h"
#include "pto/core/base/errors.h"
#include "pto/core/planning/goal_blockage.h"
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

// While a snapshot is replayed and some possible hypothesis reaches no goal yet, reachability is
// looked at again every this many vertices (Run::replaySolveMayImprove).
constexpr std::size_t kReplayReachStep = 10;
// A snapshot's tree vertices: the run's best tree and those it inherited, while together they
// are at most this many (a replay solves only once it has added them all); the run's alone
// beyond.
constexpr std::size_t kMaxTreeVertices = 256;

// sampler.tree: how far a tree sample may lie from the best tree's paths, as a fraction of the
// connection radius r(n) (docs/benchmarks.md, "Tree samples": 0.15 and 0.25 refine parking alike,
// 0.5 less).
constexpr double kTreeSpread = 0.25;

// LAZY edge evaluation: the fractions of a new edge's motion whose states are checked at once
// (Impl::addEdge).
constexpr double kLazyProbes[] = {0.5, 0.25, 0.75};

}  // namespace

/// Planner::startFrom with `replay` and Planner::rebaseFrom: a snapshot's vertices added to the
/// roadmap one at a time (next()), each with its edges to the snapshot vertices added before it
/// (the snapshot's; rebased: those a cold build of the snapshot's vertices on this scene gives,
/// checked again only where a changed solid can reach them) and checked connections to the
/// run's own vertices (start, start views, samples) the connection rule gives. `ordered`: the
/// snapshot's tree vertices first (RoadmapSnapshot::tree_vertices), then the rest, each part
/// in the snapshot's order; otherwise (and for a rebase under the k-nearest rule, whose pairs
/// depend on the order) all in the snapshot's order. The edges are the same either way: a pair
/// of snapshot vertices i < j is one under the radius rule r(j + 1) of the snapshot's build.
/// Snapshot and roadmap indices differ (ids_, index_).
class Planner::Replay {
 public:
  /// `region`: rebase onto this scene (rebaseFrom); none: the snapshot is of this scene.
  Replay(Impl& m, std::shared_ptr<const RoadmapSnapshot> snapshot,
         std::optional<ChangeRegion> region, bool everything, bool ordered);
  [[nodiscard]] bool done() const { return next_ == size_; }
  /// Adds the next snapshot vertex. `scratch`: a state to use.
  void next(ConfigurationSpace::State* scratch, PlannerStats& stats);
  /// Are the snapshot's tree vertices still being added?
  [[nodiscard]] bool inTree() const { return next_ < tree_count_; }
  /// Has the last next() added the last of the snapshot's tree vertices? (True once.)
  [[nodiscard]] bool takeTreeEnd() { return std::exchange(tree_end_, false); }
  [[nodiscard]] const RebaseStats& stats() const { return stats_; }

 private:
  struct Annotations {
    HypothesisSet valid;
    HypothesisSet goal;
    std::vector<OutcomeClass> partition;
    CollisionClearance clearance;
  };
  std::vector<int> replayOrder(bool ordered);  // sets tree_count_
  Annotations annotate(std::size_t i, ConfigurationSpace::State* state, PlannerStats& stats);
  [[nodiscard]] std::vector<int> snapshotNeighbours(const ConfigurationSpace::State* state,
                                                    std::size_t i) const;
  /// The radius rule's r(max(i, j) + 1): snapshot vertices i and j are paired within it.
  [[nodiscard]] double pairRadius(std::size_t i, std::size_t j) const;
  void addSnapshotEdges(std::size_t i);
  void connectRebased(std::size_t i, const std::vector<int>& pairs);
  [[nodiscard]] bool affected(std::size_t j, std::size_t i) const;
  void reuse(std::size_t from, std::size_t to);
  /// Of snapshot vertices a and b, the one replayed later (which holds their edges: edgesOf).
  [[nodiscard]] std::size_t later(std::size_t a, std::size_t b) const {
    return position_[a] > position_[b] ? a : b;
  }
  [[nodiscard]] int snapshotIndex(int v) const {
    return static_cast<std::size_t>(v) < index_.size() ? index_[static_cast<std::size_t>(v)] : -1;
  }

  Impl& m_;
  std::shared_ptr<const RoadmapSnapshot> s_;  ///< released once done
  const std::size_t size_;
  const std::optional<ChangeRegion> region_;
  const bool everything_;
  std::vector<int> order_;        ///< snapshot indices in replay order
  std::vector<int> position_;     ///< per snapshot vertex: its place in order_
  std::size_t tree_count_ = 0;    ///< the tree vertices at the front of order_
  bool tree_end_ = false;         ///< takeTreeEnd
  std::size_t next_ = 0;          ///< the next place in order_
  /// Snapshot vertex i's edges to the ones replayed before it are the snapshot edges
  /// edges_[edge_start_[i]] to edges_[edge_start_[i + 1] - 1] (one array: a replay starts in
  /// the time of a few vertices, not of an allocation per vertex).
  std::vector<int> edge_start_;
  std::vector<int> edges_;
  struct EdgeRange {
    const int* first;
    const int* last;
    [[nodiscard]] const int* begin() const { return first; }
    [[nodiscard]] const int* end() const { return last; }
  };
  [[nodiscard]] EdgeRange edgesOf(std::size_t i) const {
    return {edges_.data() + edge_start_[i], edges_.data() + edge_start_[i + 1]};
  }
  std::vector<int> ids_;          ///< per snapshot vertex: its roadmap index once replayed, else -1
  std::vector<int> index_;  ///< per roadmap vertex (to the last replayed): snapshot index, -1 own
  std::vector<double> distance_;  ///< rebased, per replayed snapshot vertex: lower bound to the change
  std::vector<char> changed_;     ///< rebased: its mask or clearance differs from the snapshot's
  RebaseStats stats_;
};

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
    probe = space.allocState();
  }
  ~Impl() { space.freeState(probe); }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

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

  /// The hypotheses in which `state` is free.
  HypothesisSet validAt(const ConfigurationSpace::State* state, PlannerStats& stats) {
    ScopedTimer t(stats.time_collision);
    return collision->stateMask(space, state);
  }

  /// The observation partition at `state`.
  std::vector<OutcomeClass> partitionAt(const ConfigurationSpace::State* state,
                                        PlannerStats& stats) {
    ScopedTimer t(stats.time_observation);
    ++stats.observation_queries;
    const RobotModel& model = space.model();
    if (model.chain()) {
      // Each sensor rides on its link, and the robot's other links can hide its view.
      space.values(state, body_values.data());
      model.linkPoses(body_values.data(), link_poses.data());
      return observation->observeFromSensors(model.sensorPoses(link_poses.data()),
                                             model.sensorBodies(link_poses.data()));
    }
    // A base robot: every sensor of the robot, each at its mount (sensor_pose.h).
    double x, y, yaw;
    space.pose2(state, x, y, yaw);
    return observation->observe(x, y, yaw);
  }

  HypothesisSet goalAt(const ConfigurationSpace::State* state, const HypothesisSet& valid) const {
    double x, y, yaw;
    space.pose2(state, x, y, yaw);
    return problem.goalMaskAt(x, y, yaw) & valid;
  }

  /// Adds a vertex for `state` (owned by the caller until then). Returns -1 when it is free in no
  /// hypothesis.
  int addVertex(ConfigurationSpace::State* state, PlannerStats& stats) {
    HypothesisSet valid = validAt(state, stats);
    if (valid.empty()) return -1;
    HypothesisSet goal = goalAt(state, valid);
    std::vector<OutcomeClass> partition = partitionAt(state, stats);
    CollisionClearance clearance;
    {
      ScopedTimer t(stats.time_collision);
      clearance = collision->stateClearance(space, state);
    }
    return insert(state, std::move(valid), std::move(goal), std::move(partition),
                  std::move(clearance), stats, [this](int u, int v) { connect(u, v); });
  }

  /// Adds the vertex (a copy of `state`, with its annotations) and connects it to the
  /// neighbours the connection rule gives it among the vertices before it, through
  /// `connect(u, v)` for each neighbour u (increasing index).
  template <typename Connect>
  int insert(const ConfigurationSpace::State* state, HypothesisSet valid, HypothesisSet goal,
             std::vector<OutcomeClass> partition, CollisionClearance clearance,
             PlannerStats& stats, Connect&& connect_to) {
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
    const int id = roadmap.addVertex(owned, std::move(valid), std::move(goal), std::move(partition));
    PTO_ASSERT(id == v);
    clearances.push_back(std::move(clearance));
    ScopedTimer t(stats.time_collision);
    for (int u : neighbours) connect_to(u, id);
    return id;
  }

  /// The mask of `motion` from vertex a to vertex b within `hypotheses` (at most those in which
  /// both ends are free), with each end's clearance on its own side.
  HypothesisSet motionMask(ConfigurationSpace::Motion& motion, int a, int b,
                           const HypothesisSet& hypotheses) {
    const auto* sa = roadmap.vertex(a).state;
    const auto* sb = roadmap.vertex(b).state;
    return collision->motionMask(space, motion, space.sweepBound(sa, sb, motion.length()),
                                 hypotheses, options.collision_resolution, &clearances[a],
                                 &clearances[b]);
  }

  /// Adds the edge a -> b (both ways in a symmetric space): checked now (EAGER; not added when
  /// free in no hypothesis), or with the ends' hypotheses as its mask until checked (LAZY).
  void addEdge(ConfigurationSpace::Motion& motion, int a, int b, const HypothesisSet& endpoints) {
    const bool both_ways = space.symmetric();
    if (options.edge_evaluation == EdgeEvaluation::kLazy) {
      // A motion is free only where its inner states are: a few of them (a state check costs
      // microseconds, a long motion's check a millisecond) take out the hypotheses in which the
      // edge is surely blocked, so the policy rarely takes an edge its check then rules out.
      HypothesisSet mask = endpoints;
      for (double t : kLazyProbes) {
        if (mask.empty()) return;  // blocked in every hypothesis: dropped, as EAGER drops it
        motion.at(t, probe);
        mask &= collision->stateMask(space, probe);
      }
      if (!mask.empty()) roadmap.addEdge(a, b, motion.length(), std::move(mask), both_ways, false);
      return;
    }
    HypothesisSet mask = motionMask(motion, a, b, endpoints);
    if (!mask.empty()) roadmap.addEdge(a, b, motion.length(), std::move(mask), both_ways);
  }

  void connect(int u, int v) {
    const bool radius_rule = options.connection == ConnectionRule::kRadius;
    connect(u, v, radius_rule ? radius(roadmap.vertexCount()) :
                                std::numeric_limits<double>::infinity());
  }

  /// Connects u and v by the motions between them no longer than `limit`.
  void connect(int u, int v, double limit) {
    const auto* su = roadmap.vertex(u).state;
    const auto* sv = roadmap.vertex(v).state;
    const HypothesisSet endpoints = roadmap.vertex(u).valid & roadmap.vertex(v).valid;
    if (endpoints.empty()) return;
    if (space.lowerBound(su, sv) > limit) return;
    ConfigurationSpace::Motion forward(space, su, sv);
    if (forward.length() <= limit) addEdge(forward, u, v, endpoints);
    if (space.symmetric()) return;
    ConfigurationSpace::Motion backward(space, sv, su);
    if (backward.length() <= limit) addEdge(backward, v, u, endpoints);
  }

  /// Checks the motion of the unchecked edge roadmap.outEdges(from)[k] and gives the edge (and,
  /// in a symmetric space, its reverse) the checked mask. Returns true when the mask shrank.
  bool checkEdge(int from, std::size_t k) {
    const Roadmap::Edge& e = roadmap.outEdges(from)[k];
    // A reversed edge stands for the motion to -> from, checked in that direction.
    const int a = e.reversed ? e.to : from;
    const int b = e.reversed ? from : e.to;
    // Within the optimistic mask: the checked one is a subset of it.
    const HypothesisSet optimistic = roadmap.mask(e.mask);
    ConfigurationSpace::Motion motion(space, roadmap.vertex(a).state, roadmap.vertex(b).state);
    return roadmap.setEdgeMask(from, k, motionMask(motion, a, b, optimistic));
  }

  /// Checks every edge not checked yet (an EAGER planner started from a LAZY one's roadmap).
  void checkAllEdges() {
    for (int v = 0; v < roadmap.vertexCount(); ++v) {
      for (std::size_t k = 0; k < roadmap.outEdges(v).size(); ++k) {
        if (!roadmap.outEdges(v)[k].checked) checkEdge(v, k);
      }
    }
  }

  /// Adds snapshot edge `edge` as the roadmap edge a -> b with the snapshot's `mask`: as it was
  /// (checked, or unchecked for a LAZY planner), or, when it is unchecked and this planner is
  /// EAGER, checked now (not added when free in no hypothesis, as EAGER drops such edges).
  void addSnapshotEdge(int a, int b, const RoadmapSnapshot::Edge& edge, const HypothesisSet& mask) {
    if (edge.checked || options.edge_evaluation == EdgeEvaluation::kLazy) {
      roadmap.addEdge(a, b, edge.cost, mask, space.symmetric(), edge.checked);
      return;
    }
    ConfigurationSpace::Motion motion(space, roadmap.vertex(a).state, roadmap.vertex(b).state);
    HypothesisSet checked = motionMask(motion, a, b, mask);
    if (!checked.empty()) roadmap.addEdge(a, b, edge.cost, std::move(checked), space.symmetric());
  }

  /// The hypotheses of `possible` in which a goal vertex is reachable from `start` by edges
  /// valid in them (unchecked edges by their optimistic masks): a complete tree needs them all.
  HypothesisSet goalsReachable(int start, const HypothesisSet& possible) const {
    const auto w = static_cast<std::size_t>(possible.wordCount());
    std::vector<std::uint64_t> reach(static_cast<std::size_t>(roadmap.vertexCount()) * w, 0);
    std::copy(possible.words(), possible.words() + w, reach.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(start) * w));
    std::vector<int> work{start};
    while (!work.empty()) {
      const int u = work.back();
      work.pop_back();
      const std::uint64_t* ru = reach.data() + static_cast<std::size_t>(u) * w;
      for (const Roadmap::Edge& e : roadmap.outEdges(u)) {
        const std::uint64_t* m = roadmap.maskWords(e.mask);
        std::uint64_t* rv = reach.data() + static_cast<std::size_t>(e.to) * w;
        bool grew = false;
        for (std::size_t i = 0; i < w; ++i) {
          const std::uint64_t add = ru[i] & m[i] & ~rv[i];
          rv[i] |= add;
          grew = grew || add != 0;
        }
        if (grew) work.push_back(e.to);
      }
    }
    std::vector<std::uint64_t> reached(w, 0);
    for (int v = 0; v < roadmap.vertexCount(); ++v) {
      const std::uint64_t* rv = reach.data() + static_cast<std::size_t>(v) * w;
      const std::uint64_t* goal = roadmap.vertex(v).goal.words();
      for (std::size_t i = 0; i < w; ++i) reached[i] |= rv[i] & goal[i];
    }
    return HypothesisSet::fromWords(possible.size(), reached.data());
  }

  /// The roadmap snapshot's tree vertices (RoadmapSnapshot::tree_vertices): the best tree's
  /// and the inherited ones (kMaxTreeVertices), by increasing index.
  std::vector<int> treeVertices() const {
    std::vector<int> all;
    std::set_union(best_tree_vertices.begin(), best_tree_vertices.end(),
                   inherited_tree_vertices.begin(), inherited_tree_vertices.end(),
                   std::back_inserter(all));
    return all.size() <= kMaxTreeVertices || best_tree_vertices.empty() ? all : best_tree_vertices;
  }

  /// Planner::startFrom with `replay`, rebaseFrom: are snapshot vertices still to be added?
  bool replaying() const { return replay && !replay->done(); }

  /// insertAfterReplay: are configurations still to be inserted (after the replay)?
  bool inserting() const { return inserted < insert_after_replay.size(); }

  /// Inserts the next insertAfterReplay configuration as a sample is (addVertex, checked), and
  /// marks its vertex inherited (2 in from_snapshot: not the run's own).
  void insertNext(ConfigurationSpace::State* scratch, PlannerStats& stats) {
    const Configuration& q = insert_after_replay[inserted++];
    if (static_cast<int>(q.size()) != space.dimension()) return;
    space.fromConfiguration(q, scratch);
    if (!space.inBounds(scratch)) return;
    const int id = addVertex(scratch, stats);
    if (id < 0) return;
    from_snapshot.resize(static_cast<std::size_t>(id) + 1, 0);
    from_snapshot[static_cast<std::size_t>(id)] = 2;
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
  std::unique_ptr<Replay> replay;  ///< startFrom with replay, rebaseFrom
  std::vector<char> from_snapshot;  // 1: a snapshot's vertex, 2: insertAfterReplay's
  std::vector<int> best_tree_vertices;  ///< Run::keepTreeVertices
  std::vector<int> inherited_tree_vertices;  ///< a snapshot's tree_vertices, as roadmap indices
  std::vector<Configuration> insert_after_replay;  ///< Planner::insertAfterReplay
  std::size_t inserted = 0;                         ///< of those, how many solve() took
  std::vector<double> body_values;                    ///< scratch: one configuration
  std::vector<Eigen::Isometry3d> link_poses;          ///< scratch: the robot's link poses
  double gamma = 1.0;
  double dimension = 2.0;
  ConfigurationSpace::State* probe = nullptr;  ///< scratch: an inner state of a lazy edge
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
    if (startIsFree() && goalsAreReachable()) {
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

  /// No goal may be in collision in all its hypotheses (GoalBlockage), or the budget is spent
  /// on a goal no path can reach.
  bool goalsAreReachable() {
    std::optional<std::string> blocked = GoalBlockage(*planner_.problem_).firstBlockedGoal();
    if (!blocked) return true;
    result_.status = PlanStatus::kInvalidGoal;
    result_.termination = Termination::kNotStarted;
    result_.message = std::move(*blocked);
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
      if (m_.replaying()) {
        m_.replay->next(scratch_, stats());
      } else if (m_.inserting()) {
        m_.insertNext(scratch_, stats());
      } else {
        ++stats().iterations;
        {
          ScopedTimer t(stats().time_sampling);
          m_.sampler.sample(scratch_);
        }
        if (!m_.space.inBounds(scratch_)) continue;
        m_.addVertex(scratch_, stats());
      }
      const auto n = static_cast<std::size_t>(m_.roadmap.vertexCount());
      // A snapshot's tree vertices are solved once they are all in (the snapshot's best tree
      // is then there to find, or what a rebase left of it).
      if (m_.replay && m_.replay->inTree()) continue;
      const bool tree_replayed = m_.replay && m_.replay->takeTreeEnd();
      if (n < next_dp_ && !tree_replayed) continue;
      if (m_.replaying() && !replaySolveMayImprove()) {
        next_dp_ = n + kReplayReachStep;
        continue;
      }
      solveAndReport();
      next_dp_ = n + std::max(kMinDpGrowth, static_cast<std::size_t>(kDpGrowth * static_cast<double>(n)));
      if (opt_.stop_at_first_complete && result_.tree && result_.tree->complete()) {
        result_.termination = Termination::kFirstComplete;
        return;
      }
    }
  }

  /// While replaying a snapshot: the belief graph is solved on the usual schedule once every
  /// possible hypothesis reaches a goal in the roadmap (a complete tree may exist); before, only
  /// when the hypotheses that do have grown since the last solve (a tree may solve more).
  bool replaySolveMayImprove() {
    const HypothesisSet& possible = hyps_.possible();
    const HypothesisSet reached = m_.goalsReachable(start_, possible);
    if (reached == possible) return true;
    if (replay_reached_ && *replay_reached_ == reached) return false;
    replay_reached_ = reached;
    return !reached.empty();
  }

  /// Solves the belief graph (unless the roadmap is unchanged) and reports a better tree. A solve
  /// stopped by the rule leaves the best tree of the last complete solve standing.
  ///
  /// LAZY edge evaluation: unchecked edges carry the hypotheses of their ends, a superset of
  /// their checked masks, so the value solved is a lower bound of the checked roadmap's. When it
  /// beats the best so far, the edges of its optimal policy are checked; if each stays valid in
  /// the belief that takes it, the policy is feasible on the checked roadmap at the bound's
  /// value, hence optimal there (the same value as EAGER on the same vertices); otherwise the
  /// graph is solved again with the checked masks. Each round checks at least one more edge.
  void solveAndReport() {
    if (m_.roadmap.vertexCount() == solved_vertices_) return;
    const auto dp_start = Clock::now();
    const bool lazy = opt_.edge_evaluation == EdgeEvaluation::kLazy;
    std::optional<PathTree> tree;
    std::vector<PathTreeExtractor::PolicyMotion> policy;
    Value v;
    bool better = false;
    while (true) {
      bool complete_solve = false;
      {
        ScopedTimer t(stats().time_dp);
        complete_solve = m_.solver.solve(start_, [this]() { return rule_.interrupted(); });
        ++stats().dp_runs;
      }
      last_dp_seconds_ = seconds(dp_start);
      if (!complete_solve) return;
      v = m_.solver.value(BeliefSolver::initialBelief(), start_);
      better = v.unsolved < 1.0 - Value::kMassTolerance && v < best_dp_;
      if (!better || !lazy) break;
      tree = policyOnCheckedEdges(policy);
      if (tree) break;
      if (rule_.interrupted()) return;
    }
    last_dp_seconds_ = seconds(dp_start);
    solved_vertices_ = m_.roadmap.vertexCount();
    refreshStats();
    if (better) {
      best_dp_ = v;
      if (!tree) tree = extractTree(policy);
      report(shortened(std::move(*tree)), v, policy);
    }
    if (planner_.on_progress_) planner_.on_progress_(stats());
  }

  /// LAZY: the optimal policy's tree, after checking the unchecked edges it takes, when each of
  /// them is valid in the belief that takes it; nothing otherwise. Tells the solver when a mask
  /// shrank.
  std::optional<PathTree> policyOnCheckedEdges(
      std::vector<PathTreeExtractor::PolicyMotion>& motions) {
    motions.clear();
    std::optional<PathTree> tree;
    {
      ScopedTimer t(stats().time_extraction);
      tree = extractor_.extract(start_, &motions);
    }
    bool valid = true;
    bool shrank = false;
    ScopedTimer t(stats().time_collision);
    for (const auto& motion : motions) {
      const auto& out = m_.roadmap.outEdges(motion.from);
      for (std::size_t k = 0; k < out.size(); ++k) {
        if (out[k].to != motion.to || out[k].checked) continue;
        shrank = m_.checkEdge(motion.from, k) || shrank;
        valid = valid && m_.roadmap.validIn(out[k], m_.solver.belief(motion.belief).hypotheses);
      }
    }
    if (shrank) m_.solver.invalidate();
    if (!valid) tree.reset();
    return tree;
  }

  /// The optimal policy's tree (not shortcut yet) and, in `motions`, its roadmap motions.
  PathTree extractTree(std::vector<PathTreeExtractor::PolicyMotion>& motions) {
    ScopedTimer t(stats().time_extraction);
    motions.clear();
    return extractor_.extract(start_, &motions);
  }

  /// The tree, shortcut (shortcut_rounds).
  PathTree shortened(PathTree tree) {
    ScopedTimer t(stats().time_extraction);
    if (opt_.shortcut_rounds > 0) {
      shortcutter_.shorten(tree, opt_.shortcut_rounds, shortcut_rng_);
      PathTreeExtractor::finalize(tree, m_.space, hyps_, opt_.cost.observation);
    }
    return tree;
  }

  /// Keeps `tree` (of the policy `motions`) when it is strictly better than the best so far and
  /// tells the callback.
  void report(PathTree tree, const Value& dp,
              const std::vector<PathTreeExtractor::PolicyMotion>& motions) {
    const Value tv{1.0 - tree.solved_probability, tree.expected_cost};
    if (!(tv < best_tree_)) return;
    best_tree_ = tv;
    keepTreeVertices(motions);
    result_.dp_cost = dp.cost;
    stats().best_cost = tree.expected_cost;
    stats().best_solved_probability = tree.solved_probability;
    if (tree.complete() && stats().first_complete < 0.0) stats().first_complete = rule_.elapsed();
    result_.tree = std::move(tree);
    focusSampler();
    stats().elapsed = rule_.elapsed();
    if (planner_.on_improvement_) planner_.on_improvement_(*result_.tree, stats());
  }

  /// The best tree's roadmap vertices (its policy's, before shortcutting), for the roadmap's
  /// snapshot (RoadmapSnapshot::tree_vertices): a later run replays them first.
  void keepTreeVertices(const std::vector<PathTreeExtractor::PolicyMotion>& motions) {
    std::vector<int>& kept = m_.best_tree_vertices;
    kept.assign(1, start_);
    for (const auto& motion : motions) {
      kept.push_back(motion.from);
      kept.push_back(motion.to);
    }
    std::sort(kept.begin(), kept.end());
    kept.erase(std::unique(kept.begin(), kept.end()), kept.end());
  }

  /// sampler.tree: tree samples refine the new best tree once it is complete, within a quarter
  /// of the connection radius r(n) of the roadmap now (a sample is a neighbour candidate of the
  /// tree's vertices). Until the first complete tree they are uniform ones drawn from the same
  /// random numbers, so the run up to it is the run without tree samples.
  void focusSampler() {
    if (opt_.sampler.tree <= 0.0 || !result_.tree->complete()) return;
    m_.sampler.focusOn(*result_.tree, kTreeSpread * m_.radius(static_cast<std::size_t>(
                                                        m_.roadmap.vertexCount())));
  }

  void refreshStats() {
    auto& s = stats();
    s.vertices = static_cast<std::uint64_t>(m_.roadmap.vertexCount());
    s.edges = m_.roadmap.edgeCount();
    s.unchecked_edges = m_.roadmap.uncheckedEdgeCount();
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
  std::optional<HypothesisSet> replay_reached_;  ///< replaySolveMayImprove at the last solve
};

PlanResult Planner::solve(const ompl::base::PlannerTerminationCondition& stop) {
  return Run(*this, stop).run();
}

void Planner::startFrom(const RoadmapSnapshot& snapshot, bool replay) {
  if (replay) {
    startFrom(std::make_shared<const RoadmapSnapshot>(snapshot));
    return;
  }
  PTO_DEMAND(impl_->roadmap.vertexCount() == 0);
  PTO_DEMAND(snapshot.hypothesis_count == 0 || snapshot.hypothesis_count == problem_->hypotheses().size());
  snapshot.restore(impl_->roadmap, impl_->clearances);
  impl_->inherited_tree_vertices = snapshot.tree_vertices;  // same indices
  continueSampling(snapshot.vertices.size());
}

void Planner::startFrom(std::shared_ptr<const RoadmapSnapshot> snapshot) {
  PTO_DEMAND(impl_->roadmap.vertexCount() == 0);
  PTO_DEMAND(fits(*snapshot));
  continueSampling(snapshot->vertices.size());
  impl_->replay = std::make_unique<Replay>(*impl_, std::move(snapshot), std::nullopt, false, true);
}

bool Planner::fits(const RoadmapSnapshot& snapshot) const {
  return (snapshot.hypothesis_count == 0 ||
          snapshot.hypothesis_count == problem_->hypotheses().size()) &&
         snapshot.dimension == impl_->space.dimension() &&
         snapshot.symmetric == impl_->space.symmetric();
}

void Planner::continueSampling(std::size_t warm_vertices) {
  // A snapshot of a lazy job may hold unchecked edges; an eager job checks them first (a
  // replayed snapshot's, as they are added: addSnapshotEdge).
  if (impl_->options.edge_evaluation == EdgeEvaluation::kEager) impl_->checkAllEdges();
  warm_vertices_ = warm_vertices;
  // Vertices restored or rebased at once are inherited, not the run's own (ownConfigurations).
  impl_->from_snapshot.assign(static_cast<std::size_t>(impl_->roadmap.vertexCount()), 1);
  // A different sample stream from the one that built the snapshot (same seed, same samples).
  impl_->sampler.rng().seed(impl_->options.seed + 0x9e3779b97f4a7c15ULL * (warm_vertices_ + 1));
}

Planner::Replay::Replay(Impl& m, std::shared_ptr<const RoadmapSnapshot> snapshot,
                        std::optional<ChangeRegion> region, bool everything, bool ordered)
    : m_(m),
      s_(std::move(snapshot)),
      size_(s_->vertices.size()),
      region_(std::move(region)),
      everything_(everything) {
  order_ = replayOrder(ordered);
  position_.assign(size_, 0);
  for (std::size_t p = 0; p < size_; ++p) {
    position_[static_cast<std::size_t>(order_[p])] = static_cast<int>(p);
  }
  // Counting sort of the edges by the end replayed later.
  const auto holder = [this](const RoadmapSnapshot::Edge& edge) {
    return later(static_cast<std::size_t>(edge.from), static_cast<std::size_t>(edge.to));
  };
  edge_start_.assign(size_ + 1, 0);
  for (const RoadmapSnapshot::Edge& edge : s_->edges) ++edge_start_[holder(edge) + 1];
  for (std::size_t i = 0; i < size_; ++i) edge_start_[i + 1] += edge_start_[i];
  edges_.resize(s_->edges.size());
  std::vector<int> fill(edge_start_.begin(), edge_start_.end() - 1);
  for (std::size_t e = 0; e < s_->edges.size(); ++e) {
    edges_[static_cast<std::size_t>(fill[holder(s_->edges[e])]++)] = static_cast<int>(e);
  }
  ids_.assign(size_, -1);
  if (region_) {
    distance_.assign(size_, 0.0);
    changed_.assign(size_, 0);
  }
}

double Planner::Replay::pairRadius(std::size_t i, std::size_t j) const {
  return m_.radius(std::max(i, j) + 1);
}

/// The snapshot's tree vertices (valid indices) first when `ordered`, then the others.
std::vector<int> Planner::Replay::replayOrder(bool ordered) {
  std::vector<int> order;
  order.reserve(size_);
  std::vector<char> first(size_, 0);
  const bool k_nearest_rebase = region_ && m_.options.connection != ConnectionRule::kRadius;
  if (ordered && !k_nearest_rebase) {
    for (const int v : s_->tree_vertices) {
      const auto u = static_cast<std::size_t>(v);
      if (v < 0 || u >= size_ || first[u]) continue;
      first[u] = 1;
      order.push_back(v);
    }
  }
  tree_count_ = order.size();
  for (std::size_t v = 0; v < size_; ++v) {
    if (!first[v]) order.push_back(static_cast<int>(v));
  }
  return order;
}

void Planner::Replay::next(ConfigurationSpace::State* scratch, PlannerStats& stats) {
  const auto start = Clock::now();
  const auto i = static_cast<std::size_t>(order_[next_++]);
  m_.space.fromConfiguration(s_->vertices[i].configuration, scratch);
  Annotations a = annotate(i, scratch, stats);
  // Rebased: the pairs a cold build of the snapshot's vertices gives (found before the vertex
  // is in the roadmap, as Impl::insert finds them).
  const std::vector<int> pairs = region_ ? snapshotNeighbours(scratch, i) : std::vector<int>{};
  const int id = m_.insert(scratch, std::move(a.valid), std::move(a.goal), std::move(a.partition),
                           std::move(a.clearance), stats, [this](int u, int v) {
                             if (snapshotIndex(u) < 0) m_.connect(u, v);  // the run's own
                           });
  ids_[i] = id;
  index_.resize(static_cast<std::size_t>(id) + 1, -1);
  index_[static_cast<std::size_t>(id)] = static_cast<int>(i);
  m_.from_snapshot.resize(static_cast<std::size_t>(id) + 1, 0);
  m_.from_snapshot[static_cast<std::size_t>(id)] = 1;  // inherited (ownConfigurations)
  if (region_) {
    connectRebased(i, pairs);
    ++stats_.vertices;
    stats_.seconds += seconds(start);
  } else {
    addSnapshotEdges(i);
  }
  tree_end_ = tree_count_ > 0 && next_ == tree_count_;
  if (tree_end_) {
    std::vector<int>& inherited = m_.inherited_tree_vertices;
    for (std::size_t p = 0; p < tree_count_; ++p) {
      inherited.push_back(ids_[static_cast<std::size_t>(order_[p])]);
    }
    std::sort(inherited.begin(), inherited.end());
  }
  if (done()) {
    s_.reset();
    edges_ = {};
    edge_start_ = {};
  }
}

/// The snapshot vertex's annotations; rebased, each computed again where the change can reach.
Planner::Replay::Annotations Planner::Replay::annotate(std::size_t i,
                                                       ConfigurationSpace::State* state,
                                                       PlannerStats& stats) {
  const RoadmapSnapshot::Vertex& v = s_->vertices[i];
  Annotations a{v.valid, v.goal, {}, v.clearance};
  const auto snapshot_partition = [&] {
    if (v.partition >= 0) a.partition = s_->partitions[static_cast<std::size_t>(v.partition)];
  };
  if (!region_) {
    snapshot_partition();
    return a;
  }
  double x, y, yaw;
  m_.space.pose2(state, x, y, yaw);
  if (everything_ || region_->mayEnterView(x, y, yaw)) {
    ++stats_.partitions_recomputed;
    a.partition = m_.partitionAt(state, stats);
  } else {
    snapshot_partition();
  }
  const double d = everything_ ? 0.0 : region_->distance(x, y);
  bool changed = everything_;
  if (everything_ || d <= m_.collision->reach(m_.space, 0.0)) {
    ++stats_.vertices_rechecked;
    a.valid = m_.validAt(state, stats);
    {
      ScopedTimer t(stats.time_collision);
      a.clearance = m_.collision->stateClearance(m_.space, state);
    }
    const CollisionClearance& c = v.clearance;
    changed = changed || !(a.valid == v.valid) || a.clearance.static_distance != c.static_distance ||
              a.clearance.solids != c.solids || a.clearance.parts != c.parts;
  }
  distance_[i] = d;
  changed_[i] = changed ? 1 : 0;
  a.goal = m_.goalAt(state, a.valid);  // goals are the problem's: always computed
  return a;
}

/// The snapshot vertices replayed before snapshot vertex i that the connection rule of a build
/// of the snapshot's vertices alone pairs with it (under the radius rule, j within r(max(i, j)
/// + 1); under the k-nearest rule, replayed in the snapshot's order, i's k(i + 1) nearest of the
/// vertices before it), by roadmap index.
std::vector<int> Planner::Replay::snapshotNeighbours(const ConfigurationSpace::State* state,
                                                     std::size_t i) const {
  std::vector<int> out;
  const Roadmap& roadmap = m_.roadmap;
  if (m_.options.connection == ConnectionRule::kRadius) {
    // r(n) falls for n >= 3 (log n / n does), so r(i + 1), or r(3) below it, bounds every pair's.
    const double query = std::max(m_.radius(i + 1), i + 1 < 3 ? m_.radius(3) : 0.0);
    for (const int u : roadmap.near(state, query)) {
      const int j = snapshotIndex(u);
      if (j < 0) continue;
      const double limit = pairRadius(i, static_cast<std::size_t>(j));
      if (limit < query && m_.space.proxyDistance(state, roadmap.vertex(u).state) > limit) continue;
      out.push_back(u);
    }
    return out;
  }
  // The k nearest of the snapshot's are among the k + (own vertices) nearest of all.
  const std::size_t k = m_.k(i + 1);
  const std::size_t own = static_cast<std::size_t>(roadmap.vertexCount()) - i;
  std::vector<std::pair<double, int>> best;
  for (const int u : roadmap.nearest(state, k + own)) {
    if (snapshotIndex(u) >= 0) best.emplace_back(m_.space.proxyDistance(state, roadmap.vertex(u).state), u);
  }
  if (best.size() > k) {
    std::nth_element(best.begin(), best.begin() + static_cast<std::ptrdiff_t>(k), best.end());
    best.resize(k);
  }
  for (const auto& b : best) out.push_back(b.second);
  std::sort(out.begin(), out.end());
  return out;
}

/// Snapshot vertex i's snapshot edges to the ones before it, as they are (no checks).
void Planner::Replay::addSnapshotEdges(std::size_t i) {
  for (const int e : edgesOf(i)) {
    const RoadmapSnapshot::Edge& edge = s_->edges[static_cast<std::size_t>(e)];
    m_.addSnapshotEdge(ids_[static_cast<std::size_t>(edge.from)],
                       ids_[static_cast<std::size_t>(edge.to)], edge,
                       s_->masks[static_cast<std::size_t>(edge.mask)]);
  }
}

/// Rebased: each pair (u, snapshot vertex i) checked again when an end changed or a changed
/// solid is within the checker's reach of the motion (within the pair's radius in the snapshot
/// build, from the earlier of the two in the snapshot's order, as that build connects them);
/// otherwise the snapshot's edges (none where it has none: the same inputs gave none).
void Planner::Replay::connectRebased(std::size_t i, const std::vector<int>& pairs) {
  const bool radius_rule = m_.options.connection == ConnectionRule::kRadius;
  for (const int u : pairs) {
    const auto j = static_cast<std::size_t>(index_[static_cast<std::size_t>(u)]);
    ++stats_.motions;
    if (affected(j, i)) {
      ++stats_.motions_rechecked;
      m_.connect(ids_[std::min(i, j)], ids_[std::max(i, j)],
                 radius_rule ? pairRadius(i, j) : std::numeric_limits<double>::infinity());
      continue;
    }
    reuse(std::min(i, j), std::max(i, j));
    if (!m_.space.symmetric()) reuse(std::max(i, j), std::min(i, j));
  }
}

bool Planner::Replay::affected(std::size_t j, std::size_t i) const {
  if (changed_[j] != 0 || changed_[i] != 0) return true;
  const auto* su = m_.roadmap.vertex(ids_[j]).state;
  const auto* sv = m_.roadmap.vertex(ids_[i]).state;
  double sweep = m_.space.sweepBound(su, sv);
  if (!m_.space.symmetric()) sweep = std::max(sweep, m_.space.sweepBound(sv, su));
  // Every robot point along the motion is within `sweep` of where it is at an end, so the
  // robot stays (d_u + d_v - sweep) / 2 from the change (d: from the reference points).
  return distance_[j] + distance_[i] <= sweep + 2.0 * m_.collision->reach(m_.space, sweep);
}

/// The snapshot's edge from -> to (snapshot indices), if it has one.
void Planner::Replay::reuse(std::size_t from, std::size_t to) {
  for (const int e : edgesOf(later(from, to))) {
    const RoadmapSnapshot::Edge& edge = s_->edges[static_cast<std::size_t>(e)];
    if (edge.from != static_cast<int>(from) || edge.to != static_cast<int>(to)) continue;
    // An unchecked (lazy) edge's mask is its ends' and inner probes' masks, unchanged here
    // (neither end changed, no change within reach of the motion).
    m_.addSnapshotEdge(ids_[from], ids_[to], edge, s_->masks[static_cast<std::size_t>(edge.mask)]);
    return;
  }
}

RebaseStats Planner::rebaseFrom(const RoadmapSnapshot& snapshot, const std::vector<Solid>& changed,
                                bool everything, bool replay) {
  return rebaseFrom(std::make_shared<const RoadmapSnapshot>(snapshot), changed, everything, replay);
}

RebaseStats Planner::rebaseFrom(std::shared_ptr<const RoadmapSnapshot> snapshot,
                                const std::vector<Solid>& changed, bool everything, bool replay) {
  PTO_DEMAND(impl_->roadmap.vertexCount() == 0);
  PTO_DEMAND(fits(*snapshot));
  ChangeRegion region(changed, problem_->scene().robot, impl_->space.footprintRadius());
  // Answers made with another error allowance are not reused.
  everything = everything || snapshot->collision_precision != impl_->collision->precision();
  const std::size_t vertices = snapshot->vertices.size();
  impl_->replay =
      std::make_unique<Replay>(*impl_, std::move(snapshot), std::move(region), everything, replay);
  continueSampling(vertices);
  if (!replay) finishReplay();
  return rebaseStats();
}

RebaseStats Planner::rebaseStats() const {
  return impl_->replay ? impl_->replay->stats() : RebaseStats{};
}

bool Planner::replayPending() const { return impl_->replaying(); }

void Planner::finishReplay(const ompl::base::PlannerTerminationCondition& stop) {
  if (!impl_->replaying()) return;
  ConfigurationSpace::State* scratch = impl_->space.allocState();
  PlannerStats stats;  // the insertion's counters (not reported)
  while (impl_->replaying() && !stop()) impl_->replay->next(scratch, stats);
  impl_->space.freeState(scratch);
}

void Planner::insertAfterReplay(std::vector<Configuration> configurations) {
  impl_->insert_after_replay = std::move(configurations);
  impl_->inserted = 0;
}

bool Planner::inheritedAll() const { return !impl_->replaying() && !impl_->inserting(); }

std::vector<Configuration> Planner::ownConfigurations() const {
  const Impl& m = *impl_;
  std::vector<Configuration> own;
  for (int v = 0; v < m.roadmap.vertexCount(); ++v) {
    const auto i = static_cast<std::size_t>(v);
    if (i < m.from_snapshot.size() && m.from_snapshot[i] != 0) continue;
    own.push_back(m.space.toConfiguration(m.roadmap.vertex(v).state));
  }
  return own;
}

std::shared_ptr<const RoadmapSnapshot> Planner::roadmapSnapshot() const {
  RoadmapSnapshot snapshot = RoadmapSnapshot::of(impl_->roadmap, impl_->clearances);
  snapshot.collision_precision = impl_->collision->precision();
  snapshot.tree_vertices = impl_->treeVertices();
  return std::make_shared<const RoadmapSnapshot>(std::move(snapshot));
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
    case PlanStatus::kInvalidGoal:
      return "invalid_goal";
  }
  return "unknown";
}

}  // namespace pto::core
