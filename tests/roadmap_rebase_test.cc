// Planner::rebaseFrom on random edits of the shipped doors and warehouse scenes (issue 15, scene
// diffs): a roadmap built on one version, rebased onto an edited version (an obstacle moved,
// added or removed, an object's state solid moved), equals the cold build of the same vertices
// on the edited version (rebaseFrom with `everything`), mask for mask; and that cold build of an
// unchanged scene is the roadmap the planner built (so the oracle is the planner's own build).
// The server's path, the rebase done as a job replays the snapshot (rebaseFrom with `replay`),
// ends with the same roadmap once replayed, its own vertices aside, and a valid tree; a stop
// during it ends the run between two vertices, and finishReplay rebases the rest.

#include <algorithm>
#include <cstdio>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pto/core/planning/planner.h"
#include "pto/core/planning/problem.h"
#include "pto/core/planning/roadmap_snapshot.h"
#include "pto/core/testing/tree_checker.h"
#include "pto/io/scene_file.h"

namespace pto {
namespace {

using core::RoadmapSnapshot;
using core::Solid;

core::Scene shipped(const std::string& file, std::uint64_t iterations) {
  core::Scene scene = io::loadSceneFile(std::string(PTO_SOURCE_DIR) + "/scenes/" + file);
  scene.planner.max_iterations = iterations;
  scene.planner.time_budget = 0.0;
  scene.planner.seed = 7;
  return scene;
}

std::shared_ptr<const RoadmapSnapshot> build(const core::Scene& scene) {
  core::Planner planner(core::Problem::create(scene));
  (void)planner.solve();
  return planner.roadmapSnapshot();
}

/// Every vertex's annotations and every edge, in order, equal.
void expectSame(const RoadmapSnapshot& a, const RoadmapSnapshot& b, const std::string& what) {
  ASSERT_EQ(a.vertices.size(), b.vertices.size()) << what;
  for (std::size_t v = 0; v < a.vertices.size(); ++v) {
    const auto& va = a.vertices[v];
    const auto& vb = b.vertices[v];
    ASSERT_EQ(va.configuration, vb.configuration) << what << " vertex " << v;
    EXPECT_EQ(va.valid, vb.valid) << what << " vertex " << v;
    EXPECT_EQ(va.goal, vb.goal) << what << " vertex " << v;
    EXPECT_EQ(va.clearance.static_distance, vb.clearance.static_distance) << what << " vertex " << v;
    EXPECT_EQ(va.clearance.solids, vb.clearance.solids) << what << " vertex " << v;
    EXPECT_EQ(va.clearance.parts, vb.clearance.parts) << what << " vertex " << v;
    ASSERT_EQ(va.partition < 0, vb.partition < 0) << what << " vertex " << v;
    if (va.partition < 0) continue;
    const auto& pa = a.partitions[static_cast<std::size_t>(va.partition)];
    const auto& pb = b.partitions[static_cast<std::size_t>(vb.partition)];
    ASSERT_EQ(pa.size(), pb.size()) << what << " vertex " << v;
    for (std::size_t k = 0; k < pa.size(); ++k) {
      EXPECT_EQ(pa[k].hypotheses, pb[k].hypotheses) << what << " vertex " << v;
      EXPECT_EQ(pa[k].seen, pb[k].seen) << what << " vertex " << v;
    }
  }
  ASSERT_EQ(a.edges.size(), b.edges.size()) << what;
  for (std::size_t e = 0; e < a.edges.size(); ++e) {
    const auto& ea = a.edges[e];
    const auto& eb = b.edges[e];
    ASSERT_EQ(ea.from, eb.from) << what << " edge " << e;
    ASSERT_EQ(ea.to, eb.to) << what << " edge " << e;
    EXPECT_EQ(ea.cost, eb.cost) << what << " edge " << e;
    EXPECT_EQ(a.masks[static_cast<std::size_t>(ea.mask)], b.masks[static_cast<std::size_t>(eb.mask)])
        << what << " edge " << e;
  }
}

/// `s` with its edges sorted by their ends (a replay adds them in another order than a build).
RoadmapSnapshot byEnds(RoadmapSnapshot s) {
  std::sort(s.edges.begin(), s.edges.end(), [](const auto& x, const auto& y) {
    return std::make_pair(x.from, x.to) < std::make_pair(y.from, y.to);
  });
  return s;
}

/// The part of `all` (a replayed run's roadmap) that replayed `snapshot`: its vertices (a block
/// of `all` holding the snapshot's configurations, in the replay's order: the snapshot's tree
/// vertices first), renumbered to the snapshot's order, and the edges among them, byEnds.
RoadmapSnapshot replayedPart(const RoadmapSnapshot& all, const RoadmapSnapshot& snapshot) {
  const std::size_t n = snapshot.vertices.size();
  std::map<core::Configuration, int> where;
  for (std::size_t i = 0; i < n; ++i) where[snapshot.vertices[i].configuration] = static_cast<int>(i);
  // index[k]: the snapshot index of all's vertex at + k, when the block starting at `at` holds
  // each of the snapshot's configurations once.
  std::vector<int> index(n);
  auto line_up = [&](std::size_t at) {
    std::vector<char> seen(n, 0);
    for (std::size_t k = 0; k < n; ++k) {
      const auto found = where.find(all.vertices[at + k].configuration);
      if (found == where.end() || seen[static_cast<std::size_t>(found->second)]) return false;
      seen[static_cast<std::size_t>(found->second)] = 1;
      index[k] = found->second;
    }
    return true;
  };
  std::size_t at = 0;
  while (at + n <= all.vertices.size() && !line_up(at)) ++at;
  RoadmapSnapshot part = all;
  part.vertices.clear();
  part.edges.clear();
  if (at + n > all.vertices.size()) {
    ADD_FAILURE() << "the snapshot's vertices are not in the replayed roadmap";
    return part;
  }
  part.vertices.resize(n);
  for (std::size_t k = 0; k < n; ++k) part.vertices[static_cast<std::size_t>(index[k])] = all.vertices[at + k];
  const auto inside = [&](int v) { return v >= static_cast<int>(at) && v < static_cast<int>(at + n); };
  for (RoadmapSnapshot::Edge e : all.edges) {
    if (!inside(e.from) || !inside(e.to)) continue;
    e.from = index[static_cast<std::size_t>(e.from) - at];
    e.to = index[static_cast<std::size_t>(e.to) - at];
    part.edges.push_back(e);
  }
  return byEnds(std::move(part));
}

/// The server's path: rebased while replayed by a run (one sample after it); the replayed
/// part equals `cold` and the tree, if any, is valid on the edited scene.
void expectReplayedRebase(const std::shared_ptr<const core::Problem>& problem,
                          const RoadmapSnapshot& snapshot, const std::vector<Solid>& changed,
                          const RoadmapSnapshot& cold, const std::string& what) {
  core::Planner replayed(problem);
  const core::RebaseStats before = replayed.rebaseFrom(snapshot, changed, false, /*replay=*/true);
  EXPECT_EQ(before.vertices, 0u) << what;
  const core::PlanResult r = replayed.solve();
  // A start or goal the edit blocks: the run never starts; the replay is left to finishReplay.
  if (r.termination == core::Termination::kNotStarted) replayed.finishReplay();
  EXPECT_FALSE(replayed.replayPending()) << what << ": " << r.message;
  EXPECT_EQ(replayed.rebaseStats().vertices, snapshot.vertices.size()) << what;
  expectSame(byEnds(cold), replayedPart(*replayed.roadmapSnapshot(), snapshot), what + " (replayed)");
  if (r.tree) {
    for (const auto& p : core::TreeChecker(problem).check(*r.tree)) ADD_FAILURE() << what << ": " << p;
  }
}

/// A random edit of `scene`'s solids; returns the changed solids (old and new places).
/// `kind`: 0 move an obstacle, 1 remove one, 2 add one, 3 move an object's state solid.
std::vector<Solid> edit(core::Scene& scene, int kind, std::mt19937_64& rng, std::string& what) {
  std::uniform_real_distribution<double> shift(-0.6, 0.6);
  auto pick = [&](std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng); };
  std::vector<Solid> changed;
  if (kind == 3 && !scene.objects.empty()) {
    core::UncertainObject& o = scene.objects[pick(scene.objects.size())];
    core::ObjectState& s = o.states[pick(o.states.size())];
    if (!s.solids.empty()) {
      Solid& solid = s.solids[pick(s.solids.size())];
      changed.push_back(solid);
      solid.pose.position.x() += shift(rng);
      solid.pose.position.y() += shift(rng);
      changed.push_back(solid);
      what = "move " + o.id + "/" + s.name;
      return changed;
    }
  }
  const std::size_t i = pick(scene.obstacles.size());
  Solid solid = scene.obstacles[i];
  if (kind == 1) {
    changed.push_back(solid);
    scene.obstacles.erase(scene.obstacles.begin() + static_cast<std::ptrdiff_t>(i));
    what = "remove " + solid.name;
    return changed;
  }
  if (kind == 2) {
    solid.name += "_copy";
    solid.pose.position.x() += 3.0 * shift(rng);
    solid.pose.position.y() += 3.0 * shift(rng);
    scene.obstacles.push_back(solid);
    changed.push_back(solid);
    what = "add " + solid.name;
    return changed;
  }
  changed.push_back(solid);
  scene.obstacles[i].pose.position.x() += shift(rng);
  scene.obstacles[i].pose.position.y() += shift(rng);
  changed.push_back(scene.obstacles[i]);
  what = "move " + solid.name;
  return changed;
}

void rebaseRandomEdits(const std::string& file, std::uint64_t iterations, int edits) {
  const core::Scene scene = shipped(file, iterations);
  const auto snapshot = build(scene);
  {
    // The oracle reproduces the planner's own cold build on an unchanged scene.
    core::Planner again(core::Problem::create(scene));
    (void)again.rebaseFrom(*snapshot, {}, true);
    expectSame(*snapshot, *again.roadmapSnapshot(), file + " unchanged");
  }
  std::mt19937_64 rng(11);
  std::uint64_t motions = 0, rechecked = 0;
  for (int k = 0; k < edits; ++k) {
    core::Scene edited = scene;
    std::string what;
    const std::vector<Solid> changed = edit(edited, k % 4, rng, what);
    const auto problem = core::Problem::create(edited);
    core::Planner local(problem);
    const core::RebaseStats stats = local.rebaseFrom(*snapshot, changed);
    core::Planner cold(problem);
    (void)cold.rebaseFrom(*snapshot, {}, true);
    expectSame(*cold.roadmapSnapshot(), *local.roadmapSnapshot(), file + ": " + what);
    core::Scene one_sample = edited;
    one_sample.planner.max_iterations = 1;
    expectReplayedRebase(core::Problem::create(one_sample), *snapshot, changed,
                         *cold.roadmapSnapshot(), file + ": " + what);
    std::printf("%s %s: %llu of %llu vertices, %llu partitions, %llu of %llu motions rechecked\n",
                file.c_str(), what.c_str(),
                static_cast<unsigned long long>(stats.vertices_rechecked),
                static_cast<unsigned long long>(stats.vertices),
                static_cast<unsigned long long>(stats.partitions_recomputed),
                static_cast<unsigned long long>(stats.motions_rechecked),
                static_cast<unsigned long long>(stats.motions));
    motions += stats.motions;
    rechecked += stats.motions_rechecked;
  }
  // The point of it: most motions are reused.
  EXPECT_LT(rechecked, motions);
}

TEST(RoadmapRebase, EqualsAColdBuildOnRandomEditsOfDoors) { rebaseRandomEdits("doors.json", 400, 12); }

TEST(RoadmapRebase, EqualsAColdBuildOnRandomEditsOfWarehouse) {
  rebaseRandomEdits("warehouse.json", 40, 4);
}

TEST(RoadmapRebase, AStopDuringTheReplayedRebaseEndsTheRunAndFinishReplayRebasesTheRest) {
  const core::Scene scene = shipped("doors.json", 400);
  const auto snapshot = build(scene);
  core::Scene edited = scene;
  std::mt19937_64 rng(5);
  std::string what;
  const std::vector<Solid> changed = edit(edited, 0, rng, what);
  const auto problem = core::Problem::create(edited);
  core::Planner planner(problem);
  (void)planner.rebaseFrom(*snapshot, changed, false, /*replay=*/true);
  // A cancel arriving while the run replays: the stop rule is asked between two vertices.
  int asked = 0;
  const core::PlanResult r =
      planner.solve(ompl::base::PlannerTerminationCondition([&] { return ++asked > 60; }));
  EXPECT_EQ(r.termination, core::Termination::kCancelled);
  ASSERT_TRUE(planner.replayPending());
  const std::uint64_t rebased = planner.rebaseStats().vertices;
  EXPECT_GT(rebased, 0u);
  EXPECT_LT(rebased, snapshot->vertices.size());
  EXPECT_LE(r.stats.vertices, rebased + 20);  // the start and its views, and what was replayed
  // The rest, after the run: the whole snapshot, as a cold build of it on the edited scene.
  planner.finishReplay();
  EXPECT_FALSE(planner.replayPending());
  EXPECT_EQ(planner.rebaseStats().vertices, snapshot->vertices.size());
  core::Planner cold(problem);
  (void)cold.rebaseFrom(*snapshot, {}, true);
  expectSame(byEnds(*cold.roadmapSnapshot()), replayedPart(*planner.roadmapSnapshot(), *snapshot),
             "doors " + what + " (stopped, then finished)");
}

}  // namespace
}  // namespace pto
