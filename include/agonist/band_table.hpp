// agonist: the table of a multi-band force profile (docs/theory.md, "Multi-band profiles"): up to
// 16 bands per side, different sides, each band's exact energy summed from the breakpoints.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "agonist/errors.hpp"

namespace agonist {

/// The most bands a side of a multi-band profile holds (FIC_Interface's 16 breakpoints).
inline constexpr int kMaxBands = 16;

/// One band of a multi-band profile side: the force holds the previous band's level from the
/// previous band's end up to `rise_start`, then rises to `level` by `end`.
struct Band {
  double rise_start = 0.0;  ///< r_j [m or rad], where the rise begins (>= the previous end)
  double end = 0.0;         ///< x_j [m or rad], the band's breakpoint (> rise_start)
  double level = 0.0;       ///< F_j [N or N m], the force the band rises to (> 0)
};

/// One side of a multi-band profile (e > 0 or e < 0): K_0 e up to `linear_limit`, then the bands.
struct BandSide {
  double linear_limit = 0.0;  ///< x~_0 [m or rad] of this side (> 0)
  std::vector<Band> bands;    ///< 1 to kMaxBands bands, each starting where the previous ends
};

namespace detail {

/// The smallest and the largest of some slopes [N/m or N m/rad].
struct SlopeBounds {
  double low, high;
  SlopeBounds with(double slope) const noexcept { return {std::min(low, slope), std::max(high, slope)}; }
  SlopeBounds with(const SlopeBounds& other) const noexcept {
    return {std::min(low, other.low), std::max(high, other.high)};
  }
};

/// A band with its precomputed constants: on [start, rise_start) F = from; on [rise_start, end)
/// F = from + step (1 - exp(-(|e| - rise_start)/b)), b = (end - rise_start)/S.
struct BandSegment {
  double start = 0.0;           ///< where the band begins: the previous end, or x~_0
  double rise_start = 0.0;      ///< r_j
  double end = 0.0;             ///< x_j
  double from = 0.0;            ///< the previous level, or K_0 x~_0 for the first band
  double step = 0.0;            ///< dF_j = F_j - from
  double b = 1.0;               ///< b_j = (x_j - r_j)/S
  double inverse_b = 1.0;       ///< 1/b_j
  double energy_at_start = 0.0;  ///< E at `start` [J]
  double energy_at_rise = 0.0;   ///< E at `rise_start` [J]
  SlopeBounds slopes_before{0.0, 0.0};  ///< the slopes of F over [0, start]
};

/// One side's bands, precomputed. Lookups scan at most kMaxBands ends; nothing allocates.
class BandSideTable {
 public:
  BandSideTable() = default;

  /// Precomputes a validated side (see BandTable::validate).
  BandSideTable(const BandSide& side, double stiffness, double shape) noexcept
      : BandSideTable(stiffness, side.linear_limit, side.bands.data(), static_cast<int>(side.bands.size()), shape) {}

  /// Precomputes `count` (1 to kMaxBands) validated bands after the linear region; with one band
  /// whose rise starts at x~_0 this is a sigmoid's positive side.
  BandSideTable(double stiffness, double linear_limit, const Band* bands, int count, double shape) noexcept
      : stiffness_(stiffness), linear_limit_(linear_limit), count_(std::min(count, kMaxBands)) {
    double start = linear_limit_, from = stiffness * linear_limit_, energy = 0.5 * stiffness * start * start;
    SlopeBounds slopes{stiffness, stiffness};
    for (int j = 0; j < count_; ++j) {
      const Band& band = bands[j];
      BandSegment& s = segments_[static_cast<std::size_t>(j)];
      s.start = start;
      s.rise_start = band.rise_start;
      s.end = band.end;
      s.from = from;
      s.step = band.level - from;
      s.b = (band.end - band.rise_start) / shape;
      s.inverse_b = 1.0 / s.b;
      s.energy_at_start = energy;
      s.energy_at_rise = energy + from * (band.rise_start - start);
      s.slopes_before = slopes;
      slopes = slopes.with(segment_slopes(s, band.end));
      energy = segment_energy(s, band.end);
      start = band.end;
      from = band.level;
    }
    end_ = start;
    last_level_ = from;
    end_energy_ = energy;
    all_slopes_ = slopes.with(0.0);
  }

  double stiffness() const noexcept { return stiffness_; }
  double linear_limit() const noexcept { return linear_limit_; }
  double end() const noexcept { return end_; }
  double last_level() const noexcept { return last_level_; }
  int count() const noexcept { return count_; }
  const BandSegment& segment(int j) const noexcept { return segments_[static_cast<std::size_t>(j)]; }

  /// |F| [N or N m] at a magnitude m >= 0 beyond x~_0 (m >= linear_limit()).
  double force_beyond_linear(double magnitude) const noexcept {
    if (magnitude >= end_) return last_level_;
    const BandSegment& s = segment_at(magnitude);
    if (magnitude < s.rise_start) return s.from;
    return s.step * (1.0 - std::exp((s.rise_start - magnitude) * s.inverse_b)) + s.from;
  }

  /// E [J] at a magnitude m >= 0 beyond x~_0.
  double energy_beyond_linear(double magnitude) const noexcept {
    if (magnitude >= end_) return end_energy_ + last_level_ * (magnitude - end_);
    return segment_energy(segment_at(magnitude), magnitude);
  }

  /// The slopes of F over [0, m] for a magnitude m >= 0.
  SlopeBounds slopes_up_to(double magnitude) const noexcept {
    if (magnitude < linear_limit_) return {stiffness_, stiffness_};
    if (magnitude >= end_) return all_slopes_;
    const BandSegment& s = segment_at(magnitude);
    return s.slopes_before.with(segment_slopes(s, magnitude));
  }

  /// The smallest and the largest of the rises' steepest slopes dF_j / b_j [N/m or N m/rad] (each
  /// at its rise start r_j; negative for a falling band).
  SlopeBounds steepest_band_slopes() const noexcept {
    const double first = segment(0).step * segment(0).inverse_b;
    SlopeBounds bounds{first, first};
    for (int j = 1; j < count_; ++j) bounds = bounds.with(segment(j).step * segment(j).inverse_b);
    return bounds;
  }

 private:
  /// The band holding a magnitude in [linear_limit(), end()).
  const BandSegment& segment_at(double magnitude) const noexcept {
    int j = 0;
    while (j + 1 < count_ && magnitude >= segments_[static_cast<std::size_t>(j)].end) ++j;
    return segments_[static_cast<std::size_t>(j)];
  }

  /// E at a magnitude in [s.start, s.end]: the plateau's from (m - start), then over the rise
  /// (from + dF)(m - r) + dF b expm1(-(m - r)/b), the integral of from + dF (1 - exp(-(t - r)/b)).
  static double segment_energy(const BandSegment& s, double magnitude) noexcept {
    if (magnitude < s.rise_start) return s.energy_at_start + s.from * (magnitude - s.start);
    const double rise = magnitude - s.rise_start;
    return s.energy_at_rise + (s.from + s.step) * rise + s.step * s.b * std::expm1(-rise * s.inverse_b);
  }

  /// The slopes of F over [s.start, m] for m in [s.start, s.end]: 0 on a plateau, and the rise's
  /// dF/b exp(-(t - r)/b), monotone, from its value at r to its value at min(m, end).
  static SlopeBounds segment_slopes(const BandSegment& s, double magnitude) noexcept {
    if (magnitude < s.rise_start) return {0.0, 0.0};
    const double steepest = s.step * s.inverse_b;
    const double last = steepest * std::exp((s.rise_start - std::min(magnitude, s.end)) * s.inverse_b);
    const SlopeBounds rise{std::min(steepest, last), std::max(steepest, last)};
    return s.rise_start > s.start ? rise.with(0.0) : rise;
  }

  std::array<BandSegment, kMaxBands> segments_{};
  double stiffness_ = 0.0;
  double linear_limit_ = 0.0;
  int count_ = 0;
  double end_ = 0.0;
  double last_level_ = 0.0;
  double end_energy_ = 0.0;
  SlopeBounds all_slopes_{0.0, 0.0};
};

/// Both sides of a multi-band profile with their K_0 and S, immutable once built: a Profile of
/// the bands kind refers to one through a shared pointer, so copying it copies no table.
class BandTable {
 public:
  /// Validates (ConfigError naming the field and value) and precomputes.
  BandTable(double stiffness, const BandSide& positive, const BandSide& negative, double shape)
      : positive_side_(positive), negative_side_(negative), stiffness_(stiffness), shape_(shape) {
    validate();
    sides_[0] = BandSideTable(positive, stiffness, shape);
    sides_[1] = BandSideTable(negative, stiffness, shape);
  }

  /// F(e) [N or N m]; K_0 e inside each side's linear region; NaN in gives NaN out.
  double force(double e) const noexcept {
    const BandSideTable& side = sides_[e < 0.0];
    const double magnitude = std::abs(e);
    if (!(magnitude >= side.linear_limit())) return stiffness_ * e;
    return std::copysign(side.force_beyond_linear(magnitude), e);
  }

  /// E(e) [J], the exact integral of F from 0 to e; NaN in gives NaN out.
  double energy(double e) const noexcept {
    const BandSideTable& side = sides_[e < 0.0];
    const double magnitude = std::abs(e);
    if (!(magnitude >= side.linear_limit())) return 0.5 * stiffness_ * e * e;
    return side.energy_beyond_linear(magnitude);
  }

  /// The slopes of F over |e| <= magnitude, both sides.
  SlopeBounds slopes_up_to(double magnitude) const noexcept {
    return sides_[0].slopes_up_to(magnitude).with(sides_[1].slopes_up_to(magnitude));
  }

  const BandSideTable& side(bool negative) const noexcept { return sides_[negative]; }
  const BandSide& positive() const noexcept { return positive_side_; }
  const BandSide& negative() const noexcept { return negative_side_; }
  double stiffness() const noexcept { return stiffness_; }
  double shape() const noexcept { return shape_; }

 private:
  void validate() const {
    const char* owner = "Bands";
    if (!std::isfinite(stiffness_) || stiffness_ < 0.0)
      detail::throw_config_error(owner, "stiffness (K0)", "finite and >= 0", stiffness_);
    if (!std::isfinite(shape_) || shape_ <= 0.0)
      detail::throw_config_error(owner, "shape (S)", "finite and > 0", shape_);
    validate_side(positive_side_, "positive");
    validate_side(negative_side_, "negative");
  }

  static void validate_side(const BandSide& side, const std::string& name) {
    const std::string owner = "Bands";
    if (!std::isfinite(side.linear_limit) || side.linear_limit <= 0.0)
      detail::throw_config_error(owner, name + ".linear_limit (x0)", "finite and > 0", side.linear_limit);
    const double count = static_cast<double>(side.bands.size());
    if (side.bands.empty() || side.bands.size() > static_cast<std::size_t>(kMaxBands))
      detail::throw_config_error(owner, name + ".bands (count)", "between 1 and " + std::to_string(kMaxBands), count);
    double previous_end = side.linear_limit;
    for (std::size_t j = 0; j < side.bands.size(); ++j) {
      const Band& band = side.bands[j];
      const std::string field = name + ".bands[" + std::to_string(j) + "].";
      if (!std::isfinite(band.rise_start) || band.rise_start < previous_end)
        detail::throw_config_error(owner, field + "rise_start (r)",
                                   "finite and >= " + detail::format_value(previous_end) +
                                       (j == 0 ? " (linear_limit)" : " (the previous band's end)"),
                                   band.rise_start);
      if (!std::isfinite(band.end) || band.end <= band.rise_start)
        detail::throw_config_error(owner, field + "end (x)", "finite and > rise_start " +
                                   detail::format_value(band.rise_start), band.end);
      if (!std::isfinite(band.level) || band.level <= 0.0)
        detail::throw_config_error(owner, field + "level (F)", "finite and > 0", band.level);
      previous_end = band.end;
    }
  }

  BandSide positive_side_, negative_side_;
  std::array<BandSideTable, 2> sides_{};
  double stiffness_;
  double shape_;
};

}  // namespace detail
}  // namespace agonist
