#include "pto/core/planning/roadmap.h"

#include <algorithm>

#include <ompl/datastructures/NearestNeighborsGNAT.h>

#include "pto/core/base/check.h"

namespace pto::core {

Roadmap::Roadmap(const ConfigurationSpace& space)
    : space_(space),
      linear_scan_(space.dimension() > kTreeMaxDimension),
      nn_(std::make_unique<ompl::NearestNeighborsGNAT<int>>()) {
  nn_->setDistanceFunction([this](const int& a, const int& b) {
    const auto* sa = a < 0 ? query_ : vertices_[a].state;
    const auto* sb = b < 0 ? query_ : vertices_[b].state;
    return space_.proxyDistance(sa, sb);
  });
}

Roadmap::~Roadmap() {
  for (auto& v : vertices_) space_.freeState(v.state);
}

int Roadmap::addVertex(ConfigurationSpace::State* state, HypothesisSet valid, HypothesisSet goal,
                       std::vector<OutcomeClass> partition) {
  const int id = vertexCount();
  Vertex v;
  v.state = state;
  v.valid = std::move(valid);
  v.goal = std::move(goal);
  if (!partition.empty()) {
    std::size_t key = partition.size();
    for (const auto& c : partition) key = key * 1000003U ^ c.hypotheses.hash();
    auto& candidates = partition_ids_[key];
    for (int p : candidates) {
      const auto& other = partitions_[p];
      bool same = other.size() == partition.size();
      for (std::size_t k = 0; same && k < other.size(); ++k) {
        same = other[k].hypotheses == partition[k].hypotheses && other[k].seen == partition[k].seen;
      }
      if (same) v.partition = p;
    }
    if (v.partition < 0) {
      v.partition = static_cast<int>(partitions_.size());
      candidates.push_back(v.partition);
      partitions_.push_back(std::move(partition));
    }
  }
  vertices_.push_back(std::move(v));
  out_.emplace_back();
  in_.emplace_back();
  if (!linear_scan_) nn_->add(id);
  return id;
}

int Roadmap::maskIndex(const HypothesisSet& mask) {
  if (hypothesis_count_ < 0) {
    hypothesis_count_ = mask.size();
    words_per_mask_ = static_cast<std::size_t>(mask.wordCount());
  }
  PTO_DEMAND(mask.size() == hypothesis_count_);
  // Edges share masks by content: a roadmap has few distinct masks (the door an edge passes,
  // the cars it touches), and the belief solver decides each mask once per belief.
  auto [it, inserted] = mask_ids_.try_emplace(mask, mask_count_);
  if (inserted) {
    ++mask_count_;
    mask_words_.insert(mask_words_.end(), mask.words(), mask.words() + words_per_mask_);
  }
  return it->second;
}

void Roadmap::addEdge(int from, int to, double cost, HypothesisSet mask, bool both_ways,
                      bool checked) {
  PTO_ASSERT(from != to);
  const int m = maskIndex(mask);
  out_[from].push_back(Edge{to, m, cost, false, checked});
  in_[to].push_back(InEdge{from, m, cost});
  ++edge_count_;
  if (!checked) ++unchecked_count_;
  if (both_ways) {
    out_[to].push_back(Edge{from, m, cost, true, checked});
    in_[from].push_back(InEdge{to, m, cost});
    ++edge_count_;
    if (!checked) ++unchecked_count_;
  }
}

void Roadmap::replaceInMask(int from, int to, int old, int m) {
  for (InEdge& in : in_[to]) {
    if (in.from == from && in.mask == old) {
      in.mask = m;
      return;
    }
  }
  PTO_DEMAND(false);  // every out-edge has its in-edge
}

bool Roadmap::setEdgeMask(int from, std::size_t k, const HypothesisSet& mask) {
  Edge& e = out_[from][k];
  PTO_DEMAND(!e.checked);
  const int old = e.mask;
  const int m = maskIndex(mask);
  const int to = e.to;
  e.mask = m;
  e.checked = true;
  --unchecked_count_;
  replaceInMask(from, to, old, m);
  if (space_.symmetric()) {
    // The other direction of the same motion, added with it (addEdge's both_ways).
    for (Edge& twin : out_[to]) {
      if (twin.to == from && !twin.checked && twin.mask == old && twin.reversed != e.reversed) {
        twin.mask = m;
        twin.checked = true;
        --unchecked_count_;
        replaceInMask(to, from, old, m);
        break;
      }
    }
  }
  return m != old;
}

std::vector<int> Roadmap::near(const ConfigurationSpace::State* state, double radius) const {
  std::vector<int> out;
  if (vertices_.empty()) return out;
  if (linear_scan_) {
    for (int v = 0; v < vertexCount(); ++v) {
      if (space_.proxyDistance(state, vertices_[v].state) <= radius) out.push_back(v);
    }
    return out;
  }
  query_ = state;
  nn_->nearestR(-1, radius, out);
  query_ = nullptr;
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<int> Roadmap::nearest(const ConfigurationSpace::State* state, std::size_t k) const {
  std::vector<int> out;
  if (vertices_.empty() || k == 0) return out;
  if (linear_scan_) {
    // The k smallest (distance, index) pairs: a max-heap of the best so far.
    std::vector<std::pair<double, int>> best;
    best.reserve(k + 1);
    for (int v = 0; v < vertexCount(); ++v) {
      const double d = space_.proxyDistance(state, vertices_[v].state);
      if (best.size() == k && !(d < best.front().first)) continue;
      best.emplace_back(d, v);
      std::push_heap(best.begin(), best.end());
      if (best.size() > k) {
        std::pop_heap(best.begin(), best.end());
        best.pop_back();
      }
    }
    for (const auto& [d, v] : best) out.push_back(v);
    std::sort(out.begin(), out.end());
    return out;
  }
  query_ = state;
  nn_->nearestK(-1, k, out);
  query_ = nullptr;
  std::sort(out.begin(), out.end());
  return out;
}

std::size_t Roadmap::memoryBytes() const {
  const std::size_t words = vertices_.empty() ? 1 : (vertices_[0].valid.size() + 63) / 64;
  const std::size_t set_bytes = sizeof(HypothesisSet) + 8 * words;
  std::size_t bytes = vertices_.size() * (sizeof(Vertex) + 2 * set_bytes + 64 /*state*/ +
                                          2 * sizeof(std::vector<Edge>) + 48 /*NN*/);
  bytes += edge_count_ * (sizeof(Edge) + sizeof(InEdge));
  bytes += mask_words_.size() * sizeof(std::uint64_t) + mask_ids_.size() * (set_bytes + 16);
  for (const auto& p : partitions_) bytes += p.size() * (sizeof(OutcomeClass) + set_bytes + 16);
  return bytes;
}

}  // namespace pto::core
