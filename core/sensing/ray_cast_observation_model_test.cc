#include "pto/core/sensing/ray_cast_observation_model.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "pto/core/testing/test_scenes.h"

namespace pto::core {
namespace {

using Eigen::Vector3d;
using Seen = std::vector<std::pair<int, int>>;

using testing::cameraScene;
using testing::door;
using testing::item;

/// An object without geometry observed at one probe point (probe_resolution 1 uses the probe's
/// centre), so that it hides nothing.
UncertainObject pointItem(const std::string& id, const Vector3d& at) {
  return testing::probeItem(id, at, 0.01);
}

/// Checks that `classes` partition all hypotheses, and that each class' `seen` list is exactly
/// the (object, state) of the objects seen in each of its hypotheses according to `visible`.
void expectPartition(const HypothesisSpace& hyps, const std::vector<HypothesisSet>& visible,
                     const std::vector<OutcomeClass>& classes) {
  HypothesisSet covered(hyps.size());
  std::set<Seen> outcomes;
  for (const auto& c : classes) {
    EXPECT_FALSE(c.hypotheses.empty());
    EXPECT_FALSE(c.hypotheses.intersects(covered)) << "classes overlap";
    covered |= c.hypotheses;
    EXPECT_TRUE(outcomes.insert(c.seen).second) << "two classes with the same outcome";
    EXPECT_TRUE(std::is_sorted(c.seen.begin(), c.seen.end()));
    c.hypotheses.forEach([&](int h) {
      Seen expected;
      for (int o = 0; o < hyps.objectCount(); ++o) {
        if (visible[o].test(h)) expected.emplace_back(o, hyps.stateOf(h, o));
      }
      EXPECT_EQ(c.seen, expected) << "hypothesis " << hyps.name(h);
    });
  }
  EXPECT_EQ(covered, hyps.all());
}

/// The class whose outcome is `seen`, or nullptr.
const OutcomeClass* classWith(const std::vector<OutcomeClass>& classes, const Seen& seen) {
  for (const auto& c : classes) {
    if (c.seen == seen) return &c;
  }
  return nullptr;
}

TEST(RayCastObservationModel, ObjectStraightAheadIsSeenInEveryState) {
  Scene scene = cameraScene();
  scene.objects.push_back(item("cup", 2.0, 0.0));
  const HypothesisSpace hyps(scene);
  RayCastObservationModel model(scene, hyps);
  const auto vis = model.visibility(0, 0, 0);
  ASSERT_EQ(vis.size(), 1U);
  // Seen present where present, and seen absent (its probe region is empty) where absent.
  EXPECT_EQ(vis[0], hyps.all());
  const auto classes = model.observe(0, 0, 0);
  ASSERT_EQ(classes.size(), 2U);
  expectPartition(hyps, vis, classes);
  const OutcomeClass* present = classWith(classes, {{0, 1}});
  const OutcomeClass* absent = classWith(classes, {{0, 0}});
  ASSERT_NE(present, nullptr);
  ASSERT_NE(absent, nullptr);
  EXPECT_EQ(present->hypotheses, hyps.stateMask(0, 1));
  EXPECT_EQ(absent->hypotheses, hyps.stateMask(0, 0));
  // Turned round, the robot sees nothing: uninformative.
  EXPECT_TRUE(model.visibility(0, 0, M_PI)[0].empty());
  EXPECT_TRUE(model.observe(0, 0, M_PI).empty());
}

TEST(RayCastObservationModel, StaticWallHides) {
  Scene scene = cameraScene();
  scene.objects.push_back(item("cup", 2.0, 0.0));
  scene.obstacles.push_back(testing::box(1.0, 0.0, 0.5, 0.05, 2.0, 1.0));
  const HypothesisSpace hyps(scene);
  RayCastObservationModel model(scene, hyps);
  EXPECT_TRUE(model.visibility(0, 0, 0)[0].empty());
  EXPECT_TRUE(model.observe(0, 0, 0).empty());
  // From beside the wall's end it is seen.
  EXPECT_EQ(model.visibility(0.5, 1.6, -M_PI / 6)[0], hyps.all());
  // A wall too low to cover the line of sight (z in [0, 0.2]) hides nothing.
  scene.obstacles[0] = testing::box(1.0, 0.0, 0.1, 0.05, 2.0, 0.2);
  RayCastObservationModel low(scene, hyps);
  EXPECT_EQ(low.visibility(0, 0, 0)[0], hyps.all());
}

TEST(RayCastObservationModel, HorizontalFieldOfView) {
  // Half fov 30 degrees; one probe point, so the test is exact.
  Scene scene = cameraScene();
  scene.robot.camera.probe_resolution = 1;
  scene.objects.push_back(pointItem("in", Vector3d(2.0, 2.0 * std::tan(0.95 * M_PI / 6), 0.4)));
  scene.objects.push_back(pointItem("out", Vector3d(2.0, -2.0 * std::tan(1.05 * M_PI / 6), 0.4)));
  const HypothesisSpace hyps(scene);
  RayCastObservationModel model(scene, hyps);
  auto vis = model.visibility(0, 0, 0);
  EXPECT_EQ(vis[0], hyps.all());
  EXPECT_TRUE(vis[1].empty());
  // Turning towards "out" by 10 degrees brings it in and pushes "in" out.
  vis = model.visibility(0, 0, -M_PI / 18);
  EXPECT_TRUE(vis[0].empty());
  EXPECT_EQ(vis[1], hyps.all());
}

TEST(RayCastObservationModel, VerticalFieldOfViewFollowsTheAspect) {
  // Square image: vertical half fov 30 degrees too. Half-height image: tan halves.
  Scene scene = cameraScene();
  scene.robot.camera.probe_resolution = 1;
  const double z_off = 2.0 * std::tan(M_PI / 6) * 0.75;  // inside square, outside half-height
  scene.objects.push_back(pointItem("high", Vector3d(2.0, 0.0, 0.4 + z_off)));
  const HypothesisSpace hyps(scene);
  EXPECT_EQ(RayCastObservationModel(scene, hyps).visibility(0, 0, 0)[0], hyps.all());
  scene.robot.camera.height = 112;
  EXPECT_TRUE(RayCastObservationModel(scene, hyps).visibility(0, 0, 0)[0].empty());
}

TEST(RayCastObservationModel, FarAndNearPlanesOnDepthAlongTheOpticalAxis) {
  Scene scene = cameraScene();
  scene.robot.camera.probe_resolution = 1;
  // Depth 4.8 < far, but 5.46 m away: seen (the far plane is a plane, not a sphere).
  scene.objects.push_back(pointItem("oblique", Vector3d(4.8, 2.6, 0.4)));
  scene.objects.push_back(pointItem("beyond", Vector3d(5.1, 0.0, 0.4)));
  scene.objects.push_back(pointItem("close", Vector3d(0.05, 0.0, 0.4)));
  scene.objects.push_back(pointItem("inside", Vector3d(4.95, 0.0, 0.4)));
  const HypothesisSpace hyps(scene);
  RayCastObservationModel model(scene, hyps);
  const auto vis = model.visibility(0, 0, 0);
  EXPECT_EQ(vis[0], hyps.all());
  EXPECT_TRUE(vis[1].empty());
  EXPECT_TRUE(vis[2].empty());
  EXPECT_EQ(vis[3], hyps.all());
  // Backing off 0.1 m brings "close" past the near plane and pushes "inside" past the far one.
  const auto back = model.visibility(-0.1, 0, 0);
  EXPECT_FALSE(back[2].empty());
  EXPECT_TRUE(back[3].empty());
}

TEST(RayCastObservationModel, ClosedDoorHidesExactlyWhereClosed) {
  Scene scene = cameraScene();
  scene.objects.push_back(door("door", 1.0, 0.0, 1.0));
  scene.objects.push_back(item("cup", 2.0, 0.0));
  const HypothesisSpace hyps(scene);
  ASSERT_EQ(hyps.size(), 4);
  RayCastObservationModel model(scene, hyps);
  const auto vis = model.visibility(0, 0, 0);
  // The door is seen in every hypothesis (its own slab never hides it); the cup only where the
  // door is open, whether or not the cup is there.
  EXPECT_EQ(vis[0], hyps.all());
  EXPECT_EQ(vis[1], hyps.stateMask(0, 0));
  const auto classes = model.observe(0, 0, 0);
  expectPartition(hyps, vis, classes);
  ASSERT_EQ(classes.size(), 3U);
  const OutcomeClass* closed = classWith(classes, {{0, 1}});
  ASSERT_NE(closed, nullptr);
  EXPECT_EQ(closed->hypotheses, hyps.stateMask(0, 1));
  const OutcomeClass* open_present = classWith(classes, {{0, 0}, {1, 1}});
  ASSERT_NE(open_present, nullptr);
  EXPECT_EQ(open_present->hypotheses, hyps.stateMask(0, 0) & hyps.stateMask(1, 1));
  const OutcomeClass* open_absent = classWith(classes, {{0, 0}, {1, 0}});
  ASSERT_NE(open_absent, nullptr);
  EXPECT_EQ(open_absent->hypotheses, hyps.stateMask(0, 0) & hyps.stateMask(1, 0));
  // A door off to the side hides nothing, in any state.
  scene.objects[0] = door("door", 1.0, 1.5, 1.0);
  RayCastObservationModel side(scene, hyps);
  EXPECT_EQ(side.visibility(0, 0, 0)[1], hyps.all());
}

TEST(RayCastObservationModel, TwoObjectsInViewAreBothSeen) {
  Scene scene = cameraScene();
  scene.objects.push_back(item("a", 2.0, 0.5));
  scene.objects.push_back(item("b", 3.0, -0.5));
  const HypothesisSpace hyps(scene);
  RayCastObservationModel model(scene, hyps);
  const auto vis = model.visibility(0, 0, 0);
  EXPECT_EQ(vis[0], hyps.all());
  EXPECT_EQ(vis[1], hyps.all());
  const auto classes = model.observe(0, 0, 0);
  ASSERT_EQ(classes.size(), 4U);  // every hypothesis told apart
  expectPartition(hyps, vis, classes);
  for (const auto& c : classes) {
    EXPECT_EQ(c.hypotheses.count(), 1);
    EXPECT_EQ(c.seen.size(), 2U);
  }
}

TEST(RayCastObservationModel, ObjectHidesAnotherOnlyWherePresent) {
  // "front" stands in the line of sight of "back"; when present it hides it.
  Scene scene = cameraScene();
  UncertainObject front = item("front", 1.5, 0.0);
  front.states[1].solids[0] = testing::box(1.5, 0.0, 0.4, 0.2, 0.6, 0.6);
  scene.objects.push_back(front);
  scene.objects.push_back(item("back", 3.0, 0.0));
  const HypothesisSpace hyps(scene);
  RayCastObservationModel model(scene, hyps);
  const auto vis = model.visibility(0, 0, 0);
  EXPECT_EQ(vis[0], hyps.all());
  EXPECT_EQ(vis[1], hyps.stateMask(0, 0));
  expectPartition(hyps, vis, model.observe(0, 0, 0));
}

TEST(RayCastObservationModel, AbsentObjectIsObservedThroughItsProbe) {
  // An object with no geometry in one state, and a probe: seen as absent where absent.
  Scene scene = cameraScene();
  UncertainObject box_item = item("parcel", 2.0, 0.0);
  box_item.probe = testing::box(2.0, 0.0, 0.3, 0.4, 0.4, 0.2);
  scene.objects.push_back(box_item);
  // And one with no geometry at all in any state (only its probe): seen in every hypothesis.
  UncertainObject light;
  light.id = "light";
  light.states = {ObjectState{"on", {}}, ObjectState{"off", {}}};
  light.probe = testing::box(2.0, 1.0, 0.4, 0.1, 0.1, 0.1);
  scene.objects.push_back(light);
  const HypothesisSpace hyps(scene);
  RayCastObservationModel model(scene, hyps);
  // The probe grid spans 90% of the probe box.
  const auto& probes = model.probePoints(0);
  ASSERT_EQ(probes.size(), 27U);
  for (const auto& p : probes) {
    EXPECT_LE(std::fabs(p.x() - 2.0), 0.18 + 1e-12);
    EXPECT_LE(std::fabs(p.y()), 0.18 + 1e-12);
    EXPECT_LE(std::fabs(p.z() - 0.3), 0.09 + 1e-12);
  }
  EXPECT_NEAR(probes.front().x(), 1.82, 1e-12);
  EXPECT_NEAR(probes.back().z(), 0.39, 1e-12);
  const auto vis = model.visibility(0, 0, 0);
  EXPECT_EQ(vis[0], hyps.all());
  EXPECT_EQ(vis[1], hyps.all());
  const auto classes = model.observe(0, 0, 0);
  ASSERT_EQ(classes.size(), 4U);
  expectPartition(hyps, vis, classes);
  EXPECT_NE(classWith(classes, {{0, 0}, {1, 1}}), nullptr);  // parcel absent, light off
}

TEST(RayCastObservationModel, ObserveIsEmptyWhenNothingDistinguishes) {
  Scene scene = cameraScene();
  scene.objects.push_back(item("cup", 2.0, 0.0));
  scene.hypotheses.generation = HypothesisGeneration::kExplicit;
  scene.hypotheses.explicit_hypotheses = {HypothesisSpec{"only", {{"cup", "present"}}, 0.0}};
  const HypothesisSpace one(scene);
  RayCastObservationModel model(scene, one);
  EXPECT_EQ(model.visibility(0, 0, 0)[0], one.all());  // seen, but a single outcome
  EXPECT_TRUE(model.observe(0, 0, 0).empty());
}

TEST(RayCastObservationModel, CameraMountIsHonoured) {
  Scene scene = cameraScene();
  scene.robot.camera.mount.position = Vector3d(0.3, 0.1, 0.4);
  scene.robot.camera.mount.yaw = M_PI / 2;  // looking left
  scene.objects.push_back(item("left", 0.3, 2.0));
  scene.objects.push_back(item("ahead", 2.0, 0.0));
  const HypothesisSpace hyps(scene);
  RayCastObservationModel model(scene, hyps);
  const Eigen::Isometry3d cam = model.cameraPose(1.0, 2.0, M_PI / 2);
  EXPECT_TRUE(cam.translation().isApprox(Vector3d(1.0 - 0.1, 2.0 + 0.3, 0.4), 1e-12));
  EXPECT_TRUE((cam.linear() * Vector3d::UnitX()).isApprox(Vector3d(-1, 0, 0), 1e-12));
  const auto vis = model.visibility(0, 0, 0);
  EXPECT_EQ(vis[0], hyps.all());
  EXPECT_TRUE(vis[1].empty());
}

// --- Brute force -----------------------------------------------------------------------------

/// A scene with statics and four objects (3 x 2 x 2 x 2 = 24 hypotheses) of every shape that
/// hide one another in various hypotheses.
Scene clutteredScene() {
  Scene scene = cameraScene();
  scene.robot.camera.probe_resolution = 2;
  scene.obstacles.push_back(testing::box(1.2, -0.9, 0.5, 0.3, 0.3, 1.0));
  scene.obstacles.push_back(testing::box(4.0, 0.0, 0.5, 0.1, 6.0, 1.0));
  Solid pillar;
  pillar.shape.type = ShapeType::kCylinder;
  pillar.shape.radius = 0.15;
  pillar.shape.length = 1.0;
  pillar.pose.position = Vector3d(2.0, 1.2, 0.5);
  scene.obstacles.push_back(pillar);
  UncertainObject d;
  d.id = "door";
  d.states = {ObjectState{"open", {}},
              ObjectState{"closed", {testing::box(1.5, 0.0, 0.5, 0.1, 1.2, 1.0)}},
              ObjectState{"half", {testing::box(1.5, 0.4, 0.5, 0.1, 0.4, 1.0, 0.3)}}};
  scene.objects.push_back(d);
  UncertainObject b = item("crate", 2.5, 0.2, 0.3);
  b.states[1].solids[0] = testing::box(2.5, 0.2, 0.3, 0.3, 0.3, 0.6, 0.5);
  scene.objects.push_back(b);
  UncertainObject c;
  c.id = "barrel";
  Solid left = pillar, right = pillar;
  left.pose.position = Vector3d(2.5, -1.0, 0.4);
  left.shape.length = 0.8;
  right.pose.position = Vector3d(2.9, -0.5, 0.4);
  right.shape.length = 0.8;
  c.states = {ObjectState{"left", {left}}, ObjectState{"right", {right}}};
  scene.objects.push_back(c);
  UncertainObject ball;
  ball.id = "ball";
  Solid s;
  s.shape.type = ShapeType::kSphere;
  s.shape.radius = 0.2;
  s.pose.position = Vector3d(0.9, 0.6, 0.4);
  ball.states = {ObjectState{"absent", {}}, ObjectState{"present", {s}}};
  ball.probe = testing::box(0.9, 0.6, 0.4, 0.3, 0.3, 0.3);
  scene.objects.push_back(ball);
  return scene;
}

/// Per object, the hypotheses in which some probe point is in the frustum and its line of sight
/// crosses no static solid and no solid of another object's state in that hypothesis.
std::vector<HypothesisSet> bruteForceVisibility(const Scene& scene, const HypothesisSpace& hyps,
                                                const RayCastObservationModel& model, double x,
                                                double y, double yaw) {
  const Camera& cam = scene.robot.camera;
  Eigen::Isometry3d robot = Eigen::Isometry3d::Identity();
  robot.translation() = Vector3d(x, y, 0.0);
  robot.linear() = Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Isometry3d camera = robot * cam.mount.isometry();
  const Vector3d eye = camera.translation();
  const double tan_h = std::tan(0.5 * cam.horizontal_fov_deg * M_PI / 180.0);
  const double tan_v = tan_h * cam.height / cam.width;
  std::vector<HypothesisSet> out(hyps.objectCount(), HypothesisSet(hyps.size()));
  for (int h = 0; h < hyps.size(); ++h) {
    for (int o = 0; o < hyps.objectCount(); ++o) {
      RayCaster world(scene.obstacles);
      for (int other = 0; other < hyps.objectCount(); ++other) {
        if (other == o) continue;
        for (const auto& solid : scene.objects[other].states[hyps.stateOf(h, other)].solids) {
          world.add(solid);
        }
      }
      for (const Vector3d& p : model.probePoints(o)) {
        const Vector3d d = p - eye;
        const double depth = d.dot(camera.linear().col(0));
        const double right = d.dot(camera.linear().col(1));
        const double up = d.dot(camera.linear().col(2));
        if (depth < cam.near || depth > cam.far) continue;
        if (std::fabs(right) > depth * tan_h || std::fabs(up) > depth * tan_v) continue;
        if (world.anyBlocks(eye, p)) continue;
        out[o].set(h);
        break;
      }
    }
  }
  return out;
}

TEST(RayCastObservationModel, VisibilityMatchesBruteForceOnRandomPoses) {
  const Scene scene = clutteredScene();
  const HypothesisSpace hyps(scene);
  ASSERT_EQ(hyps.size(), 24);
  RayCastObservationModel model(scene, hyps);
  RayCastObservationModel twin(scene, hyps);
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> ux(-1.5, 1.0), uy(-2.0, 2.0), uyaw(-1.2, 1.2);
  int partial = 0, informative = 0;
  for (int i = 0; i < 300; ++i) {
    const double x = ux(rng), y = uy(rng), yaw = i % 10 == 0 ? uyaw(rng) + M_PI : uyaw(rng);
    const auto vis = model.visibility(x, y, yaw);
    const auto expected = bruteForceVisibility(scene, hyps, model, x, y, yaw);
    ASSERT_EQ(vis.size(), expected.size());
    for (int o = 0; o < hyps.objectCount(); ++o) {
      EXPECT_EQ(vis[o], expected[o]) << "object " << hyps.objectId(o) << " from (" << x << ", "
                                     << y << ", " << yaw << ")";
      partial += !vis[o].empty() && vis[o] != hyps.all();
    }
    // The outcome depends only on the pose: same answer twice, and from another instance.
    const auto classes = model.observe(x, y, yaw);
    const auto again = model.observe(x, y, yaw);
    const auto other = twin.observe(x, y, yaw);
    ASSERT_EQ(classes.size(), again.size());
    ASSERT_EQ(classes.size(), other.size());
    for (std::size_t k = 0; k < classes.size(); ++k) {
      EXPECT_EQ(classes[k].hypotheses, again[k].hypotheses);
      EXPECT_EQ(classes[k].seen, again[k].seen);
      EXPECT_EQ(classes[k].hypotheses, other[k].hypotheses);
      EXPECT_EQ(classes[k].seen, other[k].seen);
    }
    if (!classes.empty()) {
      ++informative;
      expectPartition(hyps, expected, classes);
    } else {
      // Empty: every hypothesis has the same outcome.
      Seen first;
      for (int o = 0; o < hyps.objectCount(); ++o) {
        if (expected[o].test(0)) first.emplace_back(o, hyps.stateOf(0, o));
      }
      for (int h = 1; h < hyps.size(); ++h) {
        Seen seen;
        for (int o = 0; o < hyps.objectCount(); ++o) {
          if (expected[o].test(h)) seen.emplace_back(o, hyps.stateOf(h, o));
        }
        EXPECT_EQ(seen, first) << "observe() empty but hypotheses differ";
      }
    }
  }
  // The poses exercise occlusion by objects and informative observations.
  EXPECT_GT(partial, 30);
  EXPECT_GT(informative, 100);
}

// --- Range sensors, several sensors, see-through solids ----------------------------------------

using testing::cameraSensor;
using testing::rangeSensor;

// Probe points at the objects' centres (resolution 1), 2 m range: a point is seen in every
// direction up to 2 m (Euclidean, from the sensor at height 0.4), not beyond, not within
// min_range.
TEST(RayCastObservationModel, RangeSensorSeesAllAroundWithinItsRange) {
  Scene scene = cameraScene();
  scene.robot.sensors = {rangeSensor("lidar", 2.0, 0.5)};
  scene.objects.push_back(pointItem("east", Vector3d(1.9, 0.0, 0.4)));
  scene.objects.push_back(pointItem("behind", Vector3d(-1.2, -1.2, 0.4)));  // 1.70 m
  scene.objects.push_back(pointItem("far", Vector3d(0.0, 2.1, 0.4)));
  scene.objects.push_back(pointItem("above", Vector3d(0.0, -1.0, 2.1)));    // 1.97 m
  scene.objects.push_back(pointItem("close", Vector3d(0.3, 0.3, 0.4)));     // 0.42 m
  const HypothesisSpace hyps(scene);
  RayCastObservationModel model(scene, hyps);
  const auto vis = model.visibility(0, 0, 0.7);  // the yaw does not matter
  EXPECT_EQ(vis[0], hyps.all());
  EXPECT_EQ(vis[1], hyps.all());
  EXPECT_TRUE(vis[2].empty());
  EXPECT_EQ(vis[3], hyps.all());
  EXPECT_TRUE(vis[4].empty());
  EXPECT_EQ(model.visibility(0, 0, -2.0), vis);
  // Moved 0.2 m north, the far one comes into range and the one above goes out of it.
  const auto moved = model.visibility(0, 0.2, 0);
  EXPECT_EQ(moved[2], hyps.all());
  EXPECT_TRUE(moved[3].empty());
}

TEST(RayCastObservationModel, RangeSensorIsHiddenByWallsButNotByGlass) {
  Scene scene = cameraScene();
  scene.robot.sensors = {rangeSensor("lidar", 3.0)};
  scene.objects.push_back(item("cup", -2.0, 0.0));
  scene.obstacles.push_back(testing::box(-1.0, 0.0, 0.5, 0.05, 2.0, 1.0));
  const HypothesisSpace hyps(scene);
  EXPECT_TRUE(RayCastObservationModel(scene, hyps).visibility(0, 0, 0)[0].empty());
  scene.obstacles[0].occludes = false;  // a glass partition
  EXPECT_EQ(RayCastObservationModel(scene, hyps).visibility(0, 0, 0)[0], hyps.all());
}

// An object's see-through state solid (a glass door) hides nothing behind it; an occluding one
// (a wooden door) hides exactly where it is closed.
TEST(RayCastObservationModel, SeeThroughObjectSolidsHideNothing) {
  Scene scene = cameraScene();
  scene.objects.push_back(door("door", 1.0, 0.0, 1.0));
  scene.objects.push_back(item("cup", 2.0, 0.0));
  const HypothesisSpace hyps(scene);
  const HypothesisSet closed = hyps.stateMask(0, 1);
  HypothesisSet open_only = hyps.all();
  open_only.subtract(closed);
  EXPECT_EQ(RayCastObservationModel(scene, hyps).visibility(0, 0, 0)[1], open_only);
  for (Solid& solid : scene.objects[0].states[1].solids) solid.occludes = false;
  const auto vis = RayCastObservationModel(scene, hyps).visibility(0, 0, 0);
  EXPECT_EQ(vis[1], hyps.all());
  EXPECT_EQ(vis[0], hyps.all());  // the glass door itself is still observed
}

// Two cameras back to back: what either sees, the robot sees; the classes are those of the union.
TEST(RayCastObservationModel, SeveralSensorsSeeTheUnion) {
  Scene scene = cameraScene();
  Camera rear = scene.robot.camera;
  rear.mount.yaw = M_PI;
  scene.robot.sensors = {cameraSensor("front", scene.robot.camera), cameraSensor("rear", rear)};
  scene.objects.push_back(item("ahead", 2.0, 0.0));
  scene.objects.push_back(item("behind", -2.0, 0.0));
  const HypothesisSpace hyps(scene);
  RayCastObservationModel both(scene, hyps);
  EXPECT_EQ(both.sensorCount(), 2);
  const auto vis = both.visibility(0, 0, 0);
  EXPECT_EQ(vis[0], hyps.all());
  EXPECT_EQ(vis[1], hyps.all());
  const auto classes = both.observe(0, 0, 0);
  EXPECT_EQ(classes.size(), 4U);  // every combination told apart
  expectPartition(hyps, vis, classes);
  // Each camera alone sees one object.
  scene.robot.sensors.pop_back();
  const auto front = RayCastObservationModel(scene, hyps).visibility(0, 0, 0);
  EXPECT_EQ(front[0], hyps.all());
  EXPECT_TRUE(front[1].empty());
  EXPECT_EQ(RayCastObservationModel(scene, hyps).observe(0, 0, 0).size(), 2U);
}

/// Independent oracle for several sensors (cameras and range sensors): per hypothesis and
/// object, any sensor with any probe point in reach and a line of sight past every occluding
/// static solid and occluding solid of another object's state in that hypothesis.
std::vector<HypothesisSet> bruteForceSensors(const Scene& scene, const HypothesisSpace& hyps,
                                             const RayCastObservationModel& model, double x,
                                             double y, double yaw) {
  std::vector<HypothesisSet> out(hyps.objectCount(), HypothesisSet(hyps.size()));
  for (const Sensor& sensor : scene.robot.sensors) {
    const Eigen::Isometry3d pose = planarPose(x, y, yaw) * sensor.mount().isometry();
    const Vector3d eye = pose.translation();
    for (int h = 0; h < hyps.size(); ++h) {
      for (int o = 0; o < hyps.objectCount(); ++o) {
        RayCaster world;
        for (const Solid& solid : scene.obstacles) {
          if (solid.occludes) world.add(solid);
        }
        for (int other = 0; other < hyps.objectCount(); ++other) {
          if (other == o) continue;
          for (const auto& solid : scene.objects[other].states[hyps.stateOf(h, other)].solids) {
            if (solid.occludes) world.add(solid);
          }
        }
        for (const Vector3d& p : model.probePoints(o)) {
          const Vector3d d = p - eye;
          if (sensor.type == SensorType::kRange) {
            if (d.norm() < sensor.range.min_range || d.norm() > sensor.range.max_range) continue;
          } else {
            const Camera& cam = sensor.camera;
            const double tan_h = std::tan(0.5 * cam.horizontal_fov_deg * M_PI / 180.0);
            const double tan_v = tan_h * cam.height / cam.width;
            const double depth = d.dot(pose.linear().col(0));
            if (depth < cam.near || depth > cam.far) continue;
            if (std::fabs(d.dot(pose.linear().col(1))) > depth * tan_h) continue;
            if (std::fabs(d.dot(pose.linear().col(2))) > depth * tan_v) continue;
          }
          if (world.anyBlocks(eye, p)) continue;
          out[o].set(h);
          break;
        }
      }
    }
  }
  return out;
}

// The cluttered scene seen by a front camera, a range sensor off the robot's centre and a rear
// camera, with a static pillar and the crate made of glass.
TEST(RayCastObservationModel, SeveralSensorsMatchBruteForceOnRandomPoses) {
  Scene scene = clutteredScene();
  Camera rear = scene.robot.camera;
  rear.mount.yaw = M_PI;
  rear.mount.position = Vector3d(-0.1, 0.0, 0.5);
  Sensor lidar = rangeSensor("lidar", 1.6, 0.2);
  lidar.range.mount.position = Vector3d(0.1, 0.05, 0.3);
  lidar.range.probe_resolution = 2;
  scene.robot.sensors = {cameraSensor("front", scene.robot.camera), lidar,
                         cameraSensor("rear", rear)};
  scene.obstacles[2].occludes = false;
  for (Solid& solid : scene.objects[1].states[1].solids) solid.occludes = false;
  const HypothesisSpace hyps(scene);
  RayCastObservationModel model(scene, hyps);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> ux(-1.5, 3.5), uy(-2.0, 2.0), uyaw(-M_PI, M_PI);
  int partial = 0, informative = 0;
  for (int i = 0; i < 200; ++i) {
    const double x = ux(rng), y = uy(rng), yaw = uyaw(rng);
    const auto vis = model.visibility(x, y, yaw);
    const auto expected = bruteForceSensors(scene, hyps, model, x, y, yaw);
    for (int o = 0; o < hyps.objectCount(); ++o) {
      EXPECT_EQ(vis[o], expected[o]) << "object " << hyps.objectId(o) << " from (" << x << ", "
                                     << y << ", " << yaw << ")";
      partial += !vis[o].empty() && vis[o] != hyps.all();
    }
    const auto classes = model.observe(x, y, yaw);
    if (!classes.empty()) {
      ++informative;
      expectPartition(hyps, expected, classes);
    }
  }
  EXPECT_GT(partial, 20);
  EXPECT_GT(informative, 80);
}

}  // namespace
}  // namespace pto::core
