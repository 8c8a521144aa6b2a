// pto-plan: plans one scene file in-process and prints a summary of the path tree.
// The planning service (pto-server) and its CLI (pto) build on the same core; this is the
// engine's own entry point for operators and benchmarks.

#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "pto/core/base/errors.h"
#include "pto/core/base/log.h"
#include "pto/core/planning/planner.h"
#include "pto/core/planning/problem.h"
#include "pto/io/path_tree_conversion.h"
#include "pto/io/scene_file.h"

namespace {

using pto::core::PathTree;
using pto::core::PathTreeNodeKind;

std::string describeOutcome(const std::vector<pto::core::ObservedState>& outcome) {
  if (outcome.empty()) return "nothing seen";
  std::string s;
  for (const auto& o : outcome) s += (s.empty() ? "" : ", ") + o.object + "=" + o.state;
  return s;
}

std::string formatConfiguration(const pto::core::Configuration& q) {
  std::string s = "(";
  char buf[32];
  for (std::size_t i = 0; i < q.size(); ++i) {
    std::snprintf(buf, sizeof(buf), "%s%.2f", i ? ", " : "", q[i]);
    s += buf;
  }
  return s + ")";
}

void printNode(const PathTree& tree, int n, int depth) {
  const auto& node = tree.nodes[n];
  const std::string indent(2 * depth, ' ');
  const char* kind = "start";
  switch (node.kind) {
    case PathTreeNodeKind::kStart:
      kind = "start";
      break;
    case PathTreeNodeKind::kObservation:
      kind = "observe";
      break;
    case PathTreeNodeKind::kGoal:
      kind = "goal";
      break;
    case PathTreeNodeKind::kUnsolved:
      kind = "UNSOLVED";
      break;
  }
  std::printf("%s", indent.c_str());
  if (node.parent >= 0 && tree.nodes[node.parent].kind == PathTreeNodeKind::kObservation) {
    std::printf("[%s, p=%.3f] ", describeOutcome(node.outcome).c_str(), node.probability);
  }
  std::printf("%s at %s after %.2f (%zu waypoints)\n", kind,
              formatConfiguration(node.configuration).c_str(), node.path_cost, node.path.size());
  for (int c : node.children) printNode(tree, c, depth + 1);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Plan a path tree for one scene file and print a summary"};
  std::string scene_path;
  double time_budget = -1.0;
  long long seed = -1;
  long long iterations = -1;
  std::string out_path;
  bool verbose = false;
  app.add_option("scene", scene_path, "scene file (the JSON mapping of pto.v1.Scene)")->required();
  app.add_option("--time", time_budget, "time budget in seconds (default: the scene's)");
  app.add_option("--seed", seed, "random seed (default: the scene's)");
  app.add_option("--iterations", iterations, "iteration cap, 0 for none (default: the scene's)");
  app.add_option("--out", out_path, "write the path tree as JSON to this file");
  app.add_flag("-v,--verbose", verbose, "print every improvement");
  CLI11_PARSE(app, argc, argv);

  pto::core::log::setLevel(pto::core::log::Level::kWarn);
  pto::core::log::routeOmplMessages();
  try {
    pto::core::Scene scene = pto::io::loadSceneFile(scene_path);
    if (time_budget >= 0.0) scene.planner.time_budget = time_budget;
    if (seed >= 0) scene.planner.seed = static_cast<std::uint64_t>(seed);
    if (iterations >= 0) scene.planner.max_iterations = static_cast<std::uint64_t>(iterations);
    auto problem = pto::core::Problem::create(scene);
    std::printf("scene %s: %d hypotheses, %zu uncertain objects, budget %.1f s, seed %llu\n",
                scene.id.c_str(), problem->hypotheses().size(), scene.objects.size(),
                scene.planner.time_budget, static_cast<unsigned long long>(scene.planner.seed));
    pto::core::Planner planner(problem);
    planner.onImprovement([&](const PathTree& tree, const pto::core::PlannerStats& s) {
      if (!verbose) return;
      std::printf("  %7.3f s  expected cost %.3f  solved %.3f  (%llu vertices, %llu beliefs)\n",
                  s.elapsed, tree.expected_cost, tree.solved_probability,
                  static_cast<unsigned long long>(s.vertices),
                  static_cast<unsigned long long>(s.belief_nodes));
    });
    const pto::core::PlanResult r = planner.solve();
    const auto& s = r.stats;
    std::printf("status %s (%s) after %.2f s: %llu iterations, %llu vertices, %llu edges, "
                "%llu belief nodes, %llu observation edges\n",
                pto::core::toString(r.status), pto::core::toString(r.termination), s.elapsed,
                static_cast<unsigned long long>(s.iterations),
                static_cast<unsigned long long>(s.vertices),
                static_cast<unsigned long long>(s.edges),
                static_cast<unsigned long long>(s.belief_nodes),
                static_cast<unsigned long long>(s.observation_edges));
    if (!r.message.empty()) std::printf("%s\n", r.message.c_str());
    if (!r.tree) return 1;
    const PathTree& tree = *r.tree;
    std::printf("expected cost %.3f (dynamic programme %.3f before shortcutting), first complete "
                "tree at %.3f s, %d observations\n",
                tree.expected_cost, r.dp_cost, s.first_complete, tree.observationCount());
    printNode(tree, 0, 0);
    std::printf("per hypothesis:\n");
    for (const auto& t : tree.trajectories) {
      std::printf("  %-40s p=%.3f cost %7.3f %s\n", t.name.c_str(), tree.priors[t.hypothesis],
                  t.cost, t.solved ? "" : "UNSOLVED");
    }
    if (!out_path.empty()) {
      std::ofstream out(out_path);
      out << pto::io::pathTreeToJson(tree) << "\n";
      if (!out) {
        std::fprintf(stderr, "error: cannot write %s\n", out_path.c_str());
        return 3;
      }
      std::printf("path tree written to %s\n", out_path.c_str());
    }
    return r.status == pto::core::PlanStatus::kComplete ? 0 : 1;
  } catch (const pto::core::InvalidInputError& e) {
    std::fprintf(stderr, "invalid input: %s\n", e.what());
    return 4;
  }
}
