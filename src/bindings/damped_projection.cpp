// agonist._core: the bindings of include/agonist/damped_projection.hpp.
#include "common.hpp"

namespace agonist::bindings {
void bind_damped_projection(nb::module_& m) {
  using Damped = DampedNullspaceProjector<>;
  nb::class_<Damped>(m, "DampedNullspaceProjector",
                     "Franka's damped pseudo-inverse projector N = I - J^T (J J^T + lambda^2 I)^-1 J of a task\n"
                     "with `rows` rows on `joints` joints (lambda = `damping` > 0): symmetric, eigenvalues in\n"
                     "(0, 1], ||J N|| <= lambda / 2, bounded at singular J. A non-finite J gives N = 0 and a fault.")
      .def(nb::init<Eigen::Index, Eigen::Index, double>(), "rows"_a, "joints"_a, "damping"_a = 0.2)
      .def("update", [](Damped& p, const MatrixRef& jacobian) {
             require_size("DampedNullspaceProjector.update", "jacobian rows", p.rows(), jacobian.rows());
             require_size("DampedNullspaceProjector.update", "jacobian columns", p.joints(), jacobian.cols());
             return MatrixX(p.update(jacobian));
           }, "jacobian"_a, "N for this J (rows x joints).")
      .def("clear_fault", &Damped::clear_fault)
      .def_prop_ro("nullspace", [](const Damped& p) { return MatrixX(p.nullspace()); })
      .def_prop_ro("damping", &Damped::damping, "lambda.")
      .def_prop_ro("fault", &Damped::fault)
      .def_prop_ro("rows", &Damped::rows)
      .def_prop_ro("joints", &Damped::joints);
}

}  // namespace agonist::bindings
