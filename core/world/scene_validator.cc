#include "pto/core/world/scene_validator.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>

#include "pto/core/base/errors.h"
#include "pto/core/base/field_path.h"
#include "pto/core/robot/kinematic_chain.h"
#include "pto/core/base/limits.h"

namespace pto::core {
namespace {

using limits::kSumTolerance;

// ----- Field paths and messages -----------------------------------------------------------------

std::string num(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.10g", v);
  return buffer;
}

std::string quoted(const std::string& s) { return "'" + s + "'"; }

[[noreturn]] void fail(const std::string& field, const std::string& message) {
  throw InvalidInputError(field, message);
}

// ----- Numbers ----------------------------------------------------------------------------------

void requireFinite(double v, const std::string& field) {
  if (!std::isfinite(v)) fail(field, "must be a finite number, got " + num(v));
}

void requirePositive(double v, const std::string& field) {
  requireFinite(v, field);
  if (!(v > 0.0)) fail(field, "must be > 0, got " + num(v));
}

void requireNonNegative(double v, const std::string& field) {
  requireFinite(v, field);
  if (!(v >= 0.0)) fail(field, "must be >= 0, got " + num(v));
}

/// `limit`, when given, names the limit behind the range in the error.
void requireIntInRange(int v, int low, int high, const std::string& field,
                       const char* limit = nullptr) {
  if (v < low || v > high) {
    fail(field, "must be in [" + std::to_string(low) + ", " + std::to_string(high) + "]" +
                    (limit ? " " + limits::named(limit) : std::string()) + ", got " +
                    std::to_string(v));
  }
}

/// "at most 64 objects (limit max_objects), got 65"
std::string overCap(std::size_t cap, const std::string& what, const char* limit, std::size_t got) {
  return "at most " + std::to_string(cap) + " " + what + " " + limits::named(limit) + ", got " +
         std::to_string(got);
}

void checkVector3(const Eigen::Vector3d& v, const std::string& path) {
  requireFinite(v.x(), fieldMember(path, "x"));
  requireFinite(v.y(), fieldMember(path, "y"));
  requireFinite(v.z(), fieldMember(path, "z"));
}

void checkPose(const Pose& pose, const std::string& path) {
  checkVector3(pose.position, fieldMember(path, "position"));
  requireFinite(pose.roll, fieldMember(path, "roll"));
  requireFinite(pose.pitch, fieldMember(path, "pitch"));
  requireFinite(pose.yaw, fieldMember(path, "yaw"));
}

void checkShape(const Shape& shape, const std::string& path) {
  switch (shape.type) {
    case ShapeType::kBox: {
      const std::string size = fieldMember(fieldMember(path, "box"), "size");
      requirePositive(shape.size.x(), fieldMember(size, "x"));
      requirePositive(shape.size.y(), fieldMember(size, "y"));
      requirePositive(shape.size.z(), fieldMember(size, "z"));
      return;
    }
    case ShapeType::kCylinder:
      requirePositive(shape.radius, fieldMember(fieldMember(path, "cylinder"), "radius"));
      requirePositive(shape.length, fieldMember(fieldMember(path, "cylinder"), "length"));
      return;
    case ShapeType::kSphere:
      requirePositive(shape.radius, fieldMember(fieldMember(path, "sphere"), "radius"));
      return;
  }
  fail(path, "unknown shape type");
}

// `path` is the camera's own path, e.g. "robot.camera" or "robot.sensors[1].camera".
void checkCamera(const Camera& c, const std::string& path) {
  checkPose(c.mount, fieldMember(path, "mount"));
  const std::string fov = fieldMember(path, "horizontal_fov_deg");
  requireFinite(c.horizontal_fov_deg, fov);
  if (!(c.horizontal_fov_deg > 0.0 && c.horizontal_fov_deg < limits::kMaxHorizontalFovDeg)) {
    fail(fov, "must be in (0, " + num(limits::kMaxHorizontalFovDeg) + ") degrees " +
                  limits::named("max_horizontal_fov_deg") + ", got " + num(c.horizontal_fov_deg));
  }
  requirePositive(c.near, fieldMember(path, "near"));
  requireFinite(c.far, fieldMember(path, "far"));
  if (!(c.far > c.near)) {
    fail(fieldMember(path, "far"), "must be > near (" + num(c.near) + "), got " + num(c.far));
  }
  requireIntInRange(c.width, 1, limits::kMaxImageSize, fieldMember(path, "width"),
                    "max_image_size");
  requireIntInRange(c.height, 1, limits::kMaxImageSize, fieldMember(path, "height"),
                    "max_image_size");
  requireIntInRange(c.min_pixels, 1, c.width * c.height, fieldMember(path, "min_pixels"));
  requireIntInRange(c.probe_resolution, 1, limits::kMaxProbeResolution,
                    fieldMember(path, "probe_resolution"), "max_probe_resolution");
}

// `path` is the range sensor's own path, e.g. "robot.sensors[0].range".
void checkRangeSensor(const RangeSensor& r, const std::string& path) {
  checkPose(r.mount, fieldMember(path, "mount"));
  const std::string max_range = fieldMember(path, "max_range");
  requirePositive(r.max_range, max_range);
  if (r.max_range > limits::kMaxSensorRange) {
    fail(max_range, "must be at most " + num(limits::kMaxSensorRange) + " metres " +
                        limits::named("max_sensor_range") + ", got " + num(r.max_range));
  }
  const std::string min_range = fieldMember(path, "min_range");
  requireNonNegative(r.min_range, min_range);
  if (!(r.min_range < r.max_range)) {
    fail(min_range, "must be < max_range (" + num(r.max_range) + "), got " + num(r.min_range));
  }
  requireIntInRange(r.probe_resolution, 1, limits::kMaxProbeResolution,
                    fieldMember(path, "probe_resolution"), "max_probe_resolution");
}

// `path` is the solid's own path, e.g. "obstacles[3]".
void checkSolid(const Solid& solid, const std::string& path) {
  checkShape(solid.shape, path);
  checkPose(solid.pose, fieldMember(path, "pose"));
}

bool isCar(RobotKind kind) { return kind == RobotKind::kReedsShepp || kind == RobotKind::kDubins; }

// The first `count` link names of the chain, for messages.
std::string someLinkNames(const KinematicChain& chain, int count) {
  std::string out;
  for (int link = 0; link < chain.linkCount() && link < count; ++link) {
    out += (link == 0 ? "" : ", ") + quoted(chain.linkName(link));
  }
  if (chain.linkCount() > count) out += ", ...";
  return out;
}

/// Whether `p` (in a link's frame) lies inside one of the link's collision shapes (within 1e-9 m).
bool insideAPrimitive(const std::vector<KinematicChain::CollisionShape>& shapes,
                      const Eigen::Vector3d& p) {
  constexpr double kSlack = 1e-9;
  for (const auto& cs : shapes) {
    const Eigen::Vector3d q = cs.origin.inverse() * p;
    switch (cs.shape.type) {
      case ShapeType::kBox:
        if ((q.cwiseAbs() - 0.5 * cs.shape.size).maxCoeff() <= kSlack) return true;
        break;
      case ShapeType::kCylinder:
        if (q.head<2>().norm() <= cs.shape.radius + kSlack &&
            std::fabs(q.z()) <= 0.5 * cs.shape.length + kSlack) {
          return true;
        }
        break;
      case ShapeType::kSphere:
        if (q.norm() <= cs.shape.radius + kSlack) return true;
        break;
    }
  }
  return false;
}

// ----- The scene --------------------------------------------------------------------------------

class SceneChecker {
 public:
  // For kMobileManipulator, dimension_ is the base's 3 until checkArm has parsed the chain.
  explicit SceneChecker(const Scene& scene)
      : scene_(scene), dimension_(configurationDimension(scene.robot.kind)) {}

  void run() {
    checkStringLengths();
    checkRobot();
    checkSizeCaps();
    for (std::size_t i = 0; i < scene_.obstacles.size(); ++i) {
      checkSolid(scene_.obstacles[i], fieldItem("obstacles", i));
    }
    checkObjects();
    checkHypotheses();
    checkStart();
    checkGoals();
    checkPlanner();
  }

 private:
  void checkRobot() {
    const Robot& robot = scene_.robot;
    const Footprint& footprint = robot.footprint;
    const std::string fp = "robot.footprint";
    switch (footprint.type) {
      case FootprintType::kDisk:
        requirePositive(footprint.radius, fp + ".disk.radius");
        break;
      case FootprintType::kBox:
        requirePositive(footprint.size.x(), fp + ".box.size.x");
        requirePositive(footprint.size.y(), fp + ".box.size.y");
        break;
    }
    requireFinite(footprint.offset.x(), fp + ".offset.x");
    requireFinite(footprint.offset.y(), fp + ".offset.y");
    requirePositive(footprint.height, fp + ".height");

    if (isCar(robot.kind)) {
      requirePositive(robot.turning_radius, "robot.turning_radius");
    } else {
      requireFinite(robot.turning_radius, "robot.turning_radius");
    }

    const Bounds2& b = robot.bounds;
    requireFinite(b.x_min, "robot.bounds.x_min");
    requireFinite(b.x_max, "robot.bounds.x_max");
    requireFinite(b.y_min, "robot.bounds.y_min");
    requireFinite(b.y_max, "robot.bounds.y_max");
    if (!(b.x_min < b.x_max)) {
      fail("robot.bounds.x_min", "must be < x_max (" + num(b.x_max) + "), got " + num(b.x_min));
    }
    if (!(b.y_min < b.y_max)) {
      fail("robot.bounds.y_min", "must be < y_max (" + num(b.y_max) + "), got " + num(b.y_min));
    }

    checkCamera(robot.camera, "robot.camera");
    checkSensors();
    checkSphereCount();
    if (robot.kind == RobotKind::kMobileManipulator) checkArm();
  }

  // Robot::spheres: only on an arm, at most kMaxRobotSpheres (before anything reads them).
  void checkSphereCount() const {
    const Robot& robot = scene_.robot;
    if (robot.spheres.empty()) return;
    if (robot.kind != RobotKind::kMobileManipulator) {
      fail("robot.spheres", "are only for kind MOBILE_MANIPULATOR (a planar robot's body is its "
                            "footprint)");
    }
    std::size_t count = 0;
    for (const LinkSpheres& l : robot.spheres) count += l.spheres.size();
    if (count > limits::kMaxRobotSpheres) {
      fail("robot.spheres",
           overCap(limits::kMaxRobotSpheres, "spheres", "max_robot_spheres", count));
    }
  }

  // Each of the robot's own sphere lists names a link of the chain once; every sphere is
  // finite, within max_sphere_extent, and centred inside one of its link's primitives (so the
  // chain's motion bounds, which bound the primitives' points, bound the centres).
  void checkSphereLinks() const {
    std::set<std::string> seen;
    const double extent = limits::kMaxSphereExtent;
    for (std::size_t i = 0; i < scene_.robot.spheres.size(); ++i) {
      const LinkSpheres& l = scene_.robot.spheres[i];
      const std::string path = fieldItem("robot.spheres.links", i);
      const int link = chain_->linkIndex(l.link);
      if (link < 0) {
        fail(path + ".link", "robot.arm.urdf has no link " + quoted(l.link) + " (its links: " +
                                 someLinkNames(*chain_, 12) + ")");
      }
      if (!seen.insert(l.link).second) fail(path + ".link", "duplicate link " + quoted(l.link));
      for (std::size_t k = 0; k < l.spheres.size(); ++k) {
        const Sphere& sphere = l.spheres[k];
        const std::string spath = fieldItem(path + ".spheres", k);
        const std::string of = " (link " + quoted(l.link) + ")";
        const std::string centre = fieldMember(spath, "centre");
        checkVector3(sphere.centre, centre);
        if (!(sphere.centre.cwiseAbs().maxCoeff() <= extent)) {
          fail(centre, "coordinates must be within +-" + num(extent) + " m " +
                           limits::named("max_sphere_extent") + of);
        }
        requirePositive(sphere.radius, fieldMember(spath, "radius"));
        if (!(sphere.radius <= extent)) {
          fail(fieldMember(spath, "radius"), "must be <= " + num(extent) + " m " +
                                                 limits::named("max_sphere_extent") + ", got " +
                                                 num(sphere.radius) + of);
        }
        if (!insideAPrimitive(chain_->collisionShapes(link), sphere.centre)) {
          fail(centre, "lies outside every collision primitive of link " + quoted(l.link) +
                           " (a sphere's centre must lie inside one)");
        }
      }
    }
  }

  // Names unique and present, each sensor valid, links only on (and of) a mobile manipulator.
  // Runs before checkArm: the links are checked against the chain there.
  void checkSensors() {
    const Robot& robot = scene_.robot;
    if (robot.sensors.size() > limits::kMaxSensors) {
      fail("robot.sensors",
           overCap(limits::kMaxSensors, "sensors", "max_sensors", robot.sensors.size()));
    }
    const bool arm = robot.kind == RobotKind::kMobileManipulator;
    std::set<std::string> names;
    for (std::size_t i = 0; i < robot.sensors.size(); ++i) {
      const Sensor& sensor = robot.sensors[i];
      const std::string path = fieldItem("robot.sensors", i);
      if (sensor.name.empty()) fail(path + ".name", "is required");
      if (!names.insert(sensor.name).second) {
        fail(path + ".name", "duplicate sensor name " + quoted(sensor.name));
      }
      if (sensor.type == SensorType::kCamera) {
        checkCamera(sensor.camera, path + ".camera");
      } else {
        checkRangeSensor(sensor.range, path + ".range");
      }
      if (!arm && !sensor.link.empty()) {
        fail(path + ".link", "is only for kind MOBILE_MANIPULATOR (a sensor on an arm link)");
      }
    }
  }

  // Each sensor's link (when it names one) is a link of the parsed chain.
  void checkSensorLinks() const {
    for (std::size_t i = 0; i < scene_.robot.sensors.size(); ++i) {
      const std::string& link = scene_.robot.sensors[i].link;
      if (!link.empty() && chain_->linkIndex(link) < 0) {
        fail(fieldItem("robot.sensors", i) + ".link",
             "robot.arm.urdf has no link " + quoted(link) + " (its links: " +
                 someLinkNames(*chain_, 12) + ")");
      }
    }
  }

  // Parses the URDF (once) and sets dimension_ to the base's 3 plus the movable joints.
  void checkArm() {
    const Arm& arm = scene_.robot.arm;
    if (arm.urdf.empty()) {
      fail("robot.arm.urdf",
           "is required for kind MOBILE_MANIPULATOR: the URDF document (scene files may name a "
           "file in robot.arm.urdf_file instead)");
    }
    chain_ = KinematicChain::shared(arm.urdf, "robot.arm.urdf");
    dimension_ = configurationDimension(RobotKind::kMobileManipulator) + chain_->dof();

    if (arm.camera_link.empty()) {
      fail("robot.arm.camera_link", "is required for kind MOBILE_MANIPULATOR: the name of the "
                                    "URDF link the camera is mounted on");
    }
    if (chain_->linkIndex(arm.camera_link) < 0) {
      fail("robot.arm.camera_link", "robot.arm.urdf has no link " + quoted(arm.camera_link) +
                                        " (its links: " + someLinkNames(*chain_, 12) + ")");
    }

    checkSensorLinks();
    checkSphereLinks();

    const std::string wpath = "robot.arm.joint_weights";
    if (!arm.joint_weights.empty()) {
      if (static_cast<int>(arm.joint_weights.size()) != chain_->dof()) {
        fail(wpath, "must have one weight per movable joint of robot.arm.urdf (" +
                        std::to_string(chain_->dof()) + "), got " +
                        std::to_string(arm.joint_weights.size()));
      }
      for (std::size_t k = 0; k < arm.joint_weights.size(); ++k) {
        requirePositive(arm.joint_weights[k], fieldItem(wpath, k));
      }
    }
  }

  // Before anything quotes a name in a message: every name within kMaxNameLength.
  void checkStringLengths() const {
    const auto length = [](const std::string& text, const std::string& field, std::size_t max) {
      if (text.size() > max) {
        fail(field, "must be at most " + std::to_string(max) + " bytes, got " +
                        std::to_string(text.size()));
      }
    };
    const auto name = [&](const std::string& text, const std::string& field) {
      length(text, field, limits::kMaxNameLength);
    };
    const auto assignments = [&](const std::vector<StateAssignment>& list, const std::string& path) {
      for (std::size_t k = 0; k < list.size(); ++k) {
        name(list[k].object, fieldItem(path, k) + ".object");
        name(list[k].state, fieldItem(path, k) + ".state");
      }
    };
    const auto solids = [&](const std::vector<Solid>& list, const std::string& path) {
      for (std::size_t k = 0; k < list.size(); ++k) name(list[k].name, fieldItem(path, k) + ".name");
    };
    name(scene_.id, "id");
    length(scene_.description, "description", limits::kMaxDescriptionLength);
    name(scene_.robot.arm.camera_link, "robot.arm.camera_link");
    for (std::size_t k = 0; k < scene_.robot.spheres.size(); ++k) {
      name(scene_.robot.spheres[k].link, fieldItem("robot.spheres.links", k) + ".link");
    }
    for (std::size_t k = 0; k < scene_.robot.sensors.size(); ++k) {
      name(scene_.robot.sensors[k].name, fieldItem("robot.sensors", k) + ".name");
      name(scene_.robot.sensors[k].link, fieldItem("robot.sensors", k) + ".link");
    }
    solids(scene_.obstacles, "obstacles");
    for (std::size_t i = 0; i < scene_.objects.size(); ++i) {
      const UncertainObject& object = scene_.objects[i];
      const std::string path = fieldItem("objects", i);
      name(object.id, path + ".id");
      for (std::size_t k = 0; k < object.states.size(); ++k) {
        name(object.states[k].name, fieldItem(path + ".states", k) + ".name");
        solids(object.states[k].solids, fieldItem(path + ".states", k) + ".solids");
      }
      if (object.probe) name(object.probe->name, path + ".probe.name");
    }
    const Hypotheses& h = scene_.hypotheses;
    for (std::size_t i = 0; i < h.explicit_hypotheses.size(); ++i) {
      const std::string path = fieldItem("hypotheses.explicit_hypotheses", i);
      name(h.explicit_hypotheses[i].name, path + ".name");
      assignments(h.explicit_hypotheses[i].states, path + ".states");
    }
    for (std::size_t i = 0; i < h.excluded.size(); ++i) {
      assignments(h.excluded[i], fieldItem("hypotheses.excluded", i) + ".states");
    }
    name(h.present_state, "hypotheses.present_state");
    name(h.absent_state, "hypotheses.absent_state");
    for (std::size_t i = 0; i < scene_.goals.size(); ++i) {
      const Goal& goal = scene_.goals[i];
      const std::string path = fieldItem("goals", i);
      name(goal.name, path + ".name");
      for (std::size_t k = 0; k < goal.hypotheses.size(); ++k) {
        name(goal.hypotheses[k], fieldItem(path + ".hypotheses", k));
      }
      assignments(goal.when, path + ".when");
    }
  }

  // Caps first, so that an oversized scene is rejected before it is walked.
  void checkSizeCaps() const {
    if (scene_.objects.size() > limits::kMaxObjects) {
      fail("objects", overCap(limits::kMaxObjects, "objects", "max_objects", scene_.objects.size()));
    }
    std::size_t solids = scene_.obstacles.size();
    if (solids > limits::kMaxSolids) {
      fail("obstacles", overCap(limits::kMaxSolids, "solids", "max_solids", solids));
    }
    for (std::size_t i = 0; i < scene_.objects.size(); ++i) {
      const UncertainObject& object = scene_.objects[i];
      if (object.states.size() > limits::kMaxStatesPerObject) {
        fail(fieldItem("objects", i) + ".states",
             overCap(limits::kMaxStatesPerObject, "states", "max_states_per_object",
                     object.states.size()));
      }
      for (const ObjectState& state : object.states) solids += state.solids.size();
      if (object.probe) ++solids;
    }
    if (solids > limits::kMaxSolids) {
      fail("objects", overCap(limits::kMaxSolids, "solids in all (obstacles, states and probes)",
                              "max_solids", solids));
    }
    if (scene_.hypotheses.explicit_hypotheses.size() > limits::kMaxHypotheses) {
      fail("hypotheses.explicit_hypotheses",
           overCap(limits::kMaxHypotheses, "hypotheses", "max_explicit_hypotheses",
                   scene_.hypotheses.explicit_hypotheses.size()));
    }
    if (scene_.hypotheses.excluded.size() > limits::kMaxHypotheses) {
      fail("hypotheses.excluded", overCap(limits::kMaxHypotheses, "combinations",
                                          "max_excluded_combinations",
                                          scene_.hypotheses.excluded.size()));
    }
    if (scene_.goals.size() > limits::kMaxGoals) {
      fail("goals", overCap(limits::kMaxGoals, "goals", "max_goals", scene_.goals.size()));
    }
  }

  void checkObjects() {
    state_index_.resize(scene_.objects.size());
    for (std::size_t i = 0; i < scene_.objects.size(); ++i) {
      const UncertainObject& object = scene_.objects[i];
      const std::string path = fieldItem("objects", i);
      if (object.id.empty()) fail(path + ".id", "is required");
      if (!object_index_.emplace(object.id, i).second) {
        fail(path + ".id", "duplicate object id " + quoted(object.id));
      }
      if (object.states.size() < 2) {
        fail(path + ".states", "an uncertain object needs at least 2 states, got " +
                                   std::to_string(object.states.size()));
      }
      bool has_geometry = false;
      for (std::size_t k = 0; k < object.states.size(); ++k) {
        const ObjectState& state = object.states[k];
        const std::string state_path = fieldItem(path + ".states", k);
        if (state.name.empty()) fail(state_path + ".name", "is required");
        if (!state_index_[i].emplace(state.name, k).second) {
          fail(state_path + ".name",
               "duplicate state name " + quoted(state.name) + " in object " + quoted(object.id));
        }
        for (std::size_t m = 0; m < state.solids.size(); ++m) {
          checkSolid(state.solids[m], fieldItem(state_path + ".solids", m));
        }
        has_geometry = has_geometry || !state.solids.empty();
      }
      if (object.probe) {
        checkSolid(*object.probe, path + ".probe");
      } else if (!has_geometry) {
        fail(path + ".probe",
             "is required: no state of object " + quoted(object.id) + " has solids");
      }
    }
  }

  // Checks that `states` gives every object exactly one known state; returns the state index
  // per object. `path` is the assignment list's path, e.g. "hypotheses.excluded[2].states".
  std::vector<std::size_t> checkCombination(const std::vector<StateAssignment>& states,
                                            const std::string& path) const {
    constexpr std::size_t kUnset = static_cast<std::size_t>(-1);
    std::vector<std::size_t> combination(scene_.objects.size(), kUnset);
    for (std::size_t j = 0; j < states.size(); ++j) {
      const std::string a = fieldItem(path, j);
      const std::size_t object = lookUpObject(states[j].object, a + ".object");
      const std::size_t state = lookUpState(object, states[j].state, a + ".state");
      if (combination[object] != kUnset) {
        fail(a + ".object", "object " + quoted(states[j].object) + " is named twice");
      }
      combination[object] = state;
    }
    for (std::size_t i = 0; i < combination.size(); ++i) {
      if (combination[i] == kUnset) {
        fail(path, "gives no state for object " + quoted(scene_.objects[i].id) +
                       " (every object needs one)");
      }
    }
    return combination;
  }

  std::size_t lookUpObject(const std::string& id, const std::string& field) const {
    const auto it = object_index_.find(id);
    if (it == object_index_.end()) fail(field, "unknown object " + quoted(id));
    return it->second;
  }

  std::size_t lookUpState(std::size_t object, const std::string& name,
                          const std::string& field) const {
    const auto it = state_index_[object].find(name);
    if (it == state_index_[object].end()) {
      fail(field, "object " + quoted(scene_.objects[object].id) + " has no state " + quoted(name));
    }
    return it->second;
  }

  void checkHypotheses() {
    const Hypotheses& h = scene_.hypotheses;
    if (h.generation != HypothesisGeneration::kExplicit && !h.explicit_hypotheses.empty()) {
      fail("hypotheses.explicit_hypotheses", "is only used with generation EXPLICIT");
    }
    if (h.generation != HypothesisGeneration::kAllCombinationsExcept && !h.excluded.empty()) {
      fail("hypotheses.excluded", "is only used with generation ALL_COMBINATIONS_EXCEPT");
    }
    switch (h.generation) {
      case HypothesisGeneration::kExplicit:
        checkExplicitHypotheses();
        return;
      case HypothesisGeneration::kAllCombinations:
        return;
      case HypothesisGeneration::kAllCombinationsExcept:
        for (std::size_t i = 0; i < h.excluded.size(); ++i) {
          checkCombination(h.excluded[i], fieldItem("hypotheses.excluded", i) + ".states");
        }
        return;
      case HypothesisGeneration::kExactlyOnePresent:
        if (h.present_state.empty()) fail("hypotheses.present_state", "is required");
        if (h.absent_state.empty()) fail("hypotheses.absent_state", "is required");
        if (h.present_state == h.absent_state) {
          fail("hypotheses.absent_state", "must differ from present_state " +
                                              quoted(h.present_state));
        }
        for (std::size_t i = 0; i < scene_.objects.size(); ++i) {
          if (state_index_[i].count(h.present_state) == 0) {
            fail("hypotheses.present_state", "object " + quoted(scene_.objects[i].id) +
                                                 " has no state " + quoted(h.present_state));
          }
          if (state_index_[i].count(h.absent_state) == 0) {
            fail("hypotheses.absent_state", "object " + quoted(scene_.objects[i].id) +
                                                " has no state " + quoted(h.absent_state));
          }
        }
        return;
    }
    fail("hypotheses.generation", "unknown generation");
  }

  void checkExplicitHypotheses() {
    const std::vector<HypothesisSpec>& list = scene_.hypotheses.explicit_hypotheses;
    const std::string path = "hypotheses.explicit_hypotheses";
    if (list.empty()) fail(path, "generation EXPLICIT needs at least one hypothesis");
    std::map<std::vector<std::size_t>, std::size_t> worlds;
    std::size_t zero = 0;
    std::size_t first_zero = 0;
    double sum = 0.0;
    for (std::size_t i = 0; i < list.size(); ++i) {
      const HypothesisSpec& spec = list[i];
      const std::string p = fieldItem(path, i);
      if (spec.name.empty()) fail(p + ".name", "is required");
      if (!hypothesis_names_.insert(spec.name).second) {
        fail(p + ".name", "duplicate hypothesis name " + quoted(spec.name));
      }
      const auto world = worlds.emplace(checkCombination(spec.states, p + ".states"), i);
      if (!world.second) {
        fail(p + ".states", "the same world as " + fieldItem(path, world.first->second) + " (" +
                                quoted(list[world.first->second].name) + ")");
      }
      requireNonNegative(spec.probability, p + ".probability");
      if (spec.probability == 0.0) {
        if (zero == 0) first_zero = i;
        ++zero;
      }
      sum += spec.probability;
    }
    if (zero == list.size()) return;  // uniform prior
    if (zero > 0) {
      fail(fieldItem(path, first_zero) + ".probability",
           "is 0 while other hypotheses have priors: give every hypothesis a prior > 0, or none");
    }
    if (std::abs(sum - 1.0) > kSumTolerance) {
      fail(path, "priors must sum to 1, got " + num(sum));
    }
  }

  void checkStart() {
    const std::vector<double>& start = scene_.start;
    if (static_cast<int>(start.size()) != dimension_) {
      fail("start", "must have " + std::to_string(dimension_) + " coordinates, got " +
                        std::to_string(start.size()));
    }
    for (std::size_t k = 0; k < start.size(); ++k) requireFinite(start[k], fieldItem("start", k));
    const Bounds2& b = scene_.robot.bounds;
    if (start[0] < b.x_min || start[0] > b.x_max) {
      fail("start[0]", "x " + num(start[0]) + " is outside robot.bounds [" + num(b.x_min) + ", " +
                           num(b.x_max) + "]");
    }
    if (start[1] < b.y_min || start[1] > b.y_max) {
      fail("start[1]", "y " + num(start[1]) + " is outside robot.bounds [" + num(b.y_min) + ", " +
                           num(b.y_max) + "]");
    }
    if (chain_) {
      const std::size_t base = static_cast<std::size_t>(dimension_ - chain_->dof());
      for (int j = 0; j < chain_->dof(); ++j) {
        const double q = start[base + static_cast<std::size_t>(j)];
        if (q < chain_->lowerLimit(j) || q > chain_->upperLimit(j)) {
          fail(fieldItem("start", base + static_cast<std::size_t>(j)),
               "joint " + quoted(chain_->jointName(j)) + " at " + num(q) +
                   " is outside its limits [" + num(chain_->lowerLimit(j)) + ", " +
                   num(chain_->upperLimit(j)) + "]");
        }
      }
    }
  }

  void checkCoordinates(const std::vector<double>& q, const std::string& path) const {
    if (static_cast<int>(q.size()) != dimension_) {
      fail(path, "must have " + std::to_string(dimension_) + " coordinates, got " +
                     std::to_string(q.size()));
    }
    for (std::size_t k = 0; k < q.size(); ++k) requireFinite(q[k], fieldItem(path, k));
  }

  void checkGoals() const {
    if (scene_.goals.empty()) fail("goals", "at least one goal is required");
    const Bounds2& b = scene_.robot.bounds;
    std::set<std::string> names;
    for (std::size_t i = 0; i < scene_.goals.size(); ++i) {
      const Goal& goal = scene_.goals[i];
      const std::string path = fieldItem("goals", i);
      if (!goal.name.empty() && !names.insert(goal.name).second) {
        fail(path + ".name", "duplicate goal name " + quoted(goal.name));
      }
      switch (goal.type) {
        case GoalRegionType::kPose: {
          const std::string p = path + ".pose";
          checkCoordinates(goal.configuration, p + ".configuration");
          requirePositive(goal.position_tolerance, p + ".position_tolerance");
          requirePositive(goal.yaw_tolerance, p + ".yaw_tolerance");
          // Distance from the centre to the bounds rectangle.
          const double dx = std::max({b.x_min - goal.configuration[0], 0.0,
                                      goal.configuration[0] - b.x_max});
          const double dy = std::max({b.y_min - goal.configuration[1], 0.0,
                                      goal.configuration[1] - b.y_max});
          if (std::hypot(dx, dy) > goal.position_tolerance) {
            fail(p + ".configuration", "the region lies outside robot.bounds");
          }
          break;
        }
        case GoalRegionType::kBox: {
          const std::string p = path + ".box";
          checkCoordinates(goal.box_min, p + ".min");
          checkCoordinates(goal.box_max, p + ".max");
          for (std::size_t k = 0; k < 2; ++k) {
            if (goal.box_min[k] > goal.box_max[k]) {
              fail(fieldItem(p + ".min", k), "must be <= max[" + std::to_string(k) + "] (" +
                                            num(goal.box_max[k]) + "), got " +
                                            num(goal.box_min[k]));
            }
          }
          if (goal.box_max[0] < b.x_min || goal.box_min[0] > b.x_max ||
              goal.box_max[1] < b.y_min || goal.box_min[1] > b.y_max) {
            fail(p, "the region lies outside robot.bounds");
          }
          break;
        }
      }
      checkGoalTags(goal, path);
    }
  }

  void checkGoalTags(const Goal& goal, const std::string& path) const {
    const int forms = (goal.all_hypotheses ? 1 : 0) + (goal.hypotheses.empty() ? 0 : 1) +
                      (goal.when.empty() ? 0 : 1);
    if (forms == 0) {
      fail(path, "is tagged with no hypothesis: set all_hypotheses, hypotheses or when");
    }
    if (forms > 1) {
      fail(path, "use exactly one of all_hypotheses, hypotheses and when");
    }
    if (goal.hypotheses.size() > limits::kMaxHypotheses) {
      fail(path + ".hypotheses", overCap(limits::kMaxHypotheses, "names", "max_goal_hypotheses",
                                         goal.hypotheses.size()));
    }
    const bool explicit_names = scene_.hypotheses.generation == HypothesisGeneration::kExplicit;
    for (std::size_t k = 0; k < goal.hypotheses.size(); ++k) {
      const std::string& name = goal.hypotheses[k];
      if (name.empty()) fail(fieldItem(path + ".hypotheses", k), "empty hypothesis name");
      // Generated hypotheses' names are resolved by HypothesisSpace.
      if (explicit_names && hypothesis_names_.count(name) == 0) {
        fail(fieldItem(path + ".hypotheses", k), "unknown hypothesis " + quoted(name));
      }
    }
    std::vector<std::size_t> required(scene_.objects.size(), static_cast<std::size_t>(-1));
    std::vector<std::size_t> where(scene_.objects.size(), 0);
    for (std::size_t k = 0; k < goal.when.size(); ++k) {
      const std::string c = fieldItem(path + ".when", k);
      const std::size_t object = lookUpObject(goal.when[k].object, c + ".object");
      const std::size_t state = lookUpState(object, goal.when[k].state, c + ".state");
      if (required[object] != static_cast<std::size_t>(-1) && required[object] != state) {
        fail(c, "can never hold together with when[" + std::to_string(where[object]) +
                    "]: object " + quoted(goal.when[k].object) + " cannot be in states " +
                    quoted(scene_.objects[object].states[required[object]].name) + " and " +
                    quoted(goal.when[k].state) + " at once");
      }
      required[object] = state;
      where[object] = k;
    }
  }

  void checkPlanner() const {
    const PlannerOptions& o = scene_.planner;
    requireNonNegative(o.time_budget, "planner.time_budget");

    const SamplerMix& s = o.sampler;
    const auto fraction = [](double v, const std::string& field) {
      requireFinite(v, field);
      if (!(v >= 0.0 && v <= 1.0)) fail(field, "must be in [0, 1], got " + num(v));
    };
    fraction(s.goal, "planner.sampler.goal");
    fraction(s.uniform, "planner.sampler.uniform");
    fraction(s.camera, "planner.sampler.camera");
    fraction(s.tree, "planner.sampler.tree");
    const double sum = s.goal + s.uniform + s.camera + s.tree;
    if (std::abs(sum - 1.0) > kSumTolerance) {
      fail("planner.sampler", "goal + uniform + camera + tree must be 1, got " + num(sum));
    }
    if (s.uniform < limits::kMinUniformSamplerFraction) {
      fail("planner.sampler.uniform",
           "must be >= " + num(limits::kMinUniformSamplerFraction) +
               " (uniform samples keep the planner asymptotically optimal), got " + num(s.uniform));
    }

    requireFinite(o.gamma_factor, "planner.gamma_factor");
    if (!(o.gamma_factor >= limits::kMinGammaFactor)) {
      fail("planner.gamma_factor",
           "must be >= " + num(limits::kMinGammaFactor) + ", got " + num(o.gamma_factor));
    }
    requireNonNegative(o.max_connection_radius, "planner.max_connection_radius");
    requirePositive(o.collision_resolution, "planner.collision_resolution");
    requireNonNegative(o.safety_margin, "planner.safety_margin");
    if (o.collision_checker == CollisionCheckerKind::kFootprint &&
        scene_.robot.kind == RobotKind::kMobileManipulator) {
      fail("planner.collision_checker",
           "FOOTPRINT checks a planar robot's footprint; a MOBILE_MANIPULATOR's body is its "
           "arm's links (use SPHERES or EXACT)");
    }
    if (scene_.robot.kind != RobotKind::kMobileManipulator) {
      // Motion checks may step this far unchecked near obstacles: never more than the robot is
      // wide, so the robot cannot jump over an obstacle. (A mobile manipulator's body is its
      // links, not the footprint.)
      const auto& f = scene_.robot.footprint;
      const double width = f.type == FootprintType::kDisk ? 2.0 * f.radius : f.size.minCoeff();
      if (std::isfinite(width) && width > 0.0 && o.collision_resolution > width) {
        fail("planner.collision_resolution",
             "must not exceed the robot footprint's smallest width " + num(width) + ", got " +
                 num(o.collision_resolution));
      }
    }

    const std::vector<double>& weights = o.cost.dimension_weights;
    const std::string wpath = "planner.cost.dimension_weights";
    if (!weights.empty()) {
      if (isCar(scene_.robot.kind)) {
        fail(wpath, "cars take no weights: their cost is the length of their curve");
      }
      // A mobile manipulator's weights are its base's (x, y, yaw); robot.arm.joint_weights
      // weigh the joints.
      const int weighted = configurationDimension(scene_.robot.kind);
      if (static_cast<int>(weights.size()) != weighted) {
        fail(wpath, "must have " + std::to_string(weighted) + " weights, got " +
                        std::to_string(weights.size()));
      }
      for (std::size_t k = 0; k < weights.size(); ++k) {
        requirePositive(weights[k], fieldItem(wpath, k));
      }
    }
    requireNonNegative(o.cost.observation, "planner.cost.observation");
    if (o.shortcut_rounds < 0) {
      fail("planner.shortcut_rounds", "must be >= 0, got " + std::to_string(o.shortcut_rounds));
    }
  }

  const Scene& scene_;
  int dimension_;
  std::shared_ptr<const KinematicChain> chain_;  // kMobileManipulator: robot.arm.urdf (checkArm)
  // Filled by checkObjects: object index by id, and state index by name per object.
  std::unordered_map<std::string, std::size_t> object_index_;
  std::vector<std::unordered_map<std::string, std::size_t>> state_index_;
  std::set<std::string> hypothesis_names_;  // explicit hypotheses' names
};

}  // namespace

void validateScene(const Scene& scene) { SceneChecker(scene).run(); }

}  // namespace pto::core
