#include "pto/core/planning/roadmap_snapshot.h"

#include "pto/core/base/check.h"

namespace pto::core {

std::size_t RoadmapSnapshot::bytes() const {
  const std::size_t set_bytes =
      sizeof(HypothesisSet) + static_cast<std::size_t>((hypothesis_count + 63) / 64) * 8;
  std::size_t total = sizeof(*this) + edges.size() * sizeof(Edge) + masks.size() * set_bytes +
                      tree_vertices.size() * sizeof(int);
  for (const Vertex& v : vertices) {
    total += sizeof(Vertex) + v.configuration.size() * sizeof(double) + 2 * set_bytes +
             v.clearance.solids.size() * sizeof(float);
  }
  for (const auto& p : partitions) {
    for (const OutcomeClass& c : p) total += sizeof(OutcomeClass) + set_bytes + c.seen.size() * 8;
  }
  return total;
}

RoadmapSnapshot RoadmapSnapshot::of(const Roadmap& roadmap,
                                    const std::vector<CollisionClearance>& clearances) {
  PTO_DEMAND(clearances.size() == static_cast<std::size_t>(roadmap.vertexCount()));
  const ConfigurationSpace& space = roadmap.space();
  RoadmapSnapshot s;
  s.dimension = space.dimension();
  s.symmetric = space.symmetric();
  s.vertices.reserve(static_cast<std::size_t>(roadmap.vertexCount()));
  for (int v = 0; v < roadmap.vertexCount(); ++v) {
    const Roadmap::Vertex& rv = roadmap.vertex(v);
    s.hypothesis_count = rv.valid.size();
    s.vertices.push_back({space.toConfiguration(rv.state), rv.valid, rv.goal, rv.partition,
                          clearances[static_cast<std::size_t>(v)]});
  }
  for (int m = 0; m < roadmap.maskCount(); ++m) s.masks.push_back(roadmap.mask(m));
  for (int p = 0; p < roadmap.partitionCount(); ++p) s.partitions.push_back(roadmap.partition(p));
  s.edges.reserve(roadmap.edgeCount());
  for (int v = 0; v < roadmap.vertexCount(); ++v) {
    for (const Roadmap::Edge& e : roadmap.outEdges(v)) {
      // In a symmetric space the reverse direction is the same checked motion, added with it.
      if (!e.reversed) s.edges.push_back({v, e.to, e.cost, e.mask, e.checked});
    }
  }
  return s;
}

void RoadmapSnapshot::restore(Roadmap& roadmap, std::vector<CollisionClearance>& clearances) const {
  const ConfigurationSpace& space = roadmap.space();
  PTO_DEMAND(roadmap.vertexCount() == 0 && space.dimension() == dimension &&
             space.symmetric() == symmetric);
  for (const Vertex& v : vertices) {
    ConfigurationSpace::State* state = space.allocState();
    space.fromConfiguration(v.configuration, state);
    std::vector<OutcomeClass> partition;
    if (v.partition >= 0) partition = partitions[static_cast<std::size_t>(v.partition)];
    roadmap.addVertex(state, v.valid, v.goal, std::move(partition));
    clearances.push_back(v.clearance);
  }
  for (const Edge& e : edges) {
    roadmap.addEdge(e.from, e.to, e.cost, masks[static_cast<std::size_t>(e.mask)], symmetric,
                    e.checked);
  }
}

}  // namespace pto::core
