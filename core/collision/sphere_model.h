#pragma once

// The robot's body as spheres: the form the fast collision checker (SphereChecker) tests.

#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "pto/core/robot/kinematic_chain.h"
#include "pto/core/world/scene.h"

namespace pto::core {

/// A robot body as spheres per link, in each link's frame, with a two-level hierarchy of coarse
/// bounding spheres checked first: one sphere per link holding all of that link's spheres, and
/// one per block of at most kBlock spheres (the unit the SIMD kernels test at once).
///
/// Generated models are conservative: the union of a link's spheres contains every collision
/// primitive of the link (each cover() below proves it), so a configuration whose spheres touch
/// nothing has primitives that touch nothing. Every sphere centre lies inside its primitive, so
/// KinematicChain's motion bounds (ConfigurationSpace::sweepBound) bound the centres' motion.
///
/// Immutable value; copyable; thread safe to share.
class SphereModel {
 public:
  /// Spheres per SIMD block (padding fills the last block of a link).
  static constexpr int kBlock = 16;
  /// Default tolerance (metres): how far a generated sphere may reach beyond its primitive.
  static constexpr double kDefaultTolerance = 0.01;

  /// A block of spheres of one link: spheres [first, first + count) with their bound.
  struct Block {
    Sphere bound;
    int first = 0;
    int count = 0;  ///< real spheres (the rest of the kBlock slots are padding)
  };
  struct Link {
    Sphere bound;  ///< holds every sphere of the link (radius 0 and no blocks: no spheres)
    int first_block = 0;
    int block_count = 0;
  };

  /// Spheres whose union contains `shape` placed at `origin`, every centre inside it, none
  /// reaching more than `tolerance` beyond a cylinder's side (its caps: see the .cc) or 3 x
  /// `tolerance` beyond a box (a box's surface needs many small spheres).
  [[nodiscard]] static std::vector<Sphere> cover(const Shape& shape,
                                                 const Eigen::Isometry3d& origin,
                                                 double tolerance);

  /// Every link of `chain`, from its collision primitives, except the links that `own` lists
  /// (Robot::spheres: the robot's own spheres, names already validated), which take those.
  [[nodiscard]] static SphereModel fromChain(const KinematicChain& chain,
                                             double tolerance = kDefaultTolerance,
                                             const std::vector<LinkSpheres>& own = {});
  /// A planar robot's footprint prism (z from 0 to height) as one link in the robot frame
  /// (planarPose(x, y, yaw)).
  [[nodiscard]] static SphereModel fromFootprint(const Footprint& footprint,
                                                 double tolerance = kDefaultTolerance);
  /// Given spheres per link (one list per link of the model, in link order).
  [[nodiscard]] static SphereModel fromLinkSpheres(const std::vector<std::vector<Sphere>>& links);

  [[nodiscard]] int linkCount() const { return static_cast<int>(links_.size()); }
  [[nodiscard]] const Link& link(int l) const { return links_[l]; }
  [[nodiscard]] const Block& block(int b) const { return blocks_[b]; }
  [[nodiscard]] int blockCount() const { return static_cast<int>(blocks_.size()); }
  /// All spheres, link after link, each link's in block order.
  [[nodiscard]] const std::vector<Sphere>& spheres() const { return spheres_; }
  /// The spheres of one link.
  [[nodiscard]] std::vector<Sphere> linkSpheres(int l) const;

 private:
  void addLink(std::vector<Sphere> spheres);

  std::vector<Link> links_;
  std::vector<Block> blocks_;
  std::vector<Sphere> spheres_;
};

}  // namespace pto::core
