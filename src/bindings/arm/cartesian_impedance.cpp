// agonist._core: the bindings of include/agonist/arm/cartesian_impedance.hpp.
#include <nanobind/stl/shared_ptr.h>

#include "agonist/arm/cartesian_impedance.hpp"
#include "common.hpp"

namespace agonist::bindings {

void bind_cartesian_impedance(nb::module_& m) {
  nb::class_<CartesianImpedance, detail::Composition>(
      m, "CartesianImpedance",
      "Franka's Cartesian impedance example: tau = J^T F + (I - J^T (J^T)^#) tau_ns (+ C(q, dq) dq),\n"
      "J^# = J^T (J J^T + lambda^2 I)^-1 (lambda = pseudo_inverse_damping); no gravity term.")
      .def(nb::init<TaskPtr, NodePtr, double, bool>(), "task"_a, "posture"_a, "pseudo_inverse_damping"_a = 0.2,
           "coriolis"_a = true)
      .def_prop_ro("nullspace", [](const CartesianImpedance& c) { return MatrixX(c.projector().nullspace()); },
           "N = I - J^T (J J^T + lambda^2 I)^-1 J of the last tick.")
      .def_prop_ro("pseudo_inverse_damping", [](const CartesianImpedance& c) { return c.projector().damping(); },
                   "lambda.")
      .def_prop_ro("coriolis", &CartesianImpedance::coriolis);
}

}  // namespace agonist::bindings
