#include "pto/client/tree_picture.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <cairo.h>
#include <gtest/gtest.h>

#include "pto/client/picture_model.h"

namespace pto::client {
namespace {

namespace fs = std::filesystem;

// ---- Hand-made inputs ---------------------------------------------------------------------------

void setBox(v1::Solid* solid, double x, double y, double sx, double sy, double yaw = 0.0) {
  solid->mutable_box()->mutable_size()->set_x(sx);
  solid->mutable_box()->mutable_size()->set_y(sy);
  solid->mutable_box()->mutable_size()->set_z(1.0);
  solid->mutable_pose()->mutable_position()->set_x(x);
  solid->mutable_pose()->mutable_position()->set_y(y);
  solid->mutable_pose()->mutable_position()->set_z(0.5);
  solid->mutable_pose()->set_yaw(yaw);
}

// A wall at x = 2 with a door in y in [-0.6, 0.2] (open or closed) and a pillar; the robot starts
// at (0, 0) facing +x and must reach (4.5, 0).
v1::Scene doorScene() {
  v1::Scene scene;
  scene.set_id("door_test");
  v1::Robot* robot = scene.mutable_robot();
  robot->set_kind(v1::Robot::SE2);
  robot->mutable_footprint()->mutable_disk()->set_radius(0.2);
  robot->mutable_bounds()->set_x_min(-1);
  robot->mutable_bounds()->set_x_max(5);
  robot->mutable_bounds()->set_y_min(-2);
  robot->mutable_bounds()->set_y_max(2);
  robot->mutable_camera()->set_horizontal_fov_deg(60);
  robot->mutable_camera()->set_far(3);
  robot->mutable_camera()->mutable_mount()->mutable_position()->set_x(0.1);

  v1::Solid* wall = scene.add_obstacles();
  wall->set_name("wall");
  setBox(wall, 2.0, 1.2, 0.1, 1.6);
  v1::Solid* pillar = scene.add_obstacles();
  pillar->set_name("pillar");
  pillar->mutable_cylinder()->set_radius(0.3);
  pillar->mutable_cylinder()->set_length(1.0);
  pillar->mutable_pose()->mutable_position()->set_x(3.5);
  pillar->mutable_pose()->mutable_position()->set_y(1.2);

  v1::UncertainObject* door = scene.add_objects();
  door->set_id("door");
  v1::ObjectState* open = door->add_states();
  open->set_name("open");
  setBox(open->add_solids(), 2.35, 0.05, 0.7, 0.06, 0.4);  // swung into the room
  v1::ObjectState* closed = door->add_states();
  closed->set_name("closed");
  setBox(closed->add_solids(), 2.0, -0.2, 0.1, 0.8);
  setBox(door->mutable_probe(), 2.0, -0.2, 0.12, 0.82);

  v1::Hypotheses* hypotheses = scene.mutable_hypotheses();
  hypotheses->set_generation(v1::Hypotheses::EXPLICIT);
  for (const char* state : {"open", "closed"}) {
    v1::Hypothesis* h = hypotheses->add_explicit_hypotheses();
    h->set_name(state);
    v1::StateAssignment* a = h->add_states();
    a->set_object("door");
    a->set_state(state);
    h->set_probability(0.5);
  }
  for (const double v : {0.0, 0.0, 0.0}) scene.add_start(v);
  v1::Goal* goal = scene.add_goals();
  goal->set_name("goal");
  for (const double v : {4.5, 0.0, 0.0}) goal->mutable_pose()->add_configuration(v);
  goal->mutable_pose()->set_position_tolerance(0.2);
  goal->set_all_hypotheses(true);
  return scene;
}

void addConfiguration(v1::Configuration* q, std::initializer_list<double> values) {
  for (const double v : values) q->add_values(v);
}

v1::PathTreeNode* addNode(v1::PathTree& tree, v1::PathTreeNode::Kind kind, int parent,
                          std::initializer_list<int> belief,
                          std::initializer_list<std::initializer_list<double>> path) {
  v1::PathTreeNode* node = tree.add_nodes();
  node->set_kind(kind);
  node->set_parent(parent);
  for (const int h : belief) node->add_belief(h);
  for (const auto& q : path) addConfiguration(node->add_path(), q);
  addConfiguration(node->mutable_configuration(), *(path.end() - 1));
  if (parent >= 0) tree.mutable_nodes(parent)->add_children(tree.nodes_size() - 1);
  return node;
}

void addTrajectory(v1::PathTree& tree, int h, double cost, int leaf,
                   std::initializer_list<std::initializer_list<double>> waypoints) {
  v1::HypothesisTrajectory* t = tree.add_trajectories();
  t->set_hypothesis(h);
  t->set_name(tree.hypothesis_names(h));
  t->set_solved(true);
  t->set_cost(cost);
  t->set_leaf(leaf);
  for (const auto& q : waypoints) addConfiguration(t->add_waypoints(), q);
}

// Start, look at the door from (1, 0), then through the door or around the wall's south end.
v1::PathTree doorTree(const std::string& open_name = "open",
                      const std::string& closed_name = "closed") {
  v1::PathTree tree;
  tree.add_hypothesis_names(open_name);
  tree.add_hypothesis_names(closed_name);
  tree.add_priors(0.5);
  tree.add_priors(0.5);
  addNode(tree, v1::PathTreeNode::START, -1, {0, 1}, {{0, 0, 0}});
  addNode(tree, v1::PathTreeNode::OBSERVATION, 0, {0, 1}, {{0, 0, 0}, {1, 0, 0}});
  v1::PathTreeNode* through =
      addNode(tree, v1::PathTreeNode::GOAL, 1, {0}, {{1, 0, 0}, {2, -0.2, 0}, {4.5, 0, 0}});
  through->add_outcome()->set_object("door");
  through->mutable_outcome(0)->set_state("open");
  v1::PathTreeNode* around =
      addNode(tree, v1::PathTreeNode::GOAL, 1, {1}, {{1, 0, 0}, {2, -1.2, -0.5}, {4.4, 0.1, 0.5}});
  around->add_outcome()->set_object("door");
  around->mutable_outcome(0)->set_state("closed");
  addTrajectory(tree, 0, 4.51, 2, {{0, 0, 0}, {1, 0, 0}, {2, -0.2, 0}, {4.5, 0, 0}});
  addTrajectory(tree, 1, 5.32, 3, {{0, 0, 0}, {1, 0, 0}, {2, -1.2, -0.5}, {4.4, 0.1, 0.5}});
  tree.set_expected_cost(4.915);
  tree.set_solved_probability(1.0);
  return tree;
}

// ---- Reading the outputs ------------------------------------------------------------------------

std::string readFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

int count(const std::string& text, const std::string& needle) {
  int n = 0;
  for (std::size_t at = text.find(needle); at != std::string::npos;
       at = text.find(needle, at + needle.size())) {
    ++n;
  }
  return n;
}

struct PngStats {
  int width = 0;
  int height = 0;
  std::size_t distinct_colours = 0;  // other than white
  double ink_fraction = 0.0;         // pixels that are not white
  int pixels_of_colour = 0;          // exactly `colour`
};

PngStats pngStats(const fs::path& path, std::uint32_t colour = 0) {
  cairo_surface_t* image = cairo_image_surface_create_from_png(path.c_str());
  PngStats stats;
  if (cairo_surface_status(image) == CAIRO_STATUS_SUCCESS) {
    cairo_surface_flush(image);
    stats.width = cairo_image_surface_get_width(image);
    stats.height = cairo_image_surface_get_height(image);
    const int stride = cairo_image_surface_get_stride(image);
    const unsigned char* data = cairo_image_surface_get_data(image);
    std::set<std::uint32_t> colours;
    long ink = 0;
    for (int y = 0; y < stats.height; ++y) {
      for (int x = 0; x < stats.width; ++x) {
        std::uint32_t pixel = 0;
        std::memcpy(&pixel, data + y * stride + 4 * x, sizeof(pixel));
        pixel &= 0xffffffu;  // cairo's native 0x00RRGGBB
        if (pixel == colour) ++stats.pixels_of_colour;
        if (pixel == 0xffffffu) continue;
        ++ink;
        colours.insert(pixel);
      }
    }
    stats.distinct_colours = colours.size();
    stats.ink_fraction =
        static_cast<double>(ink) / (static_cast<double>(stats.width) * stats.height);
  }
  cairo_surface_destroy(image);
  return stats;
}

template <typename Exception, typename F>
std::string messageOf(F f) {
  try {
    f();
  } catch (const Exception& e) {
    return e.what();
  }
  return "(nothing thrown)";
}

class TreePictureTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("pto_picture_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }
  [[nodiscard]] std::string file(const std::string& name) const { return (dir_ / name).string(); }

  fs::path dir_;
  v1::Scene scene_ = doorScene();
  v1::PathTree tree_ = doorTree();
};

// ---- Tests --------------------------------------------------------------------------------------

TEST(PictureFormatTest, FollowsTheExtensionInAnyCase) {
  EXPECT_EQ(pictureFormatFor("a/b.svg"), PictureFormat::kSvg);
  EXPECT_EQ(pictureFormatFor("B.SVG"), PictureFormat::kSvg);
  EXPECT_EQ(pictureFormatFor("tree.png"), PictureFormat::kPng);
  EXPECT_EQ(pictureFormatFor("/tmp/x.Png"), PictureFormat::kPng);
}

TEST(PictureFormatTest, RejectsOtherExtensionsNamingThePath) {
  for (const std::string path : {"tree.jpg", "tree", "dir.png/tree", "svg"}) {
    const std::string message =
        messageOf<std::invalid_argument>([&] { (void)pictureFormatFor(path); });
    EXPECT_NE(message.find(path), std::string::npos) << message;
  }
}

TEST_F(TreePictureTest, WritesAnSvgWithPathsAndText) {
  const std::string path = file("tree.svg");
  PictureOptions options;
  options.title = "door test";
  writeTreePicture(scene_, &tree_, path, options);
  const std::string svg = readFile(path);
  ASSERT_GT(svg.size(), 10000u);
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_NE(svg.find("width=\"1200px\""), std::string::npos);
  EXPECT_GT(count(svg, "<path"), 30);
  // cairo writes text as glyph outlines (<symbol id="glyph...">) placed by <use> elements.
  EXPECT_GT(count(svg, "xlink:href=\"#glyph"), 100);
}

// The hypotheses' names are drawn: in the legend and in the leaf labels, one glyph per letter.
TEST_F(TreePictureTest, DrawsTheHypothesisNamesInTheLegendAndAtTheLeaves) {
  const std::string suffix = "WithAVeryLongSuffix";
  const v1::PathTree renamed = doorTree("open" + suffix, "closed" + suffix);
  const auto glyphs = [&](const v1::PathTree& tree, bool labels, const std::string& name) {
    PictureOptions options;
    options.label_branches = labels;
    writeTreePicture(scene_, &tree, file(name), options);
    return count(readFile(file(name)), "xlink:href=\"#glyph");
  };
  const int letters = 2 * static_cast<int>(suffix.size());
  const int plain = glyphs(tree_, false, "plain.svg");
  const int long_names = glyphs(renamed, false, "long.svg");
  EXPECT_EQ(long_names - plain, letters);  // legend only
  const int labelled = glyphs(tree_, true, "labelled.svg");
  const int long_labelled = glyphs(renamed, true, "long_labelled.svg");
  EXPECT_EQ(long_labelled - labelled, 2 * letters);  // legend and leaves
  EXPECT_GT(labelled, plain);
}

TEST_F(TreePictureTest, WritesAColourfulPng) {
  const std::string path = file("tree.png");
  writeTreePicture(scene_, &tree_, path);
  const std::string png = readFile(path);
  ASSERT_GT(png.size(), 20000u);
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  const PngStats stats = pngStats(path);
  EXPECT_EQ(stats.width, 1200);
  EXPECT_GT(stats.height, 600);  // a 6 x 4 m map, then the legend
  EXPECT_GT(stats.distinct_colours, 200u);
  EXPECT_GT(stats.ink_fraction, 0.5);  // the map's background is off-white
}

// Each hypothesis has its own colour: its own part of the tree shows it, unblended.
TEST_F(TreePictureTest, DrawsEachHypothesisInItsOwnColour) {
  const std::string path = file("tree.png");
  writeTreePicture(scene_, &tree_, path);
  EXPECT_GT(pngStats(path, 0x4e79a7u).pixels_of_colour, 100);  // the first hypothesis: blue
  EXPECT_GT(pngStats(path, 0xf28e2bu).pixels_of_colour, 100);  // the second: orange
  writeTreePicture(scene_, nullptr, path);
  EXPECT_EQ(pngStats(path, 0xf28e2bu).pixels_of_colour, 0);
}

TEST_F(TreePictureTest, DrawsASceneWithoutATree) {
  const std::string png = file("scene.png");
  writeTreePicture(scene_, nullptr, png);
  const PngStats stats = pngStats(png);
  EXPECT_EQ(stats.width, 1200);
  EXPECT_GT(stats.distinct_colours, 50u);
  const std::string svg = file("scene.svg");
  writeTreePicture(scene_, nullptr, svg);
  EXPECT_GT(count(readFile(svg), "<path"), 10);
}

TEST_F(TreePictureTest, DrawsAnEmptySceneWithTheDefaults) {
  const std::string png = file("empty.png");
  PictureOptions options;
  options.width_px = 400;
  writeTreePicture(v1::Scene(), nullptr, png, options);
  const PngStats stats = pngStats(png);
  EXPECT_EQ(stats.width, 400);
  EXPECT_GT(stats.height, 350);  // the default bounds are square
}

TEST_F(TreePictureTest, FollowsTheWidthOption) {
  const std::string png = file("wide.png");
  PictureOptions options;
  options.width_px = 2000;
  options.show_fov = false;
  writeTreePicture(scene_, &tree_, png, options);
  EXPECT_EQ(pngStats(png).width, 2000);
  options.width_px = 10;
  const std::string message =
      messageOf<std::invalid_argument>([&] { writeTreePicture(scene_, &tree_, png, options); });
  EXPECT_NE(message.find("options.width_px"), std::string::npos) << message;
}

TEST_F(TreePictureTest, DrawsUnsolvedTreesAndTreesWithoutNodes) {
  tree_.mutable_nodes(3)->set_kind(v1::PathTreeNode::UNSOLVED);
  tree_.mutable_trajectories(1)->set_solved(false);
  tree_.set_solved_probability(0.5);
  writeTreePicture(scene_, &tree_, file("unsolved.png"));
  EXPECT_GT(pngStats(file("unsolved.png"), 0xf28e2bu).pixels_of_colour, 50);
  tree_.clear_nodes();
  writeTreePicture(scene_, &tree_, file("trajectories.png"));
  EXPECT_GT(pngStats(file("trajectories.png"), 0x4e79a7u).pixels_of_colour, 100);
}

// Many hypotheses: the legend and the labels stay bounded, and drawing stays quick.
TEST_F(TreePictureTest, DrawsALargeTree) {
  constexpr int kHypotheses = 500;
  v1::PathTree tree;
  for (int h = 0; h < kHypotheses; ++h) {
    tree.add_hypothesis_names("world_" + std::to_string(h));
    tree.add_priors(1.0 / kHypotheses);
  }
  addNode(tree, v1::PathTreeNode::START, -1, {}, {{0, 0, 0}});
  addNode(tree, v1::PathTreeNode::OBSERVATION, 0, {}, {{0, 0, 0}, {1, 0, 0}});
  for (int h = 0; h < kHypotheses; ++h) {
    tree.mutable_nodes(0)->add_belief(h);
    tree.mutable_nodes(1)->add_belief(h);
    const double x = 2.5 + 2.0 * std::cos(0.1 * h), y = 1.8 * std::sin(0.37 * h);
    v1::PathTreeNode* leaf = addNode(tree, v1::PathTreeNode::GOAL, 1, {h}, {{1, 0, 0}, {x, y, 0}});
    leaf->add_outcome()->set_object("door");
    leaf->mutable_outcome(0)->set_state(h % 2 == 0 ? "open" : "closed");
    v1::HypothesisTrajectory* t = tree.add_trajectories();
    t->set_hypothesis(h);
    t->set_solved(true);
    t->set_cost(1.0 + x);
    t->set_leaf(tree.nodes_size() - 1);
  }
  const auto start = std::chrono::steady_clock::now();
  writeTreePicture(scene_, &tree, file("large.png"));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(seconds, 10.0);
  const PngStats stats = pngStats(file("large.png"));
  EXPECT_EQ(stats.width, 1200);
  EXPECT_LT(stats.height, 1800);  // 40 legend entries, not 500
}

TEST_F(TreePictureTest, ReportsAnUnwritablePath) {
  for (const std::string path : {"/nonexistent/dir/x.png", "/nonexistent/dir/x.svg"}) {
    const std::string message =
        messageOf<std::runtime_error>([&] { writeTreePicture(scene_, &tree_, path); });
    EXPECT_NE(message.find(path), std::string::npos) << message;
  }
}

TEST_F(TreePictureTest, ReportsABadExtensionBeforeDrawing) {
  const std::string path = file("tree.gif");
  const std::string message =
      messageOf<std::invalid_argument>([&] { writeTreePicture(scene_, &tree_, path); });
  EXPECT_NE(message.find(path), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(path));
}

TEST_F(TreePictureTest, NamesTheFieldOfAMalformedTree) {
  const auto fieldError = [&](const v1::PathTree& tree) {
    return messageOf<std::invalid_argument>(
        [&] { writeTreePicture(scene_, &tree, file("bad.png")); });
  };
  v1::PathTree child = tree_;
  child.mutable_nodes(1)->set_children(1, 7);
  EXPECT_EQ(fieldError(child).rfind("tree.nodes[1].children[1]: index 7 out of range", 0), 0u)
      << fieldError(child);

  v1::PathTree parent = tree_;
  parent.mutable_nodes(2)->set_parent(4);
  EXPECT_EQ(fieldError(parent).rfind("tree.nodes[2].parent", 0), 0u) << fieldError(parent);

  v1::PathTree short_path = tree_;
  short_path.mutable_nodes(2)->mutable_path(1)->clear_values();
  short_path.mutable_nodes(2)->mutable_path(1)->add_values(2.0);
  EXPECT_EQ(fieldError(short_path).rfind("tree.nodes[2].path[1].values: a configuration needs", 0),
            0u)
      << fieldError(short_path);

  v1::PathTree short_waypoint = tree_;
  short_waypoint.mutable_trajectories(0)->mutable_waypoints(2)->clear_values();
  EXPECT_EQ(fieldError(short_waypoint).rfind("tree.trajectories[0].waypoints[2].values", 0), 0u)
      << fieldError(short_waypoint);

  v1::PathTree belief = tree_;
  belief.mutable_nodes(3)->set_belief(0, 2);
  EXPECT_EQ(fieldError(belief).rfind("tree.nodes[3].belief[0]", 0), 0u) << fieldError(belief);

  v1::PathTree leaf = tree_;
  leaf.mutable_trajectories(1)->set_leaf(-1);
  EXPECT_EQ(fieldError(leaf).rfind("tree.trajectories[1].leaf", 0), 0u) << fieldError(leaf);

  v1::PathTree nan = tree_;
  nan.mutable_nodes(1)->mutable_configuration()->set_values(0, std::nan(""));
  EXPECT_EQ(fieldError(nan).rfind("tree.nodes[1].configuration.values[0]: not a finite", 0), 0u)
      << fieldError(nan);
}

// Several sensors: each is a view drawn at the observation nodes (a camera's wedge, a range
// sensor's circle); see-through solids are marked to be drawn hatched.
TEST_F(TreePictureTest, ReadsSensorsAndSeeThroughSolids) {
  v1::Scene scene = scene_;
  v1::Robot* robot = scene.mutable_robot();
  const v1::Camera camera = robot->camera();
  robot->clear_camera();
  v1::Sensor* front = robot->add_sensors();
  front->set_name("front");
  *front->mutable_camera() = camera;
  v1::Sensor* lidar = robot->add_sensors();
  lidar->set_name("lidar");
  lidar->mutable_range()->set_max_range(2.5);
  lidar->mutable_range()->mutable_mount()->mutable_position()->set_x(0.1);
  scene.mutable_objects(0)->mutable_states(1)->mutable_solids(0)->set_occludes(false);
  const internal::SceneModel model = internal::readScene(scene);
  ASSERT_EQ(model.sensors.size(), 2u);
  EXPECT_FALSE(model.sensors[0].omnidirectional);
  EXPECT_TRUE(model.sensors[1].omnidirectional);
  EXPECT_EQ(model.sensors[1].range, 2.5);
  EXPECT_EQ(model.sensors[1].position.x, 0.1);
  EXPECT_TRUE(model.objects[0].states[1].solids[0].see_through);
  for (const auto& obstacle : model.obstacles) EXPECT_FALSE(obstacle.see_through);
  // Both views and the hatching are drawn: more paths than with the one camera.
  writeTreePicture(scene_, &tree_, file("camera.svg"));
  writeTreePicture(scene, &tree_, file("sensors.svg"));
  EXPECT_GT(count(readFile(file("sensors.svg")), "<path"),
            count(readFile(file("camera.svg")), "<path"));

  lidar->mutable_range()->set_max_range(-1);
  EXPECT_EQ(messageOf<std::invalid_argument>([&] {
              writeTreePicture(scene, nullptr, file("bad.svg"));
            }).rfind("scene.robot.sensors[1].range.max_range", 0),
            0u);
}

TEST_F(TreePictureTest, NamesTheFieldOfASceneItCannotDraw) {
  const auto fieldError = [&](const v1::Scene& scene) {
    return messageOf<std::invalid_argument>(
        [&] { writeTreePicture(scene, nullptr, file("bad.svg")); });
  };
  v1::Scene start = scene_;
  start.clear_start();
  start.add_start(1.0);
  EXPECT_EQ(fieldError(start).rfind("scene.start: a configuration needs", 0), 0u)
      << fieldError(start);

  v1::Scene bounds = scene_;
  bounds.mutable_robot()->mutable_bounds()->set_x_max(-3);
  EXPECT_EQ(fieldError(bounds).rfind("scene.robot.bounds.x_max", 0), 0u) << fieldError(bounds);

  v1::Scene fov = scene_;
  fov.mutable_robot()->mutable_camera()->set_horizontal_fov_deg(180);
  EXPECT_EQ(fieldError(fov).rfind("scene.robot.camera.horizontal_fov_deg", 0), 0u)
      << fieldError(fov);

  v1::Scene solid = scene_;
  solid.mutable_objects(0)
      ->mutable_states(1)
      ->mutable_solids(0)
      ->mutable_box()
      ->mutable_size()
      ->set_y(std::numeric_limits<double>::infinity());
  EXPECT_EQ(fieldError(solid).rfind("scene.objects[0].states[1].solids[0].box.size.y", 0), 0u)
      << fieldError(solid);

  v1::Scene goal = scene_;
  goal.mutable_goals(0)->mutable_pose()->clear_configuration();
  goal.mutable_goals(0)->mutable_pose()->add_configuration(4.5);
  EXPECT_EQ(fieldError(goal).rfind("scene.goals[0].pose.configuration", 0), 0u) << fieldError(goal);
}

}  // namespace
}  // namespace pto::client
