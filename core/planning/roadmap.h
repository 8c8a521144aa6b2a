#pragma once

#include <memory>
#include <unordered_map>
#include <vector>

#include <ompl/datastructures/NearestNeighbors.h>

#include "pto/core/robot/configuration_space.h"
#include "pto/core/world/hypothesis_set.h"
#include "pto/core/sensing/observation_model.h"

namespace pto::core {

/// The random graph G_random in configuration space, annotated with hypotheses: each vertex has
/// the set of hypotheses in which it is free and in which it lies in a goal region, and its
/// observation partition; each edge has the set of hypotheses in which its motion is free.
/// Edges are directed; in symmetric spaces both directions share one checked motion and mask.
class Roadmap {
 public:
  /// 24 bytes (and an InEdge 16): edges are most of a long run's memory (doors after 60 s:
  /// 5.7 million directed edges), so the mask is an index only.
  struct Edge {
    int to = -1;
    int mask = -1;          ///< index of the validity mask (maskWords)
    double cost = 0.0;
    bool reversed = false;  ///< the checked motion runs to -> from (symmetric spaces)
    /// False while the mask is only the hypotheses in which both ends are free (lazy edge
    /// evaluation, Planner): the motion itself is not checked yet.
    bool checked = true;
  };
  struct InEdge {
    int from = -1;
    int mask = -1;
    double cost = 0.0;
  };
  struct Vertex {
    ConfigurationSpace::State* state = nullptr;
    HypothesisSet valid;
    HypothesisSet goal;    ///< hypotheses for which this vertex lies in a goal region (and is free)
    int partition = -1;    ///< index into partitions() (shared by equal ones), -1 when uninformative
  };

  explicit Roadmap(const ConfigurationSpace& space);
  ~Roadmap();
  Roadmap(const Roadmap&) = delete;
  Roadmap& operator=(const Roadmap&) = delete;

  /// Takes ownership of `state`.
  int addVertex(ConfigurationSpace::State* state, HypothesisSet valid, HypothesisSet goal,
                std::vector<OutcomeClass> partition);
  /// Adds the edge from -> to (and to -> from when `both_ways`) with the given validity mask;
  /// `checked` false: the mask is an optimistic one, to be replaced by setEdgeMask.
  void addEdge(int from, int to, double cost, HypothesisSet mask, bool both_ways,
               bool checked = true);
  /// Replaces the mask of the unchecked edge outEdges(from)[k] by its checked `mask` (a subset
  /// of the old one), in its in-edge and, in a symmetric space, in the reverse direction too
  /// (the same motion), and marks it checked. Returns true when the mask shrank.
  bool setEdgeMask(int from, std::size_t k, const HypothesisSet& mask);
  /// Directed edges not checked yet.
  [[nodiscard]] std::size_t uncheckedEdgeCount() const { return unchecked_count_; }

  /// Vertices u with proxyDistance(u, state) <= radius, by increasing index.
  [[nodiscard]] std::vector<int> near(const ConfigurationSpace::State* state, double radius) const;
  /// The k vertices nearest to state by proxy distance, by increasing index.
  [[nodiscard]] std::vector<int> nearest(const ConfigurationSpace::State* state, std::size_t k) const;

  [[nodiscard]] int vertexCount() const { return static_cast<int>(vertices_.size()); }
  [[nodiscard]] std::size_t edgeCount() const { return edge_count_; }
  [[nodiscard]] const Vertex& vertex(int v) const { return vertices_[v]; }
  [[nodiscard]] const std::vector<Edge>& outEdges(int v) const { return out_[v]; }
  [[nodiscard]] const std::vector<InEdge>& inEdges(int v) const { return in_[v]; }
  [[nodiscard]] HypothesisSet mask(int m) const {
    return HypothesisSet::fromWords(hypothesis_count_, maskWords(m));
  }
  /// Number of distinct edge masks (edges with equal masks share one index).
  [[nodiscard]] int maskCount() const { return mask_count_; }
  [[nodiscard]] const std::uint64_t* maskWords(int m) const {
    return mask_words_.data() + static_cast<std::size_t>(m) * words_per_mask_;
  }
  /// Is the edge valid in every hypothesis of `belief`?
  template <typename E>
  [[nodiscard]] bool validIn(const E& e, const HypothesisSet& belief) const {
    if (words_per_mask_ == 1) return (belief.firstWord() & ~maskWords(e.mask)[0]) == 0;
    return belief.isSubsetOfWords(maskWords(e.mask));
  }
  [[nodiscard]] const std::vector<OutcomeClass>& partition(int p) const { return partitions_[p]; }
  [[nodiscard]] int partitionCount() const { return static_cast<int>(partitions_.size()); }
  [[nodiscard]] const ConfigurationSpace& space() const { return space_; }
  /// Approximate memory held by the graph, bytes.
  [[nodiscard]] std::size_t memoryBytes() const;

 private:
  const ConfigurationSpace& space_;
  std::vector<Vertex> vertices_;
  std::vector<std::vector<Edge>> out_;
  std::vector<std::vector<InEdge>> in_;
  std::vector<std::uint64_t> mask_words_;  // flat: words_per_mask_ words per mask
  int hypothesis_count_ = -1;
  std::size_t words_per_mask_ = 0;
  int mask_count_ = 0;
  std::unordered_map<HypothesisSet, int, HypothesisSetHash> mask_ids_;  // mask -> index
  std::vector<std::vector<OutcomeClass>> partitions_;
  /// Distinct partitions by content: many vertices see the same thing.
  std::unordered_map<std::size_t, std::vector<int>> partition_ids_;
  /// The index of `mask` among the distinct masks (added when new).
  int maskIndex(const HypothesisSet& mask);
  /// Sets the mask of the in-edge from -> to that has mask `old` to `m`.
  void replaceInMask(int from, int to, int old, int m);

  std::size_t edge_count_ = 0;
  std::size_t unchecked_count_ = 0;
  /// Spaces of more dimensions than this (the arm's 10) find neighbours by a linear scan: GNAT
  /// prunes little there and computed more distances than a scan (docs/benchmarks.md).
  static constexpr int kTreeMaxDimension = 3;
  bool linear_scan_ = false;
  std::unique_ptr<ompl::NearestNeighbors<int>> nn_;  ///< unused with linear_scan_
  // Query scratch: the NN structure compares vertex ids; id -1 stands for the query state.
  mutable const ConfigurationSpace::State* query_ = nullptr;
};

}  // namespace pto::core
