#include "pto/core/planning/sampler.h"

#include <algorithm>
#include <cmath>

#include "pto/core/base/check.h"
#include "pto/core/robot/camera_ik.h"

namespace pto::core {
namespace {

// Camera samples retry this many times for a robot pose inside the bounds.
constexpr int kCameraAttempts = 8;
// Mobile manipulators: the camera point's height range (metres above the floor), and the IK's
// iteration budget per camera sample (a few restarts; a failed sample becomes a uniform one).
constexpr double kArmCameraMinHeight = 0.3;
constexpr double kArmCameraMaxHeight = 1.6;
constexpr int kArmIkIterations = 600;

}  // namespace

Eigen::Vector3d objectCentre(const UncertainObject& object) {
  if (object.probe) return object.probe->pose.position;
  Eigen::AlignedBox3d box;
  for (const auto& st : object.states) {
    for (const auto& solid : st.solids) box.extend(solid.pose.position);
  }
  PTO_DEMAND(!box.isEmpty());
  return box.center();
}

Sampler::Sampler(const Problem& problem, const ConfigurationSpace& space, std::uint64_t seed)
    : problem_(problem),
      space_(space),
      mix_(problem.scene().planner.sampler),
      rng_(seed),
      sensors_(robotSensors(problem.scene().robot)) {
  for (const Solid& solid : problem.scene().obstacles) {
    if (solid.occludes) sight_.add(solid);
  }
  for (const auto& obj : problem.scene().objects) centres_.push_back(core::objectCentre(obj));
  if (centres_.empty()) {
    // Nothing to look at: camera samples become uniform ones.
    mix_.uniform += mix_.camera;
    mix_.camera = 0.0;
  }
  if (const auto& chain = space.model().chain()) {
    // The camera rides on the arm: camera samples solve its inverse kinematics.
    const Robot& robot = problem.scene().robot;
    CameraIkOptions options;
    options.base_bounds = robot.bounds;
    options.max_iterations = kArmIkIterations;
    // The first sensor, on its link, is the one aimed (others see what they see from there).
    ik_ = std::make_unique<CameraIk>(*chain, chain->linkIndex(sensors_.front().link),
                                     sensors_.front().mount().isometry(), options);
  }
}

Sampler::~Sampler() = default;

Sampler::Kind Sampler::sample(ConfigurationSpace::State* out) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double r = u01(rng_);
  if (r < mix_.goal) {
    sampleGoal(out);
    return Kind::kGoal;
  }
  if (r < mix_.goal + mix_.camera) {
    sampleCamera(out);
    return Kind::kCamera;
  }
  if (r < mix_.goal + mix_.camera + mix_.tree) {
    sampleTree(out);
    return Kind::kTree;
  }
  sampleUniform(out);
  return Kind::kUniform;
}

void Sampler::sampleUniform(ConfigurationSpace::State* out) { space_.sampleUniform(rng_, out); }

void Sampler::sampleGoal(ConfigurationSpace::State* out) {
  const auto& goals = problem_.scene().goals;
  std::uniform_int_distribution<std::size_t> pick(0, goals.size() - 1);
  const Goal& g = goals[pick(rng_)];
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const bool has_yaw = space_.model().hasYaw();
  if (space_.model().chain()) {
    // The arm: the start's posture (a safe travelling pose) or uniform within the limits.
    if (u01(rng_) < 0.5) {
      space_.fromConfiguration(problem_.scene().start, out);
    } else {
      space_.sampleUniform(rng_, out);
    }
  }
  if (g.type == GoalRegionType::kPose) {
    const double radius = g.position_tolerance * std::sqrt(u01(rng_));
    const double angle = 2.0 * M_PI * u01(rng_);
    const double yaw = has_yaw ? g.configuration[2] + g.yaw_tolerance * (2.0 * u01(rng_) - 1.0) : 0.0;
    space_.setPose2(g.configuration[0] + radius * std::cos(angle),
                    g.configuration[1] + radius * std::sin(angle), yaw, out);
  } else {
    const double x = g.box_min[0] + (g.box_max[0] - g.box_min[0]) * u01(rng_);
    const double y = g.box_min[1] + (g.box_max[1] - g.box_min[1]) * u01(rng_);
    double yaw = 0.0;
    if (has_yaw) {
      double width = g.box_max[2] - g.box_min[2];
      if (width < 0.0) width += 2.0 * M_PI;
      yaw = g.box_min[2] + width * u01(rng_);
    }
    space_.setPose2(x, y, yaw, out);
  }
}

std::vector<Configuration> Sampler::startViews() const {
  std::vector<Configuration> out;
  // A disk cannot turn; an arm's views come from the camera sampler's IK instead.
  if (!space_.model().hasYaw() || space_.model().chain()) return out;
  // The first camera's views (a range sensor sees all around: turning it gains nothing).
  const auto camera = std::find_if(sensors_.begin(), sensors_.end(), [](const Sensor& sensor) {
    return sensor.type == SensorType::kCamera;
  });
  if (camera == sensors_.end()) return out;
  const Configuration& start = problem_.scene().start;
  const Camera& cam = camera->camera;
  const Eigen::Vector3d& m = cam.mount.position;
  for (const auto& target : centres_) {
    // Solve for the yaw at which the camera, mounted off the reference point, faces the target:
    // a fixed-point iteration on the camera's own position converges in a few steps.
    double yaw = std::atan2(target.y() - start[1], target.x() - start[0]) - cam.mount.yaw;
    for (int k = 0; k < 5; ++k) {
      const double c = std::cos(yaw), s = std::sin(yaw);
      const double cx = start[0] + c * m.x() - s * m.y();
      const double cy = start[1] + s * m.x() + c * m.y();
      yaw = std::atan2(target.y() - cy, target.x() - cx) - cam.mount.yaw;
    }
    out.push_back({start[0], start[1], std::remainder(yaw, 2.0 * M_PI)});
  }
  return out;
}

void Sampler::focusOn(const PathTree& tree, double spread) {
  PTO_DEMAND(spread > 0.0);
  tree_segments_.clear();
  for (const PathTreeNode& node : tree.nodes) {
    if (node.path.size() == 1) tree_segments_.emplace_back(node.path[0], node.path[0]);
    for (std::size_t k = 1; k < node.path.size(); ++k) {
      tree_segments_.emplace_back(node.path[k - 1], node.path[k]);
    }
  }
  tree_spread_ = spread;
}

void Sampler::sampleTree(ConfigurationSpace::State* out) {
  if (tree_segments_.empty()) {
    sampleUniform(out);
    return;
  }
  std::uniform_int_distribution<std::size_t> pick(0, tree_segments_.size() - 1);
  const auto& [a, b] = tree_segments_[pick(rng_)];
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double t = u01(rng_);
  Configuration& q = tree_scratch_;
  q.resize(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) q[i] = a[i] + t * (b[i] - a[i]);
  const bool has_yaw = space_.model().hasYaw();
  if (has_yaw) q[2] = a[2] + t * std::remainder(b[2] - a[2], 2.0 * M_PI);
  const double radius = tree_spread_ * std::sqrt(u01(rng_));
  const double angle = 2.0 * M_PI * u01(rng_);
  q[0] += radius * std::cos(angle);
  q[1] += radius * std::sin(angle);
  if (has_yaw) {
    const double turn = std::min(tree_spread_, M_PI) * (2.0 * u01(rng_) - 1.0);
    q[2] = std::remainder(q[2] + turn, 2.0 * M_PI);
  }
  space_.fromConfiguration(q, out);
}

int Sampler::sampleCamera(ConfigurationSpace::State* out) {
  PTO_DEMAND(!centres_.empty());
  std::uniform_int_distribution<std::size_t> pick(0, centres_.size() - 1);
  const int o = static_cast<int>(pick(rng_));
  if (ik_) {
    if (!armCameraPoseFor(o, out)) space_.sampleUniform(rng_, out);
    return o;
  }
  // Several sensors: one at random to aim (one sensor draws nothing, so a one-camera robot's
  // samples are as before sensors existed).
  std::size_t which = 0;
  if (sensors_.size() > 1) {
    which = std::uniform_int_distribution<std::size_t>(0, sensors_.size() - 1)(rng_);
  }
  const Sensor& sensor = sensors_[which];
  // A few tries at a sensor point whose robot pose is inside the bounds (and, for a range
  // sensor, that sees the object's centre past the occluding static solids).
  for (int attempt = 0; attempt < kCameraAttempts; ++attempt) {
    if (sensor.type == SensorType::kCamera) {
      cameraPoseFor(sensor.camera, o, out);
      if (space_.inBounds(out)) break;
    } else {
      const Eigen::Vector3d eye = rangePoseFor(sensor.range, o, out);
      if (space_.inBounds(out) && !sight_.anyBlocks(eye, centres_[o])) break;
    }
  }
  return o;
}

Eigen::Vector3d Sampler::rangePoseFor(const RangeSensor& range, int o,
                                      ConfigurationSpace::State* out) {
  const Eigen::Vector3d& target = centres_[o];
  const Eigen::Vector3d& m = range.mount.position;
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  // A base robot's sensor rides at its mount height. A point at a uniform bearing in the annulus
  // whose 3-D distance to the target is in [min_range, max_range] (area-uniform in it).
  const double dz = target.z() - m.z();
  const double outer = std::max(0.0, range.max_range * range.max_range - dz * dz);
  const double inner = std::min(outer, std::max(0.0, range.min_range * range.min_range - dz * dz));
  const double horizontal = std::sqrt(inner + (outer - inner) * u01(rng_));
  const double bearing = 2.0 * M_PI * u01(rng_);
  const double yaw = space_.kind() == RobotKind::kDisk ? 0.0 : 2.0 * M_PI * u01(rng_) - M_PI;
  const Eigen::Vector3d eye(target.x() - horizontal * std::cos(bearing),
                            target.y() - horizontal * std::sin(bearing), m.z());
  const double c = std::cos(yaw), s = std::sin(yaw);
  space_.setPose2(eye.x() - (c * m.x() - s * m.y()), eye.y() - (s * m.x() + c * m.y()), yaw, out);
  return eye;
}

void Sampler::cameraPoseFor(const Camera& cam, int o, ConfigurationSpace::State* out) {
  const Eigen::Vector3d& target = centres_[o];
  const Eigen::Vector3d& m = cam.mount.position;
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double depth = cam.near + (cam.far - cam.near) * u01(rng_);
  if (!space_.model().hasYaw()) {
    // The camera keeps its mount yaw: put the target inside the fixed field of view.
    const double half = 0.5 * cam.horizontal_fov_deg * M_PI / 180.0;
    const double bearing = cam.mount.yaw + half * (2.0 * u01(rng_) - 1.0);
    const double cx = target.x() - depth * std::cos(bearing);
    const double cy = target.y() - depth * std::sin(bearing);
    space_.setPose2(cx - m.x(), cy - m.y(), 0.0, out);
    return;
  }
  // Camera at a random point within range, looking at the target (level: yaw only).
  const double bearing = 2.0 * M_PI * u01(rng_);
  const double cx = target.x() - depth * std::cos(bearing);
  const double cy = target.y() - depth * std::sin(bearing);
  const double yaw = bearing - cam.mount.yaw;
  const double c = std::cos(yaw), s = std::sin(yaw);
  space_.setPose2(cx - (c * m.x() - s * m.y()), cy - (s * m.x() + c * m.y()), yaw, out);
}

bool Sampler::armCameraPoseFor(int o, ConfigurationSpace::State* out) {
  const Eigen::Vector3d& target = centres_[o];
  const Sensor& sensor = sensors_.front();
  const bool camera = sensor.type == SensorType::kCamera;
  const double near = camera ? sensor.camera.near : sensor.range.min_range;
  const double far = camera ? sensor.camera.far : sensor.range.max_range;
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  // Paper, Algorithm 1: a random workspace point for the camera within its range of the object,
  // and the frame there that looks at the object, level.
  const double bearing = 2.0 * M_PI * u01(rng_);
  const double height = kArmCameraMinHeight + (kArmCameraMaxHeight - kArmCameraMinHeight) * u01(rng_);
  const double dz = height - target.z();
  const double range = std::max(near, std::sqrt(std::max(0.0, far * far - dz * dz)));
  const double horizontal = near + (range - near) * u01(rng_);
  const Eigen::Vector3d point(target.x() - horizontal * std::cos(bearing),
                              target.y() - horizontal * std::sin(bearing), height);
  const CameraIkResult r = ik_->solve(point, target, rng_);
  if (r.status != CameraIkResult::Status::kSolved) return false;
  space_.fromConfiguration(r.configuration, out);
  return true;
}

}  // namespace pto::core
