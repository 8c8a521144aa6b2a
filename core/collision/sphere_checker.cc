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

float dist(const Eigen::Vector3f& a, const Eigen::Vector3f& b) { return (a - b).norm(); }

/// How far the model's spheres reach beyond the robot's reference point (planar) or base origin.
double reachOf(const SphereModel& m) {
  double reach = 0.0;
  for (const auto& s : m.spheres()) reach = std::max(reach, s.centre.norm() + s.radius);
  return reach;
}

}  // namespace

SphereChecker::SphereChecker(const Scene& scene, const HypothesisSpace& hypotheses,
                             std::shared_ptr<const KinematicChain> chain, const SphereModel* model)
    : model_(model != nullptr ? *model
             : chain != nullptr ? SphereModel::fromChain(*chain)
                                : SphereModel::fromFootprint(scene.robot.footprint)),
      world_(scene, hypotheses,
             chain != nullptr ? chain->maxRadius() + SphereModel::kDefaultTolerance
                              : reachOf(model_)),
      hypothesis_count_(hypotheses.size()) {
  if (scene.robot.kind == RobotKind::kMobileManipulator) {
    PTO_DEMAND(chain != nullptr);
    PTO_DEMAND(model_.linkCount() == chain->linkCount());
    self_pairs_ = SelfCollision(*chain).checkedPairs();
    arm_ = std::make_unique<ArmModel>(std::move(chain), scene.robot);
  } else {
    PTO_DEMAND(model_.linkCount() == 1);
  }
  const std::size_t slots = static_cast<std::size_t>(model_.blockCount()) * kBlock;
  x_.assign(slots, kFarAway);
  y_.assign(slots, kFarAway);
  z_.assign(slots, kFarAway);
  r_.assign(slots, 0.0F);
  for (int b = 0; b < model_.blockCount(); ++b) {
    const auto& blk = model_.block(b);
    for (int i = 0; i < blk.count; ++i) {
      r_[static_cast<std::size_t>(b) * kBlock + i] =
          static_cast<float>(model_.spheres()[blk.first + i].radius);
    }
    block_radius_.push_back(static_cast<float>(blk.bound.radius));
  }
  for (int l = 0; l < model_.linkCount(); ++l) {
    link_radius_.push_back(static_cast<float>(model_.link(l).bound.radius));
  }
  block_centre_.resize(block_radius_.size());
  link_centre_.resize(link_radius_.size());
  state_gaps_.resize(static_cast<std::size_t>(world_.stateSolidCount()));
}

SphereChecker::~SphereChecker() {
  if (scratch_ != nullptr) scratch_space_->freeState(scratch_);
}

sphere_kernels::Block SphereChecker::block(int b) const {
  const std::size_t o = static_cast<std::size_t>(b) * kBlock;
  return {x_.data() + o, y_.data() + o, z_.data() + o, r_.data() + o};
}

void SphereChecker::place(const ConfigurationSpace& space, const ConfigurationSpace::State* s) {
  values_.resize(static_cast<std::size_t>(space.dimension()));
  Eigen::Isometry3d planar;
  if (arm_ != nullptr) {
    space.values(s, values_.data());
    arm_->place(values_.data());
  } else {
    double x, y, yaw;
    space.pose2(s, x, y, yaw);
    planar = planarPose(x, y, yaw);
  }
  lo_.setConstant(std::numeric_limits<float>::infinity());
  hi_.setConstant(-std::numeric_limits<float>::infinity());
  const auto& spheres = model_.spheres();
  for (int l = 0; l < model_.linkCount(); ++l) {
    const SphereModel::Link& link = model_.link(l);
    if (link.block_count == 0) continue;
    const Eigen::Isometry3d& pose = arm_ != nullptr ? arm_->linkPose(l) : planar;
    link_centre_[l] = (pose * link.bound.centre).cast<float>();
    lo_ = lo_.cwiseMin(link_centre_[l].head<2>() - Eigen::Vector2f::Constant(link_radius_[l]));
    hi_ = hi_.cwiseMax(link_centre_[l].head<2>() + Eigen::Vector2f::Constant(link_radius_[l]));
    for (int b = link.first_block; b < link.first_block + link.block_count; ++b) {
      const SphereModel::Block& blk = model_.block(b);
      block_centre_[b] = (pose * blk.bound.centre).cast<float>();
      const std::size_t o = static_cast<std::size_t>(b) * kBlock;
      for (int i = 0; i < blk.count; ++i) {
        const Eigen::Vector3d c = pose * spheres[blk.first + i].centre;
        x_[o + i] = static_cast<float>(c.x());
        y_[o + i] = static_cast<float>(c.y());
        z_[o + i] = static_cast<float>(c.z());
      }
    }
  }
}

float SphereChecker::solidGap(int s, float best, bool stop_on_contact) const {
  const float margin = world_.margin();
  const Eigen::Vector3f sc = world_.boundCentre(s);
  const float sr = world_.boundRadius(s);
  for (int l = 0; l < model_.linkCount(); ++l) {
    const SphereModel::Link& link = model_.link(l);
    if (link.block_count == 0) continue;
    if (dist(link_centre_[l], sc) - link_radius_[l] - sr - margin >= best) continue;
    for (int b = link.first_block; b < link.first_block + link.block_count; ++b) {
      if (dist(block_centre_[b], sc) - block_radius_[b] - sr - margin >= best) continue;
      best = std::min(best, world_.gap(s, block(b)) - margin);
      if (stop_on_contact && best <= 0.0F) return best;
    }
  }
  return best;
}

float SphereChecker::selfGap(float best, bool stop_on_contact) const {
  const float margin = world_.margin();
  for (const auto& [la, lb] : self_pairs_) {
    const SphereModel::Link& a = model_.link(la);
    const SphereModel::Link& b = model_.link(lb);
    if (a.block_count == 0 || b.block_count == 0) continue;
    if (dist(link_centre_[la], link_centre_[lb]) - link_radius_[la] - link_radius_[lb] - margin >=
        best) {
      continue;
    }
    for (int ba = a.first_block; ba < a.first_block + a.block_count; ++ba) {
      for (int bb = b.first_block; bb < b.first_block + b.block_count; ++bb) {
        if (dist(block_centre_[ba], block_centre_[bb]) - block_radius_[ba] - block_radius_[bb] -
                margin >= best) {
          continue;
        }
        const std::size_t o = static_cast<std::size_t>(ba) * kBlock;
        for (int i = 0; i < model_.block(ba).count; ++i) {
          const float p[4] = {x_[o + i], y_[o + i], z_[o + i], r_[o + i]};
          best = std::min(best, sphere_kernels::sphereGap(p, block(bb)) - margin);
          if (stop_on_contact && best <= 0.0F) return best;
        }
      }
    }
  }
  return best;
}

void SphereChecker::evaluate(float cap, const HypothesisSet* relevant, bool stop_on_contact,
                             bool with_static) {
  ++stats_.distance_queries;
  static_gap_ = cap;
  self_gap_ = 2.0F * cap;
  std::fill(state_gaps_.begin(), state_gaps_.end(), cap);
  if (with_static) {
    self_gap_ = selfGap(self_gap_, stop_on_contact);
    if (stop_on_contact && self_gap_ <= 0.0F) return;
  }
  candidates_.clear();
  world_.near(lo_.x() - cap, lo_.y() - cap, hi_.x() + cap, hi_.y() + cap, stamp_, ++epoch_,
              candidates_);
  if (epoch_ == std::numeric_limits<std::uint32_t>::max()) {
    std::fill(stamp_.begin(), stamp_.end(), 0U);
    epoch_ = 0;
  }
  // Static solids first (they are numbered first): a static contact ends a mask query.
  std::sort(candidates_.begin(), candidates_.end());
  for (const int s : candidates_) {
    const int k = world_.owner(s);
    if (k < 0) {
      if (!with_static) continue;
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

HypothesisSet SphereChecker::stateMask(const ConfigurationSpace& space,
                                       const ConfigurationSpace::State* s) {
  place(space, s);
  return maskHere();
}

CollisionChecker::Clearance SphereChecker::stateClearance(const ConfigurationSpace& space,
                                                          const ConfigurationSpace::State* s) {
  place(space, s);
  evaluate(static_cast<float>(kClearanceCap), nullptr, false);
  Clearance c;
  c.static_distance = std::max(0.0F, std::min(static_gap_, 0.5F * self_gap_));
  c.solids.resize(state_gaps_.size());
  for (std::size_t k = 0; k < state_gaps_.size(); ++k) c.solids[k] = std::max(0.0F, state_gaps_[k]);
  return c;
}

bool SphereChecker::checkMotionState(float cap, bool check_static, HypothesisSet& mask,
                                     double& clearance) {
  evaluate(cap, &mask, true, check_static);
  clearance = std::numeric_limits<double>::infinity();
  if (check_static) {
    clearance = std::min(static_gap_, 0.5F * self_gap_);
    if (clearance < kMinClearance) return false;
  }
  for (std::size_t i = 0; i < active_.size();) {
    const int k = active_[i];
    if (state_gaps_[k] < kMinClearance) {
      mask.subtract(world_.stateMask(k));
      active_[i] = active_.back();
      active_.pop_back();
      continue;
    }
    clearance = std::min(clearance, static_cast<double>(state_gaps_[k]));
    ++i;
  }
  // Solids whose hypotheses are all gone can no longer change the answer.
  active_.erase(std::remove_if(active_.begin(), active_.end(),
                               [&](int k) { return !world_.stateMask(k).intersects(mask); }),
                active_.end());
  return true;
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
  active_.clear();
  for (int k = 0; k < world_.stateSolidCount(); ++k) {
    if (!world_.stateMask(k).intersects(mask)) continue;
    if (have && static_cast<double>(from->solids[k]) + to->solids[k] > reach) continue;
    active_.push_back(k);
  }
  if (!check_static && active_.empty()) {
    ++stats_.motions_skipped;
    return mask;
  }
  if (scratch_space_ != space.space()) {
    if (scratch_ != nullptr) scratch_space_->freeState(scratch_);
    scratch_space_ = space.space();
    scratch_ = scratch_space_->allocState();
  }
  // The clearance an end state's measurement gives to what is still relevant (0: unknown).
  auto endClearance = [&](const Clearance* c) {
    if (c == nullptr) return 0.0;
    double g = check_static ? c->static_distance : std::numeric_limits<double>::infinity();
    for (const int k : active_) g = std::min(g, static_cast<double>(c->solids[k]));
    return g;
  };
  // [0, lo + g_lo / sweep) and (hi - g_hi / sweep, 1] are proven free (times kStepShrink).
  double lo = 0.0, hi = 1.0, g_lo = endClearance(from), g_hi = endClearance(to);
  for (int states = 0; lo + kStepShrink * g_lo / sweep < hi - kStepShrink * g_hi / sweep;
       ++states) {
    if (states == kMaxMotionStates) {
      if (check_static) return HypothesisSet(hypothesis_count_);
      for (const int k : active_) mask.subtract(world_.stateMask(k));
      return mask;
    }
    const bool forward = g_lo <= g_hi;
    if (forward) {
      lo += kStepShrink * g_lo / sweep;
    } else {
      hi -= kStepShrink * g_hi / sweep;
    }
    motion.at(forward ? lo : hi, scratch_);
    place(space, scratch_);
    ++stats_.motion_states;
    // Nothing farther than the rest of the uncovered stretch matters.
    const auto cap = static_cast<float>((hi - lo) * sweep * (1.0 + 1e-6) + 1e-6);
    double g = 0.0;
    if (!checkMotionState(cap, check_static, mask, g)) return HypothesisSet(hypothesis_count_);
    if (mask.empty() || (!check_static && active_.empty())) return mask;
    (forward ? g_lo : g_hi) = g;
  }
  return mask;
}

}  // namespace pto::core
