// agonist model layer: the external force on the arm estimated from the joint torques and the
// model (a generalized-momentum observer), as a torque-controlled arm's own estimate is made
// (docs/theory.md, "Hand guiding"). Hand guiding reads it where the interface gives none.
#pragma once

#include <cmath>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "agonist/arm/robot_model.hpp"
#include "agonist/validation.hpp"

namespace agonist {

/// The settings of a ForceObserver. Units: SI.
struct ForceObserverOptions {
  double gain = 40.0;        ///< K_O [1/s]: the estimate follows a step of the external torque in 1 / K_O
  /// [s] at the start: after the estimate has settled (kSettleTimeConstants / K_O) it is averaged
  /// over the rest of this time and then subtracted as its bias; 0: no bias
  double bias_time = 0.3;
  double damping = 0.01;     ///< lambda of the damped least squares that maps the joint torque to a wrench
  double period = 1e-3;      ///< T [s], the control period
  /// The interface adds its own g(q) to every command (libfranka, FRI): the motors then applied
  /// the command plus g(q), which the observer takes from the model.
  bool interface_compensates_gravity = true;
};

/// The external joint torque tau_ext and the wrench F_ext at a point fixed on a frame, from the
/// generalized momentum p = M(q) dq (De Luca's observer, sampled): with the torque tau the motors
/// applied over the last period,
///   dp/dt = tau + tau_ext + C(q, dq)^T dq - g(q) = tau + tau_ext - (C dq + g) + dM/dt dq,
///   r_k = K_O (p_k - p_0 - sum_i [T (tau_i - n_i + r_i-1) + (M_i - M_i-1) dq_i]),
/// so r follows tau_ext through the first-order lag K_O / (s + K_O), without joint accelerations.
/// r starts at zero and rises to a constant tau_ext as 1 - (1 - K_O T)^k, so the bias (the model's
/// and the sensors' offsets at rest: the arm must be left alone then) is the mean of r over the
/// first bias_time after the first kSettleTimeConstants / K_O (where that rise is within 0.25 % of
/// its end; a mean over the rise itself would keep a part 1 / (K_O bias_time) of the bias), and is
/// subtracted from then on; until then the estimate is zero. The wrench is the damped least-squares solution of J^T F = tau_ext:
///   F = (J J^T + lambda^2 I)^-1 J tau_ext,  J the 6 x nv Jacobian of the point [linear; angular].
/// Its noise is that of the measured dq through K_O M (docs/theory.md). Every per-tick call is
/// noexcept and allocation-free.
class ForceObserver {
 public:
  using Vector6d = Eigen::Matrix<double, 6, 1>;
  /// The time constants 1 / K_O the estimate settles for before its bias is averaged.
  static constexpr double kSettleTimeConstants = 6.0;

  /// `frame` an index from RobotModel::frame_id, `offset` [m] in the frame's axes.
  ForceObserver(const RobotModel& model, Eigen::Index frame, const Eigen::Vector3d& offset,
                const ForceObserverOptions& options = {})
      : options_(options), frame_(frame), offset_(offset), jacobian_(RobotModel::Matrix6X::Zero(6, model.nv())) {
    const char* owner = "ForceObserver";
    detail::require_positive(owner, "gain (K_O) [1/s]", options.gain);
    detail::require_non_negative(owner, "bias_time [s]", options.bias_time);
    detail::require_non_negative(owner, "damping (lambda)", options.damping);
    detail::require_positive(owner, "period (T) [s]", options.period);
    detail::require_finite_entries(owner, "offset [m]", offset);
    const double settle = kSettleTimeConstants / options.gain;
    if (options.bias_time > 0.0 && !(options.bias_time > settle + options.period))
      detail::throw_config_error(owner, "bias_time [s]",
                                 "0, or more than the estimate's settling 6 / gain (K_O) + period (T) = " +
                                     detail::format_value(settle + options.period) + " s",
                                 options.bias_time);
    bias_ticks_ = static_cast<long>(std::ceil(options.bias_time / options.period));
    settle_ticks_ = options.bias_time > 0.0 ? static_cast<long>(std::ceil(settle / options.period)) : 0;
    const Eigen::Index n = model.nv();
    momentum_start_ = integral_ = residual_ = bias_ = torque_ = Eigen::VectorXd::Zero(n);
    mass_before_ = Eigen::MatrixXd::Zero(n, n);
  }

  /// One tick, after `model.update(q, dq)`: `applied` [N m] is the torque the motors applied over
  /// the last period (the last command, plus g(q) where the interface adds it and the command
  /// does not hold it). Returns the wrench estimate [N; N m] (world-aligned).
  const Vector6d& update(const RobotModel& model, const Eigen::VectorXd& applied) noexcept {
    const Eigen::MatrixXd& mass = model.mass_matrix();
    const Eigen::VectorXd& dq = model.dq();
    if (ticks_ == 0) {
      momentum_start_.noalias() = mass * dq;
      integral_.setZero();
      residual_.setZero();
    } else {
      integral_ += options_.period * (applied - model.nonlinear_effects() + residual_);
      integral_.noalias() += mass * dq;
      integral_.noalias() -= mass_before_ * dq;
      residual_ = -momentum_start_ - integral_;
      residual_.noalias() += mass * dq;
      residual_ *= options_.gain;
    }
    mass_before_ = mass;
    ++ticks_;
    if (ticks_ <= bias_ticks_) {
      if (ticks_ > settle_ticks_) bias_ += residual_ / static_cast<double>(bias_ticks_ - settle_ticks_);
      torque_.setZero();
      wrench_.setZero();
      return wrench_;
    }
    torque_ = residual_ - bias_;
    model.frame_jacobian(frame_, offset_, jacobian_);
    Eigen::Matrix<double, 6, 6> normal;
    normal.noalias() = jacobian_ * jacobian_.transpose();
    normal.diagonal().array() += options_.damping * options_.damping;
    Vector6d projected;
    projected.noalias() = jacobian_ * torque_;
    wrench_ = normal.ldlt().solve(projected);
    return wrench_;
  }

  /// Starts again: a new momentum reference and a new bias (the arm must be left alone).
  void reset() noexcept {
    ticks_ = 0;
    bias_.setZero();
    torque_.setZero();
    wrench_.setZero();
  }

  /// True once the bias is known (after bias_time): before, the estimate is zero.
  bool ready() const noexcept { return ticks_ > bias_ticks_; }
  /// tau_ext [N m], bias removed.
  const Eigen::VectorXd& external_torque() const noexcept { return torque_; }
  /// F_ext [N; N m] at the point, world-aligned.
  const Vector6d& wrench() const noexcept { return wrench_; }
  const Eigen::VectorXd& bias() const noexcept { return bias_; }
  const ForceObserverOptions& options() const noexcept { return options_; }
  Eigen::Index frame() const noexcept { return frame_; }
  const Eigen::Vector3d& offset() const noexcept { return offset_; }

 private:
  ForceObserverOptions options_;
  Eigen::Index frame_;
  Eigen::Vector3d offset_;
  RobotModel::Matrix6X jacobian_;
  long bias_ticks_ = 0;
  long settle_ticks_ = 0;
  long ticks_ = 0;
  Eigen::VectorXd momentum_start_, integral_, residual_, bias_, torque_;
  Eigen::MatrixXd mass_before_;
  Vector6d wrench_ = Vector6d::Zero();
};

}  // namespace agonist
