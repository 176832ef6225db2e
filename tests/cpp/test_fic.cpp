// Behaviour of the fractal impedance controller (SPEC 2, 2.1): the force at the
// divergence-to-convergence switch, energy of a unit mass, faults, retuning, validation.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "band_profiles.hpp"
#include "test_support.hpp"

#include "agonist/fic.hpp"

namespace {

using agonist_test::expect_config_error;
using agonist::ConvergenceRule;
using agonist::FicAxis;
using agonist::FicOptions;
using agonist::FractalImpedance;
using agonist::Profile;
using agonist::ProfileKind;
using agonist::ProfileParameters;
using agonist::Sigmoid;

FicOptions with_rule(ConvergenceRule rule) {
  FicOptions options;
  options.rule = rule;
  return options;
}

/// Drives an axis out to x_max (diverging), then takes one converging tick at e = x_max.
double force_at_switch(FicAxis& axis, double x_max) {
  for (int i = 1; i < 10; ++i) axis.update(x_max * i / 10.0, x_max, 0.0);
  axis.update(x_max, x_max, 0.0);
  EXPECT_TRUE(axis.diverging());
  const double converging = axis.update(x_max, -x_max, 0.0);
  EXPECT_FALSE(axis.diverging());
  return converging;
}

std::vector<double> peak_errors(const Profile& p) {
  const double x0 = p.linear_limit(), xb = p.saturation(), b = (xb - x0) / p.shape();
  return {0.5 * x0, x0, x0 + 0.5 * b, x0 + 2.0 * b, x0 + 5.0 * b, 0.5 * (x0 + xb), 3.0 * xb};
}

TEST(FractalImpedance, AntagonistHasNoForceJumpAtSwitch) {
  for (const Profile& p : {Profile(Sigmoid(5000, 0.005, 0.006, 150)), Profile(Sigmoid(100, 0.057, 0.63, 100)),
                           Profile(Sigmoid(1000, 0.10, 0.11, 15))}) {
    for (double x_max : peak_errors(p)) {
      for (double sign : {1.0, -1.0}) {
        FicAxis axis(p, with_rule(ConvergenceRule::antagonist));
        const double h = force_at_switch(axis, sign * x_max);
        EXPECT_NEAR(h, p.force(sign * x_max), 1e-9 * p.peak_force()) << "x_max = " << sign * x_max;
      }
    }
  }
}

TEST(FractalImpedance, OriginalRuleJumpIsAsSpecPredicts) {
  for (const Profile& p : {Profile(Sigmoid(5000, 0.005, 0.006, 150)), Profile(Sigmoid(1000, 0.10, 0.11, 15))}) {
    for (double x_max : peak_errors(p)) {
      FicAxis axis(p, with_rule(ConvergenceRule::original));
      const double h = force_at_switch(axis, x_max);
      const double predicted = std::min(2.0 * p.energy(x_max) / x_max, p.max_force());
      EXPECT_NEAR(h, predicted, 1e-9 * p.peak_force());
      EXPECT_NEAR(p.force(x_max) - h, p.force(x_max) - predicted, 1e-9 * p.peak_force());
    }
  }
  // SPEC 2's example: Table 1's end-effector axis at x_max = x0 + 2b jumps from 133.1 N to 28.3 N.
  const Sigmoid ee(5000, 0.005, 0.006, 150);
  FicAxis axis(ee, with_rule(ConvergenceRule::original));
  const double x_max = 0.005 + 2.0 * 0.001 / 20.0;
  EXPECT_NEAR(ee.force(x_max), 133.1, 0.05);
  EXPECT_NEAR(force_at_switch(axis, x_max), 28.3, 0.05);
}

TEST(FractalImpedance, GuardGivesNoSpringForceForTinyPeak) {
  FicAxis axis(Sigmoid(5000, 0.005, 0.006, 150), with_rule(ConvergenceRule::original));
  axis.update(1.5e-6, 1.0, 0.0);
  EXPECT_EQ(axis.update(1.0e-6, -1.0, 0.0), 0.0);
}

struct EnergyRun {
  double initial = 0.0;
  double max_total = 0.0;
  double final_total = 0.0;
  double max_abs_position = 0.0;
  bool finite = true;
};

/// The unit mass's profile and time step [s] (4000 per period of its linear region).
const Sigmoid kUnitMassProfile(100, 0.1, 0.2, 15);
const double kUnitMassStep = 2.0 * M_PI / std::sqrt(kUnitMassProfile.stiffness()) / 4000.0;

/// A unit mass at x, target x_d = 0 (e = -x), semi-implicit Euler for `periods` periods of the
/// linear region, starting at the origin with speed v0 (enough to reach saturation).
EnergyRun simulate_unit_mass(const FicOptions& options, double periods, const Profile& profile = kUnitMassProfile) {
  FractalImpedance<1> fic(profile, options);
  const double dt = kUnitMassStep, period = 4000.0 * dt;
  double x = 0.0, v = 8.0;
  EnergyRun run;
  run.initial = 0.5 * v * v;
  run.max_total = run.initial;
  const long steps = static_cast<long>(periods * period / dt);
  Eigen::Matrix<double, 1, 1> e, de, velocity;
  for (long k = 0; k < steps; ++k) {
    e[0] = -x;
    de[0] = -v;
    velocity[0] = v;
    const double force = fic.update(e, de, velocity)[0];
    v += force * dt;
    x += v * dt;
    const double total = 0.5 * v * v + fic.stored_energy();
    run.max_total = std::max(run.max_total, total);
    run.max_abs_position = std::max(run.max_abs_position, std::abs(x));
    run.finite = run.finite && std::isfinite(x) && std::isfinite(v);
    run.final_total = total;
  }
  return run;
}

/// The unit mass's multi-band profile: K_0 as the sigmoid's, two bands on one side, one on the
/// other, saturating at 15 N and 12 N by 0.25 m.
const agonist::Bands kUnitMassBands(100, agonist::BandSide{0.1, {{0.1, 0.15, 10}, {0.2, 0.25, 15}}},
                                    agonist::BandSide{0.08, {{0.1, 0.25, 12}}});

TEST(FractalImpedance, UndampedUnitMassKeepsEnergyBoundedFor100Oscillations) {
  for (const Profile& profile : {static_cast<const Profile&>(kUnitMassProfile), static_cast<const Profile&>(kUnitMassBands)}) {
    for (ConvergenceRule rule : {ConvergenceRule::original, ConvergenceRule::antagonist, ConvergenceRule::continuous}) {
      for (double rest_band : {0.0, 1e-2}) {
        FicOptions options = with_rule(rule);
        options.rest_band = rest_band;
        const EnergyRun run = simulate_unit_mass(options, 100.0, profile);
        EXPECT_TRUE(run.finite);
        EXPECT_LE(run.max_total, run.initial * (1.0 + 1e-3)) << "rule " << static_cast<int>(rule);
        // The mass starts with 32 J; the saturated force (at least 12 N beyond 0.25 m; the
        // sigmoid's 15 N beyond 0.2 m) stops it before that force x (|x| - x_b) exceeds 32 J.
        const double saturated = profile.kind() == ProfileKind::bands ? 12.0 : 15.0;
        EXPECT_LE(run.max_abs_position, run.initial / saturated + profile.saturation());
      }
    }
  }
}

TEST(FractalImpedance, DampingMakesTheEnergyDecay) {
  for (ConvergenceRule rule : {ConvergenceRule::original, ConvergenceRule::antagonist, ConvergenceRule::continuous}) {
    FicOptions options = with_rule(rule);
    options.rest_band = 1e-2;
    if (rule == ConvergenceRule::continuous) {
      // an overdamped axis can stall off its profile: the restart (timed by the step) re-arms it
      options.hold_period = kUnitMassStep;
      options.restart_rate = 10.0;
    }
    const EnergyRun free = simulate_unit_mass(options, 100.0);
    options.damping = 2.0;
    const EnergyRun damped = simulate_unit_mass(options, 100.0);
    EXPECT_LT(std::abs(damped.final_total), 1e-6 * damped.initial);
    EXPECT_LE(damped.max_total, damped.initial * (1.0 + 1e-3));
    std::cout << "final energy [J]: undamped " << free.final_total << ", damped " << damped.final_total << "\n";
  }
}

TEST(FractalImpedance, NonFiniteInputGivesZeroAndLatchesFault) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  for (const auto& bad : std::vector<std::array<double, 3>>{{nan, 0, 0}, {0, inf, 0}, {0.1, 0.1, -inf}}) {
    FicAxis axis(Sigmoid(5000, 0.005, 0.006, 150), FicOptions{});
    axis.update(0.004, 1.0, 0.0);
    const double x_max = axis.peak_error();
    EXPECT_EQ(axis.update(bad[0], bad[1], bad[2]), 0.0);
    EXPECT_TRUE(axis.fault());
    EXPECT_EQ(axis.peak_error(), x_max);
    EXPECT_TRUE(std::isfinite(axis.stored_energy()));
    EXPECT_TRUE(std::isfinite(axis.update(0.003, -1.0, 1.0)));
    EXPECT_TRUE(axis.fault()) << "the fault stays latched";
    axis.clear_fault();
    EXPECT_FALSE(axis.fault());
  }
}

TEST(FractalImpedance, DynamicSizeMismatchFaultsWithZeroForce) {
  FractalImpedance<> fic(std::vector<Profile>(3, Sigmoid(5000, 0.005, 0.006, 150)));
  const Eigen::VectorXd good = Eigen::VectorXd::Constant(3, 0.001), wrong = Eigen::VectorXd::Constant(4, 0.001);
  EXPECT_GT(fic.update(good, good).norm(), 0.0);
  EXPECT_EQ(fic.update(wrong, good).norm(), 0.0);
  EXPECT_TRUE(fic.fault());
  fic.reset();
  EXPECT_FALSE(fic.fault());
}

TEST(FractalImpedance, FixedAndDynamicSizesAgree) {
  const std::vector<Profile> profiles{Sigmoid(5000, 0.005, 0.006, 150), Sigmoid(5000, 0.005, 0.006, 150),
                                      Sigmoid(5000, 0.005, 0.006, 150), Sigmoid(100, 0.057, 0.63, 100),
                                      Sigmoid(100, 0.057, 0.63, 100),   Sigmoid(100, 0.057, 0.63, 100)};
  FractalImpedance<6> fixed(profiles);
  FractalImpedance<> dynamic(profiles);
  for (int k = 0; k < 500; ++k) {
    const double t = 0.01 * k;
    Eigen::Matrix<double, 6, 1> e, de;
    for (int i = 0; i < 6; ++i) {
      e[i] = 0.02 * std::sin(3.0 * t + i);
      de[i] = 0.06 * std::cos(3.0 * t + i);
    }
    const Eigen::Matrix<double, 6, 1> a = fixed.update(e, de);
    const Eigen::VectorXd b = dynamic.update(e, de);
    EXPECT_EQ((a - b).norm(), 0.0);
    EXPECT_EQ(fixed.stored_energy(), dynamic.stored_energy());
  }
}

TEST(FractalImpedance, RetuningKeepsTheState) {
  FicAxis axis(Sigmoid(5000, 0.005, 0.006, 150), FicOptions{});
  axis.update(0.0055, 1.0, 0.0);
  axis.retune(Sigmoid(2000, 0.005, 0.006, 150));
  EXPECT_EQ(axis.peak_error(), 0.0055);
  EXPECT_EQ(axis.profile().stiffness(), 2000.0);
  EXPECT_FALSE(axis.retune(ProfileParameters{ProfileKind::sigmoid, 100.0, 0.1, 0.05, 15.0, 20.0}));
  EXPECT_TRUE(axis.fault());
  EXPECT_EQ(axis.profile().stiffness(), 2000.0) << "an invalid retune keeps the old profile";
  EXPECT_TRUE(axis.retune(ProfileParameters{ProfileKind::sigmoid, 100.0, 0.1, 0.15, 15.0, 20.0}));
  EXPECT_EQ(axis.peak_error(), 0.0055);
}

TEST(FractalImpedance, ConvergenceStiffnessFollowsARetuneOrConfigureDuringConvergence) {
  // K_c is computed on the first converging tick and kept while x_max stays; a retune or a
  // configure in the middle of a convergence gives the new profile's or rule's K_c on the next tick.
  const Sigmoid first(5000, 0.005, 0.006, 150), second(2000, 0.004, 0.008, 100);
  const double x_max = 0.0055;
  FicAxis axis(first, with_rule(ConvergenceRule::antagonist));
  force_at_switch(axis, x_max);
  const double first_stiffness = axis.convergence_stiffness();
  EXPECT_EQ(first_stiffness, axis.convergence_stiffness_at(x_max));
  EXPECT_EQ(axis.update(0.004, -x_max, 0.0), first_stiffness * (0.004 - 0.5 * x_max));
  EXPECT_EQ(axis.convergence_stiffness(), first_stiffness);

  axis.retune(second);
  double h = axis.update(0.0035, -x_max, 0.0);
  ASSERT_FALSE(axis.diverging());
  EXPECT_EQ(axis.convergence_stiffness(), 2.0 * second.force(x_max) / x_max);
  EXPECT_EQ(h, axis.convergence_stiffness() * (0.0035 - 0.5 * x_max));

  ASSERT_TRUE(axis.configure(with_rule(ConvergenceRule::original)));
  axis.update(0.003, -x_max, 0.0);
  ASSERT_FALSE(axis.diverging());
  EXPECT_EQ(axis.convergence_stiffness(), 4.0 * second.energy(x_max) / (x_max * x_max));

  const ProfileParameters third{ProfileKind::sigmoid, 1000.0, 0.002, 0.01, 50.0, 20.0};
  ASSERT_TRUE(axis.retune(third));
  h = axis.update(0.0025, -x_max, 0.0);
  ASSERT_FALSE(axis.diverging());
  EXPECT_EQ(axis.convergence_stiffness(), 4.0 * Profile(third).energy(x_max) / (x_max * x_max));
  EXPECT_EQ(h, axis.convergence_stiffness() * (0.0025 - 0.5 * x_max));
}

TEST(FractalImpedance, HoldAveragedForceDoesTheWorkOfTheEnergyChange) {
  const Sigmoid p(5000, 0.005, 0.006, 150);
  FicOptions options;
  options.hold_period = 1e-3;
  for (double e : {0.001, 0.0049, 0.00505, 0.0055, 0.0059, 0.01}) {
    for (double de : {0.05, 0.5, 3.0}) {
      FicAxis axis(p, options);
      const double h = axis.update(e, de, 0.0);
      const double step = options.hold_period * de;
      EXPECT_NEAR(h * step, p.energy(e + step) - p.energy(e), 1e-12);
      EXPECT_LE(std::abs(h), p.max_force() * (1.0 + 1e-12));
    }
  }
  FicAxis still(p, options);
  EXPECT_DOUBLE_EQ(still.update(0.0052, 0.0, 0.0), p.force(0.0052));
}

TEST(FractalImpedance, InvalidOptionsNameTheField) {
  const Sigmoid p(5000, 0.005, 0.006, 150);
  auto make = [&](FicOptions options) { return [=] { FicAxis axis(p, options); }; };
  FicOptions options;
  options.rest_band = -1.0;
  expect_config_error(make(options), "rest_band");
  options = {};
  options.damping = std::nan("");
  expect_config_error(make(options), "damping");
  options = {};
  options.hold_period = -1e-3;
  expect_config_error(make(options), "hold_period");
  options = {};
  options.delay_ticks = -1.0;
  expect_config_error(make(options), "delay_ticks");
  expect_config_error([&] { FractalImpedance<6> fic(std::vector<Profile>(5, p)); }, "profiles");
  expect_config_error([&] { FractalImpedance<> fic(std::vector<Profile>{}); }, "profiles");
}

}  // namespace
