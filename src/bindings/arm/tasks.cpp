// agonist._core: the bindings of include/agonist/arm/tasks.hpp and external_task.hpp: the control
// tree's node protocol and its tasks. The Python control layer subclasses these.
#include <nanobind/stl/pair.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/trampoline.h>

#include "agonist/arm/external_task.hpp"
#include "agonist/arm/tasks.hpp"
#include "common.hpp"

namespace agonist::bindings {

namespace {

/// ExternalTask.evaluate() overridden in Python.
struct PythonTaskTrampoline : ExternalTask {
  NB_TRAMPOLINE(ExternalTask, 1);
  std::pair<MatrixX, VectorX> evaluate() override { NB_OVERRIDE_PURE(evaluate); }
};

}  // namespace

void bind_tasks(nb::module_& m) {
  nb::enum_<FrameAxis>(m, "FrameAxis", "A coordinate of a frame task, world-aligned.")
      .value("x", FrameAxis::x).value("y", FrameAxis::y).value("z", FrameAxis::z)
      .value("rx", FrameAxis::rx).value("ry", FrameAxis::ry).value("rz", FrameAxis::rz);

  nb::class_<Node>(m, "Node", "A node of the control tree (a task or a composition).")
      .def_prop_ro("name", &Node::name)
      .def_prop_ro("nv", &Node::joints, "The number of joints its torque spans.")
      .def_prop_ro("fault_reason", &Node::fault, "The first fault of this node or its parts.")
      .def_prop_ro("stored_energy", &Node::stored_energy, "The storage of its laws at the last tick [J].")
      .def_prop_ro("compensates_gravity", &Node::compensates_gravity)
      .def("reset", &Node::reset, "Forgets the laws' state and clears faults.")
      .def("last_torque", [](const Node& node) { return VectorX(node.torque()); },
           "This node's torque at the last tick [N m].")
      .def("own_telemetry", [](const Node& node) {
             nb::list layout;
             Eigen::Index size = 0;
             for (const TelemetryField& field : node.telemetry_fields()) {
               layout.append(nb::make_tuple(field.name, size, field.size, field.boolean, field.scalar));
               size += field.size;
             }
             VectorX values = VectorX::Zero(size);
             node.write_telemetry(values.data());
             return nb::make_tuple(layout, values);
           }, "(layout, values) of this node's own telemetry at the last tick (a copy).")
      .def("tick", [](Node& node, const RobotModel& model, std::optional<double> force) {
             node.update(TickContext{model, force.value_or(0.0), force.has_value()});
             return VectorX(node.torque());
           }, "model"_a, "force"_a = nb::none(),
           "Ticks this node alone on the model's current state (after model.update) and returns its\n"
           "torque [N m]; a Controller does this for a whole tree, with the fault checks.");

  nb::class_<Task, Node>(m, "Task", "A node with a Jacobian: its torque is J^T h.")
      .def_prop_ro("rows", &Task::rows, "The number of controlled coordinates.")
      .def("jacobian", [](const Task& task) { return MatrixX(task.jacobian()); }, "J of the last tick (rows x nv).")
      .def("set_governor", [](Task& task, double period, const VectorX& release_speed) {
             task.set_governor(period, release_speed);
           }, "period"_a, "release_speed"_a,
           "Turns on the reference governor (docs/theory.md): control period T [s], release speed v_gov\n"
           "per row [m/s or rad/s] (inf: that row is not governed). The target the law sees is released\n"
           "towards the commanded one by at most (|v_d| + v_gov) T per tick and row, from the measured\n"
           "pose on the first tick after a reset.");

  nb::class_<ExternalTask, Task, PythonTaskTrampoline>(m, "PythonTask",
                                                       "The base of a task written in Python (see agonist.control.Task).")
      .def(nb::init<std::string, Eigen::Index, Eigen::Index>(), "name"_a, "rows"_a, "nv"_a);

  nb::class_<detail::LawTask, Task>(m, "LawTask", "A task driven by a core law.")
      .def("error", [](const detail::LawTask& task) { return VectorX(task.error()); }, "e = x_d - x of the last tick.")
      .def_prop_ro("reference_power", &detail::LawTask::reference_power, "h . v_d [W] of the last tick.");

  nb::class_<FrameTask, detail::LawTask>(m, "FrameTask", "A law on a frame's (or a point's) coordinates.")
      .def(nb::init<const RobotModel&, const std::string&, std::shared_ptr<Fic>, const std::vector<FrameAxis>&,
                    const Vector3d&, OrientationError, std::string>(),
           "model"_a, "frame"_a, "law"_a, "axes"_a, "offset"_a, "orientation"_a, "name"_a)
      .def(nb::init<const RobotModel&, const std::string&, std::shared_ptr<Impedance>, const std::vector<FrameAxis>&,
                    const Vector3d&, OrientationError, std::string>(),
           "model"_a, "frame"_a, "law"_a, "axes"_a, "offset"_a, "orientation"_a, "name"_a)
      .def("set_target_position", &FrameTask::set_target_position, "position"_a)
      .def("set_target_rotation", &FrameTask::set_target_rotation, "rotation"_a)
      .def("set_target_velocity", &FrameTask::set_target_velocity, "linear"_a, "angular"_a)
      .def("set_axis_target", &FrameTask::set_axis_target, "axis"_a, "value"_a, "velocity"_a)
      .def_prop_ro("target_position", [](const FrameTask& t) -> std::optional<Vector3d> {
             if (!t.has_target_position()) return std::nullopt;
             return t.target_position();
           })
      .def_prop_ro("target_rotation", [](const FrameTask& t) -> std::optional<Matrix3d> {
             if (!t.has_target_rotation()) return std::nullopt;
             return t.target_rotation();
           })
      .def_prop_ro("target_velocity", [](const FrameTask& t) { return Vector6d(t.target_twist()); },
                   "[v_d; w_d] in [m/s; rad/s].")
      .def("measured_position", [](const FrameTask& t) { return Vector3d(t.position()); },
           "The controlled point's position at the last tick [m].")
      .def_prop_ro("governed_position", [](const FrameTask& t) { return Vector3d(t.governed_position()); },
                   "The target position the law saw at the last tick [m] (the commanded one, projected out of\n"
                   "the target's zones, without a governor).")
      .def_prop_ro("governor_active", &FrameTask::governor_active,
                   "Whether the governor held the target back at the last tick.")
      .def("set_target_zones", &FrameTask::set_target_zones, "zones"_a, "margin"_a, "hysteresis"_a,
           "blend"_a = 0.0,
           "Projects the target out of keep-out zones and into keep-in ones by margin [m], a face held\n"
           "with hysteresis [m], the margin met over blend [m] (0 <= blend <= margin; 0: a hard\n"
           "projection, whose velocity turns a corner at the margin), before the governor; an empty\n"
           "list turns it off.")
      .def_prop_ro("target_projection_active", [](const FrameTask& t) {
             return t.target_projection() != nullptr && t.target_projection()->active();
           }, "Whether the zones moved the target at the last tick.")
      .def_prop_ro("frame_index", &FrameTask::frame)
      .def("set_admittance", [](FrameTask& t, const Admittance& admittance) { t.set_admittance(admittance.options()); },
           "admittance"_a,
           "Hand guiding: the interaction force moves the target position through a copy of `admittance`\n"
           "(its options), after the zones' projection and before the governor. Set it before the controller\n"
           "is built, for its telemetry.")
      .def("set_interaction_force", [](FrameTask& t, const Eigen::Vector3d& force) { t.set_interaction_force(force); },
           "force"_a, "The force [N] (world) the hand applies to the controlled point, read at the next tick.")
      .def_prop_ro("interaction_force", [](const FrameTask& t) { return Eigen::Vector3d(t.interaction_force()); },
                   "[N].")
      .def_prop_ro("admittance", [](const FrameTask& t) -> std::optional<Admittance> {
             if (t.admittance() == nullptr) return std::nullopt;
             return *t.admittance();
           }, "A copy of the task's admittance (its state at the last tick), or None without hand guiding.");

  nb::class_<JointTask, detail::LawTask>(m, "JointTask", "A law on joint coordinates.")
      .def(nb::init<const RobotModel&, std::shared_ptr<Fic>, const std::vector<Eigen::Index>&, std::string>(),
           "model"_a, "law"_a, "joints"_a, "name"_a)
      .def(nb::init<const RobotModel&, std::shared_ptr<Impedance>, const std::vector<Eigen::Index>&, std::string>(),
           "model"_a, "law"_a, "joints"_a, "name"_a)
      .def("set_target_position", &JointTask::set_target, "position"_a)
      .def("set_target_velocity", &JointTask::set_target_velocity, "velocity"_a)
      .def("set_axis_target", &JointTask::set_axis_target, "axis"_a, "value"_a, "velocity"_a)
      .def_prop_ro("target_position", [](const JointTask& t) -> std::optional<VectorX> {
             if (!t.has_target()) return std::nullopt;
             return t.target();
           })
      .def_prop_ro("target_velocity", [](const JointTask& t) { return VectorX(t.target_velocity()); })
      .def_prop_ro("governed_target", [](const JointTask& t) { return VectorX(t.governed_target()); },
                   "The joint target the law saw at the last tick [rad].")
      .def_prop_ro("governor_active", &JointTask::governor_active);
}

}  // namespace agonist::bindings
