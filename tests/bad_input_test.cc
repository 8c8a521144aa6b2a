// Bad input through the server's entry points: every case is rejected with a clear error naming
// the field, quickly and without a crash. Backs the table in docs/bad-inputs.md; keep them in step.

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include "pto/core/base/errors.h"
#include "pto/core/planning/problem.h"
#include "pto/io/scene_conversion.h"
#include "pto/io/scene_file.h"
#include "pto/io/scene_proto_file.h"
#include "pto/server/in_memory_scene_registry.h"
#include "pto/server/plan_request.h"
#include "pto/v1/planner_service.pb.h"
#include "server_process.h"

namespace pto::server {
namespace {

// Every rejection must come back within this.
constexpr double kMaxSeconds = 5.0;

v1::Scene doors() { return io::loadSceneProtoFile(PTO_SOURCE_DIR "/scenes/doors.json"); }

std::string toJson(const v1::Scene& scene) {
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  std::string out;
  EXPECT_TRUE(google::protobuf::util::MessageToJsonString(scene, &out, options).ok());
  return out;
}

// The InvalidInputError's text when `body` throws one (a failure otherwise), after checking the
// time it took.
std::string rejection(const std::function<void()>& body) {
  const auto start = std::chrono::steady_clock::now();
  std::string what = "(accepted)";
  try {
    body();
  } catch (const core::InvalidInputError& e) {
    what = e.what();
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(seconds, kMaxSeconds) << what;
  return what;
}

// As a scene file: JSON text through parseSceneJson, then Problem::create.
std::string jsonRejection(const std::string& json) {
  return rejection([&] { (void)core::Problem::create(io::parseSceneJson(json, "bad.json")); });
}

// As gRPC delivers it: the binary wire form, parsed, converted and compiled.
std::string wireRejection(const v1::Scene& scene) {
  return rejection([&] {
    v1::Scene parsed;
    ASSERT_TRUE(parsed.ParseFromString(scene.SerializeAsString()));
    (void)core::Problem::create(io::sceneFromProto(parsed));
  });
}

std::string planRejection(const v1::PlanRequest& request) {
  InMemorySceneRegistry registry;
  EXPECT_TRUE(registry.put("doors", doors()).ok());
  ResolvedPlan out;
  const grpc::Status status = resolvePlanRequest(request, registry, {}, std::nullopt, out);
  return std::to_string(status.error_code()) + " " + status.error_message();
}

// Scene text the JSON parser rejects: the field it names (<json> when none), the origin, then
// protobuf's message.
struct JsonCase {
  std::string text;
  std::string error;
};

const std::string kNotAScene = ": bad.json: not a valid scene: ";
const std::string kEndOfString =
    "<json>" + kNotAScene + "Unexpected end of string. Expected a value.\n\n^";

TEST(BadInput, JsonTheParserRejects) {
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  const std::vector<JsonCase> cases = {
      // Malformed.
      {"{\"robot\": ", kEndOfString},
      {"", kEndOfString},
      {"\xff\xfe not text",
       "<json>" + kNotAScene + "Encountered non UTF-8 code points.\n\xFF\xFE not text\n^"},
      {"{\"robot\": {\"bounds\": {\"x_min\": 1e999}}}",
       "<json>" + kNotAScene + "Number exceeds the range of double.\n" +
           "\"bounds\": {\"x_min\": 1e999}}}\n                    ^"},
      // Deeply nested.
      {"{\"robot\": " + deep + "}",
       "robot" + kNotAScene + "robot: Proto field is not repeating, cannot start list."},
      {std::string(100000, '{'),
       "<json>" + kNotAScene + "Expected an object key or }.\n{{{{{{{{{{{{{{{{{{{{{\n ^"},
      // Wrong types.
      {"{\"goals\": 5}",
       "goals" + kNotAScene + "(goals): invalid value 5 for type type.googleapis.com/pto.v1.Goal"},
      {"{\"robot\": {\"camera\": {\"width\": \"wide\"}}}",
       "robot.camera.width" + kNotAScene +
           "(robot.camera.width): invalid value \"wide\" for type TYPE_INT32"},
      {"{\"robot\": {\"camera\": {\"width\": 1.5}}}",
       "robot.camera.width" + kNotAScene +
           "(robot.camera.width): invalid value 1.5 for type TYPE_INT32"},
      {"{\"robot\": {\"camera\": {\"width\": 4294967296}}}",
       "robot.camera.width" + kNotAScene +
           "(robot.camera.width): invalid value 4294967296 for type TYPE_INT32"},
      {"{\"start\": [\"north\"]}",
       "start[0]" + kNotAScene + "(start[0]): invalid value \"north\" for type TYPE_DOUBLE"},
      // Unknown fields and enum names.
      {"{\"bogus\": 1}", "bogus" + kNotAScene + "bogus: Cannot find field."},
      {"{\"robot\": {\"footprint\": {\"disk\": {\"diameter\": 1}}}}",
       "robot.footprint.disk.diameter" + kNotAScene +
           "(robot.footprint.disk) diameter: Cannot find field."},
      {"{\"robot\": {\"kind\": \"HOVERCRAFT\"}}",
       "robot.kind" + kNotAScene +
           "(robot.kind): invalid value \"HOVERCRAFT\" for type "
           "type.googleapis.com/pto.v1.Robot.Kind"},
  };
  for (const JsonCase& c : cases) {
    EXPECT_EQ(jsonRejection(c.text), c.error) << c.text.substr(0, 60);
  }
}

TEST(BadInput, UnknownWireFields) {
  // On the wire, unknown fields are kept aside by the parser and ignored.
  v1::Scene scene = doors();
  scene.GetReflection()->MutableUnknownFields(&scene)->AddVarint(999, 1);
  EXPECT_EQ(wireRejection(scene), "(accepted)");
}

TEST(BadInput, UnknownEnumNumbers) {
  v1::Scene scene = doors();
  scene.mutable_robot()->set_kind(static_cast<v1::Robot::Kind>(99));
  EXPECT_EQ(wireRejection(scene), "robot.kind: unknown enum value 99");
  scene = doors();
  scene.mutable_hypotheses()->set_generation(static_cast<v1::Hypotheses::Generation>(-7));
  EXPECT_EQ(wireRejection(scene), "hypotheses.generation: unknown enum value -7");
}

TEST(BadInput, NonFiniteNumbers) {
  v1::Scene scene = doors();
  scene.mutable_robot()->mutable_bounds()->set_x_min(std::nan(""));
  EXPECT_EQ(jsonRejection(toJson(scene)), "robot.bounds.x_min: must be a finite number, got nan");
  scene = doors();
  scene.mutable_obstacles(0)->mutable_pose()->mutable_position()->set_y(
      std::numeric_limits<double>::infinity());
  EXPECT_EQ(wireRejection(scene), "obstacles[0].pose.position.y: must be a finite number, got inf");
}

TEST(BadInput, NegativeSizes) {
  v1::Scene scene = doors();
  scene.mutable_obstacles(1)->mutable_box()->mutable_size()->set_x(-1.0);
  EXPECT_EQ(jsonRejection(toJson(scene)), "obstacles[1].box.size.x: must be > 0, got -1");
  scene = doors();
  scene.mutable_robot()->mutable_footprint()->mutable_disk()->set_radius(-0.2);
  EXPECT_EQ(wireRejection(scene), "robot.footprint.disk.radius: must be > 0, got -0.2");
  scene = doors();
  scene.mutable_robot()->mutable_camera()->set_width(-224);
  EXPECT_EQ(wireRejection(scene), "robot.camera.width: must be in [1, 4096] (limit max_image_size), got -224");
}

TEST(BadInput, Sensors) {
  v1::Scene scene = doors();
  v1::Sensor* lidar = scene.mutable_robot()->add_sensors();
  lidar->set_name("lidar");
  lidar->mutable_range()->set_max_range(2.0);
  EXPECT_EQ(wireRejection(scene),
            "robot.sensors: robot.camera and robot.sensors are both set: name a single camera in "
            "one of them (robot.camera is the shorthand for one camera)");
  scene.mutable_robot()->clear_camera();
  lidar->mutable_range()->set_max_range(std::numeric_limits<double>::infinity());
  EXPECT_EQ(jsonRejection(toJson(scene)),
            "robot.sensors[0].range.max_range: must be a finite number, got inf");
  lidar->mutable_range()->set_max_range(2.0);
  lidar->mutable_range()->set_min_range(2.0);
  EXPECT_EQ(wireRejection(scene), "robot.sensors[0].range.min_range: must be < max_range (2), got 2");
  lidar->mutable_range()->clear_min_range();
  for (int i = 0; i < 100000; ++i) *scene.mutable_robot()->add_sensors() = *lidar;
  EXPECT_EQ(wireRejection(scene), "robot.sensors: at most 8 sensors (limit max_sensors), got 100001");
  scene.mutable_robot()->mutable_sensors()->DeleteSubrange(1, 100000);
  scene.mutable_robot()->add_sensors()->set_name("lidar");
  EXPECT_EQ(wireRejection(scene), "robot.sensors[1]: a sensor needs a kind: one of camera, range");
  scene.mutable_robot()->mutable_sensors(1)->mutable_range()->set_max_range(1.0);
  EXPECT_EQ(wireRejection(scene), "robot.sensors[1].name: duplicate sensor name 'lidar'");
  scene.mutable_robot()->mutable_sensors(1)->set_name(std::string(200, 's'));
  EXPECT_EQ(wireRejection(scene), "robot.sensors[1].name: must be at most 128 bytes, got 200");
}

TEST(BadInput, RobotSpheres) {
  v1::Scene scene = io::loadSceneProtoFile(PTO_SOURCE_DIR "/scenes/warehouse.json");
  v1::RobotSpheres* spheres = scene.mutable_robot()->mutable_spheres();
  spheres->set_file("robots/panda_spheres.json");
  EXPECT_EQ(wireRejection(scene),
            "robot.spheres.file: names the file 'robots/panda_spheres.json', which only a "
            "scene-file loader (pto CLI, pto-plan) reads; send the spheres themselves in "
            "robot.spheres.links");
  spheres->clear_file();
  v1::LinkSpheres* link = spheres->add_links();
  link->set_link("panda_link9");
  EXPECT_EQ(wireRejection(scene).substr(0, 69),
            "robot.spheres.links[0].link: robot.arm.urdf has no link 'panda_link9'");
  link->set_link("panda_link1");
  v1::CollisionSphere* ball = link->add_spheres();
  ball->mutable_centre()->set_z(-0.11);
  ball->set_radius(-0.1);
  EXPECT_EQ(wireRejection(scene),
            "robot.spheres.links[0].spheres[0].radius: must be > 0, got -0.1");
  ball->set_radius(std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(jsonRejection(toJson(scene)),
            "robot.spheres.links[0].spheres[0].radius: must be a finite number, got nan");
  ball->set_radius(0.1);
  ball->mutable_centre()->set_x(1.0);
  EXPECT_EQ(wireRejection(scene),
            "robot.spheres.links[0].spheres[0].centre: lies outside every collision primitive of "
            "link 'panda_link1' (a sphere's centre must lie inside one)");
  ball->mutable_centre()->set_x(0.0);
  for (int i = 0; i < 100000; ++i) *link->add_spheres() = *ball;
  EXPECT_EQ(wireRejection(scene),
            "robot.spheres: at most 4096 spheres (limit max_robot_spheres), got 100001");
}

TEST(BadInput, HugeArrays) {
  // 2 * 10^4 obstacles as text (3 MB; 10^5 take 3 s, nearly all in protobuf's JSON parser, too
  // slow for sanitizer builds), 10^5 on the wire.
  v1::Scene scene = doors();
  for (int i = 0; i < 20000; ++i) *scene.add_obstacles() = scene.obstacles(0);
  EXPECT_EQ(jsonRejection(toJson(scene)), "obstacles: at most 10000 solids (limit max_solids), got 20007");
  for (int i = 0; i < 80000; ++i) *scene.add_obstacles() = scene.obstacles(0);
  EXPECT_EQ(wireRejection(scene), "obstacles: at most 10000 solids (limit max_solids), got 100007");
  scene = doors();
  for (int i = 0; i < 10000; ++i) *scene.add_goals() = scene.goals(0);
  EXPECT_EQ(wireRejection(scene), "goals: at most 1000 goals (limit max_goals), got 10001");
  scene = doors();
  for (int i = 0; i < 1000000; ++i) scene.add_start(0.0);
  EXPECT_EQ(wireRejection(scene), "start: must have 3 coordinates, got 1000003");
}

TEST(BadInput, TooManyHypotheses) {
  const std::string kTwoToTheTwenty =
      "hypotheses: all combinations of the objects' states give 1048576 hypotheses, more than "
      "65536 (limit max_generated_hypotheses)";
  // 20 objects with 2 states each: 2^20 combinations.
  v1::Scene scene = doors();
  const v1::UncertainObject door = scene.objects(0);
  scene.clear_objects();
  for (int i = 0; i < 20; ++i) {
    v1::UncertainObject* object = scene.add_objects();
    *object = door;
    object->set_id("door_" + std::to_string(i));
  }
  scene.mutable_hypotheses()->set_generation(v1::Hypotheses::ALL_COMBINATIONS);
  for (v1::Goal& goal : *scene.mutable_goals()) {
    goal.clear_when();
    goal.clear_hypotheses();
    goal.set_all_hypotheses(true);
  }
  EXPECT_EQ(wireRejection(scene), kTwoToTheTwenty);
  EXPECT_EQ(jsonRejection(toJson(scene)), kTwoToTheTwenty);
  // 64 objects with 64 states each: 64^64 combinations, far beyond 64 bits.
  scene.clear_objects();
  for (int i = 0; i < 64; ++i) {
    v1::UncertainObject* object = scene.add_objects();
    object->set_id("o" + std::to_string(i));
    v1::Vector3* size = object->mutable_probe()->mutable_box()->mutable_size();
    size->set_x(0.1);
    size->set_y(0.1);
    size->set_z(0.1);
    for (int k = 0; k < 64; ++k) object->add_states()->set_name("s" + std::to_string(k));
  }
  EXPECT_EQ(wireRejection(scene),
            "hypotheses: all combinations of the objects' states give 3.94e+115 hypotheses, more "
            "than 65536 (limit max_generated_hypotheses)");
}

TEST(BadInput, DeeplyNested) {
  // On the wire: a group nested 100000 deep in an unknown field.
  std::string wire;
  for (int i = 0; i < 100000; ++i) wire += '\x0b';  // start group, field 1
  v1::Scene parsed;
  EXPECT_FALSE(parsed.ParseFromString(wire));
}

TEST(BadInput, PlanRequests) {
  v1::PlanRequest request;
  EXPECT_EQ(planRejection(request),
            "3 scene_source: a stored scene (stored.scene_id) or an inline scene (inline_scene) "
            "is required");
  request.mutable_stored()->set_scene_id("doors");
  (*request.mutable_parameters())["no_such_option"] = "1";
  EXPECT_EQ(planRejection(request).substr(0, 80),
            "3 parameters.no_such_option: unknown planner option; known: time_budget, max_ite");
  request.clear_parameters();
  (*request.mutable_parameters())["gamma_factor"] = "NaN";
  EXPECT_EQ(planRejection(request), "3 parameters.gamma_factor: must be finite, got NaN");
  request.clear_parameters();
  request.mutable_overrides()->set_time_budget(-1.0);
  EXPECT_EQ(planRejection(request), "3 overrides.time_budget: must be >= 0, got -1");
  request.clear_overrides();
  // The same rule whichever way the budget is set (a negative one used to mean "no limit").
  (*request.mutable_parameters())["time_budget"] = "-5";
  EXPECT_EQ(planRejection(request), "3 parameters.time_budget: must be >= 0, got -5");
  request.clear_parameters();
  v1::PlanRequest inline_request;
  *inline_request.mutable_inline_scene() = doors();
  inline_request.mutable_inline_scene()->mutable_planner()->set_time_budget(-5);
  EXPECT_EQ(planRejection(inline_request),
            "3 inline_scene.planner.time_budget: must be >= 0, got -5");
  // Client strings have limits.
  request.set_label(std::string(50 << 20, 'l'));
  EXPECT_EQ(planRejection(request), "3 label: must be at most 256 bytes, got 52428800");
  request.clear_label();
  inline_request.mutable_inline_scene()->mutable_planner()->set_time_budget(1);
  inline_request.mutable_inline_scene()->set_description(std::string(5000, 'd'));
  EXPECT_EQ(planRejection(inline_request),
            "3 inline_scene.description: must be at most 4096 bytes, got 5000");
  request.mutable_stored()->set_scene_id("missing");
  EXPECT_EQ(planRejection(request), "5 stored.scene_id: no scene 'missing'");
}

// A scene file over the server's --max-message-mb: refused by gRPC before the service sees it.
TEST(BadInput, OverSizeMessage) {
  namespace fs = std::filesystem;
  const fs::path root = fs::temp_directory_path() / ("pto-bad-input-" + std::to_string(getpid()));
  fs::create_directories(root);
  v1::Scene scene = doors();
  scene.set_description(std::string(std::size_t{3} << 19, 'x'));  // 1.5 MiB
  std::ofstream((root / "big.json").string()) << toJson(scene);
  testing::ServerProcess server({"--listen", "127.0.0.1:0", "--max-message-mb", "1",
                                 "--data-dir", (root / "data").string()},
                                (root / "server.log").string());
  const int port = server.readPort();
  ASSERT_GT(port, 0) << "pto-server did not start";
  const auto start = std::chrono::steady_clock::now();
  const testing::CommandResult put = testing::runCommand(
      {PTO_CLI_BINARY, "--server", "127.0.0.1:" + std::to_string(port), "scene", "put",
       (root / "big.json").string()});
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
            kMaxSeconds);
  EXPECT_EQ(put.exit_code, 3) << put.err;
  EXPECT_EQ(put.err, "pto: scene put " + (root / "big.json").string() +
                         ": RESOURCE_EXHAUSTED: Received message larger than max (1574035 vs. "
                         "1048576)\n");
  server.stop(SIGTERM, std::chrono::milliseconds(10000));
  fs::remove_all(root);
}

}  // namespace
}  // namespace pto::server
