// agonist._core: the bindings of include/agonist/arm/compositions.hpp: the nodes that compose tasks
// into one joint torque, force feedback and gravity compensation.
#include <nanobind/stl/shared_ptr.h>

#include "agonist/arm/compositions.hpp"
#include "common.hpp"

namespace agonist::bindings {

void bind_compositions(nb::module_& m) {
  nb::enum_<Weighting>(m, "Weighting", "The weighting W of a nullspace projection (paper 002 Table I).")
      .value("none", Weighting::none, "W^-1 = 0: N = I (a superposition).")
      .value("identity", Weighting::identity, "W = I.")
      .value("mass", Weighting::mass, "W = M(q) of the model, per tick.")
      .value("matrix", Weighting::matrix, "A constant symmetric positive definite W (B_q, K_q, ...).");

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
      .def_prop_ro("nullspace", [](const Projection& p) { return MatrixX(p.projector().nullspace()); }, "N of the last tick.")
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

  nb::class_<ForceFeedback, Node>(m, "ForceFeedback",
                                  "A task whose axis reference is adapted by haptic exploration (paper 001 Alg. 2).")
      .def(nb::init<TaskPtr, double, double, Eigen::Index, double, double>(), "task"_a, "desired_force"_a,
           "contact_offset"_a = 0.0, "axis"_a = 0, "sigma"_a = 0.01, "period"_a = 1e-3)
      .def_prop_ro("period", &ForceFeedback::period)
      .def_prop_ro("haptic", nb::overload_cast<>(&ForceFeedback::haptic), nb::rv_policy::reference_internal)
      .def_prop_ro("axis", &ForceFeedback::axis);
}

}  // namespace agonist::bindings
