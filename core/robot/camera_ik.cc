#include "pto/core/robot/camera_ik.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "pto/core/base/check.h"

namespace pto::core {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Levenberg–Marquardt damping: adapted between these, a restart when it would exceed the cap.
constexpr double kMinDamping = 1e-4;
constexpr double kMaxDamping = 1e2;
// Random initial joint values stay this fraction of each range away from the limits.
constexpr double kGuessMargin = 0.1;
// Below this horizontal norm a direction counts as vertical.
constexpr double kVertical = 1e-6;

double wrapAngle(double a) {
  a = std::remainder(a, 2.0 * kPi);
  return a <= -kPi ? a + 2.0 * kPi : a;
}

}  // namespace

CameraIk::CameraIk(const KinematicChain& chain, int camera_link, const Eigen::Isometry3d& mount,
                   CameraIkOptions options)
    : chain_(&chain), camera_link_(camera_link), mount_(mount), options_(options) {
  PTO_DEMAND(camera_link >= 0 && camera_link < chain.linkCount());
  PTO_DEMAND(options_.base_bounds.x_min <= options_.base_bounds.x_max);
  PTO_DEMAND(options_.base_bounds.y_min <= options_.base_bounds.y_max);
  PTO_DEMAND(options_.iterations_per_restart >= 1);
  const int n = dimension();
  poses_.assign(static_cast<std::size_t>(chain.linkCount()), Eigen::Isometry3d::Identity());
  z_ = Eigen::VectorXd::Zero(n);
  trial_ = Eigen::VectorXd::Zero(n);
  step_ = Eigen::VectorXd::Zero(n);
  jacobian_ = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, n);
  error_.setZero();
  out_.assign(static_cast<std::size_t>(n), 0.0);
}

Eigen::Isometry3d CameraIk::cameraPose(const double* configuration) {
  chain_->forward(planarPose(configuration[0], configuration[1], configuration[2]), configuration + 3,
                  poses_.data());
  return poses_[camera_link_] * mount_;
}

void CameraIk::evaluate(const Eigen::Vector3d& position, const Eigen::Vector3d& direction) {
  camera_ = cameraPose(z_.data());
  const Eigen::Matrix3d& rc = camera_.linear();
  // The level camera frame that looks along `direction`: y horizontal, z up.
  Eigen::Vector3d y = Eigen::Vector3d::UnitZ().cross(direction);
  if (y.norm() < kVertical) {
    // Looking straight up or down every roll is level: keep the current one.
    y = rc.col(1) - rc.col(1).dot(direction) * direction;
    if (y.norm() < kVertical) y = direction.unitOrthogonal();
  }
  y.normalize();
  Eigen::Matrix3d desired;
  desired.col(0) = direction;
  desired.col(1) = y;
  desired.col(2) = direction.cross(y);
  const Eigen::AngleAxisd rotation(desired * rc.transpose());
  error_.head<3>() = position - camera_.translation();
  error_.tail<3>() = options_.rotation_weight * rotation.angle() * rotation.axis();
}

CameraIk::Errors CameraIk::errors(const Eigen::Vector3d& position,
                                  const Eigen::Vector3d& direction) const {
  const Eigen::Matrix3d& rc = camera_.linear();
  Errors e;
  e.position = (position - camera_.translation()).norm();
  e.angle = std::acos(std::clamp(rc.col(0).dot(direction), -1.0, 1.0));
  e.level = std::asin(std::min(1.0, std::abs(rc.col(1).z())));
  e.up_ok = rc.col(2).z() >= -std::sin(options_.level_tolerance);
  return e;
}

bool CameraIk::withinTolerance(const Errors& e) const {
  return e.position <= options_.position_tolerance && e.angle <= options_.angle_tolerance &&
         e.level <= options_.level_tolerance && e.up_ok;
}

void CameraIk::project(Eigen::VectorXd& z) const {
  const Bounds2& b = options_.base_bounds;
  z[0] = std::clamp(z[0], b.x_min, b.x_max);
  z[1] = std::clamp(z[1], b.y_min, b.y_max);
  z[2] = wrapAngle(z[2]);
  for (int j = 0; j < chain_->dof(); ++j) {
    z[3 + j] = std::clamp(z[3 + j], chain_->lowerLimit(j), chain_->upperLimit(j));
  }
}

void CameraIk::initialGuess(const Eigen::Vector3d& position, const Eigen::Vector3d& direction,
                            std::mt19937_64& rng, bool first) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int j = 0; j < chain_->dof(); ++j) {
    const double lo = chain_->lowerLimit(j), hi = chain_->upperLimit(j);
    const double u = first ? 0.5 : kGuessMargin + (1.0 - 2.0 * kGuessMargin) * unit(rng);
    z_[3 + j] = lo + u * (hi - lo);
  }
  // Camera pose with the base at the origin; then turn and move the base so that the camera's
  // heading matches the view direction's and the camera sits at the target.
  z_[0] = z_[1] = z_[2] = 0.0;
  const Eigen::Isometry3d c = cameraPose(z_.data());
  const Eigen::Vector3d axis = c.linear().col(0);
  double yaw = 0.0;
  const bool random_yaw = !first && unit(rng) < 0.25;
  if (random_yaw || std::hypot(direction.x(), direction.y()) < kVertical ||
      std::hypot(axis.x(), axis.y()) < kVertical) {
    yaw = 2.0 * kPi * unit(rng) - kPi;
  } else {
    yaw = std::atan2(direction.y(), direction.x()) - std::atan2(axis.y(), axis.x());
  }
  const Eigen::Vector2d offset = Eigen::Rotation2Dd(yaw) * c.translation().head<2>();
  z_[0] = position.x() - offset.x();
  z_[1] = position.y() - offset.y();
  z_[2] = yaw;
  project(z_);
}

CameraIkResult CameraIk::solve(const Eigen::Vector3d& position, const Eigen::Vector3d& look_at,
                               std::mt19937_64& rng, const Accept& accept) {
  CameraIkResult result;
  const Eigen::Vector3d view = look_at - position;
  if (!(view.norm() > 1e-9) || !position.allFinite() || !look_at.allFinite()) return result;
  const Eigen::Vector3d direction = view.normalized();
  const int dof = chain_->dof();
  const double w = options_.rotation_weight;

  int total = 0;
  for (int attempt = 0; total < options_.max_iterations; ++attempt) {
    if (attempt > 0) ++result.restarts;
    initialGuess(position, direction, rng, attempt == 0);
    evaluate(position, direction);
    double cost = error_.squaredNorm();
    double lambda = options_.damping;
    for (int it = 0; it < options_.iterations_per_restart && total < options_.max_iterations;
         ++it) {
      ++total;
      const Errors e = errors(position, direction);
      if (withinTolerance(e)) {
        for (int i = 0; i < 3 + dof; ++i) out_[i] = z_[i];
        if (!accept || accept(out_)) {
          result.status = CameraIkResult::Status::kSolved;
          result.configuration = out_;
          result.iterations = total;
          result.position_error = e.position;
          result.angle_error = e.angle;
          return result;
        }
        break;
      }
      // Jacobian of the camera point and frame: base columns, then the chain's.
      const Eigen::Vector3d p = camera_.translation();
      jacobian_.leftCols<3>().setZero();
      jacobian_(0, 0) = 1.0;
      jacobian_(1, 1) = 1.0;
      jacobian_.col(2).head<3>() =
          Eigen::Vector3d::UnitZ().cross(p - Eigen::Vector3d(z_[0], z_[1], 0.0));
      jacobian_(5, 2) = 1.0;
      chain_->jacobian(poses_.data(), camera_link_, p, jacobian_.rightCols(dof));
      jacobian_.bottomRows<3>() *= w;

      // Coefficient-wise products: no GEMM workspace, so no allocation.
      Eigen::Matrix<double, 6, 6> a;
      a.noalias() = jacobian_.lazyProduct(jacobian_.transpose());
      a.diagonal().array() += lambda * lambda;
      const Eigen::Matrix<double, 6, 1> y = a.ldlt().solve(error_);
      step_.noalias() = jacobian_.transpose().lazyProduct(y);
      const double largest = step_.cwiseAbs().maxCoeff();
      if (largest > options_.max_step) step_ *= options_.max_step / largest;

      trial_ = z_ + step_;
      project(trial_);
      z_.swap(trial_);
      evaluate(position, direction);
      const double trial_cost = error_.squaredNorm();
      if (trial_cost < cost) {
        cost = trial_cost;
        lambda = std::max(kMinDamping, 0.5 * lambda);
      } else {
        z_.swap(trial_);
        evaluate(position, direction);
        lambda *= 4.0;
        if (lambda > kMaxDamping) break;  // stuck (a local minimum or against the limits)
      }
    }
  }
  result.iterations = total;
  return result;
}

}  // namespace pto::core
