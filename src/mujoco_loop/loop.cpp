// agonist._sim: the compiled simulation loop (see loop.hpp). Every step mirrors
// agonist/sim/loop.py line for line, in the same order, on the same MuJoCo functions.
#include "loop.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace agonist::sim {

namespace {

using RowMajor3d = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

/// The row of a schedule for tick k: its only row when it has one; else row i = k - first_tick
/// (row 0 before first_tick), and past the last row of a periodic one the rows from repeat_from
/// again, in turn.
template <class Targets>
Eigen::Map<const Eigen::VectorXd> scheduled(const Rows& rows, const Targets& targets, Eigen::Index k) {
  const Eigen::Index count = rows.rows(), i = std::max<Eigen::Index>(0, k - targets.first_tick);
  Eigen::Index row = i;
  if (count == 1) {
    row = 0;
  } else if (targets.periodic && i >= count) {
    row = targets.repeat_from + (i - targets.repeat_from) % (count - targets.repeat_from);
  }
  return {rows.data() + row * rows.cols(), rows.cols()};
}

}  // namespace

Loop::Loop(const mjModel* model, mjData* data, Controller& controller, double rate, int steps_per_tick,
           Eigen::Index ticks, Eigen::Index record_every)
    : model_(model),
      data_(data),
      controller_(controller),
      rate_(rate),
      steps_(steps_per_tick),
      ticks_(ticks),
      record_every_(record_every) {
  if (model_ == nullptr || data_ == nullptr) throw ConfigError("sim.Loop: model and data must not be null");
  if (!(std::isfinite(rate) && rate > 0)) detail::throw_config_error("sim.Loop", "rate", "finite and > 0 Hz", rate);
  if (steps_per_tick < 1) detail::throw_config_error("sim.Loop", "steps_per_tick", ">= 1", steps_per_tick);
  if (ticks < 1) detail::throw_config_error("sim.Loop", "ticks", ">= 1", static_cast<double>(ticks));
  if (record_every < 1)
    detail::throw_config_error("sim.Loop", "record_every", ">= 1 tick", static_cast<double>(record_every));
  const RobotModel& robot = controller_.model();
  if (robot.nq() != model_->nq) detail::throw_size_error("sim.Loop", "the world's nq", robot.nq(), model_->nq);
  if (robot.nv() != model_->nv) detail::throw_size_error("sim.Loop", "the world's nv", robot.nv(), model_->nv);
  if (model_->nu != model_->nv)
    detail::throw_size_error("sim.Loop", "the world's actuators (one per joint)", model_->nv, model_->nu);
  const Eigen::Index nq = model_->nq, nv = model_->nv, nu = model_->nu;
  const std::pair<const char*, Eigen::Index> layout[column_count] = {
      {"time", 1},           {"q", nq},
      {"dq", nv},            {"q_measured", nq},
      {"dq_measured", nv},   {"torque_command", nv},
      {"force_reading", 0},  {"force_measured", 0},
      {"_telemetry", controller_.telemetry().size()},
      {"energy_controller", 1},
      {"work_external", 1},  {"energy_kinetic", 1},
      {"energy_potential", 1}, {"torque_applied", nu},
      {"torque_joint", nv},  {"contact_force", 1},
      {"contact_point", 3},  {"push_force", 3}};
  const Eigen::Index rows = (ticks + record_every - 1) / record_every;
  for (const auto& [name, width] : layout)
    columns_.push_back({name, Rows::Constant(rows, width, std::numeric_limits<double>::quiet_NaN())});
  state_.q.resize(nq);
  state_.dq.resize(nv);
  history_.resize(1, nq + nv);
  velocity_before_.resize(nv);
}

void Loop::check_rows(const Rows& rows, Eigen::Index width, bool periodic, Eigen::Index repeat_from, const char* owner,
                      const char* field) const {
  if (rows.size() == 0) return;
  if (rows.cols() != width) detail::throw_size_error(owner, std::string(field) + " columns", width, rows.cols());
  if (rows.rows() > 1 && (repeat_from < 0 || repeat_from >= rows.rows()))
    detail::throw_config_error(owner, "repeat_from", "a row of the schedule", static_cast<double>(repeat_from));
  if (!periodic && rows.rows() != 1 && rows.rows() < ticks_)
    detail::throw_size_error(owner, std::string(field) + " rows (1 or one per tick)", ticks_, rows.rows());
}

void Loop::schedule(FrameTargets targets) {
  if (!targets.task) throw ConfigError("sim.Loop.schedule: task must not be null");
  const char* owner = "sim.Loop.schedule";
  if (targets.first_tick < 0)
    detail::throw_config_error(owner, "first_tick", ">= 0", static_cast<double>(targets.first_tick));
  const Eigen::Index from = targets.repeat_from;
  check_rows(targets.position, 3, targets.periodic, from, owner, "position");
  check_rows(targets.rotation, 9, targets.periodic, from, owner, "rotation");
  check_rows(targets.velocity, 3, targets.periodic, from, owner, "velocity");
  check_rows(targets.angular_velocity, 3, targets.periodic, from, owner, "angular_velocity");
  frame_targets_.push_back(std::move(targets));
}

void Loop::schedule(JointTargets targets) {
  if (!targets.task) throw ConfigError("sim.Loop.schedule: task must not be null");
  const Eigen::Index joints = targets.task->rows();
  if (targets.first_tick < 0)
    detail::throw_config_error("sim.Loop.schedule", "first_tick", ">= 0", static_cast<double>(targets.first_tick));
  check_rows(targets.position, joints, targets.periodic, targets.repeat_from, "sim.Loop.schedule", "position");
  check_rows(targets.velocity, joints, targets.periodic, targets.repeat_from, "sim.Loop.schedule", "velocity");
  joint_targets_.push_back(std::move(targets));
}

void Loop::set_sensors(SensorSchedule sensors) {
  const char* owner = "sim.Loop.set_sensors";
  const auto count = static_cast<Eigen::Index>(sensors.held.size());
  if (sensors.delay < 0) detail::throw_config_error(owner, "delay", ">= 0 ticks", static_cast<double>(sensors.delay));
  if (completed_ > 0 && sensors.delay != sensors_.delay)
    detail::throw_config_error(owner, "delay", "the run's delay", static_cast<double>(sensors.delay));
  if (sensors.start != completed_)
    detail::throw_config_error(owner, "start", "the next tick", static_cast<double>(sensors.start));
  if (count < 1) detail::throw_config_error(owner, "held entries", ">= 1", static_cast<double>(count));
  if (sensors.position_noise.size() > 0 &&
      (sensors.position_noise.rows() != count || sensors.position_noise.cols() != model_->nq))
    detail::throw_size_error(owner, "position_noise entries", count * model_->nq, sensors.position_noise.size());
  if (sensors.velocity_noise.size() > 0 &&
      (sensors.velocity_noise.rows() != count || sensors.velocity_noise.cols() != model_->nv))
    detail::throw_size_error(owner, "velocity_noise entries", count * model_->nv, sensors.velocity_noise.size());
  if (sensors.force_noise.size() > 0 && sensors.force_noise.size() != count)
    detail::throw_size_error(owner, "force_noise entries", count, sensors.force_noise.size());
  sensors_ = std::move(sensors);
  history_.resize(sensors_.delay + 1, history_.cols());
}

void Loop::add_push(const Push& push) {
  if (push.body < 0 || push.body >= model_->nbody)
    detail::throw_config_error("sim.Loop.add_push", "body", "a body id of the world", push.body);
  const double now = data_->time;  // a push that has ended acts no more: a long run keeps only the rest
  pushes_.erase(std::remove_if(pushes_.begin(), pushes_.end(),
                               [now](const Push& old) { return old.start + old.duration <= now; }),
                pushes_.end());
  pushes_.push_back(push);
}

void Loop::add_environment(std::shared_ptr<Environment> environment, bool reads_force) {
  const char* owner = "sim.Loop.add_environment";
  if (!environment) throw ConfigError(std::string(owner) + ": environment must not be null");
  if (completed_ > 0) throw ConfigError(std::string(owner) + ": the run has started");
  if (reads_force && force_sensor_ == nullptr) {
    force_sensor_ = environment.get();
    const Eigen::Index rows = columns_[time].values.rows();
    for (ColumnId column : {force_reading, force_measured})
      columns_[column].values = Rows::Constant(rows, 1, std::numeric_limits<double>::quiet_NaN());
    history_.resize(history_.rows(), model_->nq + model_->nv + 1);
  }
  environments_.push_back(std::move(environment));
}

void Loop::set_obstacle_geoms(std::vector<int> geoms) { obstacle_geoms_ = std::move(geoms); }

void Loop::continuous() {
  if (completed_ > 0) throw ConfigError("sim.Loop.continuous: the run has started");
  const auto bounded = [](const Rows& rows, bool periodic) { return rows.rows() > 1 && !periodic; };
  for (const FrameTargets& targets : frame_targets_)
    if (bounded(targets.position, targets.periodic) || bounded(targets.rotation, targets.periodic) ||
        bounded(targets.velocity, targets.periodic) || bounded(targets.angular_velocity, targets.periodic))
      throw ConfigError("sim.Loop.continuous: a frame schedule of many rows must be periodic");
  for (const JointTargets& targets : joint_targets_)
    if (bounded(targets.position, targets.periodic) || bounded(targets.velocity, targets.periodic))
      throw ConfigError("sim.Loop.continuous: a joint schedule of many rows must be periodic");
  ring_rows_ = columns_[time].values.rows();
  ticks_ = std::numeric_limits<Eigen::Index>::max();
}

void Loop::clear_targets() noexcept {
  frame_targets_.clear();
  joint_targets_.clear();
}

Eigen::Index Loop::recorded() const noexcept {
  const Eigen::Index rows = (completed_ + record_every_ - 1) / record_every_;
  return ring_rows_ > 0 ? std::min(rows, ring_rows_) : rows;
}

Eigen::Index Loop::run(Eigen::Index count) {
  Eigen::Index last = std::min(ticks_, completed_ + std::max<Eigen::Index>(count, 0));
  if (!sensors_.held.empty()) last = std::min(last, sensors_.start + static_cast<Eigen::Index>(sensors_.held.size()));
  while (completed_ < last) {
    tick(completed_);
    ++completed_;
    const FaultReason reason = controller_.fault();
    if (reason == FaultReason::missing_target || reason == FaultReason::missing_reading) break;
  }
  return completed_;
}

Eigen::Map<Eigen::VectorXd> Loop::row(ColumnId column, Eigen::Index row) {
  Rows& values = columns_[column].values;
  return {values.data() + row * values.cols(), values.cols()};
}

void Loop::read_sensors(Eigen::Index k) {
  const Eigen::Index nq = model_->nq, nv = model_->nv, slots = history_.rows();
  history_.row(k % slots).head(nq) = Eigen::Map<const Eigen::RowVectorXd>(data_->qpos, nq);
  history_.row(k % slots).segment(nq, nv) = Eigen::Map<const Eigen::RowVectorXd>(data_->qvel, nv);
  if (force_sensor_ != nullptr) history_(k % slots, nq + nv) = force_;
  const Eigen::Index drawn = k - sensors_.start;  // the row of this tick's draws
  if (k > 0 && !sensors_.held.empty() && sensors_.held[static_cast<std::size_t>(drawn)] != 0) return;
  const auto sample = history_.row(std::max<Eigen::Index>(0, k - sensors_.delay) % slots);
  state_.sequence += 1;
  state_.q = sample.head(nq).transpose();
  state_.dq = sample.segment(nq, nv).transpose();
  if (sensors_.position_noise.size() > 0) state_.q += sensors_.position_noise.row(drawn).transpose();
  if (sensors_.velocity_noise.size() > 0) state_.dq += sensors_.velocity_noise.row(drawn).transpose();
  if (force_sensor_ != nullptr) {
    state_.has_force = true;
    state_.force = sample(nq + nv);
    if (sensors_.force_noise.size() > 0) state_.force += sensors_.force_noise(drawn);
  }
}

void Loop::set_targets(Eigen::Index k) {
  for (FrameTargets& targets : frame_targets_) {
    FrameTask& task = *targets.task;
    if (targets.position.size() > 0) task.set_target_position(scheduled(targets.position, targets, k));
    if (targets.rotation.size() > 0)
      task.set_target_rotation(Eigen::Map<const RowMajor3d>(scheduled(targets.rotation, targets, k).data()));
    if (targets.velocity.size() > 0 || targets.angular_velocity.size() > 0) {
      const Eigen::Vector3d linear = targets.velocity.size() > 0
                                         ? Eigen::Vector3d(scheduled(targets.velocity, targets, k))
                                         : Eigen::Vector3d(task.target_twist().head<3>());
      const Eigen::Vector3d angular = targets.angular_velocity.size() > 0
                                          ? Eigen::Vector3d(scheduled(targets.angular_velocity, targets, k))
                                          : Eigen::Vector3d(task.target_twist().tail<3>());
      task.set_target_velocity(linear, angular);
    }
  }
  for (JointTargets& targets : joint_targets_) {
    if (targets.position.size() > 0) targets.task->set_target(scheduled(targets.position, targets, k));
    if (targets.velocity.size() > 0)
      targets.task->set_target_velocity(scheduled(targets.velocity, targets, k));
  }
}

Eigen::Vector3d Loop::apply_pushes() {
  Eigen::Vector3d total = Eigen::Vector3d::Zero();
  for (const Push& push : pushes_) {
    if (push.start <= data_->time && data_->time < push.start + push.duration) {
      mj_applyFT(model_, data_, push.force.data(), push.torque.data(), data_->xipos + 3 * push.body, push.body,
                 data_->qfrc_applied);
      total += push.force;
    }
  }
  return total;
}

void Loop::record_first_step(Eigen::Index r, const Eigen::Vector3d& push_total) {
  row(energy_kinetic, r)[0] = data_->energy[1];
  row(energy_potential, r)[0] = data_->energy[0];
  row(torque_applied, r) = Eigen::Map<const Eigen::VectorXd>(data_->actuator_force, model_->nu);
  row(torque_joint, r) = Eigen::Map<const Eigen::VectorXd>(data_->qfrc_actuator, model_->nv);
  double total = 0.0;
  Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
  if (!obstacle_geoms_.empty()) {
    mjtNum force[6];
    for (int i = 0; i < data_->ncon; ++i) {
      const mjContact& contact = data_->contact[i];
      bool obstacle = false;
      for (int geom : obstacle_geoms_) obstacle = obstacle || contact.geom[0] == geom || contact.geom[1] == geom;
      if (!obstacle) continue;
      mj_contactForce(model_, data_, i, force);
      const double normal = std::abs(force[0]);
      total += normal;
      weighted += normal * Eigen::Map<const Eigen::Vector3d>(contact.pos);
    }
  }
  row(contact_force, r)[0] = total;
  row(contact_point, r) = total > 0 ? Eigen::Vector3d(weighted / total)
                                    : Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  row(push_force, r) = push_total;
}

void Loop::tick(Eigen::Index k) {
  const Eigen::Index nv = model_->nv;
  const bool recorded = k % record_every_ == 0;
  const Eigen::Index r = ring_rows_ > 0 ? (k / record_every_) % ring_rows_ : k / record_every_;
  if (recorded) {
    row(time, r)[0] = static_cast<double>(k) / rate_;
    row(q, r) = Eigen::Map<const Eigen::VectorXd>(data_->qpos, model_->nq);
    row(dq, r) = Eigen::Map<const Eigen::VectorXd>(data_->qvel, nv);
  }
  const bool fresh_kinematics = !environments_.empty();  // their forces need this step's kinematics
  if (fresh_kinematics) mj_step1(model_, data_);
  if (force_sensor_ != nullptr) force_ = force_sensor_->reading(model_, data_);
  read_sensors(k);
  set_targets(k);
  const Eigen::VectorXd& torque = controller_.torque(state_);
  Eigen::Map<Eigen::VectorXd>(data_->ctrl, model_->nu) = torque;
  const OutputStage* stage = controller_.output_stage();
  if (!braked_ && stage != nullptr && stage->safe_phase() == SafePhase::released) {
    braked_ = true;
    locked_q_ = Eigen::Map<const Eigen::VectorXd>(data_->qpos, model_->nq);
  }
  if (recorded) {
    row(q_measured, r) = state_.q;
    row(dq_measured, r) = state_.dq;
    row(torque_command, r) = torque;
    if (force_sensor_ != nullptr) {
      row(force_reading, r)[0] = force_;
      row(force_measured, r)[0] = state_.force;
    }
    row(telemetry, r) = controller_.telemetry();
    row(energy_controller, r)[0] = controller_.stored_energy();
    row(work_external, r)[0] = external_work_;
  }
  const bool applies_forces = !pushes_.empty() || fresh_kinematics;
  Eigen::Vector3d push_total = Eigen::Vector3d::Zero();
  for (int step = 0; step < steps_; ++step) {
    if (fresh_kinematics && step > 0) mj_step1(model_, data_);
    if (applies_forces) {
      mju_zero(data_->qfrc_applied, model_->nv);
      push_total = apply_pushes();
      for (const auto& environment : environments_) environment->apply(model_, data_);
    }
    velocity_before_ = Eigen::Map<const Eigen::VectorXd>(data_->qvel, nv);
    if (fresh_kinematics) {
      mj_step2(model_, data_);
    } else {
      mj_step(model_, data_);
    }
    if (applies_forces || data_->nefc) {
      velocity_before_ += Eigen::Map<const Eigen::VectorXd>(data_->qvel, nv);
      double power = data_->nefc ? Eigen::Map<const Eigen::VectorXd>(data_->qfrc_constraint, nv).dot(velocity_before_) : 0.0;
      if (applies_forces) power += Eigen::Map<const Eigen::VectorXd>(data_->qfrc_applied, nv).dot(velocity_before_);
      external_work_ += 0.5 * model_->opt.timestep * power;
    }
    if (braked_) {  // the interface's brakes: the joints stay where they were when released
      Eigen::Map<Eigen::VectorXd>(data_->qpos, model_->nq) = locked_q_;
      mju_zero(data_->qvel, nv);
    }
    if (step == 0 && recorded) record_first_step(r, push_total);
  }
}

}  // namespace agonist::sim
