#include "pto/client/picture_layout.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace pto::client::internal {
namespace {

constexpr double kReferenceWidthPx = 1200.0;
constexpr double kMinScale = 0.6;      // smaller, text would be unreadable
constexpr double kViewPadding = 0.04;  // margin around the bounds, fraction of the larger side
constexpr double kMaxMapAspect = 2.0;  // the map is at most this many times taller than wide
constexpr std::size_t kMaxTextBytes = 80;
constexpr std::size_t kMaxLegendHypotheses = 40;  // the legend lists at most this many

// Hypotheses: Tableau 10 without its grey (grey is for obstacles), the yellow darkened a little.
constexpr Rgb kHypothesisPalette[] = {
    hexColour(0x4e79a7), hexColour(0xf28e2b), hexColour(0xe15759),
    hexColour(0x76b7b2), hexColour(0x59a14f), hexColour(0xd7b335),
    hexColour(0xb07aa1), hexColour(0xff9da7), hexColour(0x9c755f)};
// Uncertain objects: darker hues, so that filled solids do not read as trajectories.
constexpr Rgb kObjectPalette[] = {hexColour(0x7b3294), hexColour(0x00807a), hexColour(0xc51b7d),
                                  hexColour(0x8c6d1f), hexColour(0x2c5fa8), hexColour(0xd95f0e)};

}  // namespace

Rgb hypothesisColour(int hypothesis) {
  const auto i = static_cast<std::size_t>(hypothesis);
  const std::size_t n = std::size(kHypothesisPalette);
  const Rgb base = kHypothesisPalette[i % n];
  switch (i / n % 3) {
    case 1:
      return {0.6 * base.r, 0.6 * base.g, 0.6 * base.b};
    case 2:
      return {0.55 * base.r + 0.45, 0.55 * base.g + 0.45, 0.55 * base.b + 0.45};
    default:
      return base;
  }
}

Rgb objectColour(int index) {
  return kObjectPalette[static_cast<std::size_t>(index) % std::size(kObjectPalette)];
}

// ---- Text ---------------------------------------------------------------------------------------

void setFont(cairo_t* cr, double size, bool bold) {
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
}

double textWidth(cairo_t* cr, const std::string& text) {
  cairo_text_extents_t extents;
  cairo_text_extents(cr, text.c_str(), &extents);
  return extents.x_advance;
}

// Drops characters (whole UTF-8 sequences) from the end until the text fits, marking the cut.
std::string fitText(cairo_t* cr, std::string text, double max_width) {
  if (text.size() > kMaxTextBytes) text.resize(kMaxTextBytes);
  static const std::string kEllipsis = "\xe2\x80\xa6";
  bool cut = text.size() == kMaxTextBytes;
  while (!text.empty() && textWidth(cr, cut ? text + kEllipsis : text) > max_width) {
    text.pop_back();
    while (!text.empty() && (static_cast<unsigned char>(text.back()) & 0xc0u) == 0x80u) {
      text.pop_back();
    }
    cut = true;
  }
  // A cut may leave the lead byte of a sequence without its continuation bytes.
  if (cut && !text.empty() && (static_cast<unsigned char>(text.back()) & 0x80u) != 0) {
    text.pop_back();
  }
  return cut ? text + kEllipsis : text;
}

// ---- Geometry in pixels -------------------------------------------------------------------------

double PxRect::overlap(const PxRect& o) const {
  const double dx = std::min(right(), o.right()) - std::max(x, o.x);
  const double dy = std::min(bottom(), o.bottom()) - std::max(y, o.y);
  return dx > 0 && dy > 0 ? dx * dy : 0.0;
}

bool PxRect::contains(const PxRect& o) const {
  return o.x >= x && o.y >= y && o.right() <= right() && o.bottom() <= bottom();
}

// ---- Legend and layout --------------------------------------------------------------------------

namespace {

// A legend entry without a colour of its own.
LegendItem symbol(Swatch swatch, std::string text) {
  LegendItem item;
  item.swatch = swatch;
  item.text = std::move(text);
  return item;
}

}  // namespace

std::vector<LegendSection> legendSections(const SceneModel& scene, const TreeModel* tree,
                                          const PictureOptions& options) {
  LegendSection s;
  s.heading = scene.id.empty() ? "scene" : "scene " + scene.id;
  if (!scene.obstacles.empty()) s.items.push_back(symbol(Swatch::kObstacle, "static obstacle"));
  s.items.push_back(symbol(Swatch::kBounds, "robot bounds"));
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const ObjectModel& object = scene.objects[i];
    const Rgb hue = objectColour(static_cast<int>(i));
    for (std::size_t j = 0; j < object.states.size(); ++j) {
      const auto& state = object.states[j];
      const bool empty = state.solids.empty();
      s.items.push_back({empty ? Swatch::kNone : Swatch::kState,
                         object.id + ": " + state.name + (empty ? " (nothing there)" : ""), hue,
                         static_cast<int>(j), false});
    }
    if (object.probe) s.items.push_back({Swatch::kProbe, object.id + ": probe", hue, 0, false});
  }
  if (scene.start) s.items.push_back(symbol(Swatch::kStart, "start"));
  if (!scene.goals.empty()) s.items.push_back(symbol(Swatch::kGoal, "goal region"));
  std::vector<LegendSection> sections{s};
  if (tree == nullptr) return sections;

  LegendSection t;
  t.heading = "path tree: expected cost " + formatNumber("%.2f", tree->expected_cost) +
              ", solved probability " + formatNumber("%.3g", tree->solved_probability);
  const std::size_t count = tree->names.size();
  const std::size_t shown = count > kMaxLegendHypotheses ? kMaxLegendHypotheses - 1 : count;
  for (std::size_t h = 0; h < shown; ++h) {
    const int hi = static_cast<int>(h);
    const std::string cost = costText(*tree, hi);
    t.items.push_back({Swatch::kHypothesis, tree->names[h] + (cost.empty() ? "" : "   " + cost),
                       hypothesisColour(hi), 0, tree->unsolved[h]});
  }
  if (shown < count) {
    t.items.push_back(
        symbol(Swatch::kNone, "and " + std::to_string(count - shown) + " more hypotheses"));
  }
  const auto has = [&](auto predicate) {
    return std::any_of(tree->nodes.begin(), tree->nodes.end(), predicate);
  };
  if (has([](const NodeModel& n) { return n.belief.size() > 1 && n.path.size() > 1; })) {
    t.items.push_back(symbol(Swatch::kShared, "shared by several hypotheses"));
  }
  if (has([](const NodeModel& n) { return n.kind == v1::PathTreeNode::OBSERVATION; })) {
    t.items.push_back(symbol(Swatch::kObservation, "observation"));
    if (options.show_fov) t.items.push_back(symbol(Swatch::kFov, "camera field of view"));
  }
  sections.push_back(t);
  return sections;
}

namespace {

LegendLayout layoutLegend(cairo_t* measure, const std::vector<LegendSection>& sections, double left,
                          double top, double width, double s) {
  const double padding = 10 * s;
  const double row = 19 * s;
  const double swatch_w = 28 * s;
  const double swatch_h = 12 * s;
  const double text_gap = 8 * s;
  const double column_gap = 22 * s;
  const double inner = width - 2 * padding;
  LegendLayout legend;
  double y = top + padding;
  for (const LegendSection& section : sections) {
    setFont(measure, kFontLegend * s, true);
    legend.headings.push_back(
        {fitText(measure, section.heading, inner), left + padding, y + 0.8 * row});
    y += row;
    setFont(measure, kFontLegend * s);
    double text_w = 0.0;
    for (const LegendItem& item : section.items)
      text_w = std::max(text_w, textWidth(measure, item.text));
    const double max_text = inner - swatch_w - text_gap;
    const double column = swatch_w + text_gap + std::min(text_w, max_text) + column_gap;
    const int n = static_cast<int>(section.items.size());
    const int columns =
        std::clamp(static_cast<int>((inner + column_gap) / column), 1, std::max(n, 1));
    const int rows = (n + columns - 1) / columns;
    for (int i = 0; i < n; ++i) {
      LegendItem item = section.items[static_cast<std::size_t>(i)];
      item.text = fitText(measure, item.text, max_text);
      const PxRect swatch{left + padding + (i / rows) * column,
                          y + (i % rows) * row + 0.5 * (row - swatch_h), swatch_w, swatch_h};
      legend.items.emplace_back(std::move(item), swatch);
    }
    y += rows * row + 0.5 * row;
  }
  legend.box = {left, top, width, y - top + padding - 0.5 * row};
  return legend;
}

}  // namespace

Layout computeLayout(const SceneModel& scene, const std::vector<LegendSection>& legend,
                     const PictureOptions& options, cairo_t* measure) {
  Layout layout;
  layout.width = options.width_px;
  const double s = std::max(kMinScale, options.width_px / kReferenceWidthPx);
  layout.s = s;
  const double pad = kViewPadding * std::max(scene.bounds.width(), scene.bounds.height());
  layout.view = {scene.bounds.x_min - pad, scene.bounds.x_max + pad, scene.bounds.y_min - pad,
                 scene.bounds.y_max + pad};
  const double margin_left = 48 * s;
  const double margin_right = 18 * s;
  layout.title_baseline = 32 * s;
  const double top = options.title.empty() ? 16 * s : 48 * s;
  const double available = options.width_px - margin_left - margin_right;
  double ppm = available / layout.view.width();
  if (layout.view.height() * ppm > kMaxMapAspect * options.width_px) {
    ppm = kMaxMapAspect * options.width_px / layout.view.height();
  }
  const double map_w = layout.view.width() * ppm;
  layout.map = {margin_left + 0.5 * (available - map_w), top, map_w, layout.view.height() * ppm};
  layout.to_px = {ppm, layout.map.x, layout.map.y, layout.view.x_min, layout.view.y_max};
  layout.ticks_baseline = layout.map.bottom() + 16 * s;
  layout.scale_bar_y = layout.ticks_baseline + 18 * s;
  layout.legend = layoutLegend(measure, legend, margin_right, layout.scale_bar_y + 28 * s,
                               options.width_px - 2 * margin_right, s);
  layout.height = static_cast<int>(std::ceil(layout.legend.box.bottom() + 14 * s));
  return layout;
}

// The smallest of 1, 2, 5 times a power of ten that is at least `x`.
double niceAtLeast(double x) {
  const double magnitude = std::pow(10.0, std::floor(std::log10(x)));
  for (const double f : {1.0, 2.0, 5.0}) {
    if (f * magnitude >= x * (1 - 1e-9)) return f * magnitude;
  }
  return 10 * magnitude;
}

// The largest of 1, 2, 5 times a power of ten that is at most `x`.
double niceAtMost(double x) {
  const double magnitude = std::pow(10.0, std::floor(std::log10(x)));
  for (const double f : {5.0, 2.0}) {
    if (f * magnitude <= x * (1 + 1e-9)) return f * magnitude;
  }
  return magnitude;
}

std::string metresText(double v) { return formatNumber("%g", std::abs(v) < 1e-9 ? 0.0 : v); }

// Offsets a polyline sideways by `d` pixels (positive: to the left of its direction), with mitred
// corners limited to 3 times the offset. Consecutive repeated points must have been removed.
std::vector<Point> offsetPolyline(const std::vector<Point>& points, double d) {
  if (points.size() < 2 || d == 0.0) return points;
  const auto normal = [&](std::size_t i) {  // left normal of segment i -> i + 1
    const Point t = points[i + 1] - points[i];
    return Point{t.y, -t.x} * (1.0 / norm(t));  // y grows downwards in the picture
  };
  std::vector<Point> out;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Point before = normal(i == 0 ? 0 : i - 1);
    const Point after = normal(i + 1 == points.size() ? i - 1 : i);
    Point m = before + after;
    const double length = norm(m);
    m = length < 1e-9 ? before : m * (1.0 / length);
    const double along = dot(m, before);
    out.push_back(points[i] + m * (d / std::max(along, 1.0 / 3.0)));
  }
  return out;
}

// The point at arc length min(distance, 45% of the length) along a polyline.
Point pointAlong(const std::vector<Point>& points, double distance) {
  double length = 0.0;
  for (std::size_t i = 0; i + 1 < points.size(); ++i) length += norm(points[i + 1] - points[i]);
  double left = std::min(distance, 0.45 * length);
  for (std::size_t i = 0; i + 1 < points.size(); ++i) {
    const Point d = points[i + 1] - points[i];
    const double l = norm(d);
    if (left <= l && l > 0.0) return points[i] + d * (left / l);
    left -= l;
  }
  return points.back();
}

std::vector<Point> withoutRepeats(const std::vector<Point>& points) {
  std::vector<Point> out;
  for (const Point& p : points) {
    if (out.empty() || norm(p - out.back()) > 0.25) out.push_back(p);
  }
  return out;
}

// The nodes' paths (or, for a tree without nodes, the trajectories), with the hypotheses of
// motions drawn along the same waypoints (twin subtrees after an observation) merged into one band.
std::vector<Band> treeBands(const TreeModel& tree, const Transform& to_px) {
  std::vector<Band> bands;
  std::map<std::vector<long long>, std::size_t> by_geometry;
  const auto add = [&](const std::vector<Point>& world, const std::vector<int>& hypotheses) {
    std::vector<Point> points;
    for (const Point& p : world) points.push_back(to_px(p));
    points = withoutRepeats(points);
    if (points.size() < 2) return;
    std::vector<long long> key;
    for (const Point& p : points) {
      key.push_back(std::llround(p.x * 100));
      key.push_back(std::llround(p.y * 100));
    }
    const auto [it, added] = by_geometry.emplace(std::move(key), bands.size());
    if (added) {
      bands.push_back({std::move(points), hypotheses});
      return;
    }
    std::vector<int>& merged = bands[it->second].hypotheses;
    merged.insert(merged.end(), hypotheses.begin(), hypotheses.end());
    std::sort(merged.begin(), merged.end());
    merged.erase(std::unique(merged.begin(), merged.end()), merged.end());
  };
  if (!tree.nodes.empty()) {
    for (const NodeModel& node : tree.nodes) add(node.path, node.belief);
  } else {
    for (const TrajectoryModel& t : tree.trajectories) add(t.waypoints, {t.hypothesis});
  }
  return bands;
}

}  // namespace pto::client::internal
