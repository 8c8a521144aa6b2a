#pragma once

// Limits on user input, in one place: hard caps against abuse (a scene is user input and may come
// over the network) and the bounds of valid option values. validateScene (scene_validator.h)
// enforces them.

#include <cstddef>

namespace pto::core::limits {

// Hard caps on a scene's size.
inline constexpr std::size_t kMaxHypotheses = 4096;       ///< explicit list, excluded list
inline constexpr std::size_t kMaxObjects = 64;            ///< uncertain objects
inline constexpr std::size_t kMaxStatesPerObject = 64;    ///< states of one uncertain object
inline constexpr std::size_t kMaxSolids = 10000;          ///< obstacles + state solids + probes
inline constexpr std::size_t kMaxGoals = 1000;            ///< goal regions

// Strings: every id and name of a scene (ids, state, hypothesis, goal, solid and link names,
// the state names they refer to) and its description, bytes.
inline constexpr std::size_t kMaxNameLength = 128;
inline constexpr std::size_t kMaxDescriptionLength = 4096;

// Camera.
inline constexpr double kMaxHorizontalFovDeg = 180.0;     ///< exclusive; the lower bound is 0
inline constexpr int kMaxImageSize = 4096;                ///< width and height, pixels
inline constexpr int kMaxProbeResolution = 16;            ///< probe points per axis

// Priors and sampler fractions must sum to 1 within this.
inline constexpr double kSumTolerance = 1e-6;

/// Smallest fraction of uniform samples: the uniform sampler is what keeps the planner
/// asymptotically optimal, so it may not be switched off.
inline constexpr double kMinUniformSamplerFraction = 0.05;

/// Smallest gamma_factor: below 1 the connection rule loses asymptotic optimality.
inline constexpr double kMinGammaFactor = 1.0;

}  // namespace pto::core::limits
