// agonist._core: the bindings of include/agonist/model/{tasks,compositions,controller}.hpp:
// the control tree's nodes and its per-tick root. The Python control layer subclasses these.
#include <cstdint>
#include <limits>
#include <memory>

#include <nanobind/stl/pair.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/trampoline.h>

#include "agonist/model/cartesian_impedance.hpp"
#include "agonist/model/controller.hpp"
#include "common.hpp"

namespace agonist::bindings {

namespace {

using Fic = FractalImpedance<Eigen::Dynamic>;
using Impedance = LinearImpedance<Eigen::Dynamic>;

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

/// A task written in Python: each tick the tree calls its evaluate(), which returns (J, h) at the
/// model's current state, and its torque is J^T h. An exception, a wrong size or a non-finite
/// value gives zero torque and law_fault (the Python side re-raises the exception after the tick).
/// Not real-time: the call goes through the interpreter.
class PythonTask : public Task {
 public:
  PythonTask(std::string name, Eigen::Index rows, Eigen::Index joints)
      : Task(std::move(name), check_positive(rows, "rows"), check_positive(joints, "joints")),
        wrench_(VectorX::Zero(rows)) {}

  virtual std::pair<MatrixX, VectorX> evaluate() = 0;

  void update(const TickContext&) noexcept override {
    failed_ = true;
    torque_.setZero();
    try {
      auto [jacobian, wrench] = evaluate();
      if (jacobian.rows() != jacobian_.rows() || jacobian.cols() != jacobian_.cols() || wrench.size() != wrench_.size() ||
          !jacobian.allFinite() || !wrench.allFinite())
        return;
      jacobian_ = jacobian;
      wrench_ = wrench;
    } catch (...) {
      return;
    }
    failed_ = false;
    torque_.noalias() = jacobian_.transpose() * wrench_;
  }
  FaultReason fault() const noexcept override { return failed_ ? FaultReason::law_fault : FaultReason::none; }
  void reset() noexcept override {
    failed_ = false;
    torque_.setZero();
  }
  double stored_energy() const noexcept override { return 0.0; }
  std::vector<TelemetryField> telemetry_fields() const override { return {{"wrench", wrench_.size()}}; }
  void write_telemetry(double* out) const noexcept override { VectorX::Map(out, wrench_.size()) = wrench_; }

 private:
  static Eigen::Index check_positive(Eigen::Index value, const char* field) {
    if (value <= 0) detail::throw_config_error("Task", field, "> 0", static_cast<double>(value));
    return value;
  }
  VectorX wrench_;
  bool failed_ = false;
};

struct PythonTaskTrampoline : PythonTask {
  NB_TRAMPOLINE(PythonTask, 1);
  std::pair<MatrixX, VectorX> evaluate() override { NB_OVERRIDE_PURE(evaluate); }
};

}  // namespace

void bind_control(nb::module_& m) {
  nb::enum_<FaultReason>(m, "FaultReason", "Why a tick fell back to its safe output (latched until reset).")
      .value("none", FaultReason::none)
      .value("non_finite_input", FaultReason::non_finite_input)
      .value("size_mismatch", FaultReason::size_mismatch)
      .value("non_finite_output", FaultReason::non_finite_output)
      .value("law_fault", FaultReason::law_fault)
      .value("projection_fault", FaultReason::projection_fault)
      .value("missing_target", FaultReason::missing_target)
      .value("missing_reading", FaultReason::missing_reading)
      .value("stale_state", FaultReason::stale_state)
      .value("sustained_rate_limit", FaultReason::sustained_rate_limit);

  nb::enum_<Weighting>(m, "Weighting", "The weighting W of a nullspace projection (paper 002 Table I).")
      .value("none", Weighting::none, "W^-1 = 0: N = I (a superposition).")
      .value("identity", Weighting::identity, "W = I.")
      .value("mass", Weighting::mass, "W = M(q) of the model, per tick.")
      .value("matrix", Weighting::matrix, "A constant symmetric positive definite W (B_q, K_q, ...).");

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

  nb::class_<PythonTask, Task, PythonTaskTrampoline>(m, "PythonTask",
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
                   "The target position the law saw at the last tick [m] (the commanded one without a governor).")
      .def_prop_ro("governor_active", &FrameTask::governor_active,
                   "Whether the governor held the target back at the last tick.")
      .def_prop_ro("frame_index", &FrameTask::frame);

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

  nb::class_<GravityCompensation, Node>(m, "GravityCompensation", "tau = g(q) of the model.")
      .def(nb::init<const RobotModel&>(), "model"_a);

  nb::class_<detail::Composition, Node>(m, "Composition", "A node made of other nodes.")
      .def_prop_ro("gravity_compensation", &detail::Composition::gravity_compensation);

  nb::class_<Superposition, detail::Composition>(m, "Superposition", "tau = sum_i tau_i (+ g(q)).")
      .def(nb::init<std::vector<NodePtr>, bool>(), "parts"_a, "gravity_compensation"_a = false);

  using Projection = NullspaceProjection;
  nb::class_<detail::Projected<detail::SizedProjector>, detail::Composition>(m, "_ProjectedOne");
  nb::class_<Projection, detail::Projected<detail::SizedProjector>>(
      m, "NullspaceProjection", "tau = tau_1 + N tau_2 (+ g(q)), N = I - J^T (J#)^T (paper 002).")
      .def("__init__", [](Projection* self, std::vector<TaskPtr> primary, std::vector<NodePtr> secondary,
                          Weighting weighting, std::optional<MatrixX> matrix, bool gravity_compensation,
                          double singular_threshold, double max_damping) {
             new (self) Projection(std::move(primary), std::move(secondary), weighting, matrix.value_or(MatrixX()),
                                   gravity_compensation, ProjectionOptions{singular_threshold, max_damping});
           }, "primary"_a, "secondary"_a, "weighting"_a, "matrix"_a = nb::none(), "gravity_compensation"_a = false,
           "singular_threshold"_a = ProjectionOptions{}.singular_threshold,
           "max_damping"_a = ProjectionOptions{}.max_damping)
      .def("nullspace", [](const Projection& p) { return p.projector().nullspace(); }, "N of the last tick.")
      .def_prop_ro("conditioning", [](const Projection& p) { return p.projector().conditioning(); },
                   "The conditioning of J W^-1 J^T at the last tick (see NullspaceProjector.conditioning).")
      .def_prop_ro("conditioning_is_estimate", [](const Projection& p) { return p.projector().conditioning_is_estimate(); },
                   "True when `conditioning` is the Cholesky fast path's 1-norm bound.")
      .def_prop_ro("generalized_inverse_transpose",
                   [](const Projection& p) { return p.projector().generalized_inverse_transpose(); },
                   "(J#)^T of the last tick (rows x nv).")
      .def_prop_ro("damping", [](const Projection& p) { return p.projector().damping(); },
                   "lambda^2 of the last tick (0 away from singularities).")
      .def_prop_ro("weighting", &Projection::weighting);

  nb::class_<detail::Projected<SuccessiveProjector>, detail::Composition>(m, "_ProjectedLevels");
  nb::class_<Hierarchy, detail::Projected<SuccessiveProjector>>(
      m, "Hierarchy", "Successive projection: tau = tau_1 + N_1 tau_2 + N_12 tau_3 + ... (+ g(q)).")
      .def("__init__", [](Hierarchy* self, std::vector<std::vector<TaskPtr>> upper, std::vector<NodePtr> last,
                          Weighting weighting, std::optional<MatrixX> matrix, bool gravity_compensation,
                          double singular_threshold, double max_damping) {
             new (self) Hierarchy(std::move(upper), std::move(last), weighting, matrix.value_or(MatrixX()),
                                  gravity_compensation, ProjectionOptions{singular_threshold, max_damping});
           }, "upper_levels"_a, "last_level"_a, "weighting"_a, "matrix"_a = nb::none(),
           "gravity_compensation"_a = false, "singular_threshold"_a = ProjectionOptions{}.singular_threshold,
           "max_damping"_a = ProjectionOptions{}.max_damping)
      .def("nullspace", [](const Hierarchy& h, std::size_t k) {
             if (static_cast<Eigen::Index>(k) + 1 >= h.projector().levels())
               detail::throw_config_error("Hierarchy.nullspace", "k", "< levels - 1", static_cast<double>(k));
             return MatrixX(h.projector().projector(k).nullspace());
           }, "k"_a, "The projector into the nullspace of levels 1..k+1 at the last tick.")
      .def_prop_ro("weighting", &Hierarchy::weighting);

  nb::class_<CartesianImpedance, detail::Composition>(
      m, "CartesianImpedance",
      "Franka's Cartesian impedance example: tau = J^T F + (I - J^T (J^T)^#) tau_ns (+ C(q, dq) dq),\n"
      "J^# = J^T (J J^T + lambda^2 I)^-1 (lambda = pseudo_inverse_damping); no gravity term.")
      .def(nb::init<TaskPtr, NodePtr, double, bool>(), "task"_a, "posture"_a, "pseudo_inverse_damping"_a = 0.2,
           "coriolis"_a = true)
      .def("nullspace", [](const CartesianImpedance& c) { return MatrixX(c.projector().nullspace()); },
           "N = I - J^T (J J^T + lambda^2 I)^-1 J of the last tick.")
      .def_prop_ro("pseudo_inverse_damping", [](const CartesianImpedance& c) { return c.projector().damping(); },
                   "lambda.")
      .def_prop_ro("coriolis", &CartesianImpedance::coriolis);

  nb::class_<ForceFeedback, Node>(m, "ForceFeedback",
                                  "A task whose axis reference is adapted by haptic exploration (paper 001 Alg. 2).")
      .def(nb::init<TaskPtr, double, double, Eigen::Index, double, double>(), "task"_a, "desired_force"_a,
           "contact_offset"_a = 0.0, "axis"_a = 0, "sigma"_a = 0.01, "period"_a = 1e-3)
      .def_prop_ro("period", &ForceFeedback::period)
      .def_prop_ro("haptic", nb::overload_cast<>(&ForceFeedback::haptic), nb::rv_policy::reference_internal)
      .def_prop_ro("axis", &ForceFeedback::axis);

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
