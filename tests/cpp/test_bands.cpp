// Properties of the multi-band profiles (SPEC 15, docs/theory.md "Multi-band profiles") on chosen
// and random profiles: E' = F by central differences, E(0) = 0 and E >= 0, the sides as defined,
// continuity at every breakpoint except the stated jump dF_j exp(-S) at x_j, the peak force and
// the slopes bound what a scan finds, one band is the sigmoid, and bad input names the field.
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "band_profiles.hpp"
#include "test_support.hpp"

#include "agonist/fic.hpp"
#include "agonist/profile.hpp"

namespace {

using agonist::Band;
using agonist::Bands;
using agonist::BandSide;
using agonist::Profile;
using agonist::Sigmoid;
using agonist_test::expect_config_error;

std::vector<Profile> all_bands() {
  std::vector<Profile> profiles = agonist_test::chosen_bands();
  for (std::uint64_t seed = 1; seed <= 200; ++seed) profiles.push_back(agonist_test::random_bands(seed));
  return profiles;
}

/// Every breakpoint of one side (x~_0, each r_j and x_j) as magnitudes.
std::vector<double> breakpoints(const agonist::detail::BandSideTable& side) {
  std::vector<double> points{side.linear_limit()};
  for (int j = 0; j < side.count(); ++j) {
    points.push_back(side.segment(j).rise_start);
    points.push_back(side.segment(j).end);
  }
  return points;
}

/// Signed errors over [-1.3 x_end, 1.3 x_end] on a grid, both sides.
std::vector<double> grid(const Profile& p, int points = 4000) {
  std::vector<double> errors;
  for (int i = 0; i <= points; ++i) errors.push_back(1.3 * p.saturation() * (2.0 * i / points - 1.0));
  return errors;
}

/// The narrowest rise of a profile, b_j = (x_j - r_j)/S [m or rad].
double narrowest_b(const Profile& p) {
  double narrowest = std::numeric_limits<double>::infinity();
  for (bool negative : {false, true}) {
    const auto& side = p.band_table()->side(negative);
    for (int j = 0; j < side.count(); ++j) narrowest = std::min(narrowest, side.segment(j).b);
  }
  return narrowest;
}

TEST(Bands, EnergyDerivativeIsForceAwayFromTheBreakpoints) {
  for (const Profile& p : all_bands()) {
    const double h = 1e-4 * narrowest_b(p);
    for (double e : grid(p)) {
      const auto& side = p.band_table()->side(e < 0.0);
      bool near_breakpoint = false;
      for (double x : breakpoints(side)) near_breakpoint = near_breakpoint || std::abs(std::abs(e) - x) <= 2.0 * h;
      if (near_breakpoint || e == 0.0) continue;
      const double derivative = (p.energy(e + h) - p.energy(e - h)) / (2.0 * h);
      // truncation h^2 |F''| / 6 with |F''| <= |dF|/b^2 <= peak/b^2, and the roundings of E ~ peak |e|
      const double b = narrowest_b(p), scale = p.peak_force();
      const double tolerance = scale * (h * h / (6.0 * b * b) + 1e-13 * std::abs(e) / h + 1e-12);
      ASSERT_NEAR(derivative, p.force(e), tolerance) << "e = " << e << " in " << p.stiffness();
    }
  }
}

/// The integral of F from 0 to e (s from 0 to e: positive on both sides) by 5-point Gauss-Legendre on 64 subintervals of every piece
/// between the breakpoints of e's side (F is smooth inside a piece, and no node is a breakpoint).
double quadrature_energy(const Profile& p, double e) {
  static constexpr double kNodes[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831,
                                       0.9061798459386640};
  static constexpr double kWeights[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                                         0.4786286704993665, 0.2369268850561891};
  std::vector<double> edges{0.0};
  for (double x : breakpoints(p.band_table()->side(e < 0.0)))
    if (x < std::abs(e) && x > edges.back()) edges.push_back(x);
  edges.push_back(std::abs(e));
  const double sign = e < 0.0 ? -1.0 : 1.0;
  double total = 0.0;
  for (std::size_t piece = 0; piece + 1 < edges.size(); ++piece) {
    const double width = (edges[piece + 1] - edges[piece]) / 64.0;
    for (int k = 0; k < 64; ++k) {
      const double middle = edges[piece] + (k + 0.5) * width;
      for (int i = 0; i < 5; ++i) total += 0.5 * width * kWeights[i] * p.force(sign * (middle + 0.5 * width * kNodes[i]));
    }
  }
  return sign * total;
}

TEST(Bands, EnergyIsTheQuadratureOfForce) {
  for (const Profile& p : all_bands()) {
    for (double e : grid(p, 200)) {
      ASSERT_NEAR(p.energy(e), quadrature_energy(p, e), 1e-11 * p.peak_force() * std::abs(e)) << "e = " << e;
    }
  }
}

TEST(Bands, EnergyIsZeroAtZeroAndNonNegative) {
  for (const Profile& p : all_bands()) {
    EXPECT_EQ(p.energy(0.0), 0.0);
    EXPECT_EQ(p.force(0.0), 0.0);
    for (double e : grid(p)) {
      ASSERT_GE(p.energy(e), 0.0);
      ASSERT_GE(p.force(e) * e, 0.0) << "F has the sign of e";
    }
  }
}

TEST(Bands, EachSideIsItsOwnOddProfile) {
  for (std::uint64_t seed = 1; seed <= 50; ++seed) {
    const Bands p = agonist_test::random_bands(seed);
    const Bands positive(p.stiffness(), p.band_table()->positive(), p.shape());
    const Bands negative(p.stiffness(), p.band_table()->negative(), p.shape());
    for (double e : grid(p, 500)) {
      const double magnitude = std::abs(e);
      const Profile& own = e < 0.0 ? static_cast<const Profile&>(negative) : positive;
      EXPECT_EQ(p.force(e), std::copysign(own.force(magnitude), e));
      EXPECT_EQ(p.energy(e), own.energy(magnitude));
      EXPECT_EQ(positive.force(-e), -positive.force(e)) << "one side given: odd";
      EXPECT_EQ(positive.energy(-e), positive.energy(e));
    }
  }
}

TEST(Bands, ContinuousAtEveryBreakpointButTheStatedJumpAtEachBandEnd) {
  for (const Profile& p : all_bands()) {
    for (bool negative : {false, true}) {
      const auto& side = p.band_table()->side(negative);
      const double sign = negative ? -1.0 : 1.0;
      auto step_at = [&](double x) { return p.force(sign * x) - p.force(sign * std::nextafter(x, 0.0)); };
      auto energy_step = [&](double x) { return p.energy(sign * x) - p.energy(sign * std::nextafter(x, 0.0)); };
      const double tolerance = 1e-9 * p.peak_force();
      EXPECT_NEAR(step_at(side.linear_limit()), 0.0, tolerance);
      for (int j = 0; j < side.count(); ++j) {
        const auto& s = side.segment(j);
        if (j == 0 || s.rise_start > s.start) {  // else r_j = x_{j-1}: the previous band's jump, checked below
          EXPECT_NEAR(step_at(s.rise_start), 0.0, tolerance) << "the rise starts at the held level";
        }
        EXPECT_NEAR(sign * step_at(s.end), s.step * std::exp(-p.shape()), tolerance) << "band " << j;
        for (double x : {s.rise_start, s.end})
          EXPECT_NEAR(energy_step(x), 0.0, 1e-12 * p.peak_force() * x) << "E is continuous";
      }
    }
  }
}

TEST(Bands, PeakForceAndSlopesBoundAScan) {
  for (const Profile& p : all_bands()) {
    const double h = 1e-3 * narrowest_b(p);
    double largest = 0.0;
    for (double e : grid(p, 20000)) {
      largest = std::max(largest, std::abs(p.force(e)));
      ASSERT_LE(std::abs(p.force(e)), p.peak_force() * (1.0 + 1e-15));
      const double magnitude = std::abs(e) + h;
      const auto& side = p.band_table()->side(e < 0.0);
      bool near_end = false;
      for (int j = 0; j < side.count(); ++j) near_end = near_end || std::abs(magnitude - side.segment(j).end) <= 2.0 * h;
      if (near_end) continue;
      const double slope = (p.force(e + std::copysign(h, e)) - p.force(e)) / std::copysign(h, e);
      const Profile::SlopeRange range = p.slope_range(magnitude);
      const double slack = 1e-3 * std::max(std::abs(range.low), std::abs(range.high)) + 1e-9 * p.peak_force() / h;
      ASSERT_GE(slope, range.low - slack) << "e = " << e;
      ASSERT_LE(slope, range.high + slack) << "e = " << e;
      ASSERT_LE(slope, p.max_slope() + slack);
    }
    for (bool negative : {false, true}) {  // a level is reached at its breakpoint, and held beyond it
      const auto& side = p.band_table()->side(negative);
      for (int j = 0; j < side.count(); ++j) largest = std::max(largest, std::abs(p.force((negative ? -1.0 : 1.0) * side.segment(j).end)));
    }
    EXPECT_GE(largest, 0.999 * p.peak_force()) << "the peak is reached";
    EXPECT_EQ(p.max_force(), p.peak_force());
  }
}

TEST(Bands, OneBandRisingFromTheLinearLimitIsTheSigmoid) {
  for (const Sigmoid& s : {Sigmoid(5000, 0.005, 0.006, 150), Sigmoid(100, 0.057, 0.63, 100),
                           Sigmoid(1000, 0.10, 0.11, 15), Sigmoid(10, 0.2, 0.9, 5, 4.0)}) {
    const Bands b(s.stiffness(), BandSide{s.linear_limit(), {{s.linear_limit(), s.saturation(), s.max_force()}}},
                  s.shape());
    EXPECT_EQ(b.peak_force(), s.peak_force());
    EXPECT_EQ(b.max_slope(), s.max_slope());
    for (double e : grid(s, 2000)) {
      EXPECT_EQ(b.force(e), s.force(e)) << "e = " << e;
      EXPECT_NEAR(b.energy(e), s.energy(e), 1e-13 * s.peak_force() * (std::abs(e) + s.saturation()));
      for (double magnitude : {std::abs(e)}) {
        EXPECT_NEAR(b.slope_range(magnitude).low, s.slope_range(magnitude).low, 1e-9 * s.max_slope());
        EXPECT_NEAR(b.slope_range(magnitude).high, s.slope_range(magnitude).high, 1e-9 * s.max_slope());
      }
    }
  }
}

TEST(Bands, CopiesShareTheTableAndNaNGivesNaN) {
  const Profile p = agonist_test::chosen_bands()[1];
  const Profile copy = p;
  EXPECT_EQ(copy.band_table(), p.band_table());
  EXPECT_EQ(p.kind(), agonist::ProfileKind::bands);
  EXPECT_TRUE(std::isnan(p.force(std::nan(""))));
  EXPECT_TRUE(std::isnan(p.energy(std::nan(""))));
  EXPECT_EQ(p.linear_limit(), 0.03) << "the smaller side's x0";
  EXPECT_EQ(p.saturation(), 0.6) << "the larger last breakpoint";
}

TEST(Bands, HoldAveragedForceDoesTheWorkOfTheEnergyChange) {
  // The FIC's diverging force under a hold is (E(e + T de) - E(e)) / (T de): eq. 2's energy
  // balance band by band, across breakpoints too.
  agonist::FicOptions options;
  options.hold_period = 1e-3;
  for (const Profile& p : all_bands()) {
    for (double e : grid(p, 60)) {
      if (e == 0.0) continue;  // at e = 0 with x_max = 0 the axis converges on a spring of K_c = 0
      for (double rate : {0.05, 3.0}) {
        const double de = std::copysign(rate * p.saturation(), e);
        agonist::FicAxis axis(p, options);
        const double h = axis.update(e, de, 0.0);
        const double step = options.hold_period * de;
        EXPECT_NEAR(h * step, p.energy(e + step) - p.energy(e), 1e-12 * p.peak_force() * p.saturation());
        EXPECT_LE(std::abs(h), p.peak_force() * (1.0 + 1e-12));
      }
    }
  }
}

TEST(Bands, InvalidBandsNameTheFieldAndValue) {
  const BandSide good{0.01, {{0.01, 0.02, 10}}};
  expect_config_error([&] { Bands(-1, good); }, "Bands: stiffness (K0) must be finite and >= 0, got -1");
  expect_config_error([&] { Bands(100, good, 0.0); }, "shape (S) must be finite and > 0, got 0");
  expect_config_error([&] { Bands(100, BandSide{0.0, good.bands}); }, "positive.linear_limit (x0) must be finite and > 0, got 0");
  expect_config_error([&] { Bands(100, good, BandSide{0.01, {}}); }, "negative.bands (count) must be between 1 and 16, got 0");
  expect_config_error([&] { Bands(100, BandSide{0.01, std::vector<Band>(17, Band{0.01, 0.02, 1})}); },
                      "positive.bands (count) must be between 1 and 16, got 17");
  expect_config_error([&] { Bands(100, BandSide{0.01, {{0.005, 0.02, 10}}}); },
                      "positive.bands[0].rise_start (r) must be finite and >= 0.01 (linear_limit), got 0.005");
  expect_config_error([&] { Bands(100, BandSide{0.01, {{0.01, 0.02, 10}, {0.015, 0.03, 20}}}); },
                      "positive.bands[1].rise_start (r) must be finite and >= 0.02 (the previous band's end), got 0.01");
  expect_config_error([&] { Bands(100, BandSide{0.01, {{0.02, 0.02, 10}}}); },
                      "positive.bands[0].end (x) must be finite and > rise_start 0.02, got 0.02");
  expect_config_error([&] { Bands(100, good, BandSide{0.01, {{0.01, 0.02, -3}}}); },
                      "negative.bands[0].level (F) must be finite and > 0, got -3");
  expect_config_error([&] { Bands(100, BandSide{0.01, {{0.01, INFINITY, 10}}}); }, "positive.bands[0].end (x)");
  expect_config_error([] { Profile(agonist::ProfileParameters{agonist::ProfileKind::bands, 100, 0.01, 0.02, 10, 20}); },
                      "Bands: kind must be sigmoid or linear");
  EXPECT_STREQ(Profile::check(agonist::ProfileParameters{agonist::ProfileKind::bands, 100, 0.01, 0.02, 10, 20}), "kind");
}

}  // namespace
