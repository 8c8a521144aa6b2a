#include "pto/core/planning/belief_solver.h"

#include <algorithm>
#include <numeric>
#include <unordered_set>
#include <utility>

#include "pto/core/base/check.h"

namespace pto::core {

namespace {

/// Units of work between two polls of the stop condition.
constexpr std::size_t kPopsPerPoll = 1024;
/// kIncremental: heap pops between two checks whether every entry is settled.
constexpr std::size_t kEntryChecks = 32;

/// The order of the solver's binary min-heaps on value.
bool later(const BeliefSolver::QueueItem& x, const BeliefSolver::QueueItem& y) {
  return y.value < x.value;
}

/// Drops the queued items whose vertex no longer holds their value, once they dominate the
/// queue (more than twice the belief's vertices), and rebuilds the heap.
void dropStaleItems(std::vector<BeliefSolver::QueueItem>& heap, const std::vector<Value>& values) {
  if (heap.size() <= 2 * values.size() + 64) return;
  heap.erase(std::remove_if(heap.begin(), heap.end(),
                            [&](const BeliefSolver::QueueItem& q) {
                              return !values[q.local].identical(q.value);
                            }),
             heap.end());
  std::make_heap(heap.begin(), heap.end(), later);
}

/// Records the belief's entry values; true when one changed (or the entries did).
bool noteEntryValues(BeliefSolver::Belief& belief) {
  bool changed = belief.entry_value.size() != belief.entries.size();
  belief.entry_value.resize(belief.entries.size());
  for (std::size_t k = 0; k < belief.entries.size(); ++k) {
    const Value& v = belief.values[belief.local(belief.entries[k])];
    Value& old = belief.entry_value[k];
    if (!v.identical(old)) {
      changed = true;
      old = v;
    }
  }
  return changed;
}

}  // namespace

BeliefSolver::BeliefSolver(const Roadmap& roadmap, const HypothesisSpace& hypotheses,
                           double observation_cost, Strategy strategy)
    : roadmap_(roadmap),
      hypotheses_(hypotheses),
      observation_cost_(observation_cost),
      strategy_(strategy) {}

BeliefSolver::~BeliefSolver() = default;

int BeliefSolver::beliefId(const HypothesisSet& set) {
  auto it = ids_.find(set);
  if (it != ids_.end()) return it->second;
  const int id = static_cast<int>(beliefs_.size());
  Belief b;
  b.hypotheses = set;
  b.size = set.count();
  b.probability = hypotheses_.probability(set);
  beliefs_.push_back(std::move(b));
  ids_.emplace(set, id);
  entry_head_.push_back(-1);
  return id;
}

bool BeliefSolver::solve(int start_vertex, std::function<bool()> interrupted) {
  interrupted_ = std::move(interrupted);
  Strategy strategy = strategy_;
  if (strategy == Strategy::kAuto) {
    strategy = hypotheses_.size() > kAutoBoundedAbove ? Strategy::kBounded : Strategy::kIncremental;
  }
  const bool keep = strategy == Strategy::kIncremental && kept_ && kept_start_ == start_vertex;
  if (keep) {
    solved_ = false;
  } else {
    reset();
  }
  bounded_ = strategy == Strategy::kBounded;
  incremental_ = strategy == Strategy::kIncremental;
  if (bounded_) {
    solved_ = solveBounded(start_vertex);
  } else {
    solved_ = incremental_ ? solveIncremental(start_vertex) : solveExhaustive(start_vertex);
  }
  return solved_;
}

void BeliefSolver::reset() {
  solved_ = false;
  // Released, not only cleared: the previous graph may have been far larger than the next.
  std::vector<Belief>().swap(beliefs_);
  std::unordered_map<HypothesisSet, int, HypothesisSetHash>().swap(ids_);
  observation_edges_ = 0;
  expanded_ = 0;
  built_since_check_ = 0;
  entry_head_.clear();
  entry_links_.clear();
  tips_.clear();
  kept_ = false;
  kept_start_ = -1;
  out_seen_.clear();
  seen_vertices_ = 0;
}

bool BeliefSolver::solveExhaustive(int start_vertex) {
  const int b0 = beliefId(hypotheses_.possible());
  PTO_DEMAND(b0 == initialBelief());
  beliefs_[b0].entries.push_back(start_vertex);

  // Explore from coarsest to finest: every child is strictly smaller than its parent, so all
  // entries of a belief are known before it is explored. Beliefs wait in buckets by size, and
  // within a bucket in the order they were found.
  std::vector<std::vector<int>> buckets(static_cast<std::size_t>(beliefs_[b0].size) + 1);
  buckets[beliefs_[b0].size].push_back(b0);
  std::vector<int> order;
  for (int size = beliefs_[b0].size; size >= 1; --size) {
    auto& bucket = buckets[size];
    for (std::size_t k = 0; k < bucket.size(); ++k) {
      if (interrupted_ && interrupted_()) return false;
      const int b = bucket[k];
      order.push_back(b);
      const std::size_t before = beliefs_.size();
      explore(b);
      ++expanded_;
      if (overMemory()) return false;
      for (std::size_t c = before; c < beliefs_.size(); ++c) {
        PTO_DEMAND(beliefs_[c].size < size);
        buckets[beliefs_[c].size].push_back(static_cast<int>(c));
      }
    }
    std::vector<int>().swap(bucket);
  }
  std::vector<EntryLink>().swap(entry_links_);
  // Solve from finest to coarsest.
  for (auto it = order.rbegin(); it != order.rend(); ++it) {
    if (interrupted_ && interrupted_()) return false;
    if (!solveBelief(*it)) return false;
  }
  solve_bytes_ = memoryBytes();
  return true;
}

bool BeliefSolver::solveIncremental(int start_vertex) {
  // Until this solve completes, the graph is partial: an interrupted solve is not continued.
  kept_ = false;
  collectNewEdges();
  if (beliefs_.empty()) {
    const int b0 = beliefId(hypotheses_.possible());
    PTO_DEMAND(b0 == initialBelief());
    entry_links_.push_back(EntryLink{start_vertex, entry_head_[b0]});
    entry_head_[b0] = static_cast<int>(entry_links_.size()) - 1;
  }
  // Extend from coarsest to finest (every child is strictly smaller than its parent, so all of a
  // belief's new entries are known when it is extended), then solve from finest to coarsest.
  std::vector<std::vector<int>> buckets(static_cast<std::size_t>(hypotheses_.size()) + 1);
  for (int b = 0; b < static_cast<int>(beliefs_.size()); ++b) {
    buckets[beliefs_[b].size].push_back(b);
  }
  std::vector<int> order;
  order.reserve(beliefs_.size());
  for (int size = hypotheses_.size(); size >= 1; --size) {
    auto& bucket = buckets[size];
    for (std::size_t k = 0; k < bucket.size(); ++k) {
      if (stopRequested()) return false;
      const int b = bucket[k];
      order.push_back(b);
      const std::size_t before = beliefs_.size();
      extend(b);
      if (overMemory()) return false;
      for (std::size_t c = before; c < beliefs_.size(); ++c) {
        PTO_DEMAND(beliefs_[c].size < size);
        buckets[beliefs_[c].size].push_back(static_cast<int>(c));
      }
    }
    std::vector<int>().swap(bucket);
  }
  entry_links_.clear();
  for (auto it = order.rbegin(); it != order.rend(); ++it) {
    if (stopRequested()) return false;
    if (!resolve(*it)) return false;
  }
  kept_ = true;
  kept_start_ = start_vertex;
  solve_bytes_ = memoryBytes();
  return true;
}

void BeliefSolver::collectNewEdges() {
  new_edges_.clear();
  const int n = roadmap_.vertexCount();
  out_seen_.resize(static_cast<std::size_t>(n), 0);
  for (int u = 0; u < n; ++u) {
    const std::size_t degree = roadmap_.outEdges(u).size();
    // Edges out of vertices new since the last solve are seen when those vertices are reached.
    if (u < seen_vertices_) {
      for (std::size_t k = out_seen_[u]; k < degree; ++k) {
        const auto& e = roadmap_.outEdges(u)[k];
        new_edges_.push_back(NewEdge{u, e.to, e.mask, e.cost});
      }
    }
    out_seen_[u] = degree;
  }
  seen_vertices_ = n;
}

void BeliefSolver::extend(int b) {
  decideMasks(beliefs_[b].hypotheses);
  reach_.clear();  // the vertices new to this belief's reach
  frontier_.clear();
  Belief& belief = beliefs_[b];
  if (belief.reach.empty() && entry_head_[b] >= 0) ++expanded_;
  belief.local_index.resize(static_cast<std::size_t>(roadmap_.vertexCount()), -1);
  // The new entries found by coarser beliefs (a list threaded through entry_links_).
  scratch_.clear();
  for (int k = entry_head_[b]; k >= 0; k = entry_links_[k].next) {
    scratch_.push_back(entry_links_[k].vertex);
  }
  entry_head_[b] = -1;
  if (!scratch_.empty()) {
    scratch_.insert(scratch_.end(), belief.entries.begin(), belief.entries.end());
    std::sort(scratch_.begin(), scratch_.end());
    scratch_.erase(std::unique(scratch_.begin(), scratch_.end()), scratch_.end());
    belief.entries.assign(scratch_.begin(), scratch_.end());
    for (int v : belief.entries) visit(belief, v);
  }
  // New edges out of the reach (they lead to new vertices, or to ones unreachable so far).
  if (!belief.reach.empty()) {
    for (const NewEdge& e : new_edges_) {
      if (belief.local_index[e.from] >= 0 && mask_ok_[e.mask]) visit(belief, e.to);
    }
  }
  closeReach(belief);
  observeNewReach(b);
}

bool BeliefSolver::resolve(int b) {
  Belief& belief = beliefs_[b];
  decideMasks(belief.hypotheses);
  const std::size_t old_n = belief.values.size(), n = belief.reach.size();
  belief.values.resize(n, Value{1.0, 0.0});
  belief.next.resize(n, static_cast<int>(Action::kGiveUp));
  heap_.swap(belief.pending);  // the queue left by the last solve, a valid heap
  belief.pending.clear();
  lowerNewReach(belief, old_n);
  lowerAlongNewEdges(belief, old_n);
  lowerAtObservations(b);
  if (!settleEntries(belief)) return false;
  dropStaleItems(heap_, belief.values);  // values.size() == n
  belief.pending.swap(heap_);
  heap_.clear();
  belief.changed = noteEntryValues(belief);
  return true;
}

void BeliefSolver::offer(Belief& belief, std::size_t i, const Value& v, int next) {
  if (!(v < belief.values[i])) return;
  belief.values[i] = v;
  belief.next[i] = next;
  heap_.push_back(QueueItem{v, static_cast<int>(i)});
  std::push_heap(heap_.begin(), heap_.end(), later);
}

void BeliefSolver::offerMove(Belief& belief, std::size_t i, int to, double cost) {
  const int j = belief.local(to);
  if (j < 0) return;
  const Value& vj = belief.values[j];
  offer(belief, i, Value{vj.unsolved, vj.cost + cost, vj.observations}, to);
}

void BeliefSolver::lowerNewReach(Belief& belief, std::size_t old_n) {
  // Vertices new to the reach: a goal, or a move into the reach.
  for (std::size_t i = old_n; i < belief.reach.size(); ++i) {
    const int v = belief.reach[i];
    if (belief.hypotheses.isSubsetOf(roadmap_.vertex(v).goal)) {
      offer(belief, i, Value{0.0, 0.0, 0.0}, static_cast<int>(Action::kGoal));
    }
    for (const auto& e : roadmap_.outEdges(v)) {
      if (mask_ok_[e.mask]) offerMove(belief, i, e.to, e.cost);
    }
  }
}

void BeliefSolver::lowerAlongNewEdges(Belief& belief, std::size_t old_n) {
  // New edges between vertices reached before.
  for (const NewEdge& e : new_edges_) {
    const int i = belief.local(e.from);
    if (i < 0 || static_cast<std::size_t>(i) >= old_n || !mask_ok_[e.mask]) continue;
    offerMove(belief, static_cast<std::size_t>(i), e.to, e.cost);
  }
}

void BeliefSolver::lowerAtObservations(int b) {
  // New observations, and those where a child's value changed (children are solved first).
  Belief& belief = beliefs_[b];
  for (std::size_t o = 0; o < belief.observations.size(); ++o) {
    const Observation obs = belief.observations[o];
    if (o < belief.solved_observations) {
      bool changed = false;
      for (int c : belief.splits[obs.split].children) changed = changed || beliefs_[c].changed;
      if (!changed) continue;
    }
    offer(belief, static_cast<std::size_t>(belief.local(obs.vertex)), observationValue(b, obs),
          static_cast<int>(Action::kObserve));
  }
  belief.solved_observations = belief.observations.size();
}

bool BeliefSolver::settleEntries(Belief& belief) {
  // Dijkstra from the lowered values (an item is current while its vertex still holds its
  // value; values only fall). It stops once no queued value can lower an entry's (only entries
  // are read, and the extraction follows successors from an entry through vertices popped
  // before it); the rest of the queue is kept for the next solve.
  const auto& values = belief.values;
  auto entriesSettled = [&](const Value& top) {
    for (int v : belief.entries) {
      if (top < values[belief.local(v)]) return false;
    }
    return true;
  };
  std::size_t pops = 0, rounds = 0;
  while (!heap_.empty()) {
    if (rounds++ % kEntryChecks == 0 && entriesSettled(heap_.front().value)) break;
    std::pop_heap(heap_.begin(), heap_.end(), later);
    const QueueItem top = heap_.back();
    heap_.pop_back();
    const Value vi = values[top.local];
    if (!vi.identical(top.value)) continue;  // stale
    if (++pops % kPopsPerPoll == 0 && stopRequested()) return false;
    const int w = belief.reach[top.local];
    for (const auto& e : roadmap_.inEdges(w)) {
      const int j = belief.local(e.from);
      if (j < 0 || !mask_ok_[e.mask]) continue;
      offer(belief, static_cast<std::size_t>(j),
            Value{vi.unsolved, vi.cost + e.cost, vi.observations}, w);
    }
  }
  return true;
}

bool BeliefSolver::solveBounded(int start_vertex) {
  if (!bound_) bound_ = std::make_unique<BeliefBound>(roadmap_, hypotheses_);
  ChildBounds().swap(bound_cache_);
  dirty_.clear();
  if (!bound_->compute(interrupted_)) return false;
  const int b0 = beliefId(hypotheses_.possible());
  PTO_DEMAND(b0 == initialBelief());
  tips_.push_back(Tip{-1, -1, -1, start_vertex});
  // AO*: expand where the optimal policy enters beliefs at new vertices, solve again what that
  // changed, and repeat until the policy only enters expanded beliefs at their entries.
  while (!tips_.empty()) {
    for (const Tip& tip : tips_) {
      if (stopRequested() || overMemory()) return false;
      addEntry(tip.parent < 0 ? initialBelief() : materialize(tip), tip.vertex);
    }
    tips_.clear();
    if (!resolveDirty()) return false;
    collectTips(start_vertex);
  }
  solve_bytes_ = memoryBytes();
  releaseOffPolicy(start_vertex);
  return true;
}

bool BeliefSolver::overMemory() {
  if (memory_limit_ == 0 || ++built_since_check_ < kMemoryCheckBeliefs) return false;
  built_since_check_ = 0;
  return memoryBytes() > memory_limit_;
}

void BeliefSolver::markDirty(int b) {
  Belief& belief = beliefs_[b];
  if (belief.dirty) return;
  belief.dirty = true;
  dirty_.emplace_back(belief.size, b);
  std::push_heap(dirty_.begin(), dirty_.end(), std::greater<>());
}

void BeliefSolver::addEntry(int b, int vertex) {
  {
    Belief& belief = beliefs_[b];
    const auto it = std::lower_bound(belief.entries.begin(), belief.entries.end(), vertex);
    if (it != belief.entries.end() && *it == vertex) return;
    // Until solved, the new entry holds its bound, so entries and values stay aligned.
    const Value bound = bound_->at(belief.hypotheses, belief.probability, vertex);
    const auto pos = it - belief.entries.begin();
    belief.entries.insert(it, vertex);
    belief.entry_value.insert(belief.entry_value.begin() + pos, bound);
    markDirty(b);
    if (belief.local_index.empty()) {
      belief.local_index.assign(static_cast<std::size_t>(roadmap_.vertexCount()), -1);
      ++expanded_;
    }
    if (belief.local(vertex) >= 0) return;  // reachable already: nothing new to explore
  }
  decideMasks(beliefs_[b].hypotheses);
  reach_.clear();
  frontier_.clear();
  visit(beliefs_[b], vertex);
  closeReach(beliefs_[b]);
  observeNewReach(b);
}

void BeliefSolver::visit(Belief& belief, int vertex) {
  if (belief.local_index[vertex] >= 0) return;
  belief.local_index[vertex] = static_cast<int>(belief.reach.size());
  belief.reach.push_back(vertex);
  reach_.push_back(vertex);
  frontier_.push_back(vertex);
}

void BeliefSolver::closeReach(Belief& belief) {
  while (!frontier_.empty()) {
    const int u = frontier_.back();
    frontier_.pop_back();
    for (const auto& e : roadmap_.outEdges(u)) {
      if (belief.local_index[e.to] < 0 && mask_ok_[e.mask]) visit(belief, e.to);
    }
  }
}

void BeliefSolver::observeNewReach(int b) {
  if (reach_.empty()) return;
  const HypothesisSet set = beliefs_[b].hypotheses;
  std::vector<Split> splits = std::move(beliefs_[b].splits);
  observations_.clear();
  addObservations(set, splits);  // may create beliefs and move beliefs_
  Belief& belief = beliefs_[b];
  belief.splits = std::move(splits);
  belief.observations.insert(belief.observations.end(), observations_.begin(), observations_.end());
}

bool BeliefSolver::resolveDirty() {
  std::vector<Value> before;
  while (!dirty_.empty()) {
    if (stopRequested()) return false;
    std::pop_heap(dirty_.begin(), dirty_.end(), std::greater<>());
    const int b = dirty_.back().second;
    dirty_.pop_back();
    beliefs_[b].dirty = false;
    before = beliefs_[b].entry_value;
    if (!solveBelief(b)) return false;
    const auto& after = beliefs_[b].entry_value;
    bool changed = false;
    for (std::size_t k = 0; k < after.size() && !changed; ++k) {
      changed = after[k].unsolved != before[k].unsolved || after[k].cost != before[k].cost ||
                after[k].observations != before[k].observations;
    }
    // Parents are larger than their children, so they are solved after them.
    if (changed) {
      for (int p : beliefs_[b].parents) markDirty(p);
    }
  }
  return true;
}

bool BeliefSolver::collectTips(int start_vertex) {
  tips_.clear();
  on_policy_.assign(beliefs_.size(), 0);
  std::unordered_set<std::uint64_t> seen;
  std::vector<std::pair<int, int>> stack{{initialBelief(), start_vertex}};
  while (!stack.empty()) {
    const auto [b, entry] = stack.back();
    stack.pop_back();
    const Belief& belief = beliefs_[b];
    on_policy_[b] = 1;
    int v = entry;
    for (std::size_t steps = 0;; ++steps) {
      PTO_DEMAND(steps <= belief.reach.size());
      const int next = belief.next[belief.local(v)];
      if (next < 0) {
        if (next != static_cast<int>(Action::kObserve)) v = -1;
        break;
      }
      v = next;
    }
    if (v < 0) continue;
    const Observation* obs = nullptr;
    for (const auto& o : belief.observations) {
      if (o.vertex == v) obs = &o;
    }
    PTO_DEMAND(obs != nullptr);
    const auto& children = belief.splits[obs->split].children;
    for (int k = 0; k < static_cast<int>(children.size()); ++k) {
      const int c = children[k];
      if (c < 0) {
        tips_.push_back(Tip{b, obs->split, k, v});
        continue;
      }
      if (!seen.insert(static_cast<std::uint64_t>(c) << 32 | static_cast<std::uint32_t>(v)).second) {
        continue;
      }
      const auto& entries = beliefs_[c].entries;
      if (std::binary_search(entries.begin(), entries.end(), v)) {
        stack.emplace_back(c, v);
      } else {
        tips_.push_back(Tip{b, obs->split, k, v});
      }
    }
  }
  return !tips_.empty();
}

void BeliefSolver::releaseOffPolicy(int start_vertex) {
  collectTips(start_vertex);
  PTO_DEMAND(tips_.empty());
  for (std::size_t b = 0; b < beliefs_.size(); ++b) {
    if (on_policy_[b]) continue;
    Belief& belief = beliefs_[b];
    std::vector<int>().swap(belief.reach);
    std::vector<int>().swap(belief.next);
    std::vector<int>().swap(belief.local_index);
    std::vector<Observation>().swap(belief.observations);
    std::vector<Split>().swap(belief.splits);
  }
  std::vector<char>().swap(on_policy_);
  ChildBounds().swap(bound_cache_);
}

int BeliefSolver::materialize(const Tip& tip) {
  int c = beliefs_[tip.parent].splits[tip.split].children[tip.child];
  if (c >= 0) return c;
  const Split& split = beliefs_[tip.parent].splits[tip.split];
  const HypothesisSet set = beliefs_[tip.parent].hypotheses &
                            roadmap_.partition(split.partition)[split.classes[tip.child]].hypotheses;
  c = beliefId(set);  // may move beliefs_
  beliefs_[tip.parent].splits[tip.split].children[tip.child] = c;
  beliefs_[c].parents.push_back(tip.parent);
  // The parent read this child's bound so far; now it reads the child's values.
  markDirty(tip.parent);
  return c;
}

BeliefSolver::ChildValue BeliefSolver::childValue(int b, int split_index, int k, int vertex) {
  const Belief& belief = beliefs_[b];
  const Split& split = belief.splits[split_index];
  const int c = split.children[k];
  if (c >= 0) {
    const Belief& child = beliefs_[c];
    const auto it = std::lower_bound(child.entries.begin(), child.entries.end(), vertex);
    if (it != child.entries.end() && *it == vertex &&
        child.entry_value.size() == child.entries.size()) {
      return {child.entry_value[static_cast<std::size_t>(it - child.entries.begin())],
              child.probability};
    }
    if (!bounded_) return {Value{1.0, 0.0}, child.probability};
  }
  // Not entered there yet: the child's lower bound (the child itself may not exist yet).
  const ChildKey key{b, split_index, k, vertex};
  const auto cached = bound_cache_.find(key);
  if (cached != bound_cache_.end()) return cached->second;
  HypothesisSet set = belief.hypotheses;
  set &= roadmap_.partition(split.partition)[split.classes[k]].hypotheses;
  const double p = hypotheses_.probability(set);
  const ChildValue v{bound_->at(set, p, vertex), p};
  bound_cache_.emplace(key, v);
  return v;
}

void BeliefSolver::decideMasks(const HypothesisSet& set) {
  const int masks = roadmap_.maskCount();
  mask_ok_.resize(static_cast<std::size_t>(masks));
  if (set.wordCount() == 1) {
    const std::uint64_t w = set.firstWord();
    for (int m = 0; m < masks; ++m) mask_ok_[m] = (w & ~roadmap_.maskWords(m)[0]) == 0;
  } else {
    for (int m = 0; m < masks; ++m) mask_ok_[m] = set.isSubsetOfWords(roadmap_.maskWords(m));
  }
}

void BeliefSolver::explore(int b) {
  // Copy what is needed: beliefId() may grow beliefs_ and move its elements.
  const HypothesisSet set = beliefs_[b].hypotheses;
  decideMasks(set);
  reach_.clear();
  std::vector<int> local(static_cast<std::size_t>(roadmap_.vertexCount()), -1);
  frontier_.clear();
  auto visit = [&](int v) {
    if (local[v] >= 0) return;
    local[v] = static_cast<int>(reach_.size());
    reach_.push_back(v);
    frontier_.push_back(v);
  };
  {
    // The entries found by coarser beliefs (a list threaded through entry_links_), once each.
    scratch_.clear();
    for (int k = entry_head_[b]; k >= 0; k = entry_links_[k].next) {
      scratch_.push_back(entry_links_[k].vertex);
    }
    auto& entries = beliefs_[b].entries;
    scratch_.insert(scratch_.end(), entries.begin(), entries.end());
    std::sort(scratch_.begin(), scratch_.end());
    scratch_.erase(std::unique(scratch_.begin(), scratch_.end()), scratch_.end());
    entries.assign(scratch_.begin(), scratch_.end());
  }
  for (int v : beliefs_[b].entries) visit(v);
  while (!frontier_.empty()) {
    const int u = frontier_.back();
    frontier_.pop_back();
    for (const auto& e : roadmap_.outEdges(u)) {
      if (local[e.to] < 0 && mask_ok_[e.mask]) visit(e.to);
    }
  }
  std::vector<Split> splits;
  observations_.clear();
  addObservations(set, splits);
  Belief& belief = beliefs_[b];
  belief.reach.assign(reach_.begin(), reach_.end());
  belief.local_index = std::move(local);
  belief.splits = std::move(splits);
  belief.observations.assign(observations_.begin(), observations_.end());
}

void BeliefSolver::addObservations(const HypothesisSet& set, std::vector<Split>& splits) {
  // Children per distinct partition, computed once per belief (splits already made are kept).
  split_of_partition_.resize(static_cast<std::size_t>(roadmap_.partitionCount()), -1);
  partitions_seen_.clear();
  for (std::size_t k = 0; k < splits.size(); ++k) {
    split_of_partition_[splits[k].partition] = static_cast<int>(k);
    partitions_seen_.push_back(splits[k].partition);
  }
  std::vector<HypothesisSet> parts;
  for (int v : reach_) {
    const int p = roadmap_.vertex(v).partition;
    if (p < 0) continue;
    if (split_of_partition_[p] == -1) {
      partitions_seen_.push_back(p);
      Split split;
      parts.clear();
      const auto& classes = roadmap_.partition(p);
      for (int k = 0; k < static_cast<int>(classes.size()); ++k) {
        HypothesisSet child = set & classes[k].hypotheses;
        if (child.empty()) continue;
        parts.push_back(std::move(child));
        split.classes.push_back(k);
      }
      if (parts.size() >= 2) {
        split.partition = p;
        // kBounded creates a child only when the optimal policy enters it (materialize()).
        for (const auto& part : parts) {
          split.children.push_back(bounded_ ? -1 : beliefId(part));
        }
        split_of_partition_[p] = static_cast<int>(splits.size());
        splits.push_back(std::move(split));
      } else {
        split_of_partition_[p] = -2;  // uninformative in this belief
      }
    }
    const int k = split_of_partition_[p];
    if (k < 0) continue;
    if (!bounded_) {
      for (int c : splits[k].children) {
        entry_links_.push_back(EntryLink{v, entry_head_[c]});
        entry_head_[c] = static_cast<int>(entry_links_.size()) - 1;
      }
    }
    observation_edges_ += splits[k].children.size();
    observations_.push_back(Observation{v, k});
  }
  for (int p : partitions_seen_) split_of_partition_[p] = -1;
}

bool BeliefSolver::solveBelief(int b) {
  Belief& belief = beliefs_[b];
  const HypothesisSet& set = belief.hypotheses;
  decideMasks(set);
  const std::size_t n = belief.reach.size();
  values_.assign(n, Value{1.0, 0.0});
  belief.next.assign(n, static_cast<int>(Action::kGiveUp));

  // A binary min-heap on value (stale entries are skipped when popped).
  heap_.clear();
  auto push = [&](const Value& v, int i) {
    heap_.push_back(QueueItem{v, i});
    std::push_heap(heap_.begin(), heap_.end(), later);
  };

  auto seed = [&](int i, Value v, Action a) {
    if (v < values_[i]) {
      values_[i] = v;
      belief.next[i] = static_cast<int>(a);
      push(v, i);
    }
  };
  for (std::size_t i = 0; i < n; ++i) {
    if (set.isSubsetOf(roadmap_.vertex(belief.reach[i]).goal)) {
      seed(static_cast<int>(i), Value{0.0, 0.0, 0.0}, Action::kGoal);
    }
  }
  for (const auto& obs : belief.observations) {
    seed(belief.local(obs.vertex), observationValue(b, obs), Action::kObserve);
  }
  // Only the entries' values are ever read (by coarser beliefs and the extraction, which follows
  // successors from an entry through vertices settled before it), so the search stops once
  // every entry is settled.
  settled_.assign(n, 0);
  entry_.assign(n, 0);
  std::size_t entries_left = 0;
  for (int v : belief.entries) {
    const int i = belief.local(v);
    if (!entry_[i]) {
      entry_[i] = 1;
      ++entries_left;
    }
  }
  std::size_t pops = 0;
  while (!heap_.empty() && entries_left > 0) {
    std::pop_heap(heap_.begin(), heap_.end(), later);
    const QueueItem top = heap_.back();
    heap_.pop_back();
    const int i = top.local;
    if (settled_[i]) continue;  // stale
    settled_[i] = 1;
    if (entry_[i]) --entries_left;
    if (++pops % kPopsPerPoll == 0 && stopRequested()) return false;
    const int w = belief.reach[i];
    for (const auto& e : roadmap_.inEdges(w)) {
      const int j = belief.local(e.from);
      if (j < 0 || settled_[j] || !mask_ok_[e.mask]) continue;
      const Value cand{top.value.unsolved, top.value.cost + e.cost, top.value.observations};
      if (cand < values_[j]) {
        values_[j] = cand;
        belief.next[j] = w;
        push(cand, j);
      }
    }
  }
  belief.entry_value.resize(belief.entries.size());
  for (std::size_t k = 0; k < belief.entries.size(); ++k) {
    belief.entry_value[k] = values_[belief.local(belief.entries[k])];
  }
  return true;
}

Value BeliefSolver::observationValue(int b, const Observation& obs) {
  Value q{0.0, observation_cost_, 1.0};
  const double pb = beliefs_[b].probability;
  const int children = static_cast<int>(beliefs_[b].splits[obs.split].children.size());
  for (int k = 0; k < children; ++k) {
    const auto [vc, probability] = childValue(b, obs.split, k, obs.vertex);
    const double w = probability / pb;
    q.unsolved += w * vc.unsolved;
    q.cost += w * vc.cost;
    q.observations += w * vc.observations;
  }
  return q;
}

Value BeliefSolver::value(int b, int vertex) const {
  const Belief& belief = beliefs_[b];
  if (belief.entry_value.empty()) return Value{1.0, 0.0};
  const auto it = std::lower_bound(belief.entries.begin(), belief.entries.end(), vertex);
  if (it == belief.entries.end() || *it != vertex) return Value{1.0, 0.0};
  return belief.entry_value[static_cast<std::size_t>(it - belief.entries.begin())];
}

std::size_t BeliefSolver::memoryBytes() const {
  // Each belief's hypothesis set is held twice: in the belief and as its key in ids_.
  const std::size_t set_bytes =
      sizeof(HypothesisSet) + static_cast<std::size_t>((hypotheses_.size() + 63) / 64) * 8;
  std::size_t bytes = ids_.size() * (set_bytes + 32) + bound_cache_.size() * (sizeof(ChildKey) + sizeof(ChildValue) + 16);
  for (const auto& b : beliefs_) {
    bytes += sizeof(Belief) + set_bytes + b.reach.capacity() * sizeof(int) +
             b.next.capacity() * sizeof(int) + b.entries.capacity() * sizeof(int) +
             b.entry_value.capacity() * sizeof(Value) + b.local_index.capacity() * sizeof(int) +
             b.parents.capacity() * sizeof(int) + b.values.capacity() * sizeof(Value) +
             b.pending.capacity() * sizeof(QueueItem);
    bytes += b.observations.capacity() * sizeof(Observation);
    for (const auto& split : b.splits) {
      bytes += sizeof(Split) + (split.children.capacity() + split.classes.capacity()) * sizeof(int);
    }
  }
  if (bound_) bytes += bound_->memoryBytes();
  bytes += out_seen_.capacity() * sizeof(std::size_t) + new_edges_.capacity() * sizeof(new_edges_[0]);
  return bytes;
}

}  // namespace pto::core
