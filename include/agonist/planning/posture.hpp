// agonist model layer: the inner loop of the postural optimisation (paper 000 sec. 2.6) and the
// task references by forward kinematics of q_ref, on a RobotModel. The Python PosturalOptimizer
// (src/agonist/planning/posture.py) owns the method's description, its settings' checks, the
// restarts and the joint velocities; this header runs its damped Gauss-Newton iterations.
// Units: SI, angles in rad.
#pragma once

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "agonist/validation.hpp"
#include "agonist/arm/robot_model.hpp"
#include "agonist/pose.hpp"

namespace agonist {

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Jlog(r), the inverse of the right Jacobian of SO(3) at the rotation vector r = log(R):
/// log(R exp([d]x)) = r + Jlog(r) d + O(|d|^2), and Jlog(0) = I. With theta = |r|,
/// Jlog = I + [r]x / 2 + beta(theta) [r]x^2, beta = 1 / theta^2 - cot(theta / 2) / (2 theta)
/// (its Taylor series 1/12 + theta^2/720 + theta^4/30240 below 0.01 rad). Valid for theta < pi.
inline Matrix3d rotation_log_jacobian(const Vector3d& log) noexcept {
  const double theta_squared = log.squaredNorm();
  const double theta = std::sqrt(theta_squared);
  const double beta = theta < 1e-2
                          ? 1.0 / 12.0 + theta_squared / 720.0 + theta_squared * theta_squared / 30240.0
                          : 1.0 / theta_squared - 0.5 / (theta * std::tan(0.5 * theta));
  Matrix3d cross;
  cross << 0.0, -log.z(), log.y(), log.z(), 0.0, -log.x(), -log.y(), log.x(), 0.0;
  Matrix3d jacobian = Matrix3d::Identity() + 0.5 * cross;
  jacobian.noalias() += beta * (cross * cross);
  return jacobian;
}

/// The constants of the damped Gauss-Newton iteration (the PosturalOptimizer's arguments of the
/// same names; the Python class checks them, PostureSolver only checks the sizes).
struct PostureSettings {
  /// The end-effector frame (an index from RobotModel::frame_id) and the point on it [m], in
  /// the frame's axes.
  Eigen::Index frame = 0;
  Vector3d offset = Vector3d::Zero();
  /// Control the orientation too (6 rows) or only the position (3 rows).
  bool orientation = true;
  double pose_weight = 1e3;      ///< w_pose [1/m^2, 1/rad^2]
  double limit_weight = 2e3;     ///< w_lim [1/rad^2]
  Eigen::VectorXd posture_weights;  ///< W [1/rad^2], nv entries
  double regularisation = 1e-3;  ///< lambda [1/rad^2]
  double max_step = 0.1;         ///< the largest joint change per iteration [rad]
  double limit_band = 0.05;      ///< the band inside the hard bounds where the limit cost acts [rad]
  /// The hard bounds [rad] (the joint limits less the margin), nv entries each.
  Eigen::VectorXd lower;
  Eigen::VectorXd upper;
  double position_precision = 1e-5;     ///< [m]: iterating stops below this ...
  double orientation_precision = 1e-5;  ///< [rad] ... and this
  double position_tolerance = 1e-3;     ///< [m]: a residual above is not accepted
  double orientation_tolerance = 0.017453292519943295;  ///< [rad] (1 deg)
};

/// The pose residual at a configuration q: e = [p_d - p(q); log(R_d R(q)^T)] (3 or 6 rows) and
/// A = -de/dq = [J_v; Jlog(R_d R^T) J_w] (rows x nv), with the norms of e's parts.
struct PoseResidual {
  Eigen::VectorXd error;
  Eigen::MatrixXd jacobian;
  double position_error = 0.0;     ///< |p_d - p| [m]
  double orientation_error = 0.0;  ///< |log(R_d R^T)| [rad], 0 without orientation
};

/// Damped Gauss-Newton iterations on c(q) = w_lim |r_lim(q)|^2 + w_pose |e(q)|^2 + |q - q_prev|_W^2
/// with a nullspace pull to a nominal posture (src/agonist/planning/posture.py describes the
/// method). Works on its own copy of the model. Not thread-safe: one solver per thread.
class PostureSolver {
 public:
  /// Throws ConfigError when a vector of `settings` does not have nv entries or the frame is
  /// not one of the model's.
  PostureSolver(const RobotModel& model, PostureSettings settings)
      : model_(model), settings_(std::move(settings)) {
    const Eigen::Index nv = model_.nv();
    for (const auto& [name, vector] : {std::pair{"posture_weights", &settings_.posture_weights},
                                       std::pair{"lower", &settings_.lower}, std::pair{"upper", &settings_.upper}})
      detail::require_size("PostureSolver", name, nv, vector->size());
    const auto frames = static_cast<Eigen::Index>(model_.frame_names().size());
    if (settings_.frame < 0 || settings_.frame >= frames)
      detail::throw_config_error("PostureSolver", "frame", "in [0, " + std::to_string(frames) + ")",
                                 static_cast<double>(settings_.frame));
    const Eigen::Index task_rows = rows();
    zero_velocity_ = Eigen::VectorXd::Zero(nv);
    frame_jacobian_ = RobotModel::Matrix6X::Zero(6, nv);
    residual_.error = Eigen::VectorXd::Zero(task_rows);
    residual_.jacobian = Eigen::MatrixXd::Zero(task_rows, nv);
    hessian_ = gram_ = Eigen::MatrixXd::Zero(nv, nv);
    gradient_ = step_ = limit_residual_ = active_ = to_nominal_ = next_ = Eigen::VectorXd::Zero(nv);
    cholesky_ = Eigen::LLT<Eigen::MatrixXd>(nv);
    eigen_ = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(nv);
  }

  Eigen::Index nv() const noexcept { return model_.nv(); }
  /// The rows of e and A: 6 with orientation, 3 without.
  Eigen::Index rows() const noexcept { return settings_.orientation ? 6 : 3; }
  const PostureSettings& settings() const noexcept { return settings_; }
  /// The residual of the last evaluate() (of the last iterate after converge() or track()).
  const PoseResidual& residual() const noexcept { return residual_; }

  /// Updates the model at q [rad] and computes the residual at the target position [m] and
  /// rotation. q must be finite with nv entries (the model ignores any other q and keeps its
  /// last configuration).
  const PoseResidual& evaluate(const Eigen::Ref<const Eigen::VectorXd>& q, const Vector3d& position,
                               const Matrix3d& rotation) noexcept {
    model_.update(q, zero_velocity_);
    model_.frame_jacobian(settings_.frame, settings_.offset, frame_jacobian_);
    const Vector3d position_error = position - model_.frame_position(settings_.frame, settings_.offset);
    residual_.error.head<3>() = position_error;
    residual_.jacobian.topRows<3>() = frame_jacobian_.topRows<3>();
    residual_.position_error = position_error.norm();
    residual_.orientation_error = 0.0;
    if (settings_.orientation) {
      const Vector3d log = rotation_log(rotation * model_.frame_rotation(settings_.frame).transpose());
      residual_.error.tail<3>() = log;
      residual_.jacobian.bottomRows<3>().noalias() = rotation_log_jacobian(log) * frame_jacobian_.bottomRows<3>();
      residual_.orientation_error = log.norm();
    }
    return residual_;
  }

  /// One damped Gauss-Newton step from q [rad] with the residual at q, plus the fraction `pull`
  /// of the nullspace distance to `nominal` [rad], scaled to at most max_step per joint and
  /// clamped to the hard bounds:
  /// (w_pose A^T A + w_lim D + W + lambda I) dq = w_pose A^T e - w_lim D r_lim,
  /// dq += pull N (q_nom - q), N = I - C^+ C, C = [A; the rows of the joints in their limit band]
  /// (C^+ drops singular values below 1e-6 of the largest, as numpy.linalg.pinv(rcond=1e-6)).
  void step(const Eigen::Ref<const Eigen::VectorXd>& q, const PoseResidual& residual,
            const Eigen::Ref<const Eigen::VectorXd>& nominal, double pull, Eigen::Ref<Eigen::VectorXd> q_next) noexcept {
    update_limit_residual(q);
    const Eigen::MatrixXd& A = residual.jacobian;
    hessian_.noalias() = settings_.pose_weight * A.transpose() * A;
    hessian_.diagonal().array() +=
        settings_.limit_weight * active_.array() + settings_.posture_weights.array() + settings_.regularisation;
    gradient_.noalias() = settings_.pose_weight * A.transpose() * residual.error;
    gradient_.array() -= settings_.limit_weight * active_.array() * limit_residual_.array();
    cholesky_.compute(hessian_);
    step_ = cholesky_.solve(gradient_);
    if (pull > 0.0) add_nullspace_pull(q, A, nominal, pull);
    const double largest = step_.cwiseAbs().maxCoeff();
    if (largest > settings_.max_step) step_ *= settings_.max_step / largest;
    q_next = (q + step_).cwiseMax(settings_.lower).cwiseMin(settings_.upper);
  }

  /// Iterates from q [rad] (overwritten with the last iterate) towards the target until the
  /// residual is within the precisions or `budget` iterations are spent; the first
  /// `pulled_iterations` iterations pull by `pull`, and while they last iterating goes on until
  /// the pull has settled (a step below 1e-7 rad). Returns the iterations made.
  Eigen::Index converge(Eigen::Ref<Eigen::VectorXd> q, const Vector3d& position, const Matrix3d& rotation,
                        const Eigen::Ref<const Eigen::VectorXd>& nominal, Eigen::Index budget, double pull,
                        Eigen::Index pulled_iterations) noexcept {
    evaluate(q, position, rotation);
    Eigen::Index iteration = 0;
    for (; iteration < budget; ++iteration) {
      const bool pulling = pull > 0.0 && iteration < pulled_iterations;
      if (converged() && !pulling) break;
      step(q, residual_, nominal, pulling ? pull : 0.0, next_);
      const bool settled = (next_ - q).cwiseAbs().maxCoeff() < 1e-7;
      q = next_;
      evaluate(q, position, rotation);
      if (settled && converged()) {
        ++iteration;
        break;
      }
    }
    return iteration;
  }

  /// q_ref along targets (one row of `positions` [m] per sample, the one `rotation`), each
  /// sample warm-started at the previous one's solution, from q [rad] (the solution before the
  /// first row; overwritten with the last one): converge(budget, pulls[k], 1 pulled iteration).
  /// Writes each sample's q to a row of `joint_positions` (samples x nv) and its A, row-major,
  /// to a row of `jacobians` (samples x rows * nv). Stops after the first sample whose residual
  /// is not accepted (residual() is then that sample's); returns the samples done. Throws
  /// ConfigError on sizes that do not match.
  Eigen::Index track(Eigen::Ref<Eigen::VectorXd> q, const Eigen::Ref<const RowMajorMatrix>& positions,
                     const Matrix3d& rotation, const Eigen::Ref<const Eigen::VectorXd>& nominal,
                     const Eigen::Ref<const Eigen::VectorXd>& pulls, Eigen::Index budget,
                     Eigen::Ref<RowMajorMatrix> joint_positions, Eigen::Ref<RowMajorMatrix> jacobians) {
    const Eigen::Index samples = positions.rows();
    require(positions.cols() == 3 && pulls.size() == samples && q.size() == nv() && nominal.size() == nv() &&
                joint_positions.rows() == samples && joint_positions.cols() == nv() &&
                jacobians.rows() == samples && jacobians.cols() == rows() * nv(),
            "PostureSolver.track: positions must be samples x 3, pulls one per sample, q and nominal nv, "
            "joint_positions samples x nv and jacobians samples x rows * nv");
    for (Eigen::Index k = 0; k < samples; ++k) {
      converge(q, positions.row(k).transpose(), rotation, nominal, budget, pulls[k], 1);
      joint_positions.row(k) = q.transpose();
      Eigen::Map<RowMajorMatrix>(jacobians.row(k).data(), rows(), nv()) = residual_.jacobian;
      if (!accepted()) return k + 1;
    }
    return samples;
  }

  /// The residual of the last evaluation is within the precisions (iterating may stop).
  bool converged() const noexcept {
    return residual_.position_error <= settings_.position_precision &&
           residual_.orientation_error <= settings_.orientation_precision;
  }

  /// The residual of the last evaluation is within the tolerances (the target is reached).
  bool accepted() const noexcept {
    return residual_.position_error <= settings_.position_tolerance &&
           residual_.orientation_error <= settings_.orientation_tolerance;
  }

 private:
  static void require(bool condition, const char* message) {
    if (!condition) throw ConfigError(message);
  }

  /// r_lim [rad]: how far each joint is inside the band of width limit_band next to its hard
  /// bound (positive at the upper bound, negative at the lower, 0 outside the band), and D's
  /// diagonal `active_` (1 where r_lim != 0).
  void update_limit_residual(const Eigen::Ref<const Eigen::VectorXd>& q) noexcept {
    for (Eigen::Index i = 0; i < nv(); ++i) {
      const double above = q[i] - (settings_.upper[i] - settings_.limit_band);
      const double below = (settings_.lower[i] + settings_.limit_band) - q[i];
      limit_residual_[i] = (above > 0.0 ? above : 0.0) - (below > 0.0 ? below : 0.0);
      active_[i] = limit_residual_[i] != 0.0 ? 1.0 : 0.0;
    }
  }

  /// step += pull N (q_nom - q). N projects onto the eigenvectors of C^T C = A^T A + D whose
  /// eigenvalues are at most (1e-6)^2 of the largest: the right singular vectors of C whose
  /// singular values pinv(C, rcond=1e-6) drops, so N = I - pinv(C) C.
  void add_nullspace_pull(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::MatrixXd& A,
                          const Eigen::Ref<const Eigen::VectorXd>& nominal, double pull) noexcept {
    constexpr double rcond = 1e-6;
    gram_.noalias() = A.transpose() * A;
    gram_.diagonal() += active_;
    eigen_.compute(gram_);
    const Eigen::VectorXd& eigenvalues = eigen_.eigenvalues();  // ascending
    const double dropped_below = rcond * rcond * eigenvalues[nv() - 1];
    to_nominal_ = nominal - q;
    for (Eigen::Index i = 0; i < nv() && eigenvalues[i] <= dropped_below; ++i) {
      const auto direction = eigen_.eigenvectors().col(i);
      step_ += (pull * direction.dot(to_nominal_)) * direction;
    }
  }

  RobotModel model_;
  PostureSettings settings_;
  PoseResidual residual_;
  Eigen::VectorXd zero_velocity_;
  RobotModel::Matrix6X frame_jacobian_;
  Eigen::MatrixXd hessian_, gram_;
  Eigen::VectorXd gradient_, step_, limit_residual_, active_, to_nominal_, next_;
  Eigen::LLT<Eigen::MatrixXd> cholesky_;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen_;
};

/// A frame's reference along a joint trajectory: positions (samples x 3) [m], rotations
/// (samples x 9, each row a 3 x 3 matrix row-major) and velocities J(q) dq (samples x 6)
/// [m/s; rad/s], world-aligned [linear; angular].
struct FrameReference {
  RowMajorMatrix positions;
  RowMajorMatrix rotations;
  RowMajorMatrix velocities;
};

/// Forward kinematics of a joint trajectory (q, dq: samples x nv [rad], [rad/s]) for each frame
/// (indices from RobotModel::frame_id) at its point `offsets[i]` [m] (in the frame's axes).
/// Updates `model` at every sample. Throws ConfigError on sizes that do not match or a frame
/// that is not the model's.
inline std::vector<FrameReference> frame_references(RobotModel& model, const std::vector<Eigen::Index>& frames,
                                                    const std::vector<Vector3d>& offsets,
                                                    const Eigen::Ref<const RowMajorMatrix>& q,
                                                    const Eigen::Ref<const RowMajorMatrix>& dq) {
  const Eigen::Index samples = q.rows(), nv = model.nv();
  const auto frame_count = static_cast<Eigen::Index>(model.frame_names().size());
  if (offsets.size() != frames.size() || q.cols() != nv || dq.rows() != samples || dq.cols() != nv)
    throw ConfigError("frame_references: one offset per frame, and q and dq of samples x nv");
  for (const Eigen::Index frame : frames)
    if (frame < 0 || frame >= frame_count)
      detail::throw_config_error("frame_references", "frame", "in [0, " + std::to_string(frame_count) + ")",
                                 static_cast<double>(frame));
  std::vector<FrameReference> references(frames.size());
  for (auto& reference : references) {
    reference.positions.resize(samples, 3);
    reference.rotations.resize(samples, 9);
    reference.velocities.resize(samples, 6);
  }
  RobotModel::Matrix6X jacobian(6, nv);
  for (Eigen::Index k = 0; k < samples; ++k) {
    if (!model.update(q.row(k).transpose(), dq.row(k).transpose()))
      throw ConfigError("frame_references: q and dq must be finite (sample " + std::to_string(k) + ")");
    for (std::size_t i = 0; i < frames.size(); ++i) {
      FrameReference& reference = references[i];
      reference.positions.row(k) = model.frame_position(frames[i], offsets[i]).transpose();
      Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(reference.rotations.row(k).data()) =
          model.frame_rotation(frames[i]);
      model.frame_jacobian(frames[i], offsets[i], jacobian);
      reference.velocities.row(k).noalias() = (jacobian * dq.row(k).transpose()).transpose();
    }
  }
  return references;
}

}  // namespace agonist
