// agonist._core: the bindings of include/agonist/profile.hpp.
#include "common.hpp"

namespace agonist::bindings {
namespace {

const char* kind_name(ProfileKind kind) {
  if (kind == ProfileKind::bands) return "bands";
  return kind == ProfileKind::sigmoid ? "sigmoid" : "linear";
}

void write_bands(std::ostringstream& text, const std::vector<Band>& bands) {
  text << "[";
  for (std::size_t j = 0; j < bands.size(); ++j)
    text << (j > 0 ? ", " : "") << "Band(rise_start=" << bands[j].rise_start << ", end=" << bands[j].end
         << ", level=" << bands[j].level << ")";
  text << "]";
}

bool same_bands(const BandSide& a, const BandSide& b) {
  if (a.linear_limit != b.linear_limit || a.bands.size() != b.bands.size()) return false;
  for (std::size_t j = 0; j < a.bands.size(); ++j)
    if (a.bands[j].rise_start != b.bands[j].rise_start || a.bands[j].end != b.bands[j].end ||
        a.bands[j].level != b.bands[j].level)
      return false;
  return true;
}

std::string profile_repr(const Profile& profile) {
  std::ostringstream text;
  text.precision(12);
  const ProfileParameters& p = profile.parameters();
  if (const detail::BandTable* table = profile.band_table()) {
    text << "Bands(stiffness=" << p.stiffness << ", linear_limit=" << table->positive().linear_limit << ", bands=";
    write_bands(text, table->positive().bands);
    text << ", shape=" << p.shape;
    if (!same_bands(table->positive(), table->negative())) {
      text << ", negative_linear_limit=" << table->negative().linear_limit << ", negative_bands=";
      write_bands(text, table->negative().bands);
    }
    text << ")";
  } else if (p.kind == ProfileKind::linear) {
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
      .def_prop_ro("kind", [](const Profile& p) { return kind_name(p.kind()); },
                   "'sigmoid', 'linear' or 'bands'.")
      .def_prop_ro("stiffness", &Profile::stiffness, "K_0 [N/m or N m/rad].")
      .def_prop_ro("linear_limit", &Profile::linear_limit,
                   "x~_0 [m or rad] (inf when linear; the smaller side's for bands).")
      .def_prop_ro("saturation", &Profile::saturation,
                   "x~_b [m or rad] (inf when linear; the larger last breakpoint for bands).")
      .def_prop_ro("max_force", &Profile::max_force, "F_max [N or N m] (inf when linear; sup |F| for bands).")
      .def_prop_ro("shape", &Profile::shape, "S [-].")
      .def_prop_ro("peak_force", &Profile::peak_force,
                   "sup |F| = max(F_max, K_0 x_0); for bands the largest level or K_0 x~_0 of both sides.")
      .def_prop_ro("max_slope", &Profile::max_slope,
                   "The largest slope dF/de, max(K_0, S dF/(x_b - x_0)) (k_max of docs/theory.md); "
                   "max(K_0, max_j dF_j/b_j) for bands.")
      .def("slope_range", [](const Profile& p, double magnitude) {
             const Profile::SlopeRange range = p.slope_range(magnitude);
             return nb::make_tuple(range.low, range.high);
           }, "magnitude"_a,
           "(lowest, highest) slope dF/de [N/m or N m/rad] over |e| <= magnitude [m or rad], magnitude >= 0.")
      .def_prop_ro("bands", [](const Profile& p) {
             return p.band_table() ? p.band_table()->positive().bands : std::vector<Band>{};
           }, "The positive side's bands (e > 0); empty unless kind is 'bands'.")
      .def_prop_ro("negative_bands", [](const Profile& p) {
             return p.band_table() ? p.band_table()->negative().bands : std::vector<Band>{};
           }, "The negative side's bands (e < 0, as magnitudes); empty unless kind is 'bands'.")
      .def_prop_ro("side_linear_limits", [](const Profile& p) {
             if (!p.band_table()) return nb::make_tuple(p.linear_limit(), p.linear_limit());
             return nb::make_tuple(p.band_table()->positive().linear_limit, p.band_table()->negative().linear_limit);
           }, "(x~_0 of e > 0, x~_0 of e < 0) [m or rad]; both linear_limit unless kind is 'bands'.")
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

  nb::class_<Band>(m, "Band",
                   "One band of a Bands profile: the force holds the previous level up to rise_start "
                   "[m or rad], then rises to level [N or N m] by end [m or rad].")
      .def(nb::init<double, double, double>(), "rise_start"_a, "end"_a, "level"_a)
      .def_ro("rise_start", &Band::rise_start, "r_j [m or rad].")
      .def_ro("end", &Band::end, "x_j [m or rad], the band's breakpoint.")
      .def_ro("level", &Band::level, "F_j [N or N m].")
      .def("__repr__", [](const Band& band) {
        std::ostringstream text;
        text.precision(12);
        write_bands(text, {band});
        return text.str().substr(1, text.str().size() - 2);
      });

  nb::class_<Bands, Profile>(m, "Bands",
                             "A multi-band profile (docs/theory.md, 'Multi-band profiles'): K_0 e up to "
                             "linear_limit x~_0 [m or rad], then up to 16 bands, each rising in its last part "
                             "(the sigmoid's branch with shape S [-]) to its level [N or N m]; F_n beyond the last "
                             "breakpoint. stiffness K_0 [N/m or N m/rad]. The negative side (e < 0) has the same "
                             "bands unless negative_linear_limit and negative_bands are given.")
      .def("__init__",
           [](Bands* self, double stiffness, double linear_limit, const std::vector<Band>& bands, double shape,
              std::optional<double> negative_linear_limit, std::optional<std::vector<Band>> negative_bands) {
             const BandSide positive{linear_limit, bands};
             const BandSide negative{negative_linear_limit.value_or(linear_limit), negative_bands.value_or(bands)};
             new (self) Bands(stiffness, positive, negative, shape);
           },
           nb::kw_only(), "stiffness"_a, "linear_limit"_a, "bands"_a, "shape"_a = 20.0,
           "negative_linear_limit"_a = nb::none(), "negative_bands"_a = nb::none());
}

}  // namespace agonist::bindings
