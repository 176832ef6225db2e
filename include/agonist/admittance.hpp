// agonist: the admittance of hand guiding (docs/theory.md, "Hand guiding"): an interaction force,
// past a deadband with hysteresis, drives a virtual mass-damper (and optionally a spring) whose
// position is an offset added to a task's target, so that a hand can move the target.
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

#include "agonist/validation.hpp"

namespace agonist {

/// The settings of an Admittance. Units: SI.
struct AdmittanceOptions {
  double mass = 2.0;             ///< M_a [kg], the virtual mass the force accelerates
  double damping = 60.0;         ///< D_a [N s/m]: a held force F moves the target at F / D_a
  double stiffness = 0.0;        ///< K_a [N/m] pulling the offset back: 0 pushes and stays, > 0 springs back
  double engage_force = 6.0;     ///< F_on [N]: the force's magnitude that starts guiding
  double release_force = 3.0;    ///< F_off [N] < F_on: guiding stops below it; it is the deadband subtracted
  double max_speed = 0.25;       ///< v_cap [m/s], the offset's largest speed
  double max_offset = 0.5;       ///< r_max [m], the offset's largest distance from the task's target
  double period = 1e-3;          ///< T [s], the control period
};

/// A 3-D virtual mass-damper-spring moved by a force past a deadband with hysteresis:
///   engaged  when |F| > F_on, until |F| < F_off (F_off < F_on);
///   F_eff = F (1 - F_off / |F|) while engaged, else 0  (continuous where guiding stops);
///   M_a dv/dt = F_eff - D_a v - K_a x,  dx/dt = v,
/// stepped once per period T with the damping implicit (stable for every D_a, M_a and T):
///   v+ = (v + T (F_eff - K_a x) / M_a) / (1 + T D_a / M_a),  |v+| <= v_cap,  x+ = x + T v+,  |x+| <= r_max
/// (where the offset meets r_max, its outward velocity is removed). The storage is
/// S_a = M_a |v|^2 / 2 + K_a |x|^2 / 2 and the input work W_a = sum of T F_eff . v+ (v+ after the
/// speed cap). With D_a >= K_a T / 2 (required), every step keeps S_a+ - S_a <= T F_eff . v+: the
/// implicit damper takes T D_a |v+|^2 out, the explicit spring adds at most K_a T^2 |v+|^2 / 2, and
/// the speed cap and the offset's bound only take energy out. So S_a(t) - S_a(0) <= W_a(t) (a test).
/// Every per-tick call is noexcept and allocation-free.
class Admittance {
 public:
  Admittance() = default;
  explicit Admittance(const AdmittanceOptions& options) : options_(options) {
    const char* owner = "Admittance";
    detail::require_positive(owner, "mass (M_a) [kg]", options.mass);
    detail::require_positive(owner, "period (T) [s]", options.period);
    detail::require_non_negative(owner, "stiffness (K_a) [N/m]", options.stiffness);
    detail::require_positive(owner, "damping (D_a) [N s/m]", options.damping);
    if (options.damping < 0.5 * options.stiffness * options.period)
      detail::throw_config_error(owner, "damping (D_a) [N s/m]", ">= stiffness (K_a) x period (T) / 2 (passive)",
                                 options.damping);
    detail::require_positive(owner, "release_force (F_off) [N]", options.release_force);
    if (!std::isfinite(options.engage_force) || options.engage_force <= options.release_force)
      detail::throw_config_error(owner, "engage_force (F_on) [N]", "finite and > release_force (F_off)",
                                 options.engage_force);
    detail::require_positive(owner, "max_speed (v_cap) [m/s]", options.max_speed);
    detail::require_positive(owner, "max_offset (r_max) [m]", options.max_offset);
  }

  /// One period under the interaction force `force` [N] (world); a non-finite force counts as
  /// none. Returns the offset [m].
  const Eigen::Vector3d& update(const Eigen::Vector3d& force) noexcept {
    const AdmittanceOptions& o = options_;
    const double magnitude = force.allFinite() ? force.norm() : 0.0;
    engaged_ = engaged_ ? magnitude >= o.release_force : magnitude > o.engage_force;
    effective_ = engaged_ ? (force * (1.0 - o.release_force / magnitude)).eval() : Eigen::Vector3d::Zero();
    velocity_ = (velocity_ + o.period / o.mass * (effective_ - o.stiffness * offset_)) /
                (1.0 + o.period * o.damping / o.mass);
    const double speed = velocity_.norm();
    if (speed > o.max_speed) velocity_ *= o.max_speed / speed;
    offset_ += o.period * velocity_;
    work_ += o.period * effective_.dot(velocity_);
    const double distance = offset_.norm();
    if (distance > o.max_offset) {
      const Eigen::Vector3d outward = offset_ / distance;
      offset_ = o.max_offset * outward;
      velocity_ -= std::max(velocity_.dot(outward), 0.0) * outward;
    }
    return offset_;
  }

  /// Back to rest at a zero offset, not engaged.
  void reset() noexcept {
    offset_.setZero();
    velocity_.setZero();
    effective_.setZero();
    engaged_ = false;
    work_ = 0.0;
  }

  /// The offset x [m] added to the target.
  const Eigen::Vector3d& offset() const noexcept { return offset_; }
  /// Its velocity v [m/s], added to the target's.
  const Eigen::Vector3d& velocity() const noexcept { return velocity_; }
  /// F_eff [N] of the last update: the force past the deadband, zero while not engaged.
  const Eigen::Vector3d& effective_force() const noexcept { return effective_; }
  bool engaged() const noexcept { return engaged_; }
  /// S_a = M_a |v|^2 / 2 + K_a |x|^2 / 2 [J].
  double stored_energy() const noexcept {
    return 0.5 * options_.mass * velocity_.squaredNorm() + 0.5 * options_.stiffness * offset_.squaredNorm();
  }
  /// W_a [J]: the work F_eff did on the admittance since construction or reset().
  double input_work() const noexcept { return work_; }
  const AdmittanceOptions& options() const noexcept { return options_; }

 private:
  AdmittanceOptions options_;
  Eigen::Vector3d offset_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d effective_ = Eigen::Vector3d::Zero();
  bool engaged_ = false;
  double work_ = 0.0;
};

}  // namespace agonist
