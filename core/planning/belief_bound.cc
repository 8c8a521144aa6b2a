#include "pto/core/planning/belief_bound.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <unordered_map>

namespace pto::core {
namespace {

constexpr float kUnreachable = std::numeric_limits<float>::infinity();

/// The largest float not above d.
float roundedDown(double d) {
  float f = static_cast<float>(d);
  if (static_cast<double>(f) > d) f = std::nextafter(f, 0.0F);
  return f;
}

}  // namespace

BeliefBound::BeliefBound(const Roadmap& roadmap, const HypothesisSpace& hypotheses)
    : roadmap_(roadmap), hypotheses_(hypotheses) {}

void BeliefBound::group() {
  // Signature of a hypothesis: its membership in every distinct edge mask and goal mask.
  const int n = hypotheses_.size();
  const int masks = roadmap_.maskCount();
  std::unordered_map<HypothesisSet, int, HypothesisSetHash> goal_ids;
  std::vector<const HypothesisSet*> goals;
  for (int v = 0; v < roadmap_.vertexCount(); ++v) {
    const HypothesisSet& g = roadmap_.vertex(v).goal;
    if (g.empty()) continue;
    if (goal_ids.try_emplace(g, static_cast<int>(goals.size())).second) goals.push_back(&g);
  }
  const std::size_t bits = static_cast<std::size_t>(masks) + goals.size();
  const std::size_t words = std::max<std::size_t>(1, (bits + 63) / 64);
  std::vector<std::uint64_t> signature(static_cast<std::size_t>(n) * words, 0);
  auto mark = [&](int h, std::size_t bit) {
    signature[static_cast<std::size_t>(h) * words + bit / 64] |= std::uint64_t{1} << (bit % 64);
  };
  for (int m = 0; m < masks; ++m) {
    roadmap_.mask(m).forEach([&](int h) { mark(h, static_cast<std::size_t>(m)); });
  }
  for (std::size_t g = 0; g < goals.size(); ++g) {
    goals[g]->forEach([&](int h) { mark(h, static_cast<std::size_t>(masks) + g); });
  }
  std::unordered_map<std::string, int> ids;
  group_of_.assign(static_cast<std::size_t>(n), -1);
  representative_.clear();
  for (int h = 0; h < n; ++h) {
    const char* first = reinterpret_cast<const char*>(&signature[static_cast<std::size_t>(h) * words]);
    auto [it, inserted] =
        ids.try_emplace(std::string(first, words * sizeof(std::uint64_t)),
                        static_cast<int>(representative_.size()));
    if (inserted) representative_.push_back(h);
    group_of_[h] = it->second;
  }
}

void BeliefBound::search(int group_index, std::vector<std::pair<double, int>>& heap) {
  const int h = representative_[group_index];
  const std::size_t word = static_cast<std::size_t>(h) >> 6;
  const std::uint64_t bit = std::uint64_t{1} << (h & 63);
  float* dist = distance_.data() + static_cast<std::size_t>(group_index) * vertices_;
  std::vector<double> exact(static_cast<std::size_t>(vertices_), INFINITY);
  heap.clear();
  auto later = [](const std::pair<double, int>& a, const std::pair<double, int>& b) {
    return a.first > b.first;
  };
  for (int v = 0; v < vertices_; ++v) {
    if (roadmap_.vertex(v).goal.test(h)) {
      exact[v] = 0.0;
      heap.emplace_back(0.0, v);
    }
  }
  std::make_heap(heap.begin(), heap.end(), later);
  while (!heap.empty()) {
    std::pop_heap(heap.begin(), heap.end(), later);
    const auto [d, u] = heap.back();
    heap.pop_back();
    if (d > exact[u]) continue;
    for (const auto& e : roadmap_.inEdges(u)) {
      if ((roadmap_.maskWords(e.mask)[word] & bit) == 0) continue;
      const double nd = d + e.cost;
      if (nd < exact[e.from]) {
        exact[e.from] = nd;
        heap.emplace_back(nd, e.from);
        std::push_heap(heap.begin(), heap.end(), later);
      }
    }
  }
  for (int v = 0; v < vertices_; ++v) {
    dist[v] = std::isinf(exact[v]) ? kUnreachable : roundedDown(exact[v]);
  }
}

bool BeliefBound::compute(const std::function<bool()>& interrupted) {
  vertices_ = roadmap_.vertexCount();
  group();
  distance_.assign(representative_.size() * static_cast<std::size_t>(vertices_), kUnreachable);
  std::vector<std::pair<double, int>> heap;
  for (int g = 0; g < static_cast<int>(representative_.size()); ++g) {
    if (interrupted && interrupted()) return false;
    search(g, heap);
  }
  return true;
}

Value BeliefBound::at(const HypothesisSet& belief, double probability, int vertex) const {
  if (!(probability > 0.0) || vertex >= vertices_) return Value{0.0, 0.0, 0.0};
  const double min_mass = 2.0 * Value::kMassTolerance * probability;
  double unsolved = 0.0, cost = 0.0;
  const auto& priors = hypotheses_.priors();
  belief.forEach([&](int h) {
    const float d = distance_[static_cast<std::size_t>(group_of_[h]) * vertices_ + vertex];
    const double p = priors[h];
    if (std::isinf(d)) {
      unsolved += p;
    } else if (p > min_mass) {
      cost += p * static_cast<double>(d);
    }
  });
  // Rounding may lift the conditional mass just above 1, above "give up" itself.
  return Value{std::min(1.0, unsolved / probability), cost / probability, 0.0};
}

std::size_t BeliefBound::memoryBytes() const {
  return distance_.capacity() * sizeof(float) +
         (group_of_.capacity() + representative_.capacity()) * sizeof(int);
}

}  // namespace pto::core
