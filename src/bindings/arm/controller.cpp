// agonist._core: the bindings of include/agonist/arm/controller.hpp: the per-tick root of a tree.
#include <cstdint>
#include <memory>

#include <nanobind/stl/shared_ptr.h>

#include "agonist/arm/controller.hpp"
#include "common.hpp"

namespace agonist::bindings {

namespace {

/// A read-only NumPy view of a vector owned by `owner` (no copy).
nb::ndarray<nb::numpy, const double> view(const Eigen::VectorXd& vector, nb::handle owner) {
  const std::size_t shape[1] = {static_cast<std::size_t>(vector.size())};
  return nb::ndarray<nb::numpy, const double>(vector.data(), 1, shape, owner);
}

RobotState make_state(const VectorRef& q, const VectorRef& dq, std::optional<double> force, std::uint64_t sequence) {
  RobotState state;
  state.q = q;
  state.dq = dq;
  state.has_force = force.has_value();
  state.force = force.value_or(0.0);
  state.sequence = sequence;
  return state;
}

}  // namespace

void bind_controller(nb::module_& m) {
  nb::class_<Controller>(m, "Controller",
                         "The per-tick root over a tree: torque(q, dq, force, sequence) updates the model,\n"
                         "ticks the tree and returns the torque [N m], or the safe output (g(q) of the last\n"
                         "good tick when the tree compensates gravity, else 0) with a latched fault_reason.")
      .def(nb::init<std::shared_ptr<RobotModel>, NodePtr>(), "model"_a, "root"_a)
      .def("__init__", [](Controller* self, std::shared_ptr<RobotModel> model, NodePtr root, const OutputStage& stage,
                          bool predict_lost_states) {
             new (self) Controller(std::move(model), std::move(root), stage.options(), predict_lost_states);
           }, "model"_a, "root"_a, "output_stage"_a, "predict_lost_states"_a = true,
           "A controller whose output goes through a new output stage with the options of `output_stage`;\n"
           "with predict_lost_states a repeated state sequence is replaced by the prediction from the last\n"
           "fresh state (q + dq T per missed tick).")
      .def_static("_borrowing", [](std::shared_ptr<RobotModel> model, Node& root) {
             return Controller(std::move(model), NodePtr(NodePtr(), &root));
           }, "model"_a, "root"_a,
           "A controller that does not own its root (the root must outlive it: for a composition that\n"
           "keeps its own controller without a reference cycle).")
      .def("torque", [](Controller& c, nb::handle q, nb::handle dq, std::optional<double> force,
                        std::uint64_t sequence) {
             const VectorArgument q_vector(q, c.model().nq(), "Controller.torque", "q");
             const VectorArgument dq_vector(dq, c.model().nv(), "Controller.torque", "dq");
             return fresh_array(c.torque(make_state(q_vector.map(), dq_vector.map(), force, sequence)));
           }, "q"_a, "dq"_a, "force"_a = nb::none(), "sequence"_a = 0,
           "One tick: q [rad], dq [rad/s] (array-likes; a wrong size raises ConfigError), the force\n"
           "reading (None when the world has none) and the state's sequence number. Returns the joint\n"
           "torque [N m]; always finite.")
      .def("set_force_observer", [](Controller& c, std::shared_ptr<FrameTask> task, double gain, double bias_time,
                                    double damping, double period, bool interface_compensates_gravity) {
             c.set_force_observer(task, ForceObserverOptions{gain, bias_time, damping, period,
                                                             interface_compensates_gravity});
           }, "task"_a, "gain"_a = ForceObserverOptions{}.gain, "bias_time"_a = ForceObserverOptions{}.bias_time,
           "damping"_a = ForceObserverOptions{}.damping, "period"_a = ForceObserverOptions{}.period,
           "interface_compensates_gravity"_a = ForceObserverOptions{}.interface_compensates_gravity,
           "Hand guiding on the model's estimate: a ForceObserver at the frame task's point (its admittance\n"
           "set) sets the task's interaction force every tick from the commands sent and the state.")
      .def_prop_ro("force_observer", [](const Controller& c) -> std::optional<ForceObserver> {
             if (c.force_observer() == nullptr) return std::nullopt;
             return *c.force_observer();
           }, "A copy of the force observer (its state at the last tick), or None.")
      .def_prop_ro("fault_reason", &Controller::fault)
      .def_prop_ro("has_output_stage", [](const Controller& c) { return c.output_stage() != nullptr; })
      .def_prop_ro("output_stage_counts", [](const Controller& c) -> std::optional<OutputStageCounts> {
             if (c.output_stage() == nullptr) return std::nullopt;
             return c.output_stage()->counts();
           }, "How many ticks each stage of the output stage acted on (None without one).")
      .def_prop_ro("output_status", [](const Controller& c) -> std::optional<OutputStatus> {
             if (c.output_stage() == nullptr) return std::nullopt;
             return c.output_stage()->status();
           }, "The output stage's warnings of the last tick (None without one).")
      .def_prop_ro("safe_phase", [](const Controller& c) {
             return c.output_stage() == nullptr ? SafePhase::none : c.output_stage()->safe_phase();
           }, "The output stage's safe-mode phase (none without one or while healthy).")
      .def("stop", &Controller::stop,
           "The stop button: latches stop_requested; the output stage holds the pose, then settles.")
      .def("restart_output_stage", &Controller::restart_output_stage,
           "A new soft start and counts from zero (no effect without an output stage).")
      .def("reset", &Controller::reset, "Clears the fault and resets every law.")
      .def("clear_fault", &Controller::clear_fault, "Clears the latched reason only.")
      .def_prop_ro("stored_energy", &Controller::stored_energy)
      .def_prop_ro("compensates_gravity", &Controller::compensates_gravity)
      .def_prop_ro("telemetry", [](nb::handle self) {
             return view(nb::cast<const Controller&>(self).telemetry(), self);
           }, "This tick's telemetry, one vector (a view, not a copy), laid out by telemetry_layout.")
      .def_prop_ro("telemetry_layout", [](const Controller& c) {
             nb::list layout;
             for (const TelemetrySlot& slot : c.telemetry_layout())
               layout.append(nb::make_tuple(slot.name, slot.offset, slot.size, slot.boolean, slot.scalar));
             return layout;
           }, "(name, offset, size, boolean, scalar) per block of the telemetry vector.");
}

}  // namespace agonist::bindings
