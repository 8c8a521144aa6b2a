#include "pto/client/picture_labels.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace pto::client::internal {
namespace {

// Reference pixels (picture_layout.h).
constexpr std::size_t kMaxLabelLines = 8;  // a leaf label lists at most this many hypotheses
// Beyond these, a picture says nothing more: leaves' groups, observation nodes, branches.
constexpr std::size_t kMaxLeafLabels = 40;
constexpr std::size_t kMaxObservationLabels = 40;
constexpr std::size_t kMaxOutcomeLabels = 60;
constexpr double kMergeDistance = 30.0;   // leaves closer than this share one label
constexpr double kSampleSpacing = 5.0;    // of avoided lines
constexpr double kLineWidthMargin = 6.0;  // lines are wider than their samples

// The hypotheses a leaf ends: those whose trajectory ends there, else the leaf's belief.
std::vector<int> leafHypotheses(const TreeModel& tree, int k) {
  std::vector<int> hypotheses;
  for (const TrajectoryModel& t : tree.trajectories) {
    if (t.leaf == k) hypotheses.push_back(t.hypothesis);
  }
  return hypotheses.empty() ? tree.nodes[static_cast<std::size_t>(k)].belief : hypotheses;
}

// One label per group of leaves closer than kMergeDistance to each other (transitively): the
// hypotheses ending there with their costs.
std::vector<Label> leafLabels(const TreeModel& tree, const Transform& to_px, double s) {
  std::vector<int> leaves;
  for (std::size_t k = 1; k < tree.nodes.size(); ++k) {
    if (tree.nodes[k].children.empty()) leaves.push_back(static_cast<int>(k));
  }
  std::vector<Point> anchors;
  for (int k : leaves)
    anchors.push_back(to_px(tree.nodes[static_cast<std::size_t>(k)].pose.position));
  // Single-link groups: union-find, each group's root its first leaf.
  std::vector<std::size_t> parent(leaves.size());
  for (std::size_t i = 0; i < leaves.size(); ++i) parent[i] = i;
  const auto root = [&](std::size_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (std::size_t i = 0; i < leaves.size(); ++i) {
    for (std::size_t j = i + 1; j < leaves.size(); ++j) {
      if (norm(anchors[i] - anchors[j]) < kMergeDistance * s) {
        const std::size_t a = root(i), b = root(j);
        parent[std::max(a, b)] = std::min(a, b);
      }
    }
  }
  std::vector<std::vector<int>> groups(leaves.size());
  for (std::size_t i = 0; i < leaves.size(); ++i) {
    const std::vector<int> more = leafHypotheses(tree, leaves[i]);
    std::vector<int>& g = groups[root(i)];
    g.insert(g.end(), more.begin(), more.end());
  }
  std::vector<Label> labels;
  for (std::size_t g = 0; g < leaves.size() && labels.size() < kMaxLeafLabels; ++g) {
    std::vector<int>& hs = groups[g];
    std::sort(hs.begin(), hs.end());
    hs.erase(std::unique(hs.begin(), hs.end()), hs.end());
    if (hs.empty()) continue;
    Label label{anchors[g], {}, false, true};
    // Hypotheses that share a cost (they usually do, at one leaf) show it once, on top.
    const std::string first_cost = costText(tree, hs.front());
    const bool one_cost = hs.size() > 1 && std::all_of(hs.begin(), hs.end(), [&](int h) {
                            return costText(tree, h) == first_cost;
                          });
    if (one_cost) {
      label.lines.push_back(
          {std::to_string(hs.size()) + " hypotheses, " + first_cost, std::nullopt, false});
    }
    const std::size_t room = kMaxLabelLines - (one_cost ? 1 : 0);
    const std::size_t shown = hs.size() > room ? room - 1 : hs.size();
    for (std::size_t j = 0; j < shown; ++j) {
      const auto h = static_cast<std::size_t>(hs[j]);
      const std::string cost = one_cost ? "" : costText(tree, hs[j]);
      label.lines.push_back({tree.names[h] + (cost.empty() ? "" : "  " + cost),
                             hypothesisColour(hs[j]), tree.unsolved[h]});
    }
    if (shown < hs.size()) {
      label.lines.push_back(
          {"and " + std::to_string(hs.size() - shown) + " more", std::nullopt, false});
    }
    labels.push_back(std::move(label));
  }
  return labels;
}

// What each observation node looks at, and on each branch leaving it, what was seen.
std::vector<Label> observationLabels(const TreeModel& tree, const Transform& to_px, double s) {
  std::vector<Label> labels;
  const auto addOnce = [&](Point anchor, const std::string& text, bool minor) {
    for (const Label& other : labels) {
      if (other.lines[0].text == text && norm(other.anchor - anchor) < kMergeDistance * s) return;
    }
    labels.push_back({anchor, {{text, std::nullopt, false}}, minor, true});
  };
  for (const NodeModel& node : tree.nodes) {
    if (node.kind != v1::PathTreeNode::OBSERVATION || labels.size() >= kMaxObservationLabels) {
      continue;
    }
    addOnce(to_px(node.pose.position),
            node.looks_at.empty() ? "look" : "look: " + joined(node.looks_at, ", "), false);
  }
  const std::size_t looks = labels.size();
  for (const NodeModel& node : tree.nodes) {
    if (node.outcome.empty() || node.path.size() < 2) continue;
    if (labels.size() - looks >= kMaxOutcomeLabels) break;
    std::vector<Point> path;
    for (const Point& p : node.path) path.push_back(to_px(p));
    addOnce(pointAlong(path, 48 * s), node.outcome, true);
  }
  return labels;
}

}  // namespace

std::vector<Label> pictureLabels(const SceneModel& scene, const TreeModel* tree, bool branches,
                                 const Transform& to_px, double s) {
  std::vector<Label> labels;
  if (scene.start) {
    labels.push_back(
        {to_px(scene.start->position), {{"start", std::nullopt, false}}, false, false});
  }
  for (const GoalModel& goal : scene.goals) {
    const Point anchor =
        goal.is_box ? to_px(Point{goal.low.x, goal.high.y}) : to_px(goal.centre.position);
    labels.push_back({anchor, {{goal.label, std::nullopt, false}}, false, false});
  }
  if (tree != nullptr && branches) {
    for (const std::vector<Label>& more :
         {leafLabels(*tree, to_px, s), observationLabels(*tree, to_px, s)}) {
      labels.insert(labels.end(), more.begin(), more.end());
    }
  }
  return labels;
}

void LabelPlacer::keepFree(Point centre, double radius) {
  taken_.push_back({centre.x - radius, centre.y - radius, 2 * radius, 2 * radius});
}

void LabelPlacer::keepMarkersFree(const SceneModel& scene, const TreeModel* tree,
                                  const Transform& to_px) {
  if (tree != nullptr) {
    for (const NodeModel& node : tree->nodes) keepFree(to_px(node.pose.position), 8 * s_);
  }
  if (scene.start) {
    const Point c = to_px(scene.start->position);
    keepFree(c, 9 * s_);
    if (scene.start->yaw) {
      const double yaw = *scene.start->yaw;
      keepFree(c + Point{std::cos(yaw), -std::sin(yaw)} * (20 * s_), 8 * s_);
    }
  }
  for (const GoalModel& goal : scene.goals) {
    if (!goal.is_box) keepFree(to_px(goal.centre.position), 6 * s_);
  }
}

LabelPlacer::LabelPlacer(PxRect area, double s)
    : area_(area),
      s_(s),
      cell_(kSampleSpacing * s),
      columns_(static_cast<int>(std::ceil(area.w / cell_)) + 1),
      rows_(static_cast<int>(std::ceil(area.h / cell_)) + 1),
      weights_(static_cast<std::size_t>(columns_ * rows_), 0.0) {}

void LabelPlacer::avoid(const std::vector<Point>& polyline, bool closed, double weight) {
  const std::size_t n = polyline.size();
  for (std::size_t i = 0; n > 1 && i + (closed ? 0 : 1) < n; ++i) {
    const Point a = polyline[i];
    const Point d = polyline[(i + 1) % n] - a;
    const int steps = std::max(1, static_cast<int>(std::ceil(norm(d) / cell_)));
    for (int j = 0; j < steps; ++j) {
      const Point p = a + d * (j / static_cast<double>(steps));
      const int c = static_cast<int>(std::floor((p.x - area_.x) / cell_));
      const int r = static_cast<int>(std::floor((p.y - area_.y) / cell_));
      if (c < 0 || r < 0 || c >= columns_ || r >= rows_) continue;
      weights_[static_cast<std::size_t>(r * columns_ + c)] += weight;
      sums_.clear();
    }
  }
}

double LabelPlacer::covered(const PxRect& box) {
  if (sums_.empty()) {  // summed-area table: sums_[(r + 1) * (columns_ + 1) + c + 1]
    sums_.assign(static_cast<std::size_t>((columns_ + 1) * (rows_ + 1)), 0.0);
    for (int r = 0; r < rows_; ++r) {
      for (int c = 0; c < columns_; ++c) {
        sums_[static_cast<std::size_t>((r + 1) * (columns_ + 1) + c + 1)] =
            weights_[static_cast<std::size_t>(r * columns_ + c)] +
            sums_[static_cast<std::size_t>(r * (columns_ + 1) + c + 1)] +
            sums_[static_cast<std::size_t>((r + 1) * (columns_ + 1) + c)] -
            sums_[static_cast<std::size_t>(r * (columns_ + 1) + c)];
      }
    }
  }
  // Cells [c0, c1) x [r0, r1): those the box touches.
  const auto cell = [&](double v, double origin, int count) {
    return std::clamp(static_cast<int>(std::floor((v - origin) / cell_)), 0, count);
  };
  const int c0 = cell(box.x, area_.x, columns_);
  const int c1 = std::min(cell(box.right(), area_.x, columns_) + 1, columns_);
  const int r0 = cell(box.y, area_.y, rows_);
  const int r1 = std::min(cell(box.bottom(), area_.y, rows_) + 1, rows_);
  const auto at = [&](int r, int c) {
    return sums_[static_cast<std::size_t>(r * (columns_ + 1) + c)];
  };
  return at(r1, c1) - at(r0, c1) - at(r1, c0) + at(r0, c0);
}

std::optional<PxRect> LabelPlacer::place(const Label& label, double w, double h) {
  const Point a = label.anchor;
  const double distances[] = {9, 24, 44, 70, 105, 150, 210};
  const std::size_t rings = label.minor ? 3 : std::size(distances);
  const Point directions[] = {{1, 0}, {1, -1}, {1, 1}, {-1, 0}, {-1, -1}, {-1, 1}, {0, -1}, {0, 1}};
  const double m = kLineWidthMargin * s_;
  std::optional<PxRect> best;
  double best_cost = 0.0;
  double best_hard = 0.0;
  for (std::size_t ring = 0; ring < rings; ++ring) {
    for (const Point& d : directions) {
      const double r = distances[ring] * s_ * (d.x != 0 && d.y != 0 ? 0.75 : 1.0);
      const PxRect box{d.x > 0   ? a.x + r
                       : d.x < 0 ? a.x - r - w
                                 : a.x - 0.5 * w,
                       d.y > 0   ? a.y + r
                       : d.y < 0 ? a.y - r - h
                                 : a.y - 0.5 * h,
                       w, h};
      double hard = area_.contains(box) ? 0.0 : 1e12;
      for (const PxRect& t : taken_) hard += 100 * box.overlap(t) / (s_ * s_);
      const double cost = hard + 25 * static_cast<double>(ring) +
                          covered({box.x - m, box.y - m, box.w + 2 * m, box.h + 2 * m});
      if (!best || cost < best_cost) {
        best = box;
        best_cost = cost;
        best_hard = hard;
      }
    }
    if (best_cost == 0.0) break;
  }
  if (!best || ((label.minor || label.droppable) && best_hard > 0.0)) return std::nullopt;
  taken_.push_back(*best);
  return best;
}

}  // namespace pto::client::internal
