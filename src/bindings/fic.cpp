// agonist._core: the bindings of include/agonist/fic.hpp.
#include "common.hpp"

namespace agonist::bindings {
namespace {

std::vector<double> per_axis_values(nb::handle values, std::size_t count, const char* field) {
  const VectorX vector = to_vector(values);
  if (vector.size() == 1) return std::vector<double>(count, vector[0]);
  require_size("FractalImpedance", field, static_cast<Eigen::Index>(count), vector.size());
  return std::vector<double>(vector.data(), vector.data() + vector.size());
}

/// One FicOptions per axis; rest_band and damping may differ per axis.
std::vector<FicOptions> make_options(std::size_t count, nb::handle rule, nb::handle rest_band,
                                     nb::handle rest_phase, nb::handle damping, double hold_period,
                                     double delay_ticks) {
  const std::vector<double> bands = per_axis_values(rest_band, count, "rest_band");
  const std::vector<double> dampings = per_axis_values(damping, count, "damping");
  std::vector<FicOptions> options(count);
  for (std::size_t i = 0; i < count; ++i) {
    options[i].rule = parse_rule(rule);
    options[i].rest_band = bands[i];
    options[i].rest_phase = parse_rest_phase(rest_phase);
    options[i].damping = dampings[i];
    options[i].hold_period = hold_period;
    options[i].delay_ticks = delay_ticks;
  }
  return options;
}

Fic make_fic(const std::vector<Profile>& profiles, nb::handle rule, nb::handle rest_band,
             nb::handle rest_phase, nb::handle damping, double hold_period, double delay_ticks) {
  return Fic(profiles, make_options(profiles.size(), rule, rest_band, rest_phase, damping, hold_period, delay_ticks));
}

template <typename Value, typename Getter>
Eigen::Matrix<Value, Eigen::Dynamic, 1> per_axis(const Fic& fic, Getter get) {
  Eigen::Matrix<Value, Eigen::Dynamic, 1> values(static_cast<Eigen::Index>(fic.size()));
  for (std::size_t i = 0; i < fic.size(); ++i) values[static_cast<Eigen::Index>(i)] = get(fic.axis(i));
  return values;
}


std::size_t checked_axis(const Fic& fic, std::size_t axis, const char* owner) {
  if (axis >= fic.size())
    detail::throw_config_error(owner, "axis", "< " + std::to_string(fic.size()), static_cast<double>(axis));
  return axis;
}

VectorX fic_update(Fic& fic, const VectorRef& error, const VectorRef& error_rate,
                   const std::optional<VectorX>& velocity) {
  const auto n = static_cast<Eigen::Index>(fic.size());
  require_size("FractalImpedance.update", "error", n, error.size());
  require_size("FractalImpedance.update", "error_rate", n, error_rate.size());
  if (!velocity) return fic.update(error, error_rate);
  require_size("FractalImpedance.update", "velocity", n, velocity->size());
  return fic.update(error, error_rate, *velocity);
}

}  // namespace

void bind_fic(nb::module_& m) {
  nb::enum_<ConvergenceRule>(m, "ConvergenceRule", "How an FIC axis converges once its error shrinks.")
      .value("original", ConvergenceRule::original,
             "Paper 000: K_c = 4 E(x_max) / x_max^2, force clamped to F_max (jumps at the turn).")
      .value("antagonist", ConvergenceRule::antagonist,
             "Paper 001: the virtual antagonist, K_c = 2 F(x_max) / x_max, no force jump.")
      .value("continuous", ConvergenceRule::continuous,
             "Continuous at every switch: the force moves with the error between the profile and a\n"
             "braking line, slope L F(x_max)/x_max inwards (L = 1 + sqrt 2) and that plus the\n"
             "profile's steepest slope outwards (docs/theory.md, 'The continuous rule').");
  nb::enum_<RestPhase>(m, "RestPhase", "The phase of an axis at rest (|de/dt| < v_rest).")
      .value("diverging", RestPhase::diverging, "Rest is a plain spring on the profile (the papers).")
      .value("unchanged", RestPhase::unchanged, "Rest keeps the last phase: a hysteresis (the sampled-data law).");
  nb::class_<FicOptions>(m, "FicOptions",
                         "The options of one FIC axis (see FractalImpedance for each field's meaning and units).")
      .def("__init__", [](FicOptions* self, nb::handle rule, double rest_band, nb::handle rest_phase, double damping,
                          double hold_period, double delay_ticks, double restart_time, double restart_rate) {
             FicOptions options;
             options.rule = parse_rule(rule);
             options.rest_band = rest_band;
             options.rest_phase = parse_rest_phase(rest_phase);
             options.damping = damping;
             options.hold_period = hold_period;
             options.delay_ticks = delay_ticks;
             options.restart_time = restart_time;
             options.restart_rate = restart_rate;
             options.validate("FicOptions");
             new (self) FicOptions(options);
           }, "rule"_a = ConvergenceRule::antagonist, "rest_band"_a = 0.0, "rest_phase"_a = RestPhase::diverging,
           "damping"_a = 0.0, "hold_period"_a = 0.0, "delay_ticks"_a = 0.0, "restart_time"_a = FicOptions{}.restart_time,
           "restart_rate"_a = 0.0)
      .def_ro("rule", &FicOptions::rule)
      .def_ro("rest_band", &FicOptions::rest_band, "v_rest [m/s or rad/s].")
      .def_ro("rest_phase", &FicOptions::rest_phase)
      .def_ro("damping", &FicOptions::damping, "D [N s/m or N m s/rad].")
      .def_ro("hold_period", &FicOptions::hold_period, "T [s] of the hold average (0: off).")
      .def_ro("delay_ticks", &FicOptions::delay_ticks, "d [ticks] of measurement delay the hold predicts over.")
      .def_ro("restart_time", &FicOptions::restart_time,
              "Continuous rule: the time [s] at rest off the profile before a restart (needs hold_period).")
      .def_ro("restart_rate", &FicOptions::restart_rate,
              "Continuous rule: the rate [N/s or N m/s] of a restart back onto the profile (0: never).")
      .def("__repr__", [](const FicOptions& o) {
             return std::string("FicOptions(rule=") + enum_name(o.rule) + ", rest_band=" + detail::format_value(o.rest_band) +
                    ", rest_phase=" + enum_name(o.rest_phase) + ", damping=" + detail::format_value(o.damping) +
                    ", hold_period=" + detail::format_value(o.hold_period) +
                    ", delay_ticks=" + detail::format_value(o.delay_ticks) +
                    ", restart_time=" + detail::format_value(o.restart_time) +
                    ", restart_rate=" + detail::format_value(o.restart_rate) + ")";
           });

  nb::class_<Fic>(m, "FractalImpedance",
                  "N independent fractal impedance axes (paper 000 Alg. 1, paper 001 Alg. 1).\n\n"
                  "rule: 'antagonist' (paper 001, no force jump at the entry), 'original' (paper 000), or\n"
                  "'continuous' (no force step at any switch; docs/theory.md).\n"
                  "rest_band v_rest [m/s or rad/s]: |de/dt| < v_rest is at rest, a scalar or one per axis.\n"
                  "rest_phase: 'diverging' (rest is a plain spring, the papers) or 'unchanged' (rest keeps\n"
                  "the phase: a hysteresis of the phase test, the sampled-data law).\n"
                  "damping D [N s/m or N m s/rad]: passive -D v on the measured velocity, a scalar or one\n"
                  "per axis.\n"
                  "hold_period T [s] > 0 enables the hold-averaged force (docs/theory.md), with\n"
                  "delay_ticks d, the ticks the measurement is late (the hold averages over the\n"
                  "predicted true error path [e - d T v, e - d T v + T de]).\n"
                  "An axis converges only while its error lies between 0 and x_max, so\n"
                  "|h| <= peak_force + D |v| on any input. The public implementation of paper 000 is\n"
                  "rule='original', rest_band=1e-2, error_rate = -measured velocity.")
      .def(nb::new_(&make_fic), "profiles"_a, "rule"_a = ConvergenceRule::antagonist, "rest_band"_a = 0.0,
           "rest_phase"_a = RestPhase::diverging, "damping"_a = 0.0, "hold_period"_a = 0.0, "delay_ticks"_a = 0.0)
      .def(nb::new_([](const std::vector<Profile>& profiles, const std::vector<FicOptions>& options) {
             return Fic(profiles, options);
           }), "profiles"_a, "options"_a, "One profile and one FicOptions per axis.")
      .def_static("pose", [](const Profile& translation, const Profile& rotation, nb::handle rule,
                             nb::handle rest_band, nb::handle rest_phase, nb::handle damping,
                             double hold_period, double delay_ticks) {
             std::vector<Profile> profiles(3, translation);
             profiles.insert(profiles.end(), 3, rotation);
             return make_fic(profiles, rule, rest_band, rest_phase, damping, hold_period, delay_ticks);
           }, "translation"_a, "rotation"_a, "rule"_a = ConvergenceRule::antagonist, "rest_band"_a = 0.0,
           "rest_phase"_a = RestPhase::diverging, "damping"_a = 0.0, "hold_period"_a = 0.0, "delay_ticks"_a = 0.0,
           "Six axes [x, y, z, rx, ry, rz]: the translation profile thrice, then the rotation one.")
      .def_static("position", [](const Profile& profile, nb::handle rule, nb::handle rest_band,
                                 nb::handle rest_phase, nb::handle damping, double hold_period,
                                 double delay_ticks) {
             return make_fic(std::vector<Profile>(3, profile), rule, rest_band, rest_phase, damping, hold_period,
                             delay_ticks);
           }, "profile"_a, "rule"_a = ConvergenceRule::antagonist, "rest_band"_a = 0.0, "rest_phase"_a = RestPhase::diverging,
           "damping"_a = 0.0, "hold_period"_a = 0.0, "delay_ticks"_a = 0.0, "Three translation axes [x, y, z].")
      .def("update", &fic_update, "error"_a, "error_rate"_a, "velocity"_a = nb::none(),
           "One tick: error e = x_d - x, its rate de/dt and the measured velocity v (default\n"
           "-de/dt, a still target). Returns the force h [N or N m]; always finite (a non-finite\n"
           "input gives 0 on its axis and latches `fault`).")
      .def("update", [](Fic& fic, nb::handle error, nb::handle error_rate, nb::handle velocity) {
             std::optional<VectorX> measured;
             if (!velocity.is_none()) measured = to_vector(velocity);
             return fic_update(fic, to_vector(error), to_vector(error_rate), measured);
           }, "error"_a, "error_rate"_a, "velocity"_a = nb::none(),
           "The same for sequences or scalars (converted with numpy.asarray).")
      .def("retune", [](Fic& fic, std::size_t axis, const Profile& profile) {
             fic.axis(checked_axis(fic, axis, "FractalImpedance.retune")).retune(profile);
           }, "axis"_a, "profile"_a, "Replaces one axis's profile; its phase and x_max are kept.")
      .def("configure", [](Fic& fic, std::size_t axis, nb::handle rule,
                           std::optional<double> rest_band, nb::handle rest_phase,
                           std::optional<double> damping, std::optional<double> hold_period,
                           std::optional<double> delay_ticks, std::optional<double> restart_time,
                           std::optional<double> restart_rate) {
             FicAxis& target = fic.axis(checked_axis(fic, axis, "FractalImpedance.configure"));
             FicOptions options = target.options();
             if (!rule.is_none()) options.rule = parse_rule(rule);
             if (rest_band) options.rest_band = *rest_band;
             if (!rest_phase.is_none()) options.rest_phase = parse_rest_phase(rest_phase);
             if (damping) options.damping = *damping;
             if (hold_period) options.hold_period = *hold_period;
             if (delay_ticks) options.delay_ticks = *delay_ticks;
             if (restart_time) options.restart_time = *restart_time;
             if (restart_rate) options.restart_rate = *restart_rate;
             options.validate("FractalImpedance.configure");
             target.configure(options);
           }, "axis"_a, "rule"_a = nb::none(), "rest_band"_a = nb::none(), "rest_phase"_a = nb::none(),
           "damping"_a = nb::none(), "hold_period"_a = nb::none(), "delay_ticks"_a = nb::none(),
           "restart_time"_a = nb::none(), "restart_rate"_a = nb::none(),
           "Changes one axis's options between ticks (None keeps an option); its phase and x_max\n"
           "are kept. Invalid values raise ConfigError and change nothing.")
      .def("options", [](const Fic& fic, std::size_t axis) {
             return fic.axis(checked_axis(fic, axis, "FractalImpedance.options")).options();
           }, "axis"_a, "One axis's FicOptions.")
      .def("reset", &Fic::reset, "Forgets every axis's phase and x_max, and clears the fault.")
      .def("clear_fault", &Fic::clear_fault)
      .def_prop_ro("fault", &Fic::fault, "True once any update had a non-finite input (latched).")
      .def_prop_ro("force", [](const Fic& fic) { return VectorX(fic.force()); },
                   "The force returned by the last update.")
      .def_prop_ro("peak_error", [](const Fic& fic) {
             return per_axis<double>(fic, [](const FicAxis& a) { return a.peak_error(); });
           }, "x_max per axis [m or rad]: the error at the end of the last divergence.")
      .def_prop_ro("diverging", [](const Fic& fic) {
             return per_axis<bool>(fic, [](const FicAxis& a) { return a.diverging(); });
           }, "The phase of each axis at the last update.")
      .def_prop_ro("convergence_stiffness", [](const Fic& fic) {
             return per_axis<double>(fic, [](const FicAxis& a) { return a.convergence_stiffness(); });
           }, "K_c per axis (0 while diverging).")
      .def_prop_ro("stored_energy", [](const Fic& fic) {
             return per_axis<double>(fic, [](const FicAxis& a) { return a.stored_energy(); });
           }, "The storage function per axis [J] at the last update (docs/theory.md, Energy).")
      .def_prop_ro("profiles", [](const Fic& fic) {
             std::vector<Profile> profiles;
             for (std::size_t i = 0; i < fic.size(); ++i) profiles.push_back(fic.axis(i).profile());
             return profiles;
           })
      .def_prop_ro("rule", [](const Fic& fic) { return enum_name(fic.axis(0).options().rule); })
      .def_prop_ro("rest_band", [](const Fic& fic) {
             return per_axis<double>(fic, [](const FicAxis& a) { return a.options().rest_band; });
           }, "v_rest per axis [m/s or rad/s].")
      .def_prop_ro("rest_phase", [](const Fic& fic) { return enum_name(fic.axis(0).options().rest_phase); })
      .def_prop_ro("damping", [](const Fic& fic) {
             return per_axis<double>(fic, [](const FicAxis& a) { return a.options().damping; });
           }, "D per axis [N s/m or N m s/rad].")
      .def_prop_ro("hold_period", [](const Fic& fic) { return fic.axis(0).options().hold_period; })
      .def_prop_ro("delay_ticks", [](const Fic& fic) { return fic.axis(0).options().delay_ticks; })
      .def("__len__", &Fic::size)
      .def("__repr__", [](const Fic& fic) {
             return "FractalImpedance(" + std::to_string(fic.size()) + " axes, rule='" +
                    enum_name(fic.axis(0).options().rule) + "')";
           });
}

}  // namespace agonist::bindings
