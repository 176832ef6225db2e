// Sizing an FIC axis for a sampled-data loop (docs/theory.md, "The sampled-data law"): the
// steepest convergence stiffness against a dense scan, and the widening that keeps K_0, x_0,
// F_max and S, meets the bound, or reports infeasible.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "band_profiles.hpp"
#include "test_support.hpp"

#include "agonist/sampled_data.hpp"

namespace {

using agonist::ConvergenceRule;
using agonist::FicAxis;
using agonist::FicOptions;
using agonist::Profile;
using agonist::Sigmoid;

std::vector<Profile> sizing_profiles() {
  std::vector<Profile> profiles{Sigmoid(5000, 0.005, 0.006, 150), Sigmoid(100, 0.057, 0.63, 100),
                                Sigmoid(5000, 0.01, 0.011, 50),   Sigmoid(1000, 0.10, 0.11, 15),
                                Sigmoid(5000, 0.005, 0.08, 150),  Sigmoid(300, 0.01, 0.5, 20, 5.0)};
  for (const Profile& bands : agonist_test::chosen_bands()) profiles.push_back(bands);
  for (std::uint64_t seed : {41, 42, 43, 44}) profiles.push_back(agonist_test::random_bands(seed));
  return profiles;
}

/// K_c(x_max) as the FIC computes it, scanned densely over 0 < |x_max| <= 3 x_b, both signs.
double scanned_max_stiffness(const Profile& profile, ConvergenceRule rule) {
  FicOptions options;
  options.rule = rule;
  const FicAxis axis(profile, options);
  double best = 0.0;
  for (int i = 1; i <= 300000; ++i) {
    const double x = 3.0 * profile.saturation() * i / 300000.0;
    best = std::max({best, axis.convergence_stiffness_at(x), axis.convergence_stiffness_at(-x)});
  }
  return best;
}

TEST(SampledData, MaxConvergenceStiffnessMatchesADenseScan) {
  for (const Profile& p : sizing_profiles()) {
    for (ConvergenceRule rule : {ConvergenceRule::original, ConvergenceRule::antagonist}) {
      const double scanned = scanned_max_stiffness(p, rule);
      const double found = agonist::max_convergence_stiffness(p, rule);
      EXPECT_GE(found, scanned * (1.0 - 1e-9)) << "the scan found a larger K_c";
      EXPECT_NEAR(found, scanned, 1e-4 * scanned) << "K0 " << p.stiffness() << " rule " << static_cast<int>(rule);
    }
  }
}

TEST(SampledData, WideningKeepsTheGainsAndMeetsTheBound) {
  const double period = 1e-3;
  for (const Profile& p : sizing_profiles()) {
    for (ConvergenceRule rule : {ConvergenceRule::original, ConvergenceRule::antagonist, ConvergenceRule::continuous}) {
      for (double mass : {0.005, 0.02, 0.5, 2.0, 10.0}) {
        for (double bound : {0.01, 0.03, 0.2}) {
          const agonist::Widening w = agonist::widen_for_sampling(p, rule, period, mass, bound);
          const double linear = agonist::loop_gain(agonist::linear_region_slope(p.stiffness(), rule), period, mass);
          EXPECT_EQ(w.feasible, linear < bound);
          const agonist::ProfileParameters& before = p.parameters();
          const agonist::ProfileParameters& after = w.profile.parameters();
          EXPECT_EQ(after.stiffness, before.stiffness);
          EXPECT_EQ(after.linear_limit, before.linear_limit);
          EXPECT_EQ(after.max_force, before.max_force);
          EXPECT_EQ(after.shape, before.shape);
          EXPECT_GE(after.saturation, before.saturation) << "a band is only ever widened";
          if (!w.feasible) {
            EXPECT_EQ(after.saturation, before.saturation) << "infeasible returns the profile unchanged";
            continue;
          }
          EXPECT_LE(w.gain_after, bound * (1.0 + 1e-9));
          EXPECT_NEAR(w.gain_after, agonist::loop_gain(agonist::max_axis_slope(w.profile, rule), period, mass),
                      1e-12 * bound);
          if (w.gain_before > bound) {
            EXPECT_GT(w.gain_after, 0.99 * bound) << "no wider than it needs to be";
          } else {
            EXPECT_EQ(after.saturation, before.saturation) << "a profile that meets the bound is kept";
          }
        }
      }
    }
  }
}

TEST(SampledData, ClosedFormBandForTheProfileSlope) {
  // Table 1's end-effector translation on 2 kg at 1 kHz with a_max = 0.02: the profile's slope
  // alone asks x_b' = x_0 + S dF T^2 / (a_max m) = 0.005 + 20 * 125 * 1e-6 / 0.04 = 0.0675 m.
  const Sigmoid ee(5000, 0.005, 0.006, 150);
  const agonist::Widening w = agonist::widen_for_sampling(ee, ConvergenceRule::antagonist, 1e-3, 2.0, 0.02);
  EXPECT_GE(w.profile.saturation(), 0.0675 * (1.0 - 1e-12));
  EXPECT_NEAR(w.gain_before, 2.5e6 * 1e-6 / 2.0, 1e-9);
}

TEST(SampledData, InvalidArgumentsNameTheField) {
  const Sigmoid ee(5000, 0.005, 0.006, 150);
  using agonist_test::expect_config_error;
  expect_config_error([&] { agonist::widen_for_sampling(ee, ConvergenceRule::original, 0.0, 1.0, 0.03); }, "period");
  expect_config_error([&] { agonist::widen_for_sampling(ee, ConvergenceRule::original, 1e-3, -1, 0.03); }, "mass");
  expect_config_error([&] { agonist::widen_for_sampling(ee, ConvergenceRule::original, 1e-3, 1, NAN); }, "max_gain");
}

}  // namespace
