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

/// The largest convergence stiffness K_c(x_max) [N/m or N m/rad] over every peak error x_max,
/// for a rule: 2 K_0 inside the linear region, then 2 F(x_max)/x_max (antagonist) or
/// 4 E(x_max)/x_max^2 (original), whose maxima lie where F x = F (x) x, resp. F x = 2 E, beyond
/// x_0 (found by bisection; both conditions change sign once there). A linear profile gives 2 K_0.
/// For the continuous rule, the largest reload slope k_up = L F(x)/x + max(0, -min F') + max F'
/// (min and max over |e| <= x): (L + 1) K_0 inside the linear region, and beyond it L times the
/// largest F/x plus the band's slope at x_0 (and K_0).
inline double max_convergence_stiffness(const Profile& profile, ConvergenceRule rule) noexcept {
  const double k0 = profile.stiffness();
  const double linear = linear_region_slope(k0, rule);
  if (profile.kind() == ProfileKind::linear) return linear;
  const double x0 = profile.linear_limit(), xb = profile.saturation();
  const double b = (xb - x0) / profile.shape();
  const double slope_at_x0 = (profile.max_force() - k0 * x0) / b;
  auto slope = [&](double x) { return std::max(slope_at_x0 * std::exp(-(x - x0) / b), 0.0); };
  // g(x) = F'(x) x - F(x) falls from x_0 (F''< 0 in the band): its root maximises F/x.
  auto g = [&](double x) { return x < xb ? slope(x) * x - profile.force(x) : -profile.force(x); };
  auto bisect = [](auto f, double low, double high) {
    for (int i = 0; i < 200 && high - low > 1e-15 * high; ++i) {
      const double middle = 0.5 * (low + high);
      (f(middle) > 0.0 ? low : high) = middle;
    }
    return 0.5 * (low + high);
  };
  if (rule == ConvergenceRule::continuous) {
    // F/x beyond x_0 is largest at x_0 when the band starts no steeper than K_0, else at g's root.
    const double x_f = slope_at_x0 <= k0 ? x0 : bisect(g, x0, xb);
    const double secant = profile.force(x_f) / x_f;
    const Profile::SlopeRange range = profile.slope_range(xb);
    return std::max(linear, kContinuousDescentRatio * secant + std::max(0.0, -range.low) + std::max(0.0, range.high));
  }
  if (slope_at_x0 <= k0) return linear;  // F/x and E/x^2 only fall beyond x_0
  // q(x) = F(x) x - 2 E(x) rises while g > 0 and then falls: its root beyond x_0 maximises E/x^2.
  auto q = [&](double x) { return profile.force(x) * x - 2.0 * profile.energy(x); };
  const double x_f = bisect(g, x0, xb);
  if (rule == ConvergenceRule::antagonist) return std::max(2.0 * k0, 2.0 * profile.force(x_f) / x_f);
  double high = std::max(xb, x_f);
  while (q(high) > 0.0 && high < 1e12 * xb) high *= 2.0;
  const double x_e = bisect(q, x_f, high);
  return std::max(2.0 * k0, 4.0 * profile.energy(x_e) / (x_e * x_e));
}

/// The steepest slope an axis presents [N/m or N m/rad]: the larger of the profile's slope
/// (`Profile::max_slope`) and its largest convergence stiffness.
inline double max_axis_slope(const Profile& profile, ConvergenceRule rule) noexcept {
  return std::max(profile.max_slope(), max_convergence_stiffness(profile, rule));
}

/// The outcome of widening one profile's band for a sampled-data loop.
struct Widening {
  Profile profile;            ///< the widened profile (K_0, x_0, F_max and S unchanged)
  bool feasible = true;       ///< false when no band meets the bound (the linear region's slope breaks it)
  double gain_before = 0.0;   ///< a of the steepest slope of the original profile [-]
  double gain_after = 0.0;    ///< a of the steepest slope of the widened profile [-]
};

/// Widens the sigmoid band of `profile` until every slope the axis presents (profile and
/// convergence spring, for `rule`) meets a = k T^2 / m <= max_gain for the effective mass
/// `mass` and the period `period`: first x_b' = max(x_b, x_0 + S dF T^2 / (max_gain m)), the
/// closed form for the profile's slope, then further by bisection until the convergence spring
/// meets it too. K_0, x_0, F_max and S never change, and S is never reduced (that would reopen
/// the force step at x_b). When 2 K_0 T^2 / m >= max_gain no band helps: `feasible` is false and
/// the profile is returned unchanged (with the continuous rule: (L + 1) K_0, see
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
  ProfileParameters p = profile.parameters();
  const double df = p.max_force - p.stiffness * p.linear_limit;
  auto with_band = [&](double saturation) {
    ProfileParameters q = p;
    q.saturation = saturation;
    return Profile(q);
  };
  double low = std::max(p.saturation, p.linear_limit + p.shape * std::abs(df) * period * period / (max_gain * mass));
  if (gain(with_band(low)) > max_gain) {
    double high = p.linear_limit + 2.0 * (low - p.linear_limit);
    while (gain(with_band(high)) > max_gain) {
      low = high;
      high = p.linear_limit + 2.0 * (high - p.linear_limit);
      if (high > 1e12 * p.saturation) {  // the bound is approached only asymptotically
        result.feasible = false;
        return result;
      }
    }
    for (int i = 0; i < 100 && high - low > 1e-9 * high; ++i) {
      const double middle = 0.5 * (low + high);
      (gain(with_band(middle)) > max_gain ? low : high) = middle;
    }
    low = high;
  }
  result.profile = with_band(low);
  result.gain_after = gain(result.profile);
  return result;
}

}  // namespace agonist
