#include "pto/io/start_knowledge_conversion.h"

#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

namespace pto::io {
namespace {

core::StartKnowledge sampleKnowledge() {
  core::StartKnowledge k;
  k.start = core::Configuration{1.5, -2.0, 0.25};
  k.possible_hypotheses = {"a_open,b_open", "a_open,b_closed"};
  k.known_states = {{"door_a", "open"}};
  k.priors = {{"a_open,b_closed", 0.7}, {"a_open,b_open", 0.3}};  // sorted by name
  return k;
}

TEST(StartKnowledgeConversion, RoundTripsCoreToProtoToCore) {
  const core::StartKnowledge k = sampleKnowledge();
  pto::v1::PlanOverrides overrides;
  overrides.set_seed(7);  // untouched
  startKnowledgeToProto(k, overrides);
  EXPECT_EQ(overrides.seed(), 7u);
  EXPECT_TRUE(startKnowledgeFromProto(overrides) == k);
}

TEST(StartKnowledgeConversion, RoundTripsProtoToCoreToProto) {
  pto::v1::PlanOverrides overrides;
  overrides.mutable_start()->add_values(0.5);
  overrides.mutable_start()->add_values(3.0);
  overrides.add_possible_hypotheses("h1");
  (*overrides.mutable_priors())["z"] = 0.1;
  (*overrides.mutable_priors())["h1"] = 0.9;
  auto* known = overrides.add_known_states();
  known->set_object("box");
  known->set_state("absent");
  pto::v1::PlanOverrides back;
  startKnowledgeToProto(startKnowledgeFromProto(overrides), back);
  EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(overrides, back))
      << back.DebugString();
}

TEST(StartKnowledgeConversion, UnsetFieldsGiveEmptyKnowledge) {
  const core::StartKnowledge k = startKnowledgeFromProto(pto::v1::PlanOverrides{});
  EXPECT_TRUE(k.empty());
  EXPECT_FALSE(k.start.has_value());
  // A start with no values is set (and fails validation for its dimension later), not unset.
  pto::v1::PlanOverrides empty_start;
  empty_start.mutable_start();
  EXPECT_TRUE(startKnowledgeFromProto(empty_start).start.has_value());
}

TEST(StartKnowledgeConversion, PriorsComeSortedByName) {
  pto::v1::PlanOverrides overrides;
  for (const char* name : {"m", "a", "z", "c"}) (*overrides.mutable_priors())[name] = 1.0;
  const auto priors = startKnowledgeFromProto(overrides).priors;
  ASSERT_EQ(priors.size(), 4u);
  EXPECT_EQ(priors[0].first, "a");
  EXPECT_EQ(priors[1].first, "c");
  EXPECT_EQ(priors[2].first, "m");
  EXPECT_EQ(priors[3].first, "z");
}

}  // namespace
}  // namespace pto::io
