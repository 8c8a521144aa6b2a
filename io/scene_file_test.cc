#include "pto/io/scene_file.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>
#include <vector>

#include <gtest/gtest.h>

#include "pto/core/base/errors.h"
#include "pto/core/base/limits.h"
#include "pto/io/scene_proto_file.h"

namespace pto::io {
namespace {

using core::InvalidInputError;

// A small valid scene; tests splice one bad piece into it.
std::string sceneJson(const std::string& robot_extra = "", const std::string& start = "[0, 0, 0]",
                      const std::string& top_extra = "") {
  return R"({
  "id": "small",
  "robot": {
    "kind": "SE2",
    "footprint": {"disk": {"radius": 0.2}},
    "bounds": {"x_min": -2, "x_max": 2, "y_min": -2, "y_max": 2})" +
         robot_extra + R"(
  },
  "obstacles": [{"box": {"size": {"x": 0.5, "y": 0.5, "z": 1}},
                 "pose": {"position": {"x": 1, "y": 1, "z": 0.5}}}],
  "objects": [{"id": "door", "states": [
      {"name": "open"},
      {"name": "closed", "solids": [{"box": {"size": {"x": 0.8, "y": 0.1, "z": 1}},
                                     "pose": {"position": {"x": 0, "y": 1, "z": 0.5}}}]}]}],
  "start": )" +
         start + R"(,
  "goals": [{"pose": {"configuration": [1.5, -1.5, 0]}, "all_hypotheses": true}])" +
         top_extra + R"(
})";
}

// The field of the InvalidInputError `f` throws, and its message in `message`.
template <typename F>
std::string failedField(F f, std::string* message = nullptr) {
  try {
    f();
  } catch (const InvalidInputError& e) {
    if (message != nullptr) *message = e.what();
    return e.field();
  }
  return "(no error)";
}

std::string parseField(const std::string& json, std::string* message = nullptr) {
  return failedField([&] { (void)parseSceneJson(json, "test.json"); }, message);
}

class TempFile {
 public:
  explicit TempFile(const std::string& contents)
      : path_(std::filesystem::temp_directory_path() /
              ("pto_scene_file_test_" + std::to_string(::testing::UnitTest::GetInstance()
                                                             ->random_seed()) +
               "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".json")) {
    std::ofstream(path_) << contents;
  }
  ~TempFile() { std::filesystem::remove(path_); }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;

  [[nodiscard]] std::string path() const { return path_.string(); }

 private:
  std::filesystem::path path_;
};

TEST(SceneFile, ParsesValidScene) {
  const core::Scene scene = parseSceneJson(sceneJson(), "test.json");
  EXPECT_EQ(scene.id, "small");
  EXPECT_EQ(scene.robot.kind, core::RobotKind::kSE2);
  EXPECT_EQ(scene.robot.footprint.radius, 0.2);
  EXPECT_EQ(scene.robot.footprint.height, core::Footprint{}.height);  // absent: the default
  ASSERT_EQ(scene.objects.size(), 1u);
  EXPECT_FALSE(scene.objects[0].probe.has_value());
  EXPECT_EQ(scene.goals[0].position_tolerance, core::Goal{}.position_tolerance);
}

TEST(SceneFile, LoadsFileFromDisk) {
  const TempFile file(sceneJson());
  EXPECT_EQ(loadSceneFile(file.path()).id, "small");
}

TEST(SceneFile, WrittenSceneReadsBack) {
  const core::Scene scene = parseSceneJson(sceneJson(), "test.json");
  const core::Scene again = parseSceneJson(sceneToJson(scene), "written");
  EXPECT_EQ(again.start, scene.start);
  EXPECT_EQ(again.robot.bounds.x_max, scene.robot.bounds.x_max);
  EXPECT_EQ(again.objects[0].states[1].solids[0].shape.size,
            scene.objects[0].states[1].solids[0].shape.size);
}

TEST(SceneFile, RejectsMissingFile) {
  std::string message;
  EXPECT_EQ(failedField([] { (void)loadSceneFile("/nonexistent/scene.json"); }, &message), "path");
  EXPECT_NE(message.find("/nonexistent/scene.json"), std::string::npos) << message;
}

TEST(SceneFile, RejectsDirectory) {
  EXPECT_EQ(failedField([] {
              (void)loadSceneFile(std::filesystem::temp_directory_path().string());
            }),
            "path");
}

TEST(SceneFile, RejectsMalformedJsonNamingOrigin) {
  std::string message;
  const std::string json = sceneJson();
  EXPECT_EQ(parseField(json.substr(0, json.size() / 2), &message), "<json>");
  EXPECT_NE(message.find("test.json"), std::string::npos) << message;
}

TEST(SceneFile, RejectsMalformedFileNamingThePath) {
  const TempFile file("{\"id\": \"x\",, }");
  std::string message;
  EXPECT_EQ(failedField([&] { (void)loadSceneFile(file.path()); }, &message), "<json>");
  EXPECT_NE(message.find(file.path()), std::string::npos) << message;
}

TEST(SceneFile, RejectsEmptyText) { EXPECT_EQ(parseField(""), "<json>"); }

TEST(SceneFile, RejectsWrongTypeNamingTheField) {
  EXPECT_EQ(parseField(sceneJson(R"(, "camera": {"width": "wide"})")), "robot.camera.width");
  EXPECT_EQ(parseField(sceneJson(R"(, "camera": {"width": 22.5})")), "robot.camera.width");
  EXPECT_EQ(parseField(sceneJson("", R"({"x": 1})")), "start");
  EXPECT_EQ(parseField(R"({"goals": [{}, {"pose": {"configuration": {"x": 1}}}]})"),
            "goals[1].pose.configuration");
  EXPECT_EQ(parseField(R"({"robot": []})"), "robot");
  EXPECT_EQ(parseField(R"({"robot": {"camera": [1]}})"), "robot.camera");
}

TEST(SceneFile, RejectsUnknownFieldNamingIt) {
  EXPECT_EQ(parseField(sceneJson(R"(, "colour": "red")")), "robot.colour");
  EXPECT_EQ(parseField(sceneJson("", "[0, 0, 0]", R"(, "extra": 1)")), "extra");
  EXPECT_EQ(parseField(sceneJson(R"(, "camera": {"mount": {"position": {"w": 1}}})")),
            "robot.camera.mount.position.w");
}

TEST(SceneFile, RejectsUnknownEnumName) {
  EXPECT_EQ(parseField(R"({"robot": {"kind": "TANK"}})"), "robot.kind");
}

TEST(SceneFile, RejectsUnknownEnumNumber) {
  const std::string json = sceneJson();
  const std::string with_number =
      std::string(json).replace(json.find("\"SE2\""), std::string("\"SE2\"").size(), "17");
  EXPECT_EQ(parseField(with_number), "robot.kind");
}

TEST(SceneFile, RejectsTwoShapesInOneSolid) {
  EXPECT_EQ(parseField(R"({"obstacles": [{"box": {}, "sphere": {}}]})"), "obstacles[0]");
}

// protobuf's JSON parser accepts "NaN" and "Infinity" for doubles: validation must catch them.
TEST(SceneFile, RejectsNanStringThroughValidation) {
  std::string message;
  EXPECT_EQ(parseField(sceneJson("", R"([0, "NaN", 0])"), &message), "start[1]");
  EXPECT_NE(message.find("finite"), std::string::npos) << message;
}

TEST(SceneFile, RejectsInfinityStringThroughValidation) {
  EXPECT_EQ(parseField(sceneJson(R"(, "camera": {"far": "Infinity"})")), "robot.camera.far");
  EXPECT_EQ(parseField(sceneJson(R"(, "camera": {"mount": {"yaw": "-Infinity"}})")),
            "robot.camera.mount.yaw");
}

TEST(SceneFile, RejectsInvalidSceneThroughValidation) {
  EXPECT_EQ(parseField(sceneJson("", "[3, 0, 0]")), "start[0]");
  EXPECT_EQ(parseField(sceneJson(R"(, "turning_radius": 1, "footprint": {"box": {}}, "kind": 9)")),
            "robot.kind");
}

// ----- Files a scene file names (robot.arm.urdf_file) --------------------------------------------

// A two-joint arm on a box base: configurations have 3 + 2 coordinates.
constexpr const char* kTwoJointUrdf = R"(<?xml version="1.0"?>
<robot name="two_joints">
  <link name="base_link">
    <collision><origin xyz="0 0 0.15"/><geometry><box size="0.4 0.3 0.3"/></geometry></collision>
  </link>
  <link name="upper"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="camera_link"/>
  <joint name="shoulder" type="revolute">
    <parent link="base_link"/><child link="upper"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="camera_link"/>
    <origin xyz="0 0 0.4"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/>
  </joint>
</robot>
)";

std::string armSceneJson(const std::string& urdf_file) {
  return R"({
  "id": "arm",
  "robot": {
    "kind": "MOBILE_MANIPULATOR",
    "arm": {"urdf_file": ")" +
         urdf_file + R"(", "camera_link": "camera_link", "joint_weights": [0.5, 0.25]},
    "bounds": {"x_min": -2, "x_max": 2, "y_min": -2, "y_max": 2}
  },
  "objects": [{"id": "door", "states": [
      {"name": "open"},
      {"name": "closed", "solids": [{"box": {"size": {"x": 0.8, "y": 0.1, "z": 1}},
                                     "pose": {"position": {"x": 0, "y": 1, "z": 0.5}}}]}]}],
  "start": [0, 0, 0, 0.5, -1.0],
  "goals": [{"pose": {"configuration": [1.5, -1.5, 0, 0, 0]}, "all_hypotheses": true}]
})";
}

// A directory of its own per test, removed with everything in it.
class TempDir {
 public:
  TempDir()
      : path_(std::filesystem::temp_directory_path() /
              ("pto_scene_file_test_" +
               std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
               ::testing::UnitTest::GetInstance()->current_test_info()->name())) {
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  // Writes `contents` to `relative` (creating its directories); returns the file's path.
  std::string write(const std::string& relative, const std::string& contents) const {
    const std::filesystem::path file = path_ / relative;
    std::filesystem::create_directories(file.parent_path());
    std::ofstream(file, std::ios::binary) << contents;
    return file.string();
  }

 private:
  std::filesystem::path path_;
};

TEST(SceneFile, ReadsUrdfFileRelativeToTheSceneFile) {
  const TempDir dir;
  dir.write("robots/two.urdf", kTwoJointUrdf);
  const std::string scene_path = dir.write("scenes/arm.json", armSceneJson("../robots/two.urdf"));

  const pto::v1::Scene proto = loadSceneProtoFile(scene_path);
  EXPECT_EQ(proto.robot().arm().urdf(), kTwoJointUrdf);
  EXPECT_TRUE(proto.robot().arm().urdf_file().empty());

  const core::Scene scene = loadSceneFile(scene_path);  // converted and validated
  EXPECT_EQ(scene.robot.kind, core::RobotKind::kMobileManipulator);
  EXPECT_EQ(scene.robot.arm.urdf, kTwoJointUrdf);
  EXPECT_EQ(scene.robot.arm.camera_link, "camera_link");
  EXPECT_EQ(scene.robot.arm.joint_weights, (std::vector<double>{0.5, 0.25}));
  EXPECT_EQ(scene.start, (std::vector<double>{0, 0, 0, 0.5, -1.0}));
}

TEST(SceneFile, ReadsUrdfFileBesideTheSceneFile) {
  const TempDir dir;
  dir.write("two.urdf", kTwoJointUrdf);
  EXPECT_EQ(loadSceneFile(dir.write("arm.json", armSceneJson("two.urdf"))).robot.arm.urdf,
            kTwoJointUrdf);
}

TEST(SceneFile, RejectsMissingUrdfFileNamingTheFieldAndThePath) {
  const TempDir dir;
  const std::string scene_path = dir.write("arm.json", armSceneJson("robots/none.urdf"));
  for (const bool proto_only : {false, true}) {
    std::string message;
    EXPECT_EQ(failedField(
                  [&] {
                    if (proto_only) {
                      (void)loadSceneProtoFile(scene_path);
                    } else {
                      (void)loadSceneFile(scene_path);
                    }
                  },
                  &message),
              "robot.arm.urdf_file");
    EXPECT_NE(message.find("robots/none.urdf"), std::string::npos) << message;
  }
}

// armSceneJson naming the sphere file `spheres_file` too.
std::string armSceneWithSpheresJson(const std::string& urdf_file, const std::string& spheres_file) {
  std::string json = armSceneJson(urdf_file);
  const std::string arm = "\"arm\": {";
  json.insert(json.find(arm), "\"spheres\": {\"file\": \"" + spheres_file + "\"},\n    ");
  return json;
}

TEST(SceneFile, ReadsSphereFileRelativeToTheSceneFile) {
  const TempDir dir;
  dir.write("robots/two.urdf", kTwoJointUrdf);
  dir.write("robots/two_spheres.json", R"({"collision_spheres": {
      "upper": [{"center": [0, 0, 0.01], "radius": 0.06}],
      "base_link": [{"center": [0.1, 0, 0.15], "radius": 0.3},
                    {"center": [-0.1, 0, 0.15], "radius": 0.3}]}})");
  const std::string scene_path = dir.write(
      "scenes/arm.json", armSceneWithSpheresJson("../robots/two.urdf", "../robots/two_spheres.json"));
  const pto::v1::Scene proto = loadSceneProtoFile(scene_path);
  EXPECT_TRUE(proto.robot().spheres().file().empty());
  const core::Scene scene = loadSceneFile(scene_path);  // converted and validated
  ASSERT_EQ(scene.robot.spheres.size(), 2U);
  EXPECT_EQ(scene.robot.spheres[0].link, "base_link");  // links in name order
  ASSERT_EQ(scene.robot.spheres[0].spheres.size(), 2U);
  EXPECT_EQ(scene.robot.spheres[0].spheres[1].centre, Eigen::Vector3d(-0.1, 0, 0.15));
  EXPECT_EQ(scene.robot.spheres[0].spheres[1].radius, 0.3);
  EXPECT_EQ(scene.robot.spheres[1].link, "upper");
  EXPECT_EQ(scene.robot.spheres[1].spheres[0].centre, Eigen::Vector3d(0, 0, 0.01));
}

TEST(SceneFile, RejectsBadSphereFilesNamingTheFieldAndWhereInTheFile) {
  const TempDir dir;
  dir.write("two.urdf", kTwoJointUrdf);
  std::string many = R"({"collision_spheres": {"upper": [)";
  for (std::size_t i = 0; i <= core::limits::kMaxRobotSpheres; ++i) {
    many += std::string(i == 0 ? "" : ",") + R"({"center": [0, 0, 0], "radius": 0.05})";
  }
  many += "]}}";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "cannot read"},  // no file
      {"{not json", "not a valid sphere file"},
      {R"({"spheres": {}})", "spheres: unknown key"},
      {R"({"collision_spheres": []})", "collision_spheres: required"},
      {R"({"collision_spheres": {"upper": {"center": [0, 0, 0]}}})", "collision_spheres.upper:"},
      {R"({"collision_spheres": {"upper": [{"center": [0, 0], "radius": 1}]}})",
       "collision_spheres.upper[0].center"},
      {R"({"collision_spheres": {"upper": [{"center": [0, 0, 0], "radius": "1"}]}})",
       "collision_spheres.upper[0].radius"},
      {R"({"collision_spheres": {"upper": [{"center": [0, 0, 0], "radius": 1, "r": 2}]}})",
       "collision_spheres.upper[0].r: unknown key"},
      {many, "(limit max_robot_spheres)"},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const std::string name = "spheres" + std::to_string(i) + ".json";
    if (!cases[i].first.empty()) dir.write(name, cases[i].first);
    const std::string scene_path =
        dir.write("arm" + std::to_string(i) + ".json", armSceneWithSpheresJson("two.urdf", name));
    std::string message;
    EXPECT_EQ(failedField([&] { (void)loadSceneProtoFile(scene_path); }, &message),
              "robot.spheres.file")
        << i;
    EXPECT_NE(message.find(cases[i].second), std::string::npos) << i << ": " << message;
  }
}

TEST(SceneFile, RejectsUrdfFileThatIsADirectory) {
  const TempDir dir;
  dir.write("robots/placeholder", "");
  const std::string scene_path = dir.write("arm.json", armSceneJson("robots"));
  EXPECT_EQ(failedField([&] { (void)loadSceneFile(scene_path); }), "robot.arm.urdf_file");
}

// JSON text that is not a file (a request) has no directory: its file names are not read.
TEST(SceneFile, ParsedTextReadsNoUrdfFile) {
  EXPECT_EQ(parseField(armSceneJson("/etc/hostname")), "robot.arm.urdf_file");
  EXPECT_EQ(parseSceneProtoJson(armSceneJson("x.urdf"), "request").robot().arm().urdf_file(),
            "x.urdf");
}

TEST(SceneFile, RejectsMobileManipulatorWithoutUrdf) {
  std::string message;
  EXPECT_EQ(parseField(armSceneJson(""), &message), "robot.arm.urdf");  // urdf_file "": unset
  EXPECT_NE(message.find("required"), std::string::npos) << message;
}

}  // namespace
}  // namespace pto::io
