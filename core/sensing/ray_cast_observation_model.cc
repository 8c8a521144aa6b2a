#include "pto/core/sensing/ray_cast_observation_model.h"

#include <cmath>
#include <map>

#include "pto/core/base/check.h"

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

}  // namespace

RayCastObservationModel::RayCastObservationModel(const Scene& scene,
                                                     const HypothesisSpace& hypotheses)
    : hypotheses_(hypotheses),
      camera_(scene.robot.camera),
      mount_(scene.robot.camera.mount.isometry()),
      statics_(scene.obstacles) {
  const double half_fov = 0.5 * camera_.horizontal_fov_deg * M_PI / 180.0;
  tan_h_ = std::tan(half_fov);
  tan_v_ = tan_h_ * static_cast<double>(camera_.height) / static_cast<double>(camera_.width);
  const int resolution = camera_.probe_resolution;
  for (int o = 0; o < static_cast<int>(scene.objects.size()); ++o) {
    const auto& obj = scene.objects[o];
    ObjectInfo info;
    for (int s = 0; s < static_cast<int>(obj.states.size()); ++s) {
      for (const auto& solid : obj.states[s].solids) {
        info.solids.push_back(state_solids_.add(solid));
        state_solid_masks_.push_back(hypotheses.stateMask(o, s));
        state_solid_owner_.push_back(o);
      }
    }
    if (obj.probe) {
      info.probes = probeGrid(obj.probe->pose.isometry(), halfExtents(obj.probe->shape), resolution);
    } else {
      // The world-aligned bounding box of all state solids.
      Eigen::AlignedBox3d box;
      for (const auto& st : obj.states) {
        for (const auto& solid : st.solids) {
          const Eigen::Isometry3d pose = solid.pose.isometry();
          const Eigen::Vector3d h = halfExtents(solid.shape);
          for (int c = 0; c < 8; ++c) {
            const Eigen::Vector3d corner((c & 1) ? h.x() : -h.x(), (c & 2) ? h.y() : -h.y(),
                                         (c & 4) ? h.z() : -h.z());
            box.extend(pose * corner);
          }
        }
      }
      PTO_DEMAND(!box.isEmpty());  // validation requires geometry or a probe
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.translation() = box.center();
      info.probes = probeGrid(pose, 0.5 * box.sizes(), resolution);
    }
    Eigen::AlignedBox3d pbox;
    for (const auto& p : info.probes) pbox.extend(p);
    info.centre = pbox.center();
    info.radius = 0.5 * pbox.diagonal().norm();
    objects_.push_back(std::move(info));
  }
}

Eigen::Isometry3d RayCastObservationModel::cameraPose(double x, double y, double yaw) const {
  return planarPose(x, y, yaw) * mount_;
}

std::vector<HypothesisSet> RayCastObservationModel::visibility(double x, double y,
                                                                 double yaw) const {
  return visibilityFrom(cameraPose(x, y, yaw), {});
}

std::vector<HypothesisSet> RayCastObservationModel::visibilityFrom(
    const Eigen::Isometry3d& cam, const std::vector<Solid>& body) const {
  const int n_h = hypotheses_.size();
  const RayCaster own(body);
  const Eigen::Isometry3d world_to_cam = cam.inverse();
  const Eigen::Vector3d eye = cam.translation();
  std::vector<HypothesisSet> seen(objects_.size(), HypothesisSet(n_h));
  for (int o = 0; o < static_cast<int>(objects_.size()); ++o) {
    const auto& info = objects_[o];
    // Cull: the whole probe region behind the camera or beyond range.
    const Eigen::Vector3d c = world_to_cam * info.centre;
    if (c.x() + info.radius < camera_.near || c.x() - info.radius > camera_.far) continue;
    for (const auto& p : info.probes) {
      const Eigen::Vector3d pc = world_to_cam * p;
      const double depth = pc.x();
      if (depth < camera_.near || depth > camera_.far) continue;
      if (std::fabs(pc.y()) > depth * tan_h_ || std::fabs(pc.z()) > depth * tan_v_) continue;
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
      seen[o] |= visible;
      if (seen[o].count() == n_h) break;
    }
  }
  return seen;
}

std::vector<OutcomeClass> RayCastObservationModel::observe(double x, double y, double yaw) {
  return partitionByOutcome(hypotheses_, visibility(x, y, yaw));
}

std::vector<OutcomeClass> RayCastObservationModel::observeFrom(const Eigen::Isometry3d& camera,
                                                                 const std::vector<Solid>& body) {
  return partitionByOutcome(hypotheses_, visibilityFrom(camera, body));
}

}  // namespace pto::core
