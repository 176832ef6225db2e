// agonist: the linear spring-damper impedance (paper 002 eqs. 9-10 in task space, eq. 14 in
// joint space), the baseline law against which the fractal impedance is compared.
#pragma once

#include <string>

#include <Eigen/Core>

#include "agonist/validation.hpp"

namespace agonist {

/// h = K e - B v: a spring K [N/m, N m/rad] on the error e = x_d - x and a damper B [N s/m,
/// N m s/rad] on the measured velocity v (absolute, as in paper 002: B_x dx, B_th w, B_q dq).
/// In joint space this is paper 002 eq. 14, tau_q = K_q (q_0 - q) - B_q dq.
/// K and B must be symmetric positive semidefinite; both are checked at construction.
template <int N = Eigen::Dynamic>
class LinearImpedance {
  static_assert(N == Eigen::Dynamic || N > 0, "LinearImpedance: N must be positive or Dynamic");

 public:
  using Vector = Eigen::Matrix<double, N, 1>;
  using Matrix = Eigen::Matrix<double, N, N>;

  LinearImpedance(const Matrix& stiffness, const Matrix& damping)
      : stiffness_(stiffness), damping_(damping) {
    check_matrix("stiffness (K)", stiffness_);
    detail::require_size("LinearImpedance", "damping (B) rows", stiffness_.rows(), damping_.rows());
    check_matrix("damping (B)", damping_);
    force_ = Vector::Zero(stiffness_.rows());
  }

  /// K = diag(k), B = diag(b).
  static LinearImpedance diagonal(const Vector& stiffness, const Vector& damping) {
    detail::require_size("LinearImpedance", "damping (B)", stiffness.size(), damping.size());
    return LinearImpedance(stiffness.asDiagonal(), damping.asDiagonal());
  }

  /// One tick: returns h = K e - B v. A non-finite or wrongly sized input returns zero and
  /// latches `fault()`.
  const Vector& update(const Eigen::Ref<const Vector>& error,
                       const Eigen::Ref<const Vector>& velocity) noexcept {
    const Eigen::Index n = force_.size();
    if (error.size() != n || velocity.size() != n || !error.allFinite() || !velocity.allFinite()) {
      fault_ = true;
      force_.setZero();
      return force_;
    }
    force_.noalias() = stiffness_ * error;
    energy_ = 0.5 * error.dot(force_);
    force_.noalias() -= damping_ * velocity;
    return force_;
  }

  /// Replaces K and B between ticks (online retuning), checked as at construction (a wrong size or
  /// a matrix that is not symmetric positive semidefinite throws ConfigError and changes nothing).
  void retune(const Matrix& stiffness, const Matrix& damping) {
    detail::require_size("LinearImpedance.retune", "stiffness (K) rows", stiffness_.rows(), stiffness.rows());
    detail::require_size("LinearImpedance.retune", "damping (B) rows", stiffness_.rows(), damping.rows());
    check_matrix("stiffness (K)", stiffness);
    check_matrix("damping (B)", damping);
    stiffness_ = stiffness;
    damping_ = damping;
  }

  /// The spring's potential e^T K e / 2 [J] at the last update.
  double stored_energy() const noexcept { return energy_; }

  void reset() noexcept {
    force_.setZero();
    energy_ = 0.0;
    fault_ = false;
  }

  void clear_fault() noexcept { fault_ = false; }
  bool fault() const noexcept { return fault_; }
  std::size_t size() const noexcept { return static_cast<std::size_t>(force_.size()); }
  const Matrix& stiffness() const noexcept { return stiffness_; }
  const Matrix& damping() const noexcept { return damping_; }
  const Vector& force() const noexcept { return force_; }

 private:
  static void check_matrix(const std::string& field, const Matrix& matrix) {
    detail::require_symmetric_positive("LinearImpedance", field, matrix, detail::Definiteness::semidefinite);
  }

  Matrix stiffness_;
  Matrix damping_;
  Vector force_;
  double energy_ = 0.0;
  bool fault_ = false;
};

}  // namespace agonist
