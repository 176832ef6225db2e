// agonist: sizing a fractal impedance axis for a sampled-data loop (docs/theory.md, "The
// sampled-data law"): the loop gain of a slope under a zero-order hold, the steepest slopes an
// axis presents (its profile and its convergence spring), and the band widening that brings
// them under a bound.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "agonist/validation.hpp"
#include "agonist/fic.hpp"
#include "agonist/profile.hpp"

namespace agonist {

/// a = k T^2 / m [-]: the discrete loop gain of a slope k [N/m or N m/rad] acting on an
/// effective mass m [kg or kg m^2] under a zero-order hold of period T [s]. A spring is stable
/// under the hold for a < 4 without delay and for a < 1 with one tick of delay; the noise
/// through the slope sets a much lower practical bound (about 0.01-0.03 at 1 kHz).
inline double loop_gain(double slope, double period, double mass) noexcept {
  return slope * period * period / mass;
}

/// The slope a rule presents in the linear region (x_max <= x_0) [N/m or N m/rad]: the papers'
/// convergence stiffness 2 K_0, or the continuous rule's reload slope (L + 1) K_0. Widening the
/// band cannot lower it.
inline double linear_region_slope(double stiffness, ConvergenceRule rule) noexcept {
  return (rule == ConvergenceRule::continuous ? kContinuousDescentRatio + 1.0 : 2.0) * stiffness;
}

namespace detail {

/// The point where f changes sign between low (f > 0) and high (f <= 0), by bisection.
template <typename Function>
double bisect_sign_change(Function f, double low, double high) noexcept {
  for (int i = 0; i < 200 && high - low > 1e-15 * high; ++i) {
    const double middle = 0.5 * (low + high);
    (f(middle) > 0.0 ? low : high) = middle;
  }
  return 0.5 * (low + high);
}

/// A sigmoid's positive side as one band rising from x~_0 to x~_b (see Profile).
inline BandSideTable sigmoid_side(const Profile& profile) noexcept {
  const Band band{profile.linear_limit(), profile.saturation(), profile.max_force()};
  return BandSideTable(profile.stiffness(), profile.linear_limit(), &band, 1, profile.shape());
}

/// Visits every point x >= x~_0 of one side where F(x)/x or, when `energy_ratio`, E(x)/x^2 can
/// peak (as magnitudes). Each band is a plateau [x_{j-1}, r_j) and a rise [r_j, x_j). With
/// g = F' x - F (the sign of (F/x)') and q = F x - 2 E (that of (E/x^2)', q' = g): on a plateau
/// and beyond the last breakpoint g = -F < 0; on a rise g falls when dF > 0 (F'' < 0) and is
/// negative when dF < 0. So F/x peaks at a rise's start or at g's root in it; q falls on every
/// piece but a rising band, where it is concave: E/x^2 peaks at a piece's ends or where q goes
/// from + to -, found after q's own peak (g's root) by bisection; beyond x_n,
/// q = 2 (F_n x_n - E_n) - F_n x, whose root 2 (x_n - E_n/F_n) is exact. Every breakpoint is
/// visited too.
template <typename Visit>
void visit_ratio_peaks(const BandSideTable& side, bool energy_ratio, Visit visit) noexcept {
  auto force = [&](double x) { return side.force_beyond_linear(x); };
  auto energy = [&](double x) { return side.energy_beyond_linear(x); };
  auto q = [&](double x) { return force(x) * x - 2.0 * energy(x); };
  // The piece [low, high], where q falls from `peak` (low, or g's root) on.
  auto piece = [&](double low, double peak, double high) {
    visit(low);
    visit(peak);
    visit(high);
    if (energy_ratio && q(peak) > 0.0 && q(high) < 0.0) visit(bisect_sign_change(q, peak, high));
  };
  visit(side.linear_limit());
  for (int j = 0; j < side.count(); ++j) {
    const BandSegment& s = side.segment(j);
    if (s.rise_start > s.start) piece(s.start, s.start, s.rise_start);
    const double last = std::nextafter(s.end, 0.0);
    double peak = s.rise_start;
    if (s.step > 0.0) {
      // g = F' x - F on the rise, F' = (dF/b) exp(-(x - r)/b)
      auto g = [&](double x) {
        return s.step * s.inverse_b * std::exp((s.rise_start - x) * s.inverse_b) * x - force(x);
      };
      peak = g(s.rise_start) <= 0.0 ? s.rise_start : g(last) >= 0.0 ? last : bisect_sign_change(g, s.rise_start, last);
    }
    piece(s.rise_start, peak, last);
  }
  visit(side.end());
  const double beyond = 2.0 * (side.end() - energy(side.end()) / side.last_level());
  if (energy_ratio && beyond > side.end()) visit(beyond);
}

/// The sides of a sigmoid (one band, both sides alike) or of a bands profile, and the visit of
/// every candidate peak of each side's F/x or E/x^2 (visit_ratio_peaks) as a signed error.
template <typename Visit>
void visit_profile_peaks(const Profile& profile, bool energy_ratio, Visit visit) noexcept {
  if (const BandTable* table = profile.band_table()) {
    visit_ratio_peaks(table->side(false), energy_ratio, [&](double x) { visit(x); });
    visit_ratio_peaks(table->side(true), energy_ratio, [&](double x) { visit(-x); });
  } else {
    visit_ratio_peaks(sigmoid_side(profile), energy_ratio, [&](double x) { visit(x); });
  }
}

}  // namespace detail

/// The largest convergence stiffness K_c(x_max) [N/m or N m/rad] over every peak error x_max,
/// for a rule: 2 K_0 inside the linear region, then 2 F(x_max)/x_max (antagonist) or
/// 4 E(x_max)/x_max^2 (original), maximised band by band over each side of a sigmoid (one band)
/// or a bands profile (detail::visit_ratio_peaks). A linear profile gives 2 K_0.
/// For the continuous rule, the largest reload slope k_up = L F(x)/x + max(0, -min F') + max F'
/// (min and max over |e| <= |x|, both sides): (L + 1) K_0 inside the linear region, and beyond it
/// the largest k_up over the candidate peaks of F/x of both sides, each taken on both sides:
/// the slope terms change only at a rise start of either side (a breakpoint, visited), and
/// between two of them F/x peaks at a candidate or at their ends.
inline double max_convergence_stiffness(const Profile& profile, ConvergenceRule rule) noexcept {
  const double k0 = profile.stiffness();
  const double linear = linear_region_slope(k0, rule);
  if (profile.kind() == ProfileKind::linear) return linear;
  const bool energy_ratio = rule == ConvergenceRule::original;
  double best = linear;
  if (rule == ConvergenceRule::continuous) {
    auto reload = [&](double x) {
      const Profile::SlopeRange range = profile.slope_range(std::abs(x));
      return kContinuousDescentRatio * profile.force(x) / x + std::max(0.0, -range.low) + std::max(0.0, range.high);
    };
    detail::visit_profile_peaks(profile, false, [&](double x) { best = std::max({best, reload(x), reload(-x)}); });
    return best;
  }
  // At and below a side's x~_0 the ratio is the linear region's 2 K_0 (`linear`): the rounding
  // of F(x_0)/x_0 or E(x_0)/x_0^2 must not raise it.
  const detail::BandTable* table = profile.band_table();
  const double positive_limit = table ? table->side(false).linear_limit() : profile.linear_limit();
  const double negative_limit = table ? table->side(true).linear_limit() : profile.linear_limit();
  const double factor = energy_ratio ? 4.0 : 2.0;
  detail::visit_profile_peaks(profile, energy_ratio, [&](double x) {
    if (std::abs(x) <= (x < 0.0 ? negative_limit : positive_limit)) return;
    best = std::max(best, factor * (energy_ratio ? profile.energy(x) / (x * x) : profile.force(x) / x));
  });
  return best;
}

/// The steepest slope an axis presents [N/m or N m/rad]: the larger of the profile's slope
/// (`Profile::max_slope`) and its largest convergence stiffness.
inline double max_axis_slope(const Profile& profile, ConvergenceRule rule) noexcept {
  return std::max(profile.max_slope(), max_convergence_stiffness(profile, rule));
}

/// The outcome of widening one profile's band for a sampled-data loop.
struct Widening {
  Profile profile;            ///< the widened profile (K_0, x_0, the levels and S unchanged)
  bool feasible = true;       ///< false when no band meets the bound (the linear region's slope breaks it)
  double gain_before = 0.0;   ///< a of the steepest slope of the original profile [-]
  double gain_after = 0.0;    ///< a of the steepest slope of the widened profile [-]
};

namespace detail {

/// A side's bands stretched by lambda about its x~_0: r_j' = x~_0 + lambda (r_j - x~_0), and the
/// same for x_j. Every rise is lambda times wider, so its slopes are lambda times lower.
inline BandSide stretched(const BandSide& side, double lambda) {
  BandSide result = side;
  for (Band& band : result.bands) {
    band.rise_start = side.linear_limit + lambda * (band.rise_start - side.linear_limit);
    band.end = side.linear_limit + lambda * (band.end - side.linear_limit);
  }
  return result;
}

/// The profile with its band (a sigmoid: x_b' = x_0 + lambda (x_b - x_0)) or its bands (each
/// side, see stretched) widened by a factor lambda >= 1.
inline Profile widened(const Profile& profile, double lambda) {
  if (const BandTable* table = profile.band_table())
    return Bands(table->stiffness(), stretched(table->positive(), lambda), stretched(table->negative(), lambda),
                 table->shape());
  ProfileParameters q = profile.parameters();
  q.saturation = q.linear_limit + lambda * (q.saturation - q.linear_limit);
  return Profile(q);
}

/// The steepest band slope [N/m or N m/rad] that the axis presents under `rule`: max_j dF_j / b_j
/// over the rising bands, and for the continuous rule over the falling ones too as |dF_j| / b_j
/// (its reload slope counts max(0, -min F'), see max_convergence_stiffness); 0 when none counts.
/// Each is lambda times lower once the bands are lambda times wider, so widen_for_sampling's
/// closed form lambda never exceeds the smallest that meets the bound.
inline double steepest_counted_band_slope(const BandSideTable& side, ConvergenceRule rule) noexcept {
  const SlopeBounds slopes = side.steepest_band_slopes();
  return std::max({0.0, slopes.high, rule == ConvergenceRule::continuous ? -slopes.low : 0.0});
}

}  // namespace detail

/// Widens the band of a sigmoid, or every band of a bands profile, by one factor lambda >= 1 (the
/// rises lambda times wider about each side's x~_0, detail::widened) until every slope the axis
/// presents (profile and convergence spring, for `rule`) meets a = k T^2 / m <= max_gain for the
/// effective mass `mass` and the period `period`: first lambda = max(1, k_b T^2 / (max_gain m))
/// with k_b the steepest band slope the rule counts (detail::steepest_counted_band_slope), the
/// closed form for the profile's slope (for a rising sigmoid x_b' = max(x_b, x_0 + S dF T^2 /
/// (max_gain m))), then by bisection until the convergence spring meets it too. K_0, x_0, the levels (F_max) and S never change, and S is never reduced (that would
/// reopen the force step at x_b). When 2 K_0 T^2 / m >= max_gain no band helps: `feasible` is
/// false and the profile is returned unchanged (with the continuous rule: (L + 1) K_0, see
/// linear_region_slope). A linear profile is returned unchanged (feasible when that slope meets
/// the bound). Throws ConfigError on a non-positive period, mass or bound.
inline Widening widen_for_sampling(const Profile& profile, ConvergenceRule rule, double period, double mass,
                                   double max_gain) {
  const char* owner = "widen_for_sampling";
  detail::require_positive(owner, "period (T)", period);
  detail::require_positive(owner, "mass (m_eff)", mass);
  detail::require_positive(owner, "max_gain (a_max)", max_gain);
  auto gain = [&](const Profile& p) { return loop_gain(max_axis_slope(p, rule), period, mass); };
  Widening result{profile, true, gain(profile), gain(profile)};
  const double linear_gain = loop_gain(linear_region_slope(profile.stiffness(), rule), period, mass);
  if (linear_gain >= max_gain) {
    result.feasible = false;
    return result;
  }
  if (profile.kind() == ProfileKind::linear || result.gain_before <= max_gain) return result;
  const detail::BandTable* table = profile.band_table();
  const double steepest =
      table != nullptr ? std::max(detail::steepest_counted_band_slope(table->side(false), rule),
                                  detail::steepest_counted_band_slope(table->side(true), rule))
                       : detail::steepest_counted_band_slope(detail::sigmoid_side(profile), rule);
  double low = std::max(1.0, steepest * period * period / (max_gain * mass));
  if (gain(detail::widened(profile, low)) > max_gain) {
    double high = 2.0 * low;
    while (gain(detail::widened(profile, high)) > max_gain) {
      low = high;
      high *= 2.0;
      if (high > 1e12) {  // the bound is approached only asymptotically
        result.feasible = false;
        return result;
      }
    }
    for (int i = 0; i < 100 && high - low > 1e-9 * high; ++i) {
      const double middle = 0.5 * (low + high);
      (gain(detail::widened(profile, middle)) > max_gain ? low : high) = middle;
    }
    low = high;
  }
  result.profile = detail::widened(profile, low);
  result.gain_after = gain(result.profile);
  return result;
}

}  // namespace agonist
