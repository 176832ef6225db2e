// Properties of the force profiles (SPEC 1): energy is the integral of force, continuity, the
// documented jump at x_b, the bound on |F|, symmetry, the rounding bound of the exp form of F,
// and validation messages.
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "test_support.hpp"

#include "agonist/profile.hpp"

namespace {

using agonist_test::expect_config_error;
using agonist::ConfigError;
using agonist::Linear;
using agonist::Profile;
using agonist::Sigmoid;

/// Table 1 of paper 000 (simulation gains) and paper 001's rotary bench, incl. K0 x0 > F_max.
std::vector<Profile> table_profiles() {
  return {Sigmoid(5000, 0.005, 0.006, 150), Sigmoid(100, 0.057, 0.63, 100), Sigmoid(5000, 0.01, 0.011, 50),
          Sigmoid(0.1, 0.10, 0.11, 15),     Sigmoid(100, 0.10, 0.11, 15),   Sigmoid(1000, 0.10, 0.11, 15),
          Sigmoid(10, 0.2, 0.9, 5, 4.0)};
}

/// Errors strictly inside each branch, both signs.
std::vector<double> branch_samples(const Profile& p) {
  const double x0 = p.linear_limit(), xb = p.saturation();
  std::vector<double> samples;
  for (double fraction : {0.1, 0.5, 0.9}) samples.push_back(fraction * x0);
  for (double fraction : {0.02, 0.1, 0.3, 0.7, 0.95}) samples.push_back(x0 + fraction * (xb - x0));
  for (double factor : {1.1, 2.0, 10.0}) samples.push_back(factor * xb);
  const std::size_t positive = samples.size();
  for (std::size_t i = 0; i < positive; ++i) samples.push_back(-samples[i]);
  return samples;
}

TEST(Profile, EnergyDerivativeIsForceInEveryBranch) {
  for (const Profile& p : table_profiles()) {
    const double step = 1e-4 * (p.saturation() - p.linear_limit()) / p.shape();
    for (double e : branch_samples(p)) {
      const double derivative = (p.energy(e + step) - p.energy(e - step)) / (2.0 * step);
      EXPECT_NEAR(derivative, p.force(e), 1e-6 * p.peak_force()) << "e = " << e;
    }
  }
}

/// A dense grid over [-1.5 xb, 1.5 xb] (every branch, both signs), plus errors x0 + u b for u
/// from 1e-13 to S (where 1 - exp(-u) has lost its relative precision), x0 itself, and the
/// doubles next to x0 and xb.
std::vector<double> dense_grid(const Profile& p) {
  const double x0 = p.linear_limit(), xb = p.saturation(), b = (xb - x0) / p.shape();
  std::vector<double> grid;
  constexpr int kPoints = 20000;
  for (int i = 0; i <= kPoints; ++i) grid.push_back(1.5 * xb * (2.0 * i / kPoints - 1.0));
  for (double u = 1e-13; u < p.shape(); u *= 1.1) grid.push_back(x0 + u * b);
  for (double edge : {x0, xb})
    for (double e : {std::nextafter(edge, 0.0), edge, std::nextafter(edge, 2.0 * edge)}) grid.push_back(e);
  const std::size_t positive = grid.size();
  for (std::size_t i = 0; i < positive; ++i) grid.push_back(-grid[i]);
  return grid;
}

/// F(e) of eq. 6 in long double from the same double parameters, with the branch chosen by the
/// same double comparisons as Profile::force.
long double reference_force(const Profile& p, double e) {
  const long double k0 = p.stiffness(), x0 = p.linear_limit(), xb = p.saturation(), f_max = p.max_force();
  const long double magnitude = std::abs(static_cast<long double>(e)), sign = e < 0.0 ? -1.0L : 1.0L;
  if (std::abs(e) < p.linear_limit()) return k0 * e;
  if (std::abs(e) >= p.saturation()) return sign * f_max;
  const long double b = (xb - x0) / static_cast<long double>(p.shape());
  return sign * ((f_max - k0 * x0) * -std::expm1(-(magnitude - x0) / b) + k0 * x0);
}

TEST(Profile, ForceWithinItsRoundingBoundOfALongDoubleReference) {
  // The bound stated at Profile::force: 9 r peak_force() with r = 2^-53, plus the reference's
  // own rounding (a few long double epsilons of peak_force()).
  const double r = std::numeric_limits<double>::epsilon() / 2.0;
  const long double reference_rounding = 8.0L * std::numeric_limits<long double>::epsilon();
  for (const Profile& p : table_profiles()) {
    const long double tolerance = (9.0L * r + reference_rounding) * p.peak_force();
    for (double e : dense_grid(p)) {
      const long double error = std::abs(static_cast<long double>(p.force(e)) - reference_force(p, e));
      ASSERT_LE(error, tolerance) << "e = " << e << ", K0 = " << p.stiffness() << ", x0 = " << p.linear_limit();
    }
  }
}

TEST(Profile, ForceIsTheDerivativeOfEnergyOnADenseGrid) {
  // Central difference over [e - h, e + h]: (E(e + h) - E(e - h)) / 2h = F(e) + h^2 F''(xi) / 6,
  // with |F''| <= |dF| / b^2 on the sigmoid branch and 0 on the others. In floating point, each
  // E is within c r E_scale (E_scale = F_max |e| + |K0 x0^2 / 2 - F_max x0| + b |dF|, or
  // K0 e^2 / 2 on the linear branch: a few roundings of terms of at most that size, c = 8);
  // rounding e +- h moves each E by at most peak_force() r |e +- h|; F is within 9 r
  // peak_force(). h = 1e-5 b keeps the truncation term small against the rounding terms.
  // Points whose [|e| - h, |e| + h] straddles x0 (a kink of E) or xb (the jump dF exp(-S) of F)
  // are skipped.
  const double r = std::numeric_limits<double>::epsilon() / 2.0, c = 8.0;
  for (const Profile& p : table_profiles()) {
    const double k0 = p.stiffness(), x0 = p.linear_limit(), xb = p.saturation(), f_max = p.max_force();
    const double b = (xb - x0) / p.shape(), delta_f = f_max - k0 * x0, h = 1e-5 * b;
    const double curvature = std::abs(delta_f) / (b * b);
    int checked = 0;
    for (double e : dense_grid(p)) {
      const double magnitude = std::abs(e), reach = magnitude + h;
      if ((magnitude - h < x0 && reach >= x0) || (magnitude - h < xb && reach >= xb)) continue;
      const bool linear = reach < x0, sigmoid = !linear && reach < xb;
      const double energy_scale = linear ? 0.5 * k0 * reach * reach
                                         : f_max * reach + std::abs(0.5 * k0 * x0 * x0 - f_max * x0) + b * std::abs(delta_f);
      const double truncation = sigmoid ? h * h * curvature / 6.0 : 0.0;
      const double rounding = (2.0 * c * r * energy_scale + 2.0 * p.peak_force() * r * reach) / (2.0 * h);
      const double derivative = (p.energy(e + h) - p.energy(e - h)) / (2.0 * h);
      ASSERT_NEAR(derivative, p.force(e), truncation + rounding + 9.0 * r * p.peak_force())
          << "e = " << e << ", K0 = " << k0 << ", x0 = " << x0;
      ++checked;
    }
    EXPECT_GT(checked, 20000) << "most of the grid is away from x0 and xb";
  }
}

TEST(Profile, ForceAndEnergyContinuousAtLinearLimit) {
  for (const Profile& p : table_profiles()) {
    const double x0 = p.linear_limit();
    const double below = std::nextafter(x0, 0.0);
    EXPECT_NEAR(p.force(below), p.force(x0), 1e-9 * p.peak_force());
    EXPECT_NEAR(p.energy(below), p.energy(x0), 1e-12 * p.peak_force() * x0);
    EXPECT_NEAR(p.force(-below), p.force(-x0), 1e-9 * p.peak_force());
  }
}

TEST(Profile, JumpAtSaturationIsDeltaFTimesExpMinusS) {
  for (const Profile& p : table_profiles()) {
    const double xb = p.saturation();
    const double delta_f = p.max_force() - p.stiffness() * p.linear_limit();
    const double jump = p.force(xb) - p.force(std::nextafter(xb, 0.0));
    EXPECT_NEAR(jump, delta_f * std::exp(-p.shape()), 1e-9 * p.peak_force());
    EXPECT_NEAR(p.energy(xb), p.energy(std::nextafter(xb, 0.0)), 1e-12 * p.peak_force() * xb);
  }
}

TEST(Profile, ForceBoundedByMaxForceWhenLinearPartBelowIt) {
  std::mt19937 rng(7);
  for (const Profile& p : table_profiles()) {
    std::uniform_real_distribution<double> error(-5.0 * p.saturation(), 5.0 * p.saturation());
    for (int i = 0; i < 20000; ++i) {
      const double f = p.force(error(rng));
      EXPECT_LE(std::abs(f), p.peak_force() * (1.0 + 1e-15));
      if (p.stiffness() * p.linear_limit() <= p.max_force()) {
        EXPECT_LE(std::abs(f), p.max_force() * (1.0 + 1e-15));
      }
    }
  }
}

TEST(Profile, OddForceEvenEnergyAndNonNegativeEnergy) {
  for (const Profile& p : table_profiles()) {
    for (double e : branch_samples(p)) {
      EXPECT_DOUBLE_EQ(p.force(-e), -p.force(e));
      EXPECT_DOUBLE_EQ(p.energy(-e), p.energy(e));
      EXPECT_GE(p.energy(e), 0.0);
    }
  }
}

TEST(Profile, PeakForceWhenStiffnessTimesLimitExceedsMaxForce) {
  const Sigmoid p(1000, 0.10, 0.11, 15);  // K0 x0 = 100 N m > F_max = 15 N m (paper 001)
  EXPECT_DOUBLE_EQ(p.peak_force(), 100.0);
  EXPECT_GT(p.force(0.1), p.force(0.105));
  EXPECT_DOUBLE_EQ(p.force(1.0), 15.0);
}

TEST(Profile, MaxSlopeMatchesSpec) {
  const Sigmoid p(5000, 0.005, 0.006, 150);
  EXPECT_NEAR(p.max_slope(), 20.0 * 125.0 / 0.001, 1e-6);  // 2.5e6 N/m (SPEC 2.1)
  EXPECT_DOUBLE_EQ(Linear(42).max_slope(), 42.0);
}

TEST(Profile, ArraysMatchScalars) {
  const Sigmoid p(5000, 0.005, 0.006, 150);
  Eigen::ArrayXd e = Eigen::ArrayXd::LinSpaced(101, -0.01, 0.01);
  const Eigen::ArrayXd f = p.force(e), energy = p.energy(e);
  for (Eigen::Index i = 0; i < e.size(); ++i) {
    EXPECT_EQ(f[i], p.force(e[i]));
    EXPECT_EQ(energy[i], p.energy(e[i]));
  }
}

TEST(Profile, LinearIsASpring) {
  const Linear p(300);
  for (double e : {-2.0, -0.1, 0.0, 0.3, 1e6}) {
    EXPECT_DOUBLE_EQ(p.force(e), 300.0 * e);
    EXPECT_DOUBLE_EQ(p.energy(e), 150.0 * e * e);
  }
  EXPECT_TRUE(std::isinf(p.max_force()));
}

TEST(Profile, InvalidParametersNameTheField) {
  const double nan = std::nan("");
  expect_config_error([] { Sigmoid(-1, 0.005, 0.006, 150); }, "stiffness (K0)");
  expect_config_error([&] { Sigmoid(nan, 0.005, 0.006, 150); }, "stiffness (K0)");
  expect_config_error([] { Sigmoid(5000, 0.0, 0.006, 150); }, "linear_limit (x0)");
  expect_config_error([] { Sigmoid(5000, -0.005, 0.006, 150); }, "linear_limit (x0)");
  expect_config_error([] { Sigmoid(5000, 0.006, 0.006, 150); }, "saturation (xb)");
  expect_config_error([] { Sigmoid(5000, 0.005, INFINITY, 150); }, "saturation (xb)");
  expect_config_error([] { Sigmoid(5000, 0.005, 0.006, 0.0); }, "max_force (F_max)");
  expect_config_error([&] { Sigmoid(5000, 0.005, 0.006, nan); }, "max_force (F_max)");
  expect_config_error([] { Sigmoid(5000, 0.005, 0.006, 150, 0.0); }, "shape (S)");
  expect_config_error([] { Sigmoid(5000, 0.005, 0.006, 150, -3.0); }, "shape (S)");
  expect_config_error([] { Linear(-2.0); }, "stiffness (K0)");
  try {
    Sigmoid(5000, 0.005, 0.004, 150);
  } catch (const ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("0.004"), std::string::npos) << "the value is named: " << error.what();
  }
}

}  // namespace
