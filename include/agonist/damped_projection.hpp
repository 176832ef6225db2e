// agonist: the damped pseudo-inverse nullspace projector of Franka's Cartesian impedance example
// controller (franka_ros, cartesian_impedance_example_controller), a baseline beside the
// projections of projection.hpp.
#pragma once

#include <cmath>
#include <string>

#include <Eigen/Core>

#include "agonist/projection.hpp"
#include "agonist/validation.hpp"

namespace agonist {

/// The projector N = I - J^T (J^T)^# of a task with Jacobian J (rows x joints), with the damped
/// pseudo-inverse J^# = J^T (J J^T + lambda^2 I)^-1 (Franka's example: lambda = 0.2), so
///   N = I - J^T (J J^T + lambda^2 I)^-1 J,   tau = tau_task + N tau_posture.
/// With J = U S V^T, N = V diag(lambda^2 / (s_i^2 + lambda^2)) V^T (1 on the kernel of J): N is
/// symmetric with eigenvalues in (0, 1], so |N tau| <= |tau| at every posture, singular ones
/// included (J J^T + lambda^2 I is positive definite for any J when lambda > 0, and never
/// inverted unregularised). The price of the damping: N is not idempotent and the nullspace
/// torque reaches the task, ||J N||_2 = max_i s_i lambda^2 / (s_i^2 + lambda^2) <= lambda / 2
/// (at s_i = lambda); as lambda -> 0 with J of full rank, N -> I - J^+ J and J N -> 0. The
/// projector is not dynamically consistent (J M^-1 N != 0 even then). A non-finite J gives N = 0
/// (the posture torque is dropped) and latches fault(). An update allocates nothing.
template <int Rows = Eigen::Dynamic, int Joints = Eigen::Dynamic>
class DampedNullspaceProjector {
 public:
  using Jacobian = Eigen::Matrix<double, Rows, Joints>;
  using Square = Eigen::Matrix<double, Rows, Rows>;
  using Nullspace = Eigen::Matrix<double, Joints, Joints>;
  using Transposed = Eigen::Matrix<double, Joints, Rows>;

  /// `damping` lambda [m or rad per rad of the task's units, as J]: > 0 and finite.
  DampedNullspaceProjector(Eigen::Index rows, Eigen::Index joints, double damping = 0.2)
      : damping_(damping),
        square_(Square::Zero(rows, rows)),
        transposed_(Transposed::Zero(joints, rows)),
        nullspace_(Nullspace::Identity(joints, joints)),
        cholesky_(rows) {
    detail::require_positive("DampedNullspaceProjector", "rows", static_cast<double>(rows));
    detail::require_positive("DampedNullspaceProjector", "joints", static_cast<double>(joints));
    detail::require_positive("DampedNullspaceProjector", "damping (lambda)", damping);
  }

  /// N for this tick's J (rows x joints; a wrong size counts as a bad input).
  template <typename Derived>
  const Nullspace& update(const Eigen::MatrixBase<Derived>& jacobian) noexcept {
    if (jacobian.rows() != rows() || jacobian.cols() != joints() || !jacobian.allFinite()) return drop();
    square_.noalias() = jacobian * jacobian.transpose();
    square_.diagonal().array() += damping_ * damping_;
    if (!cholesky_.compute(square_)) return drop();
    // J^T (J J^T + lambda^2 I)^-1 J = G G^T with G = J^T L^-T, L L^T = J J^T + lambda^2 I.
    transposed_ = jacobian.transpose();
    cholesky_.solve_right_transposed(transposed_);
    nullspace_.setIdentity();
    nullspace_.noalias() -= transposed_ * transposed_.transpose();
    return nullspace_;
  }

  /// N of the last update.
  const Nullspace& nullspace() const noexcept { return nullspace_; }
  double damping() const noexcept { return damping_; }
  bool fault() const noexcept { return fault_; }
  void clear_fault() noexcept { fault_ = false; }
  Eigen::Index rows() const noexcept { return square_.rows(); }
  Eigen::Index joints() const noexcept { return nullspace_.rows(); }

 private:
  const Nullspace& drop() noexcept {
    nullspace_.setZero();
    fault_ = true;
    return nullspace_;
  }

  double damping_;
  Square square_;
  Transposed transposed_;
  Nullspace nullspace_;
  detail::SmallCholesky<Rows> cholesky_;
  bool fault_ = false;
};

}  // namespace agonist
