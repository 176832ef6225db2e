// agonist control tree, part 3: the root that runs one tick: the model update, the tree, the
// fault checks and the telemetry, in one noexcept, allocation-free call.
#pragma once

#include <algorithm>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Cholesky>

#include "agonist/arm/compositions.hpp"
#include "agonist/arm/force_observer.hpp"
#include "agonist/output_stage.hpp"

namespace agonist {

/// What a tick reads: the measured joint state and the readings beside it.
struct RobotState {
  Eigen::VectorXd q;   ///< [rad]
  Eigen::VectorXd dq;  ///< [rad/s]
  /// The world's force reading [N or N m] for force feedback, valid when has_force.
  double force = 0.0;
  bool has_force = false;
  /// Advances with every new measurement (the output stage's watchdog reads it).
  std::uint64_t sequence = 0;
};

/// Where a block of the telemetry vector lives: telemetry()[offset, offset + size).
struct TelemetrySlot {
  std::string name;  ///< "task.<node name>.<field>", a repeated node name gets "#2", "#3"...
  Eigen::Index offset;
  Eigen::Index size;
  bool boolean;
  bool scalar;
};

/// The per-tick root over a tree: torque(state) updates the model, ticks the tree, and returns
/// the composed torque, or the safe output with a latched fault reason:
/// - the safe output is g(q) of the last good tick when the tree compensates gravity, else 0;
/// - a fault latches until reset(): the first reason found is kept.
/// The telemetry of every task lands in one preallocated vector per tick (telemetry()), laid
/// out by telemetry_layout().
///
/// With an output stage (docs/theory.md, "The output stage") the composed torque goes through
/// it instead: a fault of the controller, a non-finite input, a stale state sequence or stop()
/// puts it in its latched safe mode, which holds the pose of the fault and then settles to the
/// hold torque (g(q) of the model unless the interface compensates gravity and the tree does
/// not; see OutputStage), and every command is saturated and rate limited. Where the safe mode
/// gets no usable state (a lost, frozen or non-finite one) the controller dead-reckons it: the
/// model's forward dynamics under the commands it sent, from the last state it used (docs/theory.md,
/// "The safe mode: hold, then settle"). Its statuses (limiter_active, stalled over the frame
/// tasks' errors) and safe mode are then telemetry too.
class Controller {
 public:
  /// Substeps of the dead reckoning per control period: the estimate's error grows under
  /// gravity's unstable modes, so the integration's part of it is kept small.
  static constexpr int kDeadReckoningSubsteps = 4;

  Controller(std::shared_ptr<RobotModel> model, NodePtr root) : model_(std::move(model)), root_(std::move(root)) {
    if (!model_) throw ConfigError("Controller: model must not be null");
    if (!root_) throw ConfigError("Controller: root must not be null");
    if (root_->joints() != model_->nv()) detail::throw_size_error("Controller", "root joints", model_->nv(), root_->joints());
    torque_ = safe_torque_ = Eigen::VectorXd::Zero(model_->nv());
    compensates_gravity_ = root_->compensates_gravity();
    std::vector<const Node*> nodes;
    root_->telemetry_nodes(nodes);
    Eigen::Index offset = 0;
    std::vector<std::pair<std::string, int>> seen;
    for (const Node* node : nodes) {
      int count = 1;
      for (auto& [name, times] : seen)
        if (name == node->name()) count = ++times;
      if (count == 1) seen.emplace_back(node->name(), 1);
      const std::string prefix = "task." + node->name() + (count > 1 ? "#" + std::to_string(count) : "") + ".";
      for (const TelemetryField& field : node->telemetry_fields()) {
        layout_.push_back({prefix + field.name, offset, field.size, field.boolean, field.scalar});
        offset += field.size;
      }
      writers_.push_back({node, offset - slot_size(node)});
      node->mark_laid_out();
    }
    telemetry_ = Eigen::VectorXd::Zero(offset);
  }

  /// A controller whose output goes through an output stage built from `output_stage` (its
  /// torque_limits must have one entry per joint). With `predict_lost_states`, a state whose
  /// sequence number did not advance (a lost packet) is replaced by the prediction from the last
  /// fresh one, q + dq T per missed tick with its dq (docs/theory.md, "Dropped packets"; an arm
  /// whose q and dq differ in size is given the state as it came); the watchdog still counts it.
  Controller(std::shared_ptr<RobotModel> model, NodePtr root, const OutputStageOptions& output_stage,
             bool predict_lost_states = true)
      : Controller(std::move(model), std::move(root)) {
    stage_.emplace(output_stage);
    predict_ = predict_lost_states && model_->nq() == model_->nv();
    fresh_.q = predicted_.q = Eigen::VectorXd::Zero(model_->nq());
    fresh_.dq = predicted_.dq = acceleration_ = applied_ = Eigen::VectorXd::Zero(model_->nv());
    dynamics_ = Eigen::LLT<Eigen::MatrixXd>(model_->nv());
    // A tree that compensates gravity runs on an interface that does not (else g twice).
    interface_gravity_ = output_stage.interface_compensates_gravity && !compensates_gravity_;
    if (stage_->joints() != model_->nv())
      detail::throw_size_error("Controller", "output_stage torque_limits", model_->nv(), stage_->joints());
    std::vector<const Node*> nodes;
    root_->telemetry_nodes(nodes);
    for (const Node* node : nodes)
      if (const auto* frame_task = dynamic_cast<const FrameTask*>(node)) watched_.push_back(frame_task);
    output_offset_ = telemetry_.size();
    layout_.push_back({"output.safe_mode", output_offset_, 1, true, true});
    layout_.push_back({"output.limiter_active", output_offset_ + 1, 1, true, true});
    layout_.push_back({"output.stalled", output_offset_ + 2, 1, true, true});
    layout_.push_back({"output.fault_reason", output_offset_ + 3, 1, false, true});  // the FaultReason's value
    layout_.push_back({"output.predicted_state", output_offset_ + 4, 1, true, true});
    layout_.push_back({"output.safe_phase", output_offset_ + 5, 1, false, true});  // the SafePhase's value
    layout_.push_back({"output.dead_reckoned", output_offset_ + 6, 1, true, true});
    telemetry_ = Eigen::VectorXd::Zero(output_offset_ + 7);
  }

  /// One tick: the joint torque [N m], always finite.
  const Eigen::VectorXd& torque(const RobotState& state) noexcept {
    const RobotState& used = stage_ ? received(state) : state;
    FaultReason reason = compose(used);
    if (reason == FaultReason::none) reason = input_fault_;
    if (fault_ == FaultReason::none) fault_ = reason;
    if (stage_) return torque_ = stage_output(used, reason);
    if (fault_ != FaultReason::none) return torque_ = safe_torque_;
    return torque_ = root_->torque();
  }

  /// The latched fault reason (none while healthy); with an output stage, the stage's (the
  /// first of the controller's faults and the stage's own).
  FaultReason fault() const noexcept { return stage_ ? stage_->fault() : fault_; }
  /// Clears the fault and resets every law's state (and the output stage's fault and watchdog).
  void reset() noexcept {
    clear_fault();
    root_->reset();
    if (observer_) observer_->reset();
    has_fresh_ = false;
  }
  /// Clears the latched reason only (the laws keep their state).
  void clear_fault() noexcept {
    fault_ = FaultReason::none;
    if (stage_) stage_->reset();
  }
  /// The output stage, or nullptr when the controller has none.
  const OutputStage* output_stage() const noexcept { return stage_ ? &*stage_ : nullptr; }
  /// The stop button: the output stage latches stop_requested and holds (OutputStage::stop);
  /// without an output stage the controller latches it and returns its safe output.
  void stop() noexcept {
    if (stage_) stage_->stop();
    if (fault_ == FaultReason::none) fault_ = FaultReason::stop_requested;
  }
  /// Restarts the output stage (soft start again, counts from zero); no effect without one.
  void restart_output_stage() noexcept {
    if (stage_) stage_->restart();
  }
  /// Hand guiding on a model's estimate (docs/theory.md, "Hand guiding"): from the next tick a
  /// ForceObserver at `task`'s controlled point estimates the external force from the commands
  /// this controller sent and the measured state, and sets it as the task's interaction force
  /// before the tree ticks. `task` must be in the tree and have its admittance set. Throws
  /// ConfigError otherwise or for bad options.
  void set_force_observer(const std::shared_ptr<FrameTask>& task, const ForceObserverOptions& options = {}) {
    if (!task || task->admittance() == nullptr)
      throw ConfigError("Controller: the force observer's task must be a frame task with its admittance set");
    std::vector<const Node*> nodes;
    root_->telemetry_nodes(nodes);
    if (std::find(nodes.begin(), nodes.end(), task.get()) == nodes.end())
      throw ConfigError("Controller: the force observer's task '" + task->name() + "' is not in the tree");
    observer_.emplace(*model_, task->frame(), task->offset(), options);
    observed_ = task;
    observer_adds_gravity_ = options.interface_compensates_gravity && !compensates_gravity_;
    motor_torque_ = Eigen::VectorXd::Zero(model_->nv());
  }
  /// The force observer, or nullptr without one.
  const ForceObserver* force_observer() const noexcept { return observer_ ? &*observer_ : nullptr; }

  /// The torque of the last tick.
  const Eigen::VectorXd& last_torque() const noexcept { return torque_; }
  double stored_energy() const noexcept { return root_->stored_energy(); }
  const Eigen::VectorXd& telemetry() const noexcept { return telemetry_; }
  const std::vector<TelemetrySlot>& telemetry_layout() const noexcept { return layout_; }
  const RobotModel& model() const noexcept { return *model_; }
  const std::shared_ptr<RobotModel>& shared_model() const noexcept { return model_; }
  const NodePtr& root() const noexcept { return root_; }
  bool compensates_gravity() const noexcept { return compensates_gravity_; }

 private:
  struct Writer {
    const Node* node;
    Eigen::Index offset;
  };

  static Eigen::Index slot_size(const Node* node) {
    Eigen::Index size = 0;
    for (const TelemetryField& field : node->telemetry_fields()) size += field.size;
    return size;
  }

  void write_telemetry() noexcept {
    for (const Writer& writer : writers_) writer.node->write_telemetry(telemetry_.data() + writer.offset);
  }

  /// The state a tick works on: `state`; for a repeated sequence number the prediction from
  /// the last fresh state (see the constructor); and in the safe mode, or for a non-finite
  /// state, the dead-reckoned one (see the class comment; a non-finite state still latches
  /// non_finite_input).
  const RobotState& received(const RobotState& state) noexcept {
    const bool sized = state.q.size() == fresh_.q.size() && state.dq.size() == fresh_.dq.size();
    const bool finite = sized && state.q.allFinite() && state.dq.allFinite();
    const bool repeated = has_fresh_ && state.sequence == fresh_.sequence;
    input_fault_ = sized && !finite ? FaultReason::non_finite_input : FaultReason::none;
    const bool was_estimate = predicting_;
    predicting_ = dead_reckoning_ = false;
    if (!predict_ || !sized || !has_fresh_ || (finite && !repeated)) {
      if (finite) {
        fresh_.q = state.q;
        fresh_.dq = state.dq;
        fresh_.sequence = state.sequence;
        has_fresh_ = true;
      }
      missed_ = 0;
      return state;
    }
    predicting_ = true;
    ++missed_;
    const double period = stage_->options().period;
    if (stage_->safe_mode() || !finite) {
      dead_reckoning_ = true;
      dead_reckon(was_estimate ? predicted_ : fresh_, period);
    } else {
      predicted_.q = fresh_.q + (static_cast<double>(missed_) * period) * fresh_.dq;
      predicted_.dq = fresh_.dq;
    }
    predicted_.force = state.force;
    predicted_.has_force = state.has_force;
    predicted_.sequence = state.sequence;
    return predicted_;
  }

  /// predicted_ one period T [s] after `from` (the state the model was last updated with) under
  /// the last command, held over the period: kDeadReckoningSubsteps semi-implicit Euler steps of
  /// the model's forward dynamics M ddq = tau + g_interface - (C dq + g).
  void dead_reckon(const RobotState& from, double period) noexcept {
    const double step = period / kDeadReckoningSubsteps;
    predicted_.q = from.q;
    predicted_.dq = from.dq;
    for (int k = 0; k < kDeadReckoningSubsteps; ++k) {
      if (k > 0) model_->update(predicted_.q, predicted_.dq);
      applied_ = torque_ - model_->nonlinear_effects();
      if (interface_gravity_) applied_ += model_->gravity();
      dynamics_.compute(model_->mass_matrix());
      acceleration_ = dynamics_.solve(applied_);
      predicted_.dq += step * acceleration_;
      predicted_.q += step * predicted_.dq;
    }
  }

  /// Updates the model and ticks the tree; returns this tick's fault (none when the tree's
  /// torque is good). The safe output g(q) is kept from the last good tick (with an output
  /// stage, from every tick whose model update succeeded: its safe mode holds the arm there).
  FaultReason compose(const RobotState& state) noexcept {
    if (state.q.size() != model_->nq() || state.dq.size() != model_->nv()) return FaultReason::size_mismatch;
    if (!state.q.allFinite() || !state.dq.allFinite() || (state.has_force && !std::isfinite(state.force)))
      return FaultReason::non_finite_input;
    model_->update(state.q, state.dq);
    if (stage_ && !interface_gravity_) safe_torque_ = model_->gravity();  // the safe mode holds on g(q)
    if (observer_) {
      motor_torque_ = torque_;
      if (observer_adds_gravity_) motor_torque_ += model_->gravity();
      observed_->set_interaction_force(observer_->update(*model_, motor_torque_).head<3>());
    }
    const TickContext context{*model_, state.force, state.has_force};
    root_->update(context);
    write_telemetry();
    if (const FaultReason reason = root_->fault(); reason != FaultReason::none) return reason;
    if (!root_->torque().allFinite()) return FaultReason::non_finite_output;
    if (compensates_gravity_) safe_torque_ = model_->gravity();
    return FaultReason::none;
  }

  const Eigen::VectorXd& stage_output(const RobotState& state, FaultReason reason) noexcept {
    double task_error = watched_.empty() ? std::numeric_limits<double>::quiet_NaN() : 0.0;
    if (reason == FaultReason::none)
      for (const FrameTask* task : watched_) task_error = std::max(task_error, task->error().cwiseAbs().maxCoeff());
    const Eigen::VectorXd& command = stage_->apply(root_->torque(), state.q, state.dq, state.sequence, safe_torque_,
                                                   reason, task_error, predicting_);
    telemetry_[output_offset_] = stage_->safe_mode() ? 1.0 : 0.0;
    telemetry_[output_offset_ + 1] = stage_->status().limiter_active ? 1.0 : 0.0;
    telemetry_[output_offset_ + 2] = stage_->status().stalled ? 1.0 : 0.0;
    telemetry_[output_offset_ + 3] = static_cast<double>(stage_->fault());
    telemetry_[output_offset_ + 4] = predicting_ ? 1.0 : 0.0;
    telemetry_[output_offset_ + 5] = static_cast<double>(stage_->safe_phase());
    telemetry_[output_offset_ + 6] = dead_reckoning_ ? 1.0 : 0.0;
    return command;
  }

  std::shared_ptr<RobotModel> model_;
  NodePtr root_;
  bool compensates_gravity_ = false;
  /// The interface adds g(q) to every command (OutputStageOptions::interface_compensates_gravity,
  /// unless the tree compensates gravity); where it does not, the safe mode holds on the model's.
  bool interface_gravity_ = true;
  FaultReason fault_ = FaultReason::none;
  /// non_finite_input when this tick's state was, before any prediction replaced it.
  FaultReason input_fault_ = FaultReason::none;
  Eigen::VectorXd torque_, safe_torque_, telemetry_;
  std::vector<TelemetrySlot> layout_;
  std::vector<Writer> writers_;
  std::optional<OutputStage> stage_;
  std::vector<const FrameTask*> watched_;
  Eigen::Index output_offset_ = 0;
  // Lost packets: the last fresh state, the prediction, the ticks since the fresh one.
  bool predict_ = false, predicting_ = false, has_fresh_ = false, dead_reckoning_ = false;
  RobotState fresh_, predicted_;
  long missed_ = 0;
  // The dead reckoning's workspace: the torque beyond C dq + g, ddq, and M's factorization.
  Eigen::VectorXd applied_, acceleration_;
  Eigen::LLT<Eigen::MatrixXd> dynamics_;
  // Hand guiding on the model's estimate: the observer, its task, whether the motors applied g(q)
  // beyond the command (the interface adds it and the tree does not), and the motors' torque.
  std::optional<ForceObserver> observer_;
  std::shared_ptr<FrameTask> observed_;
  bool observer_adds_gravity_ = false;
  Eigen::VectorXd motor_torque_;
};

}  // namespace agonist
