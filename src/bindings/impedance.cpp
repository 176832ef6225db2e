// agonist._core: the bindings of include/agonist/impedance.hpp.
#include "common.hpp"

namespace agonist::bindings {
namespace {

VectorX impedance_update(Impedance& impedance, const VectorRef& error, const VectorRef& velocity) {
  const auto n = static_cast<Eigen::Index>(impedance.size());
  require_size("LinearImpedance.update", "error", n, error.size());
  require_size("LinearImpedance.update", "velocity", n, velocity.size());
  return impedance.update(error, velocity);
}

}  // namespace

void bind_impedance(nb::module_& m) {
  nb::class_<Impedance>(m, "LinearImpedance",
                        "h = K e - B v (paper 002 eqs. 9-10; in joint space eq. 14). stiffness K\n"
                        "[N/m or N m/rad] and damping B [N s/m or N m s/rad]: a 1-D array (the\n"
                        "diagonal) or a symmetric positive semidefinite matrix.")
      .def("__init__", [](Impedance* self, nb::handle stiffness, nb::handle damping) {
             new (self) Impedance(to_matrix(stiffness, "stiffness (K)"), to_matrix(damping, "damping (B)"));
           }, "stiffness"_a, "damping"_a)
      .def("update", &impedance_update, "error"_a, "velocity"_a,
           "One tick: error e = x_d - x and measured velocity v; returns h = K e - B v.")
      .def("update", [](Impedance& impedance, nb::handle error, nb::handle velocity) {
             return impedance_update(impedance, to_vector(error), to_vector(velocity));
           }, "error"_a, "velocity"_a, "The same for sequences or scalars.")
      .def("retune", [](Impedance& impedance, nb::handle stiffness, nb::handle damping) {
             impedance.retune(to_matrix(stiffness, "stiffness (K)"), to_matrix(damping, "damping (B)"));
           }, "stiffness"_a, "damping"_a,
           "Replaces K and B between ticks (1-D diagonals or matrices, checked as at construction).")
      .def("reset", &Impedance::reset)
      .def("clear_fault", &Impedance::clear_fault)
      .def_prop_ro("fault", &Impedance::fault)
      .def_prop_ro("stored_energy", &Impedance::stored_energy, "e^T K e / 2 [J] at the last update.")
      .def_prop_ro("stiffness", [](const Impedance& i) { return MatrixX(i.stiffness()); })
      .def_prop_ro("damping", [](const Impedance& i) { return MatrixX(i.damping()); })
      .def("__len__", &Impedance::size);
}

}  // namespace agonist::bindings
