// agonist._core: the bindings of include/agonist/haptic.hpp.
#include "common.hpp"

namespace agonist::bindings {
void bind_haptic(nb::module_& m) {
  nb::class_<HapticExploration>(m, "HapticExploration",
                                "Force feedback by haptic exploration (paper 001 Alg. 2): adapts one\n"
                                "FIC axis's reference so that the sensed force tends to desired_force F_d.\n"
                                "stiffness K_0 is the FIC's [N/m or N m/rad]; contact_offset x_d is where\n"
                                "contact is expected [m or rad]; sigma in (0, 1] scales the exploration step.")
      .def(nb::init<double, double, double, double>(), "desired_force"_a, "stiffness"_a, "contact_offset"_a,
           "sigma"_a = 0.01)
      .def("update", &HapticExploration::update, "position"_a, "previous_force"_a,
           "One tick: the measured position x(t) and the force sensed one tick earlier F(t-1);\n"
           "returns the new reference x_d^h(t).")
      .def("set_desired_force", &HapticExploration::set_desired_force, "desired_force"_a)
      .def("reset", &HapticExploration::reset)
      .def_prop_ro("reference", &HapticExploration::reference)
      .def_prop_ro("desired_force", &HapticExploration::desired_force)
      .def_prop_ro("stiffness", &HapticExploration::stiffness)
      .def_prop_ro("contact_offset", &HapticExploration::contact_offset)
      .def_prop_ro("sigma", &HapticExploration::sigma)
      .def_prop_ro("fault", &HapticExploration::fault);
}

}  // namespace agonist::bindings
