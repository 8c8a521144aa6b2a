#include "pto/core/belief_solver.h"

#include <algorithm>
#include <numeric>
#include <queue>

#include "pto/core/check.h"

namespace pto::core {

BeliefSolver::BeliefSolver(const Roadmap& roadmap, const HypothesisSpace& hypotheses,
                           double observation_cost)
    : roadmap_(roadmap), hypotheses_(hypotheses), observation_cost_(observation_cost) {}

int BeliefSolver::beliefId(const HypothesisSet& set) {
  auto it = ids_.find(set);
  if (it != ids_.end()) return it->second;
  const int id = static_cast<int>(beliefs_.size());
  Belief b;
  b.hypotheses = set;
  b.probability = hypotheses_.probability(set);
  beliefs_.push_back(std::move(b));
  ids_.emplace(set, id);
  return id;
}

bool BeliefSolver::solve(int start_vertex, std::function<bool()> interrupted) {
  interrupted_ = std::move(interrupted);
  solved_ = false;
  beliefs_.clear();
  ids_.clear();
  observation_edges_ = 0;
  const int b0 = beliefId(hypotheses_.all());
  PTO_DEMAND(b0 == initialBelief());
  beliefs_[b0].entries.push_back(start_vertex);

  // Explore from coarsest to finest: every child is strictly smaller than its parent, so all
  // entries of a belief are known before it is explored.
  auto coarser = [this](int a, int b) {
    const int ca = beliefs_[a].hypotheses.count(), cb = beliefs_[b].hypotheses.count();
    return ca != cb ? ca < cb : a > b;  // max-heap on size, then lower id first
  };
  std::priority_queue<int, std::vector<int>, decltype(coarser)> pending(coarser);
  pending.push(b0);
  std::vector<int> order;
  while (!pending.empty()) {
    if (interrupted_ && interrupted_()) return false;
    const int b = pending.top();
    pending.pop();
    order.push_back(b);
    const std::size_t before = beliefs_.size();
    explore(b);
    for (std::size_t c = before; c < beliefs_.size(); ++c) pending.push(static_cast<int>(c));
  }
  // Solve from finest to coarsest.
  for (auto it = order.rbegin(); it != order.rend(); ++it) {
    if (!solveBelief(*it)) return false;
  }
  solved_ = true;
  return true;
}

void BeliefSolver::explore(int b) {
  // Copy what is needed: beliefId() may grow beliefs_ and move its elements.
  const HypothesisSet set = beliefs_[b].hypotheses;
  std::vector<int> reach;
  std::vector<int> local(static_cast<std::size_t>(roadmap_.vertexCount()), -1);
  std::vector<int> frontier;
  auto visit = [&](int v) {
    if (local[v] >= 0) return;
    local[v] = static_cast<int>(reach.size());
    reach.push_back(v);
    frontier.push_back(v);
  };
  for (int v : beliefs_[b].entries) visit(v);
  while (!frontier.empty()) {
    const int u = frontier.back();
    frontier.pop_back();
    for (const auto& e : roadmap_.outEdges(u)) {
      if (local[e.to] >= 0 || !roadmap_.validIn(e, set)) continue;
      visit(e.to);
    }
  }
  // Children per distinct partition, computed once per belief.
  struct Split {
    std::vector<int> children;
    std::vector<int> classes;
  };
  std::unordered_map<int, Split> splits;
  std::vector<Observation> observations;
  for (int v : reach) {
    const int p = roadmap_.vertex(v).partition;
    if (p < 0) continue;
    auto it = splits.find(p);
    if (it == splits.end()) {
      Split split;
      const auto& classes = roadmap_.partition(p);
      std::vector<HypothesisSet> parts;
      for (int k = 0; k < static_cast<int>(classes.size()); ++k) {
        HypothesisSet child = set & classes[k].hypotheses;
        if (child.empty()) continue;
        parts.push_back(std::move(child));
        split.classes.push_back(k);
      }
      if (parts.size() >= 2) {
        for (const auto& part : parts) split.children.push_back(beliefId(part));
      } else {
        split.classes.clear();
      }
      it = splits.emplace(p, std::move(split)).first;
    }
    const Split& split = it->second;
    if (split.children.empty()) continue;
    Observation obs;
    obs.vertex = v;
    obs.children = split.children;
    obs.classes = split.classes;
    for (int c : split.children) beliefs_[c].entries.push_back(v);
    observation_edges_ += split.children.size();
    observations.push_back(std::move(obs));
  }
  Belief& belief = beliefs_[b];
  belief.reach = std::move(reach);
  belief.local_index = std::move(local);
  belief.observations = std::move(observations);
}

bool BeliefSolver::solveBelief(int b) {
  Belief& belief = beliefs_[b];
  const HypothesisSet& set = belief.hypotheses;
  const std::size_t n = belief.reach.size();
  belief.value.assign(n, Value{1.0, 0.0});
  belief.next.assign(n, static_cast<int>(Action::kGiveUp));
  belief.next_edge_mask.assign(n, -1);

  using Item = std::pair<Value, int>;  // value, local index
  auto later = [](const Item& x, const Item& y) { return y.first < x.first; };
  std::priority_queue<Item, std::vector<Item>, decltype(later)> queue(later);

  auto seed = [&](int i, Value v, Action a) {
    if (v < belief.value[i]) {
      belief.value[i] = v;
      belief.next[i] = static_cast<int>(a);
      belief.next_edge_mask[i] = -1;
      queue.emplace(v, i);
    }
  };
  for (std::size_t i = 0; i < n; ++i) {
    if (set.isSubsetOf(roadmap_.vertex(belief.reach[i]).goal)) {
      seed(static_cast<int>(i), Value{0.0, 0.0, 0.0}, Action::kGoal);
    }
  }
  for (const auto& obs : belief.observations) {
    Value q{0.0, observation_cost_, 1.0};
    for (int c : obs.children) {
      const Belief& child = beliefs_[c];
      const double w = child.probability / belief.probability;
      const Value vc = value(c, obs.vertex);
      q.unsolved += w * vc.unsolved;
      q.cost += w * vc.cost;
      q.observations += w * vc.observations;
    }
    seed(belief.local(obs.vertex), q, Action::kObserve);
  }
  // Only the entries' values are ever read (by coarser beliefs and the extraction, which follows
  // successors from an entry through vertices settled before it), so the search stops once
  // every entry is settled.
  std::vector<char> settled(n, 0), entry(n, 0);
  std::size_t entries_left = 0;
  for (int v : belief.entries) {
    const int i = belief.local(v);
    if (!entry[i]) {
      entry[i] = 1;
      ++entries_left;
    }
  }
  std::size_t pops = 0;
  while (!queue.empty() && entries_left > 0) {
    const auto [val, i] = queue.top();
    queue.pop();
    if (settled[i]) continue;  // stale
    settled[i] = 1;
    if (entry[i]) --entries_left;
    if ((++pops & 4095U) == 0 && interrupted_ && interrupted_()) return false;
    const int w = belief.reach[i];
    for (const auto& e : roadmap_.inEdges(w)) {
      const int j = belief.local(e.from);
      if (j < 0) continue;
      if (settled[j] || !roadmap_.validIn(e, set)) continue;
      const Value cand{val.unsolved, val.cost + e.cost, val.observations};
      if (cand < belief.value[j]) {
        belief.value[j] = cand;
        belief.next[j] = w;
        belief.next_edge_mask[j] = e.mask;
        queue.emplace(cand, j);
      }
    }
  }
  return true;
}

Value BeliefSolver::value(int b, int vertex) const {
  const Belief& belief = beliefs_[b];
  const int i = belief.local(vertex);
  if (i < 0 || belief.value.empty()) return Value{1.0, 0.0};
  return belief.value[i];
}

std::size_t BeliefSolver::memoryBytes() const {
  std::size_t bytes = 0;
  for (const auto& b : beliefs_) {
    bytes += sizeof(Belief) + b.reach.size() * (sizeof(int) * 3 + sizeof(Value)) +
             b.local_index.size() * sizeof(int);
    bytes += b.observations.size() * (sizeof(Observation) + 32);
  }
  return bytes;
}

}  // namespace pto::core
