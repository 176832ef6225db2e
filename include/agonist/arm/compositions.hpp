// agonist control tree, part 2: the compositions that turn tasks into one joint torque
// (superposition, nullspace projection, hierarchy), force feedback and gravity compensation.
// The code that instantiates the core projectors is compiled once, in src/arm/compositions.cpp
// (the agonist::model library), so that a file including this header stays quick to compile.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <Eigen/Core>

#include "agonist/projection.hpp"
#include "agonist/haptic.hpp"
#include "agonist/arm/tasks.hpp"

namespace agonist {

using NodePtr = std::shared_ptr<Node>;
using TaskPtr = std::shared_ptr<Task>;

namespace detail {

inline void require_parts(const std::vector<NodePtr>& parts, const std::string& owner, const std::string& field) {
  if (parts.empty()) throw ConfigError(owner + ": " + field + " needs at least one task");
  for (const NodePtr& part : parts) {
    if (!part) throw ConfigError(owner + ": " + field + " holds a null part");
    if (part->joints() != parts.front()->joints())
      detail::throw_size_error(owner, field + " joints", parts.front()->joints(), part->joints());
  }
}

/// The first fault among parts, or none.
inline FaultReason first_fault(const std::vector<NodePtr>& parts) noexcept {
  for (const NodePtr& part : parts)
    if (FaultReason reason = part->fault(); reason != FaultReason::none) return reason;
  return FaultReason::none;
}

/// What every composition shares: its parts (ticked in order), their storage and telemetry,
/// and an optional g(q) of the model added to its torque.
class Composition : public Node {
 public:
  FaultReason fault() const noexcept override { return first_fault(parts_); }
  void reset() noexcept override {
    for (const NodePtr& part : parts_) part->reset();
    torque_.setZero();
  }
  double stored_energy() const noexcept override {
    double total = 0.0;
    for (const NodePtr& part : parts_) total += part->stored_energy();
    return total;
  }
  bool compensates_gravity() const noexcept override {
    if (gravity_compensation_) return true;
    for (const NodePtr& part : parts_)
      if (part->compensates_gravity()) return true;
    return false;
  }
  void telemetry_nodes(std::vector<const Node*>& nodes) const override {
    for (const NodePtr& part : parts_) part->telemetry_nodes(nodes);
  }
  const std::vector<NodePtr>& parts() const noexcept { return parts_; }
  bool gravity_compensation() const noexcept { return gravity_compensation_; }

 protected:
  Composition(std::string name, std::vector<NodePtr> parts, bool gravity_compensation)
      : Node(std::move(name), parts.empty() || !parts.front() ? 0 : parts.front()->joints()),
        parts_(std::move(parts)),
        gravity_compensation_(gravity_compensation) {}

  void update_parts(const TickContext& context) noexcept {
    for (const NodePtr& part : parts_) part->update(context);
  }
  void add_gravity(const TickContext& context) noexcept {
    if (gravity_compensation_) torque_ += context.model.gravity();
  }

  std::vector<NodePtr> parts_;
  bool gravity_compensation_;
};

}  // namespace detail

/// tau = g(q) of the model: the arm held still by the controller's own belief.
class GravityCompensation : public Node {
 public:
  explicit GravityCompensation(const RobotModel& model) : Node("gravity", model.nv()) {}
  void update(const TickContext& context) noexcept override { torque_ = context.model.gravity(); }
  FaultReason fault() const noexcept override { return FaultReason::none; }
  void reset() noexcept override { torque_.setZero(); }
  double stored_energy() const noexcept override { return 0.0; }
  bool compensates_gravity() const noexcept override { return true; }
  void telemetry_nodes(std::vector<const Node*>& /*nodes*/) const override {}
};

/// tau = sum_i tau_i (+ g(q)): paper 000 eq. 8, paper 002 eq. 7; no model, no inverse.
class Superposition : public detail::Composition {
 public:
  explicit Superposition(std::vector<NodePtr> parts, bool gravity_compensation = false)
      : Composition("superposition", std::move(parts), gravity_compensation) {
    detail::require_parts(parts_, "Superposition", "parts");
  }
  void update(const TickContext& context) noexcept override {
    update_parts(context);
    torque_.setZero();
    for (const NodePtr& part : parts_) torque_ += part->torque();
    add_gravity(context);
  }
};

/// The weighting W of a projection (paper 002 Table I).
enum class Weighting : std::uint8_t {
  /// W^-1 = 0: N = I, a superposition.
  none,
  /// W = I.
  identity,
  /// W = M(q) of the model, per tick.
  mass,
  /// A constant symmetric positive definite matrix (B_q, K_q or the user's).
  matrix,
};

namespace detail {

/// A composition with a core projector whose fault is the composition's (projection_fault), and
/// whose reset clears it: the projections below and CartesianImpedance.
template <typename Projector>
class WithProjector : public Composition {
 public:
  FaultReason fault() const noexcept override {
    if (projector_.fault()) return FaultReason::projection_fault;
    return Composition::fault();
  }
  void reset() noexcept override {
    Composition::reset();
    projector_.clear_fault();
  }
  const Projector& projector() const noexcept { return projector_; }

 protected:
  WithProjector(std::string name, std::vector<NodePtr> parts, Projector projector, bool gravity_compensation)
      : Composition(std::move(name), std::move(parts), gravity_compensation), projector_(std::move(projector)) {}

  Projector projector_;
};

/// What projections share: the tasks whose Jacobians are stacked and a core projector whose W may
/// be the per-tick mass matrix.
template <typename Projector>
class Projected : public WithProjector<Projector> {
 public:
  Weighting weighting() const noexcept { return weighting_; }

 protected:
  Projected(std::string name, std::vector<NodePtr> parts, std::vector<TaskPtr> projected, Projector projector,
            Weighting weighting, const Eigen::MatrixXd& matrix, bool gravity_compensation)
      : WithProjector<Projector>(std::move(name), std::move(parts), std::move(projector), gravity_compensation),
        projected_(std::move(projected)),
        weighting_(weighting) {
    Eigen::Index rows = 0;
    for (const TaskPtr& task : projected_) rows += task->rows();
    stacked_ = Eigen::MatrixXd::Zero(rows, this->joints());
    if (weighting == Weighting::none) this->projector_.set_no_weighting();
    if (weighting == Weighting::matrix) this->projector_.set_weighting(matrix);
  }

  /// Stacks the projected tasks' Jacobians (after their update) and updates the projector.
  void update_projector(const TickContext& context) noexcept {
    Eigen::Index row = 0;
    for (const TaskPtr& task : projected_) {
      stacked_.middleRows(row, task->rows()) = task->jacobian();
      row += task->rows();
    }
    if (weighting_ == Weighting::mass) {
      this->projector_.update(stacked_, context.model.mass_matrix());
    } else {
      this->projector_.update(stacked_);
    }
  }

  std::vector<TaskPtr> projected_;
  Weighting weighting_;
  Eigen::MatrixXd stacked_;
};

inline std::vector<NodePtr> as_nodes(const std::vector<TaskPtr>& tasks) {
  return std::vector<NodePtr>(tasks.begin(), tasks.end());
}

inline std::vector<NodePtr> concatenated(std::vector<NodePtr> first, const std::vector<NodePtr>& second) {
  first.insert(first.end(), second.begin(), second.end());
  return first;
}

inline Eigen::Index stacked_rows(const std::vector<TaskPtr>& tasks) {
  Eigen::Index rows = 0;
  for (const TaskPtr& task : tasks) rows += task ? task->rows() : 0;
  return rows;
}

/// A nullspace projector of the size its tasks need: the fixed sizes of the common arm tasks
/// (a 6-D or 3-D task on 7 joints), whose small-matrix arithmetic is unrolled, or the dynamic
/// size for any other. One interface over the three; every per-tick call is noexcept and
/// allocation-free.
class SizedProjector {
 public:
  SizedProjector(Eigen::Index rows, Eigen::Index joints, const ProjectionOptions& options);

  void set_no_weighting() noexcept;
  void set_weighting(const Eigen::MatrixXd& weighting);
  void update(const Eigen::MatrixXd& jacobian) noexcept;
  void update(const Eigen::MatrixXd& jacobian, const Eigen::MatrixXd& weighting) noexcept;
  /// out = tau_1 + N tau_2 with the N of the last update.
  void project(const Eigen::VectorXd& primary, const Eigen::VectorXd& secondary, Eigen::VectorXd& out) const noexcept;
  bool fault() const noexcept;
  void clear_fault() noexcept;
  /// N of the last update (a copy: for reading outside the tick).
  Eigen::MatrixXd nullspace() const;
  Eigen::MatrixXd generalized_inverse_transpose() const;
  double conditioning() const noexcept;
  bool conditioning_is_estimate() const noexcept;
  double damping() const noexcept;

 private:
  std::variant<NullspaceProjector<6, 7>, NullspaceProjector<3, 7>, NullspaceProjector<>> projector_;
};

}  // namespace detail

/// tau = tau_1 + N tau_2 (+ g(q)), N = I - J^T (J#)^T, J# = W^-1 J^T (J W^-1 J^T)^-1
/// (paper 002 eqs. 3, 5, 15, 16). The primary tasks' Jacobians are stacked into J and their
/// torques summed into tau_1; the secondary parts are summed into tau_2. A singular
/// J W^-1 J^T is inverted with the documented damping (ProjectionOptions); a per-tick W that
/// is not positive definite drops tau_2 and raises projection_fault.
class NullspaceProjection : public detail::Projected<detail::SizedProjector> {
 public:
  NullspaceProjection(std::vector<TaskPtr> primary, std::vector<NodePtr> secondary,
                          Weighting weighting = Weighting::identity, const Eigen::MatrixXd& matrix = {},
                          bool gravity_compensation = false, const ProjectionOptions& options = {})
      : Projected("projection", detail::concatenated(detail::as_nodes(primary), secondary), primary,
                  detail::SizedProjector(std::max<Eigen::Index>(detail::stacked_rows(primary), 1),
                                         primary.empty() || !primary.front() ? 1 : primary.front()->joints(), options),
                  weighting, matrix, gravity_compensation),
        primary_count_(primary.size()) {
    detail::require_parts(detail::as_nodes(primary), "NullspaceProjection", "primary");
    detail::require_parts(secondary, "NullspaceProjection", "secondary");
    detail::require_parts(parts_, "NullspaceProjection", "parts");
    primary_torque_ = secondary_torque_ = Eigen::VectorXd::Zero(joints());
  }

  void update(const TickContext& context) noexcept override {
    update_parts(context);
    update_projector(context);
    primary_torque_.setZero();
    secondary_torque_.setZero();
    for (std::size_t i = 0; i < parts_.size(); ++i)
      (i < primary_count_ ? primary_torque_ : secondary_torque_) += parts_[i]->torque();
    projector_.project(primary_torque_, secondary_torque_, torque_);
    add_gravity(context);
  }

 private:
  std::size_t primary_count_;
  Eigen::VectorXd primary_torque_, secondary_torque_;
};

/// Successive projection over levels: tau = tau_1 + N_1 tau_2 + N_12 tau_3 + ... (+ g(q)), each
/// level projected into the nullspace of all higher ones together. Every level but the last is
/// made of tasks; the last may hold any nodes.
class Hierarchy : public detail::Projected<SuccessiveProjector> {
 public:
  Hierarchy(std::vector<std::vector<TaskPtr>> upper_levels, std::vector<NodePtr> last_level,
            Weighting weighting = Weighting::identity, const Eigen::MatrixXd& matrix = {},
            bool gravity_compensation = false, const ProjectionOptions& options = {});

  void update(const TickContext& context) noexcept override;

 private:
  static std::vector<NodePtr> flattened(const std::vector<std::vector<TaskPtr>>& upper, const std::vector<NodePtr>& last);
  static std::vector<TaskPtr> stacked(const std::vector<std::vector<TaskPtr>>& upper);
  static std::vector<Eigen::Index> level_rows(const std::vector<std::vector<TaskPtr>>& upper);
  static Eigen::Index joints_of(const std::vector<NodePtr>& last);

  std::vector<std::size_t> level_sizes_;
  Eigen::MatrixXd level_torques_;
};

/// A task with the reference of one axis moved each tick by haptic exploration (paper 001
/// Alg. 2) so that the sensed force tends to F_d. The exploration uses the force read one tick
/// earlier, F(t-1) (F(-1) = 0), from the tick's context; the reference moves at
/// (x_d^h(t) - x_d^h(t-1)) / T, given to the task as its target velocity so that the FIC's phase
/// test uses the error rate. A tick without a force reading raises missing_reading.
class ForceFeedback : public Node {
 public:
  /// `period` T [s]: the control period, to turn reference steps into a target velocity.
  ForceFeedback(TaskPtr task, double desired_force, double contact_offset = 0.0, Eigen::Index axis = 0,
                double sigma = 0.01, double period = 1e-3)
      : Node(task ? task->name() : std::string("force_feedback"), task ? task->joints() : 0),
        task_(std::move(task)),
        axis_(axis),
        period_(period),
        haptic_(desired_force, stiffness_of(task_, axis), contact_offset, sigma) {
    detail::require_positive("ForceFeedback", "period (T) [s]", period);
    for (const TelemetryField& field : task_->telemetry_fields()) task_telemetry_size_ += field.size;
  }

  void update(const TickContext& context) noexcept override {
    missing_reading_ = !context.has_force;
    if (missing_reading_) {
      torque_.setZero();
      return;
    }
    const double before = haptic_.reference();
    const double reference = haptic_.update(task_->coordinate(context.model, axis_), previous_force_);
    task_->set_axis_target(axis_, reference, (reference - before) / period_);
    previous_force_ = context.force;
    task_->update(context);
    torque_ = task_->torque();
  }
  FaultReason fault() const noexcept override {
    if (missing_reading_) return FaultReason::missing_reading;
    if (haptic_.fault()) return FaultReason::non_finite_input;
    return task_->fault();
  }
  void reset() noexcept override {
    task_->reset();
    haptic_.reset();
    previous_force_ = 0.0;
    missing_reading_ = false;
    torque_.setZero();
  }
  double stored_energy() const noexcept override { return task_->stored_energy(); }
  bool compensates_gravity() const noexcept override { return task_->compensates_gravity(); }
  std::vector<TelemetryField> telemetry_fields() const override {
    std::vector<TelemetryField> fields = task_->telemetry_fields();
    fields.push_back({"haptic_reference", 1, false, true});
    return fields;
  }
  void write_telemetry(double* out) const noexcept override {
    task_->write_telemetry(out);
    out[task_telemetry_size_] = haptic_.reference();
  }
  const HapticExploration& haptic() const noexcept { return haptic_; }
  HapticExploration& haptic() noexcept { return haptic_; }
  const TaskPtr& task() const noexcept { return task_; }
  Eigen::Index axis() const noexcept { return axis_; }
  double period() const noexcept { return period_; }

 private:
  static double stiffness_of(const TaskPtr& task, Eigen::Index axis) {
    if (!task) throw ConfigError("ForceFeedback: task must not be null");
    if (!task->adaptable_axis(axis))
      detail::throw_config_error("ForceFeedback", "axis", "a translation or joint of the task", static_cast<double>(axis));
    const double stiffness = task->axis_stiffness(axis);
    if (!(stiffness > 0.0)) throw ConfigError("ForceFeedback: the task's law must be a FractalImpedance (K_0 > 0)");
    return stiffness;
  }

  TaskPtr task_;
  Eigen::Index axis_;
  double period_;
  HapticExploration haptic_;
  Eigen::Index task_telemetry_size_ = 0;
  double previous_force_ = 0.0;
  bool missing_reading_ = false;
};

}  // namespace agonist
