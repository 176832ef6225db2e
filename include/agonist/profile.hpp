// agonist: per-axis force profiles F(e) and their energies E(e) (paper 000, eqs. 6-7; docs/theory.md).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>

#include <Eigen/Core>

#include "agonist/band_table.hpp"
#include "agonist/errors.hpp"

namespace agonist {

enum class ProfileKind { sigmoid, linear, bands };

/// The numbers that define a profile. For a linear profile only `stiffness` is used. A bands
/// profile is not described by them (it is built by `Bands` from its bands); its `parameters()`
/// give K_0, the smaller x~_0 of its sides, the larger last breakpoint, sup |F| and S.
struct ProfileParameters {
  ProfileKind kind = ProfileKind::linear;
  double stiffness = 0.0;     ///< K_0 [N/m or N m/rad], slope of F for |e| < x0
  double linear_limit = 0.0;  ///< x~_0 [m or rad], end of the linear region
  double saturation = 0.0;    ///< x~_b [m or rad], error beyond which |F| = F_max
  double max_force = 0.0;     ///< F_max [N or N m]
  double shape = 20.0;        ///< S [-], how fast the sigmoid approaches F_max
};

/// A force profile: odd in e, with the energy E(e) = integral_0^e F(s) ds.
///
/// Sigmoid (paper 000 eq. 6), with b = (x_b - x_0)/S and dF = F_max - K_0 x_0:
///   F(e) = K_0 e                                         for |e| < x_0
///   F(e) = sgn(e) (dF (1 - exp(-(|e| - x_0)/b)) + K_0 x_0)  for x_0 <= |e| < x_b
///   F(e) = sgn(e) F_max                                  otherwise.
/// The sigmoid branch ends at dF (1 - exp(-S)) + K_0 x_0, so F jumps by dF exp(-S) at x_b (about
/// 1e-7 N for Table 1's values); eq. 6 is kept as written. K_0 x_0 > F_max is allowed (then F
/// peaks at x_0 and falls to F_max: `peak_force()` is K_0 x_0).
///
/// Linear: F(e) = K_0 e, E(e) = K_0 e^2 / 2, no saturation (the baseline law).
///
/// Bands (docs/theory.md, "Multi-band profiles"): on each side (e > 0 and e < 0, which may
/// differ) K_0 e up to that side's x~_0, then up to kMaxBands bands j = 1..n, each holding the
/// previous level F_{j-1} (F_0 = K_0 x~_0) from the previous breakpoint x_{j-1} (x_0 = x~_0) up to
/// its rise start r_j, then rising in its last part, with dF_j = F_j - F_{j-1} and
/// b_j = (x_j - r_j)/S:
///   |F| = F_{j-1} + dF_j (1 - exp(-(|e| - r_j)/b_j))   for r_j <= |e| < x_j,
/// and |F| = F_n beyond x_n. Each band is the sigmoid's branch, so F jumps by dF_j exp(-S) at each
/// x_j; E sums each band's exact integral from the breakpoints' energies (detail::BandTable).
/// One band with r_1 = x~_0 on both sides is the sigmoid.
///
/// A Profile is always valid: it is built by `Sigmoid`, `Linear`, `Bands` or
/// `Profile(parameters)`, which throw ConfigError, or checked without throwing by `Profile::check`.
class Profile {
 public:
  explicit Profile(const ProfileParameters& parameters) : parameters_(parameters) {
    if (const char* field = check(parameters)) {
      const double value = field_value(parameters, field);
      detail::throw_config_error(owner_name(parameters.kind), field, requirement(field), value);
    }
    precompute();
  }

  /// The name of the first invalid field of `parameters` (as used in error messages), or nullptr
  /// when they are valid. Never throws, never allocates: usable to retune inside a control loop.
  /// The bands kind is never valid here ("kind"): its bands are not in ProfileParameters.
  static const char* check(const ProfileParameters& p) noexcept {
    if (p.kind == ProfileKind::bands) return "kind";
    if (!std::isfinite(p.stiffness) || p.stiffness < 0.0) return "stiffness (K0)";
    if (p.kind == ProfileKind::linear) return nullptr;
    if (!std::isfinite(p.linear_limit) || p.linear_limit <= 0.0) return "linear_limit (x0)";
    if (!std::isfinite(p.saturation) || p.saturation <= p.linear_limit) return "saturation (xb)";
    if (!std::isfinite(p.max_force) || p.max_force <= 0.0) return "max_force (F_max)";
    if (!std::isfinite(p.shape) || p.shape <= 0.0) return "shape (S)";
    return nullptr;
  }

  /// F(e) [N or N m] for an error e [m or rad]. NaN in gives NaN out.
  ///
  /// The linear branch is one rounding of K0 e, the saturated one exact. The sigmoid branch uses
  /// plain exp: with u = (|e| - x0)/b, F = dF (1 - exp(-u)) + K0 x0 is well conditioned in
  /// absolute terms. With the unit roundoff r = 2^-53 and exp within one ulp:
  /// u carries a relative error <= 3r (the subtraction, the rounded 1/b, the product), which moves
  /// 1 - exp(-u) by at most u exp(-u) 3r <= 3r/e; exp(-u) adds <= 2r; 1 - exp(-u) is exact for
  /// exp(-u) >= 1/2 (Sterbenz) and adds <= r otherwise, so 1 - exp(-u) is within 4r absolutely.
  /// With |dF| <= max(F_max, K0 x0) = peak_force(), the roundings of dF (2r), of dF (1 - exp(-u))
  /// (r), of K0 x0 (r) and of the sum (r, as |F| <= peak_force() on this branch):
  ///   |F_computed - F(e)| <= 9 r peak_force() < 1e-15 peak_force().
  /// Where u is tiny, 1 - exp(-u) has lost its relative precision, but there F is dominated by
  /// K0 x0 and the absolute bound still holds; relative to F it is 9 r peak_force() / (K0 x0)
  /// near x0. expm1 (about twice the cost of exp) would only restore the relative precision of
  /// the small term dF (1 - exp(-u)) there.
  ///
  /// The sigmoid branch is chosen by one comparison (in_sigmoid_branch), and the linear or
  /// saturated value is then selected: on inputs that jump between branches from tick to tick each
  /// mispredicted branch costs about as much as the arithmetic. A NaN takes K0 e (NaN).
  double force(double e) const noexcept {
    if (parameters_.kind != ProfileKind::sigmoid)  // one comparison on the sigmoid's path
      return parameters_.kind == ProfileKind::linear ? k0_ * e : bands_->force(e);
    const double magnitude = std::abs(e);
    if (in_sigmoid_branch(magnitude))
      return std::copysign(df_ * (1.0 - std::exp((x0_ - magnitude) * inverse_b_)) + k0x0_, e);
    const double linear = k0_ * e, saturated = std::copysign(fmax_, e);
    return magnitude >= x0_ ? saturated : linear;
  }

  /// E(e) [J], the exact integral of F from 0 to e (paper 000 eq. 7). NaN in gives NaN out.
  ///
  /// Written as F_max |e| + (K0 x0^2 / 2 - F_max x0) + b dF expm1(-u), u = (min(|e|, xb) - x0)/b:
  /// expm1 keeps the last term's relative precision where u is tiny, which the storage and energy
  /// balance (differences of E over one tick) need. Beyond xb the last term is the constant
  /// b dF expm1(-(xb - x0)/b), computed once by the same operations.
  double energy(double e) const noexcept {
    if (parameters_.kind == ProfileKind::bands) return bands_->energy(e);
    if (std::isnan(e) || parameters_.kind == ProfileKind::linear) return 0.5 * k0_ * e * e;
    const double magnitude = std::abs(e);
    if (magnitude < x0_) return 0.5 * k0_ * e * e;
    if (magnitude >= xb_) return fmax_ * magnitude + energy_offset_ + saturated_energy_term_;
    return fmax_ * magnitude + energy_offset_ + std::expm1(-(magnitude - x0_) / b_) * b_ * df_;
  }

  /// F applied elementwise to an Eigen array or vector expression.
  template <typename Derived>
  auto force(const Eigen::ArrayBase<Derived>& e) const {
    return e.unaryExpr([this](double value) { return force(value); });
  }

  /// E applied elementwise to an Eigen array or vector expression.
  template <typename Derived>
  auto energy(const Eigen::ArrayBase<Derived>& e) const {
    return e.unaryExpr([this](double value) { return energy(value); });
  }

  ProfileKind kind() const noexcept { return parameters_.kind; }
  const ProfileParameters& parameters() const noexcept { return parameters_; }
  double stiffness() const noexcept { return k0_; }
  /// x~_0; +infinity for a linear profile; the smaller of the sides' x~_0 for bands.
  double linear_limit() const noexcept { return x0_; }
  /// x~_b; +infinity for a linear profile; the larger of the sides' last breakpoints for bands.
  double saturation() const noexcept { return xb_; }
  /// F_max; +infinity for a linear profile; sup |F| (= peak_force()) for bands.
  double max_force() const noexcept { return fmax_; }
  double shape() const noexcept { return parameters_.shape; }
  /// sup |F(e)|: max(F_max, K_0 x_0) for a sigmoid, +infinity for a linear profile, the largest of
  /// the levels and of K_0 x~_0 over both sides for bands.
  double peak_force() const noexcept { return std::max(fmax_, k0_ * x0_); }
  /// The largest slope dF/de: max(K_0, S dF / (x_b - x_0)) for a sigmoid (k_max of docs/theory.md), K_0
  /// for a linear profile, max(K_0, max_j dF_j / b_j) over both sides for bands. Under a
  /// zero-order hold of period T this slope acts like a negative damping k_max T / 2.
  double max_slope() const noexcept {
    if (parameters_.kind == ProfileKind::linear) return k0_;
    if (parameters_.kind == ProfileKind::bands) {
      const double positive = bands_->side(false).steepest_band_slopes().high;
      return std::max({k0_, positive, bands_->side(true).steepest_band_slopes().high});
    }
    return std::max(k0_, df_ / b_);
  }

  /// The smallest and the largest slope dF/de [N/m or N m/rad] over |e| <= magnitude (magnitude
  /// >= 0): K_0 inside the linear region; beyond x_0 the band's slope (dF/b) exp(-(|e| - x_0)/b)
  /// is steepest at x_0 (negative when K_0 x_0 > F_max), and it is 0 beyond x_b. For bands, over
  /// both sides: K_0, 0 on the plateaus and beyond the last breakpoint, and each rise's slope from
  /// dF_j/b_j at r_j to its value at min(magnitude, x_j).
  struct SlopeRange {
    double low, high;
  };
  SlopeRange slope_range(double magnitude) const noexcept {
    if (parameters_.kind == ProfileKind::bands) {
      const detail::SlopeBounds bounds = bands_->slopes_up_to(magnitude);
      return {bounds.low, bounds.high};
    }
    if (parameters_.kind == ProfileKind::linear || magnitude < x0_) return {k0_, k0_};
    const double band = df_ / b_;  // the band's slope at x_0; it decays towards 0 at x_b
    const double band_end = magnitude >= xb_ ? 0.0 : band * std::exp((x0_ - magnitude) * inverse_b_);
    return {std::min({k0_, band, band_end}), std::max({k0_, band, band_end})};
  }

  /// The bands' table of a bands profile, nullptr for the other kinds.
  const detail::BandTable* band_table() const noexcept { return bands_.get(); }

 protected:
  /// A bands profile over a built table (see Bands).
  explicit Profile(std::shared_ptr<const detail::BandTable> table) : bands_(std::move(table)) {
    const detail::BandSideTable &positive = bands_->side(false), &negative = bands_->side(true);
    double peak = bands_->stiffness() * std::max(positive.linear_limit(), negative.linear_limit());
    for (const detail::BandSideTable* side : {&positive, &negative})
      for (int j = 0; j < side->count(); ++j) peak = std::max(peak, side->segment(j).from + side->segment(j).step);
    parameters_ = ProfileParameters{ProfileKind::bands, bands_->stiffness(),
                                    std::min(positive.linear_limit(), negative.linear_limit()),
                                    std::max(positive.end(), negative.end()), peak, bands_->shape()};
    k0_ = parameters_.stiffness;
    x0_ = parameters_.linear_limit;
    xb_ = parameters_.saturation;
    fmax_ = peak;
  }

 private:
  /// x0 <= magnitude < xb for a magnitude >= 0 (false for a NaN), with one unsigned comparison
  /// and so one branch: non-negative doubles are ordered like their bit patterns read as unsigned
  /// integers, and bits(magnitude) - bits(x0) wraps to a huge value below x0.
  bool in_sigmoid_branch(double magnitude) const noexcept {
    std::uint64_t bits;
    std::memcpy(&bits, &magnitude, sizeof bits);
    return bits - linear_limit_bits_ < sigmoid_width_bits_;
  }

  static const char* owner_name(ProfileKind kind) noexcept {
    if (kind == ProfileKind::bands) return "Bands";
    return kind == ProfileKind::sigmoid ? "Sigmoid" : "Linear";
  }

  static double field_value(const ProfileParameters& p, const char* field) {
    if (std::strcmp(field, "kind") == 0) return static_cast<double>(static_cast<int>(p.kind));
    if (std::strcmp(field, "stiffness (K0)") == 0) return p.stiffness;
    if (std::strcmp(field, "linear_limit (x0)") == 0) return p.linear_limit;
    if (std::strcmp(field, "saturation (xb)") == 0) return p.saturation;
    if (std::strcmp(field, "max_force (F_max)") == 0) return p.max_force;
    return p.shape;
  }

  static const char* requirement(const char* field) {
    if (std::strcmp(field, "kind") == 0) return "sigmoid or linear (a bands profile is built by Bands from its bands)";
    if (std::strcmp(field, "stiffness (K0)") == 0) return "finite and >= 0";
    if (std::strcmp(field, "saturation (xb)") == 0) return "finite and > linear_limit (x0)";
    return "finite and > 0";
  }

  void precompute() noexcept {
    constexpr double inf = std::numeric_limits<double>::infinity();
    const ProfileParameters& p = parameters_;
    k0_ = p.stiffness;
    if (p.kind == ProfileKind::linear) {
      x0_ = xb_ = fmax_ = inf;
      return;
    }
    x0_ = p.linear_limit;
    xb_ = p.saturation;
    fmax_ = p.max_force;
    b_ = (xb_ - x0_) / p.shape;
    inverse_b_ = 1.0 / b_;
    std::uint64_t saturation_bits;
    std::memcpy(&linear_limit_bits_, &x0_, sizeof linear_limit_bits_);
    std::memcpy(&saturation_bits, &xb_, sizeof saturation_bits);
    sigmoid_width_bits_ = saturation_bits - linear_limit_bits_;
    k0x0_ = k0_ * x0_;
    df_ = fmax_ - k0x0_;
    energy_offset_ = -fmax_ * x0_ + 0.5 * k0_ * x0_ * x0_;
    saturated_energy_term_ = std::expm1(-(xb_ - x0_) / b_) * b_ * df_;
  }

  ProfileParameters parameters_;
  double k0_ = 0.0;
  double x0_ = 0.0;
  double xb_ = 0.0;
  double fmax_ = 0.0;
  double b_ = 1.0;          ///< b = (x_b - x_0) / S
  double inverse_b_ = 1.0;  ///< 1 / b, so that F multiplies instead of dividing
  double k0x0_ = 0.0;       ///< K_0 x_0, the force at the end of the linear region
  double df_ = 0.0;         ///< dF = F_max - K_0 x_0
  std::uint64_t linear_limit_bits_ = 0;   ///< the bit pattern of x_0
  std::uint64_t sigmoid_width_bits_ = 0;  ///< bits(x_b) - bits(x_0); 0 (no sigmoid) for a linear profile
  double energy_offset_ = 0.0;
  double saturated_energy_term_ = 0.0;  ///< b dF expm1(-(x_b - x_0)/b), the last term of E beyond x_b
  std::shared_ptr<const detail::BandTable> bands_;  ///< the bands kind's table, shared by copies
};

/// The sigmoidal profile of paper 000 eq. 6 (see Profile).
class Sigmoid : public Profile {
 public:
  Sigmoid(double stiffness, double linear_limit, double saturation, double max_force,
          double shape = 20.0)
      : Profile(ProfileParameters{ProfileKind::sigmoid, stiffness, linear_limit, saturation,
                                  max_force, shape}) {}
};

/// The linear profile F = K_0 e (see Profile).
class Linear : public Profile {
 public:
  explicit Linear(double stiffness)
      : Profile(ProfileParameters{ProfileKind::linear, stiffness, 0.0, 0.0, 0.0, 20.0}) {}
};

/// A multi-band profile (see Profile): K_0 and S shared, each side its own x~_0 and bands.
/// Throws ConfigError naming the field (e.g. "negative.bands[2].end (x)") and its value.
class Bands : public Profile {
 public:
  Bands(double stiffness, const BandSide& positive, const BandSide& negative, double shape = 20.0)
      : Profile(std::make_shared<const detail::BandTable>(stiffness, positive, negative, shape)) {}
  /// The same bands on both sides (an odd F).
  Bands(double stiffness, const BandSide& both, double shape = 20.0) : Bands(stiffness, both, both, shape) {}
};

}  // namespace agonist
