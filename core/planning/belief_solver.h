#pragma once

#include <functional>
#include <unordered_map>
#include <vector>

#include "pto/core/world/hypothesis_set.h"
#include "pto/core/world/hypothesis_space.h"
#include "pto/core/planning/roadmap.h"

namespace pto::core {

/// A value of the dynamic programme, ordered lexicographically: first the probability mass that
/// is left unsolved (conditional on the belief), then the expected cost. A complete policy has
/// unsolved == 0, and then cost is its exact expected cost-to-go.
/// Ties in cost (within kCostTolerance) go to the policy with fewer expected observations, so
/// that a free observation that changes nothing is not taken.
struct Value {
  double unsolved = 1.0;
  double cost = 0.0;
  double observations = 0.0;  ///< expected number of observations taken

  static constexpr double kMassTolerance = 1e-12;
  static constexpr double kCostTolerance = 1e-9;
  bool operator<(const Value& o) const {
    if (unsolved < o.unsolved - kMassTolerance) return true;
    if (unsolved > o.unsolved + kMassTolerance) return false;
    if (cost < o.cost - kCostTolerance) return true;
    if (cost > o.cost + kCostTolerance) return false;
    return observations < o.observations;
  }
};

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
class BeliefSolver {
 public:
  /// What the optimal policy does at (vertex, belief). Values are exact at every belief's entry
  /// vertices and along the optimal motions from them; elsewhere they may be upper bounds.
  enum class Action : int { kGiveUp = -1, kGoal = -2, kObserve = -3 };

  /// How a belief splits at the vertices of one partition (shared by all such vertices).
  struct Split {
    std::vector<int> children;  ///< belief ids
    std::vector<int> classes;   ///< outcome class index in the vertex's partition, per child
  };
  struct Observation {
    int vertex = -1;
    int split = -1;  ///< index into the belief's `splits`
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

    /// Index of `vertex` in `reach`, or -1.
    [[nodiscard]] int local(int vertex) const {
      return vertex < static_cast<int>(local_index.size()) ? local_index[vertex] : -1;
    }
    std::vector<int> local_index;  ///< dense, by vertex id
  };

  BeliefSolver(const Roadmap& roadmap, const HypothesisSpace& hypotheses, double observation_cost);

  /// Rebuilds the belief graph from the roadmap's current state and solves it. Returns false,
  /// leaving no usable solution, when `interrupted` (polled now and then) returns true.
  bool solve(int start_vertex, std::function<bool()> interrupted = {});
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
  [[nodiscard]] std::size_t memoryBytes() const;
  [[nodiscard]] double observationCost() const { return observation_cost_; }

 private:
  int beliefId(const HypothesisSet& set);
  /// Fills mask_ok_: for every distinct edge mask of the roadmap, is it valid in all of `set`?
  void decideMasks(const HypothesisSet& set);
  void explore(int b);
  bool solveBelief(int b);

  const Roadmap& roadmap_;
  const HypothesisSpace& hypotheses_;
  double observation_cost_;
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
  struct QueueItem {
    Value value;
    int local;
  };
  std::vector<QueueItem> heap_;
  std::vector<Value> values_;  // per entry of the reach of the belief being solved
  std::vector<char> settled_;
  std::vector<char> entry_;
};

}  // namespace pto::core
