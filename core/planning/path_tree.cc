#include "pto/core/planning/path_tree.h"

namespace pto::core {

bool PathTree::complete() const {
  if (trajectories.empty()) return false;
  for (const auto& t : trajectories) {
    if (!t.solved) return false;
  }
  return true;
}

std::vector<std::string> PathTree::unsolvedHypotheses() const {
  std::vector<std::string> out;
  for (const auto& t : trajectories) {
    if (!t.solved) out.push_back(t.name);
  }
  return out;
}

int PathTree::observationCount() const {
  int n = 0;
  for (const auto& node : nodes) {
    if (node.kind == PathTreeNodeKind::kObservation) ++n;
  }
  return n;
}

}  // namespace pto::core
