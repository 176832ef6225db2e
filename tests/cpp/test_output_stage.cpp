// The output stage (include/agonist/output_stage.hpp): its bounds on random and adversarial
// input, the watchdog under packet loss and on a frozen state, the safe mode, the latch, the
// counts and the statuses; then the stage inside a Controller on the LWR 4+ tree.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include <Eigen/Cholesky>
#include <gtest/gtest.h>

#include "agonist/output_stage.hpp"
#include "test_support.hpp"
#include "tree_fixture.hpp"

namespace {

using agonist::FaultReason;
using agonist::OutputStage;
using agonist::OutputStageOptions;
using Eigen::VectorXd;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
using agonist_test::kInf;

OutputStageOptions options_at(double rate_hz) {
  OutputStageOptions options;
  options.period = 1.0 / rate_hz;
  options.torque_limits = agonist::testing::lwr4_torque_limits();
  return options;
}

/// Feeds `ticks` ticks of one composed torque with a fresh sequence and dq = 0.
void feed(OutputStage& stage, const VectorXd& torque, int ticks, std::uint64_t& sequence) {
  const VectorXd zero = VectorXd::Zero(stage.joints());
  for (int k = 0; k < ticks; ++k) stage.apply(torque, zero, ++sequence, zero);
}

/// Ticks needed to walk `distance` [N m] at `step` [N m] per tick.
int ticks_for(double distance, double step) { return static_cast<int>(std::ceil(distance / step - 1e-9)); }

TEST(OutputStage, RefusesBadOptionsNamingTheField) {
  using agonist_test::expect_config_error;
  auto with = [](auto change) {
    return [change] {
      OutputStageOptions options = options_at(1000.0);
      change(options);
      OutputStage stage(options);
    };
  };
  expect_config_error(with([](OutputStageOptions& o) { o.period = 0.0; }), "period [s] must be finite and > 0, got 0");
  expect_config_error(with([](OutputStageOptions& o) { o.period = kNan; }), "period [s]");
  expect_config_error(with([](OutputStageOptions& o) { o.torque_limits.resize(0); }), "torque_limits");
  expect_config_error(with([](OutputStageOptions& o) { o.torque_limits[3] = -1.0; }), "torque_limits[3] [N m]");
  expect_config_error(with([](OutputStageOptions& o) { o.torque_limits[0] = kInf; }), "torque_limits[0]");
  expect_config_error(with([](OutputStageOptions& o) { o.max_torque_rate = 0.0; }), "max_torque_rate [N m/s]");
  expect_config_error(with([](OutputStageOptions& o) { o.stale_ticks = -2; }), "stale_ticks must be >= 1");
  expect_config_error(with([](OutputStageOptions& o) { o.safe_damping = VectorXd::Ones(3); }), "safe_damping");
  expect_config_error(with([](OutputStageOptions& o) { o.safe_damping = -VectorXd::Ones(7); }), "safe_damping[0]");
  expect_config_error(with([](OutputStageOptions& o) { o.stall_error = 0.0; }), "stall_error");
  expect_config_error(with([](OutputStageOptions& o) { o.hold_stiffness = VectorXd::Ones(2); }), "hold_stiffness");
  expect_config_error(with([](OutputStageOptions& o) { o.hold_stiffness = -VectorXd::Ones(7); }), "hold_stiffness[0] [N m/rad]");
  expect_config_error(with([](OutputStageOptions& o) { o.hold_time = -1.0; }), "hold_time [s]");
  expect_config_error(with([](OutputStageOptions& o) { o.settle_time = 0.0; }), "settle_time [s] must be finite and > 0");
  expect_config_error(with([](OutputStageOptions& o) { o.stall_speed = kNan; }), "stall_speed");
  expect_config_error(with([](OutputStageOptions& o) { o.stall_time = -1.0; }), "stall_time");
}

TEST(OutputStage, DefaultsFollowThePeriodAndTheLimits) {
  for (const double rate : {100.0, 333.0, 500.0, 1000.0, 4000.0}) {
    const long ticks = OutputStage::default_stale_ticks(1.0 / rate);
    EXPECT_GE(ticks, OutputStage::kMinimumStaleTicks) << rate;
    EXPECT_GE(static_cast<double>(ticks) / rate, OutputStage::kStaleTime - 1e-12) << "at least 10 ms at " << rate;
    if (ticks > OutputStage::kMinimumStaleTicks) {
      EXPECT_LT(static_cast<double>(ticks - 1) / rate, OutputStage::kStaleTime) << "the fewest ticks covering 10 ms";
    }
  }
  const OutputStage stage(options_at(1000.0));
  EXPECT_EQ(stage.options().stale_ticks, OutputStage::default_stale_ticks(1e-3));
  EXPECT_TRUE(stage.options().safe_damping.isApprox(OutputStage::kSafeDampingTime * stage.options().torque_limits));
  EXPECT_DOUBLE_EQ(stage.max_step(), 1000.0 * 1e-3);
}

/// Random and adversarial composed torques, states and sequences: the command is always finite,
/// within the limits and within the rate limit, and the first one is ramped from zero.
TEST(OutputStage, BoundsHoldOnRandomAndAdversarialInput) {
  std::mt19937_64 random(12);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), chance(0.0, 1.0);
  const std::vector<double> adversarial{kNan, kInf, -kInf, 1e308, -1e308, 1e-310, -0.0, 5e3};
  auto value = [&](double scale) {
    if (chance(random) < 0.02) return adversarial[random() % adversarial.size()];
    return scale * unit(random);
  };
  for (const bool soft_start : {true, false}) {
    for (const double rate : {333.0, 1000.0}) {
      OutputStageOptions options = options_at(rate);
      options.soft_start = soft_start;
      OutputStage stage(options);
      const VectorXd& limits = stage.options().torque_limits;
      const double tolerance = 1e-9;
      VectorXd torque(7), velocity(7), hold(7), previous = VectorXd::Zero(7);
      std::uint64_t sequence = 0;
      for (int k = 0; k < 60000; ++k) {
        for (Eigen::Index i = 0; i < 7; ++i) {
          torque[i] = value(2.0 * limits[i]);
          velocity[i] = value(5.0);
          hold[i] = value(0.5 * limits[i]);
        }
        if (chance(random) < 0.8) ++sequence;
        if (chance(random) < 0.001) sequence = random();
        const FaultReason upstream = chance(random) < 0.001 ? FaultReason::law_fault : FaultReason::none;
        const VectorXd& command = stage.apply(torque, velocity, sequence, hold, upstream, value(0.1));
        ASSERT_TRUE(command.allFinite()) << k;
        ASSERT_TRUE((command.cwiseAbs().array() <= limits.array()).all()) << k;
        if (k > 0 || soft_start) {
          ASSERT_LE((command - previous).cwiseAbs().maxCoeff(), stage.max_step() * (1.0 + tolerance)) << k;
        }
        previous = command;
        if (k % 2000 == 1999) stage.reset();
      }
      EXPECT_GT(stage.counts().non_finite, 0U);
      EXPECT_GT(stage.counts().saturated, 0U);
      EXPECT_GT(stage.counts().rate_limited, 0U);
      EXPECT_GT(stage.counts().safe_mode, 0U);
      EXPECT_EQ(stage.counts().ticks, 60000U);
    }
  }
}

TEST(OutputStage, SoftStartRampsTheFirstCommandFromZero) {
  OutputStage stage(options_at(1000.0));
  const VectorXd target = (VectorXd(7) << 20, -12, 5, 0, 3.5, -1, 0.25).finished();
  const VectorXd zero = VectorXd::Zero(7);
  const int ramp = ticks_for(target.cwiseAbs().maxCoeff(), stage.max_step());
  for (int k = 1; k <= ramp + 5; ++k) {
    const VectorXd& command = stage.apply(target, zero, static_cast<std::uint64_t>(k), zero);
    for (Eigen::Index i = 0; i < 7; ++i) {
      const double expected = std::copysign(std::min(std::abs(target[i]), k * stage.max_step()), target[i]);
      EXPECT_NEAR(command[i], expected, 1e-9) << "joint " << i << " tick " << k;
    }
    EXPECT_EQ(stage.status().limiter_active, k < ramp) << "the last step of the ramp lands on the target, tick " << k;
  }
  EXPECT_EQ(stage.counts().rate_limited, static_cast<std::uint64_t>(ramp - 1));
  EXPECT_EQ(stage.fault(), FaultReason::none);

  OutputStageOptions options = options_at(1000.0);
  options.soft_start = false;
  OutputStage direct(options);
  EXPECT_TRUE(direct.apply(target, zero, 1, zero).isApprox(target)) << "without soft start the first command passes";
}

TEST(OutputStage, WatchdogRidesThroughRandomLossAndTripsOnAFrozenState) {
  OutputStage stage(options_at(1000.0));
  const long stale_ticks = stage.options().stale_ticks;
  std::mt19937_64 random(3);
  std::bernoulli_distribution drop(0.2);
  const VectorXd zero = VectorXd::Zero(7);
  std::uint64_t sequence = 0;
  for (int k = 0; k < 100000; ++k) {
    if (!drop(random)) ++sequence;
    stage.apply(zero, zero, sequence, zero);
  }
  EXPECT_EQ(stage.fault(), FaultReason::none) << "20 % random loss";
  EXPECT_GT(stage.counts().repeated_state, 15000U);
  EXPECT_EQ(stage.counts().stale, 0U);

  for (long k = 1; k <= stale_ticks; ++k) {  // frozen: the same sequence number from now on
    stage.apply(zero, zero, sequence, zero);
    EXPECT_EQ(stage.fault(), k < stale_ticks ? FaultReason::none : FaultReason::stale_state) << k;
  }
  EXPECT_EQ(stage.counts().stale, 1U);
}

TEST(OutputStage, SafeModeDampsAFreshStateAndLatchesUntilReset) {
  OutputStage stage(options_at(1000.0));
  const VectorXd velocity = (VectorXd(7) << 0.5, -1.0, 0.2, -0.3, 2.0, -40.0, 0.0).finished();
  const VectorXd zero = VectorXd::Zero(7);
  const VectorXd& damping = stage.options().safe_damping;
  const VectorXd& limits = stage.options().torque_limits;
  EXPECT_LE(-velocity.dot(damping.cwiseProduct(velocity)), 0.0) << "-dq^T D dq";
  std::uint64_t sequence = 0;
  stage.apply(zero, velocity, ++sequence, zero, FaultReason::law_fault);
  EXPECT_EQ(stage.fault(), FaultReason::law_fault);
  const VectorXd expected = (-damping.cwiseProduct(velocity)).cwiseMax(-limits).cwiseMin(limits);
  const int ramp = ticks_for(expected.cwiseAbs().maxCoeff(), stage.max_step());
  const VectorXd healthy = VectorXd::Constant(7, 3.0);
  for (int k = 0; k < ramp + 2; ++k) {
    const VectorXd& command = stage.apply(healthy, velocity, ++sequence, zero);  // healthy input: still latched
    EXPECT_LE(command.dot(velocity), 1e-12) << "the safe mode's power";
  }
  EXPECT_TRUE(stage.command().isApprox(expected));
  EXPECT_EQ(stage.fault(), FaultReason::law_fault);
  EXPECT_EQ(stage.counts().safe_mode, static_cast<std::uint64_t>(ramp + 3));
  EXPECT_GT(stage.counts().saturated, 0U) << "joint 6 at 40 rad/s asks more than its limit";

  stage.apply(healthy, velocity, sequence, zero, FaultReason::missing_target);
  EXPECT_EQ(stage.fault(), FaultReason::law_fault) << "the first reason is kept";
  stage.reset();
  EXPECT_EQ(stage.fault(), FaultReason::none);
  const VectorXd before = stage.command();
  const VectorXd& after = stage.apply(healthy, velocity, ++sequence, zero);
  EXPECT_LE((after - before).cwiseAbs().maxCoeff(), stage.max_step() * (1.0 + 1e-12)) << "no jump at reset";
}

/// Options whose safe mode holds for `hold_ticks` and settles over `settle_ticks` at 1 kHz,
/// with a rate limit that never acts on the tests' torques.
OutputStageOptions hold_options(int hold_ticks, int settle_ticks) {
  OutputStageOptions options = options_at(1000.0);
  options.hold_time = hold_ticks * options.period;
  options.settle_time = settle_ticks * options.period;
  options.max_torque_rate = 1e9;
  options.soft_start = false;
  return options;
}

TEST(OutputStage, SafeModeHoldsThePoseOnTheHoldTorqueThenLetsTheSpringGo) {
  constexpr int kHold = 40, kSettle = 20;
  OutputStage stage(hold_options(kHold, kSettle));
  const VectorXd command = (VectorXd(7) << 3, -30, 1, 12, 0, 0.5, 0).finished();
  const VectorXd gravity = (VectorXd(7) << 0, -28, 2, 10, 0, 0.4, 0).finished();
  const VectorXd q_fault = (VectorXd(7) << 0.1, 0.5, -0.2, 1.0, 0.0, -0.3, 0.2).finished();
  const VectorXd velocity = VectorXd::Constant(7, 0.1);
  const VectorXd& stiffness = stage.options().hold_stiffness;
  const VectorXd& damping = stage.options().safe_damping;
  EXPECT_TRUE(stiffness.isApprox(stage.options().torque_limits / OutputStage::kHoldDeflection)) << "the default";
  std::uint64_t sequence = 0;
  for (int k = 0; k < 5; ++k) stage.apply(command, q_fault, velocity, ++sequence, gravity, FaultReason::none, kNan);
  const VectorXd moved = q_fault + VectorXd::Constant(7, 0.01);
  stage.apply(VectorXd::Zero(7), moved, velocity, ++sequence, gravity, FaultReason::projection_fault, kNan);
  ASSERT_EQ(stage.safe_phase(), agonist::SafePhase::hold);
  EXPECT_TRUE(stage.hold_position().isApprox(q_fault)) << "the pose of the last healthy tick";
  const VectorXd held = gravity + stiffness.cwiseProduct(q_fault - moved) - damping.cwiseProduct(velocity);
  EXPECT_TRUE(stage.command().isApprox(held));
  for (int k = 1; k < kHold; ++k) stage.apply(VectorXd::Zero(7), moved, velocity, ++sequence, gravity, FaultReason::none, kNan);
  EXPECT_TRUE(stage.command().isApprox(held)) << "the whole hold_time";
  EXPECT_EQ(stage.safe_phase(), agonist::SafePhase::settle);
  for (int k = 0; k <= kSettle / 2; ++k)
    stage.apply(VectorXd::Zero(7), moved, velocity, ++sequence, gravity, FaultReason::none, kNan);
  const VectorXd halfway = gravity + 0.5 * stiffness.cwiseProduct(q_fault - moved) - damping.cwiseProduct(velocity);
  EXPECT_TRUE(stage.command().isApprox(halfway, 1e-12)) << "s = 1/2";
  for (int k = 0; k < kSettle; ++k) stage.apply(VectorXd::Zero(7), moved, velocity, ++sequence, gravity, FaultReason::none, kNan);
  EXPECT_EQ(stage.safe_phase(), agonist::SafePhase::settled);
  EXPECT_TRUE(stage.command().isApprox(gravity - damping.cwiseProduct(velocity)));
  EXPECT_EQ(stage.fault(), FaultReason::projection_fault);
}

TEST(OutputStage, TheStopButtonLatchesUntilReset) {
  OutputStage stage(hold_options(1000, 1000));
  const VectorXd command = VectorXd::Constant(7, 2.0), zero = VectorXd::Zero(7), q = VectorXd::Constant(7, 0.3);
  std::uint64_t sequence = 0;
  for (int k = 0; k < 3; ++k) stage.apply(command, q, zero, ++sequence, zero, FaultReason::none, kNan);
  stage.stop();
  EXPECT_EQ(stage.fault(), FaultReason::stop_requested);
  EXPECT_TRUE(stage.stop_requested());
  for (int k = 0; k < 50; ++k) stage.apply(VectorXd::Constant(7, -9.0), q, zero, ++sequence, zero, FaultReason::none, kNan);
  EXPECT_TRUE(stage.command().isZero()) << "held at the pose on the hold torque (zero here), the new torque ignored";
  EXPECT_EQ(stage.fault(), FaultReason::stop_requested) << "healthy ticks do not clear it";
  stage.reset();
  EXPECT_FALSE(stage.safe_mode());
  EXPECT_FALSE(stage.stop_requested());

  stage.apply(command, q, zero, ++sequence, zero, FaultReason::law_fault, kNan);
  stage.stop();
  EXPECT_EQ(stage.fault(), FaultReason::law_fault) << "the first reason is kept";
  EXPECT_TRUE(stage.stop_requested());
}

TEST(OutputStage, AnEstimatedStateIsHeldForReckoningTimeThenReleasedToTheBrakes) {
  OutputStageOptions options = hold_options(10, 10);
  options.reckoning_time = 0.02;
  OutputStage stage(options);
  const VectorXd command = VectorXd::Constant(7, 2.0), zero = VectorXd::Zero(7), q = VectorXd::Constant(7, 0.3);
  std::uint64_t sequence = 0;
  for (int k = 0; k < 3; ++k) stage.apply(command, q, zero, ++sequence, zero, FaultReason::none, kNan);
  stage.stop();
  int held = 0;
  while (stage.safe_phase() != agonist::SafePhase::released && held < 1000) {
    stage.apply(command, q, zero, sequence, zero, FaultReason::none, kNan, true);  // no new state: an estimate
    held += stage.safe_phase() == agonist::SafePhase::hold;
  }
  // A repeated state is a lost packet until the watchdog finds it stale (stale_ticks - 1 ticks), then an
  // estimate for reckoning_time (20 ticks); the hold's own clock (10 ticks) stands still on estimates.
  EXPECT_EQ(held, stage.options().stale_ticks - 1 + 20);
  EXPECT_TRUE(stage.command().isZero()) << "released: nothing to command";
  stage.apply(command, q, zero, ++sequence, zero, FaultReason::none, kNan);
  EXPECT_EQ(stage.safe_phase(), agonist::SafePhase::released) << "a fresh state does not take the arm back";
  stage.reset();
  EXPECT_EQ(stage.safe_phase(), agonist::SafePhase::none);
}

TEST(OutputStage, AStateThatCannotBeHeldGoesToTheHoldTorqueAtTheRateLimit) {
  for (const char* cause : {"non-finite dq", "frozen state", "wrong size"}) {
    OutputStage stage(options_at(1000.0));
    const VectorXd target = (VectorXd(7) << 30, -20, 10, 5, -2, 1, 0).finished();
    std::uint64_t sequence = 0;
    feed(stage, target, 100, sequence);
    ASSERT_TRUE(stage.command().isApprox(target));
    VectorXd velocity = VectorXd::Zero(7), short_velocity = VectorXd::Zero(3);
    const std::string what = cause;
    if (what == "non-finite dq") velocity[2] = kNan;
    if (what == "frozen state")
      for (long k = 0; k < stage.options().stale_ticks; ++k) stage.apply(target, velocity, sequence, velocity);
    const FaultReason expected_reason = what == "non-finite dq"  ? FaultReason::non_finite_input
                                        : what == "frozen state" ? FaultReason::stale_state
                                                                 : FaultReason::size_mismatch;
    VectorXd previous = stage.command();
    const double start = previous.cwiseAbs().maxCoeff();
    const int ramp = ticks_for(start, stage.max_step());
    for (int k = 1; k <= ramp + 3; ++k) {  // the hold torque is zero here: nothing to hold against or to damp
      const VectorXd& command = what == "wrong size" ? stage.apply(target, short_velocity, ++sequence, velocity)
                                                     : stage.apply(target, velocity, sequence, velocity);
      EXPECT_TRUE((command.cwiseAbs().array() <= previous.cwiseAbs().array() + 1e-12).all()) << cause << " " << k;
      EXPECT_NEAR(command.cwiseAbs().maxCoeff(), std::max(0.0, start - k * stage.max_step()), 1e-9) << cause << k;
      previous = command;
    }
    EXPECT_TRUE(stage.command().isZero()) << cause;
    EXPECT_EQ(stage.fault(), expected_reason) << cause;
  }
}

TEST(OutputStage, StatusesWarnAndLatchNothing) {
  OutputStageOptions options = options_at(1000.0);
  OutputStage stage(options);
  const VectorXd zero = VectorXd::Zero(7);
  const VectorXd noise = VectorXd::Constant(7, 0.5 * options.stall_speed);
  const auto stall_ticks = static_cast<int>(std::ceil(options.stall_time / options.period - 1e-9));
  std::uint64_t sequence = 0;
  for (int k = 1; k <= stall_ticks + 10; ++k) {
    stage.apply(zero, k % 2 ? noise : VectorXd(-noise), ++sequence, zero, FaultReason::none, 10.0 * options.stall_error);
    EXPECT_EQ(stage.status().stalled, k >= stall_ticks) << k;
  }
  stage.apply(zero, VectorXd::Constant(7, 2.0 * options.stall_speed), ++sequence, zero, FaultReason::none,
              10.0 * options.stall_error);
  EXPECT_FALSE(stage.status().stalled) << "moving";
  for (int k = 0; k < stall_ticks + 10; ++k)
    stage.apply(zero, zero, ++sequence, zero, FaultReason::none, 0.5 * options.stall_error);
  EXPECT_FALSE(stage.status().stalled) << "near the target";
  EXPECT_EQ(stage.counts().stalled, 11U);
  EXPECT_EQ(stage.fault(), FaultReason::none);

  stage.apply(VectorXd::Constant(7, 1e3), zero, ++sequence, zero);
  EXPECT_TRUE(stage.status().limiter_active);
  EXPECT_EQ(stage.fault(), FaultReason::none) << "a limiter warns, it does not fault";
}

TEST(OutputStage, SustainedRateLimitingIsAFaultButASoftStartAStepOrABurstIsNot) {
  const OutputStageOptions options = options_at(1000.0);
  const VectorXd zero = VectorXd::Zero(7), high = (VectorXd(7) << 150, 150, 90, 90, 90, 30, 30).finished();
  std::uint64_t sequence = 0;
  OutputStage stage(options);
  feed(stage, high, 400, sequence);  // a 150-tick soft start, then steady
  const VectorXd step = high - VectorXd::Constant(7, 120.0).cwiseMin(high);
  EXPECT_EQ(stage.fault(), FaultReason::none) << "the soft start's ramp does not count";
  feed(stage, step, 1000, sequence);  // a bounded step and back: 120 ticks at the limit each way
  feed(stage, high, 1000, sequence);
  EXPECT_EQ(stage.fault(), FaultReason::none) << "a bounded step rides through";
  for (int burst = 0; burst < 5; ++burst) {  // short steps: 10 limited ticks each, then rest
    feed(stage, burst % 2 ? high : VectorXd(high - VectorXd::Constant(7, 10.0)), 10, sequence);
    feed(stage, burst % 2 ? high : VectorXd(high - VectorXd::Constant(7, 10.0)), 100, sequence);
  }
  EXPECT_EQ(stage.fault(), FaultReason::none) << "bursts of limiting ride through";
  int ticks = 0;
  for (; ticks < 5000 && stage.fault() == FaultReason::none; ++ticks)  // a chattering law: +-20 N m each tick
    stage.apply(VectorXd(high + VectorXd::Constant(7, ticks % 2 ? 20.0 : -20.0)), zero, ++sequence, zero);
  EXPECT_EQ(stage.fault(), FaultReason::sustained_rate_limit);
  const double window = options.sustained_limit_time / options.period;
  EXPECT_GT(ticks, 0.5 * window) << "not on the first limited tick";
  EXPECT_LT(ticks, 2.0 * window) << "within about the averaging time";
  OutputStage from_start(options);  // limited from its first tick on: the soft start must not hide it
  const int ramp = ticks_for(options.torque_limits.maxCoeff(), from_start.max_step());
  int limited_ticks = 0;
  for (; limited_ticks < 5000 && from_start.fault() == FaultReason::none; ++limited_ticks)
    from_start.apply(VectorXd(limited_ticks % 2 ? high : VectorXd(-high)), zero, ++sequence, zero);  // flailing
  EXPECT_EQ(from_start.fault(), FaultReason::sustained_rate_limit);
  EXPECT_GT(limited_ticks, ramp) << "the soft start's ramp still does not count";
  EXPECT_LT(limited_ticks, ramp + 2.0 * window) << "judged once a ramp to the largest limit would have ended";
  OutputStageOptions disabled = options;
  disabled.sustained_limit_share = 1.0;
  OutputStage tolerant(disabled);
  for (int k = 0; k < 1000; ++k)
    tolerant.apply(VectorXd(high + VectorXd::Constant(7, k % 2 ? 20.0 : -20.0)), zero, ++sequence, zero);
  EXPECT_EQ(tolerant.fault(), FaultReason::none) << "a share of 1 disables it";
}

TEST(OutputStage, RestartSoftStartsAgainWithFreshCounts) {
  OutputStage stage(options_at(1000.0));
  std::uint64_t sequence = 0;
  feed(stage, VectorXd::Constant(7, 5.0), 50, sequence);
  stage.restart();
  EXPECT_EQ(stage.counts().ticks, 0U);
  const VectorXd zero = VectorXd::Zero(7);
  EXPECT_NEAR(stage.apply(VectorXd::Constant(7, 5.0), zero, ++sequence, zero).maxCoeff(), stage.max_step(), 1e-12);
}

// The stage inside a Controller on the LWR 4+ tree.
class ControllerOutputStage : public ::testing::Test {
 protected:
  agonist::testing::TreeFixture f, plain;
  agonist::NodePtr tree(agonist::testing::TreeFixture& fixture) {
    return std::make_shared<agonist::Superposition>(std::vector<agonist::NodePtr>{fixture.ee, fixture.elbow, fixture.joints},
                                                    true);
  }
  OutputStageOptions options = options_at(1000.0);
};

TEST_F(ControllerOutputStage, IdleLimitersGiveTheComposedTorque) {
  options.sustained_limit_share = 1.0;  // the state is dictated, not physical: the law may fight the limit
  agonist::Controller staged(f.model, tree(f), options), bare(plain.model, tree(plain));
  EXPECT_EQ(bare.output_stage(), nullptr);
  VectorXd q = f.q0;
  std::uint64_t sequence = 0;
  for (int k = 0; k < 400; ++k) {
    q[1] = f.q0[1] + 0.02 * std::sin(0.01 * k);
    agonist::RobotState state = f.state(q, VectorXd::Constant(7, 0.02 * 0.01 * std::cos(0.01 * k) * 1e3));
    state.sequence = ++sequence;
    const VectorXd composed = bare.torque(state);
    const VectorXd& command = staged.torque(state);
    if (!staged.output_stage()->status().limiter_active) {
      EXPECT_TRUE(command.isApprox(composed, 1e-12)) << k;
    }
  }
  EXPECT_EQ(staged.fault(), FaultReason::none);
  EXPECT_GT(staged.output_stage()->counts().rate_limited, 0U) << "the soft start";
}

TEST_F(ControllerOutputStage, ControllerFaultsGoToTheSafeMode) {
  options.hold_time = 0.05;
  options.settle_time = 0.05;
  auto unset = std::make_shared<agonist::FrameTask>(
      *f.model, "link5", agonist::TaskLaw(f.elbow_law),
      std::vector<agonist::FrameAxis>{agonist::FrameAxis::x, agonist::FrameAxis::y, agonist::FrameAxis::z});
  agonist::Controller controller(
      f.model, std::make_shared<agonist::Superposition>(std::vector<agonist::NodePtr>{f.joints, unset}, true), options);
  const VectorXd dq = VectorXd::Constant(7, 0.05);
  std::uint64_t sequence = 0;
  agonist::RobotState state = f.state(f.q0, dq);
  for (int k = 0; k < 200; ++k) {
    state.sequence = ++sequence;
    controller.torque(state);
  }
  EXPECT_EQ(controller.fault(), FaultReason::missing_target);
  f.model->update(f.q0, dq);
  const VectorXd expected = f.model->gravity() - controller.output_stage()->options().safe_damping.cwiseProduct(dq);
  EXPECT_TRUE(controller.last_torque().isApprox(expected, 1e-9)) << "settled: damping + g(q)";
  EXPECT_EQ(controller.output_stage()->counts().safe_mode, 200U);

  state.q[0] = kNan;
  state.sequence = ++sequence;
  EXPECT_TRUE(controller.torque(state).allFinite()) << "a non-finite state is dead-reckoned";
  const auto& layout = controller.telemetry_layout();
  const auto dead_reckoned = std::find_if(layout.begin(), layout.end(), [](const auto& s) { return s.name == "output.dead_reckoned"; });
  ASSERT_NE(dead_reckoned, layout.end());
  EXPECT_EQ(controller.telemetry()[dead_reckoned->offset], 1.0);
  EXPECT_EQ(controller.fault(), FaultReason::missing_target);
  controller.reset();
  EXPECT_EQ(controller.fault(), FaultReason::none);
}

TEST_F(ControllerOutputStage, TheDeadReckoningIsTheModelsForwardDynamics) {
  options.interface_compensates_gravity = false;
  agonist::Controller controller(f.model, tree(f), options);
  const VectorXd dq = VectorXd::Constant(7, 0.2);
  agonist::RobotState state = f.state(f.q0, dq);
  state.sequence = 1;
  controller.torque(state);
  controller.stop();
  state.sequence = 2;
  const VectorXd command = controller.torque(state);  // the hold's first command, on a fresh state
  EXPECT_EQ(controller.fault(), FaultReason::stop_requested);
  // The state freezes: the next tick works on semi-implicit Euler substeps of M ddq = tau - (C dq + g)
  // from (q0, dq), on a copy of the model.
  const int substeps = agonist::Controller::kDeadReckoningSubsteps;
  agonist::RobotModel model(*f.model);
  VectorXd q_next = f.q0, dq_next = dq;
  for (int k = 0; k < substeps; ++k) {
    model.update(q_next, dq_next);
    dq_next += options.period / substeps * model.mass_matrix().llt().solve(command - model.nonlinear_effects());
    q_next += options.period / substeps * dq_next;
  }
  controller.torque(state);
  EXPECT_TRUE(controller.model().q().isApprox(q_next, 1e-12));
  EXPECT_TRUE(controller.model().dq().isApprox(dq_next, 1e-12));
}

TEST_F(ControllerOutputStage, TheWatchdogReadsTheSequence) {
  agonist::Controller controller(f.model, tree(f), options);
  const agonist::RobotState state = f.state(f.q0, VectorXd::Zero(7));  // sequence 0 every tick
  for (long k = 0; k <= controller.output_stage()->options().stale_ticks; ++k) controller.torque(state);
  EXPECT_EQ(controller.fault(), FaultReason::stale_state);
}

TEST_F(ControllerOutputStage, StalledWhenStillFarFromTheTarget) {
  const Eigen::Index flange = f.model->frame_id("flange");
  f.ee->set_target_position(f.model->frame_position(flange) + Eigen::Vector3d(0.1, 0.0, 0.0));
  agonist::Controller controller(f.model, tree(f), options);
  const auto slot = [&](const std::string& name) {
    for (const agonist::TelemetrySlot& s : controller.telemetry_layout())
      if (s.name == name) return s.offset;
    ADD_FAILURE() << name;
    return Eigen::Index{0};
  };
  const Eigen::Index stalled = slot("output.stalled"), limiter = slot("output.limiter_active");
  const auto stall_ticks = static_cast<int>(std::ceil(options.stall_time / options.period - 1e-9));
  agonist::RobotState state = f.state(f.q0, VectorXd::Zero(7));  // the arm held still (no simulation)
  for (int k = 1; k <= stall_ticks; ++k) {
    state.sequence = static_cast<std::uint64_t>(k);
    controller.torque(state);
    EXPECT_EQ(controller.output_stage()->status().stalled, k == stall_ticks) << k;
  }
  EXPECT_EQ(controller.telemetry()[stalled], 1.0);
  EXPECT_EQ(controller.telemetry()[limiter], controller.output_stage()->status().limiter_active ? 1.0 : 0.0);
  EXPECT_EQ(controller.fault(), FaultReason::none) << "a status latches nothing";
}

TEST_F(ControllerOutputStage, RandomStatesGiveBoundedCommands) {
  agonist::Controller controller(f.model, tree(f), options);
  std::mt19937_64 random(21);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), chance(0.0, 1.0);
  const VectorXd lower = f.model->lower_limits(), upper = f.model->upper_limits();
  agonist::RobotState state = f.state(f.q0, VectorXd::Zero(7));
  VectorXd previous = VectorXd::Zero(7);
  const double step = controller.output_stage()->max_step() * (1.0 + 1e-12);
  for (int k = 0; k < 20000; ++k) {
    for (Eigen::Index i = 0; i < 7; ++i) {
      state.q[i] = 0.5 * (lower[i] + upper[i]) + 0.6 * (upper[i] - lower[i]) * unit(random);
      state.dq[i] = chance(random) < 0.01 ? kNan : 3.0 * unit(random);
    }
    if (chance(random) < 0.01) state.q[random() % 7] = chance(random) < 0.5 ? kInf : kNan;
    if (chance(random) < 0.8) ++state.sequence;
    const VectorXd& command = controller.torque(state);
    ASSERT_TRUE(command.allFinite()) << k;
    ASSERT_TRUE((command.cwiseAbs().array() <= options.torque_limits.array()).all()) << k;
    ASSERT_LE((command - previous).cwiseAbs().maxCoeff(), step) << k;
    previous = command;
    if (controller.fault() != FaultReason::none && chance(random) < 0.05) controller.reset();
  }
  EXPECT_GT(controller.output_stage()->counts().non_finite, 0U);
}

TEST_F(ControllerOutputStage, RefusesLimitsOfTheWrongSize) {
  options.torque_limits = VectorXd::Ones(6);
  agonist_test::expect_config_error([&] { agonist::Controller controller(f.model, tree(f), options); },
                                    "output_stage torque_limits must have 7 entries, got 6");
}

}  // namespace
