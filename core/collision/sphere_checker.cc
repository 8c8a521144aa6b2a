#include "pto/core/collision/sphere_checker.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "pto/core/base/check.h"
#include "pto/core/robot/self_collision.h"

namespace pto::core {
namespace {

using sphere_kernels::kBlock;
using sphere_kernels::kFarAway;

// Mask queries measure gaps up to this (metres): anything above is "not touching".
constexpr float kMaskCap = 1e-5F;
// A step is this fraction of the clearance it was decided on (strictly inside the free ball).
constexpr double kStepShrink = 1.0 - 1e-6;
// A group whose next check is at most this many of its last steps beyond a checked state is
// checked at that state too (one forward kinematics for both; the step it gets is as valid).
constexpr double kShareStates = 0.5;
// A motion's checked states measure gaps up to this (metres): farther geometry would allow
// longer steps, but a wider broad-phase query costs more than the states it saves (measured on
// warehouse: 0.25-0.5 m best; docs/benchmarks.md).
constexpr double kMotionGapCap = 0.5;

float dist(const Eigen::Vector3f& a, const Eigen::Vector3f& b) { return (a - b).norm(); }

/// A motion's gaps are measured up to a little more than `travel` (metres), at most
/// kMotionGapCap and never less than twice kMinClearance (a capped gap must not look like a
/// contact). Any cap is sound: a gap reported as the cap is a lower bound.
float capFor(double travel) {
  return static_cast<float>(std::max(std::min(kMotionGapCap, travel * (1.0 + 1e-6) + 1e-6),
                                     2.0 * SphereChecker::kMinClearance));
}

/// True when `a` is `l` or one of its ancestors.
bool isAncestor(const KinematicChain& chain, int a, int l) {
  for (; l >= 0; l = chain.parentLink(l)) {
    if (l == a) return true;
  }
  return false;
}

/// How far the model's spheres reach beyond the robot's reference point (planar) or base origin.
double reachOf(const SphereModel& m) {
  double reach = 0.0;
  for (const auto& s : m.spheres()) reach = std::max(reach, s.centre.norm() + s.radius);
  return reach;
}

/// What a world gap keeps (metres, floats): the kernels' error bound and the safety margin,
/// rounded up so that the float never falls below their sum.
float keepFrom(float error, double safety_margin) {
  const double keep = static_cast<double>(error) + safety_margin;
  auto f = static_cast<float>(keep);
  if (static_cast<double>(f) < keep) f = std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}

/// The largest sphere radius: every centre lies inside a primitive (generated covers by
/// construction, a robot's own spheres by validation), so no sphere reaches farther than this
/// beyond the primitives.
double largestRadius(const SphereModel& m) {
  double r = SphereModel::kDefaultTolerance;
  for (const auto& s : m.spheres()) r = std::max(r, s.radius);
  return r;
}

}  // namespace

SphereChecker::SphereChecker(const Scene& scene, const HypothesisSpace& hypotheses,
                             std::shared_ptr<const KinematicChain> chain, const SphereModel* model)
    : model_(model != nullptr ? *model
             : chain != nullptr
                 ? SphereModel::fromChain(*chain, SphereModel::kDefaultTolerance,
                                          scene.robot.spheres)
                 : SphereModel::fromFootprint(scene.robot.footprint)),
      body_reach_(chain != nullptr ? chain->maxRadius() + largestRadius(model_)
                                   : reachOf(model_)),
      world_(scene, hypotheses, body_reach_),
      keep_(keepFrom(world_.margin(), scene.planner.safety_margin)),
      safety_margin_(scene.planner.safety_margin),
      hypothesis_count_(hypotheses.size()) {
  if (scene.robot.kind == RobotKind::kMobileManipulator) {
    PTO_DEMAND(chain != nullptr);
    PTO_DEMAND(model_.linkCount() == chain->linkCount());
    self_pairs_ = SelfCollision::checkedPairsOf(chain);
    arm_ = std::make_unique<ArmModel>(std::move(chain), scene.robot);
  } else {
    PTO_DEMAND(model_.linkCount() == 1);
  }
  const std::size_t slots = static_cast<std::size_t>(model_.blockCount()) * kBlock;
  x_.assign(slots, kFarAway);
  y_.assign(slots, kFarAway);
  z_.assign(slots, kFarAway);
  r_.assign(slots, 0.0F);
  local_x_.assign(slots, 0.0F);
  local_y_.assign(slots, 0.0F);
  local_z_.assign(slots, 0.0F);
  for (int b = 0; b < model_.blockCount(); ++b) {
    const auto& blk = model_.block(b);
    for (int i = 0; i < blk.count; ++i) {
      const Sphere& sphere = model_.spheres()[blk.first + i];
      const std::size_t o = static_cast<std::size_t>(b) * kBlock + i;
      r_[o] = static_cast<float>(sphere.radius);
      local_x_[o] = static_cast<float>(sphere.centre.x());
      local_y_[o] = static_cast<float>(sphere.centre.y());
      local_z_[o] = static_cast<float>(sphere.centre.z());
    }
    block_radius_.push_back(static_cast<float>(blk.bound.radius));
  }
  for (int l = 0; l < model_.linkCount(); ++l) {
    link_radius_.push_back(static_cast<float>(model_.link(l).bound.radius));
  }
  block_centre_.resize(block_radius_.size());
  link_centre_.resize(link_radius_.size());
  link_placed_.assign(link_radius_.size(), 0U);
  state_gaps_.resize(static_cast<std::size_t>(world_.stateSolidCount()));
  is_active_.assign(state_gaps_.size(), 0);
  if (arm_ != nullptr) computeLevers();
  buildGroups();
}

void SphereChecker::computeLevers() {
  const KinematicChain& chain = arm_->chain();
  const int n = model_.linkCount();
  const int dof = chain.dof();
  yaw_lever_.assign(static_cast<std::size_t>(n), 0.0);
  joint_lever_.assign(static_cast<std::size_t>(n) * dof, 0.0);
  for (int l = 0; l < n; ++l) {
    // Every centre of l lies within `centres` of l's origin.
    double centres = 0.0;
    for (const Sphere& s : model_.linkSpheres(l)) centres = std::max(centres, s.centre.norm());
    yaw_lever_[l] = chain.originDistanceBound(0, l) + centres;
    for (int j = 0; j < dof; ++j) {
      if (!chain.moves(j, l)) continue;
      joint_lever_[static_cast<std::size_t>(l) * dof + j] =
          chain.jointType(j) == KinematicChain::JointType::kPrismatic
              ? 1.0
              : chain.originDistanceBound(chain.jointChildLink(j), l) + centres;
    }
  }
  // A checked pair's gap changes only by the joints between the two links and their lowest
  // common ancestor c: in c's frame (distances do not depend on the frame) the base and the
  // joints above c move neither link, and the others move them at their levers.
  pair_lever_.assign(self_pairs_.size() * dof, 0.0);
  for (std::size_t p = 0; p < self_pairs_.size(); ++p) {
    const auto [la, lb] = self_pairs_[p];
    int c = la;
    while (c > 0 && !isAncestor(chain, c, lb)) c = chain.parentLink(c);
    for (int j = 0; j < dof; ++j) {
      if (chain.moves(j, c)) continue;
      for (const int l : {la, lb}) {
        pair_lever_[p * dof + j] += joint_lever_[static_cast<std::size_t>(l) * dof + j];
      }
    }
  }
}

void SphereChecker::buildGroups() {
  Group all;
  std::vector<int> group_of(static_cast<std::size_t>(model_.linkCount()), -1);
  for (int l = 0; l < model_.linkCount(); ++l) {
    if (model_.link(l).block_count == 0) continue;
    group_of[l] = static_cast<int>(per_link_groups_.size());
    per_link_groups_.push_back({{l}, {}});
    all.links.push_back(l);
  }
  for (int p = 0; p < static_cast<int>(self_pairs_.size()); ++p) {
    const auto [la, lb] = self_pairs_[p];
    if (group_of[la] < 0 || group_of[lb] < 0) continue;  // a link without spheres
    per_link_groups_.push_back({{}, {p}});  // a pair steps on its own (relative) rate
    all.pairs.push_back(p);
  }
  whole_robot_group_ = {all};
}

SphereChecker::~SphereChecker() = default;

sphere_kernels::Block SphereChecker::block(int b) const {
  const std::size_t o = static_cast<std::size_t>(b) * kBlock;
  return {x_.data() + o, y_.data() + o, z_.data() + o, r_.data() + o};
}

void SphereChecker::placeFrames(const ConfigurationSpace& space,
                                const ConfigurationSpace::State* s) {
  if (++frames_epoch_ == 0) {  // wrapped: no stamp may look current
    std::fill(link_placed_.begin(), link_placed_.end(), 0U);
    frames_epoch_ = 1;
  }
  if (arm_ != nullptr) {
    values_.resize(static_cast<std::size_t>(space.dimension()));
    space.values(s, values_.data());
    arm_->place(values_.data());
  } else {
    double x, y, yaw;
    space.pose2(s, x, y, yaw);
    planar_ = planarPose(x, y, yaw);
  }
}

void SphereChecker::placeLink(int l) {
  if (link_placed_[l] == frames_epoch_) return;
  link_placed_[l] = frames_epoch_;
  const SphereModel::Link& link = model_.link(l);
  if (link.block_count == 0) return;
  const Eigen::Isometry3d& pose = arm_ != nullptr ? arm_->linkPose(l) : planar_;
  link_centre_[l] = (pose * link.bound.centre).cast<float>();
  // Centres in floats, a whole block at a time (the padding slots too: they stay far away).
  // The rounding (the local centre, the rotation, three products and three sums) adds under
  // 8 M 2^-24 to the kernels' 20 M 2^-24, inside SphereWorld::margin()'s M 2^-19 bound.
  const Eigen::Matrix3f r = pose.linear().cast<float>();
  const Eigen::Vector3f t = pose.translation().cast<float>();
  for (int b = link.first_block; b < link.first_block + link.block_count; ++b) {
    block_centre_[b] = (pose * model_.block(b).bound.centre).cast<float>();
    const std::size_t o = static_cast<std::size_t>(b) * kBlock;
    const float* lx = local_x_.data() + o;
    const float* ly = local_y_.data() + o;
    const float* lz = local_z_.data() + o;
    for (int i = 0; i < model_.block(b).count; ++i) {
      x_[o + i] = r(0, 0) * lx[i] + r(0, 1) * ly[i] + r(0, 2) * lz[i] + t.x();
      y_[o + i] = r(1, 0) * lx[i] + r(1, 1) * ly[i] + r(1, 2) * lz[i] + t.y();
      z_[o + i] = r(2, 0) * lx[i] + r(2, 1) * ly[i] + r(2, 2) * lz[i] + t.z();
    }
  }
}

void SphereChecker::place(const ConfigurationSpace& space, const ConfigurationSpace::State* s) {
  placeFrames(space, s);
  lo_.setConstant(std::numeric_limits<float>::infinity());
  hi_.setConstant(-std::numeric_limits<float>::infinity());
  for (int l = 0; l < model_.linkCount(); ++l) {
    if (model_.link(l).block_count == 0) continue;
    placeLink(l);
    lo_ = lo_.cwiseMin(link_centre_[l].head<2>() - Eigen::Vector2f::Constant(link_radius_[l]));
    hi_ = hi_.cwiseMax(link_centre_[l].head<2>() + Eigen::Vector2f::Constant(link_radius_[l]));
  }
}

float SphereChecker::linkSolidGap(int l, int s, float best, bool stop_on_contact) const {
  const float margin = keep_;  // the float error and the safety margin
  const Eigen::Vector3f sc = world_.boundCentre(s);
  const float sr = world_.boundRadius(s);
  const SphereModel::Link& link = model_.link(l);
  if (link.block_count == 0) return best;
  if (dist(link_centre_[l], sc) - link_radius_[l] - sr - margin >= best) return best;
  for (int b = link.first_block; b < link.first_block + link.block_count; ++b) {
    if (dist(block_centre_[b], sc) - block_radius_[b] - sr - margin >= best) continue;
    best = std::min(best, world_.gap(s, block(b)) - margin);
    if (stop_on_contact && best <= 0.0F) return best;
  }
  return best;
}

float SphereChecker::solidGap(int s, float best, bool stop_on_contact) const {
  for (int l = 0; l < model_.linkCount(); ++l) {
    best = linkSolidGap(l, s, best, stop_on_contact);
    if (stop_on_contact && best <= 0.0F) return best;
  }
  return best;
}

float SphereChecker::pairGap(int la, int lb, float best) const {
  const float margin = world_.margin();
  const SphereModel::Link& a = model_.link(la);
  const SphereModel::Link& b = model_.link(lb);
  if (a.block_count == 0 || b.block_count == 0) return best;
  if (dist(link_centre_[la], link_centre_[lb]) - link_radius_[la] - link_radius_[lb] - margin >=
      best) {
    return best;
  }
  for (int ba = a.first_block; ba < a.first_block + a.block_count; ++ba) {
    for (int bb = b.first_block; bb < b.first_block + b.block_count; ++bb) {
      if (dist(block_centre_[ba], block_centre_[bb]) - block_radius_[ba] - block_radius_[bb] -
              margin >= best) {
        continue;
      }
      const std::size_t o = static_cast<std::size_t>(ba) * kBlock;
      for (int i = 0; i < model_.block(ba).count; ++i) {
        const Eigen::Vector3f c(x_[o + i], y_[o + i], z_[o + i]);
        if (dist(c, block_centre_[bb]) - r_[o + i] - block_radius_[bb] - margin >= best) continue;
        const float p[4] = {c.x(), c.y(), c.z(), r_[o + i]};
        best = std::min(best, sphere_kernels::sphereGap(p, block(bb)) - margin);
      }
    }
  }
  return best;
}

float SphereChecker::selfGap(float best, bool stop_on_contact) const {
  for (const auto& [la, lb] : self_pairs_) {
    best = pairGap(la, lb, best);
    if (stop_on_contact && best <= 0.0F) return best;
  }
  return best;
}

void SphereChecker::findCandidates(float x_lo, float y_lo, float x_hi, float y_hi) {
  candidates_.clear();
  world_.near(x_lo, y_lo, x_hi, y_hi, stamp_, ++epoch_, candidates_);
  if (epoch_ == std::numeric_limits<std::uint32_t>::max()) {
    std::fill(stamp_.begin(), stamp_.end(), 0U);
    epoch_ = 0;
  }
}

void SphereChecker::evaluate(float cap, const HypothesisSet* relevant, bool stop_on_contact) {
  ++stats_.distance_queries;
  static_gap_ = cap;
  self_gap_ = 2.0F * cap;
  std::fill(state_gaps_.begin(), state_gaps_.end(), cap);
  self_gap_ = selfGap(self_gap_, stop_on_contact);
  if (stop_on_contact && self_gap_ <= 0.0F) return;
  // A solid up to the cap plus the safety margin away can have a gap below the cap.
  const float reach = cap + keep_;
  findCandidates(lo_.x() - reach, lo_.y() - reach, hi_.x() + reach, hi_.y() + reach);
  // Static solids first (they are numbered first): a static contact ends a mask query.
  std::sort(candidates_.begin(), candidates_.end());
  for (const int s : candidates_) {
    const int k = world_.owner(s);
    if (k < 0) {
      static_gap_ = solidGap(s, static_gap_, stop_on_contact);
      if (stop_on_contact && static_gap_ <= 0.0F) return;
    } else if (relevant == nullptr || world_.stateMask(k).intersects(*relevant)) {
      state_gaps_[k] = solidGap(s, state_gaps_[k], true);
    }
  }
}

HypothesisSet SphereChecker::maskHere() {
  ++stats_.pose_checks;
  evaluate(kMaskCap, nullptr, true);
  HypothesisSet mask(hypothesis_count_);
  if (static_gap_ <= 0.0F || self_gap_ <= 0.0F) return mask;
  mask = HypothesisSet(hypothesis_count_, true);
  for (int k = 0; k < world_.stateSolidCount(); ++k) {
    if (state_gaps_[k] <= 0.0F) mask.subtract(world_.stateMask(k));
  }
  return mask;
}

double SphereChecker::reach(const ConfigurationSpace& /*space*/, double sweep) const {
  // States look at geometry within kClearanceCap of a sphere, motions' steps within
  // kMotionGapCap (capFor) of the spheres where each step is taken (the end states' clearances
  // are the motion's inputs), the gaps less the safety margin.
  return body_reach_ + (sweep > 0.0 ? kMotionGapCap : kClearanceCap) + world_.margin() +
         safety_margin_;
}

HypothesisSet SphereChecker::stateMask(const ConfigurationSpace& space,
                                       const ConfigurationSpace::State* s) {
  place(space, s);
  return maskHere();
}

CollisionChecker::Clearance SphereChecker::stateClearance(const ConfigurationSpace& space,
                                                          const ConfigurationSpace::State* s) {
  place(space, s);
  const auto cap = static_cast<float>(kClearanceCap);
  Clearance c;
  c.solids.assign(state_gaps_.size(), cap);
  if (arm_ == nullptr) {
    evaluate(cap, nullptr, false);
    c.static_distance = std::max(0.0F, std::min(static_gap_, 0.5F * self_gap_));
    for (std::size_t k = 0; k < state_gaps_.size(); ++k) {
      c.solids[k] = std::max(0.0F, state_gaps_[k]);
    }
    return c;
  }
  // Per link (and per checked pair), for the motion checks' per-part steps.
  for (const int k : active_) is_active_[k] = 0;
  active_.resize(state_gaps_.size());
  for (std::size_t k = 0; k < active_.size(); ++k) active_[k] = static_cast<int>(k);
  std::fill(is_active_.begin(), is_active_.end(), 1);
  c.parts.assign(static_cast<std::size_t>(model_.linkCount()) + self_pairs_.size(), cap);
  c.static_distance = cap;
  for (int l = 0; l < model_.linkCount(); ++l) {
    if (model_.link(l).block_count == 0) continue;
    c.parts[l] = std::max(0.0F, linkGaps(l, cap, true, false));
    c.static_distance = std::min(c.static_distance, c.parts[l]);
    for (std::size_t k = 0; k < state_gaps_.size(); ++k) {
      c.solids[k] = std::min(c.solids[k], std::max(0.0F, state_gaps_[k]));
    }
  }
  for (std::size_t p = 0; p < self_pairs_.size(); ++p) {
    const float gap = std::max(0.0F, pairGap(self_pairs_[p].first, self_pairs_[p].second, 2 * cap));
    c.parts[model_.linkCount() + p] = gap;
    c.static_distance = std::min(c.static_distance, 0.5F * gap);
  }
  std::fill(is_active_.begin(), is_active_.end(), 0);
  active_.clear();
  return c;
}

void SphereChecker::linkRates(const ConfigurationSpace& space,
                              ConfigurationSpace::Motion& motion, double sweep,
                              std::vector<double>& out) {
  out.assign(static_cast<std::size_t>(model_.linkCount()), sweep);
  pair_rate_.assign(self_pairs_.size(), 2.0 * sweep);
  if (arm_ == nullptr) return;
  ConfigurationSpace::State* const state = scratch_.of(space);
  // The motion's own end states: every coordinate moves linearly between them (yaw the shorter
  // way round), so per unit of the parameter a centre moves at most its rate (see the class).
  const std::size_t dim = static_cast<std::size_t>(space.dimension());
  from_values_.resize(dim);
  to_values_.resize(dim);
  motion.at(0.0, state);
  space.values(state, from_values_.data());
  motion.at(1.0, state);
  space.values(state, to_values_.data());
  const double translation =
      std::hypot(to_values_[0] - from_values_[0], to_values_[1] - from_values_[1]);
  const double turn = angleDistance(from_values_[2], to_values_[2]);
  const std::size_t dof = dim - 3;
  for (std::size_t l = 0; l < out.size(); ++l) {
    double r = translation + yaw_lever_[l] * turn;
    for (std::size_t j = 0; j < dof; ++j) {
      r += joint_lever_[l * dof + j] * std::fabs(to_values_[3 + j] - from_values_[3 + j]);
    }
    // Relative slack for the rounding of the rates (far below the steps' 1e-6 shrink).
    out[l] = std::min(sweep, r * (1.0 + 1e-9));
  }
  pair_rate_.resize(self_pairs_.size());
  for (std::size_t p = 0; p < self_pairs_.size(); ++p) {
    double r = 0.0;
    for (std::size_t j = 0; j < dof; ++j) {
      r += pair_lever_[p * dof + j] * std::fabs(to_values_[3 + j] - from_values_[3 + j]);
    }
    pair_rate_[p] =
        std::min(out[self_pairs_[p].first] + out[self_pairs_[p].second], r * (1.0 + 1e-9));
  }
}

double SphereChecker::endStep(const Group& g, const Clearance* c, double solids,
                              bool check_static) const {
  if (c == nullptr) return 0.0;  // unknown: the end state itself is checked first
  const bool parts = !c->parts.empty();
  double step = std::numeric_limits<double>::infinity();
  for (const int l : g.links) {
    const double world =
        check_static ? std::min<double>(parts ? c->parts[l] : c->static_distance, solids)
                     : solids;
    if (rate_[l] > 0.0) step = std::min(step, world / rate_[l]);
  }
  if (!check_static) return step;
  for (const int p : g.pairs) {
    // Without parts, the pair's gap is at least twice the static clearance (Clearance).
    const double gap = parts ? c->parts[model_.linkCount() + p] : 2.0 * c->static_distance;
    if (pair_rate_[p] > 0.0) step = std::min(step, gap / pair_rate_[p]);
  }
  return step;
}

float SphereChecker::linkGaps(int l, float cap, bool check_static, bool stop_on_contact) {
  ++stats_.distance_queries;
  for (const int k : active_) state_gaps_[k] = cap;
  const Eigen::Vector2f c = link_centre_[l].head<2>();
  const float reach = link_radius_[l] + cap + keep_;
  findCandidates(c.x() - reach, c.y() - reach, c.x() + reach, c.y() + reach);
  float static_gap = cap;
  for (const int s : candidates_) {
    const int k = world_.owner(s);
    if (k < 0) {
      if (!check_static) continue;
      static_gap = linkSolidGap(l, s, static_gap, false);
      if (stop_on_contact && static_gap < kMinClearance) return static_gap;
    } else if (is_active_[k]) {
      state_gaps_[k] = linkSolidGap(l, s, state_gaps_[k], false);
    }
  }
  return static_gap;
}

bool SphereChecker::checkGroup(const Group& g, double span, bool check_static,
                               HypothesisSet& mask, double& step) {
  step = std::numeric_limits<double>::infinity();
  for (const int l : g.links) {
    placeLink(l);
    if (rate_[l] <= 0.0) continue;  // does not move
    // Nothing farther than the link travels over the rest of the uncovered stretch matters.
    const float cap = capFor(span * rate_[l]);
    const double static_gap = linkGaps(l, cap, check_static, true);
    if (check_static && static_gap < kMinClearance) return false;
    double gap = check_static ? static_gap : std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < active_.size();) {
      const int k = active_[i];
      if (state_gaps_[k] < kMinClearance) {
        mask.subtract(world_.stateMask(k));
        is_active_[k] = 0;
        active_[i] = active_.back();
        active_.pop_back();
        continue;
      }
      gap = std::min(gap, static_cast<double>(state_gaps_[k]));
      ++i;
    }
    step = std::min(step, gap / rate_[l]);
  }
  if (check_static) {
    for (const int p : g.pairs) {
      const auto [la, lb] = self_pairs_[p];
      placeLink(la);
      placeLink(lb);
      const double rate = pair_rate_[p];
      if (rate <= 0.0) continue;
      const double gap = pairGap(la, lb, capFor(span * rate));
      if (gap < kMinClearance) return false;
      step = std::min(step, gap / rate);
    }
  }
  // Solids whose hypotheses are all gone can no longer change the answer.
  for (std::size_t i = 0; i < active_.size();) {
    const int k = active_[i];
    if (world_.stateMask(k).intersects(mask)) {
      ++i;
      continue;
    }
    is_active_[k] = 0;
    active_[i] = active_.back();
    active_.pop_back();
  }
  return true;
}

int SphereChecker::nextGroup(bool& forward) const {
  int best = -1;
  double best_step = std::numeric_limits<double>::infinity();
  for (int g = 0; g < static_cast<int>(fronts_.size()); ++g) {
    const Front& f = fronts_[g];
    if (f.lo >= f.hi) continue;
    const double step = std::min(f.step_lo, f.step_hi);
    if (best < 0 || step < best_step) {
      best = g;
      best_step = step;
      forward = f.step_lo <= f.step_hi;
    }
  }
  return best;
}

HypothesisSet SphereChecker::motionMask(const ConfigurationSpace& space,
                                        ConfigurationSpace::Motion& motion, double sweep,
                                        const HypothesisSet& endpoints, double /*resolution*/,
                                        const Clearance* from, const Clearance* to) {
  ++stats_.motion_checks;
  HypothesisSet mask = endpoints;
  if (mask.empty() || sweep <= 0.0) return mask;
  // Geometry out of reach of the motion: every state is nearer than its clearance to one end.
  const double reach = sweep * (1.0 + 1e-6) + 1e-6;
  const bool have = from != nullptr && to != nullptr;
  const bool check_static =
      !have || static_cast<double>(from->static_distance) + to->static_distance <= reach;
  for (const int k : active_) is_active_[k] = 0;
  active_.clear();
  for (int k = 0; k < world_.stateSolidCount(); ++k) {
    if (!world_.stateMask(k).intersects(mask)) continue;
    if (have && static_cast<double>(from->solids[k]) + to->solids[k] > reach) continue;
    active_.push_back(k);
    is_active_[k] = 1;
  }
  if (!check_static && active_.empty()) {
    ++stats_.motions_skipped;
    return mask;
  }
  if (stepping_ == MotionStepping::kPerLink) {
    linkRates(space, motion, sweep, rate_);
  } else {
    rate_.assign(static_cast<std::size_t>(model_.linkCount()), sweep);
    pair_rate_.assign(self_pairs_.size(), 2.0 * sweep);
  }
  return stepMotion(motion, space, check_static, from, to, mask);
}

HypothesisSet SphereChecker::stepMotion(ConfigurationSpace::Motion& motion,
                                        const ConfigurationSpace& space, bool check_static,
                                        const Clearance* from, const Clearance* to,
                                        HypothesisSet mask) {
  ConfigurationSpace::State* const state = scratch_.of(space);
  const std::vector<Group>& groups =
      stepping_ == MotionStepping::kPerLink ? per_link_groups_ : whole_robot_group_;
  // The end states' clearances to the state solids still relevant.
  auto solidClearance = [&](const Clearance* c) {
    double g = std::numeric_limits<double>::infinity();
    if (c == nullptr) return g;
    for (const int k : active_) g = std::min(g, static_cast<double>(c->solids[k]));
    return g;
  };
  const double s_from = solidClearance(from), s_to = solidClearance(to);
  fronts_.resize(groups.size());
  for (std::size_t g = 0; g < groups.size(); ++g) {
    Front& f = fronts_[g];
    f.step_lo = endStep(groups[g], from, s_from, check_static);
    f.step_hi = endStep(groups[g], to, s_to, check_static);
    f.lo = kStepShrink * f.step_lo;
    f.hi = 1.0 - kStepShrink * f.step_hi;
  }
  bool forward = true;
  for (int states = 0, g = nextGroup(forward); g >= 0; g = nextGroup(forward), ++states) {
    if (states == kMaxMotionStates) {
      if (check_static) return HypothesisSet(hypothesis_count_);
      for (const int k : active_) mask.subtract(world_.stateMask(k));
      return mask;
    }
    const double t = forward ? fronts_[g].lo : fronts_[g].hi;
    motion.at(t, state);
    placeFrames(space, state);
    ++stats_.motion_states;
    // This group, and every other whose next check on the same side is near t (t inside its
    // proven-free stretch, at most kShareStates of its last step short of its next check).
    for (std::size_t h = 0; h < groups.size(); ++h) {
      Front& f = fronts_[h];
      if (f.lo >= f.hi) continue;
      const bool share = forward ? t <= f.lo && f.lo - t <= kShareStates * f.step_lo
                                 : t >= f.hi && t - f.hi <= kShareStates * f.step_hi;
      if (static_cast<int>(h) != g && !share) continue;
      double step = 0.0;
      if (!checkGroup(groups[h], forward ? f.hi - t : t - f.lo, check_static, mask, step)) {
        return HypothesisSet(hypothesis_count_);
      }
      if (forward) {
        f.step_lo = step;
        f.lo = std::max(f.lo, t + kStepShrink * step);
      } else {
        f.step_hi = step;
        f.hi = std::min(f.hi, t - kStepShrink * step);
      }
    }
    if (mask.empty() || (!check_static && active_.empty())) return mask;
  }
  return mask;
}

}  // namespace pto::core
