#include "pto/core/world/hypothesis_space.h"

#include <chrono>
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pto/core/base/errors.h"
#include "pto/core/base/limits.h"
#include "pto/core/testing/test_scenes.h"

namespace pto::core {
namespace {

/// A scene with uncertain objects "o0", "o1", ... whose states are named by `states[o]`.
Scene objectsScene(const std::vector<std::vector<std::string>>& states) {
  Scene scene = testing::emptyScene(RobotKind::kDisk);
  for (std::size_t o = 0; o < states.size(); ++o) {
    UncertainObject obj;
    obj.id = "o" + std::to_string(o);
    for (const auto& s : states[o]) obj.states.push_back(ObjectState{s, {}});
    obj.probe = testing::box(static_cast<double>(o), 0, 0.5, 0.1, 0.1, 0.1);
    scene.objects.push_back(obj);
  }
  return scene;
}

Scene lotsScene(int lots) {
  return objectsScene(std::vector<std::vector<std::string>>(lots, {"free", "taken"}));
}

/// The field of the InvalidInputError that `f` throws; fails the test if it throws nothing.
template <typename F>
std::string thrownField(F&& f) {
  try {
    f();
  } catch (const InvalidInputError& e) {
    return e.field();
  }
  ADD_FAILURE() << "no InvalidInputError thrown";
  return "";
}

void expectMasksConsistent(const HypothesisSpace& space) {
  for (int o = 0; o < space.objectCount(); ++o) {
    HypothesisSet uni(space.size());
    for (int s = 0; s < space.stateCount(o); ++s) {
      const HypothesisSet& mask = space.stateMask(o, s);
      ASSERT_EQ(mask.size(), space.size());
      for (int h = 0; h < space.size(); ++h) {
        EXPECT_EQ(mask.test(h), space.stateOf(h, o) == s) << "o=" << o << " s=" << s << " h=" << h;
      }
      EXPECT_FALSE(uni.intersects(mask)) << "state masks of one object overlap";
      uni |= mask;
    }
    EXPECT_EQ(uni, space.all());
  }
}

TEST(HypothesisSpace, AllCombinationsCountNamesAndMasks) {
  const Scene scene = objectsScene({{"open", "closed"}, {"a", "b", "c"}});
  const HypothesisSpace space(scene);
  ASSERT_EQ(space.size(), 6);
  EXPECT_EQ(space.objectCount(), 2);
  EXPECT_EQ(space.objectId(1), "o1");
  EXPECT_EQ(space.stateCount(1), 3);
  EXPECT_EQ(space.stateName(1, 2), "c");
  const std::vector<std::string> expected = {"o0=open,o1=a",   "o0=open,o1=b",   "o0=open,o1=c",
                                             "o0=closed,o1=a", "o0=closed,o1=b", "o0=closed,o1=c"};
  EXPECT_EQ(space.names(), expected);
  std::set<std::vector<int>> combos;
  for (int h = 0; h < space.size(); ++h) {
    EXPECT_EQ(space.name(h), expected[h]);
    EXPECT_EQ(space.hypothesisIndex(expected[h]), h);
    EXPECT_DOUBLE_EQ(space.prior(h), 1.0 / 6.0);
    EXPECT_EQ(space.name(h), space.objectId(0) + "=" + space.stateName(0, space.stateOf(h, 0)) +
                                 "," + space.objectId(1) + "=" +
                                 space.stateName(1, space.stateOf(h, 1)));
    combos.insert({space.stateOf(h, 0), space.stateOf(h, 1)});
  }
  EXPECT_EQ(combos.size(), 6U);  // every combination exactly once
  expectMasksConsistent(space);
  EXPECT_EQ(space.stateMask(0, 1).indices(), (std::vector<int>{3, 4, 5}));
  EXPECT_EQ(space.stateMask(1, 0).indices(), (std::vector<int>{0, 3}));
  EXPECT_NEAR(space.probability(space.stateMask(1, 2)), 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(space.probability(space.all()), 1.0, 1e-12);
  EXPECT_EQ(space.objectIndex("o1"), 1);
  EXPECT_EQ(space.objectIndex("nope"), -1);
  EXPECT_EQ(space.stateIndex(0, "closed"), 1);
  EXPECT_EQ(space.stateIndex(0, "a"), -1);
  EXPECT_EQ(space.hypothesisIndex("o0=open"), -1);
}

TEST(HypothesisSpace, AllCombinationsAcrossWordBoundary) {
  // 7 binary objects: 128 hypotheses, two words per mask.
  const HypothesisSpace space(lotsScene(7));
  ASSERT_EQ(space.size(), 128);
  expectMasksConsistent(space);
  for (int o = 0; o < 7; ++o) {
    EXPECT_EQ(space.stateMask(o, 0).count(), 64);
    EXPECT_EQ(space.stateMask(o, 1).count(), 64);
  }
}

TEST(HypothesisSpace, AllCombinationsExceptRemovesExactlyTheExcluded) {
  Scene scene = lotsScene(4);
  const HypothesisSpace full(scene);
  ASSERT_EQ(full.size(), 16);
  scene.hypotheses.generation = HypothesisGeneration::kAllCombinationsExcept;
  scene.hypotheses.excluded.push_back(
      {{"o2", "free"}, {"o0", "taken"}, {"o3", "taken"}, {"o1", "free"}});  // any order
  const HypothesisSpace space(scene);
  ASSERT_EQ(space.size(), 15);
  const std::string removed = "o0=taken,o1=free,o2=free,o3=taken";
  EXPECT_EQ(space.hypothesisIndex(removed), -1);
  ASSERT_GE(full.hypothesisIndex(removed), 0);
  std::vector<std::string> expected;
  for (const auto& n : full.names()) {
    if (n != removed) expected.push_back(n);
  }
  EXPECT_EQ(space.names(), expected);
  for (int h = 0; h < space.size(); ++h) EXPECT_DOUBLE_EQ(space.prior(h), 1.0 / 15.0);
  expectMasksConsistent(space);
  EXPECT_EQ(space.stateMask(0, 1).count(), 7);  // o0 taken: 8 minus the removed one
  EXPECT_EQ(space.stateMask(0, 0).count(), 8);
}

TEST(HypothesisSpace, AllCombinationsExceptUnknownNamesGiveFieldPath) {
  Scene scene = lotsScene(2);
  scene.hypotheses.generation = HypothesisGeneration::kAllCombinationsExcept;
  scene.hypotheses.excluded.push_back({{"o0", "free"}, {"o1", "free"}});
  scene.hypotheses.excluded.push_back({{"o0", "free"}, {"ghost", "free"}});
  EXPECT_EQ(thrownField([&] { HypothesisSpace s(scene); }), "hypotheses.excluded[1][1].object");
  scene.hypotheses.excluded[1] = {{"o0", "free"}, {"o1", "gone"}};
  EXPECT_EQ(thrownField([&] { HypothesisSpace s(scene); }), "hypotheses.excluded[1][1].state");
  scene.hypotheses.excluded[1] = {{"o0", "free"}};
  EXPECT_EQ(thrownField([&] { HypothesisSpace s(scene); }), "hypotheses.excluded[1]");
  // Excluding every combination leaves nothing.
  scene.hypotheses.excluded = {{{"o0", "free"}, {"o1", "free"}},
                               {{"o0", "free"}, {"o1", "taken"}},
                               {{"o0", "taken"}, {"o1", "free"}},
                               {{"o0", "taken"}, {"o1", "taken"}}};
  EXPECT_EQ(thrownField([&] { HypothesisSpace s(scene); }), "hypotheses");
}

TEST(HypothesisSpace, ExactlyOnePresent) {
  Scene scene = objectsScene({{"absent", "present"}, {"present", "absent"}, {"absent", "present"}});
  scene.hypotheses.generation = HypothesisGeneration::kExactlyOnePresent;
  const HypothesisSpace space(scene);
  ASSERT_EQ(space.size(), 3);
  EXPECT_EQ(space.names(), (std::vector<std::string>{"o0=present", "o1=present", "o2=present"}));
  for (int h = 0; h < 3; ++h) {
    EXPECT_DOUBLE_EQ(space.prior(h), 1.0 / 3.0);
    for (int o = 0; o < 3; ++o) {
      EXPECT_EQ(space.stateName(o, space.stateOf(h, o)), h == o ? "present" : "absent");
    }
  }
  expectMasksConsistent(space);

  scene.hypotheses.present_state = "here";
  EXPECT_EQ(thrownField([&] { HypothesisSpace s(scene); }), "hypotheses.present_state");
  scene.hypotheses.present_state = "present";
  scene.hypotheses.absent_state = "gone";
  EXPECT_EQ(thrownField([&] { HypothesisSpace s(scene); }), "hypotheses.absent_state");
}

Scene explicitScene(const std::vector<double>& priors) {
  Scene scene = objectsScene({{"open", "closed"}, {"open", "closed"}});
  scene.hypotheses.generation = HypothesisGeneration::kExplicit;
  const char* st[][2] = {{"open", "open"}, {"closed", "open"}, {"closed", "closed"}};
  for (std::size_t i = 0; i < priors.size(); ++i) {
    scene.hypotheses.explicit_hypotheses.push_back(
        HypothesisSpec{"h" + std::to_string(i), {{"o1", st[i][1]}, {"o0", st[i][0]}}, priors[i]});
  }
  return scene;
}

TEST(HypothesisSpace, ExplicitWithPriorsIsNormalised) {
  const HypothesisSpace space(explicitScene({2.0, 1.0, 1.0}));
  ASSERT_EQ(space.size(), 3);
  EXPECT_EQ(space.names(), (std::vector<std::string>{"h0", "h1", "h2"}));
  EXPECT_NEAR(space.prior(0), 0.5, 1e-12);
  EXPECT_NEAR(space.prior(1), 0.25, 1e-12);
  EXPECT_NEAR(space.prior(2), 0.25, 1e-12);
  EXPECT_EQ(space.stateName(0, space.stateOf(1, 0)), "closed");
  EXPECT_EQ(space.stateName(1, space.stateOf(1, 1)), "open");
  EXPECT_EQ(space.stateMask(0, 1).indices(), (std::vector<int>{1, 2}));
  EXPECT_EQ(space.stateMask(1, 1).indices(), (std::vector<int>{2}));
  EXPECT_NEAR(space.probability(space.stateMask(0, 1)), 0.5, 1e-12);
  expectMasksConsistent(space);
}

TEST(HypothesisSpace, ExplicitWithoutPriorsIsUniform) {
  const HypothesisSpace space(explicitScene({0.0, 0.0, 0.0}));
  ASSERT_EQ(space.size(), 3);
  for (int h = 0; h < 3; ++h) EXPECT_NEAR(space.prior(h), 1.0 / 3.0, 1e-12);
}

TEST(HypothesisSpace, ExplicitErrorsNameTheField) {
  Scene scene = explicitScene({0.5, 0.5});
  scene.hypotheses.explicit_hypotheses[1].states[0].object = "ghost";
  EXPECT_EQ(thrownField([&] { HypothesisSpace s(scene); }), "hypotheses.explicit[1].states[0].object");
  scene = explicitScene({0.5, 0.5});
  scene.hypotheses.explicit_hypotheses[0].states[1].state = "ajar";
  EXPECT_EQ(thrownField([&] { HypothesisSpace s(scene); }), "hypotheses.explicit[0].states[1].state");
  scene = explicitScene({0.5, 0.5});
  scene.hypotheses.explicit_hypotheses[1].states.pop_back();
  EXPECT_EQ(thrownField([&] { HypothesisSpace s(scene); }), "hypotheses.explicit[1].states");
  scene = explicitScene({0.5, 0.5});
  scene.hypotheses.explicit_hypotheses[1].name = "h0";
  EXPECT_EQ(thrownField([&] { HypothesisSpace s(scene); }), "hypotheses");
  scene = explicitScene({});
  EXPECT_EQ(thrownField([&] { HypothesisSpace s(scene); }), "hypotheses");
}

TEST(HypothesisSpace, TooManyCombinationsFailsFast) {
  // 20 binary objects: 2^20 > kMaxGeneratedHypotheses. Must throw before generating anything.
  static_assert((std::size_t{1} << 20) > limits::kMaxGeneratedHypotheses);
  const Scene scene = lotsScene(20);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(thrownField([&] { HypothesisSpace s(scene); }), "hypotheses");
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(seconds, 0.5);
  Scene except = scene;
  except.hypotheses.generation = HypothesisGeneration::kAllCombinationsExcept;
  EXPECT_EQ(thrownField([&] { HypothesisSpace s(except); }), "hypotheses");
  // The error names the limit it hit.
  try {
    HypothesisSpace s(lotsScene(17));
    ADD_FAILURE() << "2^17 hypotheses accepted";
  } catch (const InvalidInputError& e) {
    EXPECT_STREQ(e.what(), "hypotheses: all combinations of the objects' states give 131072 "
                           "hypotheses, more than 65536 (limit max_generated_hypotheses)");
  }
  // 16 binary objects: exactly 65536 generated hypotheses are allowed (the explicit list stays
  // at 4096, max_explicit_hypotheses), 17 are not.
  static_assert(limits::kMaxGeneratedHypotheses == 65536 && limits::kMaxHypotheses == 4096);
  EXPECT_EQ(HypothesisSpace(lotsScene(16)).size(), 65536);
}

TEST(HypothesisSpace, GoalMaskForms) {
  Scene scene = objectsScene({{"open", "closed"}, {"open", "closed"}});
  Goal g;
  g.all_hypotheses = true;
  scene.goals = {g};
  g.all_hypotheses = false;
  g.hypotheses = {"o0=closed,o1=open", "o0=open,o1=open"};
  scene.goals.push_back(g);
  g.hypotheses.clear();
  g.when = {{"o1", "closed"}};
  scene.goals.push_back(g);
  g.when = {{"o1", "closed"}, {"o0", "open"}};
  scene.goals.push_back(g);
  g.when.clear();  // no tag at all: no conditions, every hypothesis
  scene.goals.push_back(g);
  const HypothesisSpace space(scene);
  ASSERT_EQ(space.size(), 4);
  EXPECT_EQ(space.goalMask(scene, 0), space.all());
  EXPECT_EQ(space.goalMask(scene, 1).indices(), (std::vector<int>{0, 2}));
  EXPECT_EQ(space.goalMask(scene, 2), space.stateMask(1, 1));
  EXPECT_EQ(space.goalMask(scene, 2).indices(), (std::vector<int>{1, 3}));
  EXPECT_EQ(space.goalMask(scene, 3).indices(), (std::vector<int>{1}));
  EXPECT_EQ(space.goalMask(scene, 4), space.all());
}

TEST(HypothesisSpace, GoalMaskErrorsNameTheField) {
  Scene scene = objectsScene({{"open", "closed"}, {"open", "closed"}});
  Goal ok;
  ok.all_hypotheses = true;
  Goal g;
  g.hypotheses = {"o0=open,o1=open", "nonsense"};
  scene.goals = {ok, g};
  const HypothesisSpace space(scene);
  EXPECT_EQ(thrownField([&] { (void)space.goalMask(scene, 1); }), "goals[1].hypotheses[1]");
  scene.goals[1].hypotheses.clear();
  scene.goals[1].when = {{"o0", "open"}, {"ghost", "open"}};
  EXPECT_EQ(thrownField([&] { (void)space.goalMask(scene, 1); }), "goals[1].when[1].object");
  scene.goals[1].when = {{"o1", "ajar"}};
  EXPECT_EQ(thrownField([&] { (void)space.goalMask(scene, 1); }), "goals[1].when[0].state");
  // Contradictory conditions select nothing.
  scene.goals[1].when = {{"o1", "open"}, {"o1", "closed"}};
  EXPECT_EQ(thrownField([&] { (void)space.goalMask(scene, 1); }), "goals[1]");
  EXPECT_EQ(space.goalMask(scene, 0), space.all());
}

}  // namespace
}  // namespace pto::core
