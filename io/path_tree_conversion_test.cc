#include "pto/io/path_tree_conversion.h"

#include <cmath>
#include <functional>
#include <string>

#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include "pto/core/base/errors.h"

namespace pto::io {
namespace {

std::string failedField(const std::function<void()>& f) {
  try {
    f();
  } catch (const core::InvalidInputError& e) {
    return e.field();
  }
  return "(no error)";
}

// ----- Path trees -------------------------------------------------------------------------------

core::PathTree sampleTree() {
  core::PathTree tree;
  tree.hypothesis_names = {"open", "closed"};
  tree.priors = {0.4, 0.6};
  core::PathTreeNode root;
  root.kind = core::PathTreeNodeKind::kStart;
  root.configuration = {0.0, 0.0};
  root.belief = {0, 1};
  root.path = {{0.0, 0.0}};
  root.children = {1};
  core::PathTreeNode look;
  look.kind = core::PathTreeNodeKind::kObservation;
  look.configuration = {2.0, 0.5};
  look.belief = {0, 1};
  look.parent = 0;
  look.path = {{0.0, 0.0}, {2.0, 0.5}};
  look.path_cost = std::hypot(2.0, 0.5);
  look.children = {2, 3};
  core::PathTreeNode goal;
  goal.kind = core::PathTreeNodeKind::kGoal;
  goal.configuration = {8.0, 0.0};
  goal.belief = {0};
  goal.probability = 0.4;
  goal.parent = 1;
  goal.outcome = {{"door", "open"}};
  goal.path = {{2.0, 0.5}, {8.0, 0.0}};
  goal.path_cost = 6.02;
  core::PathTreeNode stuck;
  stuck.kind = core::PathTreeNodeKind::kUnsolved;
  stuck.configuration = {2.0, 0.5};
  stuck.belief = {1};
  stuck.probability = 0.6;
  stuck.parent = 1;
  stuck.outcome = {{"door", "closed"}};
  stuck.path = {{2.0, 0.5}};
  tree.nodes = {root, look, goal, stuck};
  core::HypothesisTrajectory open;
  open.hypothesis = 0;
  open.name = "open";
  open.solved = true;
  open.cost = 8.08;
  open.leaf = 2;
  open.waypoints = {{0.0, 0.0}, {2.0, 0.5}, {8.0, 0.0}};
  core::HypothesisTrajectory closed;
  closed.hypothesis = 1;
  closed.name = "closed";
  closed.cost = 2.06;
  closed.leaf = 3;
  closed.waypoints = {{0.0, 0.0}, {2.0, 0.5}};
  tree.trajectories = {open, closed};
  tree.expected_cost = 0.4 * 8.08 + 0.6 * 2.06;
  tree.solved_probability = 0.4;
  return tree;
}

TEST(PathTreeConversion, RoundTripKeepsEveryField) {
  const core::PathTree tree = sampleTree();
  const core::PathTree back = pathTreeFromProto(pathTreeToProto(tree));
  EXPECT_EQ(back.hypothesis_names, tree.hypothesis_names);
  EXPECT_EQ(back.priors, tree.priors);
  ASSERT_EQ(back.nodes.size(), tree.nodes.size());
  for (std::size_t i = 0; i < tree.nodes.size(); ++i) {
    const core::PathTreeNode& a = tree.nodes[i];
    const core::PathTreeNode& b = back.nodes[i];
    EXPECT_EQ(a.kind, b.kind) << i;
    EXPECT_EQ(a.configuration, b.configuration) << i;
    EXPECT_EQ(a.belief, b.belief) << i;
    EXPECT_EQ(a.probability, b.probability) << i;
    EXPECT_EQ(a.parent, b.parent) << i;
    EXPECT_EQ(a.outcome, b.outcome) << i;
    EXPECT_EQ(a.path, b.path) << i;
    EXPECT_EQ(a.path_cost, b.path_cost) << i;
    EXPECT_EQ(a.children, b.children) << i;
  }
  ASSERT_EQ(back.trajectories.size(), tree.trajectories.size());
  for (std::size_t i = 0; i < tree.trajectories.size(); ++i) {
    const core::HypothesisTrajectory& a = tree.trajectories[i];
    const core::HypothesisTrajectory& b = back.trajectories[i];
    EXPECT_EQ(a.hypothesis, b.hypothesis);
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.solved, b.solved);
    EXPECT_EQ(a.cost, b.cost);
    EXPECT_EQ(a.leaf, b.leaf);
    EXPECT_EQ(a.waypoints, b.waypoints);
  }
  EXPECT_EQ(back.expected_cost, tree.expected_cost);
  EXPECT_EQ(back.solved_probability, tree.solved_probability);
}

TEST(PathTreeConversion, RejectsUnspecifiedNodeKind) {
  pto::v1::PathTree proto = pathTreeToProto(sampleTree());
  proto.mutable_nodes(2)->set_kind(pto::v1::PathTreeNode::KIND_UNSPECIFIED);
  EXPECT_EQ(failedField([&] { (void)pathTreeFromProto(proto); }), "nodes[2].kind");
  proto.mutable_nodes(2)->set_kind(static_cast<pto::v1::PathTreeNode::Kind>(40));
  EXPECT_EQ(failedField([&] { (void)pathTreeFromProto(proto); }), "nodes[2].kind");
}

TEST(PathTreeConversion, JsonUsesProtoNamesAndPrintsDefaults) {
  const std::string json = pathTreeToJson(sampleTree());
  EXPECT_NE(json.find("\"hypothesis_names\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"solved_probability\""), std::string::npos);
  EXPECT_NE(json.find("\"path_cost\": 0"), std::string::npos);  // root: a default, printed
  EXPECT_NE(json.find("\"solved\": false"), std::string::npos);
  EXPECT_NE(json.find("\"kind\": \"OBSERVATION\""), std::string::npos);
  EXPECT_NE(json.find('\n'), std::string::npos);  // pretty-printed
  pto::v1::PathTree parsed;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(json, &parsed).ok());
  EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(parsed,
                                                                 pathTreeToProto(sampleTree())));
}

TEST(PathTreeJson, PrintsSnakeCaseWithDefaults) {
  core::PathTree tree;
  tree.hypothesis_names = {"only"};
  tree.priors = {1.0};
  core::PathTreeNode root;
  root.configuration = {0.0, 0.0, 0.0};
  root.belief = {0};
  tree.nodes.push_back(root);
  const std::string json = pathTreeToJson(tree);
  EXPECT_NE(json.find("\"hypothesis_names\": ["), std::string::npos) << json;
  EXPECT_NE(json.find("\"expected_cost\": 0"), std::string::npos) << json;
  EXPECT_NE(json.find("\"parent\": -1"), std::string::npos) << json;
  EXPECT_NE(json.find("\"kind\": \"START\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"trajectories\": []"), std::string::npos) << json;
}

}  // namespace
}  // namespace pto::io
