#pragma once

// Internal to pto::picture: what the picture's labels say and where they go (pixels).

#include <optional>
#include <string>
#include <vector>

#include "pto/client/picture_layout.h"
#include "pto/client/picture_model.h"

namespace pto::client::internal {

struct LabelLine {
  std::string text;
  std::optional<Rgb> swatch;  // a short line of the hypothesis' colour before the text
  bool dashed = false;        // the swatch: an unsolved hypothesis
};

struct Label {
  Point anchor;  // pixels
  std::vector<LabelLine> lines;
  bool minor = false;      // smaller, lighter and close to its anchor: what was seen on a branch
  bool droppable = false;  // left out rather than drawn over another label (the tree's labels)
};

/// The picture's labels in the order they are placed: the start, the goals, then with
/// `branches`: one per group of nearby leaves (the hypotheses ending there and their costs), what
/// each observation node looks at, and (minor) what was seen on each branch leaving one. `s`
/// scales reference pixels (Layout::s).
[[nodiscard]] std::vector<Label> pictureLabels(const SceneModel& scene, const TreeModel* tree,
                                               bool branches, const Transform& to_px, double s);

/// Places labels one after another inside an area, each where it covers least of what is
/// already there.
class LabelPlacer {
 public:
  LabelPlacer(PxRect area, double s);

  /// A square around a marker that labels must not cover.
  void keepFree(Point centre, double radius);
  /// The start (and its heading arrow), the goals' centres and the tree's nodes.
  void keepMarkersFree(const SceneModel& scene, const TreeModel* tree, const Transform& to_px);
  /// A line that labels should rather not cover: `weight` per 5 reference pixels of it.
  void avoid(const std::vector<Point>& polyline, bool closed, double weight);

  /// Where a w x h label goes near `anchor` (then reserved): the candidate box around it of
  /// least cost, counting leaving the area or covering other labels and markers (prohibitive),
  /// covering avoided lines, and the distance from the anchor. A minor label stays close; a minor
  /// or droppable one that would leave the area or cover another label or a marker gets no place.
  [[nodiscard]] std::optional<PxRect> place(const Label& label, double w, double h);

 private:
  // The weight of avoided lines in a box (whole grid cells).
  [[nodiscard]] double covered(const PxRect& box);

  PxRect area_;
  double s_;
  std::vector<PxRect> taken_;
  // Avoided lines: their weight per grid cell over the area, and its summed-area table (built
  // on the first query after a change).
  double cell_;
  int columns_;
  int rows_;
  std::vector<double> weights_;
  std::vector<double> sums_;
};

}  // namespace pto::client::internal
