// agonist control tree, part 1: the node protocol and the tasks (a core law bound to a frame of
// the model or to its joints). Built once, ticked once per control period by a Controller.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include <Eigen/Core>

#include "agonist/validation.hpp"
#include "agonist/fault.hpp"
#include "agonist/fic.hpp"
#include "agonist/admittance.hpp"
#include "agonist/governor.hpp"
#include "agonist/impedance.hpp"
#include "agonist/arm/robot_model.hpp"
#include "agonist/pose.hpp"
#include "agonist/zone.hpp"

namespace agonist {

/// What a tick passes down the tree: the model (already updated with this tick's q, dq) and the
/// readings beside the joint state.
struct TickContext {
  const RobotModel& model;
  /// The world's force reading [N or N m] (force feedback), valid when has_force.
  double force = 0.0;
  bool has_force = false;
};

/// One named block of a node's telemetry (floats; `boolean` blocks hold 0 or 1; a `scalar`
/// block is one number, not a vector of one entry).
struct TelemetryField {
  std::string name;
  Eigen::Index size;
  bool boolean = false;
  bool scalar = false;
};

/// A node of the control tree: a task or a composition. Per tick, update() computes torque();
/// every per-tick call is noexcept and allocation-free.
class Node {
 public:
  virtual ~Node() = default;
  /// This tick's torque [N m] of the node (the model in `context` is up to date).
  virtual void update(const TickContext& context) noexcept = 0;
  /// The first fault of this node or of its parts (none when healthy).
  virtual FaultReason fault() const noexcept = 0;
  /// Forgets the laws' state and clears faults.
  virtual void reset() noexcept = 0;
  /// The storage function of its laws at the last tick [J] (docs/theory.md, "Energy").
  virtual double stored_energy() const noexcept = 0;
  /// True when the node (or a part) adds the model's gravity torque.
  virtual bool compensates_gravity() const noexcept { return false; }
  /// Appends the nodes that carry telemetry, in tree order.
  virtual void telemetry_nodes(std::vector<const Node*>& nodes) const { nodes.push_back(this); }
  /// This node's own telemetry blocks (none for a plain composition).
  virtual std::vector<TelemetryField> telemetry_fields() const { return {}; }
  /// Writes the blocks of telemetry_fields() one after another from `out`.
  virtual void write_telemetry(double* /*out*/) const noexcept {}

  const std::string& name() const noexcept { return name_; }
  Eigen::Index joints() const noexcept { return torque_.size(); }
  const Eigen::VectorXd& torque() const noexcept { return torque_; }
  /// Called by a Controller that laid out this node's telemetry: from then on its telemetry
  /// blocks are fixed (the controller's vector holds their sizes).
  void mark_laid_out() const noexcept { laid_out_ = true; }
  bool laid_out() const noexcept { return laid_out_; }

 protected:
  Node(std::string name, Eigen::Index joints) : name_(std::move(name)), torque_(Eigen::VectorXd::Zero(joints)) {}
  std::string name_;
  Eigen::VectorXd torque_;

 private:
  mutable bool laid_out_ = false;
};

/// A node with a Jacobian: its torque is J^T h for a task-space force h, and it can be the
/// primary part of a projection. An axis whose target can be moved one coordinate at a time
/// (adaptable_axis) can be driven by force feedback.
class Task : public Node {
 public:
  Eigen::Index rows() const noexcept { return jacobian_.rows(); }
  /// J (rows x joints) of the last tick.
  const Eigen::MatrixXd& jacobian() const noexcept { return jacobian_; }
  /// True when `axis` is a coordinate whose target set_axis_target moves.
  virtual bool adaptable_axis(Eigen::Index /*axis*/) const noexcept { return false; }
  /// The measured value of an adaptable axis at the last model update [m or rad].
  virtual double coordinate(const RobotModel& /*model*/, Eigen::Index /*axis*/) const noexcept { return 0.0; }
  /// Moves the target of an adaptable axis [m or rad] with its velocity [m/s or rad/s].
  virtual void set_axis_target(Eigen::Index /*axis*/, double /*value*/, double /*velocity*/) noexcept {}
  /// K_0 of an axis's law [N/m or N m/rad] (0 when the law has none).
  virtual double axis_stiffness(Eigen::Index /*axis*/) const noexcept { return 0.0; }
  /// Turns on the reference governor of the task's target (docs/theory.md, "The reference
  /// governor"): control period T [s] and a release speed v_gov per row [m/s or rad/s], +inf
  /// for a row it leaves alone. Throws ConfigError for a task without one, a wrong size or value.
  virtual void set_governor(double /*period*/, const Eigen::VectorXd& /*release_speed*/) {
    throw ConfigError("Task '" + name() + "': this task has no reference governor");
  }

 protected:
  Task(std::string name, Eigen::Index rows, Eigen::Index joints)
      : Node(std::move(name), joints), jacobian_(Eigen::MatrixXd::Zero(rows, joints)) {}
  Eigen::MatrixXd jacobian_;
};

/// The law of a task: a fractal impedance (paper 000, 001) or a linear impedance (paper 002),
/// shared with whoever built it (Python reads its phases and retunes it between ticks).
class TaskLaw {
 public:
  using Fic = FractalImpedance<Eigen::Dynamic>;
  using Impedance = LinearImpedance<Eigen::Dynamic>;

  TaskLaw(std::shared_ptr<Fic> fic) : law_(std::move(fic)) { require(std::get<0>(law_).get()); }
  TaskLaw(std::shared_ptr<Impedance> impedance) : law_(std::move(impedance)) { require(std::get<1>(law_).get()); }

  Eigen::Index size() const noexcept {
    return std::visit([](const auto& law) { return static_cast<Eigen::Index>(law->size()); }, law_);
  }
  /// h for the error e, its rate de (the FIC's phase) and the measured velocity v (the damping).
  const Eigen::VectorXd& update(const Eigen::VectorXd& error, const Eigen::VectorXd& error_rate,
                                const Eigen::VectorXd& velocity) noexcept {
    if (auto* fic = std::get_if<0>(&law_)) return (*fic)->update(error, error_rate, velocity);
    return std::get<1>(law_)->update(error, velocity);
  }
  bool fault() const noexcept { return std::visit([](const auto& law) { return law->fault(); }, law_); }
  void reset() noexcept {
    std::visit([](const auto& law) { law->reset(); }, law_);
  }
  double stored_energy() const noexcept {
    return std::visit([](const auto& law) { return law->stored_energy(); }, law_);
  }
  /// The FIC, or nullptr for a linear impedance.
  const Fic* fic() const noexcept {
    const auto* fic = std::get_if<0>(&law_);
    return fic ? fic->get() : nullptr;
  }
  const Impedance* impedance() const noexcept {
    const auto* impedance = std::get_if<1>(&law_);
    return impedance ? impedance->get() : nullptr;
  }

 private:
  template <typename Law>
  static void require(const Law* law) {
    if (law == nullptr) throw ConfigError("Task: law must not be null");
  }
  std::variant<std::shared_ptr<Fic>, std::shared_ptr<Impedance>> law_;
};

namespace detail {

/// What every law-driven task keeps per tick and shows as telemetry.
class LawTask : public Task {
 public:
  FaultReason fault() const noexcept override {
    if (missing_target_) return FaultReason::missing_target;
    return law_.fault() ? FaultReason::law_fault : FaultReason::none;
  }
  void reset() noexcept override {
    law_.reset();
    torque_.setZero();
  }
  double stored_energy() const noexcept override { return law_.stored_energy(); }
  const TaskLaw& law() const noexcept { return law_; }
  double axis_stiffness(Eigen::Index axis) const noexcept override {
    const TaskLaw::Fic* fic = law_.fic();
    return fic ? fic->axis(static_cast<std::size_t>(axis)).profile().stiffness() : 0.0;
  }
  /// e = x_d - x of the last tick [m, rad].
  const Eigen::VectorXd& error() const noexcept { return error_; }
  /// h . v_d [W] of the last tick: the rate at which a moving target works on the storage.
  double reference_power() const noexcept { return reference_power_; }

 protected:
  LawTask(std::string name, TaskLaw law, Eigen::Index joints)
      : Task(std::move(name), law.size(), joints), law_(std::move(law)) {
    const Eigen::Index rows = law_.size();
    error_ = error_rate_ = velocity_ = target_velocity_ = Eigen::VectorXd::Zero(rows);
  }

  /// h from the law for the error_ and velocity_ of this tick and the velocity of the target
  /// the law sees (the governed one when a governor acts); sets the error rate and the reference
  /// power, and returns h.
  const Eigen::VectorXd& apply_law(const Eigen::VectorXd& reference_velocity) noexcept {
    error_rate_ = reference_velocity - velocity_;
    const Eigen::VectorXd& wrench = law_.update(error_, error_rate_, velocity_);
    reference_power_ = wrench.dot(reference_velocity);
    return wrench;
  }

  /// Checks a governor's settings (see Task::set_governor) for this task's rows; returns whether
  /// some row is governed.
  bool check_governor(double period, const Eigen::VectorXd& release_speed) const {
    const std::string owner = "Task '" + name() + "' governor";
    detail::require_positive(owner, "period (T) [s]", period);
    detail::require_size(owner, "release_speed (v_gov) [m/s or rad/s]", rows(), release_speed.size());
    bool any = false;
    for (Eigen::Index i = 0; i < release_speed.size(); ++i) {
      if (std::isnan(release_speed[i]) || release_speed[i] <= 0.0)
        detail::throw_config_error(owner, "release_speed[" + std::to_string(i) + "] (v_gov) [m/s or rad/s]",
                                   "> 0 (inf: off)", release_speed[i]);
      any = any || std::isfinite(release_speed[i]);
    }
    return any;
  }

  /// The blocks every law task shows: error, reference_power, energy and, for an FIC, per axis
  /// the phase (diverging), x_max (peak_error), K_c (convergence_stiffness), h (force), h + D v
  /// (spring_force) and the continuous rule's kappa (storage_stiffness).
  void law_fields(std::vector<TelemetryField>& fields) const {
    const Eigen::Index rows = law_.size();
    fields.push_back({"error", rows});
    fields.push_back({"reference_power", 1, false, true});
    fields.push_back({"energy", 1, false, true});
    if (law_.fic() != nullptr) {
      fields.push_back({"diverging", rows, true});
      fields.push_back({"peak_error", rows});
      fields.push_back({"convergence_stiffness", rows});
      fields.push_back({"force", rows});
      fields.push_back({"spring_force", rows});
      fields.push_back({"storage_stiffness", rows});
    }
  }

  double* write_law(double* out) const noexcept {
    const Eigen::Index rows = law_.size();
    Eigen::VectorXd::Map(out, rows) = error_;
    out += rows;
    *out++ = reference_power_;
    *out++ = law_.stored_energy();
    if (const TaskLaw::Fic* fic = law_.fic()) {
      for (Eigen::Index i = 0; i < rows; ++i) out[i] = fic->axis(static_cast<std::size_t>(i)).diverging() ? 1.0 : 0.0;
      out += rows;
      for (Eigen::Index i = 0; i < rows; ++i) out[i] = fic->axis(static_cast<std::size_t>(i)).peak_error();
      out += rows;
      for (Eigen::Index i = 0; i < rows; ++i) out[i] = fic->axis(static_cast<std::size_t>(i)).convergence_stiffness();
      out += rows;
      Eigen::VectorXd::Map(out, rows) = fic->force();
      out += rows;
      for (Eigen::Index i = 0; i < rows; ++i) out[i] = fic->axis(static_cast<std::size_t>(i)).spring_force();
      out += rows;
      for (Eigen::Index i = 0; i < rows; ++i) out[i] = fic->axis(static_cast<std::size_t>(i)).storage_stiffness();
      out += rows;
    }
    return out;
  }

  TaskLaw law_;
  Eigen::VectorXd error_, error_rate_, velocity_, target_velocity_;
  double reference_power_ = 0.0;
  bool missing_target_ = false;
};

}  // namespace detail

/// The coordinates a frame task can control, world-aligned: x, y, z [m], rx, ry, rz [rad].
enum class FrameAxis : std::uint8_t { x = 0, y, z, rx, ry, rz };

/// Drives a frame of the model, or a point fixed on it, towards a target pose with one law
/// axis per controlled coordinate: tau = J^T h, h = law(x_d - x, v_d - v, v).
class FrameTask : public detail::LawTask {
 public:
  /// `axes`: the controlled coordinates in FrameAxis order, one per law axis; `offset` [m] in
  /// the frame's own axes. Throws ConfigError on an unknown frame or mismatched sizes.
  FrameTask(const RobotModel& model, const std::string& frame, TaskLaw law, const std::vector<FrameAxis>& axes,
            const Eigen::Vector3d& offset = Eigen::Vector3d::Zero(),
            OrientationError orientation = OrientationError::rotation_vector, std::string name = "")
      : LawTask(name.empty() ? frame : std::move(name), std::move(law), model.nv()),
        frame_(model.frame_id(frame)),
        offset_(offset),
        orientation_(orientation),
        full_jacobian_(RobotModel::Matrix6X::Zero(6, model.nv())) {
    const std::string owner = "FrameTask '" + frame + "'";
    if (static_cast<Eigen::Index>(axes.size()) != law_.size())
      detail::throw_size_error(owner, "axes", law_.size(), static_cast<long>(axes.size()));
    for (std::size_t i = 0; i < axes.size(); ++i) {
      if (i > 0 && axes[i] <= axes[i - 1])
        throw ConfigError(owner + ": axes must be distinct and in the order x, y, z, rx, ry, rz");
      rows_[i] = static_cast<int>(axes[i]);
      controls_position_ = controls_position_ || axes[i] <= FrameAxis::z;
      controls_rotation_ = controls_rotation_ || axes[i] >= FrameAxis::rx;
    }
    detail::require_finite_entries(owner, "offset [m]", offset);
  }

  /// Sets the target position [m] (world).
  void set_target_position(const Eigen::Vector3d& position) noexcept {
    target_position_ = position;
    has_position_ = true;
  }
  /// Sets the target rotation (world).
  void set_target_rotation(const Eigen::Matrix3d& rotation) noexcept {
    target_rotation_ = rotation;
    has_rotation_ = true;
  }
  /// Sets the target's linear [m/s] and angular [rad/s] velocity (world).
  void set_target_velocity(const Eigen::Vector3d& linear, const Eigen::Vector3d& angular) noexcept {
    target_twist_.head<3>() = linear;
    target_twist_.tail<3>() = angular;
  }
  const Eigen::Vector3d& target_position() const noexcept { return target_position_; }
  const Eigen::Matrix3d& target_rotation() const noexcept { return target_rotation_; }
  /// The target the law saw at the last tick: the governed one while a governor is on, else the
  /// commanded one, projected out of the target's zones where it has some [m; world].
  const Eigen::Vector3d& governed_position() const noexcept { return governing_ ? governed_position_ : reference_position(); }
  const Eigen::Matrix3d& governed_rotation() const noexcept { return governing_ ? governed_rotation_ : target_rotation_; }
  /// Whether the governor held the target back at the last tick.
  bool governor_active() const noexcept { return governor_active_; }

  /// The governor of the frame's target: translations per axis as ReferenceGovernor, rotations
  /// on the rotation vector log(R_c R_g^T) of the commanded from the governed rotation, per
  /// world axis (with euler_xyz errors the FIC's axes are Euler differences, the governor's the
  /// world axes). `release_speed` has one entry per law axis.
  void set_governor(double period, const Eigen::VectorXd& release_speed) override {
    governing_ = check_governor(period, release_speed);
    Vector6d speeds = Vector6d::Constant(std::numeric_limits<double>::infinity());
    for (Eigen::Index i = 0; i < rows(); ++i) speeds[rows_[static_cast<std::size_t>(i)]] = release_speed[i];
    position_governor_ = ReferenceGovernor<3>(period, speeds.head<3>());
    rotation_speed_ = speeds.tail<3>();
    governor_period_ = period;
    governor_seeded_ = false;
  }

  /// Zones for the target position (docs/theory.md, "Zones"): from the next tick the commanded
  /// target is projected out of the keep-out zones and into the keep-in ones by `margin` [m], a
  /// face held with `hysteresis` [m] and the margin met over a `blend` [m] (TargetProjection),
  /// before the governor and the law. No zones: no projection. Throws ConfigError naming a bad field.
  void set_target_zones(std::vector<Zone> zones, double margin, double hysteresis, double blend = 0.0) {
    projecting_ = !zones.empty();
    projection_ = projecting_ ? TargetProjection(std::move(zones), margin, hysteresis, blend) : TargetProjection();
    projected_position_ = target_position_;  // until the next tick projects it
    projected_twist_ = target_twist_;
  }
  /// The projection of the target, or nullptr without zones.
  const TargetProjection* target_projection() const noexcept { return projecting_ ? &projection_ : nullptr; }

  /// Hand guiding (docs/theory.md, "Hand guiding"): from the next tick the interaction force
  /// (set_interaction_force) moves the target position through an Admittance, whose offset and
  /// velocity are added after the zones' projection and before the governor (the order of what
  /// moves a target). Its storage joins stored_energy(), and its telemetry (interaction_force,
  /// admittance_offset, admittance_engaged, admittance_energy, admittance_work) the controller's.
  /// Throws ConfigError for a task that controls no position, for bad options, and for a first
  /// admittance on a task whose telemetry a Controller has laid out already (set it before).
  void set_admittance(const AdmittanceOptions& options) {
    if (!controls_position_) throw ConfigError("FrameTask '" + name() + "': hand guiding needs a position axis");
    if (!admitting_ && laid_out())  // its five telemetry blocks would not fit the controller's vector
      throw ConfigError("FrameTask '" + name() + "': set the admittance before the Controller (or composition "
                        "run by one) that holds this task is built; a new admittance may replace it after");
    admittance_ = Admittance(options);
    admitting_ = true;
    admitted_position_ = projected_target();  // until the next tick moves it
    admitted_twist_ = projected_target_twist();
  }
  /// The interaction force [N] (world) that the hand applies to the controlled point, read by the
  /// admittance at the next tick: an arm's estimate (a Franka's O_F_ext_hat_K) or ForceObserver's.
  void set_interaction_force(const Eigen::Vector3d& force) noexcept { interaction_force_ = force; }
  const Eigen::Vector3d& interaction_force() const noexcept { return interaction_force_; }
  /// The admittance of hand guiding, or nullptr without it.
  const Admittance* admittance() const noexcept { return admitting_ ? &admittance_ : nullptr; }
  double stored_energy() const noexcept override {
    return LawTask::stored_energy() + (admitting_ ? admittance_.stored_energy() : 0.0);
  }

  void reset() noexcept override {
    LawTask::reset();
    projection_.reset();
    admittance_.reset();
    position_governor_.reset();
    governor_seeded_ = false;
    governor_active_ = false;
  }
  const Vector6d& target_twist() const noexcept { return target_twist_; }
  bool has_target_position() const noexcept { return has_position_; }
  bool has_target_rotation() const noexcept { return has_rotation_; }
  /// The measured position of the controlled point at the last tick [m].
  const Eigen::Vector3d& position() const noexcept { return position_; }
  Eigen::Index frame() const noexcept { return frame_; }
  const Eigen::Vector3d& offset() const noexcept { return offset_; }
  OrientationError orientation() const noexcept { return orientation_; }
  FrameAxis axis(Eigen::Index i) const noexcept { return static_cast<FrameAxis>(rows_[static_cast<std::size_t>(i)]); }

  void update(const TickContext& context) noexcept override {
    const RobotModel& model = context.model;
    missing_target_ = (controls_position_ && !has_position_) || (controls_rotation_ && !has_rotation_);
    if (missing_target_) {
      torque_.setZero();
      return;
    }
    model.frame_jacobian(frame_, offset_, full_jacobian_);
    Eigen::Matrix3d rotation;
    model.frame_pose(frame_, offset_, position_, rotation);
    if (projecting_) {
      projected_twist_ = target_twist_;
      Eigen::Vector3d linear = target_twist_.head<3>();
      projected_position_ = projection_.project(target_position_, linear);
      projected_twist_.head<3>() = linear;
    }
    if (admitting_) admit();
    if (governing_) govern(rotation);
    const Vector6d& twist = governing_ ? governed_twist_ : reference_twist();
    Vector6d full_error = Vector6d::Zero();
    full_error.head<3>() = governed_position() - position_;
    if (controls_rotation_) full_error.tail<3>() = orientation_error(governed_rotation(), rotation, orientation_);
    for (Eigen::Index i = 0; i < rows(); ++i) {
      const int row = rows_[static_cast<std::size_t>(i)];
      jacobian_.row(i) = full_jacobian_.row(row);
      error_[i] = full_error[row];
      target_velocity_[i] = twist[row];
    }
    velocity_.noalias() = jacobian_ * model.dq();
    torque_.noalias() = jacobian_.transpose() * apply_law(target_velocity_);
  }

  bool adaptable_axis(Eigen::Index axis) const noexcept override {
    return axis >= 0 && axis < rows() && rows_[static_cast<std::size_t>(axis)] <= 2;
  }
  double coordinate(const RobotModel& model, Eigen::Index axis) const noexcept override {
    return model.frame_position(frame_, offset_)[rows_[static_cast<std::size_t>(axis)]];
  }
  void set_axis_target(Eigen::Index axis, double value, double velocity) noexcept override {
    const int row = rows_[static_cast<std::size_t>(axis)];
    target_position_[row] = value;
    target_twist_[row] = velocity;
  }

  std::vector<TelemetryField> telemetry_fields() const override {
    std::vector<TelemetryField> fields{
        {"position", 3}, {"target_position", 3}, {"governed_position", 3}, {"governor_active", 1, true, true}};
    law_fields(fields);
    if (admitting_) {
      fields.insert(fields.end(), {{"interaction_force", 3},
                                   {"admittance_offset", 3},
                                   {"admittance_engaged", 1, true, true},
                                   {"admittance_energy", 1, false, true},
                                   {"admittance_work", 1, false, true}});
    }
    return fields;
  }
  void write_telemetry(double* out) const noexcept override {
    Eigen::Vector3d::Map(out) = position_;
    Eigen::Vector3d::Map(out + 3) = target_position_;
    Eigen::Vector3d::Map(out + 6) = governed_position();
    out[9] = governor_active_ ? 1.0 : 0.0;
    out = write_law(out + 10);
    if (!admitting_) return;
    Eigen::Vector3d::Map(out) = interaction_force_;
    Eigen::Vector3d::Map(out + 3) = admittance_.offset();
    out[6] = admittance_.engaged() ? 1.0 : 0.0;
    out[7] = admittance_.stored_energy();
    out[8] = admittance_.input_work();
  }

 private:
  /// The target the governor and the law start from: the commanded one, projected out of the
  /// zones where the task has some, plus the admittance's offset where it guides by hand.
  const Eigen::Vector3d& reference_position() const noexcept {
    return admitting_ ? admitted_position_ : projected_target();
  }
  const Vector6d& reference_twist() const noexcept { return admitting_ ? admitted_twist_ : projected_target_twist(); }
  /// The commanded target, projected out of the zones where the task has some.
  const Eigen::Vector3d& projected_target() const noexcept {
    return projecting_ ? projected_position_ : target_position_;
  }
  const Vector6d& projected_target_twist() const noexcept { return projecting_ ? projected_twist_ : target_twist_; }

  /// One tick of the admittance on the projected target.
  void admit() noexcept {
    admittance_.update(interaction_force_);
    admitted_position_ = projected_target() + admittance_.offset();
    admitted_twist_ = projected_target_twist();
    admitted_twist_.head<3>() += admittance_.velocity();
  }

  /// One tick of the governor: seeded from the measured pose on its first tick.
  void govern(const Eigen::Matrix3d& rotation) noexcept {
    if (!governor_seeded_) {
      governed_rotation_ = rotation;
      governor_seeded_ = true;
    }
    governed_position_ = position_governor_.update(reference_position(), reference_twist().head<3>(), position_);
    governed_twist_.head<3>() = position_governor_.velocity();
    governor_active_ = position_governor_.active();
    if (!controls_rotation_) return;
    const Eigen::Vector3d gap = rotation_log(target_rotation_ * governed_rotation_.transpose());
    Eigen::Vector3d step;
    bool passes = true;
    for (int r = 0; r < 3; ++r) {
      step[r] = governor_step(gap[r], target_twist_[3 + r], rotation_speed_[r], governor_period_);
      passes = passes && step[r] == gap[r];
    }
    if (passes) {
      governed_rotation_ = target_rotation_;
      governed_twist_.tail<3>() = target_twist_.tail<3>();
      return;
    }
    const double angle = step.norm();
    if (angle > 0.0) governed_rotation_ = Eigen::AngleAxisd(angle, step / angle).toRotationMatrix() * governed_rotation_;
    governed_twist_.tail<3>() = step / governor_period_;
    governor_active_ = true;
  }

  Eigen::Index frame_;
  Eigen::Vector3d offset_;
  OrientationError orientation_;
  std::array<int, 6> rows_{};
  bool controls_position_ = false;
  bool controls_rotation_ = false;
  bool has_position_ = false;
  bool has_rotation_ = false;
  Eigen::Vector3d target_position_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d target_rotation_ = Eigen::Matrix3d::Identity();
  Vector6d target_twist_ = Vector6d::Zero();
  // The commanded target after the zones' projection, where the task has zones.
  bool projecting_ = false;
  TargetProjection projection_;
  Eigen::Vector3d projected_position_ = Eigen::Vector3d::Zero();
  Vector6d projected_twist_ = Vector6d::Zero();
  // Hand guiding: the admittance, its force, and the target with its offset.
  bool admitting_ = false;
  Admittance admittance_;
  Eigen::Vector3d interaction_force_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d admitted_position_ = Eigen::Vector3d::Zero();
  Vector6d admitted_twist_ = Vector6d::Zero();
  Eigen::Vector3d position_ = Eigen::Vector3d::Zero();
  RobotModel::Matrix6X full_jacobian_;
  // The reference governor (off until set_governor).
  bool governing_ = false;
  bool governor_seeded_ = false;
  bool governor_active_ = false;
  double governor_period_ = 1.0;
  ReferenceGovernor<3> position_governor_;
  Eigen::Vector3d rotation_speed_ = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d governed_position_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d governed_rotation_ = Eigen::Matrix3d::Identity();
  Vector6d governed_twist_ = Vector6d::Zero();
};

/// Drives joints towards a target configuration: paper 002 eq. 14 with a linear impedance
/// (tau_q = K_q (q_0 - q) - B_q dq), or an FIC per joint.
class JointTask : public detail::LawTask {
 public:
  /// `joints`: the controlled joints' indices (0 .. nv-1), one per law axis.
  JointTask(const RobotModel& model, TaskLaw law, const std::vector<Eigen::Index>& joints, std::string name = "joints")
      : LawTask(std::move(name), std::move(law), model.nv()), joints_(joints) {
    const std::string owner = "JointTask";
    if (static_cast<Eigen::Index>(joints.size()) != law_.size())
      detail::throw_size_error(owner, "joints", law_.size(), static_cast<long>(joints.size()));
    for (std::size_t i = 0; i < joints.size(); ++i) {
      if (joints[i] < 0 || joints[i] >= model.nv())
        detail::throw_config_error(owner, "joints[" + std::to_string(i) + "]",
                                   "in [0, " + std::to_string(model.nv()) + ")", static_cast<double>(joints[i]));
      jacobian_(static_cast<Eigen::Index>(i), joints[i]) = 1.0;
    }
    target_ = measured_ = Eigen::VectorXd::Zero(law_.size());
  }

  /// q_0 [rad] of the controlled joints (size checked by the caller: wrong sizes are ignored).
  void set_target(const Eigen::Ref<const Eigen::VectorXd>& position) noexcept {
    if (position.size() != target_.size()) return;
    target_ = position;
    has_target_ = true;
  }
  void set_target_velocity(const Eigen::Ref<const Eigen::VectorXd>& velocity) noexcept {
    if (velocity.size() == target_velocity_.size()) target_velocity_ = velocity;
  }
  const Eigen::VectorXd& target() const noexcept { return target_; }
  const Eigen::VectorXd& target_velocity() const noexcept { return target_velocity_; }
  bool has_target() const noexcept { return has_target_; }
  /// The target the law saw at the last tick [rad]: the governed one while a governor is on.
  const Eigen::VectorXd& governed_target() const noexcept { return governing_ ? governor_.governed() : target_; }
  bool governor_active() const noexcept { return governing_ && governor_.active(); }

  /// The governor of the joint targets, per joint (ReferenceGovernor), seeded from q.
  void set_governor(double period, const Eigen::VectorXd& release_speed) override {
    governing_ = check_governor(period, release_speed);
    governor_ = ReferenceGovernor<Eigen::Dynamic>(period, release_speed);
  }

  void reset() noexcept override {
    LawTask::reset();
    governor_.reset();
  }
  const std::vector<Eigen::Index>& joint_indices() const noexcept { return joints_; }

  void update(const TickContext& context) noexcept override {
    missing_target_ = !has_target_;
    torque_.setZero();
    if (missing_target_) return;
    const Eigen::VectorXd& q = context.model.q();
    const Eigen::VectorXd& dq = context.model.dq();
    for (std::size_t i = 0; i < joints_.size(); ++i) {
      measured_[static_cast<Eigen::Index>(i)] = q[joints_[i]];
      velocity_[static_cast<Eigen::Index>(i)] = dq[joints_[i]];
    }
    if (governing_) governor_.update(target_, target_velocity_, measured_);
    error_ = governed_target() - measured_;
    const Eigen::VectorXd& wrench = apply_law(governing_ ? governor_.velocity() : target_velocity_);
    for (std::size_t i = 0; i < joints_.size(); ++i) torque_[joints_[i]] = wrench[static_cast<Eigen::Index>(i)];
  }

  bool adaptable_axis(Eigen::Index axis) const noexcept override { return axis >= 0 && axis < rows(); }
  double coordinate(const RobotModel& model, Eigen::Index axis) const noexcept override {
    return model.q()[joints_[static_cast<std::size_t>(axis)]];
  }
  void set_axis_target(Eigen::Index axis, double value, double velocity) noexcept override {
    target_[axis] = value;
    target_velocity_[axis] = velocity;
  }

  std::vector<TelemetryField> telemetry_fields() const override {
    std::vector<TelemetryField> fields{{"target", rows()}, {"governed_target", rows()}, {"governor_active", 1, true, true}};
    law_fields(fields);
    return fields;
  }
  void write_telemetry(double* out) const noexcept override {
    Eigen::VectorXd::Map(out, rows()) = target_;
    Eigen::VectorXd::Map(out + rows(), rows()) = governed_target();
    out[2 * rows()] = governor_active() ? 1.0 : 0.0;
    write_law(out + 2 * rows() + 1);
  }

 private:
  std::vector<Eigen::Index> joints_;
  Eigen::VectorXd target_, measured_;
  bool has_target_ = false;
  bool governing_ = false;
  ReferenceGovernor<Eigen::Dynamic> governor_;
};

}  // namespace agonist
