#include "pto/core/sensing/ray_caster.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "pto/core/testing/test_scenes.h"

namespace pto::core {
namespace {

using Eigen::Vector3d;

Solid cylinder(const Vector3d& at, double radius, double length) {
  Solid s;
  s.shape.type = ShapeType::kCylinder;
  s.shape.radius = radius;
  s.shape.length = length;
  s.pose.position = at;
  return s;
}

Solid sphere(const Vector3d& at, double radius) {
  Solid s;
  s.shape.type = ShapeType::kSphere;
  s.shape.radius = radius;
  s.pose.position = at;
  return s;
}

bool hits(const Solid& solid, const Vector3d& a, const Vector3d& b) {
  const RayCaster caster({solid});
  return caster.blocks(0, a, b);
}

TEST(RayCaster, BoxHitAndMiss) {
  const Solid unit = testing::box(0, 0, 0, 1, 1, 1);
  EXPECT_TRUE(hits(unit, {-2, 0, 0}, {2, 0, 0}));
  EXPECT_TRUE(hits(unit, {2, 0, 0}, {-2, 0, 0}));
  EXPECT_TRUE(hits(unit, {0, 0, 3}, {0, 0, -3}));
  EXPECT_TRUE(hits(unit, {-2, -2, -2}, {2, 2, 2}));  // through opposite corners
  EXPECT_FALSE(hits(unit, {-2, 0.6, 0}, {2, 0.6, 0}));
  EXPECT_FALSE(hits(unit, {-2, 0, 0.6}, {2, 0, 0.6}));
  // Lines x - y = c pass the corner (0.5, -0.5), where x - y is largest (1), outside or inside.
  EXPECT_FALSE(hits(unit, {-1, -2.05, 0}, {2.05, 1, 0}));
  EXPECT_TRUE(hits(unit, {-1, -1.95, 0}, {1.95, 1, 0}));
  // Translated box.
  const Solid moved = testing::box(5, -3, 1, 1, 2, 0.5);
  EXPECT_TRUE(hits(moved, {5, -6, 1}, {5, 0, 1}));
  EXPECT_FALSE(hits(moved, {0, -6, 1}, {0, 0, 1}));
  EXPECT_FALSE(hits(moved, {5, -6, 1.3}, {5, 0, 1.3}));
  EXPECT_TRUE(hits(moved, {5, -6, 1.2}, {5, 0, 1.2}));
}

TEST(RayCaster, BoxRotatedByYaw) {
  // A thin bar along x, 2 m long. Unrotated it covers y in [-0.1, 0.1]; rotated by +45 degrees
  // it covers y ~ x near x = 0.6, rotated by -45 degrees y ~ -x.
  const Vector3d a(0.6, 0.3, 0), b(0.6, 2.0, 0);
  EXPECT_FALSE(hits(testing::box(0, 0, 0, 2, 0.2, 1), a, b));
  EXPECT_TRUE(hits(testing::box(0, 0, 0, 2, 0.2, 1, M_PI / 4), a, b));
  EXPECT_FALSE(hits(testing::box(0, 0, 0, 2, 0.2, 1, -M_PI / 4), a, b));
  EXPECT_TRUE(hits(testing::box(0, 0, 0, 2, 0.2, 1, -M_PI / 4), {0.6, -0.3, 0}, {0.6, -2.0, 0}));
  // Rotated by 90 degrees the bar lies along y.
  EXPECT_TRUE(hits(testing::box(0, 0, 0, 2, 0.2, 1, M_PI / 2), {-1, 0.9, 0}, {1, 0.9, 0}));
  EXPECT_FALSE(hits(testing::box(0, 0, 0, 2, 0.2, 1, M_PI / 2), {0.15, -2, 0}, {0.15, 2, 0}));
  // Roll and pitch are honoured too: pitch by 90 degrees turns the bar vertical.
  Solid pitched = testing::box(0, 0, 0, 2, 0.2, 0.2);
  pitched.pose.pitch = M_PI / 2;
  EXPECT_TRUE(hits(pitched, {-1, 0, 0.9}, {1, 0, 0.9}));
  EXPECT_FALSE(hits(pitched, {0.5, -1, 0}, {0.5, 1, 0}));
}

TEST(RayCaster, LongBoxHitFarFromItsCentre) {
  // The bounding-sphere reject must not drop a hit at the far end of a long box.
  const Solid wall = testing::box(0, 0, 0.5, 10, 0.1, 1);
  EXPECT_TRUE(hits(wall, {4.9, -1, 0.5}, {4.9, 1, 0.5}));
  EXPECT_TRUE(hits(wall, {-4.95, -1, 0.99}, {-4.95, 1, 0.99}));
  EXPECT_FALSE(hits(wall, {5.05, -1, 0.5}, {5.05, 1, 0.5}));
}

TEST(RayCaster, CylinderSideAndCaps) {
  // Vertical cylinder: radius 0.5, z in [-1, 1].
  const Solid c = cylinder({0, 0, 0}, 0.5, 2.0);
  // Side.
  EXPECT_TRUE(hits(c, {-2, 0, 0}, {2, 0, 0}));
  EXPECT_TRUE(hits(c, {-2, 0.45, 0.9}, {2, 0.45, 0.9}));
  EXPECT_FALSE(hits(c, {-2, 0.55, 0}, {2, 0.55, 0}));
  EXPECT_FALSE(hits(c, {-2, 0, 1.05}, {2, 0, 1.05}));  // above the top cap
  // Through the box corner region that the round side does not fill.
  EXPECT_FALSE(hits(c, {0.45, 0.45, -3}, {0.45, 0.45, 3}));
  EXPECT_FALSE(hits(c, {-2, 0.9, 0}, {0.9, -2, 0}));  // line x + y = -1.1: distance 0.78 > 0.5
  EXPECT_TRUE(hits(c, {-1, 0.3, 0}, {0.3, -1, 0}));   // line x + y = -0.7: distance 0.49 < 0.5
  // Caps.
  EXPECT_TRUE(hits(c, {0.2, 0.1, 3}, {0.2, 0.1, 0.5}));   // enters through the top cap
  EXPECT_TRUE(hits(c, {0.2, 0.1, -3}, {0.2, 0.1, -0.9}));  // through the bottom cap
  EXPECT_FALSE(hits(c, {0.2, 0.1, 3}, {0.2, 0.1, 1.01}));  // ends just above the cap
  EXPECT_TRUE(hits(c, {0.4, 0, 3}, {0.4, 0, -3}));         // parallel to the axis, inside
  EXPECT_FALSE(hits(c, {0.51, 0, 3}, {0.51, 0, -3}));      // parallel to the axis, outside
  EXPECT_TRUE(hits(c, {-2, 0, 3}, {2, 0, -3}));            // diagonal through the middle
  // Lines x + z = c pass the rim (x = 0.5, z = 1), where x + z is largest (1.5), in the plane y = 0:
  // below the cap plane only outside the radius, or clipping the rim.
  EXPECT_FALSE(hits(c, {-0.5, 0, 2.05}, {1.55, 0, 0}));
  EXPECT_TRUE(hits(c, {-0.5, 0, 1.95}, {1.45, 0, 0}));
  // A lying cylinder (rolled 90 degrees: axis along y).
  Solid lying = cylinder({1, 1, 1}, 0.3, 4.0);
  lying.pose.roll = M_PI / 2;
  EXPECT_TRUE(hits(lying, {1, 2.9, -1}, {1, 2.9, 3}));
  EXPECT_FALSE(hits(lying, {1, 3.1, -1}, {1, 3.1, 3}));
  EXPECT_FALSE(hits(lying, {1, 1, 1.35}, {1, 5, 1.35}));
}

TEST(RayCaster, Sphere) {
  const Vector3d centre(1, 2, 3);
  const Solid s = sphere(centre, 0.5);
  EXPECT_TRUE(hits(s, centre - Vector3d(3, 0, 0), centre + Vector3d(3, 0, 0)));
  EXPECT_TRUE(hits(s, centre + Vector3d(-3, 0.49, 0), centre + Vector3d(3, 0.49, 0)));
  EXPECT_FALSE(hits(s, centre + Vector3d(-3, 0.51, 0), centre + Vector3d(3, 0.51, 0)));
  // Nearly tangent lines, on either side of the surface.
  const Vector3d dir = Vector3d(1, 1, 1).normalized();
  const Vector3d normal = Vector3d(1, -1, 0).normalized();
  EXPECT_TRUE(hits(s, centre + 0.5 * (1 - 1e-6) * normal - 4 * dir,
                   centre + 0.5 * (1 - 1e-6) * normal + 4 * dir));
  EXPECT_FALSE(hits(s, centre + 0.5 * (1 + 1e-6) * normal - 4 * dir,
                    centre + 0.5 * (1 + 1e-6) * normal + 4 * dir));
  // A segment that points at the sphere but stops short, and one that starts beyond it.
  EXPECT_FALSE(hits(s, centre - Vector3d(3, 0, 0), centre - Vector3d(0.51, 0, 0)));
  EXPECT_FALSE(hits(s, centre + Vector3d(0.51, 0, 0), centre + Vector3d(3, 0, 0)));
  EXPECT_TRUE(hits(s, centre - Vector3d(3, 0, 0), centre - Vector3d(0.49, 0, 0)));
}

TEST(RayCaster, SegmentEndingJustBeforeASolidDoesNotHit) {
  const Solid unit = testing::box(0, 0, 0, 1, 1, 1);
  EXPECT_FALSE(hits(unit, {-2, 0, 0}, {-0.5 - 1e-3, 0, 0}));
  EXPECT_FALSE(hits(unit, {-2, 0, 0}, {-0.5 - 1e-5, 0, 0}));
  EXPECT_TRUE(hits(unit, {-2, 0, 0}, {-0.5 + 1e-3, 0, 0}));
  // End points are excluded by a small margin: a segment ending on the surface (a probe point on
  // a face) or starting on it and leaving does not count as passing through.
  EXPECT_FALSE(hits(unit, {-2, 0, 0}, {-0.5, 0, 0}));
  EXPECT_FALSE(hits(unit, {0.5, 0, 0}, {2, 0, 0}));
  // Starting inside does.
  EXPECT_TRUE(hits(unit, {0.4, 0, 0}, {2, 0, 0}));
  // A degenerate segment never hits, even inside.
  EXPECT_FALSE(hits(unit, {0, 0, 0}, {0, 0, 0}));
  const Solid c = cylinder({0, 0, 0}, 0.5, 2.0);
  EXPECT_FALSE(hits(c, {-2, 0, 0}, {-0.5 - 1e-4, 0, 0}));
  EXPECT_FALSE(hits(c, {0, 0, 3}, {0, 0, 1 + 1e-4}));
}

TEST(RayCaster, ParallelToFaces) {
  const Solid unit = testing::box(0, 0, 0, 1, 1, 1);
  // Parallel to a face just outside and just inside; along an axis (zero direction components).
  EXPECT_FALSE(hits(unit, {-2, 0.5 + 1e-9, 0}, {2, 0.5 + 1e-9, 0}));
  EXPECT_TRUE(hits(unit, {-2, 0.5 - 1e-9, 0}, {2, 0.5 - 1e-9, 0}));
  EXPECT_FALSE(hits(unit, {-2, 0, -0.5 - 1e-9}, {2, 0, -0.5 - 1e-9}));
  EXPECT_TRUE(hits(unit, {-2, 0.49, 0.49}, {2, 0.49, 0.49}));
  EXPECT_FALSE(hits(unit, {-2, 0.49, 0.51}, {2, 0.49, 0.51}));
  // Parallel segment that lies inside the slab but ends before reaching the box.
  EXPECT_FALSE(hits(unit, {-2, 0, 0}, {-1, 0, 0}));
}

TEST(RayCaster, AnyBlocksAndIndices) {
  RayCaster caster;
  EXPECT_EQ(caster.size(), 0);
  EXPECT_FALSE(caster.anyBlocks({-5, 0, 0}, {5, 0, 0}));
  EXPECT_EQ(caster.add(testing::box(0, 2, 0, 1, 1, 1)), 0);
  EXPECT_EQ(caster.add(sphere({0, -2, 0}, 0.5)), 1);
  EXPECT_EQ(caster.add(cylinder({2, 0, 0}, 0.3, 1)), 2);
  EXPECT_EQ(caster.size(), 3);
  EXPECT_FALSE(caster.anyBlocks({-5, 0, 0}, {1, 0, 0}));
  EXPECT_TRUE(caster.anyBlocks({-5, 0, 0}, {5, 0, 0}));
  EXPECT_TRUE(caster.blocks(2, {-5, 0, 0}, {5, 0, 0}));
  EXPECT_FALSE(caster.blocks(0, {-5, 0, 0}, {5, 0, 0}));
  EXPECT_TRUE(caster.blocks(0, {0, 0, 0}, {0, 5, 0}));
  EXPECT_FALSE(caster.blocks(1, {0, 0, 0}, {0, 5, 0}));
  EXPECT_TRUE(caster.blocks(1, {0, 0, 0}, {0, -5, 0}));
  EXPECT_TRUE(caster.anyBlocks({0, 0, 0}, {0, -5, 0}));
}

TEST(RayCaster, SegmentHitsShapeHonoursTheParameterRange) {
  Shape box;
  box.type = ShapeType::kBox;
  box.size = Vector3d(1, 1, 1);
  // The segment from x = -2 to 2 is inside the box for t in [0.375, 0.625].
  EXPECT_TRUE(RayCaster::segmentHitsShape(box, {-2, 0, 0}, {2, 0, 0}, 0.0, 1.0));
  EXPECT_FALSE(RayCaster::segmentHitsShape(box, {-2, 0, 0}, {2, 0, 0}, 0.0, 0.37));
  EXPECT_FALSE(RayCaster::segmentHitsShape(box, {-2, 0, 0}, {2, 0, 0}, 0.63, 1.0));
  EXPECT_TRUE(RayCaster::segmentHitsShape(box, {-2, 0, 0}, {2, 0, 0}, 0.6, 1.0));
  Shape sph;
  sph.type = ShapeType::kSphere;
  sph.radius = 1.0;
  EXPECT_FALSE(RayCaster::segmentHitsShape(sph, {-3, 0, 0}, {3, 0, 0}, 0.0, 0.3));
  EXPECT_TRUE(RayCaster::segmentHitsShape(sph, {-3, 0, 0}, {3, 0, 0}, 0.0, 0.34));
  Shape cyl;
  cyl.type = ShapeType::kCylinder;
  cyl.radius = 1.0;
  cyl.length = 2.0;
  EXPECT_FALSE(RayCaster::segmentHitsShape(cyl, {-3, 0, 0}, {3, 0, 0}, 0.7, 1.0));
  EXPECT_TRUE(RayCaster::segmentHitsShape(cyl, {-3, 0, 0}, {3, 0, 0}, 0.66, 1.0));
}

/// Is the point (in the shape's frame) inside the shape grown by `eps` (negative: shrunk)?
bool insideLocal(const Shape& shape, const Vector3d& p, double eps) {
  switch (shape.type) {
    case ShapeType::kBox:
      return (p.cwiseAbs() - 0.5 * shape.size).maxCoeff() <= eps;
    case ShapeType::kCylinder:
      return std::hypot(p.x(), p.y()) <= shape.radius + eps &&
             std::fabs(p.z()) <= 0.5 * shape.length + eps;
    case ShapeType::kSphere:
      return p.norm() <= shape.radius + eps;
  }
  return false;
}

TEST(RayCaster, AgreesWithDenseSamplingOnRandomSegments) {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> size(0.1, 1.5);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI);
  constexpr int kSamples = 3000;
  int hits_seen = 0, misses_seen = 0;
  for (int trial = 0; trial < 600; ++trial) {
    Solid s;
    s.shape.type = static_cast<ShapeType>(trial % 3);
    s.shape.size = Vector3d(size(rng), size(rng), size(rng));
    s.shape.radius = 0.5 * size(rng);
    s.shape.length = size(rng);
    s.pose.position = Vector3d(u(rng), u(rng), u(rng));
    s.pose.roll = angle(rng);
    s.pose.pitch = angle(rng);
    s.pose.yaw = angle(rng);
    const Vector3d a(2 * u(rng), 2 * u(rng), 2 * u(rng));
    // b roughly opposite a, so that many segments pass near the solid.
    const Vector3d b = -a + Vector3d(u(rng), u(rng), u(rng));
    const Eigen::Isometry3d to_local = s.pose.isometry().inverse();
    const double step = (b - a).norm() / kSamples;
    bool deep = false, near = false;  // a sample well inside; a sample within a step
    for (int k = 1; k < kSamples; ++k) {
      const Vector3d p = to_local * (a + (b - a) * (static_cast<double>(k) / kSamples));
      deep |= insideLocal(s.shape, p, -1e-3);
      near |= insideLocal(s.shape, p, step);
    }
    const bool blocked = hits(s, a, b);
    if (deep) {
      EXPECT_TRUE(blocked) << "trial " << trial;
    }
    if (!near) {
      EXPECT_FALSE(blocked) << "trial " << trial;
    }
    hits_seen += blocked;
    misses_seen += !blocked;
  }
  // Both outcomes occur often enough for the comparison to mean something.
  EXPECT_GT(hits_seen, 100);
  EXPECT_GT(misses_seen, 100);
}

}  // namespace
}  // namespace pto::core
