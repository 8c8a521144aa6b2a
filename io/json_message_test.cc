#include "pto/io/json_message.h"

#include <string>

#include <gtest/gtest.h>

#include "pto/core/base/errors.h"
#include "pto/v1/path_tree.pb.h"
#include "pto/v1/scene.pb.h"

namespace pto::io {
namespace {

TEST(JsonMessage, StylesPrintDefaultsAndLinesAsAsked) {
  pto::v1::PathTree tree;
  tree.add_hypothesis_names("only");
  const std::string every = messageToJson(tree);
  EXPECT_NE(every.find("\"expected_cost\": 0"), std::string::npos) << every;
  EXPECT_NE(every.find('\n'), std::string::npos);
  const std::string line = messageToJson(tree, JsonStyle{false, false});
  EXPECT_EQ(line, R"({"hypothesis_names":["only"]})");
}

TEST(JsonMessage, ParseNamesTheFieldOriginAndWhat) {
  pto::v1::Scene scene;
  try {
    parseJsonMessage(R"({"robot": {"camera": {"width": "wide"}}})", "a.json", "scene", &scene);
    FAIL() << "no error";
  } catch (const core::InvalidInputError& e) {
    EXPECT_EQ(e.field(), "robot.camera.width");
    EXPECT_NE(std::string(e.what()).find("a.json: not a valid scene: "), std::string::npos)
        << e.what();
  }
  pto::v1::PathTree tree;
  try {
    parseJsonMessage(R"({"nodes": [{"bogus": 1}]})", "t.json", "path tree", &tree);
    FAIL() << "no error";
  } catch (const core::InvalidInputError& e) {
    EXPECT_EQ(e.field(), "nodes[0].bogus");
    EXPECT_NE(std::string(e.what()).find("t.json: not a valid path tree: "), std::string::npos);
  }
}

TEST(JsonMessage, SyntaxErrorNamesNoField) {
  pto::v1::Scene scene;
  try {
    parseJsonMessage("{\"robot\": ", "a.json", "scene", &scene);
    FAIL() << "no error";
  } catch (const core::InvalidInputError& e) {
    EXPECT_EQ(e.field(), "<json>");
  }
}

}  // namespace
}  // namespace pto::io
