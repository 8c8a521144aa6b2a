#include "pto/io/path_tree_conversion.h"

#include <string>
#include <vector>

#include "pto/core/base/field_path.h"
#include "pto/io/json_message.h"
#include "pto/io/repeated_fields.h"

namespace pto::io {
namespace {

namespace pb = pto::v1;
using core::fieldItem;
using internal::doubles;
using internal::ints;
using internal::setDoubles;
using internal::unknownEnum;

void toProto(const core::Configuration& q, pb::Configuration* out) {
  setDoubles(q, out->mutable_values());
}

pb::PathTreeNode::Kind toProto(core::PathTreeNodeKind kind) {
  switch (kind) {
    case core::PathTreeNodeKind::kStart:
      return pb::PathTreeNode::START;
    case core::PathTreeNodeKind::kObservation:
      return pb::PathTreeNode::OBSERVATION;
    case core::PathTreeNodeKind::kGoal:
      return pb::PathTreeNode::GOAL;
    case core::PathTreeNodeKind::kUnsolved:
      return pb::PathTreeNode::UNSOLVED;
  }
  return pb::PathTreeNode::KIND_UNSPECIFIED;
}

core::PathTreeNodeKind fromProto(pb::PathTreeNode::Kind kind, const std::string& field) {
  switch (kind) {
    case pb::PathTreeNode::START:
      return core::PathTreeNodeKind::kStart;
    case pb::PathTreeNode::OBSERVATION:
      return core::PathTreeNodeKind::kObservation;
    case pb::PathTreeNode::GOAL:
      return core::PathTreeNodeKind::kGoal;
    case pb::PathTreeNode::UNSOLVED:
      return core::PathTreeNodeKind::kUnsolved;
    default:
      unknownEnum(field, kind);
  }
}

template <typename Repeated>
std::vector<core::Configuration> configurations(const Repeated& qs) {
  std::vector<core::Configuration> out;
  out.reserve(static_cast<std::size_t>(qs.size()));
  for (const pb::Configuration& q : qs) out.push_back(doubles(q.values()));
  return out;
}

}  // namespace

pb::PathTree pathTreeToProto(const core::PathTree& tree) {
  pb::PathTree proto;
  for (const std::string& name : tree.hypothesis_names) proto.add_hypothesis_names(name);
  setDoubles(tree.priors, proto.mutable_priors());
  for (const core::PathTreeNode& node : tree.nodes) {
    pb::PathTreeNode* n = proto.add_nodes();
    n->set_kind(toProto(node.kind));
    toProto(node.configuration, n->mutable_configuration());
    n->mutable_belief()->Add(node.belief.begin(), node.belief.end());
    n->set_probability(node.probability);
    n->set_parent(node.parent);
    for (const core::ObservedState& seen : node.outcome) {
      pb::ObservedState* o = n->add_outcome();
      o->set_object(seen.object);
      o->set_state(seen.state);
    }
    for (const core::Configuration& q : node.path) toProto(q, n->add_path());
    n->set_path_cost(node.path_cost);
    n->mutable_children()->Add(node.children.begin(), node.children.end());
  }
  for (const core::HypothesisTrajectory& t : tree.trajectories) {
    pb::HypothesisTrajectory* p = proto.add_trajectories();
    p->set_hypothesis(t.hypothesis);
    p->set_name(t.name);
    p->set_solved(t.solved);
    p->set_cost(t.cost);
    p->set_leaf(t.leaf);
    for (const core::Configuration& q : t.waypoints) toProto(q, p->add_waypoints());
  }
  proto.set_expected_cost(tree.expected_cost);
  proto.set_solved_probability(tree.solved_probability);
  return proto;
}

core::PathTree pathTreeFromProto(const pb::PathTree& proto) {
  core::PathTree tree;
  tree.hypothesis_names.assign(proto.hypothesis_names().begin(), proto.hypothesis_names().end());
  tree.priors = doubles(proto.priors());
  for (int i = 0; i < proto.nodes_size(); ++i) {
    const pb::PathTreeNode& n = proto.nodes(i);
    core::PathTreeNode& node = tree.nodes.emplace_back();
    node.kind = fromProto(n.kind(), fieldItem("nodes", i) + ".kind");
    node.configuration = doubles(n.configuration().values());
    node.belief = ints(n.belief());
    node.probability = n.probability();
    node.parent = n.parent();
    for (const pb::ObservedState& o : n.outcome()) node.outcome.push_back({o.object(), o.state()});
    node.path = configurations(n.path());
    node.path_cost = n.path_cost();
    node.children = ints(n.children());
  }
  for (const pb::HypothesisTrajectory& p : proto.trajectories()) {
    core::HypothesisTrajectory& t = tree.trajectories.emplace_back();
    t.hypothesis = p.hypothesis();
    t.name = p.name();
    t.solved = p.solved();
    t.cost = p.cost();
    t.leaf = p.leaf();
    t.waypoints = configurations(p.waypoints());
  }
  tree.expected_cost = proto.expected_cost();
  tree.solved_probability = proto.solved_probability();
  return tree;
}

std::string pathTreeToJson(const core::PathTree& tree) {
  return messageToJson(pathTreeToProto(tree));
}

}  // namespace pto::io
