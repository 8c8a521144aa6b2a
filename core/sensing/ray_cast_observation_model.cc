#include "pto/core/sensing/ray_cast_observation_model.h"

#include <cmath>

#include "pto/core/base/check.h"
#include "pto/core/sensing/sensor_pose.h"

namespace pto::core {
namespace {

constexpr double kProbeInset = 0.9;  // probe grid spans 90% of the probe box

/// Probe grid over a box given by its pose and half extents.
std::vector<Eigen::Vector3d> probeGrid(const Eigen::Isometry3d& pose, const Eigen::Vector3d& half,
                                       int resolution) {
  std::vector<Eigen::Vector3d> points;
  if (resolution <= 1) {
    points.push_back(pose.translation());
    return points;
  }
  for (int i = 0; i < resolution; ++i) {
    for (int j = 0; j < resolution; ++j) {
      for (int k = 0; k < resolution; ++k) {
        const Eigen::Vector3d u(i, j, k);
        const Eigen::Vector3d local =
            (2.0 * u / (resolution - 1) - Eigen::Vector3d::Ones()).cwiseProduct(half) * kProbeInset;
        points.push_back(pose * local);
      }
    }
  }
  return points;
}

/// The object's probe box: its probe solid's box, or the world-aligned bounding box of all its
/// state solids (pose and half extents).
void probeBox(const UncertainObject& obj, Eigen::Isometry3d& pose, Eigen::Vector3d& half) {
  if (obj.probe) {
    pose = obj.probe->pose.isometry();
    half = halfExtents(obj.probe->shape);
    return;
  }
  Eigen::AlignedBox3d box;
  for (const auto& st : obj.states) {
    for (const auto& solid : st.solids) {
      const Eigen::Isometry3d solid_pose = solid.pose.isometry();
      const Eigen::Vector3d h = halfExtents(solid.shape);
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d corner((c & 1) ? h.x() : -h.x(), (c & 2) ? h.y() : -h.y(),
                                     (c & 4) ? h.z() : -h.z());
        box.extend(solid_pose * corner);
      }
    }
  }
  PTO_DEMAND(!box.isEmpty());  // validation requires geometry or a probe
  pose = Eigen::Isometry3d::Identity();
  pose.translation() = box.center();
  half = 0.5 * box.sizes();
}

}  // namespace

RayCastObservationModel::RayCastObservationModel(const Scene& scene,
                                                     const HypothesisSpace& hypotheses)
    : hypotheses_(hypotheses) {
  for (const Sensor& sensor : robotSensors(scene.robot)) {
    SensorInfo info;
    info.type = sensor.type;
    info.mount = sensor.mount().isometry();
    if (sensor.type == SensorType::kCamera) {
      const Camera& camera = sensor.camera;
      info.near = camera.near;
      info.far = camera.far;
      info.tan_h = std::tan(0.5 * camera.horizontal_fov_deg * M_PI / 180.0);
      info.tan_v = info.tan_h * static_cast<double>(camera.height) / camera.width;
      info.probe_resolution = camera.probe_resolution;
    } else {
      info.near = sensor.range.min_range;
      info.far = sensor.range.max_range;
      info.probe_resolution = sensor.range.probe_resolution;
    }
    sensors_.push_back(info);
  }
  for (const Solid& solid : scene.obstacles) {
    if (solid.occludes) statics_.add(solid);
  }
  for (int o = 0; o < static_cast<int>(scene.objects.size()); ++o) {
    const auto& obj = scene.objects[o];
    for (int s = 0; s < static_cast<int>(obj.states.size()); ++s) {
      for (const auto& solid : obj.states[s].solids) {
        if (!solid.occludes) continue;  // seen through: it hides nothing
        state_solids_.add(solid);
        state_solid_masks_.push_back(hypotheses.stateMask(o, s));
        state_solid_owner_.push_back(o);
      }
    }
    Eigen::Isometry3d pose;
    Eigen::Vector3d half;
    probeBox(obj, pose, half);
    ObjectInfo info;
    for (const SensorInfo& sensor : sensors_) {
      ProbeSet set;
      set.points = probeGrid(pose, half, sensor.probe_resolution);
      Eigen::AlignedBox3d pbox;
      for (const auto& p : set.points) pbox.extend(p);
      set.centre = pbox.center();
      set.radius = 0.5 * pbox.diagonal().norm();
      info.probes.push_back(std::move(set));
    }
    objects_.push_back(std::move(info));
  }
}

Eigen::Isometry3d RayCastObservationModel::cameraPose(double x, double y, double yaw) const {
  return sensorPose(x, y, yaw, sensors_[0].mount);
}

std::vector<HypothesisSet> RayCastObservationModel::visibility(double x, double y,
                                                                 double yaw) const {
  std::vector<Eigen::Isometry3d> poses;
  poses.reserve(sensors_.size());
  for (const SensorInfo& sensor : sensors_) poses.push_back(sensorPose(x, y, yaw, sensor.mount));
  return visibilityFromSensors(poses, {});
}

std::vector<HypothesisSet> RayCastObservationModel::visibilityFrom(
    const Eigen::Isometry3d& camera, const std::vector<Solid>& body) const {
  PTO_DEMAND(sensors_.size() == 1);  // the validator allows one sensor on an arm
  return visibilityFromSensors({camera}, {body});
}

std::vector<HypothesisSet> RayCastObservationModel::visibilityFromSensors(
    const std::vector<Eigen::Isometry3d>& sensor_poses,
    const std::vector<std::vector<Solid>>& bodies) const {
  PTO_DEMAND(sensor_poses.size() == sensors_.size());
  PTO_DEMAND(bodies.empty() || bodies.size() == sensors_.size());
  const int n_h = hypotheses_.size();
  std::vector<RayCaster> own(sensors_.size());
  for (std::size_t s = 0; s < bodies.size(); ++s) own[s] = RayCaster(bodies[s]);
  std::vector<Eigen::Isometry3d> inverses;
  inverses.reserve(sensor_poses.size());
  for (const auto& pose : sensor_poses) inverses.push_back(pose.inverse());
  std::vector<HypothesisSet> seen(objects_.size(), HypothesisSet(n_h));
  for (int o = 0; o < static_cast<int>(objects_.size()); ++o) {
    for (int s = 0; s < static_cast<int>(sensors_.size()); ++s) {
      if (seen[o].count() == n_h) break;
      addSeen(s, inverses[s], sensor_poses[s].translation(), o, own[s], seen[o]);
    }
  }
  return seen;
}

bool RayCastObservationModel::inReach(const SensorInfo& sensor,
                                      const Eigen::Isometry3d& world_to_sensor,
                                      const Eigen::Vector3d& p) const {
  const Eigen::Vector3d pc = world_to_sensor * p;
  if (sensor.type == SensorType::kRange) {
    const double distance = pc.norm();
    return distance >= sensor.near && distance <= sensor.far;
  }
  const double depth = pc.x();
  if (depth < sensor.near || depth > sensor.far) return false;
  return std::fabs(pc.y()) <= depth * sensor.tan_h && std::fabs(pc.z()) <= depth * sensor.tan_v;
}

void RayCastObservationModel::addSeen(int s, const Eigen::Isometry3d& world_to_sensor,
                                      const Eigen::Vector3d& eye, int o, const RayCaster& own,
                                      HypothesisSet& seen) const {
  const SensorInfo& sensor = sensors_[s];
  const ProbeSet& probes = objects_[o].probes[s];
  const int n_h = hypotheses_.size();
  // Cull: the whole probe region behind the camera, beyond range or (range) within min_range.
  const Eigen::Vector3d c = world_to_sensor * probes.centre;
  const double reach = sensor.type == SensorType::kRange ? c.norm() : c.x();
  if (reach + probes.radius < sensor.near || reach - probes.radius > sensor.far) return;
  for (const auto& p : probes.points) {
    if (!inReach(sensor, world_to_sensor, p)) continue;
    if (statics_.anyBlocks(eye, p)) continue;
    if (own.size() > 0 && own.anyBlocks(eye, p)) continue;
    HypothesisSet blocked(n_h);
    for (int i = 0; i < state_solids_.size(); ++i) {
      if (state_solid_owner_[i] == o) continue;
      if (state_solid_masks_[i].isSubsetOf(blocked)) continue;
      if (state_solids_.blocks(i, eye, p)) blocked |= state_solid_masks_[i];
    }
    HypothesisSet visible(n_h, true);
    visible.subtract(blocked);
    seen |= visible;
    if (seen.count() == n_h) return;
  }
}

std::vector<OutcomeClass> RayCastObservationModel::observe(double x, double y, double yaw) {
  return partitionByOutcome(hypotheses_, visibility(x, y, yaw));
}

std::vector<OutcomeClass> RayCastObservationModel::observeFromSensors(
    const std::vector<Eigen::Isometry3d>& sensor_poses,
    const std::vector<std::vector<Solid>>& bodies) {
  return partitionByOutcome(hypotheses_, visibilityFromSensors(sensor_poses, bodies));
}

}  // namespace pto::core
