#pragma once

#include <cstddef>
#include <vector>

#include "pto/core/collision/collision_checker.h"
#include "pto/core/planning/roadmap.h"
#include "pto/core/world/configuration.h"
#include "pto/core/world/hypothesis_set.h"

namespace pto::core {

/// A planner's roadmap in a form a later planner on the same scene (same hypotheses, robot,
/// obstacles, cost weights, collision and observation options) can start from and extend
/// (Planner::startFrom): every vertex's configuration, validity and goal masks, observation
/// partition and collision clearances, and every edge with its validity mask. Everything in it
/// depends on the scene alone, not on a job's start, possible hypotheses or priors: the start and
/// the start views a job adds are ordinary vertices (valid where they are free), nothing marks
/// them. Immutable once made, so any number of planners share one (std::shared_ptr<const>).
/// The nearest-neighbour structure is rebuilt from the configurations when a planner starts from
/// a snapshot (it holds pointers into its own roadmap).
struct RoadmapSnapshot {
  struct Vertex {
    Configuration configuration;
    HypothesisSet valid;
    HypothesisSet goal;
    int partition = -1;  ///< index into partitions, -1 when uninformative
    CollisionClearance clearance;
  };
  struct Edge {
    int from = -1;
    int to = -1;
    double cost = 0.0;
    int mask = -1;  ///< index into masks
    /// False: `mask` is only the hypotheses in which both ends are free (a lazy planner's edge
    /// not checked yet; Roadmap::Edge::checked).
    bool checked = true;
  };
  int hypothesis_count = 0;
  int dimension = 0;
  bool symmetric = true;  ///< each edge stands for both directions
  double collision_precision = 0.0;  ///< CollisionChecker::precision() of the checker that built it
  std::vector<Vertex> vertices;
  std::vector<Edge> edges;
  std::vector<HypothesisSet> masks;
  std::vector<std::vector<OutcomeClass>> partitions;
  /// The vertices of the best tree of the run that made the snapshot (its optimal policy's
  /// roadmap vertices, before shortcutting) and of the trees its own start inherited (while
  /// together at most 256: Planner::roadmapSnapshot), by increasing index; empty when none.
  /// A replay adds them first (Planner::startFrom), so a run from a start on or near one of
  /// those trees (the same start, a node of the tree) finds a complete tree right after them.
  std::vector<int> tree_vertices;

  /// Approximate heap bytes (for the server's cache bound).
  [[nodiscard]] std::size_t bytes() const;

  /// The snapshot of `roadmap`, whose vertices have the clearances `clearances` (by vertex).
  [[nodiscard]] static RoadmapSnapshot of(const Roadmap& roadmap,
                                          const std::vector<CollisionClearance>& clearances);
  /// Adds every vertex and edge to `roadmap` (empty, on a space of the snapshot's dimension and
  /// symmetry) and the vertices' clearances to `clearances`, in the snapshot's order.
  void restore(Roadmap& roadmap, std::vector<CollisionClearance>& clearances) const;
};

}  // namespace pto::core
