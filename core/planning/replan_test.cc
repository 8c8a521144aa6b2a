// Re-planning from the robot's state and knowledge (StartKnowledge): a start of its own, some
// hypotheses ruled out, new priors. The trees are checked by the exact tree checker against the
// narrowed problem.

#include <cmath>
#include <functional>
#include <string>

#include <gtest/gtest.h>

#include "pto/core/base/errors.h"
#include "pto/core/planning/planner.h"
#include "pto/core/testing/test_scenes.h"
#include "pto/core/testing/tree_checker.h"

namespace pto::core {
namespace {

std::string failedField(const std::function<void()>& f) {
  try {
    f();
  } catch (const InvalidInputError& e) {
    return e.field() + " | " + e.what();
  }
  return "(no error)";
}

void expectValid(const std::shared_ptr<const Problem>& problem, const PathTree& tree) {
  for (const auto& p : TreeChecker(problem).check(tree)) ADD_FAILURE() << p;
}

Scene doors() {
  Scene scene = testing::twoDoorScene();
  scene.planner.max_iterations = 800;
  return scene;
}

TEST(Replan, KnownStatesRuleHypothesesOutAndRenormaliseThePriors) {
  StartKnowledge k;
  k.known_states = {{"west", "open"}};
  const auto problem = Problem::create(doors(), k);
  const HypothesisSpace& h = problem->hypotheses();
  EXPECT_EQ(h.size(), 4);  // indices and names stay the scene's
  EXPECT_EQ(h.possible().count(), 2);
  double sum = 0.0;
  for (int i = 0; i < h.size(); ++i) {
    const bool west_open = h.stateName(0, h.stateOf(i, 0)) == "open";
    EXPECT_EQ(h.possible().test(i), west_open) << h.name(i);
    EXPECT_NEAR(h.prior(i), west_open ? 0.5 : 0.0, 1e-12) << h.name(i);
    sum += h.prior(i);
  }
  EXPECT_NEAR(sum, 1.0, 1e-12);

  Planner planner(problem);
  const PlanResult r = planner.solve();
  ASSERT_EQ(r.status, PlanStatus::kComplete) << r.message;
  ASSERT_TRUE(r.tree);
  EXPECT_EQ(r.tree->trajectories.size(), 2U);
  EXPECT_EQ(r.tree->nodes[0].belief, h.possible().indices());
  EXPECT_NEAR(r.tree->solved_probability, 1.0, 1e-12);
  expectValid(problem, *r.tree);
}

TEST(Replan, OneHypothesisLeftNeedsNoObservation) {
  StartKnowledge k;
  k.possible_hypotheses = {"west=closed,east=open"};
  const auto problem = Problem::create(doors(), k);
  const PlanResult r = Planner(problem).solve();
  ASSERT_EQ(r.status, PlanStatus::kComplete) << r.message;
  EXPECT_EQ(r.tree->observationCount(), 0);
  ASSERT_EQ(r.tree->trajectories.size(), 1U);
  EXPECT_EQ(r.tree->trajectories[0].name, "west=closed,east=open");
  EXPECT_NEAR(r.tree->expected_cost, r.tree->trajectories[0].cost, 1e-12);
  expectValid(problem, *r.tree);
}

TEST(Replan, PlansFromTheGivenStart) {
  StartKnowledge k;
  k.start = Configuration{1.0, -1.0, 0.0};
  const auto problem = Problem::create(doors(), k);
  EXPECT_EQ(problem->scene().start, *k.start);
  const PlanResult r = Planner(problem).solve();
  ASSERT_EQ(r.status, PlanStatus::kComplete) << r.message;
  EXPECT_EQ(r.tree->nodes[0].configuration, *k.start);
  expectValid(problem, *r.tree);
}

TEST(Replan, AStartInCollisionOnlyInRuledOutHypothesesIsFine) {
  // (-1.5, 0) is inside the west door when it is closed.
  StartKnowledge k;
  k.start = Configuration{-1.5, 0.0, M_PI / 2};
  k.start_field = "overrides.start";
  k.known_states = {{"west", "closed"}};
  const PlanResult blocked = Planner(Problem::create(doors(), k)).solve();
  EXPECT_EQ(blocked.status, PlanStatus::kInvalidStart);
  EXPECT_EQ(blocked.message.rfind("overrides.start is in collision in 2 of the 2 possible", 0), 0U)
      << blocked.message;

  k.known_states = {{"west", "open"}};
  const auto problem = Problem::create(doors(), k);
  const PlanResult r = Planner(problem).solve();
  ASSERT_EQ(r.status, PlanStatus::kComplete) << r.message;
  expectValid(problem, *r.tree);
}

TEST(Replan, NewPriorsReplaceTheScenesAndAreRenormalised) {
  StartKnowledge k;
  k.possible_hypotheses = {"west=open,east=open", "west=open,east=closed"};
  k.priors = {{"west=open,east=closed", 3.0}, {"west=closed,east=closed", 5.0}};
  const auto problem = Problem::create(doors(), k);
  const HypothesisSpace& h = problem->hypotheses();
  // 0.25 (the scene's, uniform) and 3 over the two possible ones; the ruled-out one gets 0.
  EXPECT_NEAR(h.prior(h.hypothesisIndex("west=open,east=open")), 0.25 / 3.25, 1e-12);
  EXPECT_NEAR(h.prior(h.hypothesisIndex("west=open,east=closed")), 3.0 / 3.25, 1e-12);
  EXPECT_EQ(h.prior(h.hypothesisIndex("west=closed,east=closed")), 0.0);
  const PlanResult r = Planner(problem).solve();
  ASSERT_TRUE(r.tree);
  EXPECT_EQ(r.tree->priors, h.priors());
  expectValid(problem, *r.tree);
}

TEST(Replan, ErrorsNameTheField) {
  const Scene scene = doors();
  auto field = [&](StartKnowledge k) { return failedField([&] { (void)Problem::create(scene, k); }); };
  StartKnowledge k;
  k.possible_hypotheses = {"west=open,east=open", "west=ajar,east=open"};
  EXPECT_EQ(field(k).rfind("possible_hypotheses[1] | ", 0), 0U) << field(k);
  k.possible_hypotheses = {"west=open,east=open", "west=open,east=open"};
  EXPECT_NE(field(k).find("possible_hypotheses[1]: hypothesis 'west=open,east=open' is named twice"),
            std::string::npos) << field(k);
  k = {};
  k.known_states = {{"west", "open"}, {"north", "open"}};
  EXPECT_EQ(field(k).rfind("known_states[1].object | ", 0), 0U) << field(k);
  k.known_states = {{"west", "ajar"}};
  EXPECT_EQ(field(k).rfind("known_states[0].state | ", 0), 0U) << field(k);
  k.known_states = {{"west", "open"}};
  k.possible_hypotheses = {"west=closed,east=open"};
  EXPECT_EQ(field(k).rfind("known_states | ", 0), 0U) << field(k);
  k = {};
  k.priors = {{"nobody", 1.0}};
  EXPECT_EQ(field(k).rfind("priors[nobody] | ", 0), 0U) << field(k);
  k.priors = {{"west=open,east=open", -1.0}};
  EXPECT_EQ(field(k).rfind("priors[west=open,east=open] | ", 0), 0U) << field(k);
  k.priors = {{"west=open,east=open", std::nan("")}};
  EXPECT_EQ(field(k).rfind("priors[west=open,east=open] | ", 0), 0U) << field(k);
  k.priors = {{"west=open,east=open", 1e308}, {"west=open,east=closed", 1e308}};
  EXPECT_EQ(field(k).rfind("priors | ", 0), 0U) << field(k);
  k = {};
  k.start = Configuration{9.0, 0.0, 0.0};
  EXPECT_EQ(field(k).rfind("start[0] | ", 0), 0U) << field(k);
  k.start = Configuration{0.0, 0.0};
  EXPECT_EQ(field(k).rfind("start | ", 0), 0U) << field(k);
  k.start = Configuration{0.0, 0.0, std::nan("")};
  EXPECT_EQ(field(k).rfind("start[2] | ", 0), 0U) << field(k);
}

}  // namespace
}  // namespace pto::core
