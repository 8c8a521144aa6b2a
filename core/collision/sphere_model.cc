#include "pto/core/collision/sphere_model.h"

#include <algorithm>
#include <cmath>

#include "pto/core/base/check.h"

namespace pto::core {
namespace {

// Added to every generated radius: the covering proofs below are in exact arithmetic, and the
// double rounding of a radius or centre is far below this (metres).
constexpr double kRoundUp = 1e-9;
// Boxes may reach this multiple of the tolerance beyond their faces: covering a box's surface to
// tolerance t takes about area / (2.7 t)^2 spheres (a 0.6 x 0.5 x 0.35 m base: ~1800 at 1 cm,
// ~200 at 3 cm).
constexpr double kBoxToleranceFactor = 3.0;
// A box is never split into more cells than this (the tolerance is then not met; the cover stays
// complete: the proof does not depend on where the splitting stops).
constexpr int kMaxCellsPerBox = 4096;

/// Box cover. The cells of a recursive bisection partition the box; every point of a cell with
/// half extents h lies within |h| of the cell's centre, so the cell's circumscribed sphere (centre
/// the cell's centre, radius |h|) contains the cell, and the union of the cells' spheres contains
/// the box. A cell is bisected along its longest axis until its sphere reaches at most
/// `tolerance` beyond the box: for a centre at depth d below the nearest face, a sphere of radius
/// r reaches exactly max(0, r - d) beyond the box (per axis the overshoot is at most r|u_i| - d
/// for a unit direction u, and sum_i (r|u_i| - d)_+^2 <= (r - d)^2). Centres are inside the box.
void coverBox(const Eigen::Vector3d& e, const Eigen::Vector3d& centre, const Eigen::Vector3d& h,
              double tolerance, int& splits_left, std::vector<Sphere>& out) {
  const double r = h.norm();
  const Eigen::Vector3d depth = e - centre.cwiseAbs();
  if (r - depth.minCoeff() <= tolerance || splits_left <= 0) {
    out.push_back({centre, r + kRoundUp});
    return;
  }
  --splits_left;  // one cell becomes two
  int axis = 0;
  h.maxCoeff(&axis);
  Eigen::Vector3d half = h;
  half[axis] *= 0.5;
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
  shift[axis] = half[axis];
  coverBox(e, centre - shift, half, tolerance, splits_left, out);
  coverBox(e, centre + shift, half, tolerance, splits_left, out);
}

/// Cylinder cover (axis z, radius R, length L): n spheres on the axis at the centres
/// z_i = -L/2 + (i + 1/2) h of n equal slabs of height h = L / n, radius sqrt(R^2 + h^2/4). A
/// point (rho, z) of the cylinder (rho <= R, |z| <= L/2) lies in a slab |z - z_i| <= h/2, so its
/// distance to that slab's centre is sqrt(rho^2 + (z - z_i)^2) <= sqrt(R^2 + h^2/4): the union
/// contains the cylinder. n is the least with sqrt(R^2 + h^2/4) - R <= tolerance, so the spheres
/// reach at most `tolerance` beyond the side; beyond the caps they reach up to sqrt(R^2+h^2/4)
/// - h/2 (at most R: only flat cylinders pay for this, capsules' caps lie in their end spheres).
void coverCylinder(double radius, double length, double tolerance, std::vector<Sphere>& out) {
  const double grow = radius + tolerance;
  const double h_max = 2.0 * std::sqrt(grow * grow - radius * radius);
  const int n = std::max(1, static_cast<int>(std::ceil(length / h_max - 1e-12)));
  const double h = length / n;
  const double r = std::sqrt(radius * radius + 0.25 * h * h) + kRoundUp;
  for (int i = 0; i < n; ++i) {
    out.push_back({Eigen::Vector3d(0.0, 0.0, -0.5 * length + (i + 0.5) * h), r});
  }
}

/// The smallest-ish sphere holding spheres [first, last): centre the middle of the centres'
/// bounding box, radius the farthest reach from it.
Sphere boundOf(const std::vector<Sphere>& s, std::size_t first, std::size_t last) {
  if (first == last) return {};
  Eigen::Vector3d lo = s[first].centre, hi = s[first].centre;
  for (std::size_t i = first; i < last; ++i) {
    lo = lo.cwiseMin(s[i].centre);
    hi = hi.cwiseMax(s[i].centre);
  }
  Sphere b{0.5 * (lo + hi), 0.0};
  for (std::size_t i = first; i < last; ++i) {
    b.radius = std::max(b.radius, (s[i].centre - b.centre).norm() + s[i].radius);
  }
  b.radius += kRoundUp;
  return b;
}

/// Orders spheres [first, last) so that each run of kBlock is spatially compact: bisects at the
/// median of the centres' widest axis until a part fits one block.
void orderForBlocks(std::vector<Sphere>& s, std::size_t first, std::size_t last) {
  if (last - first <= static_cast<std::size_t>(SphereModel::kBlock)) return;
  Eigen::Vector3d lo = s[first].centre, hi = s[first].centre;
  for (std::size_t i = first; i < last; ++i) {
    lo = lo.cwiseMin(s[i].centre);
    hi = hi.cwiseMax(s[i].centre);
  }
  int axis = 0;
  (hi - lo).maxCoeff(&axis);
  // Split at a multiple of kBlock, so that only the last block of the link is partial.
  const std::size_t n = last - first;
  const std::size_t blocks = (n + SphereModel::kBlock - 1) / SphereModel::kBlock;
  const std::size_t mid = first + (blocks / 2) * SphereModel::kBlock;
  std::nth_element(s.begin() + static_cast<std::ptrdiff_t>(first),
                   s.begin() + static_cast<std::ptrdiff_t>(mid),
                   s.begin() + static_cast<std::ptrdiff_t>(last),
                   [axis](const Sphere& a, const Sphere& b) {
                     return a.centre[axis] < b.centre[axis];
                   });
  orderForBlocks(s, first, mid);
  orderForBlocks(s, mid, last);
}

}  // namespace

std::vector<Sphere> SphereModel::cover(const Shape& shape, const Eigen::Isometry3d& origin,
                                       double tolerance) {
  PTO_DEMAND(tolerance > 0.0);
  std::vector<Sphere> local;
  switch (shape.type) {
    case ShapeType::kSphere:
      local.push_back({Eigen::Vector3d::Zero(), shape.radius + kRoundUp});
      break;
    case ShapeType::kCylinder:
      coverCylinder(shape.radius, shape.length, tolerance, local);
      break;
    case ShapeType::kBox: {
      const Eigen::Vector3d e = 0.5 * shape.size;
      int splits_left = kMaxCellsPerBox - 1;
      coverBox(e, Eigen::Vector3d::Zero(), e, kBoxToleranceFactor * tolerance, splits_left, local);
      break;
    }
  }
  // A rigid transform preserves distances: the placed spheres cover the placed shape.
  for (auto& s : local) s.centre = origin * s.centre;
  return local;
}

SphereModel SphereModel::fromChain(const KinematicChain& chain, double tolerance,
                                   const std::vector<LinkSpheres>& own) {
  SphereModel m;
  for (int l = 0; l < chain.linkCount(); ++l) {
    const auto given = std::find_if(own.begin(), own.end(), [&](const LinkSpheres& o) {
      return o.link == chain.linkName(l);
    });
    if (given != own.end()) {
      m.addLink(given->spheres);
      continue;
    }
    std::vector<Sphere> spheres;
    for (const auto& cs : chain.collisionShapes(l)) {
      const auto part = cover(cs.shape, cs.origin, tolerance);
      spheres.insert(spheres.end(), part.begin(), part.end());
    }
    m.addLink(std::move(spheres));
  }
  return m;
}

SphereModel SphereModel::fromFootprint(const Footprint& f, double tolerance) {
  Shape shape;
  if (f.type == FootprintType::kDisk) {
    shape.type = ShapeType::kCylinder;
    shape.radius = f.radius;
    shape.length = f.height;
  } else {
    shape.type = ShapeType::kBox;
    shape.size = Eigen::Vector3d(f.size.x(), f.size.y(), f.height);
  }
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
  origin.translation() = Eigen::Vector3d(f.offset.x(), f.offset.y(), 0.5 * f.height);
  SphereModel m;
  m.addLink(cover(shape, origin, tolerance));
  return m;
}

SphereModel SphereModel::fromLinkSpheres(const std::vector<std::vector<Sphere>>& links) {
  SphereModel m;
  for (const auto& l : links) m.addLink(l);
  return m;
}

std::vector<Sphere> SphereModel::linkSpheres(int l) const {
  std::vector<Sphere> out;
  const Link& link = links_[l];
  for (int b = link.first_block; b < link.first_block + link.block_count; ++b) {
    for (int i = 0; i < blocks_[b].count; ++i) out.push_back(spheres_[blocks_[b].first + i]);
  }
  return out;
}

void SphereModel::addLink(std::vector<Sphere> spheres) {
  orderForBlocks(spheres, 0, spheres.size());
  Link link;
  link.bound = boundOf(spheres, 0, spheres.size());
  link.first_block = static_cast<int>(blocks_.size());
  for (std::size_t i = 0; i < spheres.size(); i += kBlock) {
    const std::size_t end = std::min(spheres.size(), i + kBlock);
    Block b;
    b.bound = boundOf(spheres, i, end);
    b.first = static_cast<int>(spheres_.size() + i);
    b.count = static_cast<int>(end - i);
    blocks_.push_back(b);
    ++link.block_count;
  }
  spheres_.insert(spheres_.end(), spheres.begin(), spheres.end());
  links_.push_back(link);
}

}  // namespace pto::core
