#include "pto/core/planning/shortcutter.h"

namespace pto::core {

Shortcutter::Shortcutter(const ConfigurationSpace& space, CollisionChecker& collision,
                         const HypothesisSpace& hypotheses, double resolution,
                         BlockedPairs blocked)
    : space_(space),
      collision_(collision),
      hypotheses_(hypotheses),
      resolution_(resolution),
      blocked_mode_(blocked) {}

bool Shortcutter::free(const Configuration& a, const Configuration& b,
                       const HypothesisSet& belief) {
  auto* sa = space_.allocState();
  auto* sb = space_.allocState();
  space_.fromConfiguration(a, sa);
  space_.fromConfiguration(b, sb);
  ConfigurationSpace::Motion motion(space_, sa, sb);
  const HypothesisSet mask =
      collision_.motionMask(space_, motion, space_.sweepBound(sa, sb), belief, resolution_);
  space_.freeState(sa);
  space_.freeState(sb);
  return belief.isSubsetOf(mask);
}

bool Shortcutter::freeOnce(const Configuration& a, const Configuration& b, std::size_t ia,
                           std::size_t ib, const HypothesisSet& belief) {
  const bool remember = blocked_mode_ == BlockedPairs::kRemembered;
  if (remember && blocked_.count({ia, ib}) > 0) return false;
  const bool ok = free(a, b, belief);
  if (remember && !ok) blocked_.insert({ia, ib});
  return ok;
}

int Shortcutter::shorten(PathTree& tree, int rounds, std::mt19937_64& rng) {
  int made = 0;
  auto* sa = space_.allocState();
  auto* sb = space_.allocState();
  auto dist = [&](const Configuration& a, const Configuration& b) {
    space_.fromConfiguration(a, sa);
    space_.fromConfiguration(b, sb);
    return space_.distance(sa, sb);
  };
  auto cost = [&](const std::vector<Configuration>& path, std::size_t i, std::size_t j) {
    double c = 0.0;
    for (std::size_t k = i + 1; k <= j; ++k) c += dist(path[k - 1], path[k]);
    return c;
  };
  for (auto& node : tree.nodes) {
    auto& path = node.path;
    if (path.size() < 3) continue;
    HypothesisSet belief(hypotheses_.size());
    for (int h : node.belief) belief.set(h);
    blocked_.clear();
    // Greedy pass: from each waypoint, jump to the farthest one the direct motion reaches.
    // `index` keeps each kept waypoint's index in the node's original path.
    std::vector<Configuration> out{path.front()};
    std::vector<std::size_t> index{0};
    std::size_t i = 0;
    while (i + 1 < path.size()) {
      std::size_t j = path.size() - 1;
      for (; j > i + 1; --j) {
        if (dist(path[i], path[j]) < cost(path, i, j) - 1e-9 &&
            freeOnce(path[i], path[j], i, j, belief)) {
          ++made;
          break;
        }
      }
      out.push_back(path[j]);
      index.push_back(j);
      i = j;
    }
    path = std::move(out);
    // Random pass over what is left.
    for (int r = 0; r < rounds && path.size() >= 3; ++r) {
      std::uniform_int_distribution<std::size_t> pick(0, path.size() - 1);
      std::size_t a = pick(rng), b = pick(rng);
      if (a > b) std::swap(a, b);
      if (b < a + 2) continue;
      if (dist(path[a], path[b]) < cost(path, a, b) - 1e-9 &&
          freeOnce(path[a], path[b], index[a], index[b], belief)) {
        const auto first = static_cast<std::ptrdiff_t>(a) + 1;
        const auto last = static_cast<std::ptrdiff_t>(b);
        path.erase(path.begin() + first, path.begin() + last);
        index.erase(index.begin() + first, index.begin() + last);
        ++made;
      }
    }
  }
  space_.freeState(sa);
  space_.freeState(sb);
  return made;
}

}  // namespace pto::core
