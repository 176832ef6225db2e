// agonist._core: the nanobind module. Each bind_NAME is in the file that mirrors include/agonist/'s
// header of that name (arm/ and planning/ as there); the order registers bases before their users.
#include "common.hpp"

namespace agonist::bindings {
void bind_profile(nb::module_& m);
void bind_fic(nb::module_& m);
void bind_sampled_data(nb::module_& m);
void bind_impedance(nb::module_& m);
void bind_projection(nb::module_& m);
void bind_damped_projection(nb::module_& m);
void bind_haptic(nb::module_& m);
void bind_pose(nb::module_& m);
void bind_zone(nb::module_& m);
void bind_admittance(nb::module_& m);
void bind_fault(nb::module_& m);
void bind_output_stage(nb::module_& m);
void bind_robot_model(nb::module_& m);
void bind_posture(nb::module_& m);
void bind_force_observer(nb::module_& m);
void bind_tasks(nb::module_& m);
void bind_joint_limit_barrier(nb::module_& m);
void bind_zones(nb::module_& m);
void bind_compositions(nb::module_& m);
void bind_cartesian_impedance(nb::module_& m);
void bind_controller(nb::module_& m);
}  // namespace agonist::bindings

NB_MODULE(_core, m) {
  using namespace agonist;
  using namespace agonist::bindings;
  m.doc() = "agonist's C++ core, model layer and control tree.";
  m.attr("__version__") = kVersion;
  m.attr("PINOCCHIO_VERSION") = AGONIST_PINOCCHIO_VERSION;
  // The base of every error agonist raises (agonist.errors adds the Python-side ones). A
  // ConfigError is also a ValueError, so that `except ValueError` keeps catching it.
  nb::object agonist_error = nb::steal(PyErr_NewExceptionWithDoc(
      "agonist._core.AgonistError", "The base of every error agonist raises.", PyExc_Exception, nullptr));
  if (!agonist_error.is_valid()) throw nb::python_error();
  m.attr("AgonistError") = agonist_error;
  nb::exception<ConfigError> config_error(m, "ConfigError", nb::make_tuple(agonist_error, nb::handle(PyExc_ValueError)));
  config_error.attr("__doc__") =
      "An invalid parameter or configuration (a ValueError), raised where it is given; the message names the "
      "owner, the field and the value.";
  bind_profile(m);
  bind_fic(m);
  bind_sampled_data(m);
  bind_impedance(m);
  bind_projection(m);
  bind_damped_projection(m);
  bind_haptic(m);
  bind_pose(m);
  bind_zone(m);
  bind_admittance(m);
  bind_fault(m);
  bind_output_stage(m);
  bind_robot_model(m);
  bind_posture(m);
  bind_force_observer(m);
  bind_tasks(m);
  bind_joint_limit_barrier(m);
  bind_zones(m);
  bind_compositions(m);
  bind_cartesian_impedance(m);
  bind_controller(m);
}
