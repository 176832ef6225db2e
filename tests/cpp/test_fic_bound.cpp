// The force bound of the fractal impedance controller (docs/theory.md, "The bound"): an axis
// converges only between 0 and x_max, so |h| <= peak_force + D |v| on any input sequence. Checked
// on millions of random and adversarial inputs for every rule, with and without the hold, and
// on the cases that broke the unbounded rule; and the strict rest band and the held rest phase.
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "band_profiles.hpp"

#include "agonist/fic.hpp"

namespace {

using agonist::ConvergenceRule;
using agonist::FicAxis;
using agonist::FicOptions;
using agonist::Profile;
using agonist::RestPhase;
using agonist::Sigmoid;

/// Table 1's profiles, the rotary bench's (K_0 x_0 > F_max), a widened band, and multi-band
/// profiles (chosen, and random with different sides).
std::vector<Profile> bound_profiles() {
  std::vector<Profile> profiles{Sigmoid(5000, 0.005, 0.006, 150), Sigmoid(100, 0.057, 0.63, 100),
                                Sigmoid(5000, 0.01, 0.011, 50),   Sigmoid(1000, 0.10, 0.11, 15),
                                Sigmoid(5000, 0.005, 0.08, 150),  Sigmoid(0.1, 0.1, 0.11, 15)};
  for (const Profile& bands : agonist_test::chosen_bands()) profiles.push_back(bands);
  for (std::uint64_t seed : {31, 32, 33}) profiles.push_back(agonist_test::random_bands(seed));
  return profiles;
}

std::vector<FicOptions> bound_option_sets() {
  std::vector<FicOptions> sets;
  for (ConvergenceRule rule : {ConvergenceRule::original, ConvergenceRule::antagonist, ConvergenceRule::continuous})
    for (double hold : {0.0, 1e-3})
      for (double delay : {0.0, 1.0, 3.0})
        for (RestPhase phase : {RestPhase::diverging, RestPhase::unchanged})
          for (double band : {0.0, 1e-2}) {
            if (hold == 0.0 && delay != 0.0) continue;
            FicOptions options;
            options.rule = rule;
            options.hold_period = hold;
            options.delay_ticks = delay;
            options.rest_phase = phase;
            options.rest_band = band;
            options.damping = band > 0.0 ? 3.0 : 0.0;
            sets.push_back(options);
          }
  return sets;
}

/// An input: (e, de, v). The generator mixes smooth motion with the adversarial kinds: rates
/// that disagree with the error, zero crossings, target steps, exact rest-band boundaries.
struct Input {
  double error, error_rate, velocity;
};

class Adversary {
 public:
  Adversary(const Profile& profile, const FicOptions& options, std::uint64_t seed)
      : scale_(3.0 * profile.saturation()), band_(options.rest_band), random_(seed) {}

  Input next() {
    const int kind = static_cast<int>(uniform(0.0, 8.0));
    switch (kind) {
      case 0:  // a fresh random point anywhere
        error_ = uniform(-scale_, scale_);
        rate_ = uniform(-20.0, 20.0) * scale_;
        break;
      case 1:  // a target step: the error jumps, the rate says "converging"
        error_ = uniform(-1.0, 1.0) * 100.0 * scale_;
        rate_ = -std::copysign(uniform(0.0, 10.0) * scale_, error_);
        break;
      case 2:  // a zero crossing with a rate that still says converging
        error_ = -0.3 * error_;
        rate_ = -std::copysign(uniform(0.0, 5.0) * scale_, error_) * (uniform(0.0, 1.0) < 0.5 ? 1.0 : -1.0);
        break;
      case 3:  // exactly on the rest band's boundary, either sign
        rate_ = uniform(0.0, 1.0) < 0.5 ? band_ : -band_;
        break;
      case 4:  // an inconsistent rate: the error grows while de says it shrinks
        error_ *= 1.0 + uniform(0.0, 0.5);
        rate_ = -std::copysign(uniform(0.0, 2.0) * scale_, error_);
        break;
      default:  // smooth motion
        rate_ += uniform(-1.0, 1.0) * scale_;
        error_ += 1e-3 * rate_;
        break;
    }
    return {error_, rate_, uniform(-2.0, 2.0)};
  }

 private:
  double uniform(double low, double high) { return std::uniform_real_distribution<double>(low, high)(random_); }

  double scale_, band_;
  double error_ = 0.0, rate_ = 0.0;
  std::mt19937_64 random_;
};

TEST(FicBound, HoldsOnMillionsOfRandomAndAdversarialInputs) {
  long checked = 0;
  std::uint64_t seed = 20261216;
  for (const Profile& profile : bound_profiles()) {
    for (const FicOptions& options : bound_option_sets()) {
      FicAxis axis(profile, options);
      Adversary adversary(profile, options, ++seed);
      double worst = 0.0;
      for (int k = 0; k < 40000; ++k) {
        const Input in = adversary.next();
        const double h = axis.update(in.error, in.error_rate, in.velocity);
        const double bound = profile.peak_force() + options.damping * std::abs(in.velocity);
        ASSERT_TRUE(std::isfinite(h));
        worst = std::max(worst, std::abs(h) / bound);
        ASSERT_LE(std::abs(h), bound * (1.0 + 1e-12))
            << "rule " << static_cast<int>(options.rule) << " hold " << options.hold_period << " e " << in.error
            << " de " << in.error_rate << " x_max " << axis.peak_error();
        if (!axis.diverging() && options.rule != ConvergenceRule::continuous) {
          ASSERT_GE(axis.error() * axis.peak_error(), 0.0) << "converging on the wrong side of the target";
          ASSERT_LE(std::abs(axis.error()), std::abs(axis.peak_error())) << "converging beyond x_max";
        }
        ++checked;
      }
      EXPECT_GT(worst, 0.5) << "the adversary should push the force near its bound";
    }
  }
  EXPECT_GE(checked, 1000000);
}

TEST(FicBound, TargetStepGivesAtMostThePeakForce) {
  // The unbounded antagonist: x_max = 0.01, then e = -0.004 with de = +1 gave -270 N against 150.
  for (ConvergenceRule rule : {ConvergenceRule::original, ConvergenceRule::antagonist}) {
    FicOptions options;
    options.rule = rule;
    const Sigmoid ee(5000, 0.005, 0.006, 150);
    FicAxis axis(ee, options);
    axis.update(0.01, 1.0, 0.0);
    const double crossed = axis.update(-0.004, 1.0, 0.0);
    EXPECT_TRUE(axis.diverging()) << "a zero crossing ends the convergence";
    EXPECT_DOUBLE_EQ(crossed, ee.force(-0.004));
    axis.update(0.001, 1.0, 0.0);
    const double stepped = axis.update(0.3, -1.0, 0.0);  // a 0.3 m step while "converging"
    EXPECT_TRUE(axis.diverging());
    EXPECT_DOUBLE_EQ(stepped, ee.max_force());
  }
}

TEST(FicBound, HoldPointIsClampedIntoTheSpring) {
  FicOptions options;
  options.hold_period = 1e-3;
  options.delay_ticks = 1.0;
  const Sigmoid ee(5000, 0.005, 0.006, 150);
  FicAxis axis(ee, options);
  axis.update(0.0055, 1.0, 0.0);
  // converging fast: e + h T de / 2 = 0.0001 - 1.5 would lie far beyond the target
  const double h = axis.update(0.0001, -1000.0, 0.0);
  EXPECT_FALSE(axis.diverging());
  EXPECT_NEAR(h, -axis.convergence_stiffness() * 0.5 * 0.0055, 1e-12);
  EXPECT_LE(std::abs(h), ee.force(0.0055) + 1e-12);
}

TEST(FicBound, RestBandIsStrict) {
  FicOptions options;
  options.rest_band = 1e-2;
  const Sigmoid ee(5000, 0.005, 0.006, 150);
  FicAxis at_boundary(ee, options);
  at_boundary.update(0.004, 1.0, 0.0);
  at_boundary.update(0.0039, -1e-2, 0.0);
  EXPECT_FALSE(at_boundary.diverging()) << "|de| = v_rest is not at rest";
  FicAxis inside(ee, options);
  inside.update(0.004, 1.0, 0.0);
  inside.update(0.0039, -0.999e-2, 0.0);
  EXPECT_TRUE(inside.diverging()) << "|de| < v_rest is at rest, and rest diverges";
}

TEST(FicBound, UnchangedRestPhaseKeepsAConvergingAxisOnItsSpring) {
  FicOptions options;
  options.rest_band = 1e-2;
  options.rest_phase = RestPhase::unchanged;
  const Sigmoid ee(5000, 0.005, 0.08, 150);
  FicAxis axis(ee, options);
  axis.update(0.0057, 1.0, 0.0);
  axis.update(0.0055, -1.0, 0.0);
  ASSERT_FALSE(axis.diverging());
  const double k_c = axis.convergence_stiffness();
  const double resting = axis.update(0.0052, 1e-3, 0.0);  // at rest, drifting outwards
  EXPECT_FALSE(axis.diverging());
  EXPECT_DOUBLE_EQ(resting, k_c * (0.0052 - 0.5 * 0.0057));
  const double beyond = axis.update(0.00571, 1e-3, 0.0);  // past x_max: diverging again
  EXPECT_TRUE(axis.diverging());
  EXPECT_NEAR(beyond, ee.force(0.00571), 1e-12);
  EXPECT_NEAR(k_c * 0.5 * 0.0057, ee.force(0.0057), 1e-9) << "the antagonist's spring meets F at x_max";
  EXPECT_NEAR(beyond, ee.force(0.0057), ee.max_slope() * 1e-5 + 1e-9) << "so leaving it is continuous";
}

TEST(FicBound, ConfigureChangesOptionsAndKeepsTheState) {
  FicAxis axis(Sigmoid(5000, 0.005, 0.006, 150), FicOptions{});
  axis.update(0.0055, 1.0, 0.0);
  FicOptions options;
  options.damping = 4.0;
  EXPECT_TRUE(axis.configure(options));
  EXPECT_EQ(axis.peak_error(), 0.0055);
  EXPECT_EQ(axis.options().damping, 4.0);
  options.delay_ticks = -1.0;
  EXPECT_FALSE(axis.configure(options));
  EXPECT_TRUE(axis.fault());
  EXPECT_EQ(axis.options().delay_ticks, 0.0) << "invalid options change nothing";
}

}  // namespace
