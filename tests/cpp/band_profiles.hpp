// Multi-band profiles for the GoogleTest files: a few chosen ones (rising, falling, plateaus,
// different sides, 16 bands) and random ones from a seed.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "agonist/profile.hpp"

namespace agonist_test {

/// A random side: 1 to 16 bands, plateaus of zero or random width, rises of random width,
/// levels that rise or fall; lengths scaled by `scale` [m].
inline agonist::BandSide random_side(std::mt19937_64& random, double stiffness, double scale) {
  auto uniform = [&](double low, double high) { return std::uniform_real_distribution<double>(low, high)(random); };
  agonist::BandSide side;
  side.linear_limit = scale * uniform(0.05, 0.5);
  const int count = std::uniform_int_distribution<int>(1, agonist::kMaxBands)(random);
  double end = side.linear_limit, level = stiffness * side.linear_limit;
  for (int j = 0; j < count; ++j) {
    const double plateau = uniform(0.0, 1.0) < 0.3 ? 0.0 : scale * uniform(0.0, 0.3);
    const double rise = scale * uniform(0.01, 0.4);
    level = level * uniform(uniform(0.0, 1.0) < 0.2 ? 0.3 : 1.0, 3.0);
    agonist::Band band{end + plateau, end + plateau + rise, level};
    side.bands.push_back(band);
    end = band.end;
  }
  return side;
}

/// A random bands profile with different sides and a random shape S in [2, 30].
inline agonist::Bands random_bands(std::uint64_t seed) {
  std::mt19937_64 random(seed);
  const double stiffness = std::uniform_real_distribution<double>(10.0, 5000.0)(random);
  const double scale = std::uniform_real_distribution<double>(0.005, 0.5)(random);
  const agonist::BandSide positive = random_side(random, stiffness, scale);
  const agonist::BandSide negative = random_side(random, stiffness, scale);
  return agonist::Bands(stiffness, positive, negative, std::uniform_real_distribution<double>(2.0, 30.0)(random));
}

/// Chosen bands profiles: two rising bands (symmetric), a plateau then a rise with different
/// sides, a falling first band (K_0 x_0 above the level, as paper 001's rotary sigmoid), 16 bands.
inline std::vector<agonist::Profile> chosen_bands() {
  using agonist::Band;
  using agonist::BandSide;
  std::vector<Band> sixteen;
  for (int j = 0; j < agonist::kMaxBands; ++j) sixteen.push_back({0.01 + 0.01 * j, 0.01 + 0.01 * j + 0.008, 60.0 + 10.0 * j});
  return {agonist::Bands(5000, BandSide{0.005, {{0.005, 0.006, 60}, {0.008, 0.012, 150}}}),
          agonist::Bands(100, BandSide{0.06, {{0.06, 0.3, 40}, {0.4, 0.6, 100}}},
                         BandSide{0.03, {{0.05, 0.2, 20}}}, 8.0),
          agonist::Bands(1000, BandSide{0.10, {{0.10, 0.11, 15}, {0.2, 0.3, 40}}}),
          agonist::Bands(5000, BandSide{0.01, sixteen}, BandSide{0.004, {{0.004, 0.05, 100}}})};
}

/// The rises of a sigmoid (one band from x_0 to x_b) or of a bands profile, per side.
inline agonist::detail::BandSideTable side_table(const agonist::Profile& p, bool negative) {
  if (const agonist::detail::BandTable* table = p.band_table()) return table->side(negative);
  const agonist::Band band{p.linear_limit(), p.saturation(), p.max_force()};
  return agonist::detail::BandSideTable(p.stiffness(), p.linear_limit(), &band, 1, p.shape());
}

/// Calls visit(side, low, high) with the magnitudes [low, high] that the errors between a and b
/// cover on each side they reach (a profile that is not linear).
template <typename Visit>
void visit_sides_between(const agonist::Profile& p, double a, double b, Visit visit) {
  const double low = std::min(a, b), high = std::max(a, b);
  if (high >= 0.0) visit(side_table(p, false), std::max(low, 0.0), high);
  if (low < 0.0) visit(side_table(p, true), std::max(-high, 0.0), -low);
}

/// The sum of the force steps |dF_j| exp(-S) at the breakpoints x_j (a sigmoid's x_b) between the
/// errors a and b [N or N m]: what F may jump by beyond its Lipschitz part there (eq. 6's step,
/// kept as written). 0 for a linear profile.
inline double jumps_between(const agonist::Profile& p, double a, double b) {
  if (p.kind() == agonist::ProfileKind::linear) return 0.0;
  double total = 0.0;
  visit_sides_between(p, a, b, [&](const agonist::detail::BandSideTable& side, double low, double high) {
    for (int j = 0; j < side.count(); ++j)
      if (low <= side.segment(j).end && side.segment(j).end <= high)
        total += std::abs(side.segment(j).step) * std::exp(-p.shape());
  });
  return total;
}

/// The largest |F''| between the errors a and b [N/m^2 or N m/rad^2]: on a rise
/// |F''| = |dF_j| / b_j^2 exp(-(|e| - r_j)/b_j), largest where the interval enters it; 0 elsewhere.
inline double max_curvature_between(const agonist::Profile& p, double a, double b) {
  if (p.kind() == agonist::ProfileKind::linear) return 0.0;
  double largest = 0.0;
  visit_sides_between(p, a, b, [&](const agonist::detail::BandSideTable& side, double low, double high) {
    for (int j = 0; j < side.count(); ++j) {
      const agonist::detail::BandSegment& s = side.segment(j);
      const double entry = std::max(low, s.rise_start);
      if (entry <= std::min(high, s.end))
        largest = std::max(largest, std::abs(s.step) * s.inverse_b * s.inverse_b *
                                        std::exp((s.rise_start - entry) * s.inverse_b));
    }
  });
  return largest;
}

}  // namespace agonist_test
