// agonist: composition of task controllers into joint torques: superposition
// (paper 000 eq. 8, paper 002 eq. 7) and nullspace projection (paper 002 eqs. 3, 5, 15, 16),
// with successive projection for hierarchies of more than two levels.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Jacobi>

#include "agonist/validation.hpp"

namespace agonist {

/// Superposition of one task: tau += J^T h (no inverse of any matrix). Call it once per task,
/// then add the joint-space torques: tau = sum_i J_i^T h_i + sum_j tau_joint_j.
template <typename Torque, typename Jacobian, typename Wrench>
inline void superimpose(Eigen::MatrixBase<Torque>& tau, const Eigen::MatrixBase<Jacobian>& jacobian,
                        const Eigen::MatrixBase<Wrench>& wrench) noexcept {
  tau.noalias() += jacobian.transpose() * wrench;
}

namespace detail {

/// The eigen-decomposition A = V diag(sigma) V^T of a small symmetric matrix by cyclic Jacobi
/// rotations, in place on preallocated storage: unlike Eigen's tridiagonalising solver it
/// allocates nothing at any size, so the projection's damped path stays real-time safe with
/// dynamic sizes too. Each sweep rotates away every off-diagonal entry once; it stops when the
/// off-diagonal part is below 1e-15 of A's Frobenius norm (quadratic convergence: a handful of
/// sweeps for the sizes of a task, at most 6 x 6 here).
template <int Size>
class SymmetricEigen {
 public:
  using Matrix = Eigen::Matrix<double, Size, Size>;
  using Vector = Eigen::Matrix<double, Size, 1>;
  static constexpr int kMaxSweeps = 50;

  explicit SymmetricEigen(Eigen::Index size)
      : work_(Matrix::Zero(size, size)), vectors_(Matrix::Identity(size, size)), values_(Vector::Zero(size)) {}

  /// Decomposes a symmetric A; false when A is not finite or the sweeps do not converge.
  bool compute(const Matrix& matrix) noexcept {
    if (!matrix.allFinite()) return false;
    work_ = matrix;
    vectors_.setIdentity();
    const double tolerance = 1e-15 * matrix.norm();
    const Eigen::Index n = work_.rows();
    bool converged = false;
    for (int sweep = 0; sweep < kMaxSweeps && !converged; ++sweep) {
      for (Eigen::Index p = 0; p < n; ++p)
        for (Eigen::Index q = p + 1; q < n; ++q) {
          Eigen::JacobiRotation<double> rotation;
          if (!rotation.makeJacobi(work_, p, q)) continue;
          work_.applyOnTheLeft(p, q, rotation.adjoint());
          work_.applyOnTheRight(p, q, rotation);
          vectors_.applyOnTheRight(p, q, rotation);
        }
      double off_diagonal = 0.0;
      for (Eigen::Index q = 1; q < n; ++q) off_diagonal += work_.col(q).head(q).squaredNorm();
      converged = std::sqrt(2.0 * off_diagonal) <= tolerance;
    }
    values_ = work_.diagonal();
    return converged;
  }

  /// sigma, in no particular order.
  const Vector& eigenvalues() const noexcept { return values_; }
  /// V, one eigenvector per column (the order of eigenvalues()).
  const Matrix& eigenvectors() const noexcept { return vectors_; }

 private:
  Matrix work_;
  Matrix vectors_;
  Vector values_;
};

/// A = L L^T of a small symmetric positive definite matrix, and the triangular solves that use
/// the factor, on preallocated storage. Eigen's LLT runs its blocked algorithm and matrix-valued
/// triangular solves even at fixed sizes, which for the 6 x 6 and 7 x 7 matrices of a
/// projection cost several times the arithmetic. Here the solves act from the right, one
/// column of the right-hand side at a time (contiguous, so vectorised), the loop bounds are
/// compile-time constants at fixed sizes, and nothing is allocated at any size. Only the lower
/// triangle of A is read, as with Eigen::LLT.
template <int Size>
class SmallCholesky {
 public:
  using Matrix = Eigen::Matrix<double, Size, Size>;
  using Vector = Eigen::Matrix<double, Size, 1>;

  explicit SmallCholesky(Eigen::Index size) : factor_(Matrix::Zero(size, size)), inverse_diagonal_(Vector::Zero(size)) {}

  /// Factors A (its lower triangle); false when a pivot is not finite and > 0 (A not
  /// numerically positive definite, or not finite).
  template <typename Derived>
  bool compute(const Eigen::MatrixBase<Derived>& matrix) noexcept {
    const Eigen::Index n = size();
    for (Eigen::Index j = 0; j < n; ++j) {
      double pivot = matrix(j, j);
      for (Eigen::Index k = 0; k < j; ++k) pivot -= factor_(j, k) * factor_(j, k);
      if (!(pivot > 0.0 && pivot <= std::numeric_limits<double>::max())) return false;
      factor_(j, j) = std::sqrt(pivot);
      inverse_diagonal_[j] = 1.0 / factor_(j, j);
      for (Eigen::Index i = j + 1; i < n; ++i) {
        double entry = matrix(i, j);
        for (Eigen::Index k = 0; k < j; ++k) entry -= factor_(i, k) * factor_(j, k);
        factor_(i, j) = entry * inverse_diagonal_[j];
      }
    }
    return true;
  }

  /// X <- X L^-T (the X with X L^T = the given X), for X with size() columns.
  template <typename Derived>
  void solve_right_transposed(Eigen::MatrixBase<Derived>& x) const noexcept {
    const Eigen::Index n = size();
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::Index k = 0; k < i; ++k) x.col(i) -= factor_(i, k) * x.col(k);
      x.col(i) *= inverse_diagonal_[i];
    }
  }

  /// X <- X L^-1 (the X with X L = the given X), for X with size() columns.
  template <typename Derived>
  void solve_right(Eigen::MatrixBase<Derived>& x) const noexcept {
    for (Eigen::Index i = size() - 1; i >= 0; --i) {
      for (Eigen::Index k = i + 1; k < size(); ++k) x.col(i) -= factor_(k, i) * x.col(k);
      x.col(i) *= inverse_diagonal_[i];
    }
  }

  /// A^-1 = L^-T L^-1 of the last successful compute().
  template <typename Derived>
  void inverse(Eigen::MatrixBase<Derived>& out) const noexcept {
    out.setIdentity();
    solve_right_transposed(out);
    solve_right(out);
  }

  /// L of the last successful compute() (lower triangle; the strict upper one is not written).
  const Matrix& factor() const noexcept { return factor_; }
  Eigen::Index size() const noexcept { return factor_.rows(); }

 private:
  Matrix factor_;
  Vector inverse_diagonal_;
};

}  // namespace detail

/// How the damped inverse of J W^-1 J^T treats near-singular postures.
struct ProjectionOptions {
  /// epsilon [-]: J W^-1 J^T counts as near-singular when its smallest eigenvalue is below
  /// epsilon times its largest (relative, so independent of the units of W). A 6-D task mixes
  /// metres and radians, and on a 7-DoF arm with W = M(q) conditionings of 1e3-1e5 are common
  /// far from any singularity, hence the small default.
  double singular_threshold = 1e-6;
  /// lambda^2_max [-]: the largest damping, relative to the largest eigenvalue. The damping is
  /// lambda^2 = (1 - (sigma_min / (epsilon sigma_max))^2) lambda^2_max sigma_max below the
  /// threshold and 0 above it, so the inverse (J W^-1 J^T + lambda^2 I)^-1 is exact away from
  /// singularities, continuous across the threshold, and bounded (never NaN) at them. With
  /// lambda^2_max = epsilon (the default) no damped eigenvalue falls below epsilon sigma_max.
  double max_damping = 1e-6;
  /// Invert J W^-1 J^T through its Cholesky factor, skipping the eigen-decomposition, whenever
  /// its 1-norm condition number (an upper bound of sigma_max / sigma_min) is below
  /// 1 / (2 epsilon), where the damping is 0 anyway (NullspaceProjector::conditioning_is_estimate()
  /// says which path ran). The projector is the same either way; false forces the
  /// eigen-decomposition on every update (for comparisons).
  bool fast_path = true;

  void validate(const std::string& owner) const {
    if (!std::isfinite(singular_threshold) || singular_threshold <= 0.0 || singular_threshold >= 1.0)
      detail::throw_config_error(owner, "singular_threshold (epsilon)", "in (0, 1)", singular_threshold);
    detail::require_positive(owner, "max_damping (lambda^2_max)", max_damping);
  }
};

/// The nullspace projector of a primary task with Jacobian J (rows x joints):
///   J# = W^-1 J^T (J W^-1 J^T)^-1,   N = I - J^T (J#)^T,   tau = tau_1 + N tau_2,
/// with a weighting W in {I, M(q), B_q, K_q} (paper 002 Table I), or W^-1 = 0, which gives
/// N = I (superposition). (J#)^T N = 0 and N N = N hold wherever no damping is needed.
///
/// The weighting is constant (set_weighting), per tick (update(J, W), e.g. the mass matrix), or
/// given as its inverse (update_with_inverse). A non-finite input or a per-tick W that is not
/// positive definite gives N = 0 (the secondary torque is dropped: a safe output) and latches
/// fault(). An update allocates nothing on either path below, at any size (the dynamic size
/// allocates at construction only).
///
/// Two ways to the inverse of A = J W^-1 J^T share everything else (ProjectionOptions):
/// - fast path: A = L L^T (detail::SmallCholesky), A^-1 from the factor, and the 1-norm condition number
///   kappa_1 = ||A||_1 ||A^-1||_1. A is symmetric, so sigma_max = rho(A) <= ||A||_1 and
///   1 / sigma_min = rho(A^-1) <= ||A^-1||_1: kappa_2 = sigma_max / sigma_min <= kappa_1 (and
///   kappa_1 <= rows kappa_2, the norms of a rows x rows matrix differing by at most sqrt(rows)).
///   While kappa_1 is below 1 / epsilon by a margin, kappa_2 < 1 / epsilon, the damping is 0 and
///   A^-1 is the exact inverse the eigen path would give.
/// - eigen path: A = V diag(sigma) V^T and (A + lambda^2 I)^-1 = V diag(1 / (sigma + lambda^2)) V^T
///   with the damping rule of ProjectionOptions, used when the Cholesky factor fails or kappa_1 is
///   near or above 1 / epsilon.
template <int Rows = Eigen::Dynamic, int Joints = Eigen::Dynamic>
class NullspaceProjector {
 public:
  using JacobianMatrix = Eigen::Matrix<double, Rows, Joints>;
  using JointMatrix = Eigen::Matrix<double, Joints, Joints>;
  using JointVector = Eigen::Matrix<double, Joints, 1>;
  using TaskMatrix = Eigen::Matrix<double, Rows, Rows>;
  using TaskVector = Eigen::Matrix<double, Rows, 1>;

  /// A projector for `rows` task rows and `joints` joints, with W = I until told otherwise.
  NullspaceProjector(Eigen::Index rows, Eigen::Index joints, const ProjectionOptions& options = {})
      : options_(options), eigen_solver_(rows), task_factor_(rows), weighting_factor_(joints) {
    const std::string owner = "NullspaceProjector";
    options_.validate(owner);
    if (rows <= 0 || (Rows != Eigen::Dynamic && rows != Rows)) detail::throw_size_error(owner, "rows", Rows, rows);
    if (joints <= 0 || (Joints != Eigen::Dynamic && joints != Joints))
      detail::throw_size_error(owner, "joints", Joints, joints);
    if (rows > joints)
      detail::throw_config_error(owner, "rows", "<= joints (" + std::to_string(joints) + ")", static_cast<double>(rows));
    inverse_weighting_ = JointMatrix::Identity(joints, joints);
    nullspace_ = JointMatrix::Identity(joints, joints);
    weighted_jacobian_ = JacobianMatrix::Zero(rows, joints);
    generalized_inverse_transpose_ = JacobianMatrix::Zero(rows, joints);
    task_matrix_ = TaskMatrix::Zero(rows, rows);
    task_inverse_ = TaskMatrix::Zero(rows, rows);
    eigenvectors_scaled_ = TaskMatrix::Zero(rows, rows);
    inverse_eigenvalues_ = TaskVector::Zero(rows);
  }

  /// W^-1 = 0: N = I, the composition is a superposition.
  void set_no_weighting() noexcept { superposition_ = true; }

  /// A constant weighting W (I, B_q, K_q...); throws ConfigError unless W is symmetric
  /// positive definite of size joints x joints.
  void set_weighting(const JointMatrix& weighting) {
    const std::string owner = "NullspaceProjector";
    if (weighting.rows() != joints() || weighting.cols() != joints())
      detail::throw_size_error(owner, "weighting (W) rows and columns", joints(), weighting.rows());
    detail::require_symmetric_positive(owner, "weighting (W)", weighting, detail::Definiteness::definite);
    if (!invert(weighting)) throw ConfigError(owner + ": weighting (W) could not be factorized");
    superposition_ = false;
  }

  /// The projector for J with the stored weighting.
  const JointMatrix& update(const Eigen::Ref<const JacobianMatrix>& jacobian) noexcept {
    if (superposition_) {
      nullspace_.setIdentity();
      return nullspace_;
    }
    return compute(jacobian);
  }

  /// The projector for J with a per-tick weighting W (e.g. the mass matrix M(q)), for this
  /// update only: the stored weighting is left as it was. W^-1 is never formed: with W = L L^T,
  /// J W^-1 J^T = (J L^-T)(J L^-T)^T and J W^-1 = (J L^-T) L^-1, two triangular solves.
  const JointMatrix& update(const Eigen::Ref<const JacobianMatrix>& jacobian,
                            const Eigen::Ref<const JointMatrix>& weighting) noexcept {
    if (!sizes_match(jacobian) || !jacobian.allFinite() || weighting.rows() != joints() ||
        weighting.cols() != joints() || !weighting.allFinite() || !weighting_factor_.compute(weighting))
      return fail();
    weighted_jacobian_ = jacobian;
    weighting_factor_.solve_right_transposed(weighted_jacobian_);
    task_matrix_.noalias() = weighted_jacobian_ * weighted_jacobian_.transpose();
    weighting_factor_.solve_right(weighted_jacobian_);
    return nullspace_of_task_matrix(jacobian);
  }

  /// The projector for J with a given inverse weighting W^-1 (shared by several projectors).
  const JointMatrix& update_with_inverse(const Eigen::Ref<const JacobianMatrix>& jacobian,
                                         const Eigen::Ref<const JointMatrix>& inverse_weighting) noexcept {
    if (inverse_weighting.rows() != joints() || inverse_weighting.cols() != joints() ||
        !inverse_weighting.allFinite())
      return fail();
    inverse_weighting_ = inverse_weighting;
    return compute(jacobian);
  }

  /// N = 0 and a latched fault, for a caller that found its own inputs invalid.
  void invalidate() noexcept { fail(); }

  /// out = tau_1 + N tau_2 with the N of the last update.
  void project(const Eigen::Ref<const JointVector>& primary, const Eigen::Ref<const JointVector>& secondary,
               Eigen::Ref<JointVector> out) const noexcept {
    out = primary;
    out.noalias() += nullspace_ * secondary;
  }

  const JointMatrix& nullspace() const noexcept { return nullspace_; }
  /// (J#)^T = (J W^-1 J^T)^-1 J W^-1 of the last update (rows x joints).
  const JacobianMatrix& generalized_inverse_transpose() const noexcept { return generalized_inverse_transpose_; }
  /// sigma_max / sigma_min of J W^-1 J^T at the last update (inf when singular or faulted); on
  /// the fast path the 1-norm condition number instead (see conditioning_is_estimate()).
  double conditioning() const noexcept { return conditioning_; }
  /// True when the last update took the fast path, so conditioning() is the 1-norm condition
  /// number ||A||_1 ||A^-1||_1 of A = J W^-1 J^T (1 / rcond): an upper bound of sigma_max / sigma_min
  /// and at most rows times it. False when conditioning() is sigma_max / sigma_min from the
  /// eigenvalues (the eigen path) or inf after a fault.
  bool conditioning_is_estimate() const noexcept { return conditioning_is_estimate_; }
  /// The damping lambda^2 used at the last update (0 away from singularities, always 0 on the fast path).
  double damping() const noexcept { return damping_; }
  bool fault() const noexcept { return fault_; }
  void clear_fault() noexcept { fault_ = false; }
  bool superposition() const noexcept { return superposition_; }
  Eigen::Index rows() const noexcept { return task_matrix_.rows(); }
  Eigen::Index joints() const noexcept { return nullspace_.rows(); }
  const ProjectionOptions& options() const noexcept { return options_; }

 private:
  template <typename Matrix>
  bool invert(const Matrix& weighting) noexcept {
    if (!weighting_factor_.compute(weighting)) return false;
    weighting_factor_.inverse(inverse_weighting_);
    return inverse_weighting_.allFinite();
  }

  bool sizes_match(const Eigen::Ref<const JacobianMatrix>& jacobian) const noexcept {
    return jacobian.rows() == rows() && jacobian.cols() == joints();
  }

  const JointMatrix& fail() noexcept {
    damping_ = 0.0;
    fault_ = true;
    nullspace_.setZero();
    conditioning_ = std::numeric_limits<double>::infinity();
    conditioning_is_estimate_ = false;
    return nullspace_;
  }

  /// J W^-1 and A = J W^-1 J^T from the stored W^-1, then the projector.
  const JointMatrix& compute(const Eigen::Ref<const JacobianMatrix>& jacobian) noexcept {
    if (!sizes_match(jacobian) || !jacobian.allFinite()) return fail();
    weighted_jacobian_.noalias() = jacobian * inverse_weighting_;
    task_matrix_.noalias() = weighted_jacobian_ * jacobian.transpose();
    return nullspace_of_task_matrix(jacobian);
  }

  /// From A = J W^-1 J^T and J W^-1: the (damped) inverse of A by either path, then
  /// (J#)^T = A^-1 J W^-1 and N = I - J^T (J#)^T.
  const JointMatrix& nullspace_of_task_matrix(const Eigen::Ref<const JacobianMatrix>& jacobian) noexcept {
    const bool inverted = (options_.fast_path && invert_well_conditioned_task_matrix()) ||
                          invert_task_matrix_by_eigenvalues();
    if (!inverted) return fail();
    generalized_inverse_transpose_.noalias() = task_inverse_ * weighted_jacobian_;
    nullspace_.setIdentity();
    nullspace_.noalias() -= jacobian.transpose() * generalized_inverse_transpose_;
    return nullspace_;
  }

  /// How far below 1 / epsilon the 1-norm condition number kappa_1 of A must stay for the fast
  /// path. kappa_2 <= kappa_1 holds exactly for the symmetric A (class comment), and kappa_1 is
  /// computed from A^-1 (formed anyway), not estimated, so kappa_1 < 1 / epsilon already implies
  /// zero damping. What remains is rounding: both paths see the same computed A, and kappa_1 and
  /// the eigenvalue ratio the eigen path would compare with epsilon are each accurate to about
  /// rows kappa u (u = 1.1e-16: about 1e-9 relative at kappa = 1e6), which a factor of 2 covers
  /// many times over. The price of the margin: kappa_1 in [1 / (2 epsilon), 1 / epsilon), where
  /// the damping is certainly 0, still takes the eigen path. By kappa_1 <= rows kappa_2 the fast
  /// path is certain for kappa_2 < 1 / (2 rows epsilon), 8e4 for a 6-D task at epsilon = 1e-6.
  /// Eigen's LLT::rcond() is not used: it estimates ||A^-1||_1 from below (so it would need a
  /// wider margin for its error), its triangular solves would add about the cost of forming A^-1
  /// again, and it allocates its work vectors on every call for dynamic sizes.
  static constexpr double fast_path_margin = 2.0;

  /// The fast path: A^-1 from A = L L^T when kappa_1 = ||A||_1 ||A^-1||_1 < 1 / (margin epsilon).
  /// False, leaving the decision to the eigen path, when the factor fails (A not numerically
  /// positive definite, e.g. J = 0 or rank-deficient) or A is too close to the threshold.
  bool invert_well_conditioned_task_matrix() noexcept {
    if (!task_factor_.compute(task_matrix_)) return false;
    task_factor_.inverse(task_inverse_);
    const double one_norm_conditioning = one_norm(task_matrix_) * one_norm(task_inverse_);
    const bool well_conditioned = fast_path_margin * options_.singular_threshold * one_norm_conditioning < 1.0;
    if (!well_conditioned) return false;  // a NaN kappa_1 too
    conditioning_ = one_norm_conditioning;
    conditioning_is_estimate_ = true;
    damping_ = 0.0;
    return true;
  }

  /// The eigen path: (A + lambda^2 I)^-1 from A = V diag(sigma) V^T with the damping rule of
  /// ProjectionOptions; A^-1 = 0 (N = I) when A = 0. False when the decomposition fails.
  bool invert_task_matrix_by_eigenvalues() noexcept {
    conditioning_is_estimate_ = false;
    if (!eigen_solver_.compute(task_matrix_)) return false;
    const TaskVector& eigenvalues = eigen_solver_.eigenvalues();
    const double largest = eigenvalues.maxCoeff();
    if (!(largest > 0.0)) {  // J = 0: nothing to protect
      task_inverse_.setZero();
      conditioning_ = std::numeric_limits<double>::infinity();
      damping_ = 0.0;
      return true;
    }
    const double smallest = std::max(eigenvalues.minCoeff(), 0.0);
    const double threshold = options_.singular_threshold * largest;
    const double ratio = smallest / threshold;
    damping_ = smallest < threshold ? (1.0 - ratio * ratio) * options_.max_damping * largest : 0.0;
    conditioning_ = smallest > 0.0 ? largest / smallest : std::numeric_limits<double>::infinity();
    for (Eigen::Index i = 0; i < eigenvalues.size(); ++i)
      inverse_eigenvalues_[i] = 1.0 / (std::max(eigenvalues[i], 0.0) + damping_);
    eigenvectors_scaled_.noalias() = eigen_solver_.eigenvectors() * inverse_eigenvalues_.asDiagonal();
    task_inverse_.noalias() = eigenvectors_scaled_ * eigen_solver_.eigenvectors().transpose();
    return true;
  }

  /// ||X||_1, the largest column sum of |X|.
  static double one_norm(const TaskMatrix& matrix) noexcept { return matrix.cwiseAbs().colwise().sum().maxCoeff(); }

  ProjectionOptions options_;
  bool superposition_ = false;
  bool fault_ = false;
  double conditioning_ = 1.0;
  double damping_ = 0.0;
  bool conditioning_is_estimate_ = false;
  JointMatrix inverse_weighting_;
  JointMatrix nullspace_;
  JacobianMatrix weighted_jacobian_;
  JacobianMatrix generalized_inverse_transpose_;
  TaskMatrix task_matrix_;
  TaskMatrix task_inverse_;
  TaskMatrix eigenvectors_scaled_;
  TaskVector inverse_eigenvalues_;
  detail::SymmetricEigen<Rows> eigen_solver_;
  detail::SmallCholesky<Rows> task_factor_;
  detail::SmallCholesky<Joints> weighting_factor_;
};

/// A hierarchy of L levels by successive projection: each level's torque is projected into the
/// nullspace of all higher levels together,
///   tau = tau_1 + N_{1} tau_2 + N_{1,2} tau_3 + ...,
/// where N_{1..k} is the projector of the stacked Jacobian [J_1; ...; J_k]. The last level needs
/// no Jacobian (it may be a joint-space task). Dynamic sizes; allocates at construction only,
/// each level choosing its path (`Level`, a NullspaceProjector of dynamic size). Use it as
/// SuccessiveProjector; it is a template so that its code compiles only where it is used.
template <typename Level = NullspaceProjector<>>
class BasicSuccessiveProjector {
 public:
  /// `level_rows[k]`: the task rows of level k (k = 0 .. L-2); the last level has none.
  BasicSuccessiveProjector(const std::vector<Eigen::Index>& level_rows, Eigen::Index joints,
                           const ProjectionOptions& options = {}) {
    if (level_rows.empty()) detail::throw_size_error("SuccessiveProjector", "level_rows", 1, 0);
    Eigen::Index stacked = 0;
    for (Eigen::Index rows : level_rows) {
      stacked += rows;
      projectors_.emplace_back(stacked, joints, options);
    }
    inverse_weighting_ = Eigen::MatrixXd::Identity(joints, joints);
    weighting_factor_ = detail::SmallCholesky<Eigen::Dynamic>(joints);
    total_ = Eigen::VectorXd::Zero(joints);
  }

  /// W^-1 = 0: every level is simply added.
  void set_no_weighting() noexcept {
    for (auto& projector : projectors_) projector.set_no_weighting();
  }

  /// A constant weighting for every level; throws ConfigError unless symmetric positive definite.
  void set_weighting(const Eigen::MatrixXd& weighting) {
    for (auto& projector : projectors_) projector.set_weighting(weighting);
  }

  /// Projectors of every stacked prefix of J = [J_1; ...; J_{L-1}] with the stored weighting.
  void update(const Eigen::Ref<const Eigen::MatrixXd>& stacked_jacobian) noexcept {
    if (stacked_jacobian.rows() != stacked_rows()) return fail_all();
    for (auto& projector : projectors_) projector.update(stacked_jacobian.topRows(projector.rows()));
  }

  /// The same with a per-tick weighting W, factorized once for all levels.
  void update(const Eigen::Ref<const Eigen::MatrixXd>& stacked_jacobian,
              const Eigen::Ref<const Eigen::MatrixXd>& weighting) noexcept {
    if (stacked_jacobian.rows() != stacked_rows() || weighting.rows() != joints() || weighting.cols() != joints() ||
        !weighting.allFinite())
      return fail_all();
    if (!weighting_factor_.compute(weighting)) return fail_all();
    weighting_factor_.inverse(inverse_weighting_);
    for (auto& projector : projectors_)
      projector.update_with_inverse(stacked_jacobian.topRows(projector.rows()), inverse_weighting_);
  }

  /// tau = tau_1 + sum_k N_{1..k} tau_{k+1}; `level_torques` is joints x L, one column a level.
  const Eigen::VectorXd& torque(const Eigen::Ref<const Eigen::MatrixXd>& level_torques) noexcept {
    if (level_torques.rows() != joints() || level_torques.cols() != levels()) {
      total_.setZero();
      size_fault_ = true;
      return total_;
    }
    total_ = level_torques.col(0);
    for (std::size_t k = 0; k < projectors_.size(); ++k)
      total_.noalias() += projectors_[k].nullspace() * level_torques.col(static_cast<Eigen::Index>(k) + 1);
    return total_;
  }

  /// The projector into the nullspace of levels 1..k+1 (k = 0 .. L-2).
  const Level& projector(std::size_t k) const noexcept { return projectors_[k]; }
  Eigen::Index levels() const noexcept { return static_cast<Eigen::Index>(projectors_.size()) + 1; }
  Eigen::Index stacked_rows() const noexcept { return projectors_.back().rows(); }
  Eigen::Index joints() const noexcept { return projectors_.back().joints(); }
  bool fault() const noexcept {
    return size_fault_ || std::any_of(projectors_.begin(), projectors_.end(), [](const auto& p) { return p.fault(); });
  }
  void clear_fault() noexcept {
    size_fault_ = false;
    for (auto& projector : projectors_) projector.clear_fault();
  }

 private:
  void fail_all() noexcept {
    for (auto& projector : projectors_) projector.invalidate();
  }

  std::vector<Level> projectors_;
  Eigen::MatrixXd inverse_weighting_;
  detail::SmallCholesky<Eigen::Dynamic> weighting_factor_{0};
  Eigen::VectorXd total_;
  bool size_fault_ = false;
};

using SuccessiveProjector = BasicSuccessiveProjector<>;

}  // namespace agonist
