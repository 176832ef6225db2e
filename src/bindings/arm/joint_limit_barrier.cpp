// agonist._core: the binding of include/agonist/arm/joint_limit_barrier.hpp.
#include "agonist/arm/joint_limit_barrier.hpp"
#include "common.hpp"

namespace agonist::bindings {

void bind_joint_limit_barrier(nb::module_& m) {
  nb::class_<JointLimitBarrier, Task>(m, "JointLimitBarrier",
                                      "A passive spring-damper that acts only within `margin` of each joint limit.")
      .def("__init__", [](JointLimitBarrier* self, const RobotModel& model, double margin, const VectorX& stiffness,
                          std::optional<VectorX> damping, std::string name) {
             new (self) JointLimitBarrier(model, margin, stiffness, damping.value_or(VectorX()), std::move(name));
           }, "model"_a, "margin"_a, "stiffness"_a, "damping"_a = nb::none(), "name"_a = "joint_limits")
      .def_prop_ro("margin", &JointLimitBarrier::margin, "delta [rad].")
      .def_prop_ro("stiffness", [](const JointLimitBarrier& b) { return VectorX(b.stiffness()); }, "k [N m/rad].")
      .def_prop_ro("damping", [](const JointLimitBarrier& b) { return VectorX(b.damping()); },
                   "b [N m s/rad] at the limit.")
      .def("distance", [](const JointLimitBarrier& b) { return VectorX(b.distance()); },
           "Each joint's distance to its nearer limit at the last tick [rad].")
      .def_static("default_stiffness", &JointLimitBarrier::default_stiffness, "torque_limits"_a, "margin"_a,
                  "k = 0.2 tau_max / delta [N m/rad].");
}

}  // namespace agonist::bindings
