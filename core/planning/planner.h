#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include <ompl/base/PlannerTerminationCondition.h>

#include "pto/core/planning/belief_solver.h"
#include "pto/core/planning/path_tree.h"
#include "pto/core/planning/problem.h"
#include "pto/core/planning/roadmap.h"
#include "pto/core/planning/roadmap_snapshot.h"
#include "pto/core/planning/stop_rule.h"

namespace pto::core {

/// Counters and timings of one planner run. Times are seconds of wall time.
struct PlannerStats {
  std::uint64_t iterations = 0;  ///< samples drawn
  std::uint64_t vertices = 0;
  std::uint64_t edges = 0;       ///< directed roadmap edges
  std::uint64_t unchecked_edges = 0;  ///< of those, not checked yet (edge_evaluation LAZY)
  std::uint64_t belief_nodes = 0;      ///< beliefs created (hashed) by the last solve
  std::uint64_t beliefs_expanded = 0;  ///< of those, beliefs whose reachable vertices were built
  std::uint64_t observation_edges = 0;
  std::uint64_t informative_vertices = 0;  ///< vertices where some observation is possible
  std::uint64_t observation_queries = 0;
  std::uint64_t renders = 0;  ///< images rendered by the rendered camera model
  std::uint64_t pose_checks = 0;
  std::uint64_t motion_checks = 0;
  std::uint64_t distance_queries = 0;
  std::uint64_t motions_skipped = 0;  ///< motion checks decided by end-state clearances alone
  std::uint64_t dp_runs = 0;
  std::uint64_t warm_vertices = 0;  ///< vertices the roadmap started with (Planner::startFrom)
  double connection_radius = 0.0;  ///< r(n) (radius rule) at the last connection
  std::uint64_t connection_k = 0;  ///< k(n) (k-nearest rule) at the last connection
  double elapsed = 0.0;
  double time_sampling = 0.0;      ///< drawing samples and nearest-neighbour queries
  double time_collision = 0.0;
  double time_observation = 0.0;
  double time_dp = 0.0;            ///< belief graph construction and dynamic programme
  double time_extraction = 0.0;    ///< path-tree extraction and shortcutting
  double first_complete = -1.0;    ///< elapsed time at the first complete tree, -1 if none
  double best_cost = 0.0;          ///< expected cost of the best tree so far (0 if none)
  double best_solved_probability = 0.0;
  std::size_t memory_bytes = 0;    ///< approximate memory of roadmap and belief graph
  std::size_t peak_memory_bytes = 0;  ///< the largest memory_bytes seen after a solve
};

/// What Planner::rebaseFrom did: how much of the earlier roadmap it checked again. With
/// `replay`, the counts grow as the replay adds the snapshot's vertices (Planner::rebaseStats).
struct RebaseStats {
  std::uint64_t vertices = 0;               ///< snapshot vertices rebased so far
  std::uint64_t vertices_rechecked = 0;     ///< state masks and clearances computed again
  std::uint64_t partitions_recomputed = 0;  ///< observation partitions computed again
  std::uint64_t motions = 0;                ///< neighbour pairs the connection rule gives
  std::uint64_t motions_rechecked = 0;      ///< of those, the pairs whose motions were checked again
  double seconds = 0.0;                     ///< wall time spent rebasing vertices
};

enum class PlanStatus {
  kComplete,      ///< the tree reaches a goal in every hypothesis
  kIncomplete,    ///< a tree exists but some hypotheses are unsolved (named in the result)
  kNoSolution,    ///< no hypothesis reaches a goal yet
  kInvalidStart,  ///< the start is in collision in some hypothesis
  kInvalidGoal,   ///< a goal region is in collision in every hypothesis it is a goal of
};


struct PlanResult {
  PlanStatus status = PlanStatus::kNoSolution;
  Termination termination = Termination::kTimeBudget;
  std::optional<PathTree> tree;  ///< the best tree (shortcut), if any
  double dp_cost = 0.0;          ///< the DP value of the start behind the best tree (unshortened)
  std::vector<std::string> unsolved;  ///< hypotheses without a goal in the best tree
  PlannerStats stats;
  std::string message;
};

/// PTO*: anytime, asymptotically optimal path-tree planning.
///
/// Each iteration draws a sample (goal / uniform / camera mix), keeps it if it is free in some
/// hypothesis, annotates it with its validity, goal and observation masks, and connects it to
/// the roadmap neighbours within r(n) = gamma (log n / n)^(1/d) (or its k(n) nearest) with edges
/// carrying their validity masks (edge_evaluation EAGER: each motion checked when its edge is
/// added; LAZY: an edge carries the hypotheses of its ends until the optimal policy of a solve
/// that would improve the best tree takes it, and is checked then, the graph solved again while
/// the policy takes an edge its check ruled out; see Run::solveAndReport). Every time the
/// roadmap has grown by a fraction, the belief
/// graph is solved exactly (BeliefSolver: rebuilt, or continued from the last solve) and the
/// optimal tree extracted; a tree
/// strictly better than the best so far (lower unsolved mass, then lower expected cost, after
/// shortcutting) is reported to the improvement callback.
///
/// Deterministic for a given seed and iteration cap. A Planner owns its collision and
/// observation state, so several planners run at once on one shared Problem. One solve() per
/// Planner.
class Planner {
 public:
  using ImprovementCallback = std::function<void(const PathTree&, const PlannerStats&)>;
  using ProgressCallback = std::function<void(const PlannerStats&)>;

  explicit Planner(std::shared_ptr<const Problem> problem);
  ~Planner();
  Planner(const Planner&) = delete;
  Planner& operator=(const Planner&) = delete;

  void onImprovement(ImprovementCallback cb) { on_improvement_ = std::move(cb); }
  /// Called after every dynamic-programme run.
  void onProgress(ProgressCallback cb) { on_progress_ = std::move(cb); }

  /// Lowers this run's time budget to `seconds` (> 0) when the scene's is unlimited or longer,
  /// e.g. to fit a caller's deadline known only when the run starts. Call before solve().
  void limitTimeBudget(double seconds) { time_limit_ = seconds; }

  /// Plans until the time budget, the iteration cap, a graph or memory limit, or `stop`.
  [[nodiscard]] PlanResult solve(const ompl::base::PlannerTerminationCondition& stop =
                                     ompl::base::plannerNonTerminatingCondition());

  /// The connection radius for n vertices under the scene's options (exposed for tests).
  [[nodiscard]] double connectionRadius(std::size_t n) const;
  [[nodiscard]] std::size_t connectionK(std::size_t n) const;

  /// Starts from `snapshot`'s roadmap (made on a problem of the same scene and roadmap options:
  /// see RoadmapSnapshot) instead of an empty one; the start and start views are added to it as
  /// new vertices, and sampling continues with the seed mixed with the snapshot's size (so it
  /// does not redraw the samples that built it). Call before solve(), at most once.
  /// With `replay`, the snapshot's vertices are not added at once but by solve(), before any new
  /// sample: first its tree vertices (RoadmapSnapshot::tree_vertices), then the rest, each part in
  /// the snapshot's order (each vertex with its snapshot edges to the ones replayed before it,
  /// unchecked, and checked connections to the run's own start, start views and samples), with the
  /// dynamic programme run on the way as the roadmap grows, as for samples, and right after the
  /// tree vertices: a run from the start or a node of the snapshot's best tree finds a complete
  /// tree after those, instead of after a first solve over all of it. While some possible
  /// hypothesis reaches no goal in the roadmap (no complete tree can exist yet), it is solved only
  /// when the hypotheses that do have grown. Replayed vertices are not samples (not iterations). A
  /// run that stops early (stop_at_first_complete, the time budget, a cancel) leaves the rest to
  /// finishReplay.
  void startFrom(const RoadmapSnapshot& snapshot, bool replay = false);
  /// startFrom(*snapshot, true) without copying it (the planner keeps it while it replays).
  void startFrom(std::shared_ptr<const RoadmapSnapshot> snapshot);
  /// Can this planner start from (or rebase) `snapshot`: its hypothesis count, dimension and
  /// symmetry are this problem's? (startFrom and rebaseFrom demand it.)
  [[nodiscard]] bool fits(const RoadmapSnapshot& snapshot) const;
  /// Starts from `snapshot`, the roadmap of an earlier version of this scene that differs from
  /// it only in the solids `changed` (obstacles, objects' state solids or probes; each moved
  /// one where it was and where it is): same robot, hypotheses, objects and states, and roadmap
  /// options. The snapshot's vertices are added in the snapshot's order (with `replay`, its
  /// tree vertices first, as startFrom replays them, except under the k-nearest rule), each
  /// connected to the snapshot vertices added before it as a cold build of them would be (the
  /// snapshot's connection rule and radius: r(j + 1) for vertices i < j); a vertex's state
  /// mask, clearance and observation partition, and a neighbour pair's motion, are computed
  /// again only where a changed solid can reach them
  /// (CollisionChecker::reach, ChangeRegion), the rest is the snapshot's. With `everything`,
  /// all of it is computed again: a cold build of the same vertices on this scene (the tests'
  /// oracle; the rebase equals it). A vertex the change blocks in every hypothesis stays, with
  /// no edges, so connection radii stay the snapshot's. Call before solve(), at most once,
  /// instead of startFrom.
  /// Without `replay`, every vertex is rebased now (the roadmap is then the snapshot's vertices,
  /// same indices). With `replay` (the server's path), nothing is done now: solve() replays the
  /// snapshot as for startFrom(snapshot, true) and rebases each vertex and its pairs when it
  /// reaches it, under the run's stop rule (a cancel or deadline ends it between two vertices);
  /// the run's own vertices are connected to them, checked. Returns what was rebased now.
  RebaseStats rebaseFrom(const RoadmapSnapshot& snapshot, const std::vector<Solid>& changed,
                         bool everything = false, bool replay = false);
  /// The same without copying `snapshot` (kept while it is replayed).
  RebaseStats rebaseFrom(std::shared_ptr<const RoadmapSnapshot> snapshot,
                         const std::vector<Solid>& changed, bool everything = false,
                         bool replay = false);
  /// What the rebase did so far (rebaseFrom; zero otherwise).
  [[nodiscard]] RebaseStats rebaseStats() const;
  /// After solve(): are snapshot vertices left that the run did not replay (it stopped first)?
  [[nodiscard]] bool replayPending() const;
  /// After solve(): adds (and rebases) the snapshot vertices the run did not replay, without
  /// solving, until `stop`; the roadmap then holds the whole snapshot and the run's own
  /// vertices, as a run that replayed it all would.
  void finishReplay(const ompl::base::PlannerTerminationCondition& stop =
                        ompl::base::plannerNonTerminatingCondition());
  /// After startFrom(snapshot, replay=true): configurations solve() inserts after the replay,
  /// before its first sample, each as a sample is (its masks, partition and clearance computed,
  /// its connections checked; dropped when out of bounds, of another dimension or free in no
  /// hypothesis), e.g. the vertices other jobs added to a cached roadmap after its snapshot
  /// (server RoadmapCache). They are not samples (not iterations); a run that stops early
  /// leaves the rest out. Call before solve().
  void insertAfterReplay(std::vector<Configuration> configurations);
  /// After solve(): did the run add every vertex it inherited (the snapshot's, and those of
  /// insertAfterReplay)? False when it stopped before.
  [[nodiscard]] bool inheritedAll() const;
  /// The configurations of the vertices the run added itself (its start, start views and
  /// samples; not a snapshot's or insertAfterReplay's), in roadmap order.
  [[nodiscard]] std::vector<Configuration> ownConfigurations() const;
  /// The roadmap as it is now (after solve(): everything it built), for later planners.
  [[nodiscard]] std::shared_ptr<const RoadmapSnapshot> roadmapSnapshot() const;

  /// The roadmap after solve() (tests compare solver strategies on it).
  [[nodiscard]] const Roadmap& roadmap() const;
  /// The belief solver's strategy (default kAuto: bounded above 16 hypotheses, incremental up
  /// to 16; kExhaustive is the reference, rebuilt from scratch at every solve, kBounded forces
  /// the bounded search; for tests and benchmarks). Call before solve().
  void setBeliefStrategy(BeliefSolver::Strategy strategy);

 private:
  struct Impl;
  class Run;
  class Replay;
  void continueSampling(std::size_t warm_vertices);
  std::shared_ptr<const Problem> problem_;
  std::unique_ptr<Impl> impl_;
  ImprovementCallback on_improvement_;
  ProgressCallback on_progress_;
  double time_limit_ = 0.0;  ///< 0: the scene's time budget stands
  std::uint64_t warm_vertices_ = 0;  ///< from startFrom
};

[[nodiscard]] const char* toString(PlanStatus status);

}  // namespace pto::core
