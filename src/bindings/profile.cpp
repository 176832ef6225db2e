// agonist._core: the bindings of include/agonist/profile.hpp.
#include "common.hpp"

namespace agonist::bindings {
namespace {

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

/// A profile whose linear region ends above F_max (K_0 x_0 > F_max) peaks at K_0 x_0 and falls to
/// F_max just past x_0. Paper 001's rotary case does that on purpose, so it is allowed, with a
/// UserWarning naming the fields and the peak force (an error where warnings are errors).
void warn_if_peak_above_max_force(const Sigmoid& profile) {
  const double linear_end = profile.stiffness() * profile.linear_limit();
  if (!(linear_end > profile.max_force())) return;
  std::ostringstream text;
  text.precision(6);
  text << "Sigmoid: stiffness x linear_limit = " << linear_end << " N (or N m) is above max_force = "
       << profile.max_force() << ": the force peaks at " << profile.peak_force()
       << " at linear_limit and falls to max_force just past it (peak_force = " << profile.peak_force()
       << "); give max_force >= stiffness x linear_limit for a force that never falls";
  if (PyErr_WarnEx(PyExc_UserWarning, text.str().c_str(), 1) < 0) throw nb::python_error();
}

}  // namespace

void bind_profile(nb::module_& m) {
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
      .def("__init__",
           [](Sigmoid* self, double stiffness, double linear_limit, double saturation, double max_force,
              double shape) {
             new (self) Sigmoid(stiffness, linear_limit, saturation, max_force, shape);
             warn_if_peak_above_max_force(*self);
           },
           "stiffness"_a, "linear_limit"_a, "saturation"_a, "max_force"_a, "shape"_a = 20.0)
      .def_static("_sized",
                  [](double stiffness, double linear_limit, double saturation, double max_force, double shape) {
                    return Sigmoid(stiffness, linear_limit, saturation, max_force, shape);
                  },
                  "stiffness"_a, "linear_limit"_a, "saturation"_a, "max_force"_a, "shape"_a = 20.0,
                  "The same profile without the warning: for the sizing's own profiles (agonist.design), "
                  "which may peak above max_force by design.");

  nb::class_<Linear, Profile>(m, "Linear", "The linear profile F = K_0 e (no saturation).")
      .def(nb::init<double>(), "stiffness"_a);
}

}  // namespace agonist::bindings
