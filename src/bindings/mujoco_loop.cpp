// agonist._sim: the Python binding of the compiled simulation loop (loop.hpp). It takes the
// MuJoCo model and data of the `mujoco` Python package by address, and the controller, tasks and
// exceptions of agonist._core (the same nanobind types).
#include <cstdint>
#include <memory>
#include <string>

#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "loop.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace {

using agonist::sim::Column;
using agonist::sim::Environment;
using agonist::sim::JointSpringDamper;
using agonist::sim::Loop;
using agonist::sim::RadialSpringDamper;
using agonist::sim::Rows;

const mjModel* model_at(std::uintptr_t address) { return reinterpret_cast<const mjModel*>(address); }
mjData* data_at(std::uintptr_t address) { return reinterpret_cast<mjData*>(address); }

/// The first `rows` rows of a column as a NumPy view of the loop's storage (no copy; the loop
/// stays alive while the view does).
nb::ndarray<nb::numpy, const double> view(const Column& column, Eigen::Index rows, nb::handle owner) {
  const std::size_t shape[2] = {static_cast<std::size_t>(rows),
                                static_cast<std::size_t>(column.values.cols())};
  return nb::ndarray<nb::numpy, const double>(column.values.data(), 2, shape, owner);
}

}  // namespace

NB_MODULE(_sim, m) {
  m.doc() = "The compiled simulation loop of agonist.sim.simulate (MuJoCo C API + the C++ control tree).";
  if (mj_version() != mjVERSION_HEADER)
    throw nb::import_error(("agonist._sim was built against MuJoCo " + std::to_string(mjVERSION_HEADER) +
                            " but libmujoco " + std::to_string(mj_version()) + " is loaded; reinstall agonist")
                               .c_str());
  nb::module_ core = nb::module_::import_("agonist._core");
  nb::object config_error = core.attr("ConfigError");
  nb::register_exception_translator(
      [](const std::exception_ptr& error, void* payload) {
        try {
          std::rethrow_exception(error);
        } catch (const agonist::ConfigError& e) {
          PyErr_SetString(static_cast<PyObject*>(payload), e.what());
        }
      },
      config_error.release().ptr());

  m.attr("MUJOCO_VERSION") = mjVERSION_HEADER;

  nb::class_<Environment>(m, "Environment",
                          "A force applied before every physics step, and the world's force sensor's reading of it.")
      .def(
          "apply",
          [](Environment& environment, std::uintptr_t model, std::uintptr_t data) {
            environment.apply(model_at(model), data_at(data));
          },
          "model_address"_a, "data_address"_a,
          "Adds the generalised force to qfrc_applied, at the kinematics of the last mj_step1 (or mj_forward).")
      .def(
          "reading",
          [](Environment& environment, std::uintptr_t model, std::uintptr_t data) {
            return environment.reading(model_at(model), data_at(data));
          },
          "model_address"_a, "data_address"_a, "The force sensor's value [N or N m].");

  nb::class_<JointSpringDamper, Environment>(m, "JointSpringDamper",
                                             "tau = -(K (theta - theta_c) + D dtheta) on one hinge (unilateral: "
                                             "only for theta > theta_c, only pushing); reads that torque [N m].")
      .def(
          "__init__",
          [](JointSpringDamper* self, std::uintptr_t model, int dof, int qpos, double stiffness, double damping,
             double contact_angle, bool unilateral) {
            new (self) JointSpringDamper(model_at(model), dof, qpos, stiffness, damping, contact_angle, unilateral);
          },
          "model_address"_a, "dof"_a, "qpos"_a, "stiffness"_a, "damping"_a, "contact_angle"_a, "unilateral"_a);

  nb::class_<RadialSpringDamper, Environment>(m, "RadialSpringDamper",
                                              "A point of a body pulled radially towards a vertical circle: "
                                              "-(K (r - R) + D dr/dt) r_hat; reads f_n = K (r - R) + D dr/dt [N].")
      .def(
          "__init__",
          [](RadialSpringDamper* self, std::uintptr_t model, int body, const Eigen::Vector3d& offset,
             const Eigen::Vector3d& center, double radius, double stiffness, double damping) {
            new (self) RadialSpringDamper(model_at(model), body, offset, center, radius, stiffness, damping);
          },
          "model_address"_a, "body"_a, "offset"_a, "center"_a, "radius"_a, "stiffness"_a, "damping"_a);

  nb::class_<Loop>(m, "Loop", "simulate()'s loop over a world's mjModel and mjData (which the caller keeps alive).")
      .def(
          "__init__",
          [](Loop* self, std::uintptr_t model, std::uintptr_t data, agonist::Controller& controller, double rate,
             int steps_per_tick, Eigen::Index ticks, Eigen::Index record_every) {
            new (self) Loop(model_at(model), data_at(data), controller, rate, steps_per_tick, ticks, record_every);
          },
          "model_address"_a, "data_address"_a, "controller"_a, "rate"_a, "steps_per_tick"_a, "ticks"_a,
          "record_every"_a = 1, nb::keep_alive<1, 4>(),
          "ticks control ticks at rate [Hz], the torque held over steps_per_tick mj_step calls, every "
          "record_every-th tick recorded.")
      .def(
          "schedule_frame",
          [](Loop& loop, std::shared_ptr<agonist::FrameTask> task, bool periodic, Rows position, Rows rotation,
             Rows velocity, Rows angular_velocity, Eigen::Index repeat_from, Eigen::Index first_tick) {
            loop.schedule(agonist::sim::FrameTargets{std::move(task), periodic, repeat_from, first_tick,
                                                     std::move(position), std::move(rotation), std::move(velocity),
                                                     std::move(angular_velocity)});
          },
          "task"_a, "periodic"_a, "position"_a, "rotation"_a, "velocity"_a, "angular_velocity"_a, "repeat_from"_a = 0,
          "first_tick"_a = 0,
          "Row k - first_tick of each part is set before tick k (periodic: past the last row, the rows from "
          "repeat_from again; one row: every tick; no rows: left alone).")
      .def(
          "schedule_joints",
          [](Loop& loop, std::shared_ptr<agonist::JointTask> task, bool periodic, Rows position, Rows velocity,
             Eigen::Index repeat_from, Eigen::Index first_tick) {
            loop.schedule(agonist::sim::JointTargets{std::move(task), periodic, repeat_from, first_tick,
                                                     std::move(position), std::move(velocity)});
          },
          "task"_a, "periodic"_a, "position"_a, "velocity"_a, "repeat_from"_a = 0, "first_tick"_a = 0)
      .def(
          "set_sensors",
          [](Loop& loop, Eigen::Index start, Eigen::Index delay, Rows position_noise, Rows velocity_noise,
             Eigen::VectorXd force_noise, std::vector<std::uint8_t> held) {
            loop.set_sensors(agonist::sim::SensorSchedule{start, delay, std::move(position_noise),
                                                          std::move(velocity_noise), std::move(force_noise),
                                                          std::move(held)});
          },
          "start"_a, "delay"_a, "position_noise"_a, "velocity_noise"_a, "force_noise"_a, "held"_a,
          "The sensors' draws for ticks [start, start + len(held)); run() stops where they end.")
      .def(
          "add_push",
          [](Loop& loop, int body, double start, double duration, const Eigen::Vector3d& force,
             const Eigen::Vector3d& torque) { loop.add_push({body, start, duration, force, torque}); },
          "body"_a, "start"_a, "duration"_a, "force"_a, "torque"_a)
      .def("add_environment", &Loop::add_environment, "environment"_a, "reads_force"_a,
           "A force before every physics step; the first with reads_force is the world's force sensor.")
      .def("set_obstacle_geoms", &Loop::set_obstacle_geoms, "geoms"_a)
      .def("continuous", &Loop::continuous,
           "Runs without an end from now on: the columns keep the last rows as a ring (tick k's row is "
           "(k / record_every) mod the rows); before the first tick, with periodic or one-row schedules only.")
      .def("clear_targets", &Loop::clear_targets, "Drops every target schedule: the tasks keep their last targets.")
      .def("run", &Loop::run, "count"_a, nb::call_guard<nb::gil_scoped_release>(),
           "Runs up to count more ticks (without the GIL: other Python threads run meanwhile); returns the ticks "
           "completed in all.")
      .def_prop_ro("completed", &Loop::completed)
      .def_prop_ro("recorded", &Loop::recorded, "The rows recorded so far.")
      .def_prop_ro("ticks", &Loop::ticks)
      .def_prop_ro("is_continuous", &Loop::is_continuous)
      .def(
          "columns",
          [](nb::handle self) {
            nb::dict columns;
            const Loop& loop = nb::cast<const Loop&>(self);
            for (const Column& column : loop.columns())
              if (column.values.cols() > 0) columns[column.name.c_str()] = view(column, loop.recorded(), self);
            return columns;
          },
          "Every column the run records (recorded rows x width), views of the loop's storage.");
}
