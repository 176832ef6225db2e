// agonist._core: the bindings of include/agonist/sampled_data.hpp.
#include "common.hpp"

namespace agonist::bindings {
void bind_sampled_data(nb::module_& m) {
  m.def("loop_gain", &loop_gain, "slope"_a, "period"_a, "mass"_a,
        "a = k T^2 / m [-]: the discrete loop gain of a slope k [N/m or N m/rad] on an effective mass\n"
        "m [kg or kg m^2] under a zero-order hold of period T [s] (docs/theory.md).");
  m.def("max_convergence_stiffness", [](const Profile& profile, nb::handle rule) {
          return max_convergence_stiffness(profile, parse_rule(rule));
        }, "profile"_a, "rule"_a = ConvergenceRule::antagonist,
        "The largest convergence stiffness K_c(x_max) over every x_max [N/m or N m/rad].");
  m.def("max_axis_slope", [](const Profile& profile, nb::handle rule) {
          return max_axis_slope(profile, parse_rule(rule));
        }, "profile"_a, "rule"_a = ConvergenceRule::antagonist,
        "The steepest slope an FIC axis presents: its profile's or its convergence spring's.");
  m.def("linear_region_slope", [](double stiffness, nb::handle rule) {
          return linear_region_slope(stiffness, parse_rule(rule));
        }, "stiffness"_a, "rule"_a = ConvergenceRule::antagonist,
        "The slope a rule presents in the linear region [N/m or N m/rad] for K_0 = stiffness: 2 K_0\n"
        "(the papers' convergence spring) or (L + 1) K_0 (the continuous rule's reload). Widening the\n"
        "band cannot lower it.");
  m.attr("CONTINUOUS_DESCENT_RATIO") = kContinuousDescentRatio;
  nb::class_<Widening>(m, "Widening", "The outcome of widen_for_sampling.")
      .def_ro("profile", &Widening::profile, "The widened profile (K_0, x_0, F_max, S unchanged).")
      .def_ro("feasible", &Widening::feasible, "False when the linear region's slope already breaks the bound.")
      .def_ro("gain_before", &Widening::gain_before, "a of the steepest slope before [-].")
      .def_ro("gain_after", &Widening::gain_after, "a of the steepest slope after [-].");
  m.def("widen_for_sampling", [](const Profile& profile, nb::handle rule, double period, double mass,
                                 double max_gain) {
          return widen_for_sampling(profile, parse_rule(rule), period, mass, max_gain);
        }, "profile"_a, "rule"_a, "period"_a, "mass"_a, "max_gain"_a,
        "Widens the sigmoid band until every slope the axis presents meets k T^2 / m <= max_gain\n"
        "(period T [s], effective mass m [kg or kg m^2]); K_0, x_0, F_max and S are kept.\n"
        "Returns a Widening; `feasible` is False when the linear region's slope (linear_region_slope)\n"
        "breaks the bound.");
}

}  // namespace agonist::bindings
