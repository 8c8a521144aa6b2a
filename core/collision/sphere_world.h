#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "pto/core/collision/sphere_kernels.h"
#include "pto/core/world/hypothesis_set.h"
#include "pto/core/world/hypothesis_space.h"
#include "pto/core/world/scene.h"

namespace pto::core {

/// The world side of the sphere checker: every static obstacle and every uncertain object's state
/// solid in flat arrays (structure of arrays: kind, owner, bounding sphere and kernel parameters
/// per solid), each solid tagged with its owner: -1 for static (present in every hypothesis),
/// otherwise its state-solid index k, whose hypotheses are stateMask(k) (the hypotheses in which
/// the object is in that state). State solids are numbered in the order of the scene's objects,
/// states and solids (CollisionClearance::solids). A uniform grid over the floor plan is the
/// broad phase: near() lists only the solids whose bounding boxes meet a query box.
///
/// Floats: gap() answers in single precision. `margin()` bounds its error; callers subtract it.
/// Error bound: every coordinate, difference and product in the kernels has magnitude at most
/// M (the largest coordinate of the world or the robot's reach, plus solid sizes), and each float
/// rounding adds at most M 2^-24; a kernel chains at most ~20 of them (inputs, differences, the
/// rotation, the clamp, squares under the root, the radius), so its error is below 20 M 2^-24 <
/// M 2^-19. margin() = 1e-5 + M 2^-18 takes twice that, plus 10 micrometres.
///
/// Immutable after construction; const methods are thread safe.
class SphereWorld {
 public:
  /// `robot_reach`: how far any robot sphere reaches beyond the robot's bounds (metres).
  SphereWorld(const Scene& scene, const HypothesisSpace& hypotheses, double robot_reach);

  [[nodiscard]] int solidCount() const { return static_cast<int>(kind_.size()); }
  [[nodiscard]] int stateSolidCount() const { return static_cast<int>(state_masks_.size()); }
  /// -1 for a static solid, else its state-solid index.
  [[nodiscard]] int owner(int s) const { return owner_[s]; }
  [[nodiscard]] const HypothesisSet& stateMask(int k) const { return state_masks_[k]; }
  [[nodiscard]] float margin() const { return margin_; }
  /// The solid's bounding sphere.
  [[nodiscard]] Eigen::Vector3f boundCentre(int s) const { return {bx_[s], by_[s], bz_[s]}; }
  [[nodiscard]] float boundRadius(int s) const { return br_[s]; }

  /// Appends to `out` each solid whose bounding box meets [x_lo, x_hi] x [y_lo, y_hi] once.
  /// `stamp` (resized here to solidCount()) and `epoch` (distinct per call) are the caller's
  /// scratch for removing duplicates.
  void near(float x_lo, float y_lo, float x_hi, float y_hi, std::vector<std::uint32_t>& stamp,
            std::uint32_t epoch, std::vector<int>& out) const;

  /// min over the block's spheres of (centre's distance to solid s) - (radius), in floats
  /// (error below margin()).
  [[nodiscard]] float gap(int s, const sphere_kernels::Block& spheres) const;

 private:
  void add(const Solid& solid, int owner);
  void buildGrid();

  // One entry per solid.
  std::vector<std::uint8_t> kind_;  // ShapeType
  std::vector<int> owner_;
  std::vector<float> bx_, by_, bz_, br_;       // bounding sphere
  std::vector<float> x_lo_, y_lo_, x_hi_, y_hi_;  // bounding box in the floor plan
  std::vector<int> param_offset_;
  std::vector<float> params_;  // kernel parameters, back to back
  std::vector<HypothesisSet> state_masks_;
  float margin_ = 0.0F;

  // The grid: cells of side cell_ from (gx0_, gy0_), nx_ x ny_ of them, row-major; cell c lists
  // cell_solids_[cell_start_[c] .. cell_start_[c + 1]).
  float gx0_ = 0.0F, gy0_ = 0.0F, cell_ = 1.0F;
  int nx_ = 1, ny_ = 1;
  std::vector<int> cell_start_;
  std::vector<int> cell_solids_;
};

}  // namespace pto::core
