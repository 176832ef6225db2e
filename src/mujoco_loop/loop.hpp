// agonist._sim: the simulation loop of agonist.sim.simulate compiled, on MuJoCo's C API and the
// C++ control tree: per control tick the readings, the scheduled targets, one Controller::torque
// call, the zero-order hold over the physics steps with the pushes, and one row of every trace
// column. With environments (environments.hpp) it refreshes the kinematics before each physics
// step, applies their forces and reads the world's force sensor. When the output stage releases the
// arm (SafePhase::released) the joints are locked where they are, as a real arm's brakes would. It runs the same functions in
// the same order as the Python loop, so both give the same trace to the last bit; the Python loop
// remains for what only Python can do (environments and tasks written in Python, before_tick
// callables).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <mujoco/mujoco.h>

#include "agonist/arm/controller.hpp"
#include "environments.hpp"

namespace agonist::sim {

/// Rows of doubles, one per control tick.
using Rows = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// The targets of a frame task along the run: row k is set before tick k (row k mod the rows
/// when periodic). An empty part keeps the task's value; a part with one row is set to that row
/// on every tick.
struct FrameTargets {
  std::shared_ptr<FrameTask> task;
  bool periodic = false;
  Eigen::Index repeat_from = 0;  ///< periodic: past the last row, the rows from this one repeat (a lead-in, a cycle)
  Eigen::Index first_tick = 0;   ///< the tick that takes row 0 (the ticks before it take row 0 too)
  Rows position;          ///< p_d [m], 3 columns
  Rows rotation;          ///< R_d, 9 columns (row-major 3 x 3)
  Rows velocity;          ///< v_d [m/s], 3 columns
  Rows angular_velocity;  ///< w_d [rad/s], 3 columns
};

/// The targets of a joint task along the run, as FrameTargets.
struct JointTargets {
  std::shared_ptr<JointTask> task;
  bool periodic = false;
  Eigen::Index repeat_from = 0;  ///< as FrameTargets::repeat_from
  Eigen::Index first_tick = 0;   ///< as FrameTargets::first_tick
  Rows position;  ///< q_0 [rad], one column per controlled joint
  Rows velocity;  ///< dq_0 [rad/s]
};

/// What the sensors deliver over ticks [start, start + held.size()), drawn beforehand
/// (agonist.sim.SensorModel.schedule): on tick k the state of `delay` ticks ago plus row
/// k - start of the noise, or on a held tick the last delivery again. With no schedule the
/// sensors are ideal.
struct SensorSchedule {
  Eigen::Index start = 0;
  Eigen::Index delay = 0;
  Rows position_noise;             ///< [rad], one row per tick, or empty for none
  Rows velocity_noise;             ///< [rad/s], one row per tick, or empty for none
  Eigen::VectorXd force_noise;     ///< [N or N m] on the force reading, one per tick, or empty for none
  std::vector<std::uint8_t> held;  ///< one per tick
};

/// A constant world wrench at a body's centre of mass during [start, start + duration) [s].
struct Push {
  int body = -1;
  double start = 0.0;
  double duration = 0.0;
  Eigen::Vector3d force = Eigen::Vector3d::Zero();   ///< [N]
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();  ///< [N m]
};

/// One column of the trace: `width` doubles per recorded tick.
struct Column {
  std::string name;
  Rows values;
};

/// The compiled loop over a MuJoCo model and data that the caller owns (and keeps alive).
class Loop {
 public:
  /// `ticks` control ticks at `rate` [Hz], the torque held over `steps_per_tick` mj_step calls,
  /// every `record_every`-th tick recorded (from tick 0). The data must be reset to the start
  /// state, with MuJoCo's energy computation on.
  Loop(const mjModel* model, mjData* data, Controller& controller, double rate, int steps_per_tick,
       Eigen::Index ticks, Eigen::Index record_every = 1);

  void schedule(FrameTargets targets);
  void schedule(JointTargets targets);
  /// The sensors' draws for the next ticks; run() stops where they end.
  void set_sensors(SensorSchedule sensors);
  void add_push(const Push& push);
  /// A force applied before every physics step; the first added with `reads_force` is the
  /// world's force sensor, which the controller gets (RobotState::force) and the trace records
  /// (force_reading, the true value; force_measured, what the sensors delivered). Before run().
  void add_environment(std::shared_ptr<Environment> environment, bool reads_force);
  /// The geoms whose contacts count as the obstacle's (contact_force, contact_point).
  void set_obstacle_geoms(std::vector<int> geoms);
  /// Runs without an end from now on: the columns become a ring that keeps the last rows (tick
  /// k's row is (k / record_every) mod the rows), and the time column tells them apart. Before
  /// the first tick only; a schedule must then be periodic or of one row.
  void continuous();
  /// Drops every target schedule: the tasks keep the targets last set.
  void clear_targets() noexcept;

  /// Runs up to `count` more ticks and returns the ticks completed in all. It stops early after
  /// a tick whose controller latched a configuration error (a task without a target, a missing
  /// reading), which the caller reports.
  Eigen::Index run(Eigen::Index count);

  Eigen::Index completed() const noexcept { return completed_; }
  /// The rows recorded so far.
  Eigen::Index recorded() const noexcept;
  bool is_continuous() const noexcept { return ring_rows_ > 0; }
  Eigen::Index ticks() const noexcept { return ticks_; }
  const std::vector<Column>& columns() const noexcept { return columns_; }

 private:
  enum ColumnId : std::size_t {
    time, q, dq, q_measured, dq_measured, torque_command, force_reading, force_measured, telemetry, energy_controller, work_external,
    energy_kinetic, energy_potential, torque_applied, torque_joint, contact_force, contact_point, push_force,
    column_count
  };

  void tick(Eigen::Index k);
  void read_sensors(Eigen::Index k);
  void set_targets(Eigen::Index k);
  Eigen::Vector3d apply_pushes();
  void record_first_step(Eigen::Index row, const Eigen::Vector3d& push_total);
  Eigen::Map<Eigen::VectorXd> row(ColumnId column, Eigen::Index row);
  void check_rows(const Rows& rows, Eigen::Index width, bool periodic, Eigen::Index repeat_from, const char* owner,
                  const char* field) const;

  const mjModel* model_;
  mjData* data_;
  Controller& controller_;
  double rate_;
  int steps_;
  Eigen::Index ticks_;
  Eigen::Index record_every_;
  Eigen::Index completed_ = 0;
  std::vector<FrameTargets> frame_targets_;
  std::vector<JointTargets> joint_targets_;
  SensorSchedule sensors_;
  std::vector<Push> pushes_;
  std::vector<std::shared_ptr<Environment>> environments_;
  Environment* force_sensor_ = nullptr;
  double force_ = 0.0;  ///< this tick's true force reading
  std::vector<int> obstacle_geoms_;
  std::vector<Column> columns_;
  RobotState state_;
  /// The true q, dq (and force reading) of the last delay + 1 ticks, tick k in row k mod (delay + 1).
  Rows history_;
  Eigen::VectorXd velocity_before_;
  double external_work_ = 0.0;
  /// The interface's brakes: engaged from the tick the output stage released the arm, they hold
  /// the joints at locked_q_ after every physics step.
  Eigen::Index ring_rows_ = 0;  ///< continuous(): the recorded rows the ring wraps at; 0 for a run with an end
  bool braked_ = false;
  Eigen::VectorXd locked_q_;
};

}  // namespace agonist::sim
