#pragma once

// Top-down pictures of a scene and a path tree, as SVG or PNG (drawn with cairo), for the pto CLI
// (`pto render`, `pto plan --picture`) and for people reading a plan. Depends on the wire types
// only: the client side does not link the planner.
//
// The picture shows world x to the right and y up, with a metre grid, a scale bar and a legend:
// the robot's bounds, static obstacles (grey), each uncertain object in its own hue with one style
// per state, the start and the goals, and the tree: one colour per hypothesis, the hypotheses
// sharing a segment drawn side by side in a dark band (so shared prefixes stand out), unsolved
// trajectories dashed, observation nodes as diamonds with the camera's field of view (the view
// frustum seen from above, out to `far` along the optical axis, fading with distance; occlusion is
// not drawn), leaves labelled with their hypotheses and costs, and branches with what was seen.
// Motions are drawn as straight segments between waypoints (exact for DISK and SE2 robots; for
// cars, the curve between two waypoints is not).

#include <string>

#include "pto/v1/path_tree.pb.h"
#include "pto/v1/scene.pb.h"

namespace pto::client {

/// How a picture is drawn.
struct PictureOptions {
  /// Width of the picture, pixels; in [200, 8000]. The robot's bounds (plus a small margin) are
  /// fitted into it keeping their aspect ratio; the height follows from the map and the legend.
  int width_px = 1200;
  /// Label each leaf with its hypotheses' names and costs, and each observation node with the
  /// objects it looks at.
  bool label_branches = true;
  /// Draw the camera's field of view at each observation node.
  bool show_fov = true;
  /// Drawn at the top if non-empty.
  std::string title;
};

enum class PictureFormat { kSvg, kPng };

/// The format for a file name's extension: ".svg" or ".png", case-insensitive. Throws
/// std::invalid_argument naming the path otherwise.
[[nodiscard]] PictureFormat pictureFormatFor(const std::string& path);

/// Draws the scene and, unless `tree` is null, the path tree, and writes the picture to `path` in
/// the format of its extension (pictureFormatFor). Fields left unset take the defaults documented
/// in proto/pto/v1/scene.proto (bounds [-1, 1]^2, camera field of view 45 degrees and range 8 m,
/// ...). Throws std::invalid_argument naming the field ("scene.start", "tree.nodes[3].children[0]",
/// "options.width_px") for input it cannot draw: a configuration with fewer than 2 coordinates, a
/// node, hypothesis or leaf index out of range, a number that is not finite, empty bounds; and
/// std::runtime_error naming the path when the file cannot be written.
void writeTreePicture(const pto::v1::Scene& scene, const pto::v1::PathTree* tree,
                      const std::string& path, const PictureOptions& options = {});

}  // namespace pto::client
