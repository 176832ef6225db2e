// agonist._core: the bindings of include/agonist/projection.hpp.
#include "common.hpp"

namespace agonist::bindings {
void bind_projection(nb::module_& m) {
  nb::class_<Projector>(m, "NullspaceProjector",
                        "The projector N = I - J^T (J#)^T, J# = W^-1 J^T (J W^-1 J^T)^-1 (paper 002\n"
                        "eqs. 3, 5, 15, 16) of a primary task with `rows` rows on `joints` joints.\n"
                        "W = I until set_weighting(W) (constant) or update(J, W) (per tick, e.g. M(q));\n"
                        "set_no_weighting() means W^-1 = 0, N = I. Near singular J W^-1 J^T the inverse\n"
                        "is damped and never NaN: below sigma_min < singular_threshold sigma_max the\n"
                        "damping is lambda^2 = (1 - (sigma_min/(epsilon sigma_max))^2) max_damping sigma_max.")
      .def("__init__", [](Projector* self, Eigen::Index rows, Eigen::Index joints, double singular_threshold,
                          double max_damping) {
             new (self) Projector(rows, joints, ProjectionOptions{singular_threshold, max_damping});
           }, "rows"_a, "joints"_a, "singular_threshold"_a = ProjectionOptions{}.singular_threshold,
           "max_damping"_a = ProjectionOptions{}.max_damping)
      .def("set_weighting", [](Projector& p, nb::handle weighting) {
             const MatrixX w = nb::cast<MatrixX>(as_float_array(weighting));
             p.set_weighting(w);
           }, "weighting"_a, "A constant weighting W (symmetric positive definite, joints x joints).")
      .def("set_no_weighting", &Projector::set_no_weighting, "W^-1 = 0: N = I (superposition).")
      .def("update", [](Projector& p, const MatrixRef& jacobian) { return MatrixX(p.update(jacobian)); },
           "jacobian"_a, "N for J with the stored weighting.")
      .def("update", [](Projector& p, const MatrixRef& jacobian, const MatrixRef& weighting) {
             return MatrixX(p.update(jacobian, weighting));
           }, "jacobian"_a, "weighting"_a, "N for J with a per-tick weighting W (e.g. M(q)).")
      .def("project", [](const Projector& p, const VectorRef& primary, const VectorRef& secondary) {
             require_size("NullspaceProjector.project", "primary", p.joints(), primary.size());
             require_size("NullspaceProjector.project", "secondary", p.joints(), secondary.size());
             VectorX out(p.joints());
             p.project(primary, secondary, out);
             return out;
           }, "primary"_a, "secondary"_a, "tau_1 + N tau_2 with the N of the last update.")
      .def("clear_fault", &Projector::clear_fault)
      .def_prop_ro("nullspace", [](const Projector& p) { return MatrixX(p.nullspace()); })
      .def_prop_ro("generalized_inverse_transpose",
                   [](const Projector& p) { return MatrixX(p.generalized_inverse_transpose()); },
                   "(J#)^T of the last update (rows x joints).")
      .def_prop_ro("conditioning", &Projector::conditioning,
                   "The conditioning of J W^-1 J^T: sigma_max / sigma_min on the eigen path, the 1-norm\n"
                   "condition number ||A||_1 ||A^-1||_1 (an upper bound of it) on the Cholesky fast path.")
      .def_prop_ro("conditioning_is_estimate", &Projector::conditioning_is_estimate,
                   "True when `conditioning` is the fast path's 1-norm bound.")
      .def_prop_ro("damping", &Projector::damping, "lambda^2 of the last update (0 when not near-singular).")
      .def_prop_ro("fault", &Projector::fault)
      .def_prop_ro("superposition", &Projector::superposition)
      .def_prop_ro("rows", &Projector::rows)
      .def_prop_ro("joints", &Projector::joints);

  nb::class_<SuccessiveProjector>(m, "SuccessiveProjector",
                                   "A hierarchy by successive projection: tau = tau_1 + N_1 tau_2 +\n"
                                   "N_12 tau_3 + ..., N_1..k the projector of [J_1; ...; J_k].")
      .def("__init__", [](SuccessiveProjector* self, const std::vector<Eigen::Index>& level_rows,
                          Eigen::Index joints, double singular_threshold, double max_damping) {
             new (self) SuccessiveProjector(level_rows, joints, ProjectionOptions{singular_threshold, max_damping});
           }, "level_rows"_a, "joints"_a, "singular_threshold"_a = ProjectionOptions{}.singular_threshold,
           "max_damping"_a = ProjectionOptions{}.max_damping)
      .def("set_weighting", [](SuccessiveProjector& p, nb::handle weighting) {
             p.set_weighting(nb::cast<MatrixX>(as_float_array(weighting)));
           }, "weighting"_a)
      .def("set_no_weighting", &SuccessiveProjector::set_no_weighting)
      .def("update", [](SuccessiveProjector& p, const MatrixRef& jacobian) { p.update(jacobian); }, "jacobian"_a)
      .def("update", [](SuccessiveProjector& p, const MatrixRef& jacobian, const MatrixRef& weighting) {
             p.update(jacobian, weighting);
           }, "jacobian"_a, "weighting"_a)
      .def("torque", [](SuccessiveProjector& p, const MatrixRef& level_torques) {
             require_size("SuccessiveProjector.torque", "level_torques rows", p.joints(), level_torques.rows());
             require_size("SuccessiveProjector.torque", "level_torques columns", p.levels(), level_torques.cols());
             return VectorX(p.torque(level_torques));
           }, "level_torques"_a, "level_torques: joints x levels, one column per level.")
      .def("nullspace", [](const SuccessiveProjector& p, std::size_t k) {
             if (static_cast<Eigen::Index>(k) + 1 >= p.levels())
               detail::throw_config_error("SuccessiveProjector.nullspace", "k", "< levels - 1", static_cast<double>(k));
             return MatrixX(p.projector(k).nullspace());
           }, "k"_a, "The projector into the nullspace of levels 1..k+1.")
      .def("clear_fault", &SuccessiveProjector::clear_fault)
      .def_prop_ro("fault", &SuccessiveProjector::fault)
      .def_prop_ro("levels", &SuccessiveProjector::levels)
      .def_prop_ro("joints", &SuccessiveProjector::joints);
}

}  // namespace agonist::bindings
