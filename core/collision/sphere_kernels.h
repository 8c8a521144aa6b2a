#pragma once

// SIMD distance kernels of the sphere checker (Google Highway, runtime dispatch to the best
// instruction set of the machine). Each answers, for one solid and one block of robot spheres in
// structure-of-arrays form, min over the spheres of (distance from the sphere's centre to the
// solid) - (the sphere's radius): negative or zero when a sphere touches the solid, otherwise the
// gap between the spheres and the solid. Floats; callers subtract an error margin (SphereWorld).

namespace pto::core::sphere_kernels {

/// Spheres per call: arrays of this many floats (SphereModel::kBlock). Padding slots hold spheres
/// far from everything (kFarAway, radius 0).
inline constexpr int kBlock = 16;
inline constexpr float kFarAway = 1e15F;

struct Block {
  const float* x;
  const float* y;
  const float* z;
  const float* r;
};

/// Box: centre c (3), rotation R row-major (9; box frame to world), half extents e (3).
[[nodiscard]] float boxGap(const float* params, const Block& spheres);
/// Cylinder: centre c (3), unit axis a (3), half length, radius.
[[nodiscard]] float cylinderGap(const float* params, const Block& spheres);
/// Sphere: centre c (3), radius.
[[nodiscard]] float sphereGap(const float* params, const Block& spheres);

/// Parameters per solid kind, in floats.
inline constexpr int kBoxParams = 15;
inline constexpr int kCylinderParams = 8;
inline constexpr int kSphereParams = 4;

}  // namespace pto::core::sphere_kernels
