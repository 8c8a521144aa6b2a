#pragma once

// Limits on user input, in one place: hard caps against abuse (a scene is user input and may come
// over the network) and the bounds of valid option values. validateScene (scene_validator.h)
// and HypothesisSpace enforce them. Every error about a limit names it, "(limit max_solids)":
// the name given beside each constant here and in docs/scene-format.md.

#include <cstddef>
#include <string>

namespace pto::core::limits {

// Hard caps on a scene's size.
/// max_explicit_hypotheses: the explicit list; also max_excluded_combinations (the excluded
/// list) and max_goal_hypotheses (the names a goal lists).
inline constexpr std::size_t kMaxHypotheses = 4096;
/// max_generated_hypotheses: hypotheses generated from the objects' states (all combinations).
inline constexpr std::size_t kMaxGeneratedHypotheses = 65536;
inline constexpr std::size_t kMaxObjects = 64;            ///< max_objects: uncertain objects
inline constexpr std::size_t kMaxStatesPerObject = 64;    ///< max_states_per_object
inline constexpr std::size_t kMaxSolids = 10000;          ///< max_solids: obstacles + state solids + probes
inline constexpr std::size_t kMaxGoals = 1000;            ///< max_goals: goal regions

// Strings: every id and name of a scene (ids, state, hypothesis, goal, solid and link names,
// the state names they refer to) and its description, bytes.
inline constexpr std::size_t kMaxNameLength = 128;
inline constexpr std::size_t kMaxDescriptionLength = 4096;

// Camera.
/// max_horizontal_fov_deg: exclusive; the lower bound is 0.
inline constexpr double kMaxHorizontalFovDeg = 180.0;
inline constexpr int kMaxImageSize = 4096;                ///< max_image_size: width and height, pixels
inline constexpr int kMaxProbeResolution = 16;            ///< max_probe_resolution: points per axis

// Sensors.
inline constexpr std::size_t kMaxSensors = 8;             ///< max_sensors: Robot::sensors
/// max_sensor_range: a range sensor's max_range, metres (a sanity bound on user input).
inline constexpr double kMaxSensorRange = 1.0e4;

// A robot's own collision spheres (Robot::spheres).
inline constexpr std::size_t kMaxRobotSpheres = 4096;     ///< max_robot_spheres: in all links
/// max_sphere_extent: |each centre coordinate| and each radius, metres.
inline constexpr double kMaxSphereExtent = 10.0;

/// How an error names the limit it hit: "(limit max_solids)".
inline std::string named(const char* limit) { return std::string("(limit ") + limit + ")"; }

// Priors and sampler fractions must sum to 1 within this.
inline constexpr double kSumTolerance = 1e-6;

/// Smallest fraction of uniform samples: the uniform sampler is what keeps the planner
/// asymptotically optimal, so it may not be switched off.
inline constexpr double kMinUniformSamplerFraction = 0.05;

/// Smallest gamma_factor: below 1 the connection rule loses asymptotic optimality.
inline constexpr double kMinGammaFactor = 1.0;

}  // namespace pto::core::limits
