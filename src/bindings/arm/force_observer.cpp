// agonist._core: the bindings of include/agonist/arm/force_observer.hpp: the external force
// estimated from the commands and the model.
#include "agonist/arm/force_observer.hpp"
#include "common.hpp"

namespace agonist::bindings {

void bind_force_observer(nb::module_& m) {
  nb::class_<ForceObserver>(m, "ForceObserver",
                            "The external force on a point of the arm estimated from the torques the motors applied\n"
                            "and the model (a generalized-momentum observer; docs/theory.md, \"Hand guiding\").")
      .def("__init__", [](ForceObserver* self, const RobotModel& model, const std::string& frame,
                          const Eigen::Vector3d& offset, double gain, double bias_time, double damping, double period,
                          bool interface_compensates_gravity) {
             new (self) ForceObserver(model, model.frame_id(frame), offset,
                                      ForceObserverOptions{gain, bias_time, damping, period,
                                                           interface_compensates_gravity});
           }, "model"_a, "frame"_a, "offset"_a = Eigen::Vector3d::Zero(), "gain"_a = ForceObserverOptions{}.gain,
           "bias_time"_a = ForceObserverOptions{}.bias_time, "damping"_a = ForceObserverOptions{}.damping,
           "period"_a = ForceObserverOptions{}.period,
           "interface_compensates_gravity"_a = ForceObserverOptions{}.interface_compensates_gravity,
           "gain K_O [1/s], bias_time [s] (0, or > 6 / K_O + T: averaged after the first 6 / K_O, then\n"
           "subtracted), damping lambda of the least squares, period T [s]; offset [m] in the frame's axes.")
      .def("update", [](ForceObserver& o, const RobotModel& model, const Eigen::VectorXd& applied) {
             detail::require_size("ForceObserver.update", "applied [N m]", model.nv(), applied.size());
             return ForceObserver::Vector6d(o.update(model, applied));
           }, "model"_a, "applied"_a,
           "One tick after model.update(q, dq), with the torque [N m] the motors applied over the last period;\n"
           "returns the wrench [N; N m] (world-aligned).")
      .def("reset", &ForceObserver::reset)
      .def_prop_ro("ready", &ForceObserver::ready, "True once the bias is known.")
      .def_prop_ro("external_torque", [](const ForceObserver& o) { return Eigen::VectorXd(o.external_torque()); },
                   "tau_ext [N m], bias removed.")
      .def_prop_ro("wrench", [](const ForceObserver& o) { return ForceObserver::Vector6d(o.wrench()); }, "[N; N m].")
      .def_prop_ro("bias", [](const ForceObserver& o) { return Eigen::VectorXd(o.bias()); }, "[N m].")
      .def_prop_ro("gain", [](const ForceObserver& o) { return o.options().gain; }, "K_O [1/s].");
}

}  // namespace agonist::bindings
