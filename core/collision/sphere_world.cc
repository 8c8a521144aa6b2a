#include "pto/core/collision/sphere_world.h"

#include <algorithm>
#include <cmath>

namespace pto::core {
namespace {

// The grid has at most this many cells per side, none smaller than kMinCell metres.
constexpr int kMaxCellsPerSide = 128;
constexpr double kMinCell = 0.25;

}  // namespace

SphereWorld::SphereWorld(const Scene& scene, const HypothesisSpace& hypotheses,
                         double robot_reach) {
  for (const auto& solid : scene.obstacles) add(solid, -1);
  for (int o = 0; o < static_cast<int>(scene.objects.size()); ++o) {
    const auto& obj = scene.objects[o];
    for (int st = 0; st < static_cast<int>(obj.states.size()); ++st) {
      for (const auto& solid : obj.states[st].solids) {
        add(solid, static_cast<int>(state_masks_.size()));
        state_masks_.push_back(hypotheses.stateMask(o, st));
      }
    }
  }
  const auto& b = scene.robot.bounds;
  double m = std::max({std::fabs(b.x_min), std::fabs(b.x_max), std::fabs(b.y_min),
                       std::fabs(b.y_max)}) + robot_reach;
  for (int s = 0; s < solidCount(); ++s) {
    m = std::max({m, std::fabs(static_cast<double>(bx_[s])) + br_[s],
                  std::fabs(static_cast<double>(by_[s])) + br_[s],
                  std::fabs(static_cast<double>(bz_[s])) + br_[s]});
  }
  margin_ = static_cast<float>(1e-5 + m * std::ldexp(1.0, -18));
  buildGrid();
}

void SphereWorld::add(const Solid& solid, int owner) {
  const Eigen::Isometry3d pose = solid.pose.isometry();
  const Eigen::Matrix3d r = pose.rotation();
  const Eigen::Vector3d c = pose.translation();
  const Eigen::Vector3d e = halfExtents(solid.shape);
  const Eigen::Vector3d extent = r.cwiseAbs() * e;  // half extents of the world bounding box
  kind_.push_back(static_cast<std::uint8_t>(solid.shape.type));
  owner_.push_back(owner);
  bx_.push_back(static_cast<float>(c.x()));
  by_.push_back(static_cast<float>(c.y()));
  bz_.push_back(static_cast<float>(c.z()));
  br_.push_back(static_cast<float>(boundingRadius(solid.shape)));
  x_lo_.push_back(static_cast<float>(c.x() - extent.x()));
  x_hi_.push_back(static_cast<float>(c.x() + extent.x()));
  y_lo_.push_back(static_cast<float>(c.y() - extent.y()));
  y_hi_.push_back(static_cast<float>(c.y() + extent.y()));
  param_offset_.push_back(static_cast<int>(params_.size()));
  auto push = [this](double v) { params_.push_back(static_cast<float>(v)); };
  push(c.x());
  push(c.y());
  push(c.z());
  switch (solid.shape.type) {
    case ShapeType::kBox:
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) push(r(i, j));
      }
      for (int i = 0; i < 3; ++i) push(e[i]);
      break;
    case ShapeType::kCylinder:
      for (int i = 0; i < 3; ++i) push(r(i, 2));
      push(0.5 * solid.shape.length);
      push(solid.shape.radius);
      break;
    case ShapeType::kSphere:
      push(solid.shape.radius);
      break;
  }
}

void SphereWorld::buildGrid() {
  if (solidCount() == 0) {
    cell_start_.assign(2, 0);
    return;
  }
  float x0 = x_lo_[0], y0 = y_lo_[0], x1 = x_hi_[0], y1 = y_hi_[0];
  for (int s = 1; s < solidCount(); ++s) {
    x0 = std::min(x0, x_lo_[s]);
    y0 = std::min(y0, y_lo_[s]);
    x1 = std::max(x1, x_hi_[s]);
    y1 = std::max(y1, y_hi_[s]);
  }
  const double span = std::max(x1 - x0, y1 - y0);
  cell_ = static_cast<float>(std::max(kMinCell, span / kMaxCellsPerSide));
  gx0_ = x0;
  gy0_ = y0;
  nx_ = std::max(1, static_cast<int>(std::ceil((x1 - x0) / cell_)));
  ny_ = std::max(1, static_cast<int>(std::ceil((y1 - y0) / cell_)));
  nx_ = std::min(nx_, kMaxCellsPerSide + 1);
  ny_ = std::min(ny_, kMaxCellsPerSide + 1);
  auto cellRange = [this](float lo, float hi, float origin, int n, int& a, int& b) {
    a = std::clamp(static_cast<int>(std::floor((lo - origin) / cell_)), 0, n - 1);
    b = std::clamp(static_cast<int>(std::floor((hi - origin) / cell_)), 0, n - 1);
  };
  std::vector<std::vector<int>> cells(static_cast<std::size_t>(nx_) * ny_);
  for (int s = 0; s < solidCount(); ++s) {
    int ax, bx, ay, by;
    cellRange(x_lo_[s], x_hi_[s], gx0_, nx_, ax, bx);
    cellRange(y_lo_[s], y_hi_[s], gy0_, ny_, ay, by);
    for (int y = ay; y <= by; ++y) {
      for (int x = ax; x <= bx; ++x) cells[static_cast<std::size_t>(y) * nx_ + x].push_back(s);
    }
  }
  cell_start_.clear();
  cell_start_.push_back(0);
  for (const auto& c : cells) {
    cell_solids_.insert(cell_solids_.end(), c.begin(), c.end());
    cell_start_.push_back(static_cast<int>(cell_solids_.size()));
  }
}

void SphereWorld::near(float x_lo, float y_lo, float x_hi, float y_hi,
                       std::vector<std::uint32_t>& stamp, std::uint32_t epoch,
                       std::vector<int>& out) const {
  if (solidCount() == 0) return;
  stamp.resize(kind_.size(), 0);
  // Cells are clamped to the grid: solids lie inside it, so a query box reaching beyond it meets
  // only the border cells' solids.
  const int ax = std::clamp(static_cast<int>(std::floor((x_lo - gx0_) / cell_)), 0, nx_ - 1);
  const int bx = std::clamp(static_cast<int>(std::floor((x_hi - gx0_) / cell_)), 0, nx_ - 1);
  const int ay = std::clamp(static_cast<int>(std::floor((y_lo - gy0_) / cell_)), 0, ny_ - 1);
  const int by = std::clamp(static_cast<int>(std::floor((y_hi - gy0_) / cell_)), 0, ny_ - 1);
  for (int y = ay; y <= by; ++y) {
    for (int x = ax; x <= bx; ++x) {
      const int c = y * nx_ + x;
      for (int i = cell_start_[c]; i < cell_start_[c + 1]; ++i) {
        const int s = cell_solids_[i];
        if (stamp[s] == epoch) continue;
        stamp[s] = epoch;
        // The cell is coarser than the query: test the solid's own box.
        if (x_hi_[s] < x_lo || x_lo_[s] > x_hi || y_hi_[s] < y_lo || y_lo_[s] > y_hi) continue;
        out.push_back(s);
      }
    }
  }
}

float SphereWorld::gap(int s, const sphere_kernels::Block& spheres) const {
  const float* p = params_.data() + param_offset_[s];
  switch (static_cast<ShapeType>(kind_[s])) {
    case ShapeType::kBox:
      return sphere_kernels::boxGap(p, spheres);
    case ShapeType::kCylinder:
      return sphere_kernels::cylinderGap(p, spheres);
    case ShapeType::kSphere:
      return sphere_kernels::sphereGap(p, spheres);
  }
  return sphere_kernels::kFarAway;
}

}  // namespace pto::core
