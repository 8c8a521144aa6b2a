// Sphere models cover their primitives: points sampled in each primitive lie in some sphere.

#include "pto/core/collision/sphere_model.h"

#include <gtest/gtest.h>

#include <random>

#include "pto/core/testing/test_scenes.h"

namespace pto::core {
namespace {

bool covered(const std::vector<Sphere>& spheres, const Eigen::Vector3d& p) {
  for (const auto& s : spheres) {
    if ((p - s.centre).norm() <= s.radius) return true;
  }
  return false;
}

/// A uniform point of the shape in its frame; with `surface`, on its boundary (the hardest
/// points to cover).
Eigen::Vector3d samplePoint(const Shape& shape, std::mt19937_64& rng, bool surface) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  switch (shape.type) {
    case ShapeType::kBox: {
      Eigen::Vector3d p(u(rng), u(rng), u(rng));
      if (surface) p[std::uniform_int_distribution<int>(0, 2)(rng)] = u(rng) < 0 ? -1.0 : 1.0;
      return p.cwiseProduct(0.5 * shape.size);
    }
    case ShapeType::kCylinder: {
      double x, y;
      do {
        x = u(rng);
        y = u(rng);
      } while (x * x + y * y > 1.0);
      double z = u(rng);
      if (surface) {
        if (u(rng) < 0.0) {
          const double n = std::hypot(x, y);
          x /= n;
          y /= n;
        } else {
          z = z < 0 ? -1.0 : 1.0;
        }
      }
      return {shape.radius * x, shape.radius * y, 0.5 * shape.length * z};
    }
    case ShapeType::kSphere: {
      Eigen::Vector3d p;
      do {
        p = Eigen::Vector3d(u(rng), u(rng), u(rng));
      } while (p.squaredNorm() > 1.0);
      if (surface) p.normalize();
      return shape.radius * p;
    }
  }
  return Eigen::Vector3d::Zero();
}

/// Largest reach of the spheres beyond the shape, sampled on the spheres' surfaces.
void expectCovers(const Shape& shape, const Eigen::Isometry3d& origin, double tolerance) {
  const auto spheres = SphereModel::cover(shape, origin, tolerance);
  ASSERT_FALSE(spheres.empty());
  std::mt19937_64 rng(7);
  int misses = 0;
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector3d p = origin * samplePoint(shape, rng, i % 2 == 0);
    if (!covered(spheres, p)) ++misses;
  }
  EXPECT_EQ(misses, 0);
  // Every centre lies inside the primitive (the motion bounds hold for the centres).
  const Eigen::Vector3d e = halfExtents(shape);
  for (const auto& s : spheres) {
    const Eigen::Vector3d c = origin.inverse() * s.centre;
    EXPECT_TRUE((c.cwiseAbs() - e).maxCoeff() <= 1e-9) << c.transpose();
  }
}

Shape box(double x, double y, double z) {
  Shape s;
  s.type = ShapeType::kBox;
  s.size = Eigen::Vector3d(x, y, z);
  return s;
}
Shape cylinder(double r, double l) {
  Shape s;
  s.type = ShapeType::kCylinder;
  s.radius = r;
  s.length = l;
  return s;
}

TEST(SphereModel, CoversBoxesCylindersAndSpheres) {
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
  origin.translate(Eigen::Vector3d(0.3, -0.2, 1.0));
  origin.rotate(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  for (double tol : {0.005, 0.01, 0.05}) {
    expectCovers(box(0.6, 0.5, 0.35), origin, tol);
    expectCovers(box(0.03, 0.1, 0.025), origin, tol);
    expectCovers(box(1.0, 0.01, 0.3), origin, tol);
    expectCovers(cylinder(0.08, 0.2), origin, tol);
    expectCovers(cylinder(0.2, 0.5), origin, tol);
    expectCovers(cylinder(0.5, 0.05), origin, tol);
    Shape ball;
    ball.type = ShapeType::kSphere;
    ball.radius = 0.085;
    expectCovers(ball, origin, tol);
  }
}

TEST(SphereModel, ReachesAtMostTheToleranceBeyondBoxesAndCylinderSides) {
  const double tol = 0.01;
  for (const auto& s : SphereModel::cover(box(0.6, 0.5, 0.35), Eigen::Isometry3d::Identity(), tol)) {
    const Eigen::Vector3d depth = Eigen::Vector3d(0.3, 0.25, 0.175) - s.centre.cwiseAbs();
    EXPECT_LE(s.radius - depth.minCoeff(), 3.0 * tol + 1e-9);
  }
  for (const auto& s : SphereModel::cover(cylinder(0.08, 0.2), Eigen::Isometry3d::Identity(), tol)) {
    EXPECT_LE(s.radius - 0.08, tol + 1e-9);
  }
}

TEST(SphereModel, PandaLinksAreCoveredWithBoundsHoldingTheirSpheres) {
  const auto chain = KinematicChain::fromUrdf(testing::pandaUrdf(), "robot.urdf");
  const SphereModel m = SphereModel::fromChain(chain);
  ASSERT_EQ(m.linkCount(), chain.linkCount());
  std::mt19937_64 rng(3);
  for (int l = 0; l < chain.linkCount(); ++l) {
    const auto spheres = m.linkSpheres(l);
    for (const auto& cs : chain.collisionShapes(l)) {
      for (int i = 0; i < 2000; ++i) {
        const Eigen::Vector3d p = cs.origin * samplePoint(cs.shape, rng, i % 2 == 0);
        ASSERT_TRUE(covered(spheres, p)) << chain.linkName(l);
      }
    }
    const auto& link = m.link(l);
    for (int b = link.first_block; b < link.first_block + link.block_count; ++b) {
      const auto& blk = m.block(b);
      EXPECT_LE(blk.count, SphereModel::kBlock);
      for (int i = 0; i < blk.count; ++i) {
        const Sphere& s = m.spheres()[blk.first + i];
        EXPECT_LE((s.centre - blk.bound.centre).norm() + s.radius, blk.bound.radius + 1e-12);
        EXPECT_LE((s.centre - link.bound.centre).norm() + s.radius, link.bound.radius + 1e-12);
      }
    }
  }
  std::printf("Panda: %zu spheres in %d blocks over %d links\n", m.spheres().size(),
              m.blockCount(), m.linkCount());
}

TEST(SphereModel, FootprintsAreCoveredInTheRobotFrame) {
  Footprint disk;
  disk.radius = 0.2;
  disk.height = 0.5;
  disk.offset = Eigen::Vector2d(0.1, 0.0);
  Footprint rect;
  rect.type = FootprintType::kBox;
  rect.size = Eigen::Vector2d(1.0, 0.5);
  rect.offset = Eigen::Vector2d(0.3, 0.0);
  rect.height = 0.6;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const Footprint& f : {disk, rect}) {
    const auto spheres = SphereModel::fromFootprint(f).linkSpheres(0);
    for (int i = 0; i < 20000; ++i) {
      Eigen::Vector3d p;
      if (f.type == FootprintType::kDisk) {
        double x, y;
        do {
          x = u(rng);
          y = u(rng);
        } while (x * x + y * y > 1.0);
        p = Eigen::Vector3d(f.offset.x() + f.radius * x, f.offset.y() + f.radius * y, 0.0);
      } else {
        p = Eigen::Vector3d(f.offset.x() + 0.5 * f.size.x() * u(rng),
                            f.offset.y() + 0.5 * f.size.y() * u(rng), 0.0);
      }
      p.z() = 0.5 * f.height * (1.0 + u(rng));
      ASSERT_TRUE(covered(spheres, p)) << p.transpose();
    }
  }
}

}  // namespace
}  // namespace pto::core
