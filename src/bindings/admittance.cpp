// agonist._core: the bindings of include/agonist/admittance.hpp: hand guiding's admittance.
#include "agonist/admittance.hpp"
#include "common.hpp"

namespace agonist::bindings {

void bind_admittance(nb::module_& m) {
  nb::class_<Admittance>(m, "Admittance",
                         "A 3-D virtual mass-damper-spring moved by a force past a deadband with hysteresis: the\n"
                         "offset hand guiding adds to a frame task's target (docs/theory.md, \"Hand guiding\").")
      .def("__init__", [](Admittance* self, double mass, double damping, double stiffness, double engage_force,
                          double release_force, double max_speed, double max_offset, double period) {
             new (self) Admittance(AdmittanceOptions{mass, damping, stiffness, engage_force, release_force, max_speed,
                                                     max_offset, period});
           }, "mass"_a = AdmittanceOptions{}.mass, "damping"_a = AdmittanceOptions{}.damping,
           "stiffness"_a = AdmittanceOptions{}.stiffness, "engage_force"_a = AdmittanceOptions{}.engage_force,
           "release_force"_a = AdmittanceOptions{}.release_force, "max_speed"_a = AdmittanceOptions{}.max_speed,
           "max_offset"_a = AdmittanceOptions{}.max_offset, "period"_a = AdmittanceOptions{}.period,
           "mass M_a [kg], damping D_a [N s/m] (> 0 and >= K_a T / 2), stiffness K_a [N/m] (0: push and stay),\n"
           "engage_force F_on > release_force F_off [N], max_speed v_cap [m/s], max_offset r_max [m], period T [s].")
      .def("update", [](Admittance& a, const Eigen::Vector3d& force) { return Eigen::Vector3d(a.update(force)); },
           "force"_a, "One period under the interaction force [N]; returns the offset [m].")
      .def("reset", &Admittance::reset, "Back to rest at a zero offset.")
      .def_prop_ro("offset", [](const Admittance& a) { return Eigen::Vector3d(a.offset()); }, "x [m].")
      .def_prop_ro("velocity", [](const Admittance& a) { return Eigen::Vector3d(a.velocity()); }, "v [m/s].")
      .def_prop_ro("effective_force", [](const Admittance& a) { return Eigen::Vector3d(a.effective_force()); },
                   "F_eff [N] of the last update (zero while not engaged).")
      .def_prop_ro("engaged", &Admittance::engaged)
      .def_prop_ro("stored_energy", &Admittance::stored_energy, "S_a = M_a |v|^2 / 2 + K_a |x|^2 / 2 [J].")
      .def_prop_ro("input_work", &Admittance::input_work, "W_a [J], the work F_eff did on it.")
      .def_prop_ro("mass", [](const Admittance& a) { return a.options().mass; }, "[kg].")
      .def_prop_ro("damping", [](const Admittance& a) { return a.options().damping; }, "[N s/m].")
      .def_prop_ro("stiffness", [](const Admittance& a) { return a.options().stiffness; }, "[N/m].")
      .def_prop_ro("engage_force", [](const Admittance& a) { return a.options().engage_force; }, "[N].")
      .def_prop_ro("release_force", [](const Admittance& a) { return a.options().release_force; }, "[N].")
      .def_prop_ro("max_speed", [](const Admittance& a) { return a.options().max_speed; }, "[m/s].")
      .def_prop_ro("max_offset", [](const Admittance& a) { return a.options().max_offset; }, "[m].")
      .def_prop_ro("period", [](const Admittance& a) { return a.options().period; }, "[s].");
}

}  // namespace agonist::bindings
