#include "pto/client/tree_picture.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <cairo-svg.h>
#include <cairo.h>

#include "pto/client/picture_labels.h"
#include "pto/client/picture_layout.h"
#include "pto/client/picture_model.h"

namespace pto::client {
namespace {

using namespace internal;  // the models and the layout this file paints

// Sizes in reference pixels (picture_layout.h).
constexpr int kMinWidthPx = 200;
constexpr int kMaxWidthPx = 8000;
constexpr double kStrandWidth = 2.6;     // one hypothesis' line
constexpr double kMinStrandWidth = 1.0;  // thinner than this: a shared band shows no colours
constexpr double kMaxBandWidth = 22.0;   // a band of shared hypotheses
constexpr double kCasingWidth = 1.3;     // dark edge of a shared band, white halo of a single one
// What labels avoid covering, per 5 reference pixels: the tree's motions, the solids' edges.
constexpr double kAvoidPath = 40.0;
constexpr double kAvoidEdge = 15.0;
constexpr double kMaxFovTan = 50.0;  // fields of view close to 180 degrees are cut

constexpr Rgb kWhite = hexColour(0xffffff);
constexpr Rgb kMapBackground = hexColour(0xfcfcfc);
constexpr Rgb kGrid = hexColour(0xe3e3e3);
constexpr Rgb kObstacleFill = hexColour(0x9a9a9a);
constexpr Rgb kObstacleEdge = hexColour(0x5c5c5c);
constexpr Rgb kBoundsEdge = hexColour(0x8a8a8a);
constexpr Rgb kSharedBand = hexColour(0x2b2b2b);
constexpr Rgb kInk = hexColour(0x1e1e1e);
constexpr Rgb kMutedInk = hexColour(0x6a6a6a);
constexpr Rgb kGoalColour = hexColour(0x1a7f37);
constexpr Rgb kFovFill = hexColour(0xf2b705);
constexpr Rgb kFovEdge = hexColour(0xc99400);
constexpr Rgb kUnsolvedColour = hexColour(0xd62728);
constexpr Rgb kLegendFill = hexColour(0xf6f6f6);
constexpr Rgb kLegendEdge = hexColour(0xc8c8c8);

// ---- Styles -------------------------------------------------------------------------------------

// How a closed path is painted: fill (optionally fading out from a centre), hatching, outline.
struct ShapeStyle {
  Rgb fill;
  double fill_alpha = 0.0;  // 0: not filled
  Rgb stroke;
  double stroke_alpha = 1.0;
  double width = 1.0;        // reference pixels
  std::vector<double> dash;  // reference pixels; empty: solid
  bool hatch = false;
  // When fade_radius > 0, the fill's alpha falls from fill_alpha at fade_centre (pixels) to a
  // tenth of it at fade_radius.
  Point fade_centre;
  double fade_radius = 0.0;

  ShapeStyle& filled(Rgb colour, double alpha) {
    fill = colour;
    fill_alpha = alpha;
    return *this;
  }
  ShapeStyle& stroked(Rgb colour, double line_width, double alpha = 1.0) {
    stroke = colour;
    width = line_width;
    stroke_alpha = alpha;
    return *this;
  }
  ShapeStyle& dashed(std::vector<double> pattern) {
    dash = std::move(pattern);
    return *this;
  }
  ShapeStyle& hatched() {
    hatch = true;
    return *this;
  }
  ShapeStyle& fading(Point centre, double radius) {
    fade_centre = centre;
    fade_radius = radius;
    return *this;
  }
};

ShapeStyle obstacleStyle() {
  return ShapeStyle().filled(kObstacleFill, 1.0).stroked(kObstacleEdge, 1.0);
}
ShapeStyle boundsStyle() { return ShapeStyle().stroked(kBoundsEdge, 1.4).dashed({7, 4}); }
ShapeStyle probeStyle(Rgb hue) {
  return ShapeStyle().filled(hue, 0.07).stroked(hue, 1.0, 0.55).dashed({1.5, 2.5});
}
// The field of view fades with the distance from the camera (`centre`, pixels) to its range.
ShapeStyle fovStyle(Point centre, double range) {
  return ShapeStyle().filled(kFovFill, 0.2).stroked(kFovEdge, 0.8, 0.35).fading(centre, range);
}
// A range sensor's range circle: the field of view's colours, dashed edge, the same fade.
ShapeStyle rangeStyle(Point centre, double range) {
  return fovStyle(centre, range).dashed({6, 3});
}
// A solid that blocks motion but not sight (occludes false): a faint fill, hatched.
ShapeStyle seeThroughStyle(ShapeStyle style) {
  style.fill_alpha *= 0.3;
  return style.hatched();
}
ShapeStyle goalStyle() { return ShapeStyle().filled(kGoalColour, 0.15).stroked(kGoalColour, 2.0); }
ShapeStyle boxStyle(Rgb fill, double fill_alpha, Rgb edge, double width) {
  return ShapeStyle().filled(fill, fill_alpha).stroked(edge, width);
}

// One style per state of an uncertain object: filled, dashed, dotted, hatched, then again.
ShapeStyle stateStyle(Rgb hue, int state) {
  switch (state % 4) {
    case 0:
      return ShapeStyle().filled(hue, 0.85).stroked(hue, 1.2);
    case 1:
      return ShapeStyle().filled(hue, 0.16).stroked(hue, 1.8).dashed({5, 3});
    case 2:
      return ShapeStyle().stroked(hue, 1.8).dashed({1.2, 2.6});
    default:
      return ShapeStyle().stroked(hue, 1.0).hatched();
  }
}

struct SurfaceDeleter {
  void operator()(cairo_surface_t* surface) const { cairo_surface_destroy(surface); }
};
struct ContextDeleter {
  void operator()(cairo_t* cr) const { cairo_destroy(cr); }
};
using SurfacePtr = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;
using ContextPtr = std::unique_ptr<cairo_t, ContextDeleter>;

// ---- Painting -----------------------------------------------------------------------------------

// Paints one picture on a cairo context, following a layout. Holds references to its
// arguments; neither copied nor moved.
class Painter {
 public:
  Painter(cairo_t* cr, const Layout& layout, const PictureOptions& options)
      : cr_(cr), layout_(layout), options_(options), s_(layout.s) {}
  Painter(const Painter&) = delete;
  Painter& operator=(const Painter&) = delete;

  void draw(const SceneModel& scene, const TreeModel* tree) {
    setColour(kWhite);
    cairo_paint(cr_);
    if (tree != nullptr) bands_ = treeBands(*tree, layout_.to_px);
    drawMap(scene, tree);
    drawLabels(scene, tree);
    drawTicksAndScaleBar();
    if (!options_.title.empty()) {
      setFont(cr_, kFontTitle * s_, true);
      setColour(kInk);
      const std::string title = fitText(cr_, options_.title, layout_.width - 2 * layout_.map.x);
      showText(title, layout_.map.x, layout_.title_baseline);
    }
    drawLegend();
  }

 private:
  [[nodiscard]] double px(double reference) const { return reference * s_; }

  [[nodiscard]] Point toPx(Point world) const { return layout_.to_px(world); }

  void setColour(Rgb c, double alpha = 1.0) { cairo_set_source_rgba(cr_, c.r, c.g, c.b, alpha); }

  void showText(const std::string& text, double x, double y) {
    cairo_move_to(cr_, x, y);
    cairo_show_text(cr_, text.c_str());
  }

  void polylinePath(const std::vector<Point>& points) {
    cairo_new_path(cr_);
    for (const Point& p : points) cairo_line_to(cr_, p.x, p.y);
  }

  void outlinePath(const Outline& outline) {
    cairo_new_path(cr_);
    if (outline.circle) {
      const Point c = toPx(outline.centre);
      cairo_arc(cr_, c.x, c.y, std::max(outline.radius * layout_.to_px.ppm, 0.5), 0, 2 * M_PI);
      return;
    }
    for (const Point& p : outline.polygon) {
      const Point q = toPx(p);
      cairo_line_to(cr_, q.x, q.y);
    }
    cairo_close_path(cr_);
  }

  void setDash(const std::vector<double>& dash) {
    std::vector<double> scaled;
    for (double d : dash) scaled.push_back(px(d));
    cairo_set_dash(cr_, scaled.data(), static_cast<int>(scaled.size()), 0);
  }

  void strokeLine(Rgb colour, double width, const std::vector<double>& dash = {}) {
    setColour(colour);
    cairo_set_line_width(cr_, px(width));
    setDash(dash);
    cairo_stroke(cr_);
    setDash({});
  }

  // Fills, hatches and strokes the current path, consuming it.
  void paintShape(const ShapeStyle& style) {
    cairo_path_t* path = cairo_copy_path(cr_);
    if (style.fill_alpha > 0.0 && style.fade_radius > 0.0) {
      const Point c = style.fade_centre;
      cairo_pattern_t* fade = cairo_pattern_create_radial(c.x, c.y, 0, c.x, c.y, style.fade_radius);
      const Rgb f = style.fill;
      cairo_pattern_add_color_stop_rgba(fade, 0, f.r, f.g, f.b, style.fill_alpha);
      cairo_pattern_add_color_stop_rgba(fade, 1, f.r, f.g, f.b, 0.1 * style.fill_alpha);
      cairo_set_source(cr_, fade);
      cairo_fill_preserve(cr_);
      cairo_pattern_destroy(fade);
    } else if (style.fill_alpha > 0.0) {
      setColour(style.fill, style.fill_alpha);
      cairo_fill_preserve(cr_);
    }
    if (style.hatch) {
      double x1 = 0, y1 = 0, x2 = 0, y2 = 0;
      cairo_path_extents(cr_, &x1, &y1, &x2, &y2);
      cairo_save(cr_);
      cairo_clip(cr_);
      for (double x = x1 - (y2 - y1); x < x2; x += px(5)) {
        cairo_move_to(cr_, x, y2);
        cairo_line_to(cr_, x + (y2 - y1), y1);
      }
      setColour(style.stroke);
      cairo_set_line_width(cr_, px(1));
      cairo_stroke(cr_);
      cairo_restore(cr_);
      cairo_new_path(cr_);
      cairo_append_path(cr_, path);
    }
    setColour(style.stroke, style.stroke_alpha);
    cairo_set_line_width(cr_, px(style.width));
    setDash(style.dash);
    cairo_stroke(cr_);
    setDash({});
    cairo_path_destroy(path);
  }

  // A heading arrow from `from` (pixels) along the world angle `yaw`.
  void arrow(Point from, double yaw, double length, Rgb colour) {
    const Point d{std::cos(yaw), -std::sin(yaw)};
    const Point tip = from + d * length;
    cairo_new_path(cr_);
    cairo_move_to(cr_, from.x, from.y);
    cairo_line_to(cr_, tip.x, tip.y);
    strokeLine(colour, 2.0);
    const Point side{-d.y, d.x};
    const Point back = tip - d * px(7);
    cairo_new_path(cr_);
    cairo_move_to(cr_, tip.x, tip.y);
    cairo_line_to(cr_, back.x + side.x * px(3.5), back.y + side.y * px(3.5));
    cairo_line_to(cr_, back.x - side.x * px(3.5), back.y - side.y * px(3.5));
    cairo_close_path(cr_);
    setColour(colour);
    cairo_fill(cr_);
  }

  void startMarker(Point c, std::optional<double> yaw, double arrow_length) {
    if (yaw) arrow(c, *yaw, arrow_length, kInk);
    cairo_new_path(cr_);
    cairo_arc(cr_, c.x, c.y, px(4.5), 0, 2 * M_PI);
    setColour(kInk);
    cairo_fill_preserve(cr_);
    strokeLine(kWhite, 1.2);
  }

  void goalMarker(Point c, double radius) {
    cairo_new_path(cr_);
    cairo_arc(cr_, c.x, c.y, std::max(radius, px(5)), 0, 2 * M_PI);
    paintShape(goalStyle());
    const double r = px(4);
    cairo_new_path(cr_);
    cairo_move_to(cr_, c.x - r, c.y);
    cairo_line_to(cr_, c.x + r, c.y);
    cairo_move_to(cr_, c.x, c.y - r);
    cairo_line_to(cr_, c.x, c.y + r);
    strokeLine(kGoalColour, 1.4);
  }

  void observationMarker(Point c) {
    const double r = px(7);
    cairo_new_path(cr_);
    cairo_move_to(cr_, c.x, c.y - r);
    cairo_line_to(cr_, c.x + r, c.y);
    cairo_line_to(cr_, c.x, c.y + r);
    cairo_line_to(cr_, c.x - r, c.y);
    cairo_close_path(cr_);
    setColour(kWhite);
    cairo_fill_preserve(cr_);
    strokeLine(kInk, 1.6);
    cairo_new_path(cr_);
    cairo_arc(cr_, c.x, c.y, px(2.2), 0, 2 * M_PI);
    setColour(kInk);
    cairo_fill(cr_);
  }

  void leafMarker(Point c, bool unsolved) {
    cairo_new_path(cr_);
    if (unsolved) {
      const double r = px(5);
      cairo_move_to(cr_, c.x - r, c.y - r);
      cairo_line_to(cr_, c.x + r, c.y + r);
      cairo_move_to(cr_, c.x + r, c.y - r);
      cairo_line_to(cr_, c.x - r, c.y + r);
      strokeLine(kUnsolvedColour, 2.4);
      return;
    }
    cairo_arc(cr_, c.x, c.y, px(3.5), 0, 2 * M_PI);
    setColour(kInk);
    cairo_fill_preserve(cr_);
    strokeLine(kWhite, 1.0);
  }

  // The camera's view seen from above: apex at the camera, far edge at `far` along the axis.
  void fovPath(Point camera, double yaw, double half_fov, double far_px) {
    const double spread = std::min(std::tan(half_fov), kMaxFovTan);
    const Point axis{std::cos(yaw), -std::sin(yaw)};
    const Point side{-axis.y, axis.x};
    const Point end = camera + axis * far_px;
    cairo_new_path(cr_);
    cairo_move_to(cr_, camera.x, camera.y);
    cairo_line_to(cr_, end.x + side.x * far_px * spread, end.y + side.y * far_px * spread);
    cairo_line_to(cr_, end.x - side.x * far_px * spread, end.y - side.y * far_px * spread);
    cairo_close_path(cr_);
  }

  void footprintPath(const SceneModel& scene, const Pose2& pose) {
    const double yaw = pose.yaw.value_or(0.0);
    const Point centre = pose.position + rotated(scene.footprint_offset, yaw);
    if (scene.disk_footprint) {
      outlinePath(circleOutline(centre, scene.footprint_radius));
      return;
    }
    Outline box;
    for (const Point corner : {Point{1, 1}, Point{-1, 1}, Point{-1, -1}, Point{1, -1}}) {
      const Point half{corner.x * 0.5 * scene.footprint_size.x,
                       corner.y * 0.5 * scene.footprint_size.y};
      box.polygon.push_back(centre + rotated(half, yaw));
    }
    outlinePath(box);
  }

  void drawMap(const SceneModel& scene, const TreeModel* tree) {
    const PxRect& map = layout_.map;
    cairo_save(cr_);
    cairo_rectangle(cr_, map.x, map.y, map.w, map.h);
    cairo_clip(cr_);
    setColour(kMapBackground);
    cairo_paint(cr_);
    drawGrid();

    const WorldRect& b = scene.bounds;
    Outline bounds;
    bounds.polygon = {
        {b.x_min, b.y_min}, {b.x_max, b.y_min}, {b.x_max, b.y_max}, {b.x_min, b.y_max}};
    outlinePath(bounds);
    paintShape(boundsStyle());
    for (std::size_t i = 0; i < scene.objects.size(); ++i) {
      if (!scene.objects[i].probe) continue;
      outlinePath(*scene.objects[i].probe);
      paintShape(probeStyle(objectColour(static_cast<int>(i))));
    }
    if (tree != nullptr && options_.show_fov) drawFieldsOfView(scene, *tree);
    for (const Outline& obstacle : scene.obstacles) {
      outlinePath(obstacle);
      paintShape(obstacle.see_through ? seeThroughStyle(obstacleStyle()) : obstacleStyle());
    }
    for (std::size_t i = 0; i < scene.objects.size(); ++i) {
      const ObjectModel& object = scene.objects[i];
      for (std::size_t j = 0; j < object.states.size(); ++j) {
        for (const Outline& solid : object.states[j].solids) {
          outlinePath(solid);
          const ShapeStyle style =
              stateStyle(objectColour(static_cast<int>(i)), static_cast<int>(j));
          paintShape(solid.see_through ? seeThroughStyle(style) : style);
        }
      }
    }
    for (const GoalModel& goal : scene.goals) {
      if (goal.is_box) {
        const Point a = toPx(goal.low);
        const Point c = toPx(goal.high);
        cairo_new_path(cr_);
        cairo_rectangle(cr_, a.x, c.y, c.x - a.x, a.y - c.y);
        paintShape(goalStyle());
        continue;
      }
      const Point c = toPx(goal.centre.position);
      if (goal.centre.yaw) arrow(c, *goal.centre.yaw, px(20), kGoalColour);
      goalMarker(c, goal.radius * layout_.to_px.ppm);
    }
    if (tree != nullptr) drawTree(*tree);
    if (scene.start) {
      footprintPath(scene, *scene.start);
      paintShape(boxStyle(kWhite, 0.5, kInk, 1.2));
      startMarker(toPx(scene.start->position), scene.start->yaw, px(26));
    }
    cairo_restore(cr_);
    cairo_new_path(cr_);
    cairo_rectangle(cr_, map.x, map.y, map.w, map.h);
    strokeLine(kMutedInk, 1.0);
  }

  void drawGrid() {
    const WorldRect& v = layout_.view;
    grid_step_ = niceAtLeast(px(55) / layout_.to_px.ppm);
    cairo_new_path(cr_);
    for (double x = std::ceil(v.x_min / grid_step_) * grid_step_; x <= v.x_max; x += grid_step_) {
      const Point p = toPx({x, 0});
      cairo_move_to(cr_, p.x, layout_.map.y);
      cairo_line_to(cr_, p.x, layout_.map.bottom());
    }
    for (double y = std::ceil(v.y_min / grid_step_) * grid_step_; y <= v.y_max; y += grid_step_) {
      const Point p = toPx({0, y});
      cairo_move_to(cr_, layout_.map.x, p.y);
      cairo_line_to(cr_, layout_.map.right(), p.y);
    }
    strokeLine(kGrid, 1.0);
  }

  void drawFieldsOfView(const SceneModel& scene, const TreeModel& tree) {
    std::vector<Pose2> drawn;  // twin subtrees look from the same place
    for (const NodeModel& node : tree.nodes) {
      if (node.kind != v1::PathTreeNode::OBSERVATION) continue;
      const double yaw = node.pose.yaw.value_or(0.0);
      const bool twin = std::any_of(drawn.begin(), drawn.end(), [&](const Pose2& other) {
        return norm(other.position - node.pose.position) < 1e-9 &&
               std::abs(other.yaw.value_or(0.0) - yaw) < 1e-9;
      });
      if (twin) continue;
      drawn.push_back(node.pose);
      for (const SensorView& sensor : scene.sensors) {
        const Point at = node.pose.position + rotated(sensor.position, yaw);
        const double range = sensor.range * layout_.to_px.ppm;
        if (sensor.omnidirectional) {
          cairo_new_path(cr_);
          cairo_arc(cr_, toPx(at).x, toPx(at).y, range, 0, 2 * M_PI);
          paintShape(rangeStyle(toPx(at), range));
        } else {
          fovPath(toPx(at), yaw + sensor.yaw, sensor.half_fov, range);
          paintShape(fovStyle(toPx(at), range));
        }
      }
    }
  }

  [[nodiscard]] double strandWidth(std::size_t count) const {
    return std::min(px(kStrandWidth),
                    px(kMaxBandWidth) / static_cast<double>(std::max<std::size_t>(count, 1)));
  }

  void drawTree(const TreeModel& tree) {
    cairo_set_line_join(cr_, CAIRO_LINE_JOIN_ROUND);
    cairo_set_line_cap(cr_, CAIRO_LINE_CAP_ROUND);
    // White halos under single strands, then dark casings of shared bands, then the strands.
    for (const bool shared : {false, true}) {
      for (const Band& band : bands_) {
        if ((band.hypotheses.size() > 1) != shared) continue;
        const double sw = strandWidth(band.hypotheses.size());
        const bool strands = sw >= px(kMinStrandWidth);
        const double width =
            strands ? sw * static_cast<double>(std::max<std::size_t>(band.hypotheses.size(), 1)) +
                          2 * px(kCasingWidth)
                    : px(kMaxBandWidth);
        polylinePath(band.points);
        setColour(shared ? kSharedBand : kWhite);
        cairo_set_line_width(cr_, width);
        cairo_stroke(cr_);
      }
    }
    cairo_set_line_cap(cr_, CAIRO_LINE_CAP_BUTT);
    for (const Band& band : bands_) {
      const double sw = strandWidth(band.hypotheses.size());
      if (sw < px(kMinStrandWidth) || band.hypotheses.empty()) continue;
      const double middle = 0.5 * static_cast<double>(band.hypotheses.size() - 1);
      for (std::size_t i = 0; i < band.hypotheses.size(); ++i) {
        const int h = band.hypotheses[i];
        polylinePath(offsetPolyline(band.points, (static_cast<double>(i) - middle) * sw));
        setColour(hypothesisColour(h));
        cairo_set_line_width(cr_, sw);
        if (tree.unsolved[static_cast<std::size_t>(h)]) setDash({5, 3.5});
        cairo_stroke(cr_);
        setDash({});
      }
    }
    cairo_set_line_join(cr_, CAIRO_LINE_JOIN_MITER);
    for (const NodeModel& node : tree.nodes) {
      const Point c = toPx(node.pose.position);
      if (node.kind == v1::PathTreeNode::OBSERVATION) observationMarker(c);
      if (node.kind == v1::PathTreeNode::GOAL || node.kind == v1::PathTreeNode::UNSOLVED) {
        leafMarker(c, node.kind == v1::PathTreeNode::UNSOLVED);
      }
    }
  }

  void drawLabels(const SceneModel& scene, const TreeModel* tree) {
    LabelPlacer placer(layout_.map, s_);
    placer.keepMarkersFree(scene, tree, layout_.to_px);
    for (const Band& band : bands_) placer.avoid(band.points, false, kAvoidPath);
    const auto avoidOutline = [&](const Outline& outline) {
      std::vector<Point> points;
      for (const Point& p : boundary(outline)) points.push_back(toPx(p));
      placer.avoid(points, true, kAvoidEdge);
    };
    for (const Outline& obstacle : scene.obstacles) avoidOutline(obstacle);
    for (const ObjectModel& object : scene.objects) {
      for (const ObjectModel::State& state : object.states) {
        for (const Outline& solid : state.solids) avoidOutline(solid);
      }
    }
    for (const Label& label :
         pictureLabels(scene, tree, options_.label_branches, layout_.to_px, s_)) {
      drawLabel(label, placer);
    }
  }

  // Draws a label where the placer puts it, with a leader line when it is not adjacent.
  void drawLabel(const Label& label, LabelPlacer& placer) {
    setFont(cr_, (label.minor ? kFontMinorLabel : kFontLabel) * s_);
    const double line_h = px(label.minor ? 13 : 15.5);
    const double padding = px(label.minor ? 2 : 4);
    const double swatch_w = px(16);
    const double inner_max = layout_.map.w - 2 * padding - swatch_w - px(6);
    std::vector<std::string> texts;
    double w = 0.0;
    for (const LabelLine& line : label.lines) {
      texts.push_back(fitText(cr_, line.text, inner_max));
      w = std::max(w, textWidth(cr_, texts.back()) + (line.swatch ? swatch_w + px(5) : 0.0));
    }
    w += 2 * padding;
    const double h = static_cast<double>(label.lines.size()) * line_h + 2 * padding - px(3);
    const Point a = label.anchor;
    const std::optional<PxRect> place = placer.place(label, w, h);
    if (!place) return;
    const PxRect best = *place;
    const Point near{std::clamp(a.x, best.x, best.right()), std::clamp(a.y, best.y, best.bottom())};
    if (norm(near - a) > px(12)) {
      cairo_new_path(cr_);
      cairo_move_to(cr_, a.x, a.y);
      cairo_line_to(cr_, near.x, near.y);
      strokeLine(kMutedInk, 0.9);
    }
    cairo_new_path(cr_);
    cairo_rectangle(cr_, best.x, best.y, best.w, best.h);
    if (label.minor) {
      setColour(kWhite, 0.8);
      cairo_fill(cr_);
    } else {
      paintShape(boxStyle(kWhite, 0.9, kLegendEdge, 0.8));
    }
    for (std::size_t i = 0; i < label.lines.size(); ++i) {
      const LabelLine& line = label.lines[i];
      const double baseline = best.y + padding + static_cast<double>(i) * line_h + 0.72 * line_h;
      double x = best.x + padding;
      if (line.swatch) {
        cairo_new_path(cr_);
        cairo_move_to(cr_, x, baseline - px(4));
        cairo_line_to(cr_, x + swatch_w, baseline - px(4));
        strokeLine(*line.swatch, 3.0,
                   line.dashed ? std::vector<double>{4, 2.5} : std::vector<double>{});
        x += swatch_w + px(5);
      }
      setColour(label.minor ? kMutedInk : kInk);
      showText(texts[i], x, baseline);
    }
  }

  void drawTicksAndScaleBar() {
    const PxRect& map = layout_.map;
    const WorldRect& v = layout_.view;
    setFont(cr_, kFontTick * s_);
    setColour(kMutedInk);
    for (double x = std::ceil(v.x_min / grid_step_) * grid_step_; x <= v.x_max; x += grid_step_) {
      const std::string text = metresText(x);
      showText(text, toPx({x, 0}).x - 0.5 * textWidth(cr_, text), layout_.ticks_baseline);
    }
    for (double y = std::ceil(v.y_min / grid_step_) * grid_step_; y <= v.y_max; y += grid_step_) {
      const std::string text = metresText(y);
      showText(text, map.x - px(5) - textWidth(cr_, text), toPx({0, y}).y + px(4));
    }
    const double metres = niceAtMost(0.22 * map.w / layout_.to_px.ppm);
    const double length = metres * layout_.to_px.ppm;
    const double y = layout_.scale_bar_y;
    cairo_new_path(cr_);
    cairo_rectangle(cr_, map.x, y, 0.5 * length, px(5));
    setColour(kInk);
    cairo_fill(cr_);
    cairo_new_path(cr_);
    cairo_rectangle(cr_, map.x, y, length, px(5));
    strokeLine(kInk, 1.0);
    setFont(cr_, kFontLegend * s_);
    setColour(kInk);
    showText(metresText(metres) + " m", map.x + length + px(8), y + px(6));
    const std::string axes = "x right, y up (metres)";
    showText(axes, map.right() - textWidth(cr_, axes), y + px(6));
  }

  void drawSwatch(const LegendItem& item, const PxRect& r) {
    const Point c{r.x + 0.5 * r.w, r.y + 0.5 * r.h};
    cairo_new_path(cr_);
    switch (item.swatch) {
      case Swatch::kNone:
        return;
      case Swatch::kObstacle:
      case Swatch::kBounds:
      case Swatch::kState:
      case Swatch::kProbe: {
        cairo_rectangle(cr_, r.x + px(2), r.y, r.w - px(4), r.h);
        const ShapeStyle style = item.swatch == Swatch::kObstacle ? obstacleStyle()
                                 : item.swatch == Swatch::kBounds ? boundsStyle()
                                 : item.swatch == Swatch::kState
                                     ? stateStyle(item.colour, item.style)
                                     : probeStyle(item.colour);
        paintShape(style);
        return;
      }
      case Swatch::kStart:
        startMarker({r.x + px(6), c.y}, 0.0, r.w - px(6));
        return;
      case Swatch::kGoal:
        goalMarker(c, px(6));
        return;
      case Swatch::kHypothesis:
        cairo_move_to(cr_, r.x, c.y);
        cairo_line_to(cr_, r.right(), c.y);
        strokeLine(item.colour, kStrandWidth + 0.6,
                   item.dashed ? std::vector<double>{5, 3.5} : std::vector<double>{});
        return;
      case Swatch::kShared: {
        cairo_move_to(cr_, r.x, c.y);
        cairo_line_to(cr_, r.right(), c.y);
        strokeLine(kSharedBand, 3 * kStrandWidth + 2 * kCasingWidth);
        for (int i = 0; i < 3; ++i) {
          const double y = c.y + (i - 1) * px(kStrandWidth);
          cairo_move_to(cr_, r.x, y);
          cairo_line_to(cr_, r.right(), y);
          strokeLine(hypothesisColour(i), kStrandWidth);
        }
        return;
      }
      case Swatch::kObservation:
        observationMarker(c);
        return;
      case Swatch::kFov:  // the shape of the swatch, whatever the camera's field of view
        cairo_move_to(cr_, r.x, c.y);
        cairo_line_to(cr_, r.right(), r.y);
        cairo_line_to(cr_, r.right(), r.bottom());
        cairo_close_path(cr_);
        paintShape(fovStyle({r.x, c.y}, r.w));
        return;
    }
  }

  void drawLegend() {
    const LegendLayout& legend = layout_.legend;
    cairo_new_path(cr_);
    cairo_rectangle(cr_, legend.box.x, legend.box.y, legend.box.w, legend.box.h);
    paintShape(boxStyle(kLegendFill, 1.0, kLegendEdge, 1.0));
    setFont(cr_, kFontLegend * s_, true);
    setColour(kInk);
    for (const PlacedText& heading : legend.headings) showText(heading.text, heading.x, heading.y);
    for (const auto& [item, swatch] : legend.items) {
      drawSwatch(item, swatch);
      setFont(cr_, kFontLegend * s_);
      setColour(kInk);
      showText(item.text, swatch.right() + px(8), swatch.y + 0.5 * swatch.h + px(4.5));
    }
  }

  cairo_t* cr_;
  const Layout& layout_;
  const PictureOptions& options_;
  double s_;
  double grid_step_ = 1.0;
  std::vector<Band> bands_;
};

void throwIfFailed(cairo_status_t status, const std::string& path, const char* what) {
  if (status != CAIRO_STATUS_SUCCESS) {
    throw std::runtime_error(path + ": cannot " + what +
                             " the picture: " + cairo_status_to_string(status));
  }
}

}  // namespace

PictureFormat pictureFormatFor(const std::string& path) {
  const std::size_t dot = path.find_last_of('.');
  const std::size_t slash = path.find_last_of('/');
  std::string extension;
  if (dot != std::string::npos && (slash == std::string::npos || dot > slash)) {
    extension = path.substr(dot + 1);
  }
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (extension == "svg") return PictureFormat::kSvg;
  if (extension == "png") return PictureFormat::kPng;
  throw std::invalid_argument(path + ": unknown picture format, expected a .svg or .png file name");
}

void writeTreePicture(const pto::v1::Scene& scene, const pto::v1::PathTree* tree,
                      const std::string& path, const PictureOptions& options) {
  const PictureFormat format = pictureFormatFor(path);
  if (options.width_px < kMinWidthPx || options.width_px > kMaxWidthPx) {
    throw std::invalid_argument("options.width_px: must be in [" + std::to_string(kMinWidthPx) +
                                ", " + std::to_string(kMaxWidthPx) + "], got " +
                                std::to_string(options.width_px));
  }
  const SceneModel scene_model = readScene(scene);
  std::optional<TreeModel> tree_model;
  if (tree != nullptr) tree_model = readTree(*tree, !scene_model.disk_robot);
  const TreeModel* tree_ptr = tree_model ? &*tree_model : nullptr;
  const std::vector<LegendSection> legend = legendSections(scene_model, tree_ptr, options);

  Layout layout;
  {
    const SurfacePtr measure_surface(cairo_image_surface_create(CAIRO_FORMAT_RGB24, 1, 1));
    const ContextPtr measure(cairo_create(measure_surface.get()));
    layout = computeLayout(scene_model, legend, options, measure.get());
  }

  const SurfacePtr surface(
      format == PictureFormat::kSvg
          ? cairo_svg_surface_create(path.c_str(), layout.width, layout.height)
          : cairo_image_surface_create(CAIRO_FORMAT_RGB24, layout.width, layout.height));
  throwIfFailed(cairo_surface_status(surface.get()), path, "create");
  if (format == PictureFormat::kSvg) {
    cairo_svg_surface_set_document_unit(surface.get(), CAIRO_SVG_UNIT_PX);
  }
  {
    const ContextPtr cr(cairo_create(surface.get()));
    Painter(cr.get(), layout, options).draw(scene_model, tree_ptr);
    throwIfFailed(cairo_status(cr.get()), path, "draw");
  }
  if (format == PictureFormat::kPng) {
    throwIfFailed(cairo_surface_write_to_png(surface.get(), path.c_str()), path, "write");
  } else {
    cairo_surface_finish(surface.get());
    throwIfFailed(cairo_surface_status(surface.get()), path, "write");
  }
}

}  // namespace pto::client
