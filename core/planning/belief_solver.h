#pragma once

#include <functional>
#include <memory>
#include <unordered_map>
#include <utility>
#include <vector>

#include "pto/core/world/hypothesis_set.h"
#include "pto/core/world/hypothesis_space.h"
#include "pto/core/planning/belief_bound.h"
#include "pto/core/planning/belief_value.h"
#include "pto/core/planning/roadmap.h"

namespace pto::core {

/// The belief graph G_belief over a roadmap and its exact dynamic programme.
///
/// Beliefs are sets of hypotheses. Only beliefs reachable from the initial belief are created,
/// lazily, and hashed. For a belief b, the vertices reachable in b are those reached from b's
/// entry vertices (the start for the initial belief, the observation vertices that produce b
/// otherwise) by edges valid in every hypothesis of b. An observation at (v, b) splits b into
/// its intersections with v's outcome classes; each child is strictly smaller than b.
///
/// Values are solved from finest to coarsest belief: for each, a multi-source Dijkstra over the
/// reversed edges valid in b, seeded with 0 at goal vertices (a goal in every hypothesis of b),
/// with the observation values sum_c P(c | b) V(v, c) + observation cost, and with "give up"
/// (everything unsolved) everywhere. The result is the exact optimum over all path trees in the
/// belief graph.
///
/// Three strategies give the same values at the start (to 1e-9; tested), chosen by Strategy:
/// - kExhaustive builds every reachable belief and solves all of them, from scratch at every
///   solve (the reference).
/// - kIncremental builds and solves the same graph, but keeps it between solves: the roadmap only
///   grows and its costs are non-negative, so new vertices and edges only lower values. A solve
///   extends each belief's reach from its new entries and the new edges out of its reach (coarse
///   to fine, creating the children of new observations), then, fine to coarse, continues each
///   belief's Dijkstra from what changed: the vertices new to its reach, the new edges within
///   it, the new observations and the observations whose child's entry value changed. Each
///   belief keeps its value at every reachable vertex and the part of its Dijkstra queue left
///   when its entries were settled, so each continuation is exact where it is read.
/// - kBounded is a best-first search over the belief graph (AO*): a belief that
///   no expanded belief's optimal policy enters yet is valued by a lower bound, the
///   fully observable cost-to-go (BeliefBound); beliefs are expanded only at the entry vertices
///   where the current optimal policy from the start enters them, and values are re-solved from
///   finer to coarser beliefs only where a child's value changed. It stops when the optimal
///   policy enters only expanded beliefs; then its value is exact, because every other choice
///   is valued at a lower bound that it already beats.
class BeliefSolver {
 public:
  /// kAuto (the default): kBounded above kAutoBoundedAbove hypotheses, kIncremental up to it,
  /// where the whole belief graph is small and the bound's searches cost more than they save
  /// (doors, 8 hypotheses: 2.5x the DP time at equal iterations). All give the same values.
  enum class Strategy { kAuto, kBounded, kExhaustive, kIncremental };
  static constexpr int kAutoBoundedAbove = 16;
  /// What the optimal policy does at (vertex, belief). Values are exact at every belief's entry
  /// vertices and along the optimal motions from them; elsewhere they may be upper bounds.
  enum class Action : int { kGiveUp = -1, kGoal = -2, kObserve = -3 };

  /// How a belief splits at the vertices of one partition (shared by all such vertices).
  struct Split {
    int partition = -1;         ///< the roadmap partition
    /// Belief ids; kBounded: -1 until the optimal policy enters the child (only then is it
    /// created, so a belief of 65,536 hypotheses does not hash thousands of children).
    std::vector<int> children;
    std::vector<int> classes;   ///< outcome class index in the vertex's partition, per child
  };
  struct Observation {
    int vertex = -1;
    int split = -1;  ///< index into the belief's `splits`
  };

  /// A (value, reach index) in a belief's Dijkstra queue.
  struct QueueItem {
    Value value;
    int local;
  };

  struct Belief {
    HypothesisSet hypotheses;
    int size = 0;               ///< hypotheses.count()
    double probability = 0.0;   ///< prior mass
    /// Vertices where the belief is entered (after explore: sorted, without repeats).
    std::vector<int> entries;
    std::vector<int> reach;     ///< vertices reachable in this belief
    std::vector<Split> splits;
    std::vector<Observation> observations;
    /// The optimal value at each of `entries` (the only values anything reads: coarser beliefs
    /// at their observation vertices, the planner at the start). Kept per entry, not per
    /// reachable vertex, because the belief graph of many hypotheses is mostly values.
    std::vector<Value> entry_value;
    /// Per entry of `reach`: the next vertex along the optimal motion, or an Action.
    std::vector<int> next;
    /// kIncremental: per entry of `reach` solved so far (the rest is new since the last solve),
    /// its value: exact at the entries and along the optimal motions from them, elsewhere the
    /// value of some policy, lowered further by `pending` when that matters.
    std::vector<Value> values;
    /// kIncremental: observations whose value was read by the last solve.
    std::size_t solved_observations = 0;
    bool changed = false;  ///< kIncremental: an entry value changed in this solve
    /// kIncremental: the Dijkstra queue left when the entries were settled (a binary heap; the
    /// next solve continues it).
    std::vector<QueueItem> pending;

    /// Index of `vertex` in `reach`, or -1.
    [[nodiscard]] int local(int vertex) const {
      return vertex < static_cast<int>(local_index.size()) ? local_index[vertex] : -1;
    }
    std::vector<int> local_index;  ///< dense, by vertex id
    std::vector<int> parents;      ///< beliefs that split into this one (kBounded; may repeat)
    bool dirty = false;            ///< kBounded: values to be solved again
  };

  BeliefSolver(const Roadmap& roadmap, const HypothesisSpace& hypotheses, double observation_cost,
               Strategy strategy = Strategy::kAuto);
  ~BeliefSolver();
  BeliefSolver(const BeliefSolver&) = delete;
  BeliefSolver& operator=(const BeliefSolver&) = delete;

  void setStrategy(Strategy strategy) { strategy_ = strategy; }
  /// A solve stops (returns false, keeping what it built so memoryBytes() shows it) once the
  /// belief graph holds more than `bytes`, measured every kMemoryCheckBeliefs beliefs built.
  /// 0: no limit.
  void setMemoryLimit(std::size_t bytes) { memory_limit_ = bytes; }
  static constexpr std::size_t kMemoryCheckBeliefs = 256;
  [[nodiscard]] Strategy strategy() const { return strategy_; }

  /// Solves the belief graph of the roadmap's current state: rebuilt from scratch (kBounded,
  /// kExhaustive), or continued from the last complete solve when its start was the same
  /// (kIncremental; the roadmap may only have grown since: vertices and edges added, none
  /// changed). Returns false, leaving no usable solution, when `interrupted` returns true (the
  /// next solve then starts afresh); it is polled at least every kInterruptPolls units of work
  /// (a belief explored or solved, 1024 heap pops, one bound search), so a stop is seen within
  /// milliseconds.
  bool solve(int start_vertex, std::function<bool()> interrupted = {});
  /// Tells the solver that edge masks of the roadmap shrank (lazy edge evaluation replaced an
  /// optimistic mask by a checked one): the next solve starts afresh, as kIncremental's kept
  /// graph assumes that the roadmap only grew.
  void invalidate() { kept_ = false; }
  /// True after a solve() that ran to the end.
  [[nodiscard]] bool solved() const { return solved_; }

  [[nodiscard]] const std::vector<Belief>& beliefs() const { return beliefs_; }
  [[nodiscard]] const Belief& belief(int id) const { return beliefs_[id]; }
  /// The initial belief's id (0) after solve().
  [[nodiscard]] static constexpr int initialBelief() { return 0; }
  /// The optimal value at one of the belief's entry vertices; "give up" (everything unsolved)
  /// at any other vertex.
  [[nodiscard]] Value value(int belief, int vertex) const;
  [[nodiscard]] std::size_t observationEdgeCount() const { return observation_edges_; }
  /// Beliefs whose reachable vertices were built (all of beliefs() for kExhaustive).
  [[nodiscard]] std::size_t expandedCount() const { return expanded_; }
  /// Approximate bytes held now (after a kBounded solve, beliefs off the optimal policy hold no
  /// per-vertex data any more).
  [[nodiscard]] std::size_t memoryBytes() const;
  /// memoryBytes() at the end of the last complete solve, before anything was released: the
  /// solve's peak.
  [[nodiscard]] std::size_t solveBytes() const { return solve_bytes_; }
  [[nodiscard]] double observationCost() const { return observation_cost_; }

 private:
  int beliefId(const HypothesisSet& set);
  void reset();
  bool solveExhaustive(int start_vertex);
  bool solveBounded(int start_vertex);
  bool solveIncremental(int start_vertex);
  /// kIncremental: lists in new_edges_ the roadmap edges added since the last call that leave a
  /// vertex that existed then.
  void collectNewEdges();
  /// kIncremental: extends the belief's reach from its new entries and the new edges, adding its
  /// new observations (creating their children and giving them their entries).
  void extend(int b);
  /// kIncremental: continues the belief's Dijkstra from what changed since the last solve.
  bool resolve(int b);
  /// resolve's steps (kIncremental): lower a value of `belief` and queue it; lower it by a move
  /// to `to`; seed the values of the vertices new to the reach, of the new edges between old
  /// ones and of the observations; then the Dijkstra until the entries are settled (false when
  /// stopped).
  void offer(Belief& belief, std::size_t i, const Value& v, int next);
  void offerMove(Belief& belief, std::size_t i, int to, double cost);
  void lowerNewReach(Belief& belief, std::size_t old_n);
  void lowerAlongNewEdges(Belief& belief, std::size_t old_n);
  void lowerAtObservations(int b);
  bool settleEntries(Belief& belief);
  /// Adds `vertex` to the belief's reach (and reach_, frontier_) unless it is there.
  void visit(Belief& belief, int vertex);
  /// Extends the reach from frontier_ over the edges valid in the belief (decideMasks first).
  void closeReach(Belief& belief);
  /// Adds the observations at the vertices of reach_ (new to the belief's reach).
  void observeNewReach(int b);
  /// The value of observing at `obs`: the observation cost plus the children's values there.
  Value observationValue(int b, const Observation& obs);
  /// kBounded: adds `vertex` to the belief's entries and extends its reach and observations.
  void addEntry(int b, int vertex);
  /// kBounded: solves the dirty beliefs from finest to coarsest, marking parents dirty where an
  /// entry value changed.
  bool resolveDirty();
  /// kBounded: follows the optimal policy from the start and collects (belief, vertex) pairs
  /// where it enters a belief at a vertex not yet among its entries. False when there is none.
  bool collectTips(int start_vertex);
  [[nodiscard]] bool stopRequested() const { return interrupted_ && interrupted_(); }
  /// Polled after each belief built: true when over the memory limit.
  [[nodiscard]] bool overMemory();
  /// Fills mask_ok_: for every distinct edge mask of the roadmap, is it valid in all of `set`?
  void decideMasks(const HypothesisSet& set);
  void explore(int b);
  /// Adds the observations at the vertices in reach_ (new to the belief of `set`) to
  /// observations_ and `splits` (kExhaustive: creating the children and their entries).
  void addObservations(const HypothesisSet& set, std::vector<Split>& splits);
  /// The value of child `k` of split `split` of belief `b` at `vertex` as the observation reads
  /// it, with the child's prior mass: the child's entry value, or (kBounded, not entered there
  /// yet, perhaps not created yet) its lower bound.
  struct ChildValue {
    Value value;
    double probability = 0.0;
  };
  ChildValue childValue(int b, int split, int k, int vertex);
  /// kBounded: where the optimal policy enters a belief at a vertex that is not an entry yet
  /// (parent -1: the initial belief at the start).
  struct Tip {
    int parent = -1;
    int split = -1;
    int child = -1;
    int vertex = -1;
  };
  /// Creates the tip's child belief if needed and links it into its parent's split.
  int materialize(const Tip& tip);
  void markDirty(int b);
  /// kBounded: frees the per-vertex data of beliefs the optimal policy does not enter.
  void releaseOffPolicy(int start_vertex);
  bool solveBelief(int b);

  const Roadmap& roadmap_;
  const HypothesisSpace& hypotheses_;
  double observation_cost_;
  Strategy strategy_;
  bool bounded_ = false;  // the strategy of the current solve
  bool incremental_ = false;
  // kIncremental: the belief graph holds the last complete solve from this start.
  bool kept_ = false;
  int kept_start_ = -1;
  std::vector<std::size_t> out_seen_;  // by vertex: out-edges seen by the last solve
  int seen_vertices_ = 0;
  struct NewEdge {  // copied out of the roadmap: every belief reads the list in order
    int from, to, mask;
    double cost;
  };
  std::vector<NewEdge> new_edges_;
  std::unique_ptr<BeliefBound> bound_;  // kBounded
  std::size_t expanded_ = 0;
  std::size_t solve_bytes_ = 0;
  std::size_t memory_limit_ = 0;
  std::size_t built_since_check_ = 0;
  std::vector<Tip> tips_;
  std::vector<std::pair<int, int>> dirty_;  // min-heap of (size, belief)
  struct ChildKey {
    int b, split, k, vertex;
    bool operator==(const ChildKey& o) const {
      return b == o.b && split == o.split && k == o.k && vertex == o.vertex;
    }
  };
  struct ChildKeyHash {
    std::size_t operator()(const ChildKey& key) const {
      std::size_t h = static_cast<std::size_t>(key.b) * 0x9e3779b97f4a7c15ULL;
      h ^= static_cast<std::size_t>(key.split) + 0x7f4a7c15ULL + (h << 6) + (h >> 2);
      h ^= static_cast<std::size_t>(key.k) + 0x9e3779b9ULL + (h << 6) + (h >> 2);
      h ^= static_cast<std::size_t>(key.vertex) + 0x85ebca6bULL + (h << 6) + (h >> 2);
      return h;
    }
  };
  using ChildBounds = std::unordered_map<ChildKey, ChildValue, ChildKeyHash>;
  ChildBounds bound_cache_;  // child bounds by (belief, split, child, vertex)
  std::vector<char> on_policy_;  // by belief, after collectTips
  std::vector<Belief> beliefs_;
  std::unordered_map<HypothesisSet, int, HypothesisSetHash> ids_;
  std::size_t observation_edges_ = 0;
  std::function<bool()> interrupted_;
  bool solved_ = false;

  // Scratch reused from belief to belief (no allocation per belief beyond what it keeps).
  std::vector<char> mask_ok_;         // by roadmap mask index
  std::vector<int> frontier_;
  std::vector<int> reach_;
  std::vector<int> scratch_;
  std::vector<Observation> observations_;
  // Entries found for beliefs not explored yet: per belief a list threaded through entry_links_
  // (one flat array instead of a growing vector per belief).
  struct EntryLink {
    int vertex;
    int next;
  };
  std::vector<int> entry_head_;  // by belief id, -1: none
  std::vector<EntryLink> entry_links_;
  std::vector<int> split_of_partition_;  // by partition index, -1 when not seen in this belief
  std::vector<int> partitions_seen_;
  std::vector<QueueItem> heap_;
  std::vector<Value> values_;  // per entry of the reach of the belief being solved
  std::vector<char> settled_;
  std::vector<char> entry_;
};

}  // namespace pto::core
