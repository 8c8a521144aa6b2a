#pragma once

// Internal to pto::picture: where things go in a picture, in pixels (y down). Colours of the
// hypotheses and objects, text measuring, the legend's contents and arrangement, the map's
// placement and scale, and the tree's motions as bands of hypotheses.
//
// Sizes written as numbers here and in tree_picture.cc are "reference pixels", pixels at a
// 1200 px wide picture; Layout::s scales them to the picture's width.

#include <string>
#include <utility>
#include <vector>

#include <cairo.h>

#include "pto/client/picture_model.h"
#include "pto/client/tree_picture.h"

namespace pto::client::internal {

// Font sizes, reference pixels.
inline constexpr double kFontLabel = 12.0;
inline constexpr double kFontMinorLabel = 10.5;
inline constexpr double kFontLegend = 13.0;
inline constexpr double kFontTick = 11.0;
inline constexpr double kFontTitle = 20.0;

struct Rgb {
  double r = 0.0;
  double g = 0.0;
  double b = 0.0;
};

constexpr Rgb hexColour(unsigned hex) {
  return {((hex >> 16) & 0xffu) / 255.0, ((hex >> 8) & 0xffu) / 255.0, (hex & 0xffu) / 255.0};
}

/// A qualitative palette, then darker and lighter variants of it, then again.
[[nodiscard]] Rgb hypothesisColour(int hypothesis);
/// The hue of scene.objects[index].
[[nodiscard]] Rgb objectColour(int index);

// ---- Text ---------------------------------------------------------------------------------------

void setFont(cairo_t* cr, double size, bool bold = false);
[[nodiscard]] double textWidth(cairo_t* cr, const std::string& text);
/// The text, cut (whole UTF-8 sequences, marked with an ellipsis) to fit `max_width` and at most
/// 80 bytes, in the current font.
[[nodiscard]] std::string fitText(cairo_t* cr, std::string text, double max_width);

// ---- Geometry in pixels -------------------------------------------------------------------------

struct PxRect {
  double x = 0.0;
  double y = 0.0;
  double w = 0.0;
  double h = 0.0;
  [[nodiscard]] double right() const { return x + w; }
  [[nodiscard]] double bottom() const { return y + h; }
  [[nodiscard]] double overlap(const PxRect& o) const;
  [[nodiscard]] bool contains(const PxRect& o) const;
};

/// World metres to picture pixels (y down).
struct Transform {
  double ppm = 1.0;  // pixels per metre
  double left = 0.0;
  double top = 0.0;
  double x_min = 0.0;
  double y_max = 0.0;
  [[nodiscard]] Point operator()(Point w) const {
    return {left + (w.x - x_min) * ppm, top + (y_max - w.y) * ppm};
  }
};

/// Offsets a polyline sideways by `d` (positive: to the left of its direction on the picture),
/// mitring corners up to 3 times the offset. Consecutive points must differ.
[[nodiscard]] std::vector<Point> offsetPolyline(const std::vector<Point>& points, double d);
/// The point at arc length min(distance, 45% of the length) along a polyline.
[[nodiscard]] Point pointAlong(const std::vector<Point>& points, double distance);
/// The polyline without points within a quarter pixel of the one before.
[[nodiscard]] std::vector<Point> withoutRepeats(const std::vector<Point>& points);

/// One motion of the tree and the hypotheses that follow it, in pixels.
struct Band {
  std::vector<Point> points;    // no repeats, at least 2
  std::vector<int> hypotheses;  // sorted
};

/// The nodes' paths (for a tree without nodes, the trajectories) as bands; motions along the same
/// waypoints (twin subtrees after an observation) are one band with all their hypotheses.
[[nodiscard]] std::vector<Band> treeBands(const TreeModel& tree, const Transform& to_px);

// ---- Scales -------------------------------------------------------------------------------------

/// The smallest of 1, 2, 5 times a power of ten that is at least `x` (> 0).
[[nodiscard]] double niceAtLeast(double x);
/// The largest of 1, 2, 5 times a power of ten that is at most `x` (> 0).
[[nodiscard]] double niceAtMost(double x);
/// A coordinate or length for the picture: "2.5", "0", "-1".
[[nodiscard]] std::string metresText(double v);

// ---- Legend and layout --------------------------------------------------------------------------

enum class Swatch {
  kNone,
  kObstacle,
  kBounds,
  kState,
  kProbe,
  kStart,
  kGoal,
  kHypothesis,
  kShared,
  kObservation,
  kFov
};

struct LegendItem {
  Swatch swatch = Swatch::kNone;
  std::string text;
  Rgb colour;
  int style = 0;  // kState: the state's index
  bool dashed = false;
};

struct LegendSection {
  std::string heading;
  std::vector<LegendItem> items;
};

/// The legend of a picture: the scene's things, then the tree's hypotheses and symbols.
[[nodiscard]] std::vector<LegendSection> legendSections(const SceneModel& scene,
                                                        const TreeModel* tree,
                                                        const PictureOptions& options);

struct PlacedText {
  std::string text;
  double x = 0.0;  // left end of the baseline
  double y = 0.0;
};

struct LegendLayout {
  PxRect box;
  std::vector<PlacedText> headings;
  std::vector<std::pair<LegendItem, PxRect>> items;  // the swatch's rectangle; text to its right
};

struct Layout {
  double s = 1.0;  // scale of the reference pixels
  int width = 0;
  int height = 0;
  WorldRect view;  // the bounds with a margin
  PxRect map;
  Transform to_px;
  double ticks_baseline = 0.0;  // x tick labels under the map
  double scale_bar_y = 0.0;
  double title_baseline = 0.0;
  LegendLayout legend;
};

/// The bounds (plus a margin) fitted into the width keeping their aspect, the scale bar and the
/// legend in columns under the map; `measure` measures text.
[[nodiscard]] Layout computeLayout(const SceneModel& scene,
                                   const std::vector<LegendSection>& legend,
                                   const PictureOptions& options, cairo_t* measure);

}  // namespace pto::client::internal
