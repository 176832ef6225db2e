// agonist._core: the thin nanobind layer over the header-only C++ core. No logic lives here
// beyond argument conversion, size checks and the Python-facing names.
#include <cstddef>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "agonist/agonist.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace agonist {
namespace {

using VectorX = Eigen::VectorXd;
using MatrixX = Eigen::MatrixXd;
using VectorRef = Eigen::Ref<const VectorX>;
using DoubleArray = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
using NumpyArray = nb::ndarray<nb::numpy, double>;
using Fic = FractalImpedance<Eigen::Dynamic>;
using Impedance = LinearImpedance<Eigen::Dynamic>;
using Projector = NullspaceProjection<Eigen::Dynamic, Eigen::Dynamic>;
using MatrixRef = Eigen::Ref<const MatrixX>;

/// Applies f elementwise to an array of any shape, returning a new NumPy array of that shape.
template <typename Function>
NumpyArray map_array(const DoubleArray& input, Function f) {
  const std::size_t count = input.size();
  auto* output = new double[count];
  for (std::size_t i = 0; i < count; ++i) output[i] = f(input.data()[i]);
  nb::capsule owner(output, [](void* data) noexcept { delete[] static_cast<double*>(data); });
  std::vector<std::size_t> shape(input.ndim());
  for (std::size_t axis = 0; axis < input.ndim(); ++axis) shape[axis] = input.shape(axis);
  return NumpyArray(output, input.ndim(), shape.data(), owner);
}

void require_size(const char* owner, const char* field, Eigen::Index expected, Eigen::Index got) {
  if (expected != got) detail::throw_size_error(owner, field, expected, got);
}

ConvergenceRule parse_rule(const std::string& rule) {
  if (rule == "antagonist") return ConvergenceRule::antagonist;
  if (rule == "original") return ConvergenceRule::original;
  throw ConfigError("FractalImpedance: rule must be 'antagonist' or 'original', got '" + rule + "'");
}

const char* rule_name(ConvergenceRule rule) {
  return rule == ConvergenceRule::original ? "original" : "antagonist";
}

OrientationError parse_orientation(const std::string& mode) {
  if (mode == "rotation_vector") return OrientationError::rotation_vector;
  if (mode == "euler_xyz") return OrientationError::euler_xyz;
  throw ConfigError("orientation: mode must be 'rotation_vector' or 'euler_xyz', got '" + mode + "'");
}

std::string profile_repr(const Profile& profile) {
  std::ostringstream text;
  text.precision(12);
  const ProfileParameters& p = profile.parameters();
  if (p.kind == ProfileKind::linear) {
    text << "Linear(stiffness=" << p.stiffness << ")";
  } else {
    text << "Sigmoid(stiffness=" << p.stiffness << ", linear_limit=" << p.linear_limit
         << ", saturation=" << p.saturation << ", max_force=" << p.max_force << ", shape=" << p.shape
         << ")";
  }
  return text.str();
}

RestPhase parse_rest_phase(const std::string& phase) {
  if (phase == "diverging") return RestPhase::diverging;
  if (phase == "unchanged") return RestPhase::unchanged;
  throw ConfigError("FractalImpedance: rest_phase must be 'diverging' or 'unchanged', got '" + phase + "'");
}

const char* rest_phase_name(RestPhase phase) {
  return phase == RestPhase::unchanged ? "unchanged" : "diverging";
}

/// A scalar, or one value per axis, as `count` values (field names the option in errors).
std::vector<double> per_axis_values(nb::handle values, std::size_t count, const char* field);

/// One FicOptions per axis; rest_band and damping may differ per axis.
std::vector<FicOptions> make_options(std::size_t count, const std::string& rule, nb::handle rest_band,
                                     const std::string& rest_phase, nb::handle damping, double hold_period,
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

Fic make_fic(const std::vector<Profile>& profiles, const std::string& rule, nb::handle rest_band,
             const std::string& rest_phase, nb::handle damping, double hold_period, double delay_ticks) {
  return Fic(profiles, make_options(profiles.size(), rule, rest_band, rest_phase, damping, hold_period, delay_ticks));
}

template <typename Value, typename Getter>
Eigen::Matrix<Value, Eigen::Dynamic, 1> per_axis(const Fic& fic, Getter get) {
  Eigen::Matrix<Value, Eigen::Dynamic, 1> values(static_cast<Eigen::Index>(fic.size()));
  for (std::size_t i = 0; i < fic.size(); ++i) values[static_cast<Eigen::Index>(i)] = get(fic.axis(i));
  return values;
}

/// Any array-like (sequence, scalar, array of another dtype) as a float64 NumPy array.
nb::object as_float_array(nb::handle values) {
  return nb::module_::import_("numpy").attr("asarray")(values, "dtype"_a = "float64");
}

/// Any array-like flattened to a vector (a scalar gives one entry).
VectorX to_vector(nb::handle values) {
  return nb::cast<VectorX>(as_float_array(values).attr("reshape")(-1));
}

std::vector<double> per_axis_values(nb::handle values, std::size_t count, const char* field) {
  const VectorX vector = to_vector(values);
  if (vector.size() == 1) return std::vector<double>(count, vector[0]);
  require_size("FractalImpedance", field, static_cast<Eigen::Index>(count), vector.size());
  return std::vector<double>(vector.data(), vector.data() + vector.size());
}

/// A square matrix from a 1-D array-like (its diagonal) or a 2-D one.
MatrixX to_matrix(nb::handle values, const char* field) {
  nb::object array = as_float_array(values);
  const auto ndim = nb::cast<std::size_t>(array.attr("ndim"));
  if (ndim == 1) return nb::cast<VectorX>(array).asDiagonal();
  if (ndim == 2) return nb::cast<MatrixX>(array);
  throw ConfigError(std::string("LinearImpedance: ") + field + " must be a 1-D diagonal or a 2-D matrix, got " +
                    std::to_string(ndim) + " dimensions");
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

VectorX impedance_update(Impedance& impedance, const VectorRef& error, const VectorRef& velocity) {
  const auto n = static_cast<Eigen::Index>(impedance.size());
  require_size("LinearImpedance.update", "error", n, error.size());
  require_size("LinearImpedance.update", "velocity", n, velocity.size());
  return impedance.update(error, velocity);
}

}  // namespace
}  // namespace agonist

NB_MODULE(_core, m) {
  using namespace agonist;
  m.doc() = "agonist's C++ core: force profiles, fractal impedance, linear impedance, pose errors.";
  m.attr("__version__") = kVersion;

  nb::exception<ConfigError>(m, "ConfigError", PyExc_ValueError);

  nb::class_<Profile>(m, "Profile",
                      "A per-axis force profile F(e) with its energy E(e); see Sigmoid and Linear.")
      .def("force", [](const Profile& p, double e) { return p.force(e); }, "error"_a,
           "F(e) [N or N m] for an error e [m or rad].")
      .def("force", [](const Profile& p, const DoubleArray& e) {
             return map_array(e, [&p](double value) { return p.force(value); });
           }, "error"_a, "F(e) elementwise for a NumPy array of errors.")
      .def("energy", [](const Profile& p, double e) { return p.energy(e); }, "error"_a,
           "E(e) [J], the integral of F from 0 to e (paper 000 eq. 7).")
      .def("energy", [](const Profile& p, const DoubleArray& e) {
             return map_array(e, [&p](double value) { return p.energy(value); });
           }, "error"_a, "E(e) elementwise for a NumPy array of errors.")
      .def_prop_ro("kind", [](const Profile& p) {
             return p.kind() == ProfileKind::sigmoid ? "sigmoid" : "linear";
           })
      .def_prop_ro("stiffness", &Profile::stiffness, "K_0 [N/m or N m/rad].")
      .def_prop_ro("linear_limit", &Profile::linear_limit, "x~_0 [m or rad] (inf when linear).")
      .def_prop_ro("saturation", &Profile::saturation, "x~_b [m or rad] (inf when linear).")
      .def_prop_ro("max_force", &Profile::max_force, "F_max [N or N m] (inf when linear).")
      .def_prop_ro("shape", &Profile::shape, "S [-].")
      .def_prop_ro("peak_force", &Profile::peak_force, "sup |F| = max(F_max, K_0 x_0).")
      .def_prop_ro("max_slope", &Profile::max_slope,
                   "The largest slope dF/de, max(K_0, S dF/(x_b - x_0)) (k_max of docs/theory.md).")
      .def("__repr__", &profile_repr);

  nb::class_<Sigmoid, Profile>(m, "Sigmoid",
                               "The sigmoidal profile of paper 000 eq. 6. Units: stiffness K_0 "
                               "[N/m or N m/rad], linear_limit x~_0 and saturation x~_b [m or rad], "
                               "max_force F_max [N or N m], shape S [-].")
      .def(nb::init<double, double, double, double, double>(), "stiffness"_a, "linear_limit"_a,
           "saturation"_a, "max_force"_a, "shape"_a = 20.0);

  nb::class_<Linear, Profile>(m, "Linear", "The linear profile F = K_0 e (no saturation).")
      .def(nb::init<double>(), "stiffness"_a);

  nb::class_<Fic>(m, "FractalImpedance",
                  "N independent fractal impedance axes (paper 000 Alg. 1, paper 001 Alg. 1).\n\n"
                  "rule: 'antagonist' (paper 001, no force jump) or 'original' (paper 000).\n"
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
      .def(nb::new_(&make_fic), "profiles"_a, "rule"_a = "antagonist", "rest_band"_a = 0.0,
           "rest_phase"_a = "diverging", "damping"_a = 0.0, "hold_period"_a = 0.0, "delay_ticks"_a = 0.0)
      .def_static("pose", [](const Profile& translation, const Profile& rotation, const std::string& rule,
                             nb::handle rest_band, const std::string& rest_phase, nb::handle damping,
                             double hold_period, double delay_ticks) {
             std::vector<Profile> profiles(3, translation);
             profiles.insert(profiles.end(), 3, rotation);
             return make_fic(profiles, rule, rest_band, rest_phase, damping, hold_period, delay_ticks);
           }, "translation"_a, "rotation"_a, "rule"_a = "antagonist", "rest_band"_a = 0.0,
           "rest_phase"_a = "diverging", "damping"_a = 0.0, "hold_period"_a = 0.0, "delay_ticks"_a = 0.0,
           "Six axes [x, y, z, rx, ry, rz]: the translation profile thrice, then the rotation one.")
      .def_static("position", [](const Profile& profile, const std::string& rule, nb::handle rest_band,
                                 const std::string& rest_phase, nb::handle damping, double hold_period,
                                 double delay_ticks) {
             return make_fic(std::vector<Profile>(3, profile), rule, rest_band, rest_phase, damping, hold_period,
                             delay_ticks);
           }, "profile"_a, "rule"_a = "antagonist", "rest_band"_a = 0.0, "rest_phase"_a = "diverging",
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
      .def("_noop", [](Fic&, const VectorRef&, const VectorRef&) {}, "error"_a, "error_rate"_a,
           "Takes the same arguments as update and does nothing (binding-overhead baseline).")
      .def("retune", [](Fic& fic, std::size_t axis, const Profile& profile) {
             fic.axis(checked_axis(fic, axis, "FractalImpedance.retune")).retune(profile);
           }, "axis"_a, "profile"_a, "Replaces one axis's profile; its phase and x_max are kept.")
      .def("configure", [](Fic& fic, std::size_t axis, std::optional<std::string> rule,
                           std::optional<double> rest_band, std::optional<std::string> rest_phase,
                           std::optional<double> damping, std::optional<double> hold_period,
                           std::optional<double> delay_ticks) {
             FicAxis& target = fic.axis(checked_axis(fic, axis, "FractalImpedance.configure"));
             FicOptions options = target.options();
             if (rule) options.rule = parse_rule(*rule);
             if (rest_band) options.rest_band = *rest_band;
             if (rest_phase) options.rest_phase = parse_rest_phase(*rest_phase);
             if (damping) options.damping = *damping;
             if (hold_period) options.hold_period = *hold_period;
             if (delay_ticks) options.delay_ticks = *delay_ticks;
             options.validate("FractalImpedance.configure");
             target.configure(options);
           }, "axis"_a, "rule"_a = nb::none(), "rest_band"_a = nb::none(), "rest_phase"_a = nb::none(),
           "damping"_a = nb::none(), "hold_period"_a = nb::none(), "delay_ticks"_a = nb::none(),
           "Changes one axis's options between ticks (None keeps an option); its phase and x_max\n"
           "are kept. Invalid values raise ConfigError and change nothing.")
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
      .def_prop_ro("rule", [](const Fic& fic) { return rule_name(fic.axis(0).options().rule); })
      .def_prop_ro("rest_band", [](const Fic& fic) {
             return per_axis<double>(fic, [](const FicAxis& a) { return a.options().rest_band; });
           }, "v_rest per axis [m/s or rad/s].")
      .def_prop_ro("rest_phase", [](const Fic& fic) { return rest_phase_name(fic.axis(0).options().rest_phase); })
      .def_prop_ro("damping", [](const Fic& fic) {
             return per_axis<double>(fic, [](const FicAxis& a) { return a.options().damping; });
           }, "D per axis [N s/m or N m s/rad].")
      .def_prop_ro("hold_period", [](const Fic& fic) { return fic.axis(0).options().hold_period; })
      .def_prop_ro("delay_ticks", [](const Fic& fic) { return fic.axis(0).options().delay_ticks; })
      .def("__len__", &Fic::size)
      .def("__repr__", [](const Fic& fic) {
             return "FractalImpedance(" + std::to_string(fic.size()) + " axes, rule='" +
                    rule_name(fic.axis(0).options().rule) + "')";
           });

  m.def("loop_gain", &loop_gain, "slope"_a, "period"_a, "mass"_a,
        "a = k T^2 / m [-]: the discrete loop gain of a slope k [N/m or N m/rad] on an effective mass\n"
        "m [kg or kg m^2] under a zero-order hold of period T [s] (docs/theory.md).");
  m.def("max_convergence_stiffness", [](const Profile& profile, const std::string& rule) {
          return max_convergence_stiffness(profile, parse_rule(rule));
        }, "profile"_a, "rule"_a = "antagonist",
        "The largest convergence stiffness K_c(x_max) over every x_max [N/m or N m/rad].");
  m.def("max_axis_slope", [](const Profile& profile, const std::string& rule) {
          return max_axis_slope(profile, parse_rule(rule));
        }, "profile"_a, "rule"_a = "antagonist",
        "The steepest slope an FIC axis presents: its profile's or its convergence spring's.");
  nb::class_<Widening>(m, "Widening", "The outcome of widen_for_sampling.")
      .def_ro("profile", &Widening::profile, "The widened profile (K_0, x_0, F_max, S unchanged).")
      .def_ro("feasible", &Widening::feasible, "False when 2 K_0 T^2 / m already breaks the bound.")
      .def_ro("gain_before", &Widening::gain_before, "a of the steepest slope before [-].")
      .def_ro("gain_after", &Widening::gain_after, "a of the steepest slope after [-].");
  m.def("widen_for_sampling", [](const Profile& profile, const std::string& rule, double period, double mass,
                                 double max_gain) {
          return widen_for_sampling(profile, parse_rule(rule), period, mass, max_gain);
        }, "profile"_a, "rule"_a, "period"_a, "mass"_a, "max_gain"_a,
        "Widens the sigmoid band until every slope the axis presents meets k T^2 / m <= max_gain\n"
        "(period T [s], effective mass m [kg or kg m^2]); K_0, x_0, F_max and S are kept.\n"
        "Returns a Widening; `feasible` is False when the linear region's 2 K_0 breaks the bound.");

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
      .def("reset", &Impedance::reset)
      .def("clear_fault", &Impedance::clear_fault)
      .def_prop_ro("fault", &Impedance::fault)
      .def_prop_ro("stored_energy", &Impedance::stored_energy, "e^T K e / 2 [J] at the last update.")
      .def_prop_ro("stiffness", [](const Impedance& i) { return MatrixX(i.stiffness()); })
      .def_prop_ro("damping", [](const Impedance& i) { return MatrixX(i.damping()); })
      .def("__len__", &Impedance::size);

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
      .def_prop_ro("conditioning", &Projector::conditioning, "sigma_max / sigma_min of J W^-1 J^T.")
      .def_prop_ro("damping", &Projector::damping, "lambda^2 of the last update (0 when not near-singular).")
      .def_prop_ro("fault", &Projector::fault)
      .def_prop_ro("superposition", &Projector::superposition)
      .def_prop_ro("rows", &Projector::rows)
      .def_prop_ro("joints", &Projector::joints);

  nb::class_<SuccessiveProjection>(m, "SuccessiveProjector",
                                   "A hierarchy by successive projection: tau = tau_1 + N_1 tau_2 +\n"
                                   "N_12 tau_3 + ..., N_1..k the projector of [J_1; ...; J_k].")
      .def("__init__", [](SuccessiveProjection* self, const std::vector<Eigen::Index>& level_rows,
                          Eigen::Index joints, double singular_threshold, double max_damping) {
             new (self) SuccessiveProjection(level_rows, joints, ProjectionOptions{singular_threshold, max_damping});
           }, "level_rows"_a, "joints"_a, "singular_threshold"_a = ProjectionOptions{}.singular_threshold,
           "max_damping"_a = ProjectionOptions{}.max_damping)
      .def("set_weighting", [](SuccessiveProjection& p, nb::handle weighting) {
             p.set_weighting(nb::cast<MatrixX>(as_float_array(weighting)));
           }, "weighting"_a)
      .def("set_no_weighting", &SuccessiveProjection::set_no_weighting)
      .def("update", [](SuccessiveProjection& p, const MatrixRef& jacobian) { p.update(jacobian); }, "jacobian"_a)
      .def("update", [](SuccessiveProjection& p, const MatrixRef& jacobian, const MatrixRef& weighting) {
             p.update(jacobian, weighting);
           }, "jacobian"_a, "weighting"_a)
      .def("torque", [](SuccessiveProjection& p, const MatrixRef& level_torques) {
             require_size("SuccessiveProjector.torque", "level_torques rows", p.joints(), level_torques.rows());
             require_size("SuccessiveProjector.torque", "level_torques columns", p.levels(), level_torques.cols());
             return VectorX(p.torque(level_torques));
           }, "level_torques"_a, "level_torques: joints x levels, one column per level.")
      .def("nullspace", [](const SuccessiveProjection& p, std::size_t k) {
             if (static_cast<Eigen::Index>(k) + 1 >= p.levels())
               detail::throw_config_error("SuccessiveProjector.nullspace", "k", "< levels - 1", static_cast<double>(k));
             return MatrixX(p.projector(k).nullspace());
           }, "k"_a, "The projector into the nullspace of levels 1..k+1.")
      .def("clear_fault", &SuccessiveProjection::clear_fault)
      .def_prop_ro("fault", &SuccessiveProjection::fault)
      .def_prop_ro("levels", &SuccessiveProjection::levels)
      .def_prop_ro("joints", &SuccessiveProjection::joints);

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

  m.def("wrap_angle", &wrap_angle, "angle"_a, "An angle [rad] wrapped to (-pi, pi].");
  m.def("rotation_log", &rotation_log, "rotation"_a,
        "The rotation vector (axis times angle in [0, pi]) of a rotation matrix.");
  m.def("euler_xyz", &euler_xyz, "rotation"_a,
        "Roll, pitch, yaw [rad] about the fixed axes, R = Rz(yaw) Ry(pitch) Rx(roll).");
  m.def("orientation_error", [](const Matrix3d& desired, const Matrix3d& measured, const std::string& mode) {
          return orientation_error(desired, measured, parse_orientation(mode));
        }, "desired"_a, "measured"_a, "mode"_a = "rotation_vector",
        "Orientation error [rad] in the world frame: 'rotation_vector' log(R_d R^T) or\n"
        "'euler_xyz' (differences of roll-pitch-yaw, wrapped).");
  m.def("pose_error", [](const Vector3d& desired_position, const Matrix3d& desired_rotation,
                         const Vector3d& position, const Matrix3d& rotation, const std::string& mode) {
          return pose_error(desired_position, desired_rotation, position, rotation, parse_orientation(mode));
        }, "desired_position"_a, "desired_rotation"_a, "position"_a, "rotation"_a,
        "mode"_a = "rotation_vector", "[p_d - p; orientation_error(R_d, R)] [m; rad].");
}
