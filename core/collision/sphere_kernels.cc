// Highway's dynamic dispatch: this file is compiled once per instruction set (foreach_target.h
// includes it again for each), and HWY_DYNAMIC_DISPATCH calls the best one the CPU supports.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "pto/core/collision/sphere_kernels.cc"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include "pto/core/collision/sphere_kernels.h"

HWY_BEFORE_NAMESPACE();
namespace pto::core::sphere_kernels {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// At most kBlock lanes, so that a block is a whole number of vectors on every target.
using D = hn::CappedTag<float, kBlock>;
using V = hn::Vec<D>;

/// The lanes' sphere centres minus c.
struct Delta {
  V x, y, z;
};
HWY_INLINE Delta LoadDelta(D d, const Block& s, int i, V cx, V cy, V cz) {
  return {hn::Sub(hn::LoadU(d, s.x + i), cx), hn::Sub(hn::LoadU(d, s.y + i), cy),
          hn::Sub(hn::LoadU(d, s.z + i), cz)};
}

float BoxGapImpl(const float* p, const Block& s) {
  const D d;
  const auto cx = hn::Set(d, p[0]), cy = hn::Set(d, p[1]), cz = hn::Set(d, p[2]);
  const auto r00 = hn::Set(d, p[3]), r01 = hn::Set(d, p[4]), r02 = hn::Set(d, p[5]);
  const auto r10 = hn::Set(d, p[6]), r11 = hn::Set(d, p[7]), r12 = hn::Set(d, p[8]);
  const auto r20 = hn::Set(d, p[9]), r21 = hn::Set(d, p[10]), r22 = hn::Set(d, p[11]);
  const auto ex = hn::Set(d, p[12]), ey = hn::Set(d, p[13]), ez = hn::Set(d, p[14]);
  const auto zero = hn::Zero(d);
  auto best = hn::Set(d, kFarAway);
  for (int i = 0; i < kBlock; i += static_cast<int>(hn::Lanes(d))) {
    const auto [dx, dy, dz] = LoadDelta(d, s, i, cx, cy, cz);
    // The centre in the box frame: R^T (p - c).
    const auto qx = hn::MulAdd(r20, dz, hn::MulAdd(r10, dy, hn::Mul(r00, dx)));
    const auto qy = hn::MulAdd(r21, dz, hn::MulAdd(r11, dy, hn::Mul(r01, dx)));
    const auto qz = hn::MulAdd(r22, dz, hn::MulAdd(r12, dy, hn::Mul(r02, dx)));
    const auto ox = hn::Max(hn::Sub(hn::Abs(qx), ex), zero);
    const auto oy = hn::Max(hn::Sub(hn::Abs(qy), ey), zero);
    const auto oz = hn::Max(hn::Sub(hn::Abs(qz), ez), zero);
    const auto dist = hn::Sqrt(hn::MulAdd(oz, oz, hn::MulAdd(oy, oy, hn::Mul(ox, ox))));
    best = hn::Min(best, hn::Sub(dist, hn::LoadU(d, s.r + i)));
  }
  return hn::GetLane(hn::MinOfLanes(d, best));
}

float CylinderGapImpl(const float* p, const Block& s) {
  const D d;
  const auto cx = hn::Set(d, p[0]), cy = hn::Set(d, p[1]), cz = hn::Set(d, p[2]);
  const auto ax = hn::Set(d, p[3]), ay = hn::Set(d, p[4]), az = hn::Set(d, p[5]);
  const auto hl = hn::Set(d, p[6]), radius = hn::Set(d, p[7]);
  const auto zero = hn::Zero(d);
  auto best = hn::Set(d, kFarAway);
  for (int i = 0; i < kBlock; i += static_cast<int>(hn::Lanes(d))) {
    const auto [dx, dy, dz] = LoadDelta(d, s, i, cx, cy, cz);
    const auto along = hn::MulAdd(az, dz, hn::MulAdd(ay, dy, hn::Mul(ax, dx)));
    // The radial part as a vector (no cancellation of |d|^2 - along^2).
    const auto px = hn::NegMulAdd(along, ax, dx);
    const auto py = hn::NegMulAdd(along, ay, dy);
    const auto pz = hn::NegMulAdd(along, az, dz);
    const auto radial = hn::Sqrt(hn::MulAdd(pz, pz, hn::MulAdd(py, py, hn::Mul(px, px))));
    const auto o_r = hn::Max(hn::Sub(radial, radius), zero);
    const auto o_a = hn::Max(hn::Sub(hn::Abs(along), hl), zero);
    const auto dist = hn::Sqrt(hn::MulAdd(o_a, o_a, hn::Mul(o_r, o_r)));
    best = hn::Min(best, hn::Sub(dist, hn::LoadU(d, s.r + i)));
  }
  return hn::GetLane(hn::MinOfLanes(d, best));
}

float SphereGapImpl(const float* p, const Block& s) {
  const D d;
  const auto cx = hn::Set(d, p[0]), cy = hn::Set(d, p[1]), cz = hn::Set(d, p[2]);
  const auto radius = hn::Set(d, p[3]);
  auto best = hn::Set(d, kFarAway);
  for (int i = 0; i < kBlock; i += static_cast<int>(hn::Lanes(d))) {
    const auto [dx, dy, dz] = LoadDelta(d, s, i, cx, cy, cz);
    const auto dist = hn::Sqrt(hn::MulAdd(dz, dz, hn::MulAdd(dy, dy, hn::Mul(dx, dx))));
    best = hn::Min(best, hn::Sub(hn::Sub(dist, hn::LoadU(d, s.r + i)), radius));
  }
  return hn::GetLane(hn::MinOfLanes(d, best));
}

}  // namespace HWY_NAMESPACE
}  // namespace pto::core::sphere_kernels
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace pto::core::sphere_kernels {

HWY_EXPORT(BoxGapImpl);
HWY_EXPORT(CylinderGapImpl);
HWY_EXPORT(SphereGapImpl);

float boxGap(const float* params, const Block& spheres) {
  return HWY_DYNAMIC_DISPATCH(BoxGapImpl)(params, spheres);
}
float cylinderGap(const float* params, const Block& spheres) {
  return HWY_DYNAMIC_DISPATCH(CylinderGapImpl)(params, spheres);
}
float sphereGap(const float* params, const Block& spheres) {
  return HWY_DYNAMIC_DISPATCH(SphereGapImpl)(params, spheres);
}

}  // namespace pto::core::sphere_kernels
#endif  // HWY_ONCE
