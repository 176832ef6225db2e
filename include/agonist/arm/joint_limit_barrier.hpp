// agonist control tree: the joint-limit barrier, a passive joint task that acts only near the
// model's position limits (docs/theory.md, "The joint-limit barrier"). Any composition takes it
// like any other task.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "agonist/validation.hpp"
#include "agonist/arm/tasks.hpp"

namespace agonist {

/// Within a margin delta [rad] of a joint's limit, at a distance d < delta, a spring with the
/// potential V = k (delta - d)^2 / 2 pushes the joint away from the limit, and a damper
/// -b s dq with s = (delta - d) / delta (0 at the margin, 1 at the limit) takes energy out;
/// away from the limits the torque is zero. The stored energy is the sum of V (the damping only
/// dissipates), so the barrier is passive like any task. Its Jacobian is the identity (one row
/// per joint); a joint without finite limits has no barrier.
class JointLimitBarrier : public Task {
 public:
  /// The fraction of the joint's torque limit that the default stiffness gives at the limit.
  static constexpr double kLimitTorqueFraction = 0.2;
  /// b = this time [s] x k when no damping is given.
  static constexpr double kDampingTime = 0.05;

  /// k = 0.2 tau_max / delta [N m/rad]: at the limit (d = 0) the barrier's torque is 20 % of the
  /// joint's torque limit tau_max [N m].
  static Eigen::VectorXd default_stiffness(const Eigen::VectorXd& torque_limits, double margin) {
    return (kLimitTorqueFraction / margin) * torque_limits;
  }

  /// `margin` delta [rad]; `stiffness` k [N m/rad] per joint (see default_stiffness);
  /// `damping` b [N m s/rad] per joint at the limit, empty for 0.05 s x k. ConfigError unless
  /// delta is finite, > 0 and at most half of every limited joint's range, and k, b finite >= 0.
  JointLimitBarrier(const RobotModel& model, double margin, const Eigen::VectorXd& stiffness,
                    const Eigen::VectorXd& damping = Eigen::VectorXd(), std::string name = "joint_limits")
      : Task(std::move(name), model.nv(), model.nv()),
        margin_(margin),
        stiffness_(stiffness),
        damping_(damping.size() == 0 ? Eigen::VectorXd(kDampingTime * stiffness) : damping),
        lower_(model.lower_limits()),
        upper_(model.upper_limits()) {
    const std::string owner = "JointLimitBarrier";
    const Eigen::Index n = model.nv();
    detail::require_positive(owner, "margin [rad]", margin);
    detail::require_size(owner, "stiffness [N m/rad]", n, stiffness_.size());
    detail::require_size(owner, "damping [N m s/rad]", n, damping_.size());
    for (Eigen::Index i = 0; i < n; ++i) {
      const std::string joint = "[" + std::to_string(i) + "]";
      detail::require_non_negative(owner, "stiffness" + joint + " [N m/rad]", stiffness_[i]);
      detail::require_non_negative(owner, "damping" + joint + " [N m s/rad]", damping_[i]);
      if (limited(i) && 2.0 * margin > upper_[i] - lower_[i])
        detail::throw_config_error(owner, "margin [rad]", "at most half of joint " + std::to_string(i) + "'s range " +
                                                              detail::format_value(upper_[i] - lower_[i]) + " rad",
                                   margin);
    }
    jacobian_.setIdentity();
    distance_ = Eigen::VectorXd::Zero(n);
    active_ = Eigen::VectorXd::Zero(n);
  }

  void update(const TickContext& context) noexcept override {
    const Eigen::VectorXd& q = context.model.q();
    const Eigen::VectorXd& dq = context.model.dq();
    energy_ = 0.0;
    torque_.setZero();
    active_.setZero();
    for (Eigen::Index i = 0; i < joints(); ++i) {
      if (!limited(i)) {
        distance_[i] = std::numeric_limits<double>::infinity();
        continue;
      }
      const double to_lower = q[i] - lower_[i];
      const double to_upper = upper_[i] - q[i];
      distance_[i] = std::min(to_lower, to_upper);
      if (distance_[i] >= margin_) continue;
      const double depth = margin_ - distance_[i];
      const double push = to_lower < to_upper ? 1.0 : -1.0;  // away from the nearer limit
      torque_[i] = push * stiffness_[i] * depth - damping_[i] * (depth / margin_) * dq[i];
      energy_ += 0.5 * stiffness_[i] * depth * depth;
      active_[i] = 1.0;
    }
  }

  FaultReason fault() const noexcept override { return FaultReason::none; }
  void reset() noexcept override {
    torque_.setZero();
    energy_ = 0.0;
  }
  /// The sum of V over the joints [J].
  double stored_energy() const noexcept override { return energy_; }

  std::vector<TelemetryField> telemetry_fields() const override {
    return {{"distance", joints()}, {"active", joints(), true}, {"energy", 1, false, true}};
  }
  void write_telemetry(double* out) const noexcept override {
    Eigen::VectorXd::Map(out, joints()) = distance_;
    Eigen::VectorXd::Map(out + joints(), joints()) = active_;
    out[2 * joints()] = energy_;
  }

  double margin() const noexcept { return margin_; }
  const Eigen::VectorXd& stiffness() const noexcept { return stiffness_; }
  const Eigen::VectorXd& damping() const noexcept { return damping_; }
  /// Each joint's distance to its nearer limit at the last tick [rad] (inf without limits).
  const Eigen::VectorXd& distance() const noexcept { return distance_; }

 private:
  bool limited(Eigen::Index i) const noexcept {
    return std::isfinite(lower_[i]) && std::isfinite(upper_[i]) && upper_[i] > lower_[i];
  }

  double margin_;
  Eigen::VectorXd stiffness_, damping_, lower_, upper_, distance_, active_;
  double energy_ = 0.0;
};

}  // namespace agonist
