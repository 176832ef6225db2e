// The continuous convergence rule (docs/theory.md, "The continuous rule"): its force is a
// Lipschitz function of the error path at every switch (checked on more than a million random
// ticks), it stays within the profile's peak, its storage is bounded below and never grows by
// more than the work done on the axis, the descent from x_max to 0 does zero net work, a turn
// back re-arms the profile, a restart on stall moves the force at its stated rate, and the
// sampled-data sizing knows its steepest slope.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "band_profiles.hpp"

#include "agonist/fic.hpp"
#include "agonist/sampled_data.hpp"

namespace {

using agonist::ConvergenceRule;
using agonist::FicAxis;
using agonist::FicOptions;
using agonist::Linear;
using agonist::Profile;
using agonist::Sigmoid;

/// Table 1's profiles, the rotary bench's (K_0 x_0 > F_max: a falling band), widened and sized
/// bands, a linear profile, and multi-band profiles (chosen and random).
std::vector<Profile> continuous_profiles() {
  std::vector<Profile> profiles{Sigmoid(5000, 0.005, 0.006, 150), Sigmoid(100, 0.057, 0.63, 100),
                                Sigmoid(5000, 0.01, 0.011, 50),   Sigmoid(1000, 0.10, 0.11, 15),
                                Sigmoid(5000, 0.005, 0.0675, 150), Sigmoid(5000, 0.005, 0.2, 60),
                                Linear(800)};
  for (const Profile& bands : agonist_test::chosen_bands()) profiles.push_back(bands);
  for (std::uint64_t seed = 200; seed < 216; ++seed) profiles.push_back(agonist_test::random_bands(seed));
  return profiles;
}

FicOptions continuous(double hold = 0.0, double delay = 0.0, double rest_band = 0.0, double restart_rate = 0.0,
                      double damping = 0.0) {
  FicOptions options;
  options.rule = ConvergenceRule::continuous;
  options.hold_period = hold;
  options.delay_ticks = delay;
  options.rest_band = rest_band;
  options.restart_rate = restart_rate;
  options.damping = damping;
  return options;
}

std::vector<FicOptions> continuous_option_sets() {
  return {continuous(), continuous(1e-3), continuous(1e-3, 1.0, 1e-2), continuous(1e-3, 1.0, 1e-2, 500.0),
          continuous(1e-3, 3.0, 5e-2, 5000.0, 4.0), continuous(0.0, 0.0, 1e-2, 0.0, 2.0)};
}

/// Random error paths with no jumps of the target: smooth motion, reversals, rests and zero
/// crossings, on every scale of the profile.
class Walk {
 public:
  Walk(const Profile& profile, std::uint64_t seed)
      : scale_(std::isfinite(profile.saturation()) ? 2.0 * profile.saturation() : 0.05), random_(seed) {}

  struct Tick {
    double error, error_rate, velocity;
  };

  Tick next() {
    const double u = uniform(0.0, 1.0);
    if (u < 0.02) rate_ = 0.0;                                  // a rest
    else if (u < 0.06) rate_ = -rate_;                          // a reversal
    else if (u < 0.08) rate_ = uniform(-50.0, 50.0) * scale_;   // a fast motion (an impact)
    else rate_ += uniform(-1.0, 1.0) * scale_;
    rate_ = std::clamp(rate_, -80.0 * scale_, 80.0 * scale_);
    error_ = std::clamp(error_ + 1e-3 * rate_, -3.0 * scale_, 3.0 * scale_);
    return {error_, rate_, -rate_ + uniform(-0.1, 0.1)};
  }

 private:
  double uniform(double low, double high) { return std::uniform_real_distribution<double>(low, high)(random_); }
  double scale_;
  double error_ = 0.0, rate_ = 0.0;
  std::mt19937_64 random_;
};

TEST(ContinuousRule, ForceIsLipschitzOnTheErrorPathOverAMillionTicks) {
  long checked = 0;
  std::uint64_t seed = 20261223;
  for (const Profile& profile : continuous_profiles()) {
    const double slope = agonist::max_convergence_stiffness(profile, ConvergenceRule::continuous);
    // rounding; eq. 6's steps of dF exp(-S) at x_b or at each x_j (about 1e-7 N for Table 1, but
    // 14 % of dF at S = 2) are added where the force point crosses them
    const double tolerance = 1e-6 * (std::isfinite(profile.peak_force()) ? profile.peak_force() : 1.0);
    for (const FicOptions& options : continuous_option_sets()) {
      FicAxis axis(profile, options);
      Walk walk(profile, ++seed);
      Walk::Tick last = walk.next();
      axis.update(last.error, last.error_rate, last.velocity);
      double point = axis.force_point(), force = axis.force();
      double worst = 0.0;
      for (int k = 0; k < 30000; ++k) {
        const Walk::Tick tick = walk.next();
        const double h = axis.update(tick.error, tick.error_rate, tick.velocity);
        const double bound = slope * std::abs(axis.force_point() - point) +
                             options.damping * std::abs(tick.velocity - last.velocity) +
                             options.restart_rate * options.hold_period + tolerance +
                             agonist_test::jumps_between(profile, point, axis.force_point());
        ASSERT_TRUE(std::isfinite(h));
        ASSERT_LE(std::abs(h - force), bound)
            << "K0 " << profile.stiffness() << " e " << tick.error << " from " << point << " to "
            << axis.force_point() << " on the profile " << axis.diverging();
        ASSERT_LE(std::abs(axis.spring_force()), profile.peak_force() * (1.0 + 1e-12));
        ASSERT_GE(axis.stored_energy(), 0.0);
        worst = std::max(worst, std::abs(h - force) / bound);
        point = axis.force_point();
        force = h;
        last = tick;
        ++checked;
      }
      EXPECT_GT(worst, 0.01) << "the walk never moved the force near its bound";
    }
  }
  EXPECT_GE(checked, 1000000);
}

TEST(ContinuousRule, StorageGrowsByNoMoreThanTheWorkDoneOnTheAxis) {
  // dS <= h de along every branch (docs/theory.md): on fine random walks the storage S_k - S_0
  // never exceeds the trapezoidal work sum of h de, and it is never negative. The trapezoid
  // misstates the work of a step by at most |de|^3 max|F''| / 12 (the largest over the step),
  // and by J |de| / 2 more across a force step J of the profile (eq. 6's dF exp(-S)).
  std::uint64_t seed = 7;
  for (const Profile& profile : continuous_profiles()) {
    const double scale = std::isfinite(profile.saturation()) ? 2.0 * profile.saturation() : 0.05;
    FicAxis axis(profile, continuous());
    std::mt19937_64 random(++seed);
    std::uniform_real_distribution<double> jitter(-1.0, 1.0);
    double e = 0.0, rate = 0.0, work = 0.0;
    axis.update(e, 0.0, 0.0);
    double h = axis.force(), start = axis.stored_energy(), dissipated_share = 0.0, trapezoid_slack = 0.0;
    for (int k = 0; k < 400000; ++k) {
      rate = std::clamp(rate + 0.05 * jitter(random), -1.0, 1.0);
      if (k % 5000 == 0) rate = -rate;
      const double next = std::clamp(e + 1e-4 * scale * rate, -2.0 * scale, 2.0 * scale);
      const double h_next = axis.update(next, next - e, 0.0);
      work += 0.5 * (h + h_next) * (next - e);
      const double de = std::abs(next - e);
      trapezoid_slack += de * de * de * agonist_test::max_curvature_between(profile, e, next) / 12.0 +
                         0.5 * agonist_test::jumps_between(profile, e, next) * de;
      e = next;
      h = h_next;
      const double storage = axis.stored_energy();
      ASSERT_GE(storage, 0.0);
      ASSERT_LE(storage - start, work + 1e-9 * profile.peak_force() * scale + 1e-6 * std::abs(work) + trapezoid_slack)
          << "K0 " << profile.stiffness() << " at e = " << e;
      dissipated_share = (work - (storage - start)) / std::max(1e-12, std::abs(work) + storage);
    }
    EXPECT_GE(dissipated_share, 0.0);
  }
}

/// Drives the axis out to x_max on the profile, then back to 0 in fine steps; returns the work
/// the axis does on the way back, -integral h de [J] (zero for a descent of zero net work).
double descent_work(FicAxis& axis, double x_max, int steps = 200000) {
  for (int i = 0; i <= steps; ++i) axis.update(x_max * i / steps, x_max, 0.0);
  EXPECT_TRUE(axis.diverging());
  double work = 0.0, h = axis.force(), e = x_max;
  for (int i = steps - 1; i >= 0; --i) {
    const double next = x_max * i / steps;
    const double h_next = axis.update(next, -x_max, 0.0);
    work += 0.5 * (h + h_next) * (e - next);
    h = h_next;
    e = next;
  }
  EXPECT_NEAR(h, 0.0, 1e-9 * axis.profile().peak_force()) << "the force is not 0 at the target";
  return work;
}

TEST(ContinuousRule, DescentFromXmaxToTheTargetDoesZeroNetWork) {
  // In the linear region and in saturation (where F' = 0 <= k_down) the descent is the line of
  // slope L F(x_max)/x_max meeting the braking line -L F/x_max e, whose work cancels.
  const Sigmoid table1(5000, 0.005, 0.0675, 150);
  for (double x_max : {0.001, 0.004, 0.3, 1.0}) {
    FicAxis axis(table1, continuous());
    const double work = descent_work(axis, x_max);
    EXPECT_NEAR(work, 0.0, 1e-6 * table1.energy(x_max)) << "x_max " << x_max;
  }
  FicAxis linear(Linear(800), continuous());
  EXPECT_NEAR(descent_work(linear, 0.02), 0.0, 1e-6 * 0.5 * 800 * 0.02 * 0.02);
}

TEST(ContinuousRule, ForceIsContinuousAtEntryAndExitAndMatchesTheProfileOutside) {
  const Sigmoid profile(5000, 0.005, 0.2, 60);
  FicAxis axis(profile, continuous());
  for (int i = 0; i <= 100; ++i) EXPECT_DOUBLE_EQ(axis.update(0.05 * i / 100, 1.0, 0.0), profile.force(0.05 * i / 100));
  EXPECT_TRUE(axis.diverging());
  const double k_down = agonist::continuous_descent_slope(profile, 0.05);
  EXPECT_NEAR(axis.update(0.0499, -1.0, 0.0), profile.force(0.05) - k_down * 1e-4, 1e-9);  // the entry
  EXPECT_FALSE(axis.diverging());
  EXPECT_NEAR(axis.convergence_stiffness(), k_down, 1e-9 * k_down);
  EXPECT_NEAR(axis.update(1e-7, -1.0, 0.0), 0.0, 2.0 * k_down * 1e-7);  // the exit at the target
  EXPECT_DOUBLE_EQ(axis.update(-1e-4, -1.0, 0.0), profile.force(-1e-4));  // the far side: on the profile again
}

TEST(ContinuousRule, TurningBackReArmsTheProfileBeforeXmax) {
  for (const Profile& profile : continuous_profiles()) {
    const double x_max = std::isfinite(profile.saturation()) ? 0.5 * (profile.linear_limit() + profile.saturation())
                                                              : 0.02;
    FicAxis axis(profile, continuous());
    for (int i = 0; i <= 1000; ++i) axis.update(x_max * i / 1000, 1.0, 0.0);
    for (int i = 999; i >= 400; --i) axis.update(x_max * i / 1000, -1.0, 0.0);  // part of the way back
    EXPECT_FALSE(axis.diverging());
    EXPECT_LT(axis.force(), profile.force(0.4 * x_max));
    bool re_armed = false;
    for (int i = 401; i <= 1000 && !re_armed; ++i) {
      axis.update(x_max * i / 1000, 1.0, 0.0);
      re_armed = axis.diverging();
    }
    EXPECT_TRUE(re_armed) << "K0 " << profile.stiffness() << ": the force never returned to the profile";
  }
}

TEST(ContinuousRule, AtRestAForceOnItsProfileStaysOnIt) {
  // Jitter inside the rest band (noise on a still axis) meets the profile's own slope K_0, as the
  // papers' rest band does, not the descent's and reload's steeper ones; moving inwards faster
  // than v_rest starts the descent.
  const Sigmoid profile(5000, 0.005, 0.2, 60);
  FicAxis axis(profile, continuous(0.0, 0.0, 1e-2));
  for (int i = 0; i <= 100; ++i) axis.update(0.002 * i / 100, 1.0, 0.0);
  std::mt19937_64 random(5);
  std::uniform_real_distribution<double> jitter(-2e-5, 2e-5);
  for (int k = 0; k < 1000; ++k) {
    const double e = 0.002 + jitter(random);
    EXPECT_DOUBLE_EQ(axis.update(e, 5e-3 * (k % 2 ? 1.0 : -1.0), 0.0), profile.force(e));
    EXPECT_TRUE(axis.diverging());
  }
  const double moving = axis.update(0.0019, -0.1, 0.0);
  EXPECT_FALSE(axis.diverging());
  EXPECT_LT(moving, profile.force(0.0019));
}

TEST(ContinuousRule, RestartOnStallMovesTheForceBackAtItsRate) {
  const Sigmoid profile(5000, 0.005, 0.2, 60);
  const double period = 1e-3, rate = 500.0;
  FicOptions options = continuous(period, 0.0, 1e-2, rate);
  options.restart_time = 0.05;
  FicAxis axis(profile, options);
  for (int i = 0; i <= 100; ++i) axis.update(0.05 * i / 100, 1.0, 0.0);
  for (int i = 99; i >= 60; --i) axis.update(0.05 * i / 100, -1.0, 0.0);
  axis.update(0.03, 0.0, 0.0);  // the first tick at rest: the hold's path no longer leads the error
  const double stalled = axis.spring_force(), target = profile.force(0.03);
  ASSERT_LT(stalled, target - 1.0);
  int ticks = 1;
  double previous = stalled;
  while (!axis.diverging() && ticks < 100000) {
    axis.update(0.03, 0.0, 0.0);  // at rest: the same error, no rate
    ASSERT_LE(axis.spring_force() - previous, rate * period + 1e-12);
    ASSERT_GE(axis.spring_force(), previous);
    previous = axis.spring_force();
    ++ticks;
  }
  // the time at rest, then the gap at the restart rate
  const int expected = static_cast<int>(std::round(options.restart_time / period)) +
                       static_cast<int>(std::ceil((target - stalled) / (rate * period)));
  EXPECT_NEAR(ticks, expected, 2);
  EXPECT_DOUBLE_EQ(axis.force(), target);
}

TEST(ContinuousRule, UnitMassReleasedFromXmaxComesToRestAtTheTarget) {
  // An undamped unit mass released at rest beyond the band: the continuous rule brings it to
  // the target (no offset is left where the force is zero), with no more energy than it started with.
  for (const Profile& profile : {Profile(Sigmoid(5000, 0.005, 0.2, 60)), Profile(Sigmoid(100, 0.057, 0.63, 100)),
                                 Profile(Linear(800))}) {
    FicAxis axis(profile, continuous());
    const double start = std::isfinite(profile.saturation()) ? 1.5 * profile.saturation() : 0.05;
    const double dt = 1e-5;
    double x = -start, v = 0.0;  // target at 0: e = -x
    double initial = -1.0, worst = 0.0;
    for (int k = 0; k < 2000000; ++k) {
      const double h = axis.update(-x, v, v);
      if (initial < 0.0) initial = axis.stored_energy();
      v += h * dt;
      x += v * dt;
      worst = std::max(worst, 0.5 * v * v + axis.stored_energy());
    }
    EXPECT_LE(worst, initial * (1.0 + 1e-3) + 1e-9);
    EXPECT_LT(std::abs(x), 1e-3 * start) << "K0 " << profile.stiffness() << " stopped at " << x;
  }
}

TEST(ContinuousRule, SizingKnowsItsSteepestSlope) {
  // max_convergence_stiffness for the continuous rule is the largest reload slope k_up over
  // every x_max, found here by seeding an axis on the profile at each x_max of a dense scan.
  for (const Profile& profile : continuous_profiles()) {
    if (!std::isfinite(profile.saturation())) {
      EXPECT_DOUBLE_EQ(agonist::max_convergence_stiffness(profile, ConvergenceRule::continuous),
                       (agonist::kContinuousDescentRatio + 1.0) * profile.stiffness());
      continue;
    }
    double scanned = 0.0;
    for (int i = 1; i <= 30000; ++i) {
      for (double sign : {1.0, -1.0}) {  // a multi-band profile's sides differ
        FicAxis axis(profile, continuous());
        axis.update(sign * 3.0 * profile.saturation() * i / 30000.0, sign, 0.0);
        scanned = std::max(scanned, axis.reload_slope());
      }
    }
    const double found = agonist::max_convergence_stiffness(profile, ConvergenceRule::continuous);
    EXPECT_GE(found, scanned * (1.0 - 1e-9));
    EXPECT_NEAR(found, scanned, 1e-3 * scanned) << "K0 " << profile.stiffness();
    EXPECT_DOUBLE_EQ(agonist::linear_region_slope(profile.stiffness(), ConvergenceRule::continuous),
                     (agonist::kContinuousDescentRatio + 1.0) * profile.stiffness());
  }
}

}  // namespace
