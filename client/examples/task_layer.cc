// A robot's task layer using the client library: load a scene file, plan with a time budget,
// take the tree and print the first branch to follow.
//   pto-example-task-layer HOST:PORT scenes/doors.json

#include <fstream>
#include <iostream>
#include <sstream>

#include <google/protobuf/util/json_util.h>

#include "pto/client/pto_client.h"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: " << argv[0] << " HOST:PORT SCENE.json\n";
    return 2;
  }
  std::ifstream file(argv[2]);
  std::stringstream json;
  json << file.rdbuf();
  pto::v1::PlanRequest request;
  if (!file || !google::protobuf::util::JsonStringToMessage(json.str(), request.mutable_inline_scene()).ok()) {
    std::cerr << "cannot read the scene " << argv[2] << "\n";
    return 4;
  }
  request.mutable_overrides()->set_time_budget(3.0);  // seconds
  request.set_label("task-layer-example");

  pto::client::ConnectionOptions options;
  options.target = argv[1];
  pto::client::PtoClient client(options);
  pto::v1::PlanFinal final;
  const grpc::Status status = client.plan(
      request,
      [](const pto::v1::PlanUpdate& update) {
        if (update.has_improvement()) {
          std::cout << "better tree: expected cost " << update.improvement().expected_cost() << "\n";
        }
        return true;  // keep going
      },
      &final);
  if (!status.ok()) {
    std::cerr << "plan failed: " << status.error_message() << "\n";
    return 3;
  }
  if (final.status() != pto::v1::PLAN_STATUS_COMPLETE) {
    std::cerr << "no complete tree: " << pto::v1::PlanStatus_Name(final.status()) << "\n";
    return 1;
  }
  // The first branch: follow the root's single children until the first observation.
  const pto::v1::PathTree& tree = final.tree();
  int node = 0;
  std::cout << "drive through:\n";
  while (true) {
    for (const auto& waypoint : tree.nodes(node).path()) {
      std::cout << "  (" << waypoint.values(0) << ", " << waypoint.values(1) << ")\n";
    }
    if (tree.nodes(node).children_size() != 1) break;
    node = tree.nodes(node).children(0);
  }
  std::cout << "then observe; " << tree.nodes(node).children_size() << " branches follow\n";
  return 0;
}
